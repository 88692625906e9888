//! The sweep's plots: for each swept key, the main indexes against its values (mean and
//! 95 % confidence interval), one line per combination of the other keys' values; and a
//! box plot of the main index per combination.

use crate::plan::Plan;
use crate::table::{Row, SweepSummary, metric_names};
use charts::{draw_legend, draw_png, register_font};
use plotters::data::Quartiles;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The indexes plotted against each key, with their axis labels, where runs have them.
const INDEXES: [(&str, &str); 5] = [
    (
        "coverage_fraction",
        "coverage at the base station (fraction)",
    ),
    ("time_to_90_s", "time to 90 % coverage, s"),
    ("time_to_99_s", "time to 99 % coverage, s"),
    ("recovered_area_m2", "lost ground recovered, m²"),
    ("alive", "UAVs alive at the end"),
];

/// Side of a panel, px.
const PANEL: (u32, u32) = (620, 400);

fn err(e: &dyn std::fmt::Display) -> String {
    e.to_string()
}

/// The indexes that some combination has.
fn present(summary: &SweepSummary) -> Vec<(&'static str, &'static str)> {
    INDEXES
        .into_iter()
        .filter(|(metric, _)| {
            summary
                .combinations
                .iter()
                .any(|c| c.metrics.iter().any(|m| m.metric == *metric))
        })
        .collect()
}

/// Mean and interval of `metric` in combination `c`.
fn point(summary: &SweepSummary, c: usize, metric: &str) -> Option<(f64, f64, f64)> {
    let m = summary.combinations[c]
        .metrics
        .iter()
        .find(|m| m.metric == metric)?;
    let s = &m.stats;
    Some((
        s.mean,
        s.ci95_low.unwrap_or(s.mean),
        s.ci95_high.unwrap_or(s.mean),
    ))
}

/// Draws every plot into `dir`; returns the files written.
pub fn draw_all(
    dir: &Path,
    plan: &Plan,
    summary: &SweepSummary,
    rows: &[Row],
) -> Result<Vec<PathBuf>, String> {
    register_font();
    let mut written = Vec::new();
    let indexes = present(summary);
    if !indexes.is_empty() {
        for k in 0..plan.keys.len() {
            let path = dir.join(format!("{}.png", file_stem(&plan.labels[k])));
            against_key(&path, plan, summary, k, &indexes)?;
            written.push(path);
        }
    }
    if let Some(&(metric, label)) = indexes.first() {
        let path = dir.join("boxplot.png");
        if boxplot(&path, plan, rows, metric, label)? {
            written.push(path);
        }
    }
    Ok(written)
}

fn file_stem(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The combination with key `k` at value `v` and the other keys as in `others`.
fn combination_with(plan: &Plan, k: usize, v: usize, others: &[usize]) -> Option<usize> {
    plan.combinations.iter().position(|c| {
        c[k] == v
            && c.iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, &x)| x)
                .eq(others.iter().copied())
    })
}

/// The other keys' value combinations, in plan order, none twice.
fn series_of(plan: &Plan, k: usize) -> Vec<Vec<usize>> {
    let mut series: Vec<Vec<usize>> = Vec::new();
    for c in &plan.combinations {
        let others: Vec<usize> = c
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, &x)| x)
            .collect();
        if !series.contains(&others) {
            series.push(others);
        }
    }
    series
}

fn series_label(plan: &Plan, k: usize, others: &[usize]) -> String {
    if others.is_empty() {
        return "mean, 95 % confidence interval".into();
    }
    (0..plan.keys.len())
        .filter(|&i| i != k)
        .zip(others)
        .map(|(i, &v)| format!("{}={}", plan.labels[i], plan.keys[i].values[v]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// One PNG: a panel per index against the values of key `k`.
fn against_key(
    path: &Path,
    plan: &Plan,
    summary: &SweepSummary,
    k: usize,
    indexes: &[(&str, &str)],
) -> Result<(), String> {
    let columns = indexes.len().min(2) as u32;
    let rows = indexes.len().div_ceil(2) as u32;
    let size = (PANEL.0 * columns, PANEL.1 * rows + 40);
    let values = &plan.keys[k].values;
    let series = series_of(plan, k);
    draw_png(path, size, |root| {
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (title, body) = root.split_vertically(40);
        title
            .titled(
                &format!(
                    "{} — mean of {} seed(s) per point, 95 % confidence interval",
                    plan.labels[k],
                    summary.seeds.len()
                ),
                ("sans-serif", 20),
            )
            .map_err(|e| err(&e))?;
        let panels = body.split_evenly((rows as usize, columns as usize));
        for (panel, &(metric, label)) in panels.iter().zip(indexes) {
            let points: Vec<Vec<(f64, f64, f64, f64)>> = series
                .iter()
                .enumerate()
                .map(|(s, others)| {
                    let dx = if series.len() > 1 {
                        (s as f64 - (series.len() - 1) as f64 / 2.0) * 0.25 / series.len() as f64
                    } else {
                        0.0
                    };
                    (0..values.len())
                        .filter_map(|v| {
                            let c = combination_with(plan, k, v, others)?;
                            let (mean, low, high) = point(summary, c, metric)?;
                            Some((v as f64 + dx, mean, low, high))
                        })
                        .collect()
                })
                .collect();
            let all = points.iter().flatten();
            let low = all.clone().map(|p| p.2).fold(f64::INFINITY, f64::min);
            let high = all.map(|p| p.3).fold(f64::NEG_INFINITY, f64::max);
            let (low, high) = if low.is_finite() {
                (low, high)
            } else {
                (0.0, 1.0)
            };
            let pad = ((high - low) * 0.1).max(high.abs() * 0.02).max(1e-3);
            let n = values.len() as f64;
            // Over a span of n with n labels, plotters puts its labels at the whole numbers:
            // one at each value.
            let x = -0.5..n - 0.5;
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(38)
                .y_label_area_size(60)
                .build_cartesian_2d(x, (low - pad)..(high + pad))
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc(plan.labels[k].as_str())
                .y_desc(label)
                .x_labels(values.len())
                .x_label_formatter(&|x| {
                    let v = x.round();
                    if (x - v).abs() < 1e-9 && v >= 0.0 && (v as usize) < values.len() {
                        values[v as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| err(&e))?;
            for (s, line) in points.iter().enumerate() {
                let colour = Palette99::pick(s).to_rgba();
                chart
                    .draw_series(line.iter().map(|&(x, mean, low, high)| {
                        ErrorBar::new_vertical(x, low, mean, high, colour.stroke_width(2), 10)
                    }))
                    .map_err(|e| err(&e))?;
                chart
                    .draw_series(LineSeries::new(
                        line.iter().map(|&(x, mean, _, _)| (x, mean)),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| err(&e))?
                    .label(series_label(plan, k, &series[s]))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
                    });
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
        }
        Ok(())
    })
}

/// A box per combination of `metric` over its completed runs; false when none has it.
fn boxplot(
    path: &Path,
    plan: &Plan,
    rows: &[Row],
    metric: &str,
    label: &str,
) -> Result<bool, String> {
    let Some(m) = metric_names().iter().position(|n| n == metric) else {
        return Ok(false);
    };
    let boxes: Vec<(String, Vec<f64>)> = (0..plan.combinations.len())
        .map(|c| {
            let values = rows
                .iter()
                .filter(|r| plan.runs[r.run].combination == c && r.outcome.end == "completed")
                .filter_map(|r| r.metrics[m].as_ref().and_then(|n| n.as_f64()))
                .collect();
            (plan.describe(c), values)
        })
        .collect();
    let all = boxes.iter().flat_map(|(_, v)| v.iter().copied());
    let low = all.clone().fold(f64::INFINITY, f64::min);
    let high = all.fold(f64::NEG_INFINITY, f64::max);
    if !low.is_finite() {
        return Ok(false);
    }
    let pad = ((high - low) * 0.1).max(high.abs() * 0.02).max(1e-3);
    let n = boxes.len();
    let longest = boxes
        .iter()
        .map(|(l, _)| l.chars().count())
        .max()
        .unwrap_or(0);
    let label_px = (longest as u32 * 8 + 20).clamp(80, 520);
    let size = (label_px + 640, 110 + 44 * n as u32);
    draw_png(path, size, |root| {
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{label} — each run of each combination"),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(label_px)
            // As in the line plots: n labels over a span of n fall on the whole numbers.
            .build_cartesian_2d(
                ((low - pad) as f32)..((high + pad) as f32),
                -0.5_f32..(n as f32 - 0.5),
            )
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(label)
            .y_labels(n)
            .y_label_formatter(&|y| {
                let i = y.round();
                if (y - i).abs() < 1e-4 && i >= 0.0 {
                    // The first combination on top, as in the tables.
                    boxes
                        .len()
                        .checked_sub(i as usize + 1)
                        .and_then(|row| boxes.get(row))
                        .map(|(l, _)| l.clone())
                        .unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        chart
            .draw_series(
                boxes
                    .iter()
                    .enumerate()
                    .filter(|(_, (_, v))| !v.is_empty())
                    .map(|(i, (_, values))| {
                        Boxplot::new_horizontal((n - 1 - i) as f32, &Quartiles::new(values))
                            .width(20)
                            .style(Palette99::pick(i).stroke_width(2))
                    }),
            )
            .map_err(|e| err(&e))?;
        Ok(())
    })?;
    Ok(true)
}
