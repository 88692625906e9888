//! `hover`: take off to an altitude and hold position and heading there.

use super::{Builtin, Create, velocity_towards};
use crate::behaviour::{Behaviour, BehaviourError, Context, number_param};
use crate::control::Setpoint;
use glam::DVec3;
use model::mission::{AgentSpec, ParamKind, ParamSpec};

pub(super) const BUILTIN: Builtin = Builtin {
    name: "hover",
    doc: "take off to an altitude and hold position and heading there",
    needs_base_station: false,
    params: &[ParamSpec {
        name: "altitude",
        kind: ParamKind::PositiveNumber,
        default: Some("1.0"),
        doc: "hover altitude of the UAV's centre above the ground, m",
    }],
    create: Create::Uav(|agent| Ok(Box::new(Hover::new(agent)?))),
};

/// Takes off to `altitude` and holds the take-off point and heading.
#[derive(Debug, Clone, PartialEq)]
pub struct Hover {
    altitude_m: f64,
    hold: Option<(DVec3, f64)>,
}

impl Hover {
    /// A hover behaviour from the agent's parameters.
    pub fn new(agent: &AgentSpec) -> Result<Self, BehaviourError> {
        Ok(Self {
            altitude_m: number_param(agent, "altitude")?,
            hold: None,
        })
    }
}

impl Behaviour for Hover {
    fn init(&mut self, ctx: &mut Context<'_>) -> Result<(), BehaviourError> {
        let here = ctx.state.position_m;
        self.hold = Some((
            DVec3::new(here.x, here.y, self.altitude_m),
            ctx.state.yaw_rad,
        ));
        Ok(())
    }

    fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint {
        let (target, yaw) = *self
            .hold
            .get_or_insert((ctx.state.position_m, ctx.state.yaw_rad));
        let v = velocity_towards(ctx.state.position_m, target, ctx.state.yaw_rad, 1.0);
        Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: v.x,
            vy_m_s: v.y,
            altitude_m: target.z,
            yaw_rad: yaw,
        }
    }
}
