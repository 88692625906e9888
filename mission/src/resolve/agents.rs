//! `[UavAgents]`: the array of UAVs, each with its start, airframe, behaviour and faults.

use super::behaviour::{AgentBehaviour, Behaviour, Behaviours, named_behaviour};
use super::context::Ctx;
use super::faults;
use super::global::DefaultBehaviour;
use super::keys::{Keys, UniqueIds, array};
use crate::MissionError;
use crate::document::Section;
use model::airframe::Airframe;
use model::mission::{AgentSpec, FaultRates, RunsOn};
use model::sensors::SensorSpec;

/// Every key of a UAV that is not a behaviour parameter.
const KEYS: [&str; 13] = [
    "agentId",
    "initialPos",
    "initialHeading",
    "initialAltitude",
    "behaviour",
    "model",
    "faultPropeller",
    "faultBattery",
    "faultSoftware",
    "faults",
    "behaviourRate",
    "sensors",
    "host",
];

/// What a UAV gets when its entry does not say: `[Global]`'s choices.
pub struct UavDefaults<'a> {
    /// `[Global] behaviour` or `missionType`, when written.
    pub behaviour: Option<DefaultBehaviour<'a>>,
    /// `[Global] model`'s name and airframe, when written (else the Crazyflie).
    pub model: Option<(String, Airframe)>,
    /// `[Global]`'s fault rates.
    pub fault_rates: FaultRates,
    /// `[Global] behaviourRate`, as ticks between steps.
    pub behaviour_period_ticks: u32,
    /// `[Global] controlRate`, as ticks between barriers.
    pub control_period_ticks: u32,
    /// `[Sensors]`: `None` is `ideal`.
    pub sensors: Option<SensorSpec>,
}

/// The UAVs in index order (a UAV's slot is its place here), each with the host its own
/// `N\host` names; `behaviours` records what each took from `[Behaviour]`.
pub fn uavs(
    ctx: &Ctx,
    section: &Section,
    defaults: &UavDefaults,
    behaviours: &mut Behaviours,
) -> Result<(Vec<AgentSpec>, Vec<Option<String>>), MissionError> {
    let mut seen = Seen::default();
    let items = array(ctx, section, "agentId", &KEYS)?;
    let mut agents = Vec::with_capacity(items.len());
    let mut hosts = Vec::with_capacity(items.len());
    for item in &items {
        agents.push(uav(ctx, item, defaults, &mut seen, behaviours)?);
        hosts.push(item.read("host", None, |at, v| {
            super::hosts::host_name(ctx, at, v).map(Some)
        })?);
    }
    Ok((agents, hosts))
}

/// What reading one UAV leaves for the next.
#[derive(Default)]
struct Seen {
    /// The ids taken so far.
    ids: UniqueIds,
    /// The default behaviour, once a UAV needed it.
    default_behaviour: Option<Behaviour>,
}

/// One UAV.
fn uav(
    ctx: &Ctx,
    item: &Keys,
    defaults: &UavDefaults,
    seen: &mut Seen,
    behaviours: &mut Behaviours,
) -> Result<AgentSpec, MissionError> {
    let id = seen
        .ids
        .claim_required(ctx, item, "agentId", "the agent's id (a whole number)")?;
    let [x, y] = item.required_point(ctx, "initialPos", "the start position")?;
    let heading = item.read("initialHeading", 0.0, |at, v| ctx.heading(at, v))?;
    let altitude = item.read("initialAltitude", 0.0, |at, v| ctx.height(at, v))?;
    let (model, airframe) = match (item.get("model"), &defaults.model) {
        (Some(e), _) => (e.value.clone(), ctx.model(item.at(e), &e.value)?),
        (None, Some(default)) => default.clone(),
        (None, None) => ("crazyflie".to_string(), Airframe::crazyflie()),
    };
    let (name, behaviour) = uav_behaviour(ctx, item, defaults, &mut seen.default_behaviour)?;
    let (params, executable) = behaviours.take(
        ctx,
        &AgentBehaviour {
            keys: item,
            core_keys: &KEYS,
            name: &name,
            behaviour: &behaviour,
            role: RunsOn::Uav,
        },
    )?;
    let fault_rates = faults::rates(ctx, item, defaults.fault_rates)?;
    let scheduled_faults = item.read("faults", Vec::new(), |at, v| faults::schedule(ctx, at, v))?;
    let behaviour_period_ticks =
        item.read("behaviourRate", defaults.behaviour_period_ticks, |at, v| {
            let period = ctx.behaviour_period(at, v)?;
            ctx.behaviour_within_control(at, v, period, defaults.control_period_ticks)
        })?;
    Ok(AgentSpec {
        id,
        initial_pos_m: [x, y, altitude],
        initial_heading_deg: heading,
        behaviour: name,
        executable,
        model,
        airframe,
        params,
        fault_rates,
        scheduled_faults,
        behaviour_period_ticks,
        // A preset named here is taken with its own figures: [Sensors]' figures describe
        // the hardware of the UAVs that use the section's preset.
        sensors: item.read("sensors", defaults.sensors.clone(), |at, v| {
            super::sensors::preset(ctx, at, v)
        })?,
    })
}

/// The UAV's behaviour: its own `i\behaviour`, else the default, resolved once (into
/// `resolved`) and only when a UAV needs it, so that an unused bad default is no error.
fn uav_behaviour(
    ctx: &Ctx,
    item: &Keys,
    defaults: &UavDefaults,
    resolved: &mut Option<Behaviour>,
) -> Result<(String, Behaviour), MissionError> {
    if let Some(e) = item.get("behaviour") {
        return Ok((e.value.clone(), named_behaviour(ctx, item.at(e), &e.value)?));
    }
    let default = defaults.behaviour.ok_or_else(|| {
        item.missing(
            ctx,
            "behaviour",
            "a behaviour here, or [Global] behaviour or missionType",
        )
    })?;
    let behaviour = match resolved {
        Some(b) => b.clone(),
        None => resolved
            .insert(named_behaviour(ctx, default.at, default.name())?)
            .clone(),
    };
    Ok((default.name().to_string(), behaviour))
}
