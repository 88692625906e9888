//! What a behaviour asks the controller for: one of the paper's five control modes.

/// A setpoint, sent every tick. Horizontal speeds are in the yaw-aligned body frame
/// (x forward along the current heading, y left); yaw is radians counter-clockwise from east
/// (use [`protocol::frames::yaw_from_heading_deg`] for a compass heading).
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

/// The mode of a [`Setpoint`], as carried on the wire (`AgentCommand::mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ControlMode {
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

impl Setpoint {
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
