//! `[AreasToExplore]`: the rectangles the UAVs' cameras are to cover.

use super::context::Ctx;
use super::keys::{Keys, UniqueIds, array};
use crate::MissionError;
use crate::document::Section;
use crate::values;
use protocol::mission::Area;

/// Every key an area takes.
const KEYS: [&str; 4] = ["areaId", "rectCenter", "rectSize", "rectHeading"];

/// The areas in index order; none when the section is absent.
pub fn areas(ctx: &Ctx, section: Option<&Section>) -> Result<Vec<Area>, MissionError> {
    let Some(section) = section else {
        return Ok(Vec::new());
    };
    let mut ids = UniqueIds::default();
    array(ctx, section, "areaId", &KEYS)?
        .iter()
        .map(|item| area(ctx, item, &mut ids))
        .collect()
}

/// One area; its id must be unique among the areas.
fn area(ctx: &Ctx, item: &Keys, ids: &mut UniqueIds) -> Result<Area, MissionError> {
    item.refuse_unknown(ctx, &KEYS)?;
    let id = ids.claim_required(ctx, item, "areaId", "the area's id (a whole number)")?;
    let center_m = item.required_point(ctx, "rectCenter", "the centre")?;
    let size = item.required(ctx, "rectSize", "the size @Size(width height) in metres")?;
    // Height runs along the heading; a rectangle without area would hold no cell.
    let size_m = values::size(&size.value)
        .filter(|[w, h]| *w > 0.0 && *h > 0.0)
        .ok_or_else(|| {
            ctx.invalid(
                item.at(size),
                "@Size(width height) with two positive numbers in metres",
                &size.value,
            )
        })?;
    let heading_deg = item.read("rectHeading", 0.0, |at, v| ctx.number(at, v))?;
    Ok(Area {
        id,
        center_m,
        size_m,
        heading_deg,
    })
}
