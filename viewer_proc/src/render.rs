//! Draws the scene with wgpu into a colour texture (Rgba8Unorm, the format egui shows) and a
//! depth texture: the same code for window panes and for offscreen screenshots.
//!
//! Per frame, [`Renderer::prepare`] uploads what moved (UAV instances, coverage cells, lines);
//! then [`Renderer::draw`] draws one view of it into a target, as many times as there are
//! views, each with its own camera.

use crate::scene::{MeshData, Scene, Vertex};
use glam::{DMat4, DQuat, DVec3, Vec3};
use model::wire::{AgentStatus, BodyState};
use protocol::control::{CoverageCells, bit};
use wgpu::util::DeviceExt;

/// The colour format of every target.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// The depth format of every target.
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// UAV colours by slot, the same as the plots' (plotters' Palette99).
const PALETTE: [[u8; 3]; 12] = [
    [230, 25, 75],
    [60, 180, 75],
    [255, 225, 25],
    [0, 130, 200],
    [245, 130, 48],
    [145, 30, 180],
    [70, 240, 240],
    [240, 50, 230],
    [210, 245, 60],
    [250, 190, 190],
    [0, 128, 128],
    [230, 190, 255],
];

/// The colour of the UAV in `slot`, 0..1.
pub fn uav_color(slot: usize) -> [f32; 4] {
    let [r, g, b] = PALETTE[slot % PALETTE.len()];
    [
        f32::from(r) / 255.0,
        f32::from(g) / 255.0,
        f32::from(b) / 255.0,
        1.0,
    ]
}

/// Dead UAVs.
pub const DEAD_COLOR: [f32; 4] = [0.22, 0.22, 0.22, 1.0];
/// The sky behind the perspective views.
pub const SKY_COLOR: [f64; 3] = [0.78, 0.85, 0.93];
/// Flat ground.
const GROUND_COLOR: [f32; 4] = [0.62, 0.68, 0.58, 1.0];
/// A terrain mesh.
const TERRAIN_COLOR: [f32; 4] = [0.55, 0.62, 0.45, 1.0];
/// Obstacles.
const OBSTACLE_COLOR: [f32; 4] = [0.55, 0.55, 0.58, 1.0];
/// The base station.
const BASE_COLOR: [f32; 4] = [0.15, 0.2, 0.55, 1.0];
/// A cell no picture of which the base station holds.
const CELL_OPEN: [f32; 4] = [0.86, 0.86, 0.72, 1.0];
/// A cell the base station holds a picture of.
const CELL_HELD: [f32; 4] = [0.35, 0.72, 0.4, 1.0];
/// A cell whose only pictures died with a UAV.
const CELL_LOST: [f32; 4] = [0.85, 0.2, 0.2, 1.0];
/// Area outlines.
const AREA_LINE: [f32; 4] = [0.2, 0.45, 0.2, 1.0];
/// The 10 m grid on flat ground.
const GRID_LINE: [f32; 4] = [0.55, 0.6, 0.52, 1.0];
/// The selected UAV's ring and drop line.
const SELECTED_LINE: [f32; 4] = [1.0, 0.95, 0.2, 1.0];
/// The selected UAV's state estimate: orange.
const ESTIMATE_LINE: [f32; 4] = [1.0, 0.5, 0.1, 1.0];
/// The wind arrow: blue.
const WIND_LINE: [f32; 4] = [0.15, 0.45, 0.95, 1.0];

/// One instance of a mesh: where it is and its colour.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct Instance {
    world_from_model: [[f32; 4]; 4],
    color: [f32; 4],
}

impl Instance {
    /// An instance at `world_from_model` in `color`.
    fn new(world_from_model: DMat4, color: [f32; 4]) -> Self {
        Self {
            world_from_model: world_from_model.as_mat4().to_cols_array_2d(),
            color,
        }
    }
}

/// A line vertex.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct LineVertex {
    position: [f32; 3],
    color: [f32; 4],
}

/// A view's uniforms, as `scene.wgsl` reads them.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    clip_from_world: [[f32; 4]; 4],
    light: [f32; 4],
}

/// How one view of a frame is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Numbers the views of one frame (0, 1, ...): each has its own camera buffer.
    pub view: usize,
    /// Clip from world.
    pub clip_from_world: DMat4,
    /// What the target is cleared to (RGB 0..1).
    pub clear: [f64; 3],
}

/// What changes from frame to frame.
pub struct Frame<'a> {
    /// The bodies of the latest state.
    pub bodies: &'a [BodyState],
    /// Coverage from the world, when the mission scores it.
    pub coverage: Option<&'a CoverageCells>,
    /// The selected UAV's agent id.
    pub selected: Option<u32>,
    /// Recent positions of each UAV, by slot (drawn as trails).
    pub trails: &'a [Vec<[f32; 3]>],
    /// Simulated time of the state, s (the gusts of the wind arrow).
    pub sim_time_s: f64,
    /// Where the selected UAV believes it is (its state estimate), when its sensors are
    /// not ideal: marked beside its true pose.
    pub estimate_m: Option<[f64; 3]>,
}

/// A colour and depth target of one size.
pub struct Target {
    /// The colour texture (Rgba8Unorm).
    pub color: wgpu::Texture,
    /// Its view.
    pub color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    /// Width and height, pixels.
    pub size: (u32, u32),
}

impl Target {
    /// A target of `width` × `height` that can be shown by egui and copied out.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let size = wgpu::Extent3d {
            width: width.max(1),
            height: height.max(1),
            depth_or_array_layers: 1,
        };
        let color = texture(
            device,
            "uavsim view",
            size,
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = texture(
            device,
            "uavsim depth",
            size,
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        Self {
            color_view: color.create_view(&wgpu::TextureViewDescriptor::default()),
            depth_view: depth.create_view(&wgpu::TextureViewDescriptor::default()),
            color,
            size: (size.width, size.height),
        }
    }
}

/// A single-sampled 2D texture without mipmaps, as every target's colour and depth are.
fn texture(
    device: &wgpu::Device,
    label: &str,
    size: wgpu::Extent3d,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// A colour attachment cleared to `rgb` (opaque) and kept: a view's target, or the window.
pub fn cleared_color(
    view: &wgpu::TextureView,
    rgb: [f64; 3],
) -> wgpu::RenderPassColorAttachment<'_> {
    wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Clear(wgpu::Color {
                r: rgb[0],
                g: rgb[1],
                b: rgb[2],
                a: 1.0,
            }),
            store: wgpu::StoreOp::Store,
        },
    }
}

/// A static mesh on the GPU.
struct GpuMesh {
    vertices: wgpu::Buffer,
    count: u32,
}

/// Uploads `mesh` as a vertex buffer.
fn upload_mesh(device: &wgpu::Device, label: &str, mesh: &MeshData) -> GpuMesh {
    // A buffer may not be empty: one degenerate triangle stands in.
    let fallback = [Vertex {
        position: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
    }; 3];
    let data: &[Vertex] = if mesh.vertices.is_empty() {
        &fallback
    } else {
        &mesh.vertices
    };
    GpuMesh {
        vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(data),
            usage: wgpu::BufferUsages::VERTEX,
        }),
        count: mesh.vertices.len() as u32,
    }
}

/// A buffer rewritten every frame, grown as needed.
struct Dynamic {
    buffer: wgpu::Buffer,
    capacity_bytes: u64,
    label: &'static str,
    usage: wgpu::BufferUsages,
}

impl Dynamic {
    /// An empty buffer of `usage`, with room for a few instances before it first grows.
    fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages) -> Self {
        let capacity_bytes = 4096;
        Self {
            buffer: Self::allocate(device, label, capacity_bytes, usage),
            capacity_bytes,
            label,
            usage,
        }
    }

    /// A buffer of `size_bytes` that the queue can write into.
    fn allocate(
        device: &wgpu::Device,
        label: &str,
        size_bytes: u64,
        usage: wgpu::BufferUsages,
    ) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size_bytes,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Replaces the contents with `bytes`, in a larger buffer when they do not fit.
    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        // Writes are sized in multiples of 4 bytes, and a buffer may not be empty.
        let needed_bytes = (bytes.len() as u64).max(4).next_multiple_of(4);
        if needed_bytes > self.capacity_bytes {
            self.capacity_bytes = needed_bytes.next_power_of_two();
            self.buffer = Self::allocate(device, self.label, self.capacity_bytes, self.usage);
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
    }
}

/// The scene's pipelines and buffers on one device.
pub struct Renderer {
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    globals_layout: wgpu::BindGroupLayout,
    /// One uniform buffer per view drawn in a frame (each view has its camera).
    views: Vec<(wgpu::Buffer, wgpu::BindGroup)>,
    ground: GpuMesh,
    obstacles: GpuMesh,
    quad: GpuMesh,
    cell: GpuMesh,
    cube: GpuMesh,
    /// Static instances: identity for the ground and obstacles, then the base station.
    fixed_instances: wgpu::Buffer,
    uav_instances: Dynamic,
    uav_count: u32,
    cell_instances: Dynamic,
    cell_count: u32,
    lines: Dynamic,
    line_count: u32,
    static_lines: Vec<LineVertex>,
    has_base_station: bool,
}

/// A cube of side 1 centred on the origin, drawn for the base station.
fn unit_cube() -> MeshData {
    let mut m = MeshData::default();
    let faces: [(Vec3, Vec3, Vec3); 6] = [
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::Y, Vec3::X),
        (Vec3::X, Vec3::Y, Vec3::Z),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
    ];
    for (n, a, b) in faces {
        let c = n * 0.5;
        let corners = [
            c - a * 0.5 - b * 0.5,
            c + a * 0.5 - b * 0.5,
            c + a * 0.5 + b * 0.5,
            c - a * 0.5 + b * 0.5,
        ];
        for i in [0, 1, 2, 0, 2, 3] {
            m.vertices.push(Vertex {
                position: corners[i].to_array(),
                normal: n.to_array(),
            });
        }
    }
    m
}

/// A square of side 1 centred on the origin, facing up: one coverage cell.
fn unit_cell() -> MeshData {
    let mut cell = MeshData::rectangle(-0.5, -0.5, 0.5, 0.5, 0.0);
    cell.vertices
        .iter_mut()
        .for_each(|v| v.normal = [0.0, 0.0, 1.0]);
    cell
}

/// The one bind group layout of both pipelines: the view's [`Globals`] at binding 0.
fn globals_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("uavsim globals"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    })
}

/// What tells the mesh pipeline from the line pipeline.
struct PipelineSpec<'a> {
    label: &'static str,
    vertex_entry: &'static str,
    fragment_entry: &'static str,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    topology: wgpu::PrimitiveTopology,
    /// False for lines: they lie on what is drawn without hiding one another.
    depth_write: bool,
}

/// A pipeline of `scene.wgsl` that draws into a [`Target`].
fn scene_pipeline(
    device: &wgpu::Device,
    shader: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    spec: &PipelineSpec<'_>,
) -> wgpu::RenderPipeline {
    let target = [Some(wgpu::ColorTargetState {
        format: COLOR_FORMAT,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some(spec.vertex_entry),
            compilation_options: Default::default(),
            buffers: spec.buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: spec.topology,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(spec.depth_write),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(spec.fragment_entry),
            compilation_options: Default::default(),
            targets: &target,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The mesh pipeline (a vertex buffer of [`Vertex`], one of [`Instance`]) and the line
/// pipeline (one of [`LineVertex`]), both bound to `globals_layout`.
fn pipelines(
    device: &wgpu::Device,
    globals_layout: &wgpu::BindGroupLayout,
) -> (wgpu::RenderPipeline, wgpu::RenderPipeline) {
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("uavsim scene"),
        source: wgpu::ShaderSource::Wgsl(include_str!("scene.wgsl").into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("uavsim scene"),
        bind_group_layouts: &[Some(globals_layout)],
        immediate_size: 0,
    });
    let mesh_buffers = [
        Some(wgpu::VertexBufferLayout {
            array_stride: core::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: core::mem::size_of::<Instance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![
                2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
            ],
        }),
    ];
    let mesh = scene_pipeline(
        device,
        &shader,
        &layout,
        &PipelineSpec {
            label: "uavsim meshes",
            vertex_entry: "vs_mesh",
            fragment_entry: "fs_mesh",
            buffers: &mesh_buffers,
            topology: wgpu::PrimitiveTopology::TriangleList,
            depth_write: true,
        },
    );
    let line_buffers = [Some(wgpu::VertexBufferLayout {
        array_stride: core::mem::size_of::<LineVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4],
    })];
    let line = scene_pipeline(
        device,
        &shader,
        &layout,
        &PipelineSpec {
            label: "uavsim lines",
            vertex_entry: "vs_line",
            fragment_entry: "fs_line",
            buffers: &line_buffers,
            topology: wgpu::PrimitiveTopology::LineList,
            depth_write: false,
        },
    );
    (mesh, line)
}

/// The instances that never move: 0 the ground, 1 the obstacles, 2 the base station (when
/// there is one), as [`Renderer::draw`] numbers them.
fn fixed_instances(device: &wgpu::Device, scene: &Scene) -> wgpu::Buffer {
    let ground_color = if scene.has_terrain {
        TERRAIN_COLOR
    } else {
        GROUND_COLOR
    };
    let mut fixed = vec![
        Instance::new(DMat4::IDENTITY, ground_color),
        Instance::new(DMat4::IDENTITY, OBSTACLE_COLOR),
    ];
    if let Some(b) = scene.base_station {
        // As large as the UAVs are drawn at least, twice as tall as wide, standing on b.
        let (_, side_m) = scene.extent();
        let width_m = (side_m / 80.0).max(0.5);
        fixed.push(Instance::new(
            DMat4::from_scale_rotation_translation(
                DVec3::new(width_m, width_m, width_m * 2.0),
                DQuat::IDENTITY,
                b + DVec3::Z * width_m,
            ),
            BASE_COLOR,
        ));
    }
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("uavsim fixed instances"),
        contents: bytemuck::cast_slice(&fixed),
        usage: wgpu::BufferUsages::VERTEX,
    })
}

/// Where the UAV in `slot` is drawn, and in its colour (grey once dead).
fn uav_instance(scene: &Scene, slot: usize, b: &BodyState, color: [f32; 4]) -> Instance {
    let [x, y, z, w] = b.world_from_body_xyzw;
    let world_from_body = DQuat::from_xyzw(x, y, z, w).normalize();
    Instance::new(
        DMat4::from_scale_rotation_translation(
            DVec3::splat(scene.uav_scale(slot)),
            world_from_body,
            DVec3::from_array(b.position_m),
        ),
        color,
    )
}

/// A line from `position_m` down to the ground under it: it helps judge height in 3D.
fn push_drop_line(lines: &mut Vec<LineVertex>, scene: &Scene, position_m: DVec3, selected: bool) {
    let ground_m = scene.ground_height(position_m.x, position_m.y);
    let color = if selected {
        SELECTED_LINE
    } else {
        [0.3, 0.3, 0.3, 1.0]
    };
    push_line(
        lines,
        position_m.as_vec3(),
        DVec3::new(position_m.x, position_m.y, ground_m).as_vec3(),
        color,
    );
}

/// A horizontal ring of `radius_m` around `centre_m`, marking the selected UAV.
fn push_ring(lines: &mut Vec<LineVertex>, centre_m: Vec3, radius_m: f32) {
    let n = 24;
    for k in 0..n {
        let a0 = k as f32 / n as f32 * core::f32::consts::TAU;
        let a1 = (k + 1) as f32 / n as f32 * core::f32::consts::TAU;
        push_line(
            lines,
            centre_m + Vec3::new(a0.cos(), a0.sin(), 0.0) * radius_m,
            centre_m + Vec3::new(a1.cos(), a1.sin(), 0.0) * radius_m,
            SELECTED_LINE,
        );
    }
}

/// A cross at the selected UAV's estimated position, joined to its true one: how far off
/// its state estimate is.
fn push_estimate(lines: &mut Vec<LineVertex>, true_m: DVec3, estimate_m: DVec3, size_m: f32) {
    let e = estimate_m.as_vec3();
    let half = size_m * 0.5;
    for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
        push_line(lines, e - axis * half, e + axis * half, ESTIMATE_LINE);
    }
    push_line(lines, true_m.as_vec3(), e, ESTIMATE_LINE);
}

/// The wind at `t_s` as an arrow near the scene's south-west corner, 2 m up: downwind, its
/// length by the speed (see [`crate::wind::arrow`]).
fn push_wind_arrow(lines: &mut Vec<LineVertex>, scene: &Scene, t_s: f64) {
    let Some(spec) = &scene.wind else {
        return;
    };
    let (centre, side) = scene.extent();
    let origin = DVec3::new(centre.x - side * 0.4, centre.y - side * 0.4, 0.0);
    let origin = origin.with_z(scene.ground_height(origin.x, origin.y) + 2.0);
    let Some((tail, head)) = crate::wind::arrow(spec, t_s, origin, side) else {
        return;
    };
    let back = (tail - head).normalize() * ((head - tail).length() * 0.25);
    let side_way = DVec3::new(-back.y, back.x, 0.0) * 0.5;
    push_line(lines, tail.as_vec3(), head.as_vec3(), WIND_LINE);
    push_line(
        lines,
        head.as_vec3(),
        (head + back + side_way).as_vec3(),
        WIND_LINE,
    );
    push_line(
        lines,
        head.as_vec3(),
        (head + back - side_way).as_vec3(),
        WIND_LINE,
    );
}

/// The recent positions `trail_m` joined, in a darker `color` than the UAV's.
fn push_trail(lines: &mut Vec<LineVertex>, trail_m: &[[f32; 3]], color: [f32; 4]) {
    let darker = [color[0] * 0.8, color[1] * 0.8, color[2] * 0.8, 1.0];
    for pair in trail_m.windows(2) {
        push_line(
            lines,
            Vec3::from_array(pair[0]),
            Vec3::from_array(pair[1]),
            darker,
        );
    }
}

/// Every area's cells, coloured by `coverage` (open where there is none).
fn cell_instances(scene: &Scene, coverage: Option<&CoverageCells>) -> Vec<Instance> {
    let mut cells = Vec::new();
    for (a, grid) in scene.areas.iter().enumerate() {
        let area_cells = coverage.and_then(|c| c.areas.get(a));
        let heading_rad = -grid.area.heading_deg.to_radians();
        for c in 0..grid.len() {
            let (u, v) = grid.cell_centre(c);
            let (x, y) = grid.to_world(u, v);
            // Just above the ground, so that the ground does not hide it.
            let z = f64::from(scene.cell_heights[a][c]) + 0.05;
            let color = match area_cells {
                Some(ac) if bit(&ac.held, c) => CELL_HELD,
                Some(ac) if bit(&ac.lost, c) => CELL_LOST,
                _ => CELL_OPEN,
            };
            // A gap between cells shows the grid.
            let side_m = grid.cell_m * 0.94;
            cells.push(Instance::new(
                DMat4::from_scale_rotation_translation(
                    DVec3::new(side_m, side_m, 1.0),
                    DQuat::from_rotation_z(heading_rad),
                    DVec3::new(x, y, z),
                ),
                color,
            ));
        }
    }
    cells
}

/// A view's uniforms: its camera and the light, from above and a little aside.
fn globals(clip_from_world: DMat4) -> Globals {
    let light = Vec3::new(0.3, 0.4, 1.0).normalize();
    Globals {
        clip_from_world: clip_from_world.as_mat4().to_cols_array_2d(),
        light: light.extend(0.0).to_array(),
    }
}

impl Renderer {
    /// Uploads `scene` and builds the pipelines.
    pub fn new(device: &wgpu::Device, scene: &Scene) -> Self {
        let globals_layout = globals_layout(device);
        let (mesh_pipeline, line_pipeline) = pipelines(device, &globals_layout);
        let fixed_instances = fixed_instances(device, scene);
        Self {
            mesh_pipeline,
            line_pipeline,
            globals_layout,
            views: Vec::new(),
            ground: upload_mesh(device, "uavsim ground", &scene.ground),
            obstacles: upload_mesh(device, "uavsim obstacles", &scene.obstacles),
            quad: upload_mesh(device, "uavsim quad", &scene.quad),
            cell: upload_mesh(device, "uavsim cell", &unit_cell()),
            cube: upload_mesh(device, "uavsim cube", &unit_cube()),
            fixed_instances,
            uav_instances: Dynamic::new(device, "uavsim uavs", wgpu::BufferUsages::VERTEX),
            uav_count: 0,
            cell_instances: Dynamic::new(device, "uavsim cells", wgpu::BufferUsages::VERTEX),
            cell_count: 0,
            lines: Dynamic::new(device, "uavsim lines", wgpu::BufferUsages::VERTEX),
            line_count: 0,
            static_lines: static_lines(scene),
            has_base_station: scene.base_station.is_some(),
        }
    }

    /// Uploads what `frame` shows: UAVs, coverage cells, lines.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        frame: &Frame<'_>,
    ) {
        let mut uavs = Vec::with_capacity(frame.bodies.len());
        let mut lines = self.static_lines.clone();
        for (slot, b) in frame.bodies.iter().enumerate() {
            let alive = b.status() == AgentStatus::Alive;
            let color = if alive { uav_color(slot) } else { DEAD_COLOR };
            uavs.push(uav_instance(scene, slot, b, color));
            let position_m = DVec3::from_array(b.position_m);
            let selected = frame.selected == Some(b.agent_id);
            if alive {
                push_drop_line(&mut lines, scene, position_m, selected);
            }
            if selected {
                let radius_m = (scene.uav_scale(slot) * 2.2) as f32;
                push_ring(&mut lines, position_m.as_vec3(), radius_m);
                if let Some(estimate_m) = frame.estimate_m.filter(|_| alive) {
                    push_estimate(
                        &mut lines,
                        position_m,
                        DVec3::from_array(estimate_m),
                        radius_m,
                    );
                }
            }
            if let Some(trail) = frame.trails.get(slot) {
                push_trail(&mut lines, trail, color);
            }
        }
        push_wind_arrow(&mut lines, scene, frame.sim_time_s);
        self.uav_count = uavs.len() as u32;
        self.uav_instances
            .write(device, queue, bytemuck::cast_slice(&uavs));
        let cells = cell_instances(scene, frame.coverage);
        self.cell_count = cells.len() as u32;
        self.cell_instances
            .write(device, queue, bytemuck::cast_slice(&cells));
        self.line_count = lines.len() as u32;
        self.lines
            .write(device, queue, bytemuck::cast_slice(&lines));
    }

    /// Draws the prepared frame into `target` as `camera` sees it.
    pub fn draw(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &Target,
        camera: &Camera,
    ) {
        let Camera {
            view,
            clip_from_world,
            clear,
        } = *camera;
        self.add_views_up_to(device, view);
        let (buffer, group) = &self.views[view];
        queue.write_buffer(buffer, 0, bytemuck::bytes_of(&globals(clip_from_world)));
        let mut pass = begin_view_pass(encoder, target, clear);
        self.draw_meshes(&mut pass, group);
        self.draw_lines(&mut pass, group);
    }

    /// Makes sure view number `view` has its camera buffer and bind group.
    fn add_views_up_to(&mut self, device: &wgpu::Device, view: usize) {
        while self.views.len() <= view {
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("uavsim camera"),
                size: core::mem::size_of::<Globals>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("uavsim camera"),
                layout: &self.globals_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buffer.as_entire_binding(),
                }],
            });
            self.views.push((buffer, group));
        }
    }

    /// The ground, the obstacles, the base station, the coverage cells and the UAVs, in that
    /// order, with the view's camera `group`.
    fn draw_meshes(&self, pass: &mut wgpu::RenderPass<'_>, group: &wgpu::BindGroup) {
        pass.set_pipeline(&self.mesh_pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.set_vertex_buffer(0, self.ground.vertices.slice(..));
        pass.set_vertex_buffer(1, self.fixed_instances.slice(..));
        pass.draw(0..self.ground.count, 0..1);
        if self.obstacles.count > 0 {
            pass.set_vertex_buffer(0, self.obstacles.vertices.slice(..));
            pass.draw(0..self.obstacles.count, 1..2);
        }
        if self.has_base_station {
            pass.set_vertex_buffer(0, self.cube.vertices.slice(..));
            pass.draw(0..self.cube.count, 2..3);
        }
        if self.cell_count > 0 {
            pass.set_vertex_buffer(0, self.cell.vertices.slice(..));
            pass.set_vertex_buffer(1, self.cell_instances.buffer.slice(..));
            pass.draw(0..self.cell.count, 0..self.cell_count);
        }
        if self.uav_count > 0 && self.quad.count > 0 {
            pass.set_vertex_buffer(0, self.quad.vertices.slice(..));
            pass.set_vertex_buffer(1, self.uav_instances.buffer.slice(..));
            pass.draw(0..self.quad.count, 0..self.uav_count);
        }
    }

    /// Every line (outlines, grid, drop lines, the ring, trails), after the meshes.
    fn draw_lines(&self, pass: &mut wgpu::RenderPass<'_>, group: &wgpu::BindGroup) {
        if self.line_count > 0 {
            pass.set_pipeline(&self.line_pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.set_vertex_buffer(0, self.lines.buffer.slice(..));
            pass.draw(0..self.line_count, 0..1);
        }
    }
}

/// A pass into `target` that clears its colour to `clear` and its depth to the far plane.
fn begin_view_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    target: &Target,
    clear: [f64; 3],
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("uavsim view"),
        color_attachments: &[Some(cleared_color(&target.color_view, clear))],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &target.depth_view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Appends the line from `a` to `b` in `color`.
fn push_line(lines: &mut Vec<LineVertex>, a: Vec3, b: Vec3, color: [f32; 4]) {
    lines.push(LineVertex {
        position: a.to_array(),
        color,
    });
    lines.push(LineVertex {
        position: b.to_array(),
        color,
    });
}

/// Area outlines and, on flat ground, a 10 m grid.
fn static_lines(scene: &Scene) -> Vec<LineVertex> {
    let mut lines = Vec::new();
    for (a, g) in scene.areas.iter().enumerate() {
        let (w, l) = (g.area.size_m[0] / 2.0, g.area.size_m[1] / 2.0);
        let z = scene.cell_heights[a].iter().copied().fold(0.0f32, f32::max) + 0.1;
        let corners: Vec<Vec3> = [(-w, -l), (w, -l), (w, l), (-w, l)]
            .iter()
            .map(|(u, v)| {
                let (x, y) = g.to_world(*u, *v);
                Vec3::new(x as f32, y as f32, z)
            })
            .collect();
        for k in 0..4 {
            push_line(&mut lines, corners[k], corners[(k + 1) % 4], AREA_LINE);
        }
    }
    if !scene.has_terrain {
        let (centre, side) = scene.extent();
        let half = (side * 1.5 / 10.0).ceil() * 10.0;
        let (cx, cy) = (
            (centre.x / 10.0).round() * 10.0,
            (centre.y / 10.0).round() * 10.0,
        );
        let mut k = -half;
        while k <= half {
            let z = 0.02;
            push_line(
                &mut lines,
                Vec3::new((cx + k) as f32, (cy - half) as f32, z),
                Vec3::new((cx + k) as f32, (cy + half) as f32, z),
                GRID_LINE,
            );
            push_line(
                &mut lines,
                Vec3::new((cx - half) as f32, (cy + k) as f32, z),
                Vec3::new((cx + half) as f32, (cy + k) as f32, z),
                GRID_LINE,
            );
            k += 10.0;
        }
    }
    lines
}
