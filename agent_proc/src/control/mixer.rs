//! The mixer: collective thrust and body torques to four motor commands.
//!
//! For the quad-X of [`model::airframe`] the allocation matrix has orthogonal rows, so its
//! inverse is its transpose scaled row by row. When the request does not fit in 0..max
//! thrust, roll and pitch win over collective thrust, and yaw gets what is left, the way
//! PX4's mixer desaturates: a UAV that keeps its attitude can recover, one that keeps its
//! yaw cannot.

use model::airframe::{Airframe, MOTOR_SPIN};

/// Mixes thrust and torques for one airframe.
#[derive(Debug, Clone, PartialEq)]
pub struct Mixer {
    airframe: Airframe,
}

/// What the mixer produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MixerOutput {
    /// Normalised motor commands 0..1.
    pub motors: [f64; 4],
    /// True when the request had to be cut to fit.
    pub saturated: bool,
}

impl Mixer {
    /// A mixer for `airframe`.
    pub fn new(airframe: Airframe) -> Self {
        Self { airframe }
    }

    /// Largest roll or pitch torque the manual mode maps a full stick to, N m.
    pub fn manual_roll_pitch_torque_nm(&self) -> f64 {
        self.half_arm() * self.airframe.max_thrust_per_motor_n
    }

    /// Largest yaw torque the manual mode maps a full stick to, N m.
    pub fn manual_yaw_torque_nm(&self) -> f64 {
        self.airframe.yaw_torque_per_thrust_m * self.airframe.max_thrust_per_motor_n
    }

    fn half_arm(&self) -> f64 {
        self.airframe.arm_m * core::f64::consts::FRAC_1_SQRT_2
    }

    /// Motor commands for `thrust_n` (N, along body z) and `torque_nm` (N m, body x, y, z).
    pub fn mix(&self, thrust_n: f64, torque_nm: [f64; 3]) -> MixerOutput {
        let a = &self.airframe;
        let t_max = a.max_thrust_per_motor_n;
        let d2 = self.half_arm() * self.half_arm();
        let k = a.yaw_torque_per_thrust_m;
        let mut roll_pitch = [0.0; 4];
        let mut yaw = [0.0; 4];
        for (i, (rp, y)) in roll_pitch.iter_mut().zip(yaw.iter_mut()).enumerate() {
            let [x, yy] = a.motor_position_m(i);
            // Rows of the allocation: τx = Σ y_i T_i, τy = -Σ x_i T_i, τz = -Σ s_i k T_i.
            *rp = (torque_nm[0] * yy - torque_nm[1] * x) / (4.0 * d2);
            *y = -MOTOR_SPIN[i] * torque_nm[2] / (4.0 * k);
        }
        let mut saturated = false;
        let spread = |v: &[f64; 4]| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo, hi)
        };
        let (mut lo, mut hi) = spread(&roll_pitch);
        if hi - lo > t_max {
            let scale = t_max / (hi - lo);
            roll_pitch.iter_mut().for_each(|v| *v *= scale);
            (lo, hi) = spread(&roll_pitch);
            saturated = true;
        }
        let wanted = (thrust_n / 4.0).max(0.0);
        let base = wanted.clamp(-lo, t_max - hi);
        if (base - wanted).abs() > 1e-12 {
            saturated = true;
        }
        // The largest share of the yaw request that keeps every motor in range.
        let mut share: f64 = 1.0;
        for i in 0..4 {
            let room = if yaw[i] > 0.0 {
                (t_max - base - roll_pitch[i]) / yaw[i]
            } else if yaw[i] < 0.0 {
                (-base - roll_pitch[i]) / yaw[i]
            } else {
                1.0
            };
            share = share.min(room);
        }
        let share = share.clamp(0.0, 1.0);
        if share < 1.0 {
            saturated = true;
        }
        let mut motors = [0.0; 4];
        for i in 0..4 {
            let thrust = base + roll_pitch[i] + share * yaw[i];
            motors[i] = (thrust / t_max).clamp(0.0, 1.0);
        }
        MixerOutput { motors, saturated }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Thrust and torques the plant would produce from normalised commands.
    fn wrench(a: &Airframe, motors: [f64; 4]) -> (f64, [f64; 3]) {
        let mut t = 0.0;
        let mut tau = [0.0; 3];
        for (i, m) in motors.iter().enumerate() {
            let f = m * a.max_thrust_per_motor_n;
            let [x, y] = a.motor_position_m(i);
            t += f;
            tau[0] += y * f;
            tau[1] -= x * f;
            tau[2] -= MOTOR_SPIN[i] * a.yaw_torque_per_thrust_m * f;
        }
        (t, tau)
    }

    #[test]
    fn unsaturated_requests_are_met_exactly() {
        let a = Airframe::crazyflie();
        let mixer = Mixer::new(a);
        let request = (0.3, [1e-4, -2e-4, 5e-5]);
        let out = mixer.mix(request.0, request.1);
        assert!(!out.saturated);
        let (t, tau) = wrench(&a, out.motors);
        assert!((t - request.0).abs() < 1e-12);
        for j in 0..3 {
            assert!((tau[j] - request.1[j]).abs() < 1e-12, "{j}: {tau:?}");
        }
    }

    #[test]
    fn hover_is_four_equal_motors() {
        let a = Airframe::crazyflie();
        let out = Mixer::new(a).mix(a.weight_n(9.80665), [0.0; 3]);
        let expected = a.weight_n(9.80665) / 4.0 / a.max_thrust_per_motor_n;
        assert!(out.motors.iter().all(|m| (m - expected).abs() < 1e-12));
    }

    #[test]
    fn outputs_stay_in_range_and_roll_wins_over_yaw() {
        let a = Airframe::iris();
        let mixer = Mixer::new(a);
        let out = mixer.mix(a.max_total_thrust_n(), [2.0, 0.0, 5.0]);
        assert!(out.saturated);
        assert!(out.motors.iter().all(|m| (0.0..=1.0).contains(m)));
        let (_, tau) = wrench(&a, out.motors);
        assert!((tau[0] - 2.0).abs() < 1e-9, "roll kept: {tau:?}");
        assert!(tau[2] < 5.0, "yaw cut");
    }

    #[test]
    fn zero_thrust_still_gives_attitude_authority() {
        let a = Airframe::crazyflie();
        let out = Mixer::new(a).mix(0.0, [1e-3, 0.0, 0.0]);
        let (_, tau) = wrench(&a, out.motors);
        assert!((tau[0] - 1e-3).abs() < 1e-12);
        assert!(out.motors.iter().all(|m| (0.0..=1.0).contains(m)));
    }
}
