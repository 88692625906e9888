//! Physical parameters of a quadrotor, shared by the world (the plant) and the agent (the
//! controller needs mass, arm and thrust limits to mix, as a real flight controller's
//! parameters do).
//!
//! Motor order and spin follow PX4's quad-X: 0 front-right (CCW), 1 rear-left (CCW),
//! 2 front-left (CW), 3 rear-right (CW), seen from above. Arms sit at ±45° from the body x
//! axis. A CCW propeller pushes the body clockwise: its reaction torque is `-k·T` about body z.

use serde::{Deserialize, Serialize};

/// Names of the built-in presets, default first.
pub const PRESETS: [&str; 2] = ["crazyflie", "iris"];

/// Spin direction of each motor seen from above: +1 counter-clockwise, -1 clockwise.
pub const MOTOR_SPIN: [f64; 4] = [1.0, 1.0, -1.0, -1.0];

/// Direction of each arm in the body frame (x forward, y left), as unit (x, y).
pub const ARM_DIRECTION: [[f64; 2]; 4] = [
    [
        core::f64::consts::FRAC_1_SQRT_2,
        -core::f64::consts::FRAC_1_SQRT_2,
    ],
    [
        -core::f64::consts::FRAC_1_SQRT_2,
        core::f64::consts::FRAC_1_SQRT_2,
    ],
    [
        core::f64::consts::FRAC_1_SQRT_2,
        core::f64::consts::FRAC_1_SQRT_2,
    ],
    [
        -core::f64::consts::FRAC_1_SQRT_2,
        -core::f64::consts::FRAC_1_SQRT_2,
    ],
];

/// A quadrotor's physical parameters, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Airframe {
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Distance from the centre of mass to each motor, m.
    pub arm_m: f64,
    /// Principal moments of inertia about body x, y, z, kg m².
    pub inertia_kg_m2: [f64; 3],
    /// Thrust of one motor at command 1.0, N.
    pub max_thrust_per_motor_n: f64,
    /// Reaction torque about body z per newton of thrust, m.
    pub yaw_torque_per_thrust_m: f64,
    /// First-order motor time constant while thrust rises, s.
    pub motor_tau_up_s: f64,
    /// First-order motor time constant while thrust falls, s.
    pub motor_tau_down_s: f64,
    /// Linear drag: force = -coefficient × velocity, N per m/s.
    pub linear_drag_n_per_m_s: f64,
    /// Rotational drag: torque = -coefficient × body rate, N m per rad/s.
    pub angular_drag_nm_per_rad_s: f64,
    /// Half extents of the frame's collision box (x, y, z), m.
    pub frame_half_extents_m: [f64; 3],
    /// Energy of a full battery, Wh.
    pub battery_capacity_wh: f64,
    /// Propeller radius, m (for the momentum-theory power of each motor).
    pub prop_radius_m: f64,
    /// Fraction of electrical power that becomes ideal induced power (motor, ESC and
    /// propeller losses together).
    pub power_efficiency: f64,
    /// Power drawn by everything but the motors, W.
    pub avionics_power_w: f64,
}

impl Default for Airframe {
    /// The Crazyflie 2.x, the default preset.
    fn default() -> Self {
        Self::crazyflie()
    }
}

impl Airframe {
    /// Bitcraze Crazyflie 2.x (gym-pybullet-drones `cf2x.urdf`, crazyflie-firmware
    /// `platform_defaults_cf2.h`): 27 g, thrust/weight about 2.25.
    pub fn crazyflie() -> Self {
        Self {
            mass_kg: 0.027,
            arm_m: 0.046,
            inertia_kg_m2: [1.4e-5, 1.4e-5, 2.17e-5],
            max_thrust_per_motor_n: 0.15,
            yaw_torque_per_thrust_m: 0.006,
            motor_tau_up_s: 0.03,
            motor_tau_down_s: 0.03,
            linear_drag_n_per_m_s: 0.01,
            angular_drag_nm_per_rad_s: 2.0e-6,
            frame_half_extents_m: [0.055, 0.055, 0.015],
            // 250 mAh at 3.7 V; about 8 minutes of hover, as the real one.
            battery_capacity_wh: 0.925,
            prop_radius_m: 0.0231,
            power_efficiency: 0.17,
            avionics_power_w: 0.5,
        }
    }

    /// 3DR Iris as in PX4 SITL (`iris.sdf`): 1.5 kg, thrust/weight about 1.9.
    pub fn iris() -> Self {
        Self {
            mass_kg: 1.5,
            arm_m: 0.25,
            inertia_kg_m2: [0.029, 0.029, 0.055],
            max_thrust_per_motor_n: 7.1,
            yaw_torque_per_thrust_m: 0.06,
            motor_tau_up_s: 0.0125,
            motor_tau_down_s: 0.025,
            linear_drag_n_per_m_s: 0.25,
            angular_drag_nm_per_rad_s: 0.003,
            frame_half_extents_m: [0.3, 0.3, 0.08],
            // 5100 mAh at 11.1 V; about 20 minutes of hover.
            battery_capacity_wh: 56.6,
            prop_radius_m: 0.127,
            power_efficiency: 0.5,
            avionics_power_w: 5.0,
        }
    }

    /// The preset named `name` (see [`PRESETS`]).
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "crazyflie" => Some(Self::crazyflie()),
            "iris" => Some(Self::iris()),
            _ => None,
        }
    }

    /// Position of motor `i` in the body frame (x, y), m.
    pub fn motor_position_m(&self, i: usize) -> [f64; 2] {
        [
            ARM_DIRECTION[i][0] * self.arm_m,
            ARM_DIRECTION[i][1] * self.arm_m,
        ]
    }

    /// Total thrust at full command, N.
    pub fn max_total_thrust_n(&self) -> f64 {
        4.0 * self.max_thrust_per_motor_n
    }

    /// Weight at standard gravity, N.
    pub fn weight_n(&self, gravity_m_s2: f64) -> f64 {
        self.mass_kg * gravity_m_s2
    }

    /// Electrical power drawn at these motor thrusts, W: momentum theory per motor
    /// (T^1.5 / sqrt(2 ρ A)) over the efficiency, plus the avionics.
    pub fn power_w(&self, thrust_n: [f64; 4]) -> f64 {
        const AIR_DENSITY_KG_M3: f64 = 1.225;
        let disc_m2 = core::f64::consts::PI * self.prop_radius_m * self.prop_radius_m;
        let per_thrust = 1.0 / ((2.0 * AIR_DENSITY_KG_M3 * disc_m2).sqrt() * self.power_efficiency);
        // T^1.5 as T·√T: a square root is one instruction, powf a library call.
        let induced: f64 = thrust_n
            .iter()
            .map(|t| {
                let t = t.max(0.0);
                t * t.sqrt()
            })
            .sum();
        induced * per_thrust + self.avionics_power_w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_can_hover_with_margin() {
        for name in PRESETS {
            let a = Airframe::preset(name).unwrap();
            let tw = a.max_total_thrust_n() / a.weight_n(9.80665);
            assert!(tw > 1.8 && tw < 2.4, "{name}: thrust/weight {tw}");
        }
        assert!(Airframe::preset("bumblebee").is_none());
    }

    #[test]
    fn hover_endurance_is_realistic() {
        for (a, minutes) in [
            (Airframe::crazyflie(), 6.0..10.0),
            (Airframe::iris(), 15.0..25.0),
        ] {
            let hover = a.weight_n(9.80665) / 4.0;
            let endurance_min = a.battery_capacity_wh / a.power_w([hover; 4]) * 60.0;
            assert!(minutes.contains(&endurance_min), "{endurance_min} min");
        }
    }

    #[test]
    fn motors_sit_on_the_x() {
        let a = Airframe::crazyflie();
        let [x, y] = a.motor_position_m(0);
        assert!(x > 0.0 && y < 0.0); // front right
        assert!(((x * x + y * y).sqrt() - a.arm_m).abs() < 1e-12);
        assert_eq!(MOTOR_SPIN.iter().sum::<f64>(), 0.0);
    }
}
