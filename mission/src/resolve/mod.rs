//! From sections of entries to the resolved mission, with every default filled in.
//!
//! One module per section of the file (`docs/mission-files.md`); `keys` and `context` hold
//! the checks they share, `bounds` every number's range. The sections are read in a fixed
//! order, which decides the one refusal a file with several problems gets.

mod agents;
mod areas;
mod base_station;
mod behaviour;
pub mod bounds;
mod context;
mod faults;
mod global;
pub mod hosts;
mod keys;
mod obstacles;
mod phy;
mod radio;
mod sensors;
mod wind;
mod world;

use crate::MissionError;
use crate::document::{Document, Section};
use agents::UavDefaults;
use behaviour::Behaviours;
use context::Ctx;
use keys::Keys;
use model::mission::{BehaviourCatalog, FaultRates, Mission};
use std::path::Path;

/// Every section a mission may have, in the order a refusal lists them.
const SECTIONS: [&str; 10] = [
    "Global",
    "Behaviour",
    "UavAgents",
    "BaseStation",
    "World",
    "Obstacles",
    "AreasToExplore",
    "Wind",
    "Sensors",
    "Radio",
];

/// Resolves `doc`; relative paths are taken from `base_dir`, behaviours from `catalog`.
pub fn resolve(
    doc: &Document,
    base_dir: &Path,
    catalog: &dyn BehaviourCatalog,
) -> Result<Mission, MissionError> {
    let ctx = Ctx {
        file: &doc.file,
        base_dir,
        catalog,
    };
    refuse_unknown_sections(doc)?;
    let global = Keys::whole(required_section(
        doc,
        "Global",
        "missionType and the run's parameters (seed, duration, ...)",
    )?);
    global.refuse_unknown(&ctx, &global::KEYS)?;
    let run = global::run_params(&ctx, &global)?;
    let model = global::default_model(&ctx, &global)?;
    let uav_section = required_section(
        doc,
        "UavAgents",
        "an array of UAVs: size=N, then 1\\agentId=..., 1\\initialPos=@Point(x y), ...",
    )?;
    let defaults = UavDefaults {
        sensors: sensors::sensors(&ctx, doc.section("Sensors"))?,
        behaviour: global::default_behaviour(&global),
        model,
        fault_rates: faults::rates(&ctx, &global, FaultRates::default())?,
        behaviour_period_ticks: run.behaviour_period_ticks,
        control_period_ticks: run.control_period_ticks,
    };
    let mut behaviours = Behaviours::new(doc.section("Behaviour"));
    let (agents, own_hosts) = agents::uavs(&ctx, uav_section, &defaults, &mut behaviours)?;
    let host_list = hosts::host_list(&ctx, &global)?;
    let placement = hosts::placement(host_list.as_deref(), &own_hosts);
    let uavs = base_station::Uavs {
        agents: &agents,
        section: uav_section,
        behaviour_period_ticks: run.behaviour_period_ticks,
        control_period_ticks: run.control_period_ticks,
    };
    let base_station =
        base_station::base_station(&ctx, doc.section("BaseStation"), &uavs, &mut behaviours)?;
    behaviours.refuse_unused(&ctx)?;
    let mut radio = radio::radio_params(&ctx, &global)?;
    radio.propagation = phy::propagation(&ctx, doc.section("Radio"))?;
    let mut world = world::world(&ctx, doc.section("World"))?;
    world.obstacles = obstacles::obstacles(&ctx, doc.section("Obstacles"))?;
    let camera = global::camera(&ctx, &global)?;
    let faults = global::fault_params(&ctx, &global)?;
    let swarm_metrics = global::swarm_metrics(&ctx, &global)?;
    let mcap = global::mcap(&ctx, &global)?;
    let areas = areas::areas(&ctx, doc.section("AreasToExplore"), camera.cell_size_m)?;
    let wind = wind::wind(&ctx, doc.section("Wind"), run.duration_s)?;
    Ok(Mission {
        source: doc.file.clone(),
        mission_type: run.mission_type,
        auto_start: run.auto_start,
        seed: run.seed,
        duration_s: run.duration_s,
        watchdog_s: run.watchdog_s,
        startup_timeout_s: run.startup_timeout_s,
        sample_interval_s: run.sample_interval_s,
        agent_memory_limit_mb: run.agent_memory_limit_mb,
        gravity_m_s2: run.gravity_m_s2,
        radio,
        world,
        faults,
        camera,
        agents,
        base_station,
        areas,
        python: run.python,
        control_period_ticks: run.control_period_ticks,
        wind,
        swarm_metrics,
        mcap,
        placement,
    })
}

/// Refuses the first section that is none of [`SECTIONS`] (a typo, usually).
fn refuse_unknown_sections(doc: &Document) -> Result<(), MissionError> {
    let unknown = doc.sections.iter().find(|section| {
        !SECTIONS
            .iter()
            .any(|s| s.eq_ignore_ascii_case(&section.name))
    });
    match unknown {
        Some(section) => Err(MissionError::UnknownSection {
            file: doc.file.clone(),
            line: section.line,
            section: section.name.clone(),
            expected: SECTIONS.map(|s| format!("[{s}]")).join(", "),
        }),
        None => Ok(()),
    }
}

/// The section `name`, refused when absent as lacking `expected`.
fn required_section<'a>(
    doc: &'a Document,
    name: &str,
    expected: &str,
) -> Result<&'a Section, MissionError> {
    doc.section(name)
        .ok_or_else(|| MissionError::MissingSection {
            file: doc.file.clone(),
            section: name.into(),
            expected: expected.into(),
        })
}
