//! The behaviour interface: what a user writes to make a UAV do something.
//!
//! A behaviour sees only its own UAV (the state its sensors give), the tick and the
//! simulated time, a seeded random stream, and its own entry of the mission. It never sees
//! the world. Each tick it returns a [`Setpoint`] in one of the five control modes; the
//! flight controller does the rest.

use crate::control::{Setpoint, VehicleState};
use crate::radio::Radio;
use protocol::mission::{AgentRole, AgentSpec};
use protocol::rng::Rng;

/// Everything a behaviour may look at during one tick.
pub struct Context<'a> {
    /// The tick being computed.
    pub tick: u64,
    /// Simulated time of the tick, s.
    pub sim_time_s: f64,
    /// The UAV's own state.
    pub state: &'a VehicleState,
    /// This agent's random stream, seeded from (mission seed, agent id).
    pub rng: &'a mut Rng,
    /// This agent's entry of the mission: id, start pose, parameters.
    pub agent: &'a AgentSpec,
    /// A UAV, or the base station (which has no body: its state is its fixed position, and
    /// the setpoints it returns are not used).
    pub role: AgentRole,
    /// This agent's radio: this tick's inbox, and sending.
    pub radio: &'a mut Radio,
    /// The mission's areas to explore.
    pub areas: &'a [protocol::mission::Area],
    /// The mission's camera (every UAV has one).
    pub camera: protocol::coverage::CameraSpec,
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
}

/// A UAV behaviour, in the manner of ARGoS controllers: `init` once, `step` every tick,
/// `reset` to start over.
pub trait Behaviour {
    /// Called once, with the first state, before the first `step`.
    fn init(&mut self, _ctx: &mut Context<'_>) -> Result<(), BehaviourError> {
        Ok(())
    }

    /// The setpoint for this tick.
    fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint;

    /// Forget everything learnt since `init`; the next tick calls `init` again.
    fn reset(&mut self) {}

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

    fn reset(&mut self) {
        (**self).reset()
    }

    fn finish(&mut self, ctx: &mut Context<'_>) {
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
