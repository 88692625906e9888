//! `waypoints`: fly a list of points in order, then hold the last one (or start over).

use super::{Builtin, Create, velocity_towards};
use crate::behaviour::{Behaviour, BehaviourError, Context, number_param};
use crate::control::Setpoint;
use glam::DVec3;
use model::mission::{AgentSpec, ParamKind, ParamSpec};

pub(super) const BUILTIN: Builtin = Builtin {
    name: "waypoints",
    doc: "fly a list of waypoints in order, then hold the last one",
    needs_base_station: false,
    params: &[
        ParamSpec {
            name: "waypoints",
            kind: ParamKind::Points,
            default: None,
            doc: "the points to fly, 'x y z, x y z, ...' in world metres (z: altitude)",
        },
        ParamSpec {
            name: "speed",
            kind: ParamKind::PositiveNumber,
            default: Some("1.0"),
            doc: "horizontal cruise speed, m/s",
        },
        ParamSpec {
            name: "acceptRadius",
            kind: ParamKind::PositiveNumber,
            default: Some("0.2"),
            doc: "distance at which a waypoint counts as reached, m",
        },
        ParamSpec {
            name: "loop",
            kind: ParamKind::Bool,
            default: Some("false"),
            doc: "after the last waypoint, start over with the first",
        },
    ],
    create: Create::Uav(|agent| Ok(Box::new(Waypoints::new(agent)?))),
};

/// Flies its waypoints in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoints {
    points: Vec<DVec3>,
    speed_m_s: f64,
    accept_radius_m: f64,
    looping: bool,
    next: usize,
    yaw_rad: Option<f64>,
}

impl Waypoints {
    /// A waypoint behaviour from the agent's parameters.
    pub fn new(agent: &AgentSpec) -> Result<Self, BehaviourError> {
        let points = agent
            .points("waypoints")
            .ok_or_else(|| BehaviourError::Param {
                name: "waypoints".into(),
                problem: "expected points 'x y z, ...'".into(),
            })?
            .iter()
            .map(|p| DVec3::from_array(*p))
            .collect::<Vec<_>>();
        if points.is_empty() {
            return Err(BehaviourError::Param {
                name: "waypoints".into(),
                problem: "needs at least one point".into(),
            });
        }
        Ok(Self {
            points,
            speed_m_s: number_param(agent, "speed")?,
            accept_radius_m: number_param(agent, "acceptRadius")?,
            looping: agent.flag("loop").unwrap_or(false),
            next: 0,
            yaw_rad: None,
        })
    }

    /// Index of the waypoint being flown to.
    pub fn next_index(&self) -> usize {
        self.next
    }
}

impl Behaviour for Waypoints {
    fn init(&mut self, ctx: &mut Context<'_>) -> Result<(), BehaviourError> {
        self.yaw_rad = Some(ctx.state.yaw_rad);
        Ok(())
    }

    fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint {
        let last = self.points.len() - 1;
        let reached =
            (self.points[self.next] - ctx.state.position_m).length() < self.accept_radius_m;
        if reached && self.next < last {
            self.next += 1;
        } else if reached && self.looping {
            self.next = 0;
        }
        let target = self.points[self.next];
        let yaw = *self.yaw_rad.get_or_insert(ctx.state.yaw_rad);
        let v = velocity_towards(
            ctx.state.position_m,
            target,
            ctx.state.yaw_rad,
            self.speed_m_s,
        );
        Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: v.x,
            vy_m_s: v.y,
            altitude_m: target.z,
            yaw_rad: yaw,
        }
    }
}
