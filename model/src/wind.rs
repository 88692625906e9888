//! The wind of a mission (`[Wind]`): a mean wind that may change with height, Dryden
//! turbulence after MIL-F-8785C, and discrete 1 − cos gusts. The mission reader fills it in;
//! the world simulates it (`world_proc::wind`).

use serde::{Deserialize, Serialize};

/// One international knot, m/s.
pub const KNOT_M_S: f64 = 0.514_444;

/// The whole wind of a mission, in the mission file's units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindSpec {
    /// Mean wind speed at `reference_height_m`, m/s.
    pub speed_m_s: f64,
    /// Where the wind blows from, degrees clockwise from north (270: a west wind, blowing
    /// towards +x).
    pub from_deg: f64,
    /// Height at which `speed_m_s` holds, m above z = 0.
    pub reference_height_m: f64,
    /// How the mean speed changes with height.
    pub shear: Shear,
    /// Turbulence on top of the mean wind.
    pub turbulence: Turbulence,
    /// Discrete gusts, in the order written.
    pub gusts: Vec<Gust>,
}

impl Default for WindSpec {
    /// Calm air: no mean wind, no turbulence, no gusts; 10 m reference height (the height
    /// of meteorological wind measurements).
    fn default() -> Self {
        Self {
            speed_m_s: 0.0,
            from_deg: 0.0,
            reference_height_m: 10.0,
            shear: Shear::None,
            turbulence: Turbulence::None,
            gusts: Vec::new(),
        }
    }
}

/// Change of the mean wind speed with height h (m above z = 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Shear {
    /// The same speed at every height.
    None,
    /// U(h) = U_ref · (h / h_ref)^exponent (1/7 over open ground).
    PowerLaw {
        /// The exponent, dimensionless.
        exponent: f64,
    },
    /// U(h) = max(0, U_ref + gradient · (h − h_ref)).
    Linear {
        /// (m/s) per m.
        gradient_per_s: f64,
    },
}

/// Turbulence intensity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Turbulence {
    /// None: the mean wind and the gusts only.
    None,
    /// MIL-F-8785C low-altitude model, with the wind at 20 ft of its light (15 kt),
    /// moderate (30 kt) or severe (45 kt) intensity: σ_w = 0.1 W20, σ_u = σ_v =
    /// σ_w / (0.177 + 0.000823 h)^0.4 (h in ft).
    Light,
    /// See [`Turbulence::Light`].
    Moderate,
    /// See [`Turbulence::Light`].
    Severe,
    /// The same σ on all three axes, with the low-altitude scale lengths.
    Sigma {
        /// Standard deviation of each component, m/s.
        sigma_m_s: f64,
    },
}

impl Turbulence {
    /// The wind speed at 20 ft that sets a named intensity, m/s (MIL-F-8785C, 3.7.2.1).
    pub fn w20_m_s(&self) -> Option<f64> {
        match self {
            Turbulence::Light => Some(15.0 * KNOT_M_S),
            Turbulence::Moderate => Some(30.0 * KNOT_M_S),
            Turbulence::Severe => Some(45.0 * KNOT_M_S),
            Turbulence::None | Turbulence::Sigma { .. } => None,
        }
    }
}

/// A discrete gust: v(t) = A/2 · (1 − cos(2π (t − start) / duration)) while it lasts, from
/// a horizontal direction, the same for every UAV.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gust {
    /// When it begins, s of simulated time.
    pub start_s: f64,
    /// How long it lasts, s; it peaks halfway.
    pub duration_s: f64,
    /// Its peak speed A, m/s.
    pub amplitude_m_s: f64,
    /// Where it blows from, degrees clockwise from north.
    pub from_deg: f64,
}

impl Gust {
    /// Its speed at simulated time `t_s`, m/s.
    pub fn speed_m_s(&self, t_s: f64) -> f64 {
        let x = (t_s - self.start_s) / self.duration_s;
        if (0.0..=1.0).contains(&x) {
            0.5 * self.amplitude_m_s * (1.0 - (2.0 * core::f64::consts::PI * x).cos())
        } else {
            0.0
        }
    }
}

/// The unit vector, east and north, towards which a wind from `from_deg` (clockwise from
/// north) blows.
pub fn downwind(from_deg: f64) -> [f64; 2] {
    let r = from_deg.to_radians();
    [-r.sin(), -r.cos()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gust_rises_as_one_minus_cosine_peaks_halfway_and_ends() {
        let g = Gust {
            start_s: 10.0,
            duration_s: 4.0,
            amplitude_m_s: 6.0,
            from_deg: 0.0,
        };
        assert_eq!(g.speed_m_s(9.99), 0.0);
        assert!(g.speed_m_s(10.0).abs() < 1e-12);
        assert!(
            (g.speed_m_s(11.0) - 3.0).abs() < 1e-12,
            "a quarter: half the peak"
        );
        assert!((g.speed_m_s(12.0) - 6.0).abs() < 1e-12, "the peak, halfway");
        assert!((g.speed_m_s(13.0) - 3.0).abs() < 1e-12);
        assert!(g.speed_m_s(14.0).abs() < 1e-12);
        assert_eq!(g.speed_m_s(14.01), 0.0);
        // Symmetric, and smooth at both ends (zero slope).
        for k in 1..40 {
            let t = 10.0 + 0.1 * k as f64;
            assert!((g.speed_m_s(t) - g.speed_m_s(24.0 - t)).abs() < 1e-9);
        }
        let slope = (g.speed_m_s(10.001) - g.speed_m_s(10.0)) / 0.001;
        assert!(slope.abs() < 0.02, "{slope}");
    }

    #[test]
    fn a_west_wind_blows_east_and_a_north_wind_south() {
        let [e, n] = downwind(270.0);
        assert!((e - 1.0).abs() < 1e-12 && n.abs() < 1e-12);
        let [e, n] = downwind(0.0);
        assert!(e.abs() < 1e-12 && (n + 1.0).abs() < 1e-12);
    }

    #[test]
    fn named_intensities_follow_the_standard() {
        assert!((Turbulence::Moderate.w20_m_s().unwrap() - 15.433).abs() < 1e-3);
        assert_eq!(Turbulence::Sigma { sigma_m_s: 1.0 }.w20_m_s(), None);
    }
}
