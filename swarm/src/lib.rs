//! Swarm metrics as flocking papers report them: order (velocity alignment), safety
//! (closest approach, pairs under a safety distance), union (the largest connected group)
//! and connectivity (the graph Laplacian's algebraic connectivity).
//!
//! Everything is SI (metres, metres per second) and deterministic: the same input gives
//! the same bits, with fixed iteration orders and no randomness beyond the fixed seed of
//! the Lanczos start vector.
//!
//! The names follow SwarmLab (Soria, Schiano and Floreano 2020, "SwarmLab: a Matlab drone
//! swarm simulator", IROS; <https://github.com/lis-epfl/swarmlab>), but the normalisations
//! are this crate's own where noted on [`Metrics`]' fields.

mod graph;
mod proximity;
mod spectral;

pub use graph::Graph;
pub use spectral::algebraic_connectivity;

/// Speed below which a UAV has no heading and is left out of the order metric, m/s.
pub const MIN_SPEED_M_S: f64 = 1e-9;

/// Settings of the metrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Pairs strictly closer than this count in [`Metrics::pairs_within_safety`], m.
    /// Default 1.0 m. Zero, negative or NaN counts no pairs; infinity counts every pair.
    pub safety_distance_m: f64,
}

impl Default for Params {
    /// A safety distance of 1.0 m: about two small quadrotors' diameters.
    fn default() -> Self {
        Params {
            safety_distance_m: 1.0,
        }
    }
}

/// The metrics of one instant of a swarm, over the counted (alive) UAVs only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    /// UAVs counted.
    pub count: u32,
    /// Order: the mean over ordered pairs `i != j` of the cosine of the angle between
    /// their velocities, `v_i . v_j / (|v_i| |v_j|)`, in [-1, 1]; 1 when all fly the same
    /// way. UAVs slower than [`MIN_SPEED_M_S`] (or with a non-finite velocity) have no
    /// heading and are left out of the pairs. NaN when fewer than 2 UAVs remain.
    ///
    /// This is the all-pairs form of SwarmLab's order (Soria et al. 2020, IROS;
    /// lis-epfl/swarmlab). SwarmLab's code (`math_tools/compute_swarm_performance.m`)
    /// averages instead over each agent's sensing neighbours, counting an agent without
    /// neighbours as 1; the two agree when everyone senses everyone.
    pub order: f64,
    /// Closest approach between two counted UAVs, 3D, m; infinity when fewer than 2 have
    /// a finite position. A UAV with a non-finite position is left out of both distance
    /// metrics (but not of the others).
    pub min_distance_m: f64,
    /// Pairs of counted UAVs strictly closer than [`Params::safety_distance_m`].
    /// SwarmLab reports `1 - pairs / all pairs` as "safety"; the raw count is kept here.
    pub pairs_within_safety: u32,
    /// UAVs in the largest connected component of the graph over the counted UAVs.
    pub largest_group: u32,
    /// `largest_group / count`: 1 when the counted swarm is one group; NaN when nothing is
    /// counted. SwarmLab's union is `(N - components) / (N - 1)` instead.
    pub union: f64,
    /// `lambda_2` of the Laplacian of the counted UAVs' subgraph (see
    /// [`algebraic_connectivity`]); 0 when it is disconnected or has fewer than 2 UAVs.
    /// Not divided by the count (SwarmLab divides by N).
    pub algebraic_connectivity: f64,
    /// Mean degree in the counted subgraph; NaN when nothing is counted.
    pub mean_neighbours: f64,
}

/// The metrics of one instant: positions (m) and velocities (m/s) per slot, which slots
/// count (alive), and the graph over the same slots.
///
/// Slots run to the shortest of `positions_m`, `velocities_m_s` and `counted`; slots past
/// it are not counted, and graph edges to them (or to uncounted slots) are ignored. Graph
/// slots past `graph.node_count()` have no edges.
///
/// Cost for N counted UAVs, E edges: closest approach and close pairs by a grid,
/// O(N log N) per doubling of the cell from the safety distance to the closest approach,
/// plus the pairs in neighbouring cells at the safety distance; order and union O(N + E);
/// connectivity O(k (E + k N)) for k Lanczos steps (see [`algebraic_connectivity`]).
pub fn metrics(
    positions_m: &[[f64; 3]],
    velocities_m_s: &[[f64; 3]],
    counted: &[bool],
    graph: &Graph,
    params: &Params,
) -> Metrics {
    let slots = positions_m
        .len()
        .min(velocities_m_s.len())
        .min(counted.len());
    let counted = &counted[..slots];
    let count = counted.iter().filter(|&&c| c).count();

    let order = order(
        velocities_m_s[..slots]
            .iter()
            .zip(counted)
            .filter_map(|(v, &c)| c.then_some(v)),
    );

    let finite_positions: Vec<[f64; 3]> = positions_m[..slots]
        .iter()
        .zip(counted)
        .filter(|(p, c)| **c && p.iter().all(|x| x.is_finite()))
        .map(|(p, _)| *p)
        .collect();
    let near = proximity::proximity(&finite_positions, params.safety_distance_m);

    // The graph over slots, cut to the slots and relabelled over the counted ones.
    let mut keep = vec![false; graph.node_count()];
    for (k, &c) in keep.iter_mut().zip(counted) {
        *k = c;
    }
    let mut sub = graph.induced(&keep);
    // Counted slots past the graph's end are isolated nodes of the subgraph.
    let missing = count - sub.node_count();
    if missing > 0 {
        sub = sub.with_isolated(missing);
    }
    let components = sub.components();
    let edges = sub.edge_count();

    let (union, mean_neighbours) = if count == 0 {
        (f64::NAN, f64::NAN)
    } else {
        (
            components.largest as f64 / count as f64,
            2.0 * edges as f64 / count as f64,
        )
    };
    Metrics {
        count: saturate(count as u64),
        order,
        min_distance_m: near.min_distance_m,
        pairs_within_safety: saturate(near.pairs_within),
        largest_group: saturate(components.largest as u64),
        union,
        algebraic_connectivity: algebraic_connectivity(&sub),
        mean_neighbours,
    }
}

/// The order metric over some velocities (see [`Metrics::order`]).
///
/// Summing unit vectors gives the same mean in O(N) as the pairwise sum:
/// `sum_{i != j} u_i . u_j = |sum u_i|^2 - sum |u_i|^2`.
fn order<'a>(velocities_m_s: impl Iterator<Item = &'a [f64; 3]>) -> f64 {
    let mut sum = [0.0; 3];
    let mut squares = 0.0;
    let mut m = 0_u64;
    for v in velocities_m_s {
        let speed_m_s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        // The range also drops NaN; an infinite speed has no usable direction either.
        if !(MIN_SPEED_M_S..f64::INFINITY).contains(&speed_m_s) {
            continue;
        }
        let u = [v[0] / speed_m_s, v[1] / speed_m_s, v[2] / speed_m_s];
        for k in 0..3 {
            sum[k] += u[k];
        }
        squares += u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        m += 1;
    }
    if m < 2 {
        return f64::NAN;
    }
    let pairs = (m * (m - 1)) as f64;
    let cross = sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2] - squares;
    (cross / pairs).clamp(-1.0, 1.0)
}

/// A count as `u32`, saturating (4 billion UAVs are not expected).
fn saturate(x: u64) -> u32 {
    u32::try_from(x).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_close(got: f64, want: f64) {
        assert!((got - want).abs() <= 1e-12, "got {got}, want {want}");
    }

    fn still(n: usize) -> Vec<[f64; 3]> {
        vec![[0.0; 3]; n]
    }

    #[test]
    fn order_all_parallel_is_one() {
        let v = [
            [1.0, 2.0, 0.5],
            [2.0, 4.0, 1.0],
            [0.1, 0.2, 0.05],
            [3.0, 6.0, 1.5],
        ];
        let m = metrics(
            &still(4),
            &v,
            &[true; 4],
            &Graph::default(),
            &Params::default(),
        );
        assert_close(m.order, 1.0);
    }

    #[test]
    fn order_two_opposite_is_minus_one() {
        let v = [[1.0, -1.0, 2.0], [-3.0, 3.0, -6.0]];
        let p = [[0.0; 3], [10.0, 0.0, 0.0]];
        let m = metrics(&p, &v, &[true; 2], &Graph::default(), &Params::default());
        assert_close(m.order, -1.0);
    }

    #[test]
    fn order_three_by_hand() {
        // cos(v1, v2) = 0, cos(v1, v3) = cos(v2, v3) = 1/sqrt(2): over the 6 ordered pairs,
        // 2 (0 + 2 / sqrt(2)) / 6 = sqrt(2) / 3.
        let v = [[2.0, 0.0, 0.0], [0.0, 0.5, 0.0], [3.0, 3.0, 0.0]];
        let p = [[0.0; 3], [5.0, 0.0, 0.0], [0.0, 5.0, 0.0]];
        let m = metrics(&p, &v, &[true; 3], &Graph::default(), &Params::default());
        assert_close(m.order, 2.0_f64.sqrt() / 3.0);
        // Brute force over ordered pairs agrees.
        let mut sum = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                if i != j {
                    let dot: f64 = (0..3).map(|k| v[i][k] * v[j][k]).sum();
                    let ni = (0..3).map(|k| v[i][k] * v[i][k]).sum::<f64>().sqrt();
                    let nj = (0..3).map(|k| v[j][k] * v[j][k]).sum::<f64>().sqrt();
                    sum += dot / (ni * nj);
                }
            }
        }
        assert_close(m.order, sum / 6.0);
    }

    #[test]
    fn order_leaves_out_hovering_and_is_nan_below_two() {
        let v = [
            [1.0, 0.0, 0.0],
            [0.0; 3],
            [1e-12, 0.0, 0.0],
            [f64::NAN, 0.0, 0.0],
        ];
        let m = metrics(
            &still(4),
            &v,
            &[true; 4],
            &Graph::default(),
            &Params::default(),
        );
        assert!(m.order.is_nan());
        let v = [[1.0, 0.0, 0.0], [0.0; 3], [0.0, 1.0, 0.0]];
        let m = metrics(
            &still(3),
            &v,
            &[true; 3],
            &Graph::default(),
            &Params::default(),
        );
        assert_close(m.order, 0.0);
    }

    #[test]
    fn safety_by_hand() {
        let p = [
            [0.0, 0.0, 10.0],
            [0.6, 0.8, 10.0],
            [5.0, 0.0, 10.0],
            [5.0, 0.0, 10.9],
        ];
        let m = metrics(
            &p,
            &still(4),
            &[true; 4],
            &Graph::default(),
            &Params::default(),
        );
        assert_close(m.min_distance_m, 0.9);
        assert_eq!(m.pairs_within_safety, 1);
        let wide = Params {
            safety_distance_m: 1.5,
        };
        let m = metrics(&p, &still(4), &[true; 4], &Graph::default(), &wide);
        assert_eq!(m.pairs_within_safety, 2);
        let one = metrics(&p[..1], &still(1), &[true], &Graph::default(), &wide);
        assert_eq!(one.min_distance_m, f64::INFINITY);
        assert_eq!(one.pairs_within_safety, 0);
    }

    #[test]
    fn non_finite_positions_are_left_out_of_distances_only() {
        let p = [
            [0.0; 3],
            [f64::NAN, 0.0, 0.0],
            [3.0, 0.0, 0.0],
            [0.1, f64::INFINITY, 0.0],
        ];
        let g = Graph::from_edges(4, &[(0, 1), (1, 2), (2, 3)]);
        let m = metrics(&p, &still(4), &[true; 4], &g, &Params::default());
        assert_eq!(m.count, 4);
        assert_eq!(m.min_distance_m, 3.0);
        assert_eq!(m.pairs_within_safety, 0);
        assert_eq!(m.largest_group, 4);
    }

    #[test]
    fn union_of_three_and_two() {
        let g = Graph::from_edges(5, &[(0, 1), (1, 2), (3, 4)]);
        let m = metrics(&still(5), &still(5), &[true; 5], &g, &Params::default());
        assert_eq!(m.largest_group, 3);
        assert_close(m.union, 3.0 / 5.0);
        assert_eq!(m.algebraic_connectivity, 0.0);
    }

    #[test]
    fn mean_neighbours_by_hand() {
        // Degrees 3, 1, 2, 2, 0: a triangle-free "kite" 0-1, 0-2, 0-3, 2-3 and an isolated 4.
        let g = Graph::from_edges(5, &[(0, 1), (0, 2), (0, 3), (2, 3)]);
        let m = metrics(&still(5), &still(5), &[true; 5], &g, &Params::default());
        assert_close(m.mean_neighbours, 8.0 / 5.0);
        assert_eq!(m.largest_group, 4);
        assert_close(m.union, 4.0 / 5.0);
    }

    #[test]
    fn uncounted_uavs_are_left_out_of_everything() {
        // Slot 2 is down: it sits on top of slot 0, flies against everyone, and bridges
        // the two groups; without it: groups {0, 1} and {3, 4}, all flying +x.
        let p = [
            [0.0, 0.0, 0.0],
            [5.0, 0.0, 0.0],
            [0.0, 0.0, 0.1],
            [20.0, 0.0, 0.0],
            [26.0, 0.0, 0.0],
        ];
        let v = [
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
        ];
        let counted = [true, true, false, true, true];
        let g = Graph::from_edges(5, &[(0, 1), (1, 2), (2, 3), (3, 4)]);
        let m = metrics(&p, &v, &counted, &g, &Params::default());
        assert_eq!(m.count, 4);
        assert_close(m.order, 1.0);
        assert_eq!(m.min_distance_m, 5.0);
        assert_eq!(m.pairs_within_safety, 0);
        assert_eq!(m.largest_group, 2);
        assert_close(m.union, 0.5);
        assert_eq!(m.algebraic_connectivity, 0.0);
        assert_close(m.mean_neighbours, 1.0);
        // With slot 2 counted: one group of 5, a path, so lambda_2 = 2 (1 - cos(pi / 5)).
        let m = metrics(&p, &v, &[true; 5], &g, &Params::default());
        assert_eq!(m.largest_group, 5);
        assert_eq!(m.pairs_within_safety, 1);
        let want = 2.0 * (1.0 - (std::f64::consts::PI / 5.0).cos());
        assert!((m.algebraic_connectivity - want).abs() <= 1e-9);
    }

    #[test]
    fn nothing_counted() {
        let m = metrics(
            &still(3),
            &still(3),
            &[false; 3],
            &Graph::default(),
            &Params::default(),
        );
        assert_eq!(m.count, 0);
        assert!(m.order.is_nan());
        assert_eq!(m.min_distance_m, f64::INFINITY);
        assert_eq!(m.pairs_within_safety, 0);
        assert_eq!(m.largest_group, 0);
        assert!(m.union.is_nan());
        assert_eq!(m.algebraic_connectivity, 0.0);
        assert!(m.mean_neighbours.is_nan());
        let empty = metrics(&[], &[], &[], &Graph::default(), &Params::default());
        assert_eq!(empty.count, 0);
    }

    #[test]
    fn slots_run_to_the_shortest_slice_and_graph() {
        // Three slots by `counted`; the graph knows only two of them.
        let p = [[0.0; 3], [2.0, 0.0, 0.0], [4.0, 0.0, 0.0], [4.1, 0.0, 0.0]];
        let g = Graph::from_edges(2, &[(0, 1)]);
        let m = metrics(&p, &still(4), &[true; 3], &g, &Params::default());
        assert_eq!(m.count, 3);
        assert_eq!(m.min_distance_m, 2.0);
        assert_eq!(m.largest_group, 2);
        assert_close(m.union, 2.0 / 3.0);
        assert_close(m.mean_neighbours, 2.0 / 3.0);
    }

    /// A random geometric formation: `n` UAVs in a `side_m` square at 50 m, moving
    /// roughly +x, linked within `range_m`.
    fn geometric(
        n: usize,
        side_m: f64,
        range_m: f64,
        seed: u64,
    ) -> (Vec<[f64; 3]>, Vec<[f64; 3]>, Graph) {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1_u64 << 53) as f64
        };
        let p: Vec<[f64; 3]> = (0..n)
            .map(|_| [side_m * next(), side_m * next(), 50.0])
            .collect();
        let v: Vec<[f64; 3]> = (0..n)
            .map(|_| [5.0 + next(), next() - 0.5, 0.1 * (next() - 0.5)])
            .collect();
        let mut edges = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                if proximity::distance_m(&p[i], &p[j]) < range_m {
                    edges.push((i as u32, j as u32));
                }
            }
        }
        let g = Graph::from_edges(n, &edges);
        (p, v, g)
    }

    #[test]
    fn same_bits_every_run() {
        let (p, v, g) = geometric(300, 150.0, 25.0, 7);
        let counted: Vec<bool> = (0..300).map(|i| i % 7 != 3).collect();
        let a = metrics(&p, &v, &counted, &g, &Params::default());
        let b = metrics(&p, &v, &counted, &g, &Params::default());
        let bits = |m: &Metrics| {
            [
                m.order.to_bits(),
                m.min_distance_m.to_bits(),
                m.union.to_bits(),
                m.algebraic_connectivity.to_bits(),
                m.mean_neighbours.to_bits(),
            ]
        };
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(a, b);
    }

    /// Timing at 1000 UAVs in a 300 m square linked within 30 m; run by hand with
    /// `cargo test -p swarm --release -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn timing_1000_uavs() {
        let (p, v, g) = geometric(1000, 300.0, 30.0, 11);
        let counted = vec![true; 1000];
        let params = Params::default();
        let mut best = f64::INFINITY;
        let mut m = metrics(&p, &v, &counted, &g, &params);
        for _ in 0..20 {
            let start = std::time::Instant::now();
            m = metrics(&p, &v, &counted, &g, &params);
            best = best.min(start.elapsed().as_secs_f64());
        }
        let start = std::time::Instant::now();
        let (l2, steps) = spectral::lanczos_lambda_2(&g);
        let l2_s = start.elapsed().as_secs_f64();
        println!(
            "1000 UAVs, {} edges: metrics best of 20 {:.2} ms (lambda_2 alone {:.2} ms, {steps} \
             Lanczos steps) {m:?} {l2}",
            g.edge_count(),
            best * 1e3,
            l2_s * 1e3
        );
    }
}
