//! Roll/pitch attitude loop: angle error to Euler angle rates.

/// Gains and limits of the attitude loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeParams {
    /// Angle rate per angle of error, 1/s. With the rate loop inside, a step reaches 63 %
    /// in about 0.2 s.
    pub kp_1_s: f64,
    /// Largest commanded roll or pitch rate, rad/s.
    pub max_rate_rad_s: f64,
    /// Largest roll or pitch angle accepted as a setpoint, rad.
    pub max_tilt_rad: f64,
}

impl Default for AttitudeParams {
    fn default() -> Self {
        Self {
            kp_1_s: 6.0,
            max_rate_rad_s: 200f64.to_radians(),
            max_tilt_rad: 30f64.to_radians(),
        }
    }
}

/// The attitude loop.
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudeController {
    /// Gains and limits.
    pub params: AttitudeParams,
}

impl AttitudeController {
    /// An attitude loop with `params`.
    pub fn new(params: AttitudeParams) -> Self {
        Self { params }
    }

    /// Roll and pitch angle rates (rad/s) that drive (`roll_rad`, `pitch_rad`) to the
    /// setpoint, which is first clamped to the tilt limit.
    pub fn update(
        &mut self,
        roll_rad: f64,
        pitch_rad: f64,
        roll_sp_rad: f64,
        pitch_sp_rad: f64,
    ) -> (f64, f64) {
        let p = self.params;
        let roll_sp = roll_sp_rad.clamp(-p.max_tilt_rad, p.max_tilt_rad);
        let pitch_sp = pitch_sp_rad.clamp(-p.max_tilt_rad, p.max_tilt_rad);
        let rate = |error: f64| (p.kp_1_s * error).clamp(-p.max_rate_rad_s, p.max_rate_rad_s);
        (rate(roll_sp - roll_rad), rate(pitch_sp - pitch_rad))
    }

    /// Nothing to forget: the loop is proportional.
    pub fn reset(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setpoints_and_rates_are_limited() {
        let mut att = AttitudeController::new(AttitudeParams::default());
        let (r, p) = att.update(0.0, 0.0, 0.1, -0.1);
        assert!((r - 0.6).abs() < 1e-12 && (p + 0.6).abs() < 1e-12);
        // A 90° request is cut to the tilt limit before the error is taken.
        let (r, _) = att.update(0.6, 0.0, 1.57, 0.0);
        assert!(r < 0.0, "already beyond 30°: back towards the limit");
        let (r, _) = att.update(-1.0, 0.0, 1.0, 0.0);
        assert_eq!(r, AttitudeParams::default().max_rate_rad_s);
    }
}
