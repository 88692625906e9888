//! Heading loop: yaw error (wrapped) to a yaw rate.

use model::frames::wrap_pi;

/// Gains and limits of the heading loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingParams {
    /// Yaw rate per yaw error, 1/s.
    pub kp_1_s: f64,
    /// Largest yaw rate, rad/s.
    pub max_yaw_rate_rad_s: f64,
}

impl Default for HeadingParams {
    fn default() -> Self {
        Self {
            kp_1_s: 3.0,
            max_yaw_rate_rad_s: 90f64.to_radians(),
        }
    }
}

/// The heading loop.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingController {
    /// Gains and limits.
    pub params: HeadingParams,
}

impl HeadingController {
    /// A heading loop with `params`.
    pub fn new(params: HeadingParams) -> Self {
        Self { params }
    }

    /// Yaw rate (rad/s) towards `yaw_sp_rad`, turning the short way round.
    pub fn update(&mut self, yaw_rad: f64, yaw_sp_rad: f64) -> f64 {
        let p = self.params;
        (p.kp_1_s * wrap_pi(yaw_sp_rad - yaw_rad))
            .clamp(-p.max_yaw_rate_rad_s, p.max_yaw_rate_rad_s)
    }

    /// Nothing to forget: the loop is proportional.
    pub fn reset(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turns_the_short_way() {
        let mut h = HeadingController::new(HeadingParams::default());
        // From 170° to -170°: 20° to the left, not 340° to the right.
        let rate = h.update(170f64.to_radians(), (-170f64).to_radians());
        assert!(rate > 0.0 && rate <= HeadingParams::default().max_yaw_rate_rad_s);
        assert!((h.update(0.0, 0.1) - 0.3).abs() < 1e-12);
    }
}
