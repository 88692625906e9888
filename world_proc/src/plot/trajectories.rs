//! `trajectories.png`: the run seen from above.

use crate::results::Summary;
use charts::{area_corners, draw_legend, draw_png, obstacle_outlines, register_font, short_name};
use core::ops::Range;
use model::mission::Mission;
use model::outcome::{DeathCause, cause_name};
use model::wire::AgentStatus;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// The chart from above: x east, y north, m.
type TopView<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Legends beyond this many agents would hide the plot.
const MAX_LEGEND_AGENTS: usize = 12;

fn err(e: &dyn std::fmt::Display) -> String {
    e.to_string()
}

/// What the plot shows: a square around everything drawn, with a margin.
struct Frame {
    x_m: Range<f64>,
    y_m: Range<f64>,
    /// The side of the square, m.
    span_m: f64,
}

/// The (x, y) track of a slot, m; read once per slot for the frame and once to draw it, so
/// that only one track is in memory at a time.
pub type TrackSource<'a> = dyn Fn(usize) -> Result<Vec<(f64, f64)>, String> + 'a;

/// Draws every track (of every slot of `mission`'s agents, from `track`) from above, with
/// start and end marks; dead UAVs end in a cross with their cause beside it.
pub fn trajectories(
    path: &Path,
    mission: &Mission,
    summary: &Summary,
    track: &TrackSource,
) -> Result<(), String> {
    register_font();
    let obstacles = obstacle_outlines(mission);
    let frame = frame(mission, track, &obstacles)?;
    draw_png(path, (900, 900), |root| {
        root.fill(&WHITE).map_err(|x| err(&x))?;
        let mut chart = axes(root, mission, summary, &frame)?;
        draw_areas(&mut chart, mission)?;
        draw_obstacles(&mut chart, &obstacles)?;
        let legend = mission.agents.len() <= MAX_LEGEND_AGENTS;
        draw_tracks(&mut chart, mission, summary, track, frame.span_m, legend)?;
        if legend {
            draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 15)?;
        }
        Ok(())
    })
}

/// The smallest and largest x and y seen, m.
struct Bounds {
    x: (f64, f64),
    y: (f64, f64),
}

impl Bounds {
    fn add(&mut self, (x, y): (f64, f64)) {
        self.x = (self.x.0.min(x), self.x.1.max(x));
        self.y = (self.y.0.min(y), self.y.1.max(y));
    }
}

/// The square around every track, start, area corner and obstacle outline, equal scales on
/// both axes, with a margin.
fn frame(
    mission: &Mission,
    track: &TrackSource,
    obstacles: &[Vec<(f64, f64)>],
) -> Result<Frame, String> {
    let mut b = Bounds {
        x: (f64::INFINITY, f64::NEG_INFINITY),
        y: (f64::INFINITY, f64::NEG_INFINITY),
    };
    for slot in 0..mission.agents.len() {
        track(slot)?.into_iter().for_each(|p| b.add(p));
    }
    for agent in &mission.agents {
        b.add((agent.initial_pos_m[0], agent.initial_pos_m[1]));
    }
    for area in &mission.areas {
        area_corners(area).into_iter().for_each(|p| b.add(p));
    }
    obstacles.iter().flatten().for_each(|p| b.add(*p));
    let ((x0, x1), (y0, y1)) = (b.x, b.y);
    let span_m = ((x1 - x0).max(y1 - y0) * 1.15).max(2.0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    Ok(Frame {
        x_m: cx - span_m / 2.0..cx + span_m / 2.0,
        y_m: cy - span_m / 2.0..cy + span_m / 2.0,
        span_m,
    })
}

/// The titled chart over `frame`, with its axes and grid.
fn axes<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    mission: &Mission,
    summary: &Summary,
    frame: &Frame,
) -> Result<TopView<'a, 'b>, String> {
    let title = format!(
        "{} — trajectories from above, {:.1} s",
        short_name(&mission.source),
        summary.sim_time_s
    );
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(frame.x_m.clone(), frame.y_m.clone())
        .map_err(|x| err(&x))?;
    chart
        .configure_mesh()
        .x_desc("x (east), m")
        .y_desc("y (north), m")
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| err(&x))?;
    Ok(chart)
}

/// The areas to explore, shaded green with a darker outline.
fn draw_areas(chart: &mut TopView, mission: &Mission) -> Result<(), String> {
    for area in &mission.areas {
        let mut corners = area_corners(area).to_vec();
        corners.push(corners[0]);
        chart
            .draw_series(std::iter::once(Polygon::new(
                corners.clone(),
                RGBColor(120, 170, 120).mix(0.15),
            )))
            .map_err(|x| err(&x))?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                corners,
                RGBColor(60, 130, 60).stroke_width(2),
            )))
            .map_err(|x| err(&x))?;
    }
    Ok(())
}

/// The obstacles' outlines, shaded grey.
fn draw_obstacles(chart: &mut TopView, obstacles: &[Vec<(f64, f64)>]) -> Result<(), String> {
    for outline in obstacles {
        let mut closed = outline.clone();
        if let Some(first) = outline.first() {
            closed.push(*first);
        }
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline.clone(),
                RGBColor(110, 110, 110).mix(0.45),
            )))
            .map_err(|x| err(&x))?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                closed,
                RGBColor(70, 70, 70).stroke_width(1),
            )))
            .map_err(|x| err(&x))?;
    }
    Ok(())
}

/// Every UAV in its colour, one after the other: its track (in the legend when `legend`),
/// a ring at the start, and a dot at the end or, for one that died, a cross with its cause.
fn draw_tracks(
    chart: &mut TopView,
    mission: &Mission,
    summary: &Summary,
    track: &TrackSource,
    span_m: f64,
    legend: bool,
) -> Result<(), String> {
    let mut death_labels: Vec<(f64, f64)> = Vec::new();
    for (slot, agent) in mission.agents.iter().enumerate() {
        let color = Palette99::pick(slot).to_rgba();
        let series = chart
            .draw_series(LineSeries::new(track(slot)?, color.stroke_width(2)))
            .map_err(|x| err(&x))?;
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
            .map_err(|x| err(&x))?;
        let record = summary.agents.get(slot);
        let end = record
            .map(|r| (r.final_position_m[0], r.final_position_m[1]))
            .unwrap_or(start);
        match record.filter(|r| r.status != AgentStatus::Alive) {
            Some(dead) => draw_death(chart, agent.id, dead.cause, end, span_m, &mut death_labels)?,
            None => {
                chart
                    .draw_series(std::iter::once(Circle::new(end, 4, color.filled())))
                    .map_err(|x| err(&x))?;
            }
        }
    }
    Ok(())
}

/// A red cross where agent `id` ended, with its id and cause beside it; labels of deaths at
/// one place (a collision) go one under the other (`death_labels`: where the earlier ones
/// are).
fn draw_death(
    chart: &mut TopView,
    id: u32,
    cause: Option<DeathCause>,
    end: (f64, f64),
    span_m: f64,
    death_labels: &mut Vec<(f64, f64)>,
) -> Result<(), String> {
    chart
        .draw_series(std::iter::once(Cross::new(end, 8, RED.stroke_width(3))))
        .map_err(|x| err(&x))?;
    let Some(cause) = cause else {
        return Ok(());
    };
    let label = format!("{id} {}", cause_name(cause));
    let near = death_labels
        .iter()
        .filter(|(x, y)| (x - end.0).hypot(y - end.1) < span_m * 0.02)
        .count() as i32;
    death_labels.push(end);
    let text = EmptyElement::at(end)
        + Text::new(
            label,
            (10, -8 + 15 * near),
            ("sans-serif", 14).into_font().color(&RED),
        );
    chart
        .draw_series(std::iter::once(text))
        .map_err(|x| err(&x))?;
    Ok(())
}
