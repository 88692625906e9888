//! The behaviour interface: what a user writes to make a UAV do something.
//!
//! A behaviour sees only its own UAV (the state its sensors give), the tick and the
//! simulated time, a seeded random stream, and its own entry of the mission. It never sees
//! the world. Each tick it returns a [`Setpoint`] in one of the five control modes; the
//! flight controller does the rest.

use crate::control::{Setpoint, VehicleState};
use protocol::mission::AgentSpec;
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
}

/// A number parameter of `agent`, or an error that names it.
pub fn number_param(agent: &AgentSpec, name: &str) -> Result<f64, BehaviourError> {
    agent.number(name).ok_or_else(|| BehaviourError::Param {
        name: name.to_string(),
        problem: "expected a number".to_string(),
    })
}
