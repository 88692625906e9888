//! `[AreasToExplore]`: the rectangles the UAVs' cameras are to cover.

use super::bounds;
use super::context::Ctx;
use super::keys::{Keys, UniqueIds, array};
use crate::MissionError;
use crate::document::Section;
use crate::values;
use model::coverage::Area;

/// Every key an area takes.
const KEYS: [&str; 4] = ["areaId", "rectCenter", "rectSize", "rectHeading"];

/// The areas in index order, their grids of `cell_size_m` cells holding at most
/// [`bounds::MAX_AREA_CELLS`] together; none when the section is absent.
pub fn areas(
    ctx: &Ctx,
    section: Option<&Section>,
    cell_size_m: f64,
) -> Result<Vec<Area>, MissionError> {
    let Some(section) = section else {
        return Ok(Vec::new());
    };
    let mut ids = UniqueIds::default();
    let mut total_cells = 0;
    array(ctx, section, "areaId", &KEYS)?
        .iter()
        .map(|item| {
            let area = area(ctx, item, &mut ids)?;
            total_cells = count_cells(ctx, item, &area, cell_size_m, total_cells)?;
            Ok(area)
        })
        .collect()
}

/// One area; its id must be unique among the areas.
fn area(ctx: &Ctx, item: &Keys, ids: &mut UniqueIds) -> Result<Area, MissionError> {
    item.refuse_unknown(ctx, &KEYS)?;
    let id = ids.claim_required(ctx, item, "areaId", "the area's id (a whole number)")?;
    let center_m = item.required_point(ctx, "rectCenter", "the centre")?;
    let size = item.required(ctx, "rectSize", "the size @Size(width height) in metres")?;
    // Height runs along the heading; a rectangle without area would hold no cell.
    let range = bounds::LENGTH_M;
    let size_m = values::size(&size.value)
        .filter(|sides| sides.iter().all(|x| range.contains(*x)))
        .ok_or_else(|| {
            ctx.out_of_range(
                item.at(size),
                "@Size(width height) with two positive numbers in metres",
                &size.value,
                &format!("{range} each"),
            )
        })?;
    let heading_deg = item.read("rectHeading", 0.0, |at, v| ctx.heading(at, v))?;
    Ok(Area {
        id,
        center_m,
        size_m,
        heading_deg,
    })
}

/// The cells of the areas so far with `area`'s grid added (counted as
/// `model::coverage::AreaGrid` lays it out), refused on its `rectSize` past the maximum.
fn count_cells(
    ctx: &Ctx,
    item: &Keys,
    area: &Area,
    cell_size_m: f64,
    before: u64,
) -> Result<u64, MissionError> {
    let [w, h] = area.size_m.map(|side| (side / cell_size_m).ceil().max(1.0));
    // At most 1e16 by the ranges of rectSize and cellSize: well inside u64.
    let cells = (w * h) as u64;
    let total = before.saturating_add(cells);
    if total <= bounds::MAX_AREA_CELLS {
        return Ok(total);
    }
    let at = item.get("rectSize").map_or(item.line, |e| e.line);
    Err(MissionError::TooManyCells {
        file: ctx.file.to_string(),
        line: at,
        section: item.section.name.clone(),
        key: format!("{}rectSize", item.prefix()),
        cells,
        cell_size_m,
        total,
        max: bounds::MAX_AREA_CELLS,
    })
}
