//! The quadrotor plant apart from the rigid body: motors with a first-order lag, and the
//! force and torque they put on the frame.

use glam::DVec3;
use model::airframe::{Airframe, MOTOR_SPIN};

/// Four motors whose thrust follows the command with a first-order lag.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Motors {
    /// Thrust each motor produces now, N.
    pub thrust_n: [f64; 4],
    /// The lag's factors 1 − e^(−dt/τ) for rising and falling thrust, with the (dt, τ up,
    /// τ down) they were worked out for: the same every step, and eight exponentials a UAV
    /// a step were a tenth of the physics.
    lag: Option<([f64; 3], [f64; 2])>,
}

/// 1 − e^(−dt/τ): the share of the gap a first-order lag closes in one step.
fn lag_factor(dt_s: f64, tau_s: f64) -> f64 {
    if tau_s > 0.0 {
        1.0 - (-dt_s / tau_s).exp()
    } else {
        1.0
    }
}

impl Motors {
    /// Advances the motors by `dt_s` towards `command` (0..1 each, clipped), exactly for a
    /// command held constant over the step: T += (T_cmd − T)(1 − e^(−dt/τ)), with the
    /// airframe's rise or fall time constant.
    pub fn update(&mut self, command: [f64; 4], airframe: &Airframe, dt_s: f64) {
        let key = [dt_s, airframe.motor_tau_up_s, airframe.motor_tau_down_s];
        let [up, down] = match self.lag {
            Some((k, factors)) if k == key => factors,
            _ => {
                let factors = [lag_factor(dt_s, key[1]), lag_factor(dt_s, key[2])];
                self.lag = Some((key, factors));
                factors
            }
        };
        for (thrust, cmd) in self.thrust_n.iter_mut().zip(command) {
            let target = cmd.clamp(0.0, 1.0) * airframe.max_thrust_per_motor_n;
            let alpha = if target > *thrust { up } else { down };
            *thrust += (target - *thrust) * alpha;
        }
    }
}

/// Force and torque in the body frame from motor thrusts and the body rate.
///
/// Each motor pushes along body z at its arm tip and adds a reaction torque −s·k·T about
/// body z (s = +1 for a counter-clockwise propeller); rotational drag opposes the body rate.
/// Linear drag acts in the world frame and is added by the caller.
pub fn body_wrench(
    airframe: &Airframe,
    thrust_n: [f64; 4],
    rate_in_body_rad_s: DVec3,
) -> (DVec3, DVec3) {
    let mut force = DVec3::ZERO;
    let mut torque = DVec3::ZERO;
    for (i, thrust) in thrust_n.iter().enumerate() {
        let [x, y] = airframe.motor_position_m(i);
        let f = DVec3::new(0.0, 0.0, *thrust);
        force += f;
        torque += DVec3::new(x, y, 0.0).cross(f);
        torque.z -= MOTOR_SPIN[i] * airframe.yaw_torque_per_thrust_m * thrust;
    }
    torque -= airframe.angular_drag_nm_per_rad_s * rate_in_body_rad_s;
    (force, torque)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motor_lag_reaches_63_percent_after_one_time_constant() {
        let a = Airframe::crazyflie();
        let mut m = Motors::default();
        let dt = 0.0025;
        let steps = (a.motor_tau_up_s / dt).round() as usize;
        for _ in 0..steps {
            m.update([1.0; 4], &a, dt);
        }
        let fraction = m.thrust_n[0] / a.max_thrust_per_motor_n;
        assert!(
            (fraction - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
            "{fraction}"
        );
    }

    #[test]
    fn the_lag_follows_a_change_of_step_or_airframe() {
        let (cf, iris) = (Airframe::crazyflie(), Airframe::iris());
        let mut m = Motors::default();
        m.update([0.5; 4], &cf, 0.0025);
        // Each time the cached factors must give what motors without a cache work out.
        for (airframe, dt_s) in [(cf, 0.01), (iris, 0.01), (iris, 0.0025)] {
            let mut fresh = Motors {
                thrust_n: m.thrust_n,
                ..Default::default()
            };
            m.update([1.0; 4], &airframe, dt_s);
            fresh.update([1.0; 4], &airframe, dt_s);
            assert_eq!(m.thrust_n, fresh.thrust_n);
        }
    }

    #[test]
    fn iris_motors_fall_slower_than_they_rise() {
        let a = Airframe::iris();
        let mut up = Motors::default();
        up.update([1.0; 4], &a, 0.01);
        let mut down = Motors {
            thrust_n: [a.max_thrust_per_motor_n; 4],
            ..Default::default()
        };
        down.update([0.0; 4], &a, 0.01);
        let rose = up.thrust_n[0];
        let fell = a.max_thrust_per_motor_n - down.thrust_n[0];
        assert!(rose > fell);
    }

    #[test]
    fn commands_are_clipped() {
        let a = Airframe::crazyflie();
        let mut m = Motors::default();
        for _ in 0..10_000 {
            m.update([2.0, -1.0, 0.5, 1.0], &a, 0.0025);
        }
        assert!((m.thrust_n[0] - a.max_thrust_per_motor_n).abs() < 1e-9);
        assert!(m.thrust_n[1].abs() < 1e-9);
    }

    #[test]
    fn equal_thrust_gives_no_torque_and_spin_pairs_cancel() {
        let a = Airframe::crazyflie();
        let (f, t) = body_wrench(&a, [0.1; 4], DVec3::ZERO);
        assert!((f.z - 0.4).abs() < 1e-12);
        assert!(t.length() < 1e-15);
        // More thrust on the counter-clockwise pair (0, 1) yaws the body clockwise (−z).
        let (_, t) = body_wrench(&a, [0.2, 0.2, 0.1, 0.1], DVec3::ZERO);
        assert!(t.z < 0.0 && t.x.abs() < 1e-15 && t.y.abs() < 1e-15);
        // More thrust on the right (motors 0 and 3) rolls left: positive torque about x.
        let (_, t) = body_wrench(&a, [0.2, 0.1, 0.1, 0.2], DVec3::ZERO);
        assert!(
            t.x < 0.0,
            "right side up means rolling left, which is negative about x: {t}"
        );
    }
}
