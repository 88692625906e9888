//! Velocity loop: speed error (yaw-aligned frame) to a demanded acceleration.

use super::pid::{Pid, PidParams};
use glam::DVec3;

/// Gains and limits of the velocity loop; outputs are m/s² per m/s of error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityParams {
    /// Forward and leftward speed. The output limit is set from the tilt limit.
    pub horizontal: PidParams,
    /// Climb rate.
    pub vertical: PidParams,
}

impl Default for VelocityParams {
    /// A 1 m/s step settles in about 1 s.
    fn default() -> Self {
        Self {
            horizontal: PidParams {
                kp: 3.0,
                ki: 1.0,
                kd: 0.0,
                integral_limit: 2.0,
                output_limit: 9.80665 * 30f64.to_radians().tan(),
            },
            vertical: PidParams {
                kp: 5.0,
                ki: 3.0,
                kd: 0.0,
                integral_limit: 3.0,
                output_limit: 6.0,
            },
        }
    }
}

/// The velocity loop.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityController {
    pids: [Pid; 3],
}

impl VelocityController {
    /// A velocity loop with `params`.
    pub fn new(params: VelocityParams) -> Self {
        Self {
            pids: [
                Pid::new(params.horizontal),
                Pid::new(params.horizontal),
                Pid::new(params.vertical),
            ],
        }
    }

    /// Acceleration (m/s², yaw-aligned frame, gravity not included) that drives `vel_m_s`
    /// to `vel_sp_m_s`.
    pub fn update(&mut self, vel_m_s: DVec3, vel_sp_m_s: DVec3, dt_s: f64) -> DVec3 {
        DVec3::new(
            self.pids[0].update(vel_m_s.x, vel_sp_m_s.x, dt_s),
            self.pids[1].update(vel_m_s.y, vel_sp_m_s.y, dt_s),
            self.pids[2].update(vel_m_s.z, vel_sp_m_s.z, dt_s),
        )
    }

    /// Clears the integrators.
    pub fn reset(&mut self) {
        self.pids.iter_mut().for_each(Pid::reset);
    }

    /// The loops (x, y, z), for logging.
    pub fn pids(&self) -> &[Pid; 3] {
        &self.pids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn horizontal_output_respects_the_tilt_limit() {
        let mut v = VelocityController::new(VelocityParams::default());
        let a = v.update(DVec3::ZERO, DVec3::new(100.0, -100.0, 0.0), 0.0025);
        let limit = VelocityParams::default().horizontal.output_limit;
        assert_eq!(a.x, limit);
        assert_eq!(a.y, -limit);
        v.reset();
        assert_eq!(v.pids()[0].terms().i, 0.0);
    }
}
