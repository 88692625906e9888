//! Altitude loop: height error to a climb rate.

/// Gains and limits of the altitude loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AltitudeParams {
    /// Climb rate per metre of error, 1/s.
    pub kp_1_s: f64,
    /// Largest climb rate, m/s.
    pub max_climb_m_s: f64,
    /// Largest descent rate, m/s (positive).
    pub max_descent_m_s: f64,
}

impl Default for AltitudeParams {
    fn default() -> Self {
        Self {
            kp_1_s: 1.5,
            max_climb_m_s: 1.0,
            max_descent_m_s: 0.7,
        }
    }
}

/// The altitude loop.
#[derive(Debug, Clone, PartialEq)]
pub struct AltitudeController {
    /// Gains and limits.
    pub params: AltitudeParams,
}

impl AltitudeController {
    /// An altitude loop with `params`.
    pub fn new(params: AltitudeParams) -> Self {
        Self { params }
    }

    /// Climb rate (m/s) towards `altitude_sp_m`.
    pub fn update(&mut self, altitude_m: f64, altitude_sp_m: f64) -> f64 {
        let p = self.params;
        (p.kp_1_s * (altitude_sp_m - altitude_m)).clamp(-p.max_descent_m_s, p.max_climb_m_s)
    }

    /// Nothing to forget: the loop is proportional.
    pub fn reset(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn climb_and_descent_are_limited() {
        let mut alt = AltitudeController::new(AltitudeParams::default());
        assert_eq!(alt.update(0.0, 10.0), 1.0);
        assert_eq!(alt.update(10.0, 0.0), -0.7);
        assert!((alt.update(1.0, 1.2) - 0.3).abs() < 1e-12);
    }
}
