//! What a behaviour asks the controller for: one of the paper's five control modes.

/// A setpoint, sent every tick. Horizontal speeds are in the yaw-aligned body frame
/// (x forward along the current heading, y left); yaw is radians counter-clockwise from east
/// (use [`model::frames::yaw_from_heading_deg`] for a compass heading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Setpoint {
    /// Straight to the mixer: `throttle` 0..1 of full thrust; `roll`, `pitch`, `yaw` -1..1
    /// of the manual torque authority (positive rolls right, pitches nose down, yaws left).
    Manual {
        /// Collective, 0..1.
        throttle: f64,
        /// Roll torque, -1..1.
        roll: f64,
        /// Pitch torque, -1..1.
        pitch: f64,
        /// Yaw torque, -1..1.
        yaw: f64,
    },
    /// Angles and collective (the paper's `UavAgent`).
    Attitude {
        /// Roll angle, rad (positive lowers the right side).
        roll_rad: f64,
        /// Pitch angle, rad (positive lowers the nose).
        pitch_rad: f64,
        /// Yaw angle, rad.
        yaw_rad: f64,
        /// Collective thrust, 0..1 of full thrust.
        thrust: f64,
    },
    /// Horizontal and vertical speed; the heading is held where the mode began.
    GroundSpeedAndVertSpeed {
        /// Forward speed, m/s.
        vx_m_s: f64,
        /// Leftward speed, m/s.
        vy_m_s: f64,
        /// Climb rate, m/s.
        vz_m_s: f64,
    },
    /// Horizontal speed and altitude; the heading is held where the mode began.
    GroundSpeedAndAltitude {
        /// Forward speed, m/s.
        vx_m_s: f64,
        /// Leftward speed, m/s.
        vy_m_s: f64,
        /// Altitude of the centre of mass above the ground (z = 0), m.
        altitude_m: f64,
    },
    /// Horizontal speed, altitude and heading (the paper's `AutonomousUavAgent`).
    GroundSpeedAltitudeAndHeading {
        /// Forward speed, m/s.
        vx_m_s: f64,
        /// Leftward speed, m/s.
        vy_m_s: f64,
        /// Altitude, m.
        altitude_m: f64,
        /// Yaw, rad.
        yaw_rad: f64,
    },
}

model::wire_enum! {
    /// The mode of a [`Setpoint`], as carried on the wire (`AgentCommand::mode`).
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum ControlMode: u32 {
        /// [`Setpoint::Manual`].
        Manual = 0,
        /// [`Setpoint::Attitude`].
        Attitude = 1,
        /// [`Setpoint::GroundSpeedAndVertSpeed`].
        GroundSpeedAndVertSpeed = 2,
        /// [`Setpoint::GroundSpeedAndAltitude`].
        GroundSpeedAndAltitude = 3,
        /// [`Setpoint::GroundSpeedAltitudeAndHeading`].
        GroundSpeedAltitudeAndHeading = 4,
    }
}

/// Roll and pitch at full stick in attitude mode when flown by hand, rad (30°).
pub const MANUAL_MAX_TILT_RAD: f64 = core::f64::consts::FRAC_PI_6;
/// Yaw offset at full stick in attitude mode when flown by hand, rad (45°): the UAV turns
/// towards it, so the stick acts as a yaw rate.
pub const MANUAL_YAW_LEAD_RAD: f64 = core::f64::consts::FRAC_PI_4;

impl Setpoint {
    /// The setpoint of a UAV flown by hand (`BodyState::manual_mode` and `manual_axes`: roll,
    /// pitch, yaw −1..1, throttle 0..1) at `yaw_rad`; `None` when it is not.
    pub fn from_manual(mode: u8, axes: [f32; 4], yaw_rad: f64) -> Option<Self> {
        let [roll, pitch, yaw, throttle] = axes.map(|a| f64::from(a).clamp(-1.0, 1.0));
        let throttle = throttle.clamp(0.0, 1.0);
        match protocol::control::ManualMode::from_wire(mode) {
            protocol::control::ManualMode::Release => None,
            protocol::control::ManualMode::Manual => Some(Self::Manual {
                throttle,
                roll,
                pitch,
                yaw,
            }),
            protocol::control::ManualMode::Attitude => Some(Self::Attitude {
                roll_rad: roll * MANUAL_MAX_TILT_RAD,
                pitch_rad: pitch * MANUAL_MAX_TILT_RAD,
                yaw_rad: yaw_rad + yaw * MANUAL_YAW_LEAD_RAD,
                thrust: throttle,
            }),
        }
    }

    /// The setpoint's mode.
    pub fn mode(&self) -> ControlMode {
        match self {
            Self::Manual { .. } => ControlMode::Manual,
            Self::Attitude { .. } => ControlMode::Attitude,
            Self::GroundSpeedAndVertSpeed { .. } => ControlMode::GroundSpeedAndVertSpeed,
            Self::GroundSpeedAndAltitude { .. } => ControlMode::GroundSpeedAndAltitude,
            Self::GroundSpeedAltitudeAndHeading { .. } => {
                ControlMode::GroundSpeedAltitudeAndHeading
            }
        }
    }

    /// The four values, in declaration order, for logging.
    pub fn values(&self) -> [f64; 4] {
        match *self {
            Self::Manual {
                throttle,
                roll,
                pitch,
                yaw,
            } => [throttle, roll, pitch, yaw],
            Self::Attitude {
                roll_rad,
                pitch_rad,
                yaw_rad,
                thrust,
            } => [roll_rad, pitch_rad, yaw_rad, thrust],
            Self::GroundSpeedAndVertSpeed {
                vx_m_s,
                vy_m_s,
                vz_m_s,
            } => [vx_m_s, vy_m_s, vz_m_s, 0.0],
            Self::GroundSpeedAndAltitude {
                vx_m_s,
                vy_m_s,
                altitude_m,
            } => [vx_m_s, vy_m_s, altitude_m, 0.0],
            Self::GroundSpeedAltitudeAndHeading {
                vx_m_s,
                vy_m_s,
                altitude_m,
                yaw_rad,
            } => [vx_m_s, vy_m_s, altitude_m, yaw_rad],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manual_input_maps_to_the_manual_and_attitude_modes_and_release_to_none() {
        assert_eq!(Setpoint::from_manual(0, [1.0; 4], 0.0), None);
        assert_eq!(
            Setpoint::from_manual(1, [0.5, -2.0, 0.0, 1.5], 0.0),
            Some(Setpoint::Manual {
                throttle: 1.0,
                roll: 0.5,
                pitch: -1.0,
                yaw: 0.0
            }),
            "axes are clamped"
        );
        let Some(Setpoint::Attitude {
            roll_rad,
            pitch_rad,
            yaw_rad,
            thrust,
        }) = Setpoint::from_manual(2, [1.0, 0.0, -1.0, 0.4], 1.0)
        else {
            panic!("attitude expected");
        };
        assert!((roll_rad - MANUAL_MAX_TILT_RAD).abs() < 1e-12);
        assert_eq!(pitch_rad, 0.0);
        assert!((yaw_rad - (1.0 - MANUAL_YAW_LEAD_RAD)).abs() < 1e-12);
        assert!((thrust - 0.4).abs() < 1e-6);
        // An unknown mode byte never flies the UAV.
        assert_eq!(Setpoint::from_manual(9, [1.0; 4], 0.0), None);
    }
}
