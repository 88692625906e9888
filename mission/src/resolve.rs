//! From sections of entries to the resolved mission, with every default filled in.

use crate::MissionError;
use crate::document::{Document, Entry, Section};
use crate::values;
use protocol::airframe::{Airframe, PRESETS};
use protocol::mission::{
    AgentSpec, Area, BaseStationSpec, BehaviourCatalog, FaultKind, FaultParams, FaultRates,
    Mission, ObstacleSpec, ParamKind, ParamSpec, ParamValue, RadioParams, RunsOn,
    STANDARD_GRAVITY_M_S2, ScheduledFault, WorldSpec,
};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

const SECTIONS: [&str; 7] = [
    "Global",
    "Behaviour",
    "UavAgents",
    "BaseStation",
    "World",
    "Obstacles",
    "AreasToExplore",
];
const WORLD_KEYS: [&str; 4] = ["terrain", "crashSpeed", "crashTilt", "uavModel"];
const OBSTACLE_KEYS: [&str; 5] = ["model", "position", "elevation", "heading", "scale"];
const BASE_KEYS: [&str; 4] = ["agentId", "position", "height", "behaviour"];
/// The base station's behaviour when `[BaseStation]` names none and the UAVs' behaviour does
/// not need one of its own kind.
const DEFAULT_BASE_BEHAVIOUR: &str = "logger";
const GLOBAL_KEYS: [&str; 26] = [
    "cameraFov",
    "cellSize",
    "pictureInterval",
    "pictureMinAltitude",
    "faultPropeller",
    "faultBattery",
    "faultSoftware",
    "batteryDrainFactor",
    "missionType",
    "autoStart",
    "seed",
    "duration",
    "behaviour",
    "model",
    "watchdog",
    "startupTimeout",
    "sampleInterval",
    "gravity",
    "radio",
    "shortRange",
    "shortLatency",
    "shortLoss",
    "longLatency",
    "longLoss",
    "maxFrameSize",
    "maxFramesPerTick",
];
const AGENT_KEYS: [&str; 10] = [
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
];
const AREA_KEYS: [&str; 4] = ["areaId", "rectCenter", "rectSize", "rectHeading"];

/// Builds errors that name the file.
struct Ctx<'a> {
    file: &'a str,
    base_dir: &'a Path,
    catalog: &'a dyn BehaviourCatalog,
}

/// Where a value came from, for error messages.
#[derive(Clone, Copy)]
struct At<'a> {
    section: &'a str,
    key: &'a str,
    line: usize,
}

impl<'a> At<'a> {
    fn of(section: &'a Section, entry: &'a Entry) -> Self {
        Self {
            section: &section.name,
            key: &entry.key,
            line: entry.line,
        }
    }
}

impl Ctx<'_> {
    fn invalid(&self, at: At, expected: &str, found: &str) -> MissionError {
        MissionError::InvalidValue {
            file: self.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            expected: expected.to_string(),
            found: found.to_string(),
        }
    }

    fn missing_key(&self, section: &str, line: usize, key: &str, expected: &str) -> MissionError {
        MissionError::MissingKey {
            file: self.file.to_string(),
            line,
            section: section.to_string(),
            key: key.to_string(),
            expected: expected.to_string(),
        }
    }

    fn unknown_key(&self, at: At, expected: &[&str]) -> MissionError {
        MissionError::UnknownKey {
            file: self.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            expected: expected.join(", "),
        }
    }

    fn number(&self, at: At, value: &str) -> Result<f64, MissionError> {
        values::number(value).ok_or_else(|| self.invalid(at, "a number", value))
    }

    fn positive(&self, at: At, value: &str, unit: &str) -> Result<f64, MissionError> {
        values::number(value)
            .filter(|v| *v > 0.0)
            .ok_or_else(|| self.invalid(at, &format!("a positive number of {unit}"), value))
    }

    fn id(&self, at: At, value: &str) -> Result<u32, MissionError> {
        values::unsigned(value)
            .and_then(|v| u32::try_from(v).ok())
            .ok_or_else(|| self.invalid(at, "a whole number from 0 to 4294967295", value))
    }

    fn model(&self, at: At, name: &str) -> Result<Airframe, MissionError> {
        Airframe::preset(name).ok_or_else(|| MissionError::UnknownModel {
            file: self.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            model: name.to_string(),
            known: PRESETS.join(", "),
        })
    }
}

/// A behaviour as the mission names it.
#[derive(Clone)]
enum Behaviour {
    Builtin(&'static [ParamSpec]),
    Executable(PathBuf),
}

/// Where the default behaviour comes from: `[Global] behaviour`, else `missionType`.
struct DefaultBehaviour<'a> {
    entry: Option<(&'a Section, &'a Entry)>,
    from_mission_type: bool,
}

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
    for section in &doc.sections {
        if !SECTIONS
            .iter()
            .any(|s| s.eq_ignore_ascii_case(&section.name))
        {
            return Err(MissionError::UnknownSection {
                file: doc.file.clone(),
                line: section.line,
                section: section.name.clone(),
                expected: SECTIONS.map(|s| format!("[{s}]")).join(", "),
            });
        }
    }
    let global = doc
        .section("Global")
        .ok_or_else(|| MissionError::MissingSection {
            file: doc.file.clone(),
            section: "Global".into(),
            expected: "missionType and the run's parameters (seed, duration, ...)".into(),
        })?;
    for entry in &global.entries {
        if !GLOBAL_KEYS
            .iter()
            .any(|k| k.eq_ignore_ascii_case(&entry.key))
        {
            return Err(ctx.unknown_key(At::of(global, entry), &GLOBAL_KEYS));
        }
    }
    let get = |key: &str| {
        global
            .get(key)
            .map(|e| (At::of(global, e), e.value.as_str()))
    };

    let mission_type = get("missionType")
        .map(|(_, v)| v.to_string())
        .unwrap_or_default();
    let auto_start = match get("autoStart") {
        Some((at, v)) => values::boolean(v).ok_or_else(|| ctx.invalid(at, "true or false", v))?,
        None => true,
    };
    let seed = match get("seed") {
        Some((at, v)) => values::unsigned(v)
            .ok_or_else(|| ctx.invalid(at, "a whole number from 0 to 18446744073709551615", v))?,
        None => 1,
    };
    let duration_s = match get("duration") {
        Some((at, v)) => ctx.positive(at, v, "seconds")?,
        None => 60.0,
    };
    let watchdog_s = match get("watchdog") {
        Some((at, v)) => ctx.positive(at, v, "seconds")?,
        None => 2.0,
    };
    let startup_timeout_s = match get("startupTimeout") {
        Some((at, v)) => ctx.positive(at, v, "seconds")?,
        None => 30.0,
    };
    let sample_interval_s = match get("sampleInterval") {
        Some((at, v)) => values::number(v)
            .filter(|x| *x >= protocol::TICK_S)
            .ok_or_else(|| {
                ctx.invalid(at, "a number of seconds of at least 0.0025 (one tick)", v)
            })?,
        None => 0.1,
    };
    let gravity_m_s2 = match get("gravity") {
        Some((at, v)) => values::number(v)
            .filter(|x| *x >= 0.0)
            .ok_or_else(|| ctx.invalid(at, "a non-negative acceleration in m/s²", v))?,
        None => STANDARD_GRAVITY_M_S2,
    };
    let default_model = match global.get("model") {
        Some(e) => {
            ctx.model(At::of(global, e), &e.value)?;
            Some((At::of(global, e), e.value.clone()))
        }
        None => None,
    };
    let default_behaviour = DefaultBehaviour {
        entry: global
            .get("behaviour")
            .or_else(|| global.get("missionType"))
            .map(|e| (global, e)),
        from_mission_type: global.get("behaviour").is_none(),
    };

    let agents_section = doc
        .section("UavAgents")
        .ok_or_else(|| MissionError::MissingSection {
            file: doc.file.clone(),
            section: "UavAgents".into(),
            expected:
                "an array of UAVs: size=N, then 1\\agentId=..., 1\\initialPos=@Point(x y), ..."
                    .into(),
        })?;
    let behaviour_section = doc.section("Behaviour");
    let global_rates = fault_rates(&ctx, global, None, FaultRates::default())?;
    let (agents, mut behaviour_use) = resolve_agents(
        &ctx,
        agents_section,
        behaviour_section,
        &default_behaviour,
        default_model.as_ref(),
        global_rates,
    )?;
    let base_station = match doc.section("BaseStation") {
        Some(section) => Some(resolve_base_station(
            &ctx,
            section,
            behaviour_section,
            &agents,
            agents_section,
            &mut behaviour_use,
        )?),
        None => default_base_station(&ctx, &agents, behaviour_section),
    };
    behaviour_use.refuse_unused(&ctx, behaviour_section)?;
    let radio = resolve_radio(&ctx, global)?;
    let world = resolve_world(&ctx, doc)?;
    let camera_defaults = protocol::coverage::CameraSpec::default();
    let camera = protocol::coverage::CameraSpec {
        fov_deg: match get("cameraFov") {
            Some((at, v)) => values::number(v)
                .filter(|f| *f > 0.0 && *f < 180.0)
                .ok_or_else(|| {
                    ctx.invalid(at, "a field of view in degrees between 0 and 180", v)
                })?,
            None => camera_defaults.fov_deg,
        },
        cell_size_m: match get("cellSize") {
            Some((at, v)) => ctx.positive(at, v, "metres")?,
            None => camera_defaults.cell_size_m,
        },
        interval_s: match get("pictureInterval") {
            Some((at, v)) => values::number(v)
                .filter(|x| *x >= protocol::TICK_S)
                .ok_or_else(|| {
                    ctx.invalid(at, "a number of seconds of at least 0.0025 (one tick)", v)
                })?,
            None => camera_defaults.interval_s,
        },
        min_altitude_m: match get("pictureMinAltitude") {
            Some((at, v)) => values::number(v)
                .filter(|x| *x >= 0.0)
                .ok_or_else(|| ctx.invalid(at, "an altitude of at least 0 m", v))?,
            None => camera_defaults.min_altitude_m,
        },
    };
    let faults = FaultParams {
        battery_drain_factor: match global.get("batteryDrainFactor") {
            Some(e) => values::number(&e.value)
                .filter(|f| *f >= 1.0)
                .ok_or_else(|| {
                    ctx.invalid(At::of(global, e), "a factor of at least 1", &e.value)
                })?,
            None => FaultParams::default().battery_drain_factor,
        },
    };
    let areas = match doc.section("AreasToExplore") {
        Some(section) => resolve_areas(&ctx, section)?,
        None => Vec::new(),
    };

    Ok(Mission {
        source: doc.file.clone(),
        mission_type,
        auto_start,
        seed,
        duration_s,
        watchdog_s,
        startup_timeout_s,
        sample_interval_s,
        gravity_m_s2,
        radio,
        world,
        faults,
        camera,
        agents,
        base_station,
        areas,
    })
}

/// Fault rates from `section`'s keys (`prefix` is `3\\` for an array entry), over `defaults`.
fn fault_rates(
    ctx: &Ctx,
    section: &Section,
    entry: Option<&ArrayEntry>,
    defaults: FaultRates,
) -> Result<FaultRates, MissionError> {
    let rate = |key: &str, default: f64| {
        let found = match entry {
            Some(item) => item.get(key),
            None => section.get(key),
        };
        match found {
            Some(e) => values::number(&e.value)
                .filter(|r| *r >= 0.0)
                .ok_or_else(|| {
                    ctx.invalid(
                        At::of(section, e),
                        "a rate of at least 0 per hour of flight",
                        &e.value,
                    )
                }),
            None => Ok(default),
        }
    };
    Ok(FaultRates {
        propeller_per_h: rate("faultPropeller", defaults.propeller_per_h)?,
        battery_per_h: rate("faultBattery", defaults.battery_per_h)?,
        software_per_h: rate("faultSoftware", defaults.software_per_h)?,
    })
}

/// `kind[:motor]@seconds, ...`, for instance `propeller:2@12.5, battery@30`.
fn scheduled_faults(ctx: &Ctx, at: At, value: &str) -> Result<Vec<ScheduledFault>, MissionError> {
    let expected = "faults as 'kind@seconds, ...' with kind propeller, propeller:0 to propeller:3, battery or software";
    value
        .split(',')
        .map(|item| {
            let (what, when) = item
                .trim()
                .split_once('@')
                .ok_or_else(|| ctx.invalid(at, expected, value))?;
            let at_s = values::number(when)
                .filter(|t| *t >= 0.0)
                .ok_or_else(|| ctx.invalid(at, expected, value))?;
            let (kind, motor) = match what.trim().split_once(':') {
                Some(("propeller", m)) => (
                    FaultKind::Propeller,
                    Some(
                        m.trim()
                            .parse::<u8>()
                            .ok()
                            .filter(|m| *m < 4)
                            .ok_or_else(|| ctx.invalid(at, expected, value))?,
                    ),
                ),
                Some(_) => return Err(ctx.invalid(at, expected, value)),
                None => match what.trim() {
                    "propeller" => (FaultKind::Propeller, None),
                    "battery" => (FaultKind::Battery, None),
                    "software" => (FaultKind::Software, None),
                    _ => return Err(ctx.invalid(at, expected, value)),
                },
            };
            Ok(ScheduledFault { kind, at_s, motor })
        })
        .collect()
}

/// Resolves a model path against the mission's folder and checks that it loads.
fn model_path(ctx: &Ctx, at: At, value: &str) -> Result<String, MissionError> {
    let path = if ctx.base_dir == Path::new(".") {
        PathBuf::from(value)
    } else {
        ctx.base_dir.join(value)
    };
    crate::obj::load(&path).map_err(|e| MissionError::BadModel {
        file: ctx.file.to_string(),
        line: at.line,
        section: at.section.to_string(),
        key: at.key.to_string(),
        path: path.display().to_string(),
        problem: e.to_string(),
    })?;
    Ok(path.display().to_string())
}

fn resolve_world(ctx: &Ctx, doc: &Document) -> Result<WorldSpec, MissionError> {
    let mut world = WorldSpec::default();
    if let Some(section) = doc.section("World") {
        for entry in &section.entries {
            if !WORLD_KEYS
                .iter()
                .any(|k| k.eq_ignore_ascii_case(&entry.key))
            {
                return Err(ctx.unknown_key(At::of(section, entry), &WORLD_KEYS));
            }
        }
        if let Some(e) = section.get("terrain") {
            world.terrain = Some(model_path(ctx, At::of(section, e), &e.value)?);
        }
        if let Some(e) = section.get("uavModel") {
            world.uav_model = Some(model_path(ctx, At::of(section, e), &e.value)?);
        }
        if let Some(e) = section.get("crashSpeed") {
            world.crash_speed_m_s = ctx.positive(At::of(section, e), &e.value, "m/s")?;
        }
        if let Some(e) = section.get("crashTilt") {
            world.crash_tilt_deg = values::number(&e.value)
                .filter(|t| *t > 0.0 && *t <= 180.0)
                .ok_or_else(|| {
                    ctx.invalid(
                        At::of(section, e),
                        "an angle in degrees from above 0 to 180",
                        &e.value,
                    )
                })?;
        }
    }
    if let Some(section) = doc.section("Obstacles") {
        for item in array(ctx, section, "model", &OBSTACLE_KEYS)? {
            for (field, entry) in &item.fields {
                if !OBSTACLE_KEYS.iter().any(|k| k.eq_ignore_ascii_case(field)) {
                    let expected: Vec<String> = OBSTACLE_KEYS
                        .iter()
                        .map(|k| format!("{}\\{k}", item.index))
                        .collect();
                    return Err(ctx.unknown_key(
                        At::of(section, entry),
                        &expected.iter().map(String::as_str).collect::<Vec<_>>(),
                    ));
                }
            }
            let model = required(ctx, section, &item, "model", "the obstacle's OBJ file")?;
            let model = model_path(ctx, At::of(section, model), &model.value)?;
            let position = required(
                ctx,
                section,
                &item,
                "position",
                "where the model's origin goes, @Point(x y) in metres",
            )?;
            let [x, y] = values::point(&position.value).ok_or_else(|| {
                ctx.invalid(
                    At::of(section, position),
                    "@Point(x y) with two numbers in metres",
                    &position.value,
                )
            })?;
            let number = |key: &str, default: f64| match item.get(key) {
                Some(e) => ctx.number(At::of(section, e), &e.value),
                None => Ok(default),
            };
            let scale = match item.get("scale") {
                Some(e) => ctx.positive(At::of(section, e), &e.value, "times the model's size")?,
                None => 1.0,
            };
            world.obstacles.push(ObstacleSpec {
                id: item.index as u32,
                model,
                position_m: [x, y, number("elevation", 0.0)?],
                heading_deg: number("heading", 0.0)?,
                scale,
            });
        }
    }
    Ok(world)
}

fn resolve_radio(ctx: &Ctx, global: &Section) -> Result<RadioParams, MissionError> {
    let defaults = RadioParams::default();
    let get = |key: &str| {
        global
            .get(key)
            .map(|e| (At::of(global, e), e.value.as_str()))
    };
    let probability = |key: &str, default: f64| match get(key) {
        Some((at, v)) => values::number(v)
            .filter(|p| (0.0..=1.0).contains(p))
            .ok_or_else(|| ctx.invalid(at, "a probability from 0 to 1", v)),
        None => Ok(default),
    };
    let seconds = |key: &str, default: f64| match get(key) {
        Some((at, v)) => values::number(v).filter(|s| *s >= 0.0).ok_or_else(|| {
            ctx.invalid(
                at,
                "a latency of at least 0 s (rounded to whole ticks, at least one)",
                v,
            )
        }),
        None => Ok(default),
    };
    let count = |key: &str, default: u32, what: &str| match get(key) {
        Some((at, v)) => values::unsigned(v)
            .and_then(|n| u32::try_from(n).ok())
            .filter(|n| *n >= 1)
            .ok_or_else(|| ctx.invalid(at, what, v)),
        None => Ok(default),
    };
    Ok(RadioParams {
        enabled: match get("radio") {
            Some((at, v)) => {
                values::boolean(v).ok_or_else(|| ctx.invalid(at, "true or false", v))?
            }
            None => defaults.enabled,
        },
        short_range_m: match get("shortRange") {
            Some((at, v)) => ctx.positive(at, v, "metres")?,
            None => defaults.short_range_m,
        },
        short_latency_s: seconds("shortLatency", defaults.short_latency_s)?,
        short_loss: probability("shortLoss", defaults.short_loss)?,
        long_latency_s: seconds("longLatency", defaults.long_latency_s)?,
        long_loss: probability("longLoss", defaults.long_loss)?,
        max_frame_bytes: count(
            "maxFrameSize",
            defaults.max_frame_bytes,
            "a whole number of bytes of at least 1",
        )?,
        max_frames_per_tick: count(
            "maxFramesPerTick",
            defaults.max_frames_per_tick,
            "a whole number of frames of at least 1",
        )?,
    })
}

/// The base station a behaviour needs when the mission names none: id 0 (or one above the
/// highest UAV id when 0 is taken) at the origin, running the same behaviour with the
/// `[Behaviour]` defaults (the paper's Listing 1 has no base station section).
fn default_base_station(
    ctx: &Ctx,
    agents: &[AgentSpec],
    behaviour_section: Option<&Section>,
) -> Option<BaseStationSpec> {
    let name = agents
        .iter()
        .find(|a| a.executable.is_none() && ctx.catalog.needs_base_station(&a.behaviour))?
        .behaviour
        .clone();
    let specs = ctx.catalog.params_of(&name)?;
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
    let mut params = BTreeMap::new();
    for spec in specs {
        let written = behaviour_section
            .and_then(|s| s.get(spec.name))
            .map(|e| e.value.as_str());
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
    Some(BaseStationSpec {
        id,
        position_m: [0.0; 3],
        behaviour: name,
        executable: None,
        params,
    })
}

fn resolve_base_station(
    ctx: &Ctx,
    section: &Section,
    behaviour_section: Option<&Section>,
    agents: &[AgentSpec],
    agents_section: &Section,
    behaviour_use: &mut BehaviourUse,
) -> Result<BaseStationSpec, MissionError> {
    let id = match section.get("agentId") {
        Some(e) => ctx.id(At::of(section, e), &e.value)?,
        None => 0,
    };
    if agents.iter().any(|a| a.id == id) {
        let first_line = agents_section
            .entries
            .iter()
            .find(|e| {
                e.key.to_lowercase().ends_with("\\agentid")
                    && values::unsigned(&e.value) == Some(u64::from(id))
            })
            .map(|e| e.line)
            .unwrap_or(agents_section.line);
        return Err(MissionError::DuplicateId {
            file: ctx.file.to_string(),
            line: section
                .get("agentId")
                .map(|e| e.line)
                .unwrap_or(section.line),
            section: section.name.clone(),
            key: "agentId".into(),
            id,
            first_line,
        });
    }
    let position = section.get("position").ok_or_else(|| {
        ctx.missing_key(
            &section.name,
            section.line,
            "position",
            "the base station's position @Point(x y) in metres",
        )
    })?;
    let [x, y] = values::point(&position.value).ok_or_else(|| {
        ctx.invalid(
            At::of(section, position),
            "@Point(x y) with two numbers in metres",
            &position.value,
        )
    })?;
    let height = match section.get("height") {
        Some(e) => values::number(&e.value)
            .filter(|z| *z >= 0.0)
            .ok_or_else(|| {
                ctx.invalid(
                    At::of(section, e),
                    "a height above the ground of at least 0 m",
                    &e.value,
                )
            })?,
        None => 0.0,
    };
    let (behaviour_name, behaviour) = match section.get("behaviour") {
        Some(e) => (
            e.value.clone(),
            resolve_behaviour(ctx, At::of(section, e), &e.value, false)?,
        ),
        None => {
            let at = At {
                section: &section.name,
                key: "behaviour",
                line: section.line,
            };
            // The UAVs' behaviour when it needs a base station (it then plays both parts),
            // else the logger.
            let name = agents
                .iter()
                .find(|a| a.executable.is_none() && ctx.catalog.needs_base_station(&a.behaviour))
                .map_or(DEFAULT_BASE_BEHAVIOUR.to_string(), |a| a.behaviour.clone());
            let behaviour = resolve_behaviour(ctx, at, &name, false)?;
            (name, behaviour)
        }
    };
    let owner = Owner {
        section,
        line: section.line,
        prefix: String::new(),
        core_keys: &BASE_KEYS,
        own: section
            .entries
            .iter()
            .filter(|e| !BASE_KEYS.iter().any(|k| k.eq_ignore_ascii_case(&e.key)))
            .map(|e| (e.key.as_str(), e))
            .collect(),
    };
    let (params, executable) = behaviour_params(
        ctx,
        &behaviour,
        &behaviour_name,
        &owner,
        behaviour_section,
        &mut behaviour_use.used_defaults,
    )?;
    behaviour_use.any_executable |= executable.is_some();
    check_role(
        ctx,
        &owner,
        &behaviour,
        &behaviour_name,
        RunsOn::BaseStation,
    )?;
    behaviour_use.behaviours.push(behaviour_name.clone());
    Ok(BaseStationSpec {
        id,
        position_m: [x, y, height],
        behaviour: behaviour_name,
        executable,
        params,
    })
}

/// One entry of a QSettings array: its 1-based index and its fields.
struct ArrayEntry<'a> {
    index: usize,
    first_line: usize,
    fields: Vec<(&'a str, &'a Entry)>,
}

impl<'a> ArrayEntry<'a> {
    fn get(&self, field: &str) -> Option<&'a Entry> {
        self.fields
            .iter()
            .find(|(f, _)| f.eq_ignore_ascii_case(field))
            .map(|(_, e)| *e)
    }
}

/// Splits `size=N` and `i\field=value` keys into entries 1..=N; refuses holes and strays.
fn array<'a>(
    ctx: &Ctx,
    section: &'a Section,
    first_key: &str,
    fields: &[&str],
) -> Result<Vec<ArrayEntry<'a>>, MissionError> {
    let size_entry = section.get("size").ok_or_else(|| {
        ctx.missing_key(
            &section.name,
            section.line,
            "size",
            "the number of entries (size=N)",
        )
    })?;
    let size = values::unsigned(&size_entry.value)
        .and_then(|v| usize::try_from(v).ok())
        .filter(|v| *v >= 1)
        .ok_or_else(|| {
            ctx.invalid(
                At::of(section, size_entry),
                "a whole number of at least 1",
                &size_entry.value,
            )
        })?;
    let mut by_index: BTreeMap<usize, ArrayEntry<'a>> = BTreeMap::new();
    for entry in &section.entries {
        if entry.key.eq_ignore_ascii_case("size") {
            continue;
        }
        let parsed = entry
            .key
            .split_once('\\')
            .and_then(|(i, field)| i.parse::<usize>().ok().map(|i| (i, field)));
        let Some((index, field)) = parsed else {
            let expected: Vec<String> = std::iter::once("size".to_string())
                .chain(fields.iter().map(|f| format!("N\\{f}")))
                .collect();
            return Err(ctx.unknown_key(
                At::of(section, entry),
                &expected.iter().map(String::as_str).collect::<Vec<_>>(),
            ));
        };
        if index == 0 || index > size {
            return Err(MissionError::EntryOutOfRange {
                file: ctx.file.to_string(),
                line: entry.line,
                section: section.name.clone(),
                key: entry.key.clone(),
                index,
                size,
            });
        }
        let slot = by_index.entry(index).or_insert(ArrayEntry {
            index,
            first_line: entry.line,
            fields: Vec::new(),
        });
        slot.fields.push((field, entry));
    }
    let missing: Vec<usize> = (1..=size).filter(|i| !by_index.contains_key(i)).collect();
    if !missing.is_empty() {
        return Err(MissionError::MissingEntries {
            file: ctx.file.to_string(),
            line: size_entry.line,
            section: section.name.clone(),
            size,
            missing,
            first_key: first_key.to_string(),
        });
    }
    Ok(by_index.into_values().collect())
}

fn required<'a>(
    ctx: &Ctx,
    section: &Section,
    item: &ArrayEntry<'a>,
    field: &str,
    expected: &str,
) -> Result<&'a Entry, MissionError> {
    item.get(field).ok_or_else(|| {
        ctx.missing_key(
            &section.name,
            item.first_line,
            &format!("{}\\{field}", item.index),
            expected,
        )
    })
}

fn resolve_behaviour(
    ctx: &Ctx,
    at: At,
    name: &str,
    from_mission_type: bool,
) -> Result<Behaviour, MissionError> {
    // missionType names a mission kind the paper's way, `uav/<Behaviour>`.
    let name = if from_mission_type {
        name.rsplit('/').next().unwrap_or(name)
    } else {
        name
    };
    if name.contains('/') {
        let path = if ctx.base_dir == Path::new(".") {
            PathBuf::from(name)
        } else {
            ctx.base_dir.join(name)
        };
        let bad = |problem: &str| MissionError::BadExecutable {
            file: ctx.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            path: path.display().to_string(),
            problem: problem.to_string(),
        };
        let meta = std::fs::metadata(&path).map_err(|e| bad(&format!("cannot be read: {e}")))?;
        use std::os::unix::fs::PermissionsExt;
        if !meta.is_file() {
            return Err(bad("is not a file"));
        }
        if meta.permissions().mode() & 0o111 == 0 {
            return Err(bad("is not executable"));
        }
        return Ok(Behaviour::Executable(path));
    }
    ctx.catalog
        .params_of(name)
        .map(Behaviour::Builtin)
        .ok_or_else(|| MissionError::UnknownBehaviour {
            file: ctx.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            behaviour: name.to_string(),
            known: ctx.catalog.names().join(", "),
        })
}

fn typed_param(
    ctx: &Ctx,
    at: At,
    kind: ParamKind,
    value: &str,
) -> Result<ParamValue, MissionError> {
    match kind {
        ParamKind::Bool => values::boolean(value)
            .map(ParamValue::Bool)
            .ok_or_else(|| ctx.invalid(at, "true or false", value)),
        ParamKind::Number => values::number(value)
            .map(ParamValue::Number)
            .ok_or_else(|| ctx.invalid(at, "a number", value)),
        ParamKind::PositiveNumber => values::number(value)
            .filter(|v| *v > 0.0)
            .map(ParamValue::Number)
            .ok_or_else(|| ctx.invalid(at, "a positive number", value)),
        ParamKind::Points => values::points3(value)
            .map(ParamValue::Points)
            .ok_or_else(|| ctx.invalid(at, "points 'x y z, x y z, ...' in metres", value)),
    }
}

/// A value for a user's executable: typed when it reads as one, else text.
fn inferred_param(value: &str) -> ParamValue {
    if let Some(b) = values::boolean(value) {
        ParamValue::Bool(b)
    } else if let Some(x) = values::number(value) {
        ParamValue::Number(x)
    } else if let Some(p) = values::points3(value) {
        ParamValue::Points(p)
    } else {
        ParamValue::Text(value.to_string())
    }
}

fn resolve_agents(
    ctx: &Ctx,
    section: &Section,
    behaviour_section: Option<&Section>,
    default_behaviour: &DefaultBehaviour,
    default_model: Option<&(At, String)>,
    global_rates: FaultRates,
) -> Result<(Vec<AgentSpec>, BehaviourUse), MissionError> {
    let items = array(ctx, section, "agentId", &AGENT_KEYS)?;
    let mut first_line_of_id: HashMap<u32, usize> = HashMap::new();
    let mut agents = Vec::with_capacity(items.len());
    // Which [Behaviour] keys some agent used, to refuse the ones nobody takes.
    let mut used_defaults: Vec<String> = Vec::new();
    let mut any_executable = false;
    let mut behaviours_used: Vec<String> = Vec::new();
    let mut default_cache: Option<Behaviour> = None;

    for item in &items {
        let id_entry = required(
            ctx,
            section,
            item,
            "agentId",
            "the agent's id (a whole number)",
        )?;
        let id = ctx.id(At::of(section, id_entry), &id_entry.value)?;
        if let Some(first_line) = first_line_of_id.insert(id, id_entry.line) {
            return Err(MissionError::DuplicateId {
                file: ctx.file.to_string(),
                line: id_entry.line,
                section: section.name.clone(),
                key: id_entry.key.clone(),
                id,
                first_line,
            });
        }
        let pos_entry = required(
            ctx,
            section,
            item,
            "initialPos",
            "the start position @Point(x y) in metres",
        )?;
        let [x, y] = values::point(&pos_entry.value).ok_or_else(|| {
            ctx.invalid(
                At::of(section, pos_entry),
                "@Point(x y) with two numbers in metres",
                &pos_entry.value,
            )
        })?;
        let heading = match item.get("initialHeading") {
            Some(e) => ctx.number(At::of(section, e), &e.value)?,
            None => 0.0,
        };
        let altitude = match item.get("initialAltitude") {
            Some(e) => values::number(&e.value)
                .filter(|z| *z >= 0.0)
                .ok_or_else(|| {
                    ctx.invalid(
                        At::of(section, e),
                        "a height above the ground of at least 0 m",
                        &e.value,
                    )
                })?,
            None => 0.0,
        };
        let (model, airframe) = match (item.get("model"), default_model) {
            (Some(e), _) => (e.value.clone(), ctx.model(At::of(section, e), &e.value)?),
            (None, Some((at, name))) => (name.clone(), ctx.model(*at, name)?),
            (None, None) => ("crazyflie".to_string(), Airframe::crazyflie()),
        };
        let (behaviour_name, behaviour) = match item.get("behaviour") {
            Some(e) => (
                e.value.clone(),
                resolve_behaviour(ctx, At::of(section, e), &e.value, false)?,
            ),
            None => {
                let (gsec, gentry) = default_behaviour.entry.ok_or_else(|| {
                    ctx.missing_key(
                        &section.name,
                        item.first_line,
                        &format!("{}\\behaviour", item.index),
                        "a behaviour here, or [Global] behaviour or missionType",
                    )
                })?;
                let behaviour = match &default_cache {
                    Some(b) => b.clone(),
                    None => {
                        let b = resolve_behaviour(
                            ctx,
                            At::of(gsec, gentry),
                            &gentry.value,
                            default_behaviour.from_mission_type,
                        )?;
                        default_cache = Some(b.clone());
                        b
                    }
                };
                let name = if default_behaviour.from_mission_type {
                    gentry
                        .value
                        .rsplit('/')
                        .next()
                        .unwrap_or(&gentry.value)
                        .to_string()
                } else {
                    gentry.value.clone()
                };
                (name, behaviour)
            }
        };

        let owner = Owner {
            section,
            line: item.first_line,
            prefix: format!("{}\\", item.index),
            core_keys: &AGENT_KEYS,
            own: item
                .fields
                .iter()
                .filter(|(f, _)| !AGENT_KEYS.iter().any(|k| k.eq_ignore_ascii_case(f)))
                .copied()
                .collect(),
        };
        let (params, executable) = behaviour_params(
            ctx,
            &behaviour,
            &behaviour_name,
            &owner,
            behaviour_section,
            &mut used_defaults,
        )?;
        any_executable |= executable.is_some();
        check_role(ctx, &owner, &behaviour, &behaviour_name, RunsOn::Uav)?;
        behaviours_used.push(behaviour_name.clone());

        let fault_rates = fault_rates(ctx, section, Some(item), global_rates)?;
        let scheduled_faults = match item.get("faults") {
            Some(e) => scheduled_faults(ctx, At::of(section, e), &e.value)?,
            None => Vec::new(),
        };
        agents.push(AgentSpec {
            id,
            initial_pos_m: [x, y, altitude],
            initial_heading_deg: heading,
            behaviour: behaviour_name,
            executable,
            model,
            airframe,
            params,
            fault_rates,
            scheduled_faults,
        });
    }

    Ok((
        agents,
        BehaviourUse {
            used_defaults,
            any_executable,
            behaviours: behaviours_used,
        },
    ))
}

/// Which `[Behaviour]` keys the agents took, to refuse the ones nobody takes.
#[derive(Default)]
struct BehaviourUse {
    used_defaults: Vec<String>,
    any_executable: bool,
    behaviours: Vec<String>,
}

impl BehaviourUse {
    fn refuse_unused(
        &self,
        ctx: &Ctx,
        behaviour_section: Option<&Section>,
    ) -> Result<(), MissionError> {
        let Some(bsec) = behaviour_section else {
            return Ok(());
        };
        if self.any_executable {
            return Ok(());
        }
        for entry in &bsec.entries {
            if !self.used_defaults.contains(&entry.key.to_lowercase()) {
                let mut expected: Vec<&str> = Vec::new();
                for name in ctx.catalog.names() {
                    let used = self.behaviours.iter().any(|b| b == name);
                    if let (true, Some(specs)) = (used, ctx.catalog.params_of(name)) {
                        expected.extend(specs.iter().map(|s| s.name));
                    }
                }
                expected.sort();
                expected.dedup();
                return Err(ctx.unknown_key(At::of(bsec, entry), &expected));
            }
        }
        Ok(())
    }
}

/// Where a behaviour's own keys sit: an entry of `[UavAgents]`, or `[BaseStation]`.
struct Owner<'a> {
    section: &'a Section,
    /// The entry's first line (for keys it lacks).
    line: usize,
    /// `3\` for an array entry, empty for a section.
    prefix: String,
    /// The keys that are not behaviour parameters.
    core_keys: &'a [&'a str],
    /// The other keys: behaviour parameters.
    own: Vec<(&'a str, &'a Entry)>,
}

/// The parameters of one agent's behaviour: its own keys, then `[Behaviour]`, then the
/// behaviour's defaults; and the executable's path for a user's behaviour.
fn behaviour_params(
    ctx: &Ctx,
    behaviour: &Behaviour,
    behaviour_name: &str,
    owner: &Owner,
    behaviour_section: Option<&Section>,
    used_defaults: &mut Vec<String>,
) -> Result<(BTreeMap<String, ParamValue>, Option<String>), MissionError> {
    let section = owner.section;
    let defaults: Vec<&Entry> = behaviour_section
        .map(|s| s.entries.iter().collect())
        .unwrap_or_default();
    let mut params = BTreeMap::new();
    match behaviour {
        Behaviour::Builtin(specs) => {
            for (field, entry) in &owner.own {
                if !specs.iter().any(|s| s.name.eq_ignore_ascii_case(field)) {
                    let expected: Vec<String> = owner
                        .core_keys
                        .iter()
                        .map(|k| k.to_string())
                        .chain(specs.iter().map(|s| s.name.to_string()))
                        .map(|k| format!("{}{k}", owner.prefix))
                        .collect();
                    return Err(ctx.unknown_key(
                        At::of(section, entry),
                        &expected.iter().map(String::as_str).collect::<Vec<_>>(),
                    ));
                }
            }
            for spec in specs.iter() {
                let own = owner
                    .own
                    .iter()
                    .find(|(f, _)| f.eq_ignore_ascii_case(spec.name));
                let value = if let Some((_, entry)) = own {
                    typed_param(ctx, At::of(section, entry), spec.kind, &entry.value)?
                } else if let Some(entry) = defaults
                    .iter()
                    .find(|e| e.key.eq_ignore_ascii_case(spec.name))
                {
                    used_defaults.push(entry.key.to_lowercase());
                    let bsec = behaviour_section.unwrap_or(section);
                    typed_param(ctx, At::of(bsec, entry), spec.kind, &entry.value)?
                } else if spec.default == Some("") {
                    continue;
                } else if let Some(default) = spec.default {
                    let at = At {
                        section: "Behaviour",
                        key: spec.name,
                        line: owner.line,
                    };
                    typed_param(ctx, at, spec.kind, default)?
                } else {
                    return Err(ctx.missing_key(
                        &section.name,
                        owner.line,
                        &format!("{}{}", owner.prefix, spec.name),
                        &format!(
                            "{} (required by behaviour '{behaviour_name}'; or set it in [Behaviour])",
                            spec.doc
                        ),
                    ));
                };
                params.insert(spec.name.to_string(), value);
            }
            Ok((params, None))
        }
        Behaviour::Executable(path) => {
            for entry in &defaults {
                params.insert(entry.key.clone(), inferred_param(&entry.value));
            }
            for (field, entry) in &owner.own {
                params.insert(field.to_string(), inferred_param(&entry.value));
            }
            Ok((params, Some(path.display().to_string())))
        }
    }
}

/// Refuses a built-in behaviour on the wrong kind of agent.
fn check_role(
    ctx: &Ctx,
    owner: &Owner,
    behaviour: &Behaviour,
    name: &str,
    role: RunsOn,
) -> Result<(), MissionError> {
    let Behaviour::Builtin(_) = behaviour else {
        return Ok(());
    };
    let runs_on = ctx.catalog.runs_on(name);
    let fits = runs_on == RunsOn::Both || runs_on == role;
    if fits {
        return Ok(());
    }
    let key = format!("{}behaviour", owner.prefix);
    let line = owner
        .section
        .get(&key)
        .map(|e| e.line)
        .unwrap_or(owner.line);
    Err(MissionError::WrongRole {
        file: ctx.file.to_string(),
        line,
        section: owner.section.name.clone(),
        behaviour: name.to_string(),
        runs_on: match runs_on {
            RunsOn::Uav => "UAVs".to_string(),
            _ => "the base station".to_string(),
        },
    })
}

fn resolve_areas(ctx: &Ctx, section: &Section) -> Result<Vec<Area>, MissionError> {
    let items = array(ctx, section, "areaId", &AREA_KEYS)?;
    let mut first_line_of_id: HashMap<u32, usize> = HashMap::new();
    let mut areas = Vec::with_capacity(items.len());
    for item in &items {
        for (field, entry) in &item.fields {
            if !AREA_KEYS.iter().any(|k| k.eq_ignore_ascii_case(field)) {
                let expected: Vec<String> = AREA_KEYS
                    .iter()
                    .map(|k| format!("{}\\{k}", item.index))
                    .collect();
                return Err(ctx.unknown_key(
                    At::of(section, entry),
                    &expected.iter().map(String::as_str).collect::<Vec<_>>(),
                ));
            }
        }
        let id_entry = required(
            ctx,
            section,
            item,
            "areaId",
            "the area's id (a whole number)",
        )?;
        let id = ctx.id(At::of(section, id_entry), &id_entry.value)?;
        if let Some(first_line) = first_line_of_id.insert(id, id_entry.line) {
            return Err(MissionError::DuplicateId {
                file: ctx.file.to_string(),
                line: id_entry.line,
                section: section.name.clone(),
                key: id_entry.key.clone(),
                id,
                first_line,
            });
        }
        let center = required(
            ctx,
            section,
            item,
            "rectCenter",
            "the centre @Point(x y) in metres",
        )?;
        let center_m = values::point(&center.value).ok_or_else(|| {
            ctx.invalid(
                At::of(section, center),
                "@Point(x y) with two numbers in metres",
                &center.value,
            )
        })?;
        let size = required(
            ctx,
            section,
            item,
            "rectSize",
            "the size @Size(width height) in metres",
        )?;
        let size_m = values::size(&size.value)
            .filter(|[w, h]| *w > 0.0 && *h > 0.0)
            .ok_or_else(|| {
                ctx.invalid(
                    At::of(section, size),
                    "@Size(width height) with two positive numbers in metres",
                    &size.value,
                )
            })?;
        let heading_deg = match item.get("rectHeading") {
            Some(e) => ctx.number(At::of(section, e), &e.value)?,
            None => 0.0,
        };
        areas.push(Area {
            id,
            center_m,
            size_m,
            heading_deg,
        });
    }
    Ok(areas)
}
