//! The flight controller: a cascade of small loops, each with `update` and `reset`.
//!
//! ```text
//! altitude ─▶ vz ┐
//!                ├─ velocity ─▶ tilt + thrust ─┐
//! vx, vy ────────┘                             ├─ attitude ─▶ body rates ─▶ rate ─▶ mixer
//! heading ─▶ yaw rate ─────────────────────────┘
//! ```
//!
//! The five control modes of the paper enter the cascade at different depths
//! ([`Setpoint`]). Loops output accelerations (m/s², rad/s²) rather than forces, so one set
//! of gains flies both presets; mass and inertia turn them into newtons at the end.

mod altitude;
mod attitude;
mod cascade;
mod heading;
mod mixer;
mod pid;
mod rate;
mod setpoint;
mod state;
mod velocity;

pub use altitude::{AltitudeController, AltitudeParams};
pub use attitude::{AttitudeController, AttitudeParams};
pub use cascade::{ControlOutput, ControllerParams, FlightController};
pub use heading::{HeadingController, HeadingParams};
pub use mixer::{Mixer, MixerOutput};
pub use pid::{Pid, PidParams, PidTerms};
pub use rate::{RateController, RateParams};
pub use setpoint::{ControlMode, Setpoint};
pub use state::{Truth, VehicleState, euler_zyx};
pub use velocity::{VelocityController, VelocityParams};

#[cfg(test)]
mod closed_loop_tests;
