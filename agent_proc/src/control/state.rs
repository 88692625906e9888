//! What the controller measures: the UAV's own body state.

use glam::{DMat3, DQuat, DVec3};
use model::wire::BodyState;

/// The UAV's own state as its sensors give it, SI units, world ENU and body FLU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Position of the centre of mass, world frame, m.
    pub position_m: DVec3,
    /// Velocity, world frame, m/s.
    pub vel_in_world_m_s: DVec3,
    /// Orientation `world_from_body`.
    pub world_from_body: DQuat,
    /// Angular velocity, body frame, rad/s.
    pub rate_in_body_rad_s: DVec3,
    /// Roll (about body x, positive lowers the right side), rad; ZYX Euler angles.
    pub roll_rad: f64,
    /// Pitch (about body y, positive lowers the nose), rad.
    pub pitch_rad: f64,
    /// Yaw (about world z, counter-clockwise from east), rad.
    pub yaw_rad: f64,
    /// Battery charge left, 0..1 (1 for the base station).
    pub battery_fraction: f64,
    /// Active faults, `model::wire::fault_bits`.
    pub faults: u32,
}

/// The UAV's true state as the world's sample gives it, without the Euler angles derived
/// from it: what the sensors of a UAV measure and its power board reports. A UAV with
/// sensors never needs the true angles (its controller flies on the estimate's), and
/// deriving them is two `atan2` and an `asin` a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Position of the centre of mass, world frame, m.
    pub position_m: DVec3,
    /// Velocity, world frame, m/s.
    pub vel_in_world_m_s: DVec3,
    /// Orientation `world_from_body`, normalised.
    pub world_from_body: DQuat,
    /// Angular velocity, body frame, rad/s.
    pub rate_in_body_rad_s: DVec3,
    /// Battery charge left, 0..1.
    pub battery_fraction: f64,
    /// Active faults, `model::wire::fault_bits`.
    pub faults: u32,
}

impl Truth {
    /// The truth of a world sample.
    pub fn from_body(body: &BodyState) -> Self {
        let [x, y, z, w] = body.world_from_body_xyzw;
        Self {
            position_m: DVec3::from_array(body.position_m),
            vel_in_world_m_s: DVec3::from_array(body.vel_in_world_m_s),
            world_from_body: DQuat::from_xyzw(x, y, z, w).normalize(),
            rate_in_body_rad_s: DVec3::from_array(body.rate_in_body_rad_s),
            battery_fraction: f64::from(body.battery_fraction),
            faults: body.faults,
        }
    }

    /// The exact state, Euler angles derived (what `ideal` sensors give).
    pub fn state(&self) -> VehicleState {
        VehicleState {
            battery_fraction: self.battery_fraction,
            faults: self.faults,
            ..VehicleState::new(
                self.position_m,
                self.vel_in_world_m_s,
                self.world_from_body,
                self.rate_in_body_rad_s,
            )
        }
    }
}

impl From<&VehicleState> for Truth {
    fn from(s: &VehicleState) -> Self {
        Self {
            position_m: s.position_m,
            vel_in_world_m_s: s.vel_in_world_m_s,
            world_from_body: s.world_from_body,
            rate_in_body_rad_s: s.rate_in_body_rad_s,
            battery_fraction: s.battery_fraction,
            faults: s.faults,
        }
    }
}

/// Yaw, pitch and roll (ZYX Euler angles, rad) of `world_from_body`: glam's
/// `to_euler(EulerRot::ZYX)` step for step, with the `libm` crate's `atan2` for glibc's
/// (they differ by an ulp at most). The estimator's state takes its angles from here: an
/// agent woken among a hundred meets glibc's `atan2` cold, and glam's three calls of it
/// cost it about 2000 CPU cycles a tick (counted by the time-stamp counter in a swarm of
/// 100 on two cores). The exact state keeps glam's, so that results without sensors stay
/// what they were.
pub fn euler_zyx(world_from_body: DQuat) -> (f64, f64, f64) {
    let m = DMat3::from_quat(world_from_body);
    let cos_pitch = (m.z_axis.z * m.z_axis.z + m.y_axis.z * m.y_axis.z).sqrt();
    let pitch = libm::atan2(-m.x_axis.z, cos_pitch);
    if cos_pitch > 16.0 * f64::EPSILON {
        let yaw = libm::atan2(m.x_axis.y, m.x_axis.x);
        let roll = libm::atan2(m.y_axis.z, m.z_axis.z);
        (yaw, pitch, roll)
    } else {
        // Pitched up or down by 90°: yaw and roll turn about the same axis; all in yaw.
        (libm::atan2(-m.y_axis.x, m.y_axis.y), pitch, 0.0)
    }
}

impl VehicleState {
    /// The state from its parts; Euler angles are derived.
    pub fn new(
        position_m: DVec3,
        vel_in_world_m_s: DVec3,
        world_from_body: DQuat,
        rate_in_body_rad_s: DVec3,
    ) -> Self {
        let (yaw, pitch, roll) = world_from_body.to_euler(glam::EulerRot::ZYX);
        Self {
            position_m,
            vel_in_world_m_s,
            world_from_body,
            rate_in_body_rad_s,
            roll_rad: roll,
            pitch_rad: pitch,
            yaw_rad: yaw,
            battery_fraction: 1.0,
            faults: 0,
        }
    }

    /// A UAV at rest at `position_m` with yaw `yaw_rad`.
    pub fn at_rest(position_m: DVec3, yaw_rad: f64) -> Self {
        Self::new(
            position_m,
            DVec3::ZERO,
            DQuat::from_rotation_z(yaw_rad),
            DVec3::ZERO,
        )
    }

    /// Velocity in the yaw-aligned frame (x forward along the heading, y left, z up), m/s.
    pub fn vel_in_yaw_frame_m_s(&self) -> DVec3 {
        DQuat::from_rotation_z(-self.yaw_rad) * self.vel_in_world_m_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_signs_follow_flu() {
        // Positive rotation about body y lowers the nose (x goes down).
        let q = DQuat::from_rotation_y(0.2);
        assert!((q * DVec3::X).z < 0.0);
        let s = VehicleState::new(DVec3::ZERO, DVec3::ZERO, q, DVec3::ZERO);
        assert!((s.pitch_rad - 0.2).abs() < 1e-12);
        let s = VehicleState::new(
            DVec3::ZERO,
            DVec3::ZERO,
            DQuat::from_rotation_x(0.1),
            DVec3::ZERO,
        );
        assert!((s.roll_rad - 0.1).abs() < 1e-12);
    }

    #[test]
    fn the_truth_of_a_sample_gives_the_state_of_the_sample() {
        let body = BodyState {
            position_m: [1.0, 2.0, 3.0],
            vel_in_world_m_s: [0.5, -0.5, 0.1],
            world_from_body_xyzw: [0.1, 0.0, 0.3, 0.9],
            rate_in_body_rad_s: [0.01, 0.02, 0.03],
            battery_fraction: 0.75,
            faults: 2,
            ..BodyState::default()
        };
        let truth = Truth::from_body(&body);
        let state = truth.state();
        assert!((truth.world_from_body.length() - 1.0).abs() < 1e-15);
        assert_eq!(state.world_from_body, truth.world_from_body);
        assert_eq!((state.battery_fraction, state.faults), (0.75, 2));
        let (yaw, pitch, roll) = truth.world_from_body.to_euler(glam::EulerRot::ZYX);
        assert_eq!(
            (state.yaw_rad, state.pitch_rad, state.roll_rad),
            (yaw, pitch, roll)
        );
        assert_eq!(Truth::from(&state), truth);
    }

    #[test]
    fn the_estimates_euler_angles_are_glams_within_an_ulp() {
        let mut rng = model::rng::Rng::for_stream(9, 9);
        let mut quats: Vec<DQuat> = (0..50_000)
            .map(|_| {
                DQuat::from_xyzw(rng.normal(), rng.normal(), rng.normal(), rng.normal()).normalize()
            })
            .collect();
        // Level, and at the poles of pitch where yaw and roll merge.
        quats.extend([
            DQuat::IDENTITY,
            DQuat::from_rotation_y(core::f64::consts::FRAC_PI_2),
            DQuat::from_rotation_z(0.7) * DQuat::from_rotation_y(-core::f64::consts::FRAC_PI_2),
            DQuat::from_rotation_z(-2.0) * DQuat::from_rotation_x(0.3),
        ]);
        for q in quats {
            let (yaw, pitch, roll) = q.to_euler(glam::EulerRot::ZYX);
            let (y, p, r) = euler_zyx(q);
            for (mine, glams) in [(y, yaw), (p, pitch), (r, roll)] {
                assert!(
                    (mine - glams).abs() <= 4.0 * f64::EPSILON,
                    "{q}: {mine} against {glams}"
                );
            }
        }
    }

    #[test]
    fn yaw_frame_velocity() {
        let mut s = VehicleState::at_rest(DVec3::ZERO, core::f64::consts::FRAC_PI_2); // facing north
        s.vel_in_world_m_s = DVec3::new(0.0, 2.0, 0.0);
        let v = s.vel_in_yaw_frame_m_s();
        assert!((v.x - 2.0).abs() < 1e-12 && v.y.abs() < 1e-12);
    }
}
