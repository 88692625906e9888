//! `uavsim view SIM --screenshot FILE`: one frame of the live state, drawn offscreen and
//! written as a PNG, without a window (on a machine without a GPU through lavapipe).

use crate::camera::ViewKind;
use crate::gpu::{Gpu, GpuError};
use crate::render::{Camera, Frame, Renderer, Target};
use crate::scene::Scene;
use crate::session::Session;
use crate::views::View;
use core::time::Duration;
use std::path::{Path, PathBuf};

/// What to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenshotOptions {
    /// The view.
    pub view: ViewKind,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
}

impl Default for ScreenshotOptions {
    /// The 3D view, 1280 × 720.
    fn default() -> Self {
        Self {
            view: ViewKind::Orbit,
            width: 1280,
            height: 720,
        }
    }
}

/// Why no screenshot was written.
#[derive(Debug, thiserror::Error)]
pub enum ScreenshotError {
    /// The world published no state in time.
    #[error("the simulation published no state within {0:?}")]
    NoState(Duration),
    /// A chase view of a UAV that is not in the run.
    #[error("no UAV with id {0} in the run")]
    UnknownAgent(u32),
    /// A size of zero, or beyond what the device can draw.
    #[error("cannot draw {width} x {height} pixels (at most {max} on a side)")]
    Size {
        /// Asked width.
        width: u32,
        /// Asked height.
        height: u32,
        /// The device's limit.
        max: u32,
    },
    /// No device.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// The PNG could not be written.
    #[error("cannot write {path}: {detail}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        detail: String,
    },
}

/// What was drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Shot {
    /// The tick of the state drawn.
    pub tick: u64,
    /// The adapter that drew it.
    pub adapter: String,
}

/// Draws `session`'s latest state as `options` says into RGBA pixels.
pub fn render(
    session: &Session,
    options: &ScreenshotOptions,
) -> Result<(Vec<u8>, Shot), ScreenshotError> {
    let wait = Duration::from_secs(5);
    let snapshot = session
        .wait_for_state(wait)
        .ok_or(ScreenshotError::NoState(wait))?;
    // A run without coverage, or one that ends meanwhile, is drawn without the overlay.
    let coverage = session.coverage().ok().flatten();
    let scene = Scene::new(&session.mission, session.working_dir.as_deref());
    render_state(&scene, &snapshot, coverage.as_ref(), options)
}

/// Draws a replay's state at `t_s` (the last sample at or before it) into RGBA pixels;
/// relative model paths start from the current folder.
pub fn render_replay(
    replay: &crate::replay::Replay,
    t_s: f64,
    options: &ScreenshotOptions,
) -> Result<(Vec<u8>, Shot), ScreenshotError> {
    let snapshot = replay.snapshot_at(t_s);
    let scene = Scene::new(&replay.mission, None);
    render_state(&scene, &snapshot, replay.coverage_at(t_s), options)
}

/// Draws `snapshot` in `scene` as `options` says into RGBA pixels.
fn render_state(
    scene: &Scene,
    snapshot: &crate::session::Snapshot,
    coverage: Option<&protocol::control::CoverageCells>,
    options: &ScreenshotOptions,
) -> Result<(Vec<u8>, Shot), ScreenshotError> {
    if let ViewKind::Chase(id) = options.view
        && !snapshot.bodies.iter().any(|b| b.agent_id == id)
    {
        return Err(ScreenshotError::UnknownAgent(id));
    }
    let gpu = Gpu::headless()?;
    let max = gpu.device.limits().max_texture_dimension_2d;
    if options.width == 0 || options.height == 0 || options.width > max || options.height > max {
        return Err(ScreenshotError::Size {
            width: options.width,
            height: options.height,
            max,
        });
    }
    let mut renderer = Renderer::new(&gpu.device, scene);
    let frame = Frame {
        bodies: &snapshot.bodies,
        coverage,
        selected: None,
        trails: &[],
        sim_time_s: snapshot.header.sim_time_s,
        estimate_m: None,
    };
    renderer.prepare(&gpu.device, &gpu.queue, scene, &frame);
    let target = Target::new(&gpu.device, options.width, options.height);
    let view = View::framing(options.view, scene);
    let aspect = f64::from(options.width) / f64::from(options.height);
    let clip = view
        .clip_from_world(scene, &snapshot.bodies, aspect)
        .ok_or(ScreenshotError::UnknownAgent(match options.view {
            ViewKind::Chase(id) => id,
            _ => 0,
        }))?;
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("uavsim screenshot"),
        });
    let camera = Camera {
        view: 0,
        clip_from_world: clip,
        clear: view.clear_color(),
    };
    renderer.draw(&gpu.device, &gpu.queue, &mut encoder, &target, &camera);
    gpu.queue.submit([encoder.finish()]);
    let pixels = gpu.read_rgba(&target.color, options.width, options.height)?;
    Ok((
        pixels,
        Shot {
            tick: snapshot.header.tick,
            adapter: gpu.describe(),
        },
    ))
}

/// Writes RGBA `pixels` of `width` × `height` to `path` as a PNG.
pub fn write_png(
    path: &Path,
    pixels: &[u8],
    width: u32,
    height: u32,
) -> Result<(), ScreenshotError> {
    let err = |detail: String| ScreenshotError::Write {
        path: path.to_path_buf(),
        detail,
    };
    // A folder that does not exist yet is made, as `--out` does for results.
    if let Some(folder) = path.parent().filter(|f| !f.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder).map_err(|e| err(e.to_string()))?;
    }
    let file = std::fs::File::create(path).map_err(|e| err(e.to_string()))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| err(e.to_string()))?;
    writer
        .write_image_data(pixels)
        .map_err(|e| err(e.to_string()))?;
    writer.finish().map_err(|e| err(e.to_string()))
}

/// Draws and writes a screenshot.
pub fn screenshot(
    session: &Session,
    options: &ScreenshotOptions,
    path: &Path,
) -> Result<Shot, ScreenshotError> {
    let (pixels, shot) = render(session, options)?;
    write_png(path, &pixels, options.width, options.height)?;
    Ok(shot)
}
