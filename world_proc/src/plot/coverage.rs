//! `coverage.png` (the base station's coverage over time, failures marked) and
//! `coverage_map.png` (every cell by who covered it and when; lost and recovered cells).

use crate::coverage::{Coverage, Sample};
use crate::results::Summary;
use charts::{area_corners, draw_legend, draw_png, register_font, short_name};
use model::mission::Mission;
use model::outcome::cause_name;
use plotters::prelude::*;
use std::path::Path;

fn err(e: &dyn std::fmt::Display) -> String {
    e.to_string()
}

/// Colour of the UAV with mission id `id`: the same as in `trajectories.png`.
fn uav_colour(mission: &Mission, id: u32) -> RGBColor {
    let slot = mission.agents.iter().position(|a| a.id == id).unwrap_or(0);
    let c = Palette99::pick(slot).to_rgba();
    RGBColor(c.0, c.1, c.2)
}

/// Early (pale yellow) to late (dark blue), for `t` in [0, 1].
fn time_colour(t: f64) -> RGBColor {
    let stops = [
        (255.0, 237.0, 160.0),
        (65.0, 182.0, 196.0),
        (37.0, 52.0, 148.0),
    ];
    let t = t.clamp(0.0, 1.0) * 2.0;
    let (a, b, f) = if t < 1.0 {
        (stops[0], stops[1], t)
    } else {
        (stops[1], stops[2], t - 1.0)
    };
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

const LOST: RGBColor = RGBColor(215, 40, 40);
const UNCOVERED: RGBColor = RGBColor(225, 225, 225);

/// Coverage of every area and in total over time (`samples`, in time order), the lost and
/// recovered area, and a line at every UAV's death.
pub fn coverage_over_time(
    path: &Path,
    mission: &Mission,
    summary: &Summary,
    samples: &[Sample],
) -> Result<(), String> {
    register_font();
    let end_s = summary.sim_time_s.max(1e-3);
    let cells_m2: f64 = summary.coverage.as_ref().map_or(0.0, |c| {
        c.areas.iter().map(|a| a.cells as f64).sum::<f64>() * c.cell_size_m.powi(2)
    });
    let area_max = samples
        .iter()
        .map(|s| s.lost_area_m2.max(s.recovered_area_m2))
        .fold(0.0, f64::max)
        .max(cells_m2 * 0.01)
        .max(1.0)
        * 1.5;

    draw_png(path, (1000, 620), |root| {
        root.fill(&WHITE).map_err(|x| err(&x))?;
        let mut caption = format!(
            "{} — coverage at the base station",
            short_name(&mission.source)
        );
        if let Some(c) = &summary.coverage {
            caption.push_str(&format!(": {:.1} %", c.total_fraction * 100.0));
        }
        let mut chart = ChartBuilder::on(root)
            .caption(caption, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .right_y_label_area_size(65)
            .build_cartesian_2d(0.0..end_s, 0.0..105.0)
            .map_err(|x| err(&x))?
            .set_secondary_coord(0.0..end_s, 0.0..area_max);
        chart
            .configure_mesh()
            .x_desc("simulated time, s")
            .y_desc("cells held by the base station, %")
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|x| err(&x))?;
        chart
            .configure_secondary_axes()
            .y_desc("lost / recovered ground, m²")
            .draw()
            .map_err(|x| err(&x))?;

        let areas = mission.areas.len();
        if areas > 1 {
            for (a, area) in mission.areas.iter().enumerate() {
                let colour = Palette99::pick(a + 20).to_rgba();
                chart
                    .draw_series(LineSeries::new(
                        samples
                            .iter()
                            .map(|s| (s.time_s, s.area_fractions[a] * 100.0)),
                        colour.stroke_width(2),
                    ))
                    .map_err(|x| err(&x))?
                    .label(format!("area {}", area.id))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
                    });
            }
        }
        chart
            .draw_series(LineSeries::new(
                samples.iter().map(|s| (s.time_s, s.total_fraction * 100.0)),
                BLACK.stroke_width(3),
            ))
            .map_err(|x| err(&x))?
            .label("all areas")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(3)));
        chart
            .draw_secondary_series(LineSeries::new(
                samples.iter().map(|s| (s.time_s, s.lost_area_m2)),
                LOST.stroke_width(2),
            ))
            .map_err(|x| err(&x))?
            .label("lost with a failed UAV (right axis)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], LOST.stroke_width(3)));
        let green = RGBColor(40, 150, 60);
        chart
            .draw_secondary_series(LineSeries::new(
                samples.iter().map(|s| (s.time_s, s.recovered_area_m2)),
                green.stroke_width(2),
            ))
            .map_err(|x| err(&x))?
            .label("recovered (right axis)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], green.stroke_width(3))
            });

        // A dashed line and a label at every death; labels of close deaths go one under another.
        let mut deaths: Vec<(f64, String)> = summary
            .agents
            .iter()
            .filter_map(|a| {
                let t = a.death_time_s?;
                let cause = a.cause.map_or("dead", cause_name);
                Some((t, format!("UAV {} {cause}", a.id)))
            })
            .collect();
        deaths.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (k, (t, label)) in deaths.iter().enumerate() {
            let dashes = (0..40).map(|i| {
                let y0 = i as f64 * 105.0 / 40.0;
                PathElement::new(
                    vec![(*t, y0), (*t, y0 + 105.0 / 80.0)],
                    LOST.stroke_width(2),
                )
            });
            chart.draw_series(dashes).map_err(|x| err(&x))?;
            let text = EmptyElement::at((*t, 100.0))
                + Text::new(
                    label.clone(),
                    (5, 18 * (k as i32 % 4)),
                    ("sans-serif", 14).into_font().color(&LOST),
                );
            chart
                .draw_series(std::iter::once(text))
                .map_err(|x| err(&x))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(|x| err(&x))?;
        Ok(())
    })
}

/// The areas from above, twice: every cell coloured by the UAV whose picture of it reached
/// the base station first, then by when. Cells lost with a failed UAV and never recovered are
/// red; recovered cells are outlined in black; cells never covered are grey.
pub fn coverage_map(
    path: &Path,
    mission: &Mission,
    summary: &Summary,
    coverage: &Coverage,
) -> Result<(), String> {
    register_font();
    let corners: Vec<(f64, f64)> = mission.areas.iter().flat_map(area_corners).collect();
    let min = |f: fn(&(f64, f64)) -> f64| corners.iter().map(f).fold(f64::INFINITY, f64::min);
    let max = |f: fn(&(f64, f64)) -> f64| corners.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1, y0, y1) = (min(|c| c.0), max(|c| c.0), min(|c| c.1), max(|c| c.1));
    let span = ((x1 - x0).max(y1 - y0) * 1.1).max(2.0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let end_s = summary.sim_time_s.max(1e-3);

    draw_png(path, (1500, 800), |root| {
        root.fill(&WHITE).map_err(|x| err(&x))?;
        let root = root
            .titled(
                &format!(
                    "{} — coverage map: red lost with a failed UAV, black outline recovered, grey never covered",
                    short_name(&mission.source)
                ),
                ("sans-serif", 20),
            )
            .map_err(|x| err(&x))?;
        let (left, right) = root.split_horizontally(750);
        for (panel, by_time) in [(left, false), (right, true)] {
            let caption = if by_time {
                format!("by time of arrival (pale 0 s → dark {end_s:.0} s)")
            } else {
                "by UAV".to_string()
            };
            let mut chart = ChartBuilder::on(&panel)
                .caption(caption, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(35)
                .y_label_area_size(50)
                .build_cartesian_2d(
                    cx - span / 2.0..cx + span / 2.0,
                    cy - span / 2.0..cy + span / 2.0,
                )
                .map_err(|x| err(&x))?;
            chart
                .configure_mesh()
                .x_desc("x (east), m")
                .y_desc("y (north), m")
                .light_line_style(RGBColor(240, 240, 240))
                .draw()
                .map_err(|x| err(&x))?;
            let mut outlines = Vec::new();
            let cells = coverage
                .cells()
                .map(|(grid, c, received, lost, recovered)| {
                    let (u, v) = grid.cell_centre(c);
                    let h = grid.cell_m / 2.0;
                    let square: Vec<(f64, f64)> = [(-h, -h), (h, -h), (h, h), (-h, h)]
                        .iter()
                        .map(|(du, dv)| grid.to_world(u + du, v + dv))
                        .collect();
                    let colour = match received {
                        Some((_, tick)) if by_time => time_colour(model::sim_time_s(tick) / end_s),
                        Some((id, _)) => uav_colour(mission, id),
                        None if lost => LOST,
                        None => UNCOVERED,
                    };
                    if recovered {
                        let mut closed = square.clone();
                        closed.push(square[0]);
                        outlines.push(closed);
                    }
                    Polygon::new(square, colour.filled())
                });
            chart.draw_series(cells).map_err(|x| err(&x))?;
            chart
                .draw_series(
                    outlines
                        .into_iter()
                        .map(|o| PathElement::new(o, BLACK.stroke_width(2))),
                )
                .map_err(|x| err(&x))?;
            for area in &mission.areas {
                let mut c = area_corners(area).to_vec();
                c.push(c[0]);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        c,
                        RGBColor(60, 60, 60).stroke_width(1),
                    )))
                    .map_err(|x| err(&x))?;
            }
            if !by_time && mission.agents.len() <= 16 {
                for agent in &mission.agents {
                    let colour = uav_colour(mission, agent.id);
                    chart
                        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                        .map_err(|x| err(&x))?
                        .label(format!("UAV {}", agent.id))
                        .legend(move |(x, y)| {
                            Rectangle::new([(x, y - 6), (x + 12, y + 6)], colour.filled())
                        });
                }
                draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)?;
            }
        }
        Ok(())
    })
}
