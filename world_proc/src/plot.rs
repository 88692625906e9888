//! `trajectories.png`: the run seen from above.

use crate::results::Summary;
use plotters::prelude::*;
use protocol::mission::{Area, Mission};
use protocol::wire::AgentStatus;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans, shipped in `assets/fonts` (its licence beside it), so plots need no system
/// fonts.
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The shipped font is known to load; a failure would only leave text out.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Corners of an area to explore (x, y), in order round the rectangle.
pub fn area_corners(area: &Area) -> [(f64, f64); 4] {
    let h = area.heading_deg.to_radians();
    // Along the heading (clockwise from north) and across it, to the right.
    let along = (h.sin(), h.cos());
    let across = (h.cos(), -h.sin());
    let [cx, cy] = area.center_m;
    let [w, l] = area.size_m;
    let corner = |a: f64, b: f64| {
        (
            cx + along.0 * a * l / 2.0 + across.0 * b * w / 2.0,
            cy + along.1 * a * l / 2.0 + across.1 * b * w / 2.0,
        )
    };
    [
        corner(-1.0, -1.0),
        corner(-1.0, 1.0),
        corner(1.0, 1.0),
        corner(1.0, -1.0),
    ]
}

/// Outline from above of every obstacle: the convex hull of its vertices, m.
pub fn obstacle_outlines(mission: &Mission) -> Vec<Vec<(f64, f64)>> {
    mission
        .world
        .obstacles
        .iter()
        .filter_map(|o| {
            let mesh = mission::obj::load(Path::new(&o.model)).ok()?;
            let yaw = -o.heading_deg.to_radians();
            let (s, c) = yaw.sin_cos();
            let points: Vec<(f64, f64)> = mesh
                .vertices
                .iter()
                .map(|v| {
                    let (x, y) = (v[0] * o.scale, v[1] * o.scale);
                    (
                        o.position_m[0] + c * x - s * y,
                        o.position_m[1] + s * x + c * y,
                    )
                })
                .collect();
            Some(convex_hull(points))
        })
        .collect()
}

/// Andrew's monotone chain.
fn convex_hull(mut points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    points.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(points.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], *p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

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
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

fn short_name(source: &str) -> String {
    Path::new(source)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| source.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_corners_follow_the_heading() {
        // Heading 90° (east): the long side runs east-west.
        let area = Area {
            id: 1,
            center_m: [0.0, 0.0],
            size_m: [2.0, 10.0],
            heading_deg: 90.0,
        };
        let corners = area_corners(&area);
        let xs: Vec<f64> = corners.iter().map(|c| c.0).collect();
        let ys: Vec<f64> = corners.iter().map(|c| c.1).collect();
        let spread = |v: &[f64]| {
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - v.iter().copied().fold(f64::INFINITY, f64::min)
        };
        assert!((spread(&xs) - 10.0).abs() < 1e-9);
        assert!((spread(&ys) - 2.0).abs() < 1e-9);
    }
}
