//! Closest approach and close pairs by a uniform grid, without an all-pairs scan.

/// Closest approach and the number of pairs under a distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Proximity {
    /// Smallest distance between two of the points; infinity for fewer than 2.
    pub(crate) min_distance_m: f64,
    /// Pairs strictly closer than the distance asked for.
    pub(crate) pairs_within: u64,
}

/// The 13 neighbour offsets that come after `(0, 0, 0)` in lexicographic order: with the
/// cell itself, each pair of neighbouring cells is visited once.
const FORWARD: [[i64; 3]; 13] = [
    [0, 0, 1],
    [0, 1, -1],
    [0, 1, 0],
    [0, 1, 1],
    [1, -1, -1],
    [1, -1, 0],
    [1, -1, 1],
    [1, 0, -1],
    [1, 0, 0],
    [1, 0, 1],
    [1, 1, -1],
    [1, 1, 0],
    [1, 1, 1],
];

/// Euclidean distance; the same expression everywhere, so that a pair's distance and its
/// "closer than" test always agree.
pub(crate) fn distance_m(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let dx = a[0] - b[0];
    let dy = a[1] - b[1];
    let dz = a[2] - b[2];
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// The closest approach among `points_m` (all finite) and the number of pairs closer than
/// `within_m`.
///
/// A grid of cell `within_m` finds every pair closer than that among neighbouring cells
/// (O(N log N + pairs in neighbouring cells)). If it finds none, every pair is at least
/// `within_m` apart, so a grid of twice the cell holds at most a few points per cell; the
/// cell doubles until a level finds a pair, whose closest is then the closest of all.
/// Cost: O(N log N) per level, levels = log2(closest / `within_m`) + 1.
pub(crate) fn proximity(points_m: &[[f64; 3]], within_m: f64) -> Proximity {
    let m = points_m.len();
    let none = Proximity {
        min_distance_m: f64::INFINITY,
        pairs_within: 0,
    };
    if m < 2 {
        return none;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points_m {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let span = (0..3).map(|k| hi[k] - lo[k]).fold(0.0_f64, f64::max);
    if !span.is_finite() {
        // Coordinates so far apart that their difference overflows: no grid fits.
        return brute_force(points_m, within_m);
    }

    let all_pairs = (m as u64) * (m as u64 - 1) / 2;
    let mut pairs_within = 0;
    let mut cell_m = if within_m.is_nan() || within_m <= 0.0 {
        // Nothing is closer than a distance <= 0; start the closest-pair search at a
        // spacing below the typical one.
        if span > 0.0 { span / m as f64 } else { 1.0 }
    } else if within_m.is_infinite() {
        // Every finite distance is below infinity.
        pairs_within = all_pairs;
        if span > 0.0 { span / m as f64 } else { 1.0 }
    } else {
        within_m
    };
    let count_first_level = within_m > 0.0 && within_m.is_finite();
    let mut first = true;
    loop {
        let (found, closest_m, covered_all) = scan(points_m, &lo, span, cell_m);
        if first && count_first_level {
            pairs_within = found;
        }
        first = false;
        if found > 0 {
            return Proximity {
                min_distance_m: closest_m,
                pairs_within,
            };
        }
        if covered_all || !(cell_m * 2.0).is_finite() {
            // Every pair was looked at and none is closer than the cell: the distances
            // overflow. Report them as infinitely far.
            return Proximity {
                min_distance_m: f64::INFINITY,
                pairs_within,
            };
        }
        cell_m *= 2.0;
    }
}

/// Pairs closer than `within_m` among neighbouring cells of a grid a hair coarser than
/// `within_m`: (count, closest of them, whether the grid was a single cell so that every
/// pair was looked at).
fn scan(points_m: &[[f64; 3]], lo: &[f64; 3], span: f64, within_m: f64) -> (u64, f64, bool) {
    // A hair coarser than the distance, by more than the rounding of the cell index, so
    // that no pair closer than `within_m` lands in cells that are not neighbours. The
    // span term also keeps the indices below 1e15, exact in f64 and far from i64's end.
    let cell = within_m * (1.0 + 1e-12) + span * 1e-15;
    let mut keyed: Vec<([i64; 3], u32)> = points_m
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let key = [0, 1, 2].map(|k| ((p[k] - lo[k]) / cell).floor() as i64);
            (key, i as u32)
        })
        .collect();
    keyed.sort_unstable();
    // Cells in sorted order: key and start of its run in `keyed`; a sentinel ends it.
    let mut cells: Vec<([i64; 3], usize)> = Vec::new();
    for (at, (key, _)) in keyed.iter().enumerate() {
        if cells.last().is_none_or(|(k, _)| k != key) {
            cells.push((*key, at));
        }
    }
    let covered_all = cells.len() == 1;
    let cell_count = cells.len();
    cells.push(([i64::MAX; 3], keyed.len()));
    let members = |c: usize| &keyed[cells[c].1..cells[c + 1].1];

    let mut found = 0_u64;
    let mut closest_m = f64::INFINITY;
    let mut check = |a: u32, b: u32| {
        let d = distance_m(&points_m[a as usize], &points_m[b as usize]);
        if d < within_m {
            found += 1;
            closest_m = closest_m.min(d);
        }
    };
    for c in 0..cell_count {
        let here = members(c);
        for (x, &(_, a)) in here.iter().enumerate() {
            for &(_, b) in &here[x + 1..] {
                check(a, b);
            }
        }
        let key = cells[c].0;
        for offset in FORWARD {
            let want = [key[0] + offset[0], key[1] + offset[1], key[2] + offset[2]];
            // Cells after this one in sorted order are the only candidates.
            if let Ok(at) = cells[c + 1..cell_count].binary_search_by(|(k, _)| k.cmp(&want)) {
                let there = members(c + 1 + at);
                for &(_, a) in here {
                    for &(_, b) in there {
                        check(a, b);
                    }
                }
            }
        }
    }
    (found, closest_m, covered_all)
}

/// Every pair, for inputs no grid can hold.
fn brute_force(points_m: &[[f64; 3]], within_m: f64) -> Proximity {
    let mut closest_m = f64::INFINITY;
    let mut pairs_within = 0;
    for (i, a) in points_m.iter().enumerate() {
        for b in &points_m[i + 1..] {
            let d = distance_m(a, b);
            closest_m = closest_m.min(d);
            if d < within_m {
                pairs_within += 1;
            }
        }
    }
    Proximity {
        min_distance_m: closest_m,
        pairs_within,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Knuth's MMIX LCG, top bits, uniform in [0, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1_u64 << 53) as f64
        }
    }

    fn all_pairs(points_m: &[[f64; 3]], within_m: f64) -> Proximity {
        let mut closest = f64::INFINITY;
        let mut count = 0;
        for i in 0..points_m.len() {
            for j in 0..points_m.len() {
                if i < j {
                    let d = distance_m(&points_m[i], &points_m[j]);
                    closest = closest.min(d);
                    count += u64::from(d < within_m);
                }
            }
        }
        Proximity {
            min_distance_m: closest,
            pairs_within: count,
        }
    }

    #[test]
    fn hand_computed_formation() {
        // A 2 m square at z = 0 with one UAV 0.5 m above a corner and one 0.9 m beside
        // another: closest 0.5 m; pairs under 1 m: (0, 4) at 0.5 and (1, 5) at 0.9.
        let p = [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 2.0, 0.0],
            [0.0, 2.0, 0.0],
            [0.0, 0.0, 0.5],
            [2.9, 0.0, 0.0],
        ];
        let r = proximity(&p, 1.0);
        assert_eq!(r.min_distance_m, 0.5);
        assert_eq!(r.pairs_within, 2);
        // Exactly at the distance does not count (strictly less).
        let r = proximity(&p, 0.5);
        assert_eq!(r.pairs_within, 0);
        assert_eq!(r.min_distance_m, 0.5);
        // Under 2.1 m: the square's four sides, (0, 4), (1, 5), (3, 4) at sqrt(4.25)=2.06,
        // and (4, 1) at sqrt(4.25) too.
        assert_eq!(proximity(&p, 2.1).pairs_within, 8);
    }

    #[test]
    fn small_and_degenerate_inputs() {
        assert_eq!(proximity(&[], 1.0).min_distance_m, f64::INFINITY);
        assert_eq!(proximity(&[[1.0, 2.0, 3.0]], 1.0).pairs_within, 0);
        let same = [[1.0, 1.0, 1.0]; 4];
        assert_eq!(
            proximity(&same, 1.0),
            Proximity {
                min_distance_m: 0.0,
                pairs_within: 6
            }
        );
        assert_eq!(
            proximity(&same, 0.0),
            Proximity {
                min_distance_m: 0.0,
                pairs_within: 0
            }
        );
        let far = [[0.0, 0.0, 0.0], [1e6, 0.0, 0.0], [0.0, 3e5, 4e5]];
        let r = proximity(&far, 1.0);
        assert_eq!(r.min_distance_m, 5e5);
        assert_eq!(r.pairs_within, 0);
        let r = proximity(&far, f64::INFINITY);
        assert_eq!(r.min_distance_m, 5e5);
        assert_eq!(r.pairs_within, 3);
        let r = proximity(&far, f64::NAN);
        assert_eq!(r.min_distance_m, 5e5);
        assert_eq!(r.pairs_within, 0);
        let huge = [[-1e308, 0.0, 0.0], [1e308, 0.0, 0.0], [1e308, 1.0, 0.0]];
        assert_eq!(proximity(&huge, 1.0), all_pairs(&huge, 1.0));
    }

    #[test]
    fn agrees_with_all_pairs_on_random_formations() {
        let mut rng = Lcg(0x2545_F491_4F6C_DD1D);
        for trial in 0..40 {
            // Boxes from tight (many close pairs) to sparse, flat and not.
            let side_m = [5.0, 20.0, 80.0, 300.0][trial % 4];
            let height_m = if trial % 3 == 0 { 0.0 } else { side_m / 4.0 };
            let within_m = [0.5, 1.0, 3.0][trial % 3];
            let points: Vec<[f64; 3]> = (0..200)
                .map(|_| {
                    [
                        side_m * rng.next() - 7.0,
                        side_m * rng.next() + 1e4,
                        height_m * rng.next(),
                    ]
                })
                .collect();
            let want = all_pairs(&points, within_m);
            let got = proximity(&points, within_m);
            assert_eq!(got, want, "trial {trial}");
        }
    }

    #[test]
    fn lattice_boundaries() {
        // A 1 m lattice: every nearest pair sits exactly at the distance, the worst case
        // for cell rounding.
        let mut points = Vec::new();
        for i in 0..8 {
            for j in 0..8 {
                for k in 0..3 {
                    points.push([i as f64 + 0.1, j as f64 * 1.0 - 3.3, k as f64]);
                }
            }
        }
        for within_m in [1.0, 1.0 + 1e-12, 1.5, 2.0_f64.sqrt(), 2.0] {
            assert_eq!(
                proximity(&points, within_m),
                all_pairs(&points, within_m),
                "{within_m}"
            );
        }
    }
}
