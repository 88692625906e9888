//! A grid over the UAVs of one world view, so that a broadcast looks only at the UAVs near
//! its sender instead of at every UAV: with every UAV broadcasting, range checks fall from
//! N² a tick to N times the UAVs within a few ranges.
//!
//! The grid only narrows the search. Whoever is in range is still decided by the router's one
//! distance test, in slot order, so a broadcast reaches the same receivers with the same loss
//! draws as a scan of every slot would give: results do not depend on whether a grid was used.

/// Below this many UAVs a scan of every slot costs less than building the grid.
pub const MIN_UAVS: usize = 48;

/// Relative margin of a cell over the range. A pair the distance test accepts is never more
/// than a few roundings (1e-16 each) beyond the range, so it always lies within the cells a
/// window of the range and this margin covers.
const MARGIN: f64 = 1e-6;

/// Smallest range the grid serves, m: below it the squared range underflows (1e-300² is 0)
/// and the distance test is no longer a bound the cells can follow; such ranges scan, as do
/// those whose square overflows (above 1.3e154 m the test accepts any distance).
const MIN_RANGE_M: f64 = 1e-100;

/// Cells of side `range·(1 + MARGIN)` in the horizontal plane (x, y); height is left to the
/// distance test, as swarms spread far more across than up.
#[derive(Debug, Default)]
pub struct Grid {
    side_m: f64,
    /// Live UAVs with a finite position: (cell x, cell y, slot), sorted.
    cells: Vec<(i64, i64, u32)>,
    /// Live UAVs whose position is not finite: the distance test cannot exclude them (a NaN
    /// compares false), so every query offers them.
    unplaced: Vec<u32>,
    /// The occupied cells and how many UAVs each holds, sorted.
    occupied: Vec<(i64, i64, u32)>,
}

/// A candidate costs about this many distance tests (gathering, sorting): the grid pays
/// when the candidates of every UAV together are fewer than the scan's tests over this.
const CANDIDATE_COST: u64 = 3;

fn cell_of(c: f64, side_m: f64) -> i64 {
    (c / side_m).floor() as i64
}

/// Whether the live UAVs with a finite position spread over more than 3 × 3 cells of a
/// grid for `range_m`: if not, a window of 3 × 3 cells covers most of them and a grid would
/// exclude few. A box of their extremes, no sort: what a swarm within its range pays a step.
pub fn spreads_beyond_a_window(range_m: f64, positions_m: &[[f64; 3]], alive: &[bool]) -> bool {
    let side_m = range_m * (1.0 + MARGIN);
    let mut low = [i64::MAX; 2];
    let mut high = [i64::MIN; 2];
    let placed = positions_m
        .iter()
        .zip(alive)
        .filter(|(at, alive)| **alive && at.iter().all(|c| c.is_finite()));
    for (at, _) in placed {
        for axis in 0..2 {
            let cell = cell_of(at[axis], side_m);
            low[axis] = low[axis].min(cell);
            high[axis] = high[axis].max(cell);
        }
    }
    (0..2).any(|axis| high[axis].saturating_sub(low[axis]) >= 3)
}

impl Grid {
    /// Fills the grid with the live UAVs of `positions_m` and `alive` (by slot) for a range of
    /// `range_m`; `false` (and an empty grid) when the range is one it cannot serve.
    pub fn build(&mut self, range_m: f64, positions_m: &[[f64; 3]], alive: &[bool]) -> bool {
        self.cells.clear();
        self.unplaced.clear();
        self.occupied.clear();
        if !(range_m >= MIN_RANGE_M && (range_m * range_m).is_finite()) {
            return false;
        }
        self.side_m = range_m * (1.0 + MARGIN);
        for (slot, (at, alive)) in positions_m.iter().zip(alive).enumerate() {
            if !*alive {
                continue;
            }
            if at.iter().all(|c| c.is_finite()) {
                self.cells
                    .push((self.cell(at[0]), self.cell(at[1]), slot as u32));
            } else {
                self.unplaced.push(slot as u32);
            }
        }
        self.cells.sort_unstable();
        for &(x, y, _) in &self.cells {
            match self.occupied.last_mut() {
                Some((cx, cy, count)) if (*cx, *cy) == (x, y) => *count += 1,
                _ => self.occupied.push((x, y, 1)),
            }
        }
        true
    }

    /// Whether narrowing by cells costs less than testing every UAV: false when the UAVs
    /// crowd into a few cells (a swarm smaller than the range), where every broadcast would
    /// gather most of the swarm and sort it. Each UAV's candidates are counted over the 3×3
    /// cells around its own, a bound on what a query from it gathers.
    pub fn pays_off(&self) -> bool {
        let placed = self.cells.len() as u64 + self.unplaced.len() as u64;
        let mut gathered = 0u64;
        for &(x, y, count) in &self.occupied {
            let mut near = self.unplaced.len() as u64;
            for cx in [x.saturating_sub(1), x, x.saturating_add(1)] {
                let from = self
                    .occupied
                    .partition_point(|&(ox, oy, _)| (ox, oy) < (cx, y.saturating_sub(1)));
                near += self.occupied[from..]
                    .iter()
                    .take_while(|&&(ox, oy, _)| ox == cx && oy <= y.saturating_add(1))
                    .map(|&(_, _, n)| u64::from(n))
                    .sum::<u64>();
            }
            gathered += u64::from(count) * near;
        }
        CANDIDATE_COST * gathered < placed * placed
    }

    /// The cell of coordinate `c`, m. `as` saturates, and `floor` and division round
    /// monotonically, so a coordinate between two others has a cell between theirs.
    fn cell(&self, c: f64) -> i64 {
        cell_of(c, self.side_m)
    }

    /// Appends to `out`, in slot order, every UAV of the grid that may lie within the range
    /// of `at_m` (a superset of those in range); `false` when `at_m` is not finite, as then
    /// the distance test accepts anyone and the caller must scan.
    pub fn candidates(&self, at_m: [f64; 3], out: &mut Vec<u32>) -> bool {
        if !at_m.iter().all(|c| c.is_finite()) {
            return false;
        }
        let reach_m = self.side_m;
        let (x_lo, x_hi) = (self.cell(at_m[0] - reach_m), self.cell(at_m[0] + reach_m));
        let (y_lo, y_hi) = (self.cell(at_m[1] - reach_m), self.cell(at_m[1] + reach_m));
        let start = out.len();
        for x in x_lo..=x_hi {
            let from = self
                .cells
                .partition_point(|&(cx, cy, _)| (cx, cy) < (x, y_lo));
            out.extend(
                self.cells[from..]
                    .iter()
                    .take_while(|&&(cx, cy, _)| cx == x && cy <= y_hi)
                    .map(|&(_, _, slot)| slot),
            );
        }
        out.extend_from_slice(&self.unplaced);
        out[start..].sort_unstable();
        true
    }
}

// The workspace's proptest settings (seeds and recorded failures), from protocol's tests.
#[cfg(test)]
#[path = "../../../protocol/tests/support/proptest_config.rs"]
mod proptest_config;

#[cfg(test)]
mod tests {
    use super::proptest_config::config;
    use super::*;
    use proptest::prelude::*;

    /// The router's test of a broadcast: a squared distance not beyond the squared range
    /// (a NaN is not beyond).
    fn not_beyond(distance2_m2: f64, range2_m2: f64) -> bool {
        distance2_m2.is_nan() || distance2_m2 <= range2_m2
    }

    /// The slots the router's distance test of a broadcast accepts from `at` (one not
    /// farther than the range: a NaN distance is not), by a scan of every slot.
    fn in_range_by_scan(
        range_m: f64,
        positions: &[[f64; 3]],
        alive: &[bool],
        at: [f64; 3],
    ) -> Vec<u32> {
        let range2 = range_m * range_m;
        positions
            .iter()
            .zip(alive)
            .enumerate()
            .filter(|(_, (p, a))| {
                **a && not_beyond(crate::propagation::distance2_m2(at, **p), range2)
            })
            .map(|(slot, _)| slot as u32)
            .collect()
    }

    /// The same through the grid: its candidates, then the same test.
    fn in_range_by_grid(
        range_m: f64,
        positions: &[[f64; 3]],
        alive: &[bool],
        at: [f64; 3],
    ) -> Option<Vec<u32>> {
        let mut grid = Grid::default();
        if !grid.build(range_m, positions, alive) {
            return None;
        }
        let mut candidates = Vec::new();
        if !grid.candidates(at, &mut candidates) {
            return None;
        }
        assert!(candidates.is_sorted(), "candidates in slot order");
        let range2 = range_m * range_m;
        Some(
            candidates
                .into_iter()
                .filter(|s| {
                    not_beyond(
                        crate::propagation::distance2_m2(at, positions[*s as usize]),
                        range2,
                    )
                })
                .collect(),
        )
    }

    #[test]
    fn a_uav_exactly_at_the_range_is_found_in_the_next_cell() {
        let positions = [
            [0.0, 0.0, 0.0],
            [10.0, 0.0, 0.0],
            [-10.0, 0.0, 0.0],
            [0.0, 10.000001, 0.0],
        ];
        let alive = [true; 4];
        let found = in_range_by_grid(10.0, &positions, &alive, positions[0]).unwrap();
        assert_eq!(found, vec![0, 1, 2]);
        assert_eq!(
            found,
            in_range_by_scan(10.0, &positions, &alive, positions[0])
        );
    }

    #[test]
    fn far_uavs_are_not_candidates_and_dead_ones_never() {
        let positions: Vec<[f64; 3]> = (0..100).map(|i| [i as f64 * 10.0, 0.0, 0.0]).collect();
        let mut alive = vec![true; 100];
        alive[51] = false;
        let mut grid = Grid::default();
        assert!(grid.build(10.0, &positions, &alive));
        let mut candidates = Vec::new();
        assert!(grid.candidates(positions[50], &mut candidates));
        // Cells of 10.00001 m: 500 m is in cell 49, its window 490-510 m in cells 48 to 50,
        // which hold 490 and 500 m (49, 50; 510 m is 51, dead), and nobody farther.
        assert_eq!(candidates, vec![49, 50]);
    }

    #[test]
    fn a_uav_without_a_finite_position_is_offered_to_every_query() {
        let positions = [[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [500.0, 0.0, 0.0]];
        let alive = [true; 3];
        let found = in_range_by_grid(10.0, &positions, &alive, positions[2]).unwrap();
        assert_eq!(
            found,
            in_range_by_scan(10.0, &positions, &alive, positions[2])
        );
        assert_eq!(found, vec![1, 2]);
    }

    #[test]
    fn it_pays_off_for_a_spread_swarm_and_not_for_one_within_a_range() {
        let grid_of = |spacing_m: f64, range_m: f64| {
            let positions: Vec<[f64; 3]> = (0..400)
                .map(|i| {
                    [
                        (i % 20) as f64 * spacing_m,
                        (i / 20) as f64 * spacing_m,
                        1.0,
                    ]
                })
                .collect();
            let alive = vec![true; 400];
            let mut grid = Grid::default();
            assert!(grid.build(range_m, &positions, &alive));
            (
                spreads_beyond_a_window(range_m, &positions, &alive),
                grid.pays_off(),
            )
        };
        // 400 UAVs 2 m apart: with a 5 m range a UAV's 3×3 cells hold some 50 of them;
        assert_eq!(grid_of(2.0, 5.0), (true, true));
        // with a 15 m range the swarm's 38 m lie across 3 cells each way: no grid at all;
        assert!(!grid_of(2.0, 15.0).0);
        // with 10 m, 4 × 4 cells, but a UAV's 3 × 3 gather most of the swarm.
        assert_eq!(grid_of(2.0, 10.0), (true, false));
    }

    #[test]
    fn ranges_and_senders_it_cannot_serve_are_left_to_a_scan() {
        let positions = [[0.0; 3]];
        let mut grid = Grid::default();
        assert!(!grid.build(f64::INFINITY, &positions, &[true]));
        assert!(!grid.build(1e-200, &positions, &[true]));
        // Its square is infinite: the distance test accepts everyone, a grid would not.
        assert!(!grid.build(1e160, &positions, &[true]));
        assert!(grid.build(1e150, &positions, &[true]));
        assert!(grid.build(1.0, &positions, &[true]));
        assert!(!grid.candidates([f64::NAN, 0.0, 0.0], &mut Vec::new()));
    }

    proptest! {
        #![proptest_config(config(256))]

        /// Whatever the positions and the range, the grid finds exactly what a scan finds.
        #[test]
        fn the_grid_finds_what_a_scan_finds(
            range_m in prop_oneof![1e-3..1e-2f64, 0.5..50.0f64, 1e5..1e6f64],
            positions in proptest::collection::vec(
                (-60.0..60.0f64, -60.0..60.0f64, -5.0..5.0f64).prop_map(|(x, y, z)| [x, y, z]),
                1..150,
            ),
            dead in proptest::collection::vec(any::<bool>(), 150),
            sender in 0usize..150,
            scale in prop_oneof![Just(1.0), Just(1e-3), Just(1e4)],
        ) {
            let positions: Vec<[f64; 3]> =
                positions.iter().map(|p| [p[0] * scale, p[1] * scale, p[2] * scale]).collect();
            let alive: Vec<bool> = dead.iter().take(positions.len()).map(|d| !d).collect();
            let at = positions[sender % positions.len()];
            let by_grid = in_range_by_grid(range_m, &positions, &alive, at).unwrap();
            prop_assert_eq!(by_grid, in_range_by_scan(range_m, &positions, &alive, at));
        }

        /// Pairs right at the range, where rounding decides, come out as a scan has them.
        #[test]
        fn pairs_at_the_range_come_out_as_a_scan_has_them(
            range_m in 0.1..1e4f64,
            angle in 0.0..std::f64::consts::TAU,
            ulps in -4i64..=4,
            origin in (-1e5..1e5f64, -1e5..1e5f64),
        ) {
            let at = [origin.0, origin.1, 0.0];
            let r = f64::from_bits((range_m.to_bits() as i64 + ulps) as u64);
            let other = [at[0] + r * angle.cos(), at[1] + r * angle.sin(), 0.0];
            let positions = [at, other];
            let alive = [true, true];
            let by_grid = in_range_by_grid(range_m, &positions, &alive, at).unwrap();
            prop_assert_eq!(by_grid, in_range_by_scan(range_m, &positions, &alive, at));
        }
    }
}
