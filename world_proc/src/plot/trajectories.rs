//! `trajectories.png`: the run seen from above.

use super::{area_corners, draw_legend, obstacle_outlines, register_font, short_name};
use crate::results::Summary;
use plotters::prelude::*;
use protocol::mission::Mission;
use protocol::wire::AgentStatus;
use std::path::Path;

/// Draws every track from above, with start and end marks; dead UAVs end in a cross with
/// their cause beside it.
pub fn trajectories(
    path: &Path,
    mission: &Mission,
    summary: &Summary,
    tracks: &[Vec<(f64, f64)>],
) -> Result<(), String> {
    register_font();
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for (x, y) in tracks.iter().flatten() {
        xs.push(*x);
        ys.push(*y);
    }
    for agent in &mission.agents {
        xs.push(agent.initial_pos_m[0]);
        ys.push(agent.initial_pos_m[1]);
    }
    for area in &mission.areas {
        for (x, y) in area_corners(area) {
            xs.push(x);
            ys.push(y);
        }
    }
    let obstacles = obstacle_outlines(mission);
    for (x, y) in obstacles.iter().flatten() {
        xs.push(*x);
        ys.push(*y);
    }
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1, y0, y1) = (min(&xs), max(&xs), min(&ys), max(&ys));
    // Equal scales on both axes, with a margin.
    let span = ((x1 - x0).max(y1 - y0) * 1.15).max(2.0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let (x_range, y_range) = (
        cx - span / 2.0..cx + span / 2.0,
        cy - span / 2.0..cy + span / 2.0,
    );

    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    let e = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let title = format!(
        "{} — trajectories from above, {:.1} s",
        short_name(&mission.source),
        summary.sim_time_s
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x_range, y_range)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("x (east), m")
        .y_desc("y (north), m")
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(&x))?;

    for area in &mission.areas {
        let mut corners = area_corners(area).to_vec();
        corners.push(corners[0]);
        chart
            .draw_series(std::iter::once(Polygon::new(
                corners.clone(),
                RGBColor(120, 170, 120).mix(0.15),
            )))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                corners,
                RGBColor(60, 130, 60).stroke_width(2),
            )))
            .map_err(|x| e(&x))?;
    }

    for outline in &obstacles {
        let mut closed = outline.clone();
        if let Some(first) = outline.first() {
            closed.push(*first);
        }
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline.clone(),
                RGBColor(110, 110, 110).mix(0.45),
            )))
            .map_err(|x| e(&x))?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                closed,
                RGBColor(70, 70, 70).stroke_width(1),
            )))
            .map_err(|x| e(&x))?;
    }

    let legend = mission.agents.len() <= 12;
    let mut labels: Vec<(f64, f64)> = Vec::new();
    for (slot, agent) in mission.agents.iter().enumerate() {
        let color = Palette99::pick(slot).to_rgba();
        let track = &tracks[slot];
        let series = chart
            .draw_series(LineSeries::new(
                track.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(|x| e(&x))?;
        if legend {
            series
                .label(format!("agent {}", agent.id))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3))
                });
        }
        let start = (agent.initial_pos_m[0], agent.initial_pos_m[1]);
        chart
            .draw_series(std::iter::once(Circle::new(
                start,
                5,
                color.stroke_width(2),
            )))
            .map_err(|x| e(&x))?;
        let record = summary.agents.get(slot);
        let end = record
            .map(|r| (r.final_position_m[0], r.final_position_m[1]))
            .unwrap_or(start);
        let dead = record.is_some_and(|r| r.status != AgentStatus::Alive);
        if dead {
            chart
                .draw_series(std::iter::once(Cross::new(end, 8, RED.stroke_width(3))))
                .map_err(|x| e(&x))?;
            if let Some(cause) = record.and_then(|r| r.cause) {
                let label = format!("{} {}", agent.id, crate::results::cause_name(cause));
                // Labels of deaths at one place (a collision) go one under the other.
                let near = labels
                    .iter()
                    .filter(|(x, y)| (x - end.0).hypot(y - end.1) < span * 0.02)
                    .count() as i32;
                labels.push(end);
                let text = EmptyElement::at(end)
                    + Text::new(
                        label,
                        (10, -8 + 15 * near),
                        ("sans-serif", 14).into_font().color(&RED),
                    );
                chart
                    .draw_series(std::iter::once(text))
                    .map_err(|x| e(&x))?;
            }
        } else {
            chart
                .draw_series(std::iter::once(Circle::new(end, 4, color.filled())))
                .map_err(|x| e(&x))?;
        }
    }
    if legend {
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 15)?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}
