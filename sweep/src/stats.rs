//! The statistics of one number over the runs of a combination: count, mean, sample
//! standard deviation, min, max, and a 95 % confidence interval of the mean (Student's t).

use serde::Serialize;

/// The statistics of a set of values; `std_dev` and the interval need two values or more.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Values.
    pub count: usize,
    /// Their mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub std_dev: Option<f64>,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
    /// Lower end of the 95 % confidence interval of the mean.
    pub ci95_low: Option<f64>,
    /// Upper end.
    pub ci95_high: Option<f64>,
}

impl Stats {
    /// The statistics of `values`; `None` when there are none.
    pub fn of(values: &[f64]) -> Option<Self> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        // Two passes, in order: the same values give the same bits.
        let mean = values.iter().sum::<f64>() / n as f64;
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (std_dev, ci95_low, ci95_high) = if n >= 2 {
            let variance =
                values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
            let std_dev = variance.sqrt();
            let half = t_975(n - 1) * std_dev / (n as f64).sqrt();
            (Some(std_dev), Some(mean - half), Some(mean + half))
        } else {
            (None, None, None)
        };
        Some(Self {
            count: n,
            mean,
            std_dev,
            min,
            max,
            ci95_low,
            ci95_high,
        })
    }
}

/// The 97.5 % quantile of Student's t with `df` degrees of freedom (df ≥ 1): a table to 30,
/// then the Cornish–Fisher expansion (within 1e-4 of the exact value from 30 on).
pub fn t_975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281, 2.2010,
        2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860, 2.0796, 2.0739,
        2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423,
    ];
    if (1..=30).contains(&df) {
        return TABLE[df - 1];
    }
    let nu = df.max(1) as f64;
    let z: f64 = 1.959_963_985;
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    let g1 = (z3 + z) / 4.0;
    let g2 = (5.0 * z5 + 16.0 * z3 + 3.0 * z) / 96.0;
    let g3 = (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / 384.0;
    z + g1 / nu + g2 / (nu * nu) + g3 / (nu * nu * nu)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        let s = Stats::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert_eq!((s.count, s.mean, s.min, s.max), (8, 5.0, 2.0, 9.0));
        let sd = s.std_dev.unwrap();
        assert!((sd - (32.0_f64 / 7.0).sqrt()).abs() < 1e-12);
        let half = 2.3646 * sd / 8.0_f64.sqrt();
        assert!((s.ci95_high.unwrap() - (5.0 + half)).abs() < 1e-12);
        assert!((s.ci95_low.unwrap() - (5.0 - half)).abs() < 1e-12);
    }

    #[test]
    fn one_value_has_no_spread_and_none_has_no_stats() {
        let s = Stats::of(&[3.5]).unwrap();
        assert_eq!(
            (s.count, s.mean, s.std_dev, s.ci95_low),
            (1, 3.5, None, None)
        );
        assert!(Stats::of(&[]).is_none());
    }

    #[test]
    fn t_quantiles_match_the_tables() {
        assert_eq!(t_975(1), 12.7062);
        assert_eq!(t_975(9), 2.2622);
        // Exact values: 2.0211 (40), 2.0003 (60), 1.9799 (120), 1.9600 (∞).
        for (df, exact) in [(31, 2.0395), (40, 2.0211), (60, 2.0003), (120, 1.9799)] {
            assert!((t_975(df) - exact).abs() < 1e-4, "{df}: {}", t_975(df));
        }
        assert!((t_975(1_000_000) - 1.96).abs() < 1e-4);
        assert!(t_975(30) > t_975(31));
    }
}
