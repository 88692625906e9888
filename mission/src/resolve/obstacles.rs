//! `[Obstacles]`: an array of OBJ models placed in the world.

use super::bounds;
use super::context::Ctx;
use super::keys::{Keys, array};
use super::world::obj_model;
use crate::MissionError;
use crate::document::Section;
use model::mission::ObstacleSpec;

/// Every key an obstacle takes.
const KEYS: [&str; 5] = ["model", "position", "elevation", "heading", "scale"];

/// The obstacles, in index order; none when the section is absent.
pub fn obstacles(ctx: &Ctx, section: Option<&Section>) -> Result<Vec<ObstacleSpec>, MissionError> {
    let Some(section) = section else {
        return Ok(Vec::new());
    };
    array(ctx, section, "model", &KEYS)?
        .iter()
        .map(|item| obstacle(ctx, item))
        .collect()
}

/// One obstacle; its id is its index.
fn obstacle(ctx: &Ctx, item: &Keys) -> Result<ObstacleSpec, MissionError> {
    item.refuse_unknown(ctx, &KEYS)?;
    let model = item.required(ctx, "model", "the obstacle's OBJ file")?;
    let model = obj_model(ctx, item.at(model), &model.value)?;
    let [x, y] = item.required_point(ctx, "position", "where the model's origin goes,")?;
    let elevation = item.read("elevation", 0.0, |at, v| {
        ctx.in_range(at, v, bounds::COORDINATE_M, "an elevation in metres")
    })?;
    let scale = item.read("scale", 1.0, |at, v| {
        ctx.in_range(
            at,
            v,
            bounds::SCALE,
            "a positive factor of the model's size",
        )
    })?;
    Ok(ObstacleSpec {
        id: item.index.unwrap_or_default() as u32,
        model,
        position_m: [x, y, elevation],
        heading_deg: item.read("heading", 0.0, |at, v| ctx.heading(at, v))?,
        scale,
    })
}
