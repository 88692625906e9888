//! The behaviour interfaces: what a user writes to make a UAV, or the base station, do
//! something.
//!
//! A UAV's [`Behaviour`] sees only its own UAV (the state its sensors give), the tick and the
//! simulated time, a seeded random stream, its own entry of the mission, its radio and its
//! camera. It never sees the world. Each tick it returns a [`Setpoint`] in one of the five control modes; the
//! flight controller does the rest.
//!
//! The base station has no body: its [`Station`] sees the same but for the state (it stays
//! at its fixed position) and returns nothing; it acts through its radio.

use crate::camera::Camera;
use crate::control::{Setpoint, VehicleState};
use crate::radio::Radio;
use glam::DVec3;
use model::coverage::Area;
use model::coverage::CameraSpec;
use model::mission::AgentSpec;
use model::rng::Rng;

/// Everything a UAV's behaviour may look at during one tick.
pub struct Context<'a> {
    /// The tick being computed.
    pub tick: u64,
    /// Simulated time of the tick, s.
    pub sim_time_s: f64,
    /// The UAV's own state: the estimator's, fused from its sensors; the exact state when
    /// the mission gives it `ideal` sensors.
    pub state: &'a VehicleState,
    /// This tick's raw sensor readings; `None` with `ideal` sensors.
    pub sensors: Option<&'a crate::sensors::SensorReadings>,
    /// This agent's random stream, seeded from (mission seed, agent id).
    pub rng: &'a mut Rng,
    /// This agent's entry of the mission: id, start pose, parameters.
    pub agent: &'a AgentSpec,
    /// This agent's radio: this tick's inbox, and sending.
    pub radio: &'a mut Radio,
    /// The mission's areas to explore.
    pub areas: &'a [Area],
    /// The UAV's downward camera (every UAV has one): `take_picture`, and the mission's
    /// `spec`.
    pub camera: &'a mut Camera,
}

/// Everything the base station's behaviour may look at during one tick.
pub struct StationContext<'a> {
    /// The tick being computed.
    pub tick: u64,
    /// Simulated time of the tick, s.
    pub sim_time_s: f64,
    /// Where the base station stands (it never moves), world frame, m.
    pub position_m: DVec3,
    /// This agent's random stream, seeded from (mission seed, agent id).
    pub rng: &'a mut Rng,
    /// The base station's entry of the mission, in the form of a UAV's: id, position,
    /// parameters.
    pub agent: &'a AgentSpec,
    /// The base station's radio: this tick's inbox, and sending (long range).
    pub radio: &'a mut Radio,
    /// The mission's areas to explore.
    pub areas: &'a [Area],
    /// The mission's camera (the UAVs').
    pub camera: CameraSpec,
}

/// Why a behaviour could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum BehaviourError {
    /// A parameter is missing or has the wrong kind.
    #[error("parameter '{name}': {problem}")]
    Param {
        /// The parameter.
        name: String,
        /// What is wrong.
        problem: String,
    },
    /// Anything else the behaviour reports.
    #[error("{0}")]
    Failed(String),
    /// The behaviour could not allocate memory (a Python `MemoryError`): the agent exits
    /// with [`protocol::attach::EXIT_OUT_OF_MEMORY`] and the world marks it `crashed` with
    /// cause `memory`.
    #[error("out of memory: {0}")]
    OutOfMemory(String),
}

/// A UAV behaviour, in the manner of ARGoS controllers: `init` once, `step` every tick,
/// `finish` at the end.
pub trait Behaviour {
    /// Called once, with the first state, before the first `step`.
    fn init(&mut self, _ctx: &mut Context<'_>) -> Result<(), BehaviourError> {
        Ok(())
    }

    /// The setpoint for this tick.
    fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint;

    /// What the runtime calls each step: [`Behaviour::step`], for a behaviour whose step
    /// cannot fail. One that can (a Python behaviour raises) overrides this; an error ends
    /// the agent, `crashed` with cause `software` and the error as its detail.
    fn try_step(&mut self, ctx: &mut Context<'_>) -> Result<Setpoint, BehaviourError> {
        Ok(self.step(ctx))
    }

    /// Called once when the run reaches its end (not when it is interrupted), with the last
    /// state; a place to log what the behaviour gathered.
    fn finish(&mut self, _ctx: &mut Context<'_>) {}
}

impl<B: Behaviour + ?Sized> Behaviour for Box<B> {
    fn init(&mut self, ctx: &mut Context<'_>) -> Result<(), BehaviourError> {
        (**self).init(ctx)
    }

    fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint {
        (**self).step(ctx)
    }

    fn try_step(&mut self, ctx: &mut Context<'_>) -> Result<Setpoint, BehaviourError> {
        (**self).try_step(ctx)
    }

    fn finish(&mut self, ctx: &mut Context<'_>) {
        (**self).finish(ctx)
    }
}

/// The base station's behaviour: `init` once, `step` every tick, `finish` at the end, like a
/// UAV's; it has no body to fly, so a step returns nothing.
pub trait Station {
    /// Called once, before the first `step`.
    fn init(&mut self, _ctx: &mut StationContext<'_>) -> Result<(), BehaviourError> {
        Ok(())
    }

    /// One tick: read the inbox, send.
    fn step(&mut self, ctx: &mut StationContext<'_>);

    /// What the runtime calls each step: [`Station::step`], for a behaviour whose step
    /// cannot fail; one that can overrides this (see [`Behaviour::try_step`]).
    fn try_step(&mut self, ctx: &mut StationContext<'_>) -> Result<(), BehaviourError> {
        self.step(ctx);
        Ok(())
    }

    /// Called once when the run reaches its end (not when it is interrupted); a place to log
    /// what the base station gathered.
    fn finish(&mut self, _ctx: &mut StationContext<'_>) {}
}

impl<S: Station + ?Sized> Station for Box<S> {
    fn init(&mut self, ctx: &mut StationContext<'_>) -> Result<(), BehaviourError> {
        (**self).init(ctx)
    }

    fn step(&mut self, ctx: &mut StationContext<'_>) {
        (**self).step(ctx)
    }

    fn try_step(&mut self, ctx: &mut StationContext<'_>) -> Result<(), BehaviourError> {
        (**self).try_step(ctx)
    }

    fn finish(&mut self, ctx: &mut StationContext<'_>) {
        (**self).finish(ctx)
    }
}

/// Writes one line to stderr in a single write, so that lines of agents that log at the same
/// moment do not interleave (Rust's stderr is unbuffered: `eprintln!` writes piece by piece).
pub fn log_line(line: &str) {
    use std::io::Write;
    let mut text = String::with_capacity(line.len() + 1);
    text.push_str(line);
    text.push('\n');
    // A log line that cannot be written is not worth failing the agent for.
    let _ = std::io::stderr().write_all(text.as_bytes());
}

/// A number parameter of `agent`, or an error that names it.
pub fn number_param(agent: &AgentSpec, name: &str) -> Result<f64, BehaviourError> {
    agent.number(name).ok_or_else(|| BehaviourError::Param {
        name: name.to_string(),
        problem: "expected a number".to_string(),
    })
}
