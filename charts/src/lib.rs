//! What every picture of uavsim's results shares, drawn with plotters: the shipped font, PNG
//! files that keep their bytes, the legend, and the mission's areas and obstacles as outlines.
//! The world's plots (`trajectories.png`, `coverage.png`, `coverage_map.png`) and the sweep's
//! use it.

use model::coverage::Area;
use model::mission::Mission;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans, shipped in `assets/fonts` (its licence beside it), so plots need no system
/// fonts.
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the shipped font as `sans-serif` for plotters, once per process.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The shipped font is known to load; a failure would only leave text out.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Draws a picture of `size` pixels with `draw` and writes it to `path` as a PNG.
///
/// Plotters draws into memory here: its own file writer would bring in the whole `image`
/// crate (a fifth of the headless build). The encoder's settings are those `image` used
/// (fast compression, adaptive filtering from `Sub`), so the files keep their bytes.
pub fn draw_png<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), String>
where
    F: FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
{
    let mut rgb = vec![0_u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    write_rgb_png(path, size, &rgb).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn write_rgb_png(path: &Path, (width, height): (u32, u32), rgb: &[u8]) -> std::io::Result<()> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = png::Encoder::new(file, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::FilterType::Sub);
    encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(())
}

/// Draws the legend of `chart`'s labelled series at `position`, in the plots' one style.
pub fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font_px: u32,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", font_px))
        .draw()
        .map_err(|e| e.to_string())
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

/// The file name of a path as a mission names it (a behaviour, a mesh), for labels.
pub fn short_name(source: &str) -> String {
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
