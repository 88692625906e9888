//! `[BaseStation]`: the logical agent without a body, or the one a behaviour needs when the
//! mission names none.

use super::behaviour::{AgentBehaviour, Behaviours, Params, named_behaviour, typed_param};
use super::context::{At, Ctx};
use super::keys::Keys;
use crate::MissionError;
use crate::document::Section;
use crate::values;
use model::mission::{AgentSpec, BaseStationSpec, RunsOn};

/// Every key of the base station that is not a behaviour parameter.
const KEYS: [&str; 5] = [
    "agentId",
    "position",
    "height",
    "behaviour",
    "behaviourRate",
];

/// The base station's behaviour when `[BaseStation]` names none and the UAVs' behaviour does
/// not need one of its own kind.
const DEFAULT_BEHAVIOUR: &str = "logger";

/// The UAVs, as the base station's reader needs them: to keep ids unique across all agents
/// and to pick its default behaviour.
pub struct Uavs<'a> {
    /// The UAVs resolved.
    pub agents: &'a [AgentSpec],
    /// `[UavAgents]`, for the line of an id the base station takes again.
    pub section: &'a Section,
    /// `[Global] behaviourRate`, as ticks between steps: the base station's unless it says.
    pub behaviour_period_ticks: u32,
    /// `[Global] controlRate`, as ticks between barriers.
    pub control_period_ticks: u32,
}

/// The base station of `section`, or the default one when there is no section (`None` when
/// no UAV's behaviour needs one).
pub fn base_station(
    ctx: &Ctx,
    section: Option<&Section>,
    uavs: &Uavs,
    behaviours: &mut Behaviours,
) -> Result<Option<BaseStationSpec>, MissionError> {
    match section {
        Some(section) => written(ctx, &Keys::whole(section), uavs, behaviours).map(Some),
        None => Ok(default_base_station(ctx, uavs, behaviours)),
    }
}

/// The behaviour of the first UAV whose built-in behaviour needs a base station: the base
/// station then runs it too (it plays both parts).
fn uav_behaviour_needing_base(ctx: &Ctx, agents: &[AgentSpec]) -> Option<String> {
    agents
        .iter()
        .find(|a| a.executable.is_none() && ctx.catalog.needs_base_station(&a.behaviour))
        .map(|a| a.behaviour.clone())
}

/// The base station as `[BaseStation]` writes it.
fn written(
    ctx: &Ctx,
    keys: &Keys,
    uavs: &Uavs,
    behaviours: &mut Behaviours,
) -> Result<BaseStationSpec, MissionError> {
    let id = keys.read("agentId", 0, |at, v| ctx.id(at, v))?;
    refuse_uav_id(ctx, keys, uavs, id)?;
    let [x, y] = keys.required_point(ctx, "position", "the base station's position")?;
    let height = keys.read("height", 0.0, |at, v| ctx.height(at, v))?;
    let (name, behaviour) = match keys.get("behaviour") {
        Some(e) => (e.value.clone(), named_behaviour(ctx, keys.at(e), &e.value)?),
        None => {
            let at = At {
                section: &keys.section.name,
                key: "behaviour",
                line: keys.line,
            };
            let name = uav_behaviour_needing_base(ctx, uavs.agents)
                .unwrap_or_else(|| DEFAULT_BEHAVIOUR.to_string());
            let behaviour = named_behaviour(ctx, at, &name)?;
            (name, behaviour)
        }
    };
    let (params, executable) = behaviours.take(
        ctx,
        &AgentBehaviour {
            keys,
            core_keys: &KEYS,
            name: &name,
            behaviour: &behaviour,
            role: RunsOn::BaseStation,
        },
    )?;
    let behaviour_period_ticks =
        keys.read("behaviourRate", uavs.behaviour_period_ticks, |at, v| {
            let period = ctx.behaviour_period(at, v)?;
            ctx.behaviour_within_control(at, v, period, uavs.control_period_ticks)
        })?;
    Ok(BaseStationSpec {
        id,
        position_m: [x, y, height],
        behaviour: name,
        executable,
        params,
        behaviour_period_ticks,
    })
}

/// Refuses an id a UAV has, naming the line of the UAV's (ids are unique across agents).
fn refuse_uav_id(ctx: &Ctx, keys: &Keys, uavs: &Uavs, id: u32) -> Result<(), MissionError> {
    if !uavs.agents.iter().any(|a| a.id == id) {
        return Ok(());
    }
    let first_line = uavs
        .section
        .entries
        .iter()
        .find(|e| {
            e.key.to_lowercase().ends_with("\\agentid")
                && values::unsigned(&e.value) == Some(u64::from(id))
        })
        .map_or(uavs.section.line, |e| e.line);
    let at = At {
        section: &keys.section.name,
        key: "agentId",
        line: keys.get("agentId").map_or(keys.line, |e| e.line),
    };
    Err(ctx.duplicate_id(at, id, first_line))
}

/// The base station a behaviour needs when the mission names none: id 0 (or one above the
/// highest UAV id when 0 is taken) at the origin, running the same behaviour with the
/// `[Behaviour]` defaults (the paper's Listing 1 has no base station section).
fn default_base_station(
    ctx: &Ctx,
    uavs: &Uavs,
    behaviours: &Behaviours,
) -> Option<BaseStationSpec> {
    let agents = uavs.agents;
    let name = uav_behaviour_needing_base(ctx, agents)?;
    let params = default_params(ctx, &name, behaviours)?;
    let id = if agents.iter().any(|a| a.id == 0) {
        agents
            .iter()
            .map(|a| a.id)
            .max()
            .unwrap_or(0)
            .saturating_add(1)
    } else {
        0
    };
    Some(BaseStationSpec {
        id,
        position_m: [0.0; 3],
        behaviour: name,
        executable: None,
        params,
        behaviour_period_ticks: uavs.behaviour_period_ticks,
    })
}

/// The default base station's parameters: `[Behaviour]`'s, else the behaviour's defaults;
/// `None` when `name` is not a built-in.
fn default_params(ctx: &Ctx, name: &str, behaviours: &Behaviours) -> Option<Params> {
    let specs = ctx.catalog.params_of(name)?;
    let mut params = Params::new();
    for spec in specs {
        let written = behaviours
            .default_of(spec.name)
            .map(|(_, e)| e.value.as_str());
        let Some(text) = written.or(spec.default).filter(|t| !t.is_empty()) else {
            continue;
        };
        // Values were checked with the UAVs' (the same keys); a default always parses.
        let at = At {
            section: "Behaviour",
            key: spec.name,
            line: 0,
        };
        if let Ok(v) = typed_param(ctx, at, spec.kind, text) {
            params.insert(spec.name.to_string(), v);
        }
    }
    Some(params)
}
