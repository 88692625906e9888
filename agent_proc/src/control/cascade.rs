//! The whole cascade: setpoint in, four motor commands out.

use super::altitude::{AltitudeController, AltitudeParams};
use super::attitude::{AttitudeController, AttitudeParams};
use super::heading::{HeadingController, HeadingParams};
use super::mixer::Mixer;
use super::rate::{RateController, RateParams};
use super::setpoint::{ControlMode, Setpoint};
use super::state::VehicleState;
use super::velocity::{VelocityController, VelocityParams};
use glam::DVec3;
use model::airframe::Airframe;

/// Parameters of every loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerParams {
    /// Body-rate loop.
    pub rate: RateParams,
    /// Roll/pitch loop and the tilt limit.
    pub attitude: AttitudeParams,
    /// Heading loop.
    pub heading: HeadingParams,
    /// Velocity loop.
    pub velocity: VelocityParams,
    /// Altitude loop.
    pub altitude: AltitudeParams,
}

/// What one controller step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Normalised motor commands 0..1, airframe motor order.
    pub motors: [f64; 4],
    /// The mode that produced them.
    pub mode: ControlMode,
    /// Collective thrust asked of the mixer, N.
    pub thrust_n: f64,
    /// Body torque asked of the mixer, N m.
    pub torque_nm: [f64; 3],
    /// True when the mixer had to cut the request.
    pub saturated: bool,
}

/// The flight controller of one UAV.
#[derive(Debug, Clone)]
pub struct FlightController {
    airframe: Airframe,
    gravity_m_s2: f64,
    mixer: Mixer,
    rate: RateController,
    attitude: AttitudeController,
    heading: HeadingController,
    velocity: VelocityController,
    altitude: AltitudeController,
    mode: Option<ControlMode>,
    /// Heading held by the modes that do not set one, rad.
    held_yaw_rad: f64,
    /// tan of the attitude loop's tilt limit, which is fixed at construction.
    tan_max_tilt: f64,
}

impl FlightController {
    /// A controller for `airframe` under `gravity_m_s2`.
    pub fn new(params: ControllerParams, airframe: Airframe, gravity_m_s2: f64) -> Self {
        let mut velocity = params.velocity;
        let tan_max_tilt = params.attitude.max_tilt_rad.tan();
        velocity.horizontal.output_limit = gravity_m_s2 * tan_max_tilt;
        Self {
            airframe,
            gravity_m_s2,
            mixer: Mixer::new(airframe),
            rate: RateController::new(params.rate, airframe.inertia_kg_m2),
            attitude: AttitudeController::new(params.attitude),
            heading: HeadingController::new(params.heading),
            velocity: VelocityController::new(velocity),
            altitude: AltitudeController::new(params.altitude),
            mode: None,
            held_yaw_rad: 0.0,
            tan_max_tilt,
        }
    }

    /// Forgets every integrator and the held heading.
    pub fn reset(&mut self) {
        self.rate.reset();
        self.attitude.reset();
        self.heading.reset();
        self.velocity.reset();
        self.altitude.reset();
        self.mode = None;
    }

    /// The rate loop, for logging its terms.
    pub fn rate_loop(&self) -> &RateController {
        &self.rate
    }

    /// The velocity loop, for logging its terms.
    pub fn velocity_loop(&self) -> &VelocityController {
        &self.velocity
    }

    /// One control step: motor commands for `state` and `setpoint` after `dt_s` seconds.
    pub fn update(
        &mut self,
        state: &VehicleState,
        setpoint: &Setpoint,
        dt_s: f64,
    ) -> ControlOutput {
        let mode = setpoint.mode();
        if self.mode != Some(mode) {
            // Integrators of another mode's loops would carry stale demands.
            self.reset();
            self.held_yaw_rad = state.yaw_rad;
            self.mode = Some(mode);
        }
        let (thrust_n, torque) = self.thrust_and_torque(state, setpoint, dt_s);
        let torque_nm = torque.to_array();
        let mixed = self.mixer.mix(thrust_n, torque_nm);
        ControlOutput {
            motors: mixed.motors,
            mode,
            thrust_n,
            torque_nm,
            saturated: mixed.saturated,
        }
    }

    /// What `setpoint` asks of the mixer, entering the cascade at its mode's depth:
    /// (collective thrust N, body torque N m).
    fn thrust_and_torque(
        &mut self,
        state: &VehicleState,
        setpoint: &Setpoint,
        dt_s: f64,
    ) -> (f64, DVec3) {
        let max_total = self.airframe.max_total_thrust_n();
        match *setpoint {
            Setpoint::Manual {
                throttle,
                roll,
                pitch,
                yaw,
            } => {
                let rp = self.mixer.manual_roll_pitch_torque_nm();
                let y = self.mixer.manual_yaw_torque_nm();
                (
                    throttle.clamp(0.0, 1.0) * max_total,
                    DVec3::new(
                        roll.clamp(-1.0, 1.0) * rp,
                        pitch.clamp(-1.0, 1.0) * rp,
                        yaw.clamp(-1.0, 1.0) * y,
                    ),
                )
            }
            Setpoint::Attitude {
                roll_rad,
                pitch_rad,
                yaw_rad,
                thrust,
            } => {
                let torque = self.attitude_to_torque(state, roll_rad, pitch_rad, yaw_rad, dt_s);
                (thrust.clamp(0.0, 1.0) * max_total, torque)
            }
            Setpoint::GroundSpeedAndVertSpeed {
                vx_m_s,
                vy_m_s,
                vz_m_s,
            } => self.velocity_to_torque(
                state,
                DVec3::new(vx_m_s, vy_m_s, vz_m_s),
                self.held_yaw_rad,
                dt_s,
            ),
            Setpoint::GroundSpeedAndAltitude {
                vx_m_s,
                vy_m_s,
                altitude_m,
            } => {
                let vz = self.altitude.update(state.position_m.z, altitude_m);
                self.velocity_to_torque(
                    state,
                    DVec3::new(vx_m_s, vy_m_s, vz),
                    self.held_yaw_rad,
                    dt_s,
                )
            }
            Setpoint::GroundSpeedAltitudeAndHeading {
                vx_m_s,
                vy_m_s,
                altitude_m,
                yaw_rad,
            } => {
                let vz = self.altitude.update(state.position_m.z, altitude_m);
                self.velocity_to_torque(state, DVec3::new(vx_m_s, vy_m_s, vz), yaw_rad, dt_s)
            }
        }
    }

    /// Attitude and heading loops, then the rate loop: body torque, N m.
    fn attitude_to_torque(
        &mut self,
        s: &VehicleState,
        roll_sp: f64,
        pitch_sp: f64,
        yaw_sp: f64,
        dt_s: f64,
    ) -> DVec3 {
        let (roll_dot, pitch_dot) =
            self.attitude
                .update(s.roll_rad, s.pitch_rad, roll_sp, pitch_sp);
        let yaw_dot = self.heading.update(s.yaw_rad, yaw_sp);
        // ZYX Euler angle rates to body rates.
        let (sr, cr) = s.roll_rad.sin_cos();
        let (sp, cp) = s.pitch_rad.sin_cos();
        let rate_sp = DVec3::new(
            roll_dot - sp * yaw_dot,
            cr * pitch_dot + sr * cp * yaw_dot,
            -sr * pitch_dot + cr * cp * yaw_dot,
        );
        self.rate.update(s.rate_in_body_rad_s, rate_sp, dt_s)
    }

    /// Velocity loop, tilt from acceleration, then attitude: (thrust N, torque N m).
    fn velocity_to_torque(
        &mut self,
        s: &VehicleState,
        vel_sp: DVec3,
        yaw_sp: f64,
        dt_s: f64,
    ) -> (f64, DVec3) {
        let accel = self.velocity.update(s.vel_in_yaw_frame_m_s(), vel_sp, dt_s);
        // Never ask for less than a tenth of g upwards: the UAV stays upright while it sinks.
        let up = (accel.z + self.gravity_m_s2).max(0.1 * self.gravity_m_s2);
        let mut horizontal = DVec3::new(accel.x, accel.y, 0.0);
        let limit = up * self.tan_max_tilt;
        if horizontal.length() > limit {
            horizontal *= limit / horizontal.length();
        }
        // Thrust along body z in the yaw frame is (sinθ cosφ, −sinφ, cosθ cosφ).
        let pitch_sp = horizontal.x.atan2(up);
        let roll_sp = (-horizontal.y * pitch_sp.cos()).atan2(up);
        let thrust_n = self.airframe.mass_kg * up / (roll_sp.cos() * pitch_sp.cos());
        let torque = self.attitude_to_torque(s, roll_sp, pitch_sp, yaw_sp, dt_s);
        (thrust_n, torque)
    }
}
