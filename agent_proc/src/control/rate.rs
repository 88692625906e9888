//! Body-rate loop: rate error to angular acceleration, then torque through the inertia.

use super::pid::{Pid, PidParams};
use glam::DVec3;

/// Gains of the rate loop; outputs are angular accelerations, rad/s² per rad/s of error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateParams {
    /// Roll and pitch (body x and y).
    pub roll_pitch: PidParams,
    /// Yaw (body z).
    pub yaw: PidParams,
}

impl Default for RateParams {
    /// Bandwidth about 20 rad/s: below the 33 rad/s of a 30 ms motor lag, so the loop stays
    /// damped (ζ ≈ 0.65) on the Crazyflie and the Iris alike.
    fn default() -> Self {
        Self {
            roll_pitch: PidParams {
                kp: 20.0,
                ki: 10.0,
                kd: 0.0,
                integral_limit: 20.0,
                output_limit: 1000.0,
            },
            yaw: PidParams {
                kp: 12.0,
                ki: 4.0,
                kd: 0.0,
                integral_limit: 10.0,
                output_limit: 500.0,
            },
        }
    }
}

/// The rate loop.
#[derive(Debug, Clone, PartialEq)]
pub struct RateController {
    pids: [Pid; 3],
    inertia_kg_m2: DVec3,
}

impl RateController {
    /// A rate loop for a body with principal inertia `inertia_kg_m2`.
    pub fn new(params: RateParams, inertia_kg_m2: [f64; 3]) -> Self {
        Self {
            pids: [
                Pid::new(params.roll_pitch),
                Pid::new(params.roll_pitch),
                Pid::new(params.yaw),
            ],
            inertia_kg_m2: DVec3::from_array(inertia_kg_m2),
        }
    }

    /// Body torque (N m) that drives `rate_in_body_rad_s` to `rate_setpoint_rad_s`.
    pub fn update(
        &mut self,
        rate_in_body_rad_s: DVec3,
        rate_setpoint_rad_s: DVec3,
        dt_s: f64,
    ) -> DVec3 {
        let measured = rate_in_body_rad_s.to_array();
        let setpoint = rate_setpoint_rad_s.to_array();
        let accel = DVec3::new(
            self.pids[0].update(measured[0], setpoint[0], dt_s),
            self.pids[1].update(measured[1], setpoint[1], dt_s),
            self.pids[2].update(measured[2], setpoint[2], dt_s),
        );
        // Euler's equation: τ = I α + ω × (I ω).
        let w = rate_in_body_rad_s;
        self.inertia_kg_m2 * accel + w.cross(self.inertia_kg_m2 * w)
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
    fn torque_is_inertia_times_demanded_acceleration() {
        let mut rate = RateController::new(RateParams::default(), [1.0, 2.0, 3.0]);
        let tau = rate.update(DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0), 0.0025);
        let kp = RateParams::default().roll_pitch.kp;
        let ki = RateParams::default().roll_pitch.ki;
        assert!((tau.x - (kp + ki * 0.0025)).abs() < 1e-9);
        assert_eq!((tau.y, tau.z), (0.0, 0.0));
    }

    #[test]
    fn integrator_is_limited() {
        let params = RateParams::default();
        let mut rate = RateController::new(params, [1.0; 3]);
        for _ in 0..100_000 {
            rate.update(DVec3::ZERO, DVec3::new(0.01, 0.0, 0.0), 0.0025);
        }
        assert!(rate.pids()[0].terms().i <= params.roll_pitch.integral_limit + 1e-12);
        rate.reset();
        assert_eq!(rate.pids()[0].terms().i, 0.0);
    }
}
