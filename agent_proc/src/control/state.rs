//! What the controller measures: the UAV's own body state.

use glam::{DQuat, DVec3};
use protocol::wire::BodyState;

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
    /// Active faults, `protocol::wire::fault_bits`.
    pub faults: u32,
}

impl VehicleState {
    /// The state from a world sample.
    pub fn from_body(body: &BodyState) -> Self {
        let [x, y, z, w] = body.world_from_body_xyzw;
        Self {
            battery_fraction: f64::from(body.battery_fraction),
            faults: body.faults,
            ..Self::new(
                DVec3::from_array(body.position_m),
                DVec3::from_array(body.vel_in_world_m_s),
                DQuat::from_xyzw(x, y, z, w).normalize(),
                DVec3::from_array(body.rate_in_body_rad_s),
            )
        }
    }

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
    fn yaw_frame_velocity() {
        let mut s = VehicleState::at_rest(DVec3::ZERO, core::f64::consts::FRAC_PI_2); // facing north
        s.vel_in_world_m_s = DVec3::new(0.0, 2.0, 0.0);
        let v = s.vel_in_yaw_frame_m_s();
        assert!((v.x - 2.0).abs() < 1e-12 && v.y.abs() < 1e-12);
    }
}
