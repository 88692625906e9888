//! A user's own behaviour, built as its own agent executable against `agent_proc`.
//!
//! It climbs in a spiral: forward at `speed` while turning at `turnRate`, gaining `climb`
//! metres per second up to `ceiling`. A mission file selects it by path:
//!
//! ```ini
//! [UavAgents]
//! 1\behaviour=../target/release/spiral_agent
//! 1\speed=1.0
//! 1\turnRate=45
//! ```
//!
//! Keys the mission gives a user's executable arrive in its parameters, typed when they read
//! as a number, a boolean or a point list.

use agent_proc::{Behaviour, BehaviourError, Context, Setpoint};
use model::mission::AgentSpec;
use std::process::ExitCode;

/// Forward speed, turn rate and climb, each with a default.
struct Spiral {
    speed_m_s: f64,
    turn_rate_rad_s: f64,
    climb_m_s: f64,
    ceiling_m: f64,
    start: Option<(f64, f64, f64)>,
}

impl Spiral {
    fn new(agent: &AgentSpec) -> Result<Self, BehaviourError> {
        let number = |name: &str, default: f64| match agent.params.get(name) {
            None => Ok(default),
            Some(_) => agent.number(name).ok_or_else(|| BehaviourError::Param {
                name: name.to_string(),
                problem: "expected a number".to_string(),
            }),
        };
        Ok(Self {
            speed_m_s: number("speed", 1.0)?,
            turn_rate_rad_s: number("turnRate", 45.0)?.to_radians(),
            climb_m_s: number("climb", 0.2)?,
            ceiling_m: number("ceiling", 3.0)?,
            start: None,
        })
    }
}

impl Behaviour for Spiral {
    fn init(&mut self, ctx: &mut Context<'_>) -> Result<(), BehaviourError> {
        self.start = Some((ctx.sim_time_s, ctx.state.yaw_rad, ctx.state.position_m.z));
        Ok(())
    }

    fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint {
        let (t0, yaw0, z0) =
            *self
                .start
                .get_or_insert((ctx.sim_time_s, ctx.state.yaw_rad, ctx.state.position_m.z));
        let t = ctx.sim_time_s - t0;
        // Climb straight up to a metre first, then spiral.
        let altitude = (z0 + 1.0 + self.climb_m_s * t).min(self.ceiling_m);
        let flying = ctx.state.position_m.z > 0.8;
        Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: if flying { self.speed_m_s } else { 0.0 },
            vy_m_s: 0.0,
            altitude_m: altitude,
            yaw_rad: yaw0 + self.turn_rate_rad_s * t,
        }
    }
}

fn main() -> ExitCode {
    agent_proc::run(Spiral::new)
}
