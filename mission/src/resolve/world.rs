//! `[World]`: the terrain, the crash limits and the model the viewer draws for every UAV.

use super::bounds;
use super::context::{At, Ctx};
use super::keys::Keys;
use crate::MissionError;
use crate::document::Section;
use model::mission::WorldSpec;

/// Every key `[World]` takes.
const KEYS: [&str; 4] = ["terrain", "crashSpeed", "crashTilt", "uavModel"];

/// The world without its obstacles, over [`WorldSpec::default`] (flat ground) when the
/// section is absent.
pub fn world(ctx: &Ctx, section: Option<&Section>) -> Result<WorldSpec, MissionError> {
    let mut world = WorldSpec::default();
    let Some(section) = section else {
        return Ok(world);
    };
    let keys = Keys::whole(section);
    keys.refuse_unknown(ctx, &KEYS)?;
    let model = |at, v: &str| obj_model(ctx, at, v).map(Some);
    world.terrain = keys.read("terrain", world.terrain, model)?;
    world.uav_model = keys.read("uavModel", world.uav_model, model)?;
    world.crash_speed_m_s = keys.read("crashSpeed", world.crash_speed_m_s, |at, v| {
        ctx.in_range(at, v, bounds::CRASH_SPEED_M_S, "a positive speed in m/s")
    })?;
    world.crash_tilt_deg = keys.read("crashTilt", world.crash_tilt_deg, |at, v| {
        ctx.in_range(at, v, bounds::CRASH_TILT_DEG, "an angle in degrees")
    })?;
    Ok(world)
}

/// An OBJ model's path, resolved against the mission's folder, once it is known to load
/// (so that a broken model is refused before anything starts).
pub fn obj_model(ctx: &Ctx, at: At, value: &str) -> Result<String, MissionError> {
    let path = ctx.path(value);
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
