//! `FullAgentWithBaseStation`: the paper's case study. A flock of UAVs with downward cameras
//! photographs every cell of the areas to explore and gets the pictures to a base station.
//!
//! - Membership and leadership by heartbeats on the short-range channel: a member not heard
//!   for `heartbeatTimeout` has failed; the leader is the live member with the lowest id, so a
//!   new one takes over when it fails.
//! - The leader plans lawnmower lanes along each area's heading, as wide as the formation's
//!   swath (the camera footprint less `overlap`, times the members), over the cells still
//!   needed; followers keep their place across the lane.
//! - Every UAV takes a picture every camera interval ([`CameraSpec`]) through its camera
//!   ([`crate::Camera`]) and reports the ids to the base station over the long-range link,
//!   `uploadBatch` every `uploadInterval`, until acknowledged by id (retry after
//!   `retryTimeout`), with where it took them as the report's note. Pictures not yet
//!   acknowledged die with their UAV.
//! - Recovery: `recoveryDelay` after a member fails, the cells that only it photographed and
//!   the base station does not hold are needed again, and the flock goes back for them
//!   (`recovery=false` turns this off).
//! - The base station holds pictures, acknowledges them, and broadcasts which cells it holds
//!   every `confirmInterval`.
//!
//! [`CameraSpec`]: model::coverage::CameraSpec

mod base;
mod knowledge;
mod messages;
mod plan;
mod uav;

use super::{Builtin, Create};
use crate::behaviour::{Behaviour, BehaviourError, Context, Station, StationContext, number_param};
use crate::control::Setpoint;
use model::mission::{AgentSpec, ParamKind, ParamSpec};

pub(super) const BUILTIN: Builtin = Builtin {
    name: "FullAgentWithBaseStation",
    doc: "the paper's flock: scout the areas in formation, upload pictures to the base station, recover a failed member's",
    needs_base_station: true,
    params: &[
        ParamSpec {
            name: "altitude",
            kind: ParamKind::PositiveNumber,
            default: Some("10"),
            doc: "flight altitude, m",
        },
        ParamSpec {
            name: "speed",
            kind: ParamKind::PositiveNumber,
            default: Some("3"),
            doc: "speed along the lanes, m/s",
        },
        ParamSpec {
            name: "overlap",
            kind: ParamKind::Number,
            default: Some("0.2"),
            doc: "fraction of a camera footprint neighbours share, 0..0.9",
        },
        ParamSpec {
            name: "separation",
            kind: ParamKind::PositiveNumber,
            default: Some("1.5"),
            doc: "a member steers away from any other nearer than this, m",
        },
        ParamSpec {
            name: "heartbeatPeriod",
            kind: ParamKind::PositiveNumber,
            default: Some("0.2"),
            doc: "time between heartbeats, s",
        },
        ParamSpec {
            name: "heartbeatTimeout",
            kind: ParamKind::PositiveNumber,
            default: Some("1.5"),
            doc: "a member not heard for this long has failed, s",
        },
        ParamSpec {
            name: "uploadInterval",
            kind: ParamKind::PositiveNumber,
            default: Some("1"),
            doc: "time between two uploads of pictures to the base station, s (with uploadBatch: the link's picture throughput)",
        },
        ParamSpec {
            name: "uploadBatch",
            kind: ParamKind::PositiveNumber,
            default: Some("1"),
            doc: "pictures per upload",
        },
        ParamSpec {
            name: "retryTimeout",
            kind: ParamKind::PositiveNumber,
            default: Some("3"),
            doc: "an unacknowledged picture is sent again after this long, s",
        },
        ParamSpec {
            name: "recovery",
            kind: ParamKind::Bool,
            default: Some("true"),
            doc: "go back for the cells a failed member photographed but never delivered",
        },
        ParamSpec {
            name: "recoveryDelay",
            kind: ParamKind::PositiveNumber,
            default: Some("3"),
            doc: "time after a failure before its undelivered cells are needed again, s",
        },
        ParamSpec {
            name: "gatherTime",
            kind: ParamKind::PositiveNumber,
            default: Some("2"),
            doc: "time to hear every member before the first plan, s",
        },
        ParamSpec {
            name: "confirmInterval",
            kind: ParamKind::PositiveNumber,
            default: Some("2"),
            doc: "base station: time between broadcasts of the cells it holds, s",
        },
    ],
    create: Create::Both {
        uav: |agent| Ok(Box::new(FlockUav::new(agent)?)),
        station: |agent| Ok(Box::new(FlockStation::new(agent)?)),
    },
};

/// The behaviour's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    altitude_m: f64,
    speed_m_s: f64,
    overlap: f64,
    separation_m: f64,
    heartbeat_ticks: u64,
    heartbeat_timeout_ticks: u64,
    upload_ticks: u64,
    upload_batch: usize,
    retry_ticks: u64,
    recovery: bool,
    recovery_delay_ticks: u64,
    gather_ticks: u64,
    confirm_ticks: u64,
}

impl Params {
    fn from(agent: &AgentSpec) -> Result<Self, BehaviourError> {
        let ticks = |name: &str| number_param(agent, name).map(|s| model::ticks_in(s).max(1));
        let overlap = number_param(agent, "overlap")?;
        if !(0.0..=0.9).contains(&overlap) {
            return Err(BehaviourError::Param {
                name: "overlap".into(),
                problem: format!("expected 0 to 0.9, found {overlap}"),
            });
        }
        Ok(Self {
            altitude_m: number_param(agent, "altitude")?,
            speed_m_s: number_param(agent, "speed")?,
            overlap,
            separation_m: number_param(agent, "separation")?,
            heartbeat_ticks: ticks("heartbeatPeriod")?,
            heartbeat_timeout_ticks: ticks("heartbeatTimeout")?,
            upload_ticks: ticks("uploadInterval")?,
            upload_batch: number_param(agent, "uploadBatch")?.round().max(1.0) as usize,
            retry_ticks: ticks("retryTimeout")?,
            recovery: agent.flag("recovery").unwrap_or(true),
            recovery_delay_ticks: ticks("recoveryDelay")?,
            gather_ticks: ticks("gatherTime")?,
            confirm_ticks: ticks("confirmInterval")?,
        })
    }
}

/// The behaviour of a UAV: a flock member, made at the first step (from the first state).
pub struct FlockUav {
    params: Params,
    member: Option<uav::Member>,
}

impl FlockUav {
    /// A flock member from its parameters.
    pub fn new(agent: &AgentSpec) -> Result<Self, BehaviourError> {
        Ok(Self {
            params: Params::from(agent)?,
            member: None,
        })
    }
}

impl Behaviour for FlockUav {
    fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint {
        let params = self.params;
        self.member
            .get_or_insert_with(|| uav::Member::new(params, ctx))
            .step(ctx)
    }

    fn finish(&mut self, ctx: &mut Context<'_>) {
        if let Some(member) = &self.member {
            member.finish(ctx);
        }
    }
}

/// The behaviour of the base station: the flock's base, made at the first step.
pub struct FlockStation {
    params: Params,
    base: Option<base::Base>,
}

impl FlockStation {
    /// The flock's base station from its parameters.
    pub fn new(agent: &AgentSpec) -> Result<Self, BehaviourError> {
        Ok(Self {
            params: Params::from(agent)?,
            base: None,
        })
    }
}

impl Station for FlockStation {
    fn step(&mut self, ctx: &mut StationContext<'_>) {
        let params = self.params;
        self.base
            .get_or_insert_with(|| base::Base::new(params, ctx))
            .step(ctx);
    }

    fn finish(&mut self, ctx: &mut StationContext<'_>) {
        if let Some(base) = &self.base {
            base.finish(ctx);
        }
    }
}
