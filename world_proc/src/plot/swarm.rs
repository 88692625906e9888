//! `swarm.png`: the swarm metrics over time: order and union (both at most 1) on the left
//! axis, the algebraic connectivity on the right.

use crate::results::Summary;
use charts::{draw_png, register_font, short_name};
use model::mission::Mission;
use plotters::prelude::*;
use std::path::Path;

fn err(e: &dyn std::fmt::Display) -> String {
    e.to_string()
}

/// One sample of the plot: time s, order, union, algebraic connectivity (NaN where a
/// sample has none).
pub type SwarmPoint = (f64, f64, f64, f64);

/// Draws `points` (in time order).
pub fn swarm_over_time(
    path: &Path,
    mission: &Mission,
    summary: &Summary,
    points: &[SwarmPoint],
) -> Result<(), String> {
    register_font();
    let end_s = summary.sim_time_s.max(1e-3);
    let lambda_max = points
        .iter()
        .map(|p| p.3)
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.1;
    draw_png(path, (1000, 620), |root| {
        root.fill(&WHITE).map_err(|x| err(&x))?;
        let caption = format!("{} — swarm metrics", short_name(&mission.source));
        let mut chart = ChartBuilder::on(root)
            .caption(caption, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .right_y_label_area_size(65)
            .build_cartesian_2d(0.0..end_s, -1.05..1.05)
            .map_err(|x| err(&x))?
            .set_secondary_coord(0.0..end_s, 0.0..lambda_max);
        chart
            .configure_mesh()
            .x_desc("simulated time, s")
            .y_desc("order, union")
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|x| err(&x))?;
        chart
            .configure_secondary_axes()
            .y_desc("algebraic connectivity λ2")
            .draw()
            .map_err(|x| err(&x))?;
        let finite = |v: f64| v.is_finite();
        let order = RGBColor(31, 119, 180);
        chart
            .draw_series(LineSeries::new(
                points.iter().filter(|p| finite(p.1)).map(|p| (p.0, p.1)),
                order.stroke_width(2),
            ))
            .map_err(|x| err(&x))?
            .label("order")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], order.stroke_width(3))
            });
        let union = RGBColor(44, 160, 44);
        chart
            .draw_series(LineSeries::new(
                points.iter().filter(|p| finite(p.2)).map(|p| (p.0, p.2)),
                union.stroke_width(2),
            ))
            .map_err(|x| err(&x))?
            .label("union (largest group)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], union.stroke_width(3))
            });
        let lambda = RGBColor(214, 39, 40);
        chart
            .draw_secondary_series(LineSeries::new(
                points.iter().filter(|p| finite(p.3)).map(|p| (p.0, p.3)),
                lambda.stroke_width(2),
            ))
            .map_err(|x| err(&x))?
            .label("algebraic connectivity (right)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], lambda.stroke_width(3))
            });
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(|x| err(&x))?;
        Ok(())
    })
}
