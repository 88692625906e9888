//! The viewer's window: winit for the window and input, wgpu for the views (each drawn into a
//! texture that egui shows as an image) and for egui itself.

use crate::camera::ViewKind;
use crate::gpu::{Gpu, GpuError};
use crate::live::Live;
use crate::panels::{self, Pane};
use crate::render::{Camera, Frame, Renderer, Target, cleared_color};
use crate::session::Session;
use crate::views::View;
use std::sync::Arc;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

/// Why the window could not run.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// No display, or the event loop failed (over SSH without X: use --screenshot).
    #[error("cannot open a window: {0}")]
    Window(String),
    /// No graphics device.
    #[error(transparent)]
    Gpu(#[from] GpuError),
}

/// Opens a window on `session` with a first view of `first` (and the top view beside it),
/// and runs until the window is closed.
pub fn run(session: Session, first: ViewKind) -> Result<(), AppError> {
    run_live(Live::new(session), first)
}

/// Opens the window on a finished run, played from its results, until it is closed.
pub fn replay(replay: crate::replay::Replay, first: ViewKind) -> Result<(), AppError> {
    run_live(Live::replay(replay), first)
}

fn run_live(live: Live, first: ViewKind) -> Result<(), AppError> {
    protocol::signals::install_termination_handlers()
        .map_err(|e| AppError::Window(format!("cannot set up signal handling: {e}")))?;
    let event_loop = EventLoop::new().map_err(|e| AppError::Window(e.to_string()))?;
    let mut app = App {
        live,
        first,
        window: None,
        error: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| AppError::Window(e.to_string()))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// DejaVu Sans, shipped in `assets/fonts` (its licence beside it): egui's own fonts are not
/// in the registry for this version, and the viewer needs no system fonts either way.
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// egui's fonts: DejaVu Sans for both families, proportional and monospace.
fn fonts() -> egui::FontDefinitions {
    let mut fonts = egui::FontDefinitions::empty();
    fonts
        .font_data
        .insert("dejavu".into(), Arc::new(egui::FontData::from_static(FONT)));
    for family in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
        fonts.families.insert(family, vec!["dejavu".into()]);
    }
    fonts
}

/// The viewer's state between window events; the window once it is open.
struct App {
    live: Live,
    first: ViewKind,
    window: Option<WindowState>,
    error: Option<AppError>,
}

/// The open window, its surface and what draws into it.
struct WindowState {
    window: Arc<Window>,
    gpu: Gpu,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    egui_ctx: egui::Context,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    renderer: Renderer,
    panes: Vec<Pane>,
}

impl App {
    /// Opens the window with its surface, egui and the renderer, and the first panes.
    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<WindowState, AppError> {
        let attributes = Window::default_attributes()
            .with_title(format!("uavsim — {}", self.live.run_name()))
            .with_inner_size(winit::dpi::LogicalSize::new(1440.0, 860.0));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| AppError::Window(e.to_string()))?,
        );
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(event_loop.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| GpuError::Surface(e.to_string()))?;
        let gpu = Gpu::new(instance, Some(&surface))?;
        let caps = surface.get_capabilities(&gpu.adapter);
        // egui paints in gamma space: a non-sRGB surface shows its colours as meant.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| GpuError::Surface("the surface supports no format".into()))?;
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&gpu.device, &config);
        let egui_ctx = egui::Context::default();
        egui_ctx.set_fonts(fonts());
        let egui_state = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let egui_renderer =
            egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        let renderer = Renderer::new(&gpu.device, &self.live.scene);
        let mut panes = vec![Pane::new(View::framing(self.first, &self.live.scene))];
        if self.first != ViewKind::Top {
            panes.push(Pane::new(View::framing(ViewKind::Top, &self.live.scene)));
        }
        Ok(WindowState {
            window,
            gpu,
            surface,
            config,
            egui_ctx,
            egui_state,
            egui_renderer,
            renderer,
            panes,
        })
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(w) => self.window = Some(w),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(w) = self.window.as_mut() else {
            return;
        };
        let response = w.egui_state.on_window_event(&w.window, &event);
        match event {
            WindowEvent::CloseRequested | WindowEvent::Destroyed => {
                // A UAV flown by hand goes back to its behaviour with the viewer.
                self.live.release();
                event_loop.exit();
            }
            WindowEvent::Resized(size) => {
                w.config.width = size.width.max(1);
                w.config.height = size.height.max(1);
                w.surface.configure(&w.gpu.device, &w.config);
                w.window.request_redraw();
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = frame(w, &mut self.live) {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
            _ => {
                if response.repaint {
                    w.window.request_redraw();
                }
            }
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        // Ctrl-C or SIGTERM: close as the window's close button does.
        if protocol::signals::termination_signal().is_some() {
            self.live.release();
            event_loop.exit();
            return;
        }
        // The run moves on its own: draw continuously (vsync paces it).
        if let Some(w) = &self.window {
            w.window.request_redraw();
        }
    }
}

/// What the window shows where no panel or view covers it.
const WINDOW_BACKGROUND: [f64; 3] = [0.1, 0.1, 0.1];

/// One frame: read the run, draw every pane into its texture, lay out egui, present.
fn frame(w: &mut WindowState, live: &mut Live) -> Result<(), AppError> {
    live.update();
    let Some(surface_texture) = next_surface_texture(w) else {
        return Ok(());
    };
    let mut encoder = w
        .gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("uavsim frame"),
        });
    draw_views(w, live, &mut encoder);
    let output = run_panels(w, live);
    paint_egui(w, encoder, output, surface_texture);
    Ok(())
}

/// The window's next texture, or `None` when there is none this frame (the surface is then
/// set up again where it went out of date or was lost).
fn next_surface_texture(w: &mut WindowState) -> Option<wgpu::SurfaceTexture> {
    match w.surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
            Some(t)
        }
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            w.surface.configure(&w.gpu.device, &w.config);
            None
        }
        // Timeout or occluded: try again at the next frame.
        _ => None,
    }
}

/// Every pane's view into its target, at the size egui gave the pane last frame.
fn draw_views(w: &mut WindowState, live: &Live, encoder: &mut wgpu::CommandEncoder) {
    let device = &w.gpu.device;
    let queue = &w.gpu.queue;
    let empty = Vec::new();
    let bodies = live.snapshot.as_ref().map_or(&empty, |s| &s.bodies);
    let frame_data = Frame {
        bodies,
        coverage: live.coverage.as_ref(),
        selected: live.selected,
        trails: &live.trails,
        sim_time_s: live.snapshot.as_ref().map_or(0.0, |s| s.header.sim_time_s),
        estimate_m: live
            .selected
            .and_then(|id| live.entry(id))
            .and_then(|e| e.estimate_m),
    };
    w.renderer.prepare(device, queue, &live.scene, &frame_data);
    for (k, pane) in w.panes.iter_mut().enumerate() {
        let (width_px, height_px) = pane.wanted_px;
        fit_target(device, &mut w.egui_renderer, pane);
        let Some(target) = &pane.target else { continue };
        let aspect = f64::from(width_px) / f64::from(height_px.max(1));
        if let Some(clip) = pane.view.clip_from_world(&live.scene, bodies, aspect) {
            let camera = Camera {
                view: k,
                clip_from_world: clip,
                clear: pane.view.clear_color(),
            };
            w.renderer.draw(device, queue, encoder, target, &camera);
        }
    }
}

/// Makes `pane`'s target anew (and shows it in the pane's egui texture) when it has none or
/// egui asked for another size.
fn fit_target(device: &wgpu::Device, egui_renderer: &mut egui_wgpu::Renderer, pane: &mut Pane) {
    let (width_px, height_px) = pane.wanted_px;
    if pane
        .target
        .as_ref()
        .is_some_and(|t| t.size == (width_px, height_px))
    {
        return;
    }
    let target = Target::new(device, width_px, height_px);
    match pane.texture {
        Some(id) => egui_renderer.update_egui_texture_from_wgpu_texture(
            device,
            &target.color_view,
            wgpu::FilterMode::Linear,
            id,
        ),
        None => {
            pane.texture = Some(egui_renderer.register_native_texture(
                device,
                &target.color_view,
                wgpu::FilterMode::Linear,
            ));
        }
    }
    pane.target = Some(target);
}

/// Lays out the panels on this frame's input, frees the textures of panes closed in them,
/// and hands egui's requests (cursor, clipboard) to the window.
fn run_panels(w: &mut WindowState, live: &mut Live) -> egui::FullOutput {
    let raw = w.egui_state.take_egui_input(&w.window);
    let ppp = w.egui_ctx.pixels_per_point();
    let panes = &mut w.panes;
    let mut output = w
        .egui_ctx
        .run_ui(raw, |ui| panels::show(ui, live, panes, ppp));
    for pane in w.panes.iter_mut().filter(|p| p.closed) {
        if let Some(id) = pane.texture.take() {
            w.egui_renderer.free_texture(&id);
        }
    }
    w.egui_state
        .handle_platform_output(&w.window, std::mem::take(&mut output.platform_output));
    output
}

/// Paints egui's `output` over the window's background into `surface_texture`, submits
/// `encoder` (the views first) and presents.
fn paint_egui(
    w: &mut WindowState,
    mut encoder: wgpu::CommandEncoder,
    output: egui::FullOutput,
    surface_texture: wgpu::SurfaceTexture,
) {
    let device = &w.gpu.device;
    let queue = &w.gpu.queue;
    let jobs = w
        .egui_ctx
        .tessellate(output.shapes, output.pixels_per_point);
    for (id, deltas) in &output.textures_delta.set {
        for delta in deltas {
            w.egui_renderer.update_texture(device, queue, *id, delta);
        }
    }
    let screen = egui_wgpu::ScreenDescriptor {
        size_in_pixels: [w.config.width, w.config.height],
        pixels_per_point: output.pixels_per_point,
    };
    let extra = w
        .egui_renderer
        .update_buffers(device, queue, &mut encoder, &jobs, &screen);
    let view = surface_texture
        .texture
        .create_view(&wgpu::TextureViewDescriptor::default());
    {
        let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("uavsim egui"),
            color_attachments: &[Some(cleared_color(&view, WINDOW_BACKGROUND))],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        // egui's renderer wants a pass that does not borrow the encoder.
        let mut pass = pass.forget_lifetime();
        w.egui_renderer.render(&mut pass, &jobs, &screen);
    }
    queue.submit(extra.into_iter().chain([encoder.finish()]));
    w.window.pre_present_notify();
    queue.present(surface_texture);
    for id in &output.textures_delta.free {
        w.egui_renderer.free_texture(id);
    }
}
