//! One UAV as its own OS process: the flight controller, the behaviour interface and the
//! agent runtime.
//!
//! A user's behaviour is a small binary built against this crate:
//!
//! ```no_run
//! use agent_proc::{Behaviour, Context, Setpoint};
//!
//! struct Climb;
//!
//! impl Behaviour for Climb {
//!     fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint {
//!         Setpoint::GroundSpeedAndVertSpeed { vx_m_s: 0.0, vy_m_s: 0.0, vz_m_s: 0.5 }
//!     }
//! }
//!
//! fn main() -> std::process::ExitCode {
//!     agent_proc::run(|_agent| Ok(Climb))
//! }
//! ```
//!
//! and a mission file names it by path: `1\behaviour=./target/release/climb`.
//!
//! The base station has no body: its behaviour is a [`Station`], whose step reads the inbox
//! and sends but returns nothing, and its executable's `main` calls [`run_station`]. An
//! executable the mission may name for UAVs and for the base station calls [`run_either`]
//! with both makers; the launch's role picks one.
//!
//! A UAV's camera ([`Camera`], `ctx.camera`) is a sensor the world simulates: a picture is
//! scored from the UAV's true pose once a picture report carrying its id
//! ([`Radio::report_to_base`]) reaches the base station.

pub mod behaviour;
pub mod behaviours;
pub mod camera;
pub mod control;
pub mod estimator;
pub mod radio;
pub mod runtime;
pub mod sensors;

pub use behaviour::{Behaviour, BehaviourError, Context, Station, StationContext};
pub use camera::Camera;
pub use control::{ControlMode, Setpoint, VehicleState};
pub use model::camera::{CameraError, PictureId, PictureReport};
pub use radio::{DecodeError, Message, Radio, Report, SendError};
pub use runtime::{run, run_builtin, run_either, run_station};
