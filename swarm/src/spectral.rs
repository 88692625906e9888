//! The algebraic connectivity (Fiedler value) of a graph by Lanczos iteration.

use crate::graph::Graph;

/// Seed of the fixed start vector, so that every run takes the same Krylov space.
const START_SEED: u64 = 0x5EED_0FF1_CE5E_ED00;

/// Relative residual at which the smallest Ritz value counts as converged.
const RESIDUAL_TOLERANCE: f64 = 1e-10;

/// The algebraic connectivity `lambda_2` of `graph`: the second smallest eigenvalue of its
/// Laplacian `L = D - A` (Fiedler 1973), the smallest on the complement of the constant
/// vector.
///
/// Exactly 0 for fewer than 2 nodes and for a disconnected graph (found by breadth-first
/// search, without any eigenvalue work). Otherwise Lanczos on `L` restricted to the
/// complement of the all-ones vector (projected out each step), with full
/// reorthogonalization and a fixed pseudo-random start vector, so the result is the same
/// to the bit on every run. The small tridiagonal's smallest eigenvalue is found by
/// Sturm-sequence bisection; the iteration stops when the residual bound
/// `|beta_k * s_k|` of that Ritz value falls below `1e-10 * (1 + 2 * max degree)` (the
/// Gershgorin bound on `lambda_max`), or after `n - 1` steps, when the Krylov space is the
/// whole complement and the value is exact up to rounding.
///
/// Cost: O(k * (E + k * n)) time and O(k * n) memory for k Lanczos steps. k is often far
/// below n (tens to a few hundred for a geometric graph of 1000 nodes), but graphs whose
/// `lambda_2` is tiny next to `lambda_max` (long paths, rings) take all `n - 1` steps,
/// O(n^3) like a dense solve.
///
/// As with any Krylov method, a start vector almost orthogonal to the Fiedler vector could
/// converge to `lambda_3` first; the pseudo-random start makes that vanishingly unlikely
/// but not impossible.
pub fn algebraic_connectivity(graph: &Graph) -> f64 {
    let n = graph.node_count();
    if n < 2 || graph.components().count > 1 {
        return 0.0;
    }
    lanczos_lambda_2(graph).0
}

/// `lambda_2` of a connected graph of at least 2 nodes, and the Lanczos steps it took.
pub(crate) fn lanczos_lambda_2(graph: &Graph) -> (f64, usize) {
    let n = graph.node_count();
    // The complement of the constant vector has dimension n - 1.
    let max_steps = n - 1;
    let lambda_max_bound = 2.0 * graph.max_degree() as f64;
    let tolerance = RESIDUAL_TOLERANCE * (1.0 + lambda_max_bound);

    let mut v = start_vector(n);
    // Lanczos vectors, row after row.
    let mut basis: Vec<f64> = Vec::with_capacity(n * max_steps.min(64));
    let mut alphas: Vec<f64> = Vec::new();
    let mut betas: Vec<f64> = Vec::new();
    let mut w = vec![0.0; n];
    let mut coefficients: Vec<f64> = Vec::new();
    let mut theta = 0.0;
    let mut steps = 0;
    for step in 0..max_steps {
        steps = step + 1;
        basis.extend_from_slice(&v);
        laplacian_times(graph, &v, &mut w);
        let alpha = dot(&v, &w);
        axpy(-alpha, &v, &mut w);
        if let Some(&beta) = betas.last() {
            let previous = &basis[(step - 1) * n..step * n];
            axpy(-beta, previous, &mut w);
        }
        // Full reorthogonalization, twice ("twice is enough", Parlett), against the ones
        // vector and every Lanczos vector, so that rounding cannot bring back copies of
        // converged eigenvalues or the Laplacian's zero eigenvalue.
        for _ in 0..2 {
            remove_mean(&mut w);
            coefficients.clear();
            coefficients.extend(basis.chunks_exact(n).map(|b| dot(b, &w)));
            for (b, &c) in basis.chunks_exact(n).zip(&coefficients) {
                axpy(-c, b, &mut w);
            }
        }
        alphas.push(alpha);
        let beta = dot(&w, &w).sqrt();

        theta = smallest_eigenvalue(&alphas, &betas);
        let last = last_eigenvector_component(&alphas, &betas, theta);
        // `beta * last` is the norm of the Ritz vector's residual `L y - theta y`.
        if (beta * last).abs() <= tolerance || beta.is_nan() || beta <= 0.0 {
            break;
        }
        betas.push(beta);
        for (vi, &wi) in v.iter_mut().zip(&w) {
            *vi = wi / beta;
        }
    }
    // The Laplacian is positive semi-definite; a rounding below zero means zero.
    (theta.max(0.0), steps)
}

/// A fixed pseudo-random unit vector orthogonal to the all-ones vector (splitmix64).
fn start_vector(n: usize) -> Vec<f64> {
    let mut state = START_SEED;
    let mut v: Vec<f64> = (0..n)
        .map(|_| {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            // Uniform in [-1, 1).
            (z >> 11) as f64 * (2.0 / (1_u64 << 53) as f64) - 1.0
        })
        .collect();
    remove_mean(&mut v);
    let norm = dot(&v, &v).sqrt();
    if norm > 0.0 {
        v.iter_mut().for_each(|x| *x /= norm);
    } else if n >= 2 {
        // Cannot happen for the sequence above; kept so that the vector is never zero.
        v[0] = std::f64::consts::FRAC_1_SQRT_2;
        v[1] = -std::f64::consts::FRAC_1_SQRT_2;
    }
    v
}

/// `out = L v` with `L = D - A`, rows in slot order.
fn laplacian_times(graph: &Graph, v: &[f64], out: &mut [f64]) {
    for (i, o) in out.iter_mut().enumerate() {
        let row = graph.neighbours(i);
        let mut sum = 0.0;
        for &j in row {
            sum += v[j as usize];
        }
        *o = row.len() as f64 * v[i] - sum;
    }
}

/// Subtracts the mean, projecting onto the complement of the all-ones vector.
fn remove_mean(v: &mut [f64]) {
    if v.is_empty() {
        return;
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    v.iter_mut().for_each(|x| *x -= mean);
}

/// Dot product with eight fixed accumulators: the order of the additions is fixed (so the
/// bits are), and independent chains keep the adds from waiting on each other.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0_f64; 8];
    let chunks_a = a.chunks_exact(8);
    let chunks_b = b.chunks_exact(8);
    let tail: f64 = chunks_a
        .remainder()
        .iter()
        .zip(chunks_b.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (ca, cb) in chunks_a.zip(chunks_b) {
        for k in 0..8 {
            acc[k] += ca[k] * cb[k];
        }
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7])) + tail
}

/// `y += a * x`.
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Number of eigenvalues below `x` of the symmetric tridiagonal matrix with diagonal
/// `alphas` and off-diagonal `betas` (Sturm sequence of the LDL^T pivots).
fn count_below(alphas: &[f64], betas: &[f64], x: f64, pivot_min: f64) -> usize {
    let mut count = 0;
    let mut q = 1.0;
    for (i, &a) in alphas.iter().enumerate() {
        let coupling = if i == 0 {
            0.0
        } else {
            betas[i - 1] * betas[i - 1]
        };
        q = a - x - coupling / q;
        // A zero pivot is moved just below zero, as LAPACK's dstebz does.
        if q.abs() <= pivot_min {
            q = -pivot_min;
        }
        if q < 0.0 {
            count += 1;
        }
    }
    count
}

/// The smallest eigenvalue of the symmetric tridiagonal matrix (`alphas`, `betas`), by
/// bisection down to adjacent floating-point numbers (or 2 ulp of the value).
fn smallest_eigenvalue(alphas: &[f64], betas: &[f64]) -> f64 {
    let k = alphas.len();
    let off = |i: usize| if i < k - 1 { betas[i].abs() } else { 0.0 };
    // Gershgorin lower bound; every diagonal entry is an upper bound (a Rayleigh quotient).
    let mut lo = f64::INFINITY;
    let mut hi = f64::INFINITY;
    let mut scale: f64 = 0.0;
    for (i, &a) in alphas.iter().enumerate() {
        let radius = off(i) + if i > 0 { off(i - 1) } else { 0.0 };
        lo = lo.min(a - radius);
        hi = hi.min(a);
        scale = scale.max(a.abs() + radius);
    }
    let max_beta_squared = betas.iter().fold(0.0_f64, |m, b| m.max(b * b));
    let pivot_min = f64::MIN_POSITIVE * max_beta_squared.max(1.0);
    // Widen by a few ulp of the scale so that rounding in the bounds cannot exclude it.
    let margin = 4.0 * f64::EPSILON * scale + pivot_min;
    lo -= margin;
    hi += margin;
    for _ in 0..256 {
        let mid = lo + 0.5 * (hi - lo);
        if mid <= lo || mid >= hi || hi - lo <= 2.0 * f64::EPSILON * lo.abs().max(hi.abs()) {
            break;
        }
        if count_below(alphas, betas, mid, pivot_min) >= 1 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo + 0.5 * (hi - lo)
}

/// The last component (in absolute value) of the unit eigenvector of the tridiagonal
/// (`alphas`, `betas`) for the eigenvalue `theta`, by two steps of inverse iteration.
fn last_eigenvector_component(alphas: &[f64], betas: &[f64], theta: f64) -> f64 {
    let k = alphas.len();
    if k == 1 {
        return 1.0;
    }
    let mut x = vec![1.0; k];
    for _ in 0..2 {
        solve_shifted_tridiagonal(alphas, betas, theta, &mut x);
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            // Only with a non-finite input; report no convergence rather than a false one.
            return 1.0;
        }
        x.iter_mut().for_each(|v| *v /= norm);
    }
    x[k - 1].abs()
}

/// Solves `(T - theta I) x = b` in place (`b` in, `x` out) by Gaussian elimination with
/// partial pivoting (LAPACK's dgtsv); a zero pivot is replaced by a tiny one, as inverse
/// iteration wants the near-singular solve, not an error.
fn solve_shifted_tridiagonal(alphas: &[f64], betas: &[f64], theta: f64, b: &mut [f64]) {
    let k = alphas.len();
    let scale = alphas
        .iter()
        .map(|a| (a - theta).abs())
        .chain(betas.iter().map(|b| b.abs()))
        .fold(0.0_f64, f64::max);
    let tiny = (f64::EPSILON * scale).max(f64::MIN_POSITIVE);
    let mut d: Vec<f64> = alphas.iter().map(|a| a - theta).collect();
    // Sub-diagonal, later the second super-diagonal that pivoting fills in.
    let mut dl: Vec<f64> = betas[..k - 1].to_vec();
    let mut du: Vec<f64> = betas[..k - 1].to_vec();
    for i in 0..k - 1 {
        if d[i].abs() >= dl[i].abs() {
            if d[i] == 0.0 {
                d[i] = tiny;
            }
            let fact = dl[i] / d[i];
            d[i + 1] -= fact * du[i];
            b[i + 1] -= fact * b[i];
            dl[i] = 0.0;
        } else {
            let fact = d[i] / dl[i];
            d[i] = dl[i];
            let temp = d[i + 1];
            d[i + 1] = du[i] - fact * temp;
            if i + 1 < k - 1 {
                dl[i] = du[i + 1];
                du[i + 1] = -fact * dl[i];
            } else {
                dl[i] = 0.0;
            }
            du[i] = temp;
            let bi = b[i];
            b[i] = b[i + 1];
            b[i + 1] = bi - fact * b[i + 1];
        }
    }
    if d[k - 1] == 0.0 {
        d[k - 1] = tiny;
    }
    b[k - 1] /= d[k - 1];
    if k >= 2 {
        b[k - 2] = (b[k - 2] - du[k - 2] * b[k - 1]) / d[k - 2];
    }
    for i in (0..k.saturating_sub(2)).rev() {
        b[i] = (b[i] - du[i] * b[i + 1] - dl[i] * b[i + 2]) / d[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn path(n: usize) -> Graph {
        let edges: Vec<(u32, u32)> = (1..n as u32).map(|i| (i - 1, i)).collect();
        Graph::from_edges(n, &edges)
    }

    fn ring(n: usize) -> Graph {
        let edges: Vec<(u32, u32)> = (0..n as u32).map(|i| (i, (i + 1) % n as u32)).collect();
        Graph::from_edges(n, &edges)
    }

    fn complete(n: usize) -> Graph {
        let mut edges = Vec::new();
        for i in 0..n as u32 {
            for j in i + 1..n as u32 {
                edges.push((i, j));
            }
        }
        Graph::from_edges(n, &edges)
    }

    fn star(n: usize) -> Graph {
        let edges: Vec<(u32, u32)> = (1..n as u32).map(|i| (0, i)).collect();
        Graph::from_edges(n, &edges)
    }

    fn assert_close(got: f64, want: f64, what: &str) {
        assert!(
            (got - want).abs() <= 1e-9,
            "{what}: got {got:e}, want {want:e}, diff {:e}",
            got - want
        );
    }

    #[test]
    fn path_graphs() {
        for n in [2, 3, 10, 100] {
            let want = 2.0 * (1.0 - (PI / n as f64).cos());
            assert_close(algebraic_connectivity(&path(n)), want, &format!("path {n}"));
        }
    }

    #[test]
    fn rings() {
        for n in [3, 4, 5, 10, 100] {
            let want = 2.0 * (1.0 - (2.0 * PI / n as f64).cos());
            assert_close(algebraic_connectivity(&ring(n)), want, &format!("ring {n}"));
        }
    }

    #[test]
    fn complete_graphs() {
        for n in [2, 3, 5, 20, 100] {
            assert_close(
                algebraic_connectivity(&complete(n)),
                n as f64,
                &format!("K_{n}"),
            );
        }
    }

    #[test]
    fn stars() {
        for n in [3, 4, 10, 100] {
            assert_close(algebraic_connectivity(&star(n)), 1.0, &format!("star {n}"));
        }
    }

    #[test]
    fn trivial_and_disconnected() {
        assert_eq!(algebraic_connectivity(&Graph::from_edges(0, &[])), 0.0);
        assert_eq!(algebraic_connectivity(&Graph::from_edges(1, &[])), 0.0);
        assert_eq!(algebraic_connectivity(&Graph::from_edges(2, &[])), 0.0);
        let two_pairs = Graph::from_edges(4, &[(0, 1), (2, 3)]);
        assert_eq!(algebraic_connectivity(&two_pairs), 0.0);
    }

    /// All eigenvalues of a dense symmetric matrix by cyclic Jacobi rotations, ascending;
    /// slow but independent of everything above.
    fn jacobi_eigenvalues(mut a: Vec<Vec<f64>>) -> Vec<f64> {
        let n = a.len();
        for _sweep in 0..100 {
            let off: f64 = (0..n)
                .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
                .map(|(i, j)| a[i][j] * a[i][j])
                .sum();
            if off < 1e-26 {
                break;
            }
            for p in 0..n {
                for q in p + 1..n {
                    if a[p][q].abs() < 1e-300 {
                        continue;
                    }
                    let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let t = if theta == 0.0 { 1.0 } else { t };
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    for row in a.iter_mut() {
                        let (akp, akq) = (row[p], row[q]);
                        row[p] = c * akp - s * akq;
                        row[q] = s * akp + c * akq;
                    }
                    let (upper, lower) = a.split_at_mut(q);
                    for (apk, aqk) in upper[p].iter_mut().zip(lower[0].iter_mut()) {
                        let (x, y) = (*apk, *aqk);
                        *apk = c * x - s * y;
                        *aqk = s * x + c * y;
                    }
                }
            }
        }
        let mut e: Vec<f64> = (0..n).map(|i| a[i][i]).collect();
        e.sort_by(f64::total_cmp);
        e
    }

    fn dense_laplacian(g: &Graph) -> Vec<Vec<f64>> {
        let n = g.node_count();
        let mut l = vec![vec![0.0; n]; n];
        for (i, row) in l.iter_mut().enumerate() {
            row[i] = g.neighbours(i).len() as f64;
            for &j in g.neighbours(i) {
                row[j as usize] = -1.0;
            }
        }
        l
    }

    #[test]
    fn agrees_with_dense_jacobi_on_geometric_graphs() {
        let mut state = 0x0DDB_1A5E_5BAD_5EED_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1_u64 << 53) as f64
        };
        let mut connected = 0;
        for trial in 0..12 {
            let n = 60 + 10 * trial;
            let side = 100.0;
            let range = [25.0, 30.0, 40.0][trial % 3];
            let p: Vec<[f64; 2]> = (0..n).map(|_| [side * next(), side * next()]).collect();
            let mut edges = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    let d = ((p[i][0] - p[j][0]).powi(2) + (p[i][1] - p[j][1]).powi(2)).sqrt();
                    if d < range {
                        edges.push((i as u32, j as u32));
                    }
                }
            }
            let g = Graph::from_edges(n, &edges);
            let dense = jacobi_eigenvalues(dense_laplacian(&g));
            let got = algebraic_connectivity(&g);
            if g.components().count > 1 {
                assert_eq!(got, 0.0);
                continue;
            }
            connected += 1;
            assert!(
                (got - dense[1]).abs() <= 1e-9,
                "trial {trial}: lanczos {got:e}, jacobi {:e}",
                dense[1]
            );
        }
        assert!(connected >= 8, "only {connected} connected graphs tried");
    }

    #[test]
    fn steps_taken() {
        // K_n's complement of ones is one eigenspace: a single step.
        assert_eq!(lanczos_lambda_2(&complete(30)).1, 1);
        // A star has two distinct eigenvalues there: two steps.
        assert_eq!(lanczos_lambda_2(&star(30)).1, 2);
        // A long path needs (nearly) the whole space.
        assert!(lanczos_lambda_2(&path(100)).1 <= 99);
    }

    #[test]
    fn same_bits_every_run() {
        let g = ring(57);
        let a = algebraic_connectivity(&g);
        let b = algebraic_connectivity(&g);
        assert_eq!(a.to_bits(), b.to_bits());
    }

    #[test]
    fn bisection_finds_smallest_of_a_known_tridiagonal() {
        // The path Laplacian's inner block tridiag(-1, 2, -1) of size 6 has eigenvalues
        // 2 - 2 cos(j pi / 7).
        let alphas = [2.0; 6];
        let betas = [-1.0; 5];
        let want = 2.0 - 2.0 * (PI / 7.0).cos();
        let got = smallest_eigenvalue(&alphas, &betas);
        assert!((got - want).abs() <= 1e-14, "{got} vs {want}");
        // Its eigenvector is sin(j i pi / 7); the last component of the unit one.
        let norm: f64 = (1..=6)
            .map(|i| (i as f64 * PI / 7.0).sin().powi(2))
            .sum::<f64>()
            .sqrt();
        let want_last = (6.0 * PI / 7.0).sin() / norm;
        let got_last = last_eigenvector_component(&alphas, &betas, got);
        assert!(
            (got_last - want_last).abs() <= 1e-10,
            "{got_last} vs {want_last}"
        );
    }
}
