// The viewer's two pipelines: lit, flat-shaded instanced meshes, and coloured lines.
// Colours are written as they are (the targets are Rgba8Unorm, as egui expects).

struct Globals {
    clip_from_world: mat4x4<f32>,
    // Towards the light, world frame.
    light: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct MeshIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) world_from_model_0: vec4<f32>,
    @location(3) world_from_model_1: vec4<f32>,
    @location(4) world_from_model_2: vec4<f32>,
    @location(5) world_from_model_3: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_mesh(v: MeshIn) -> MeshOut {
    let world_from_model = mat4x4<f32>(
        v.world_from_model_0, v.world_from_model_1, v.world_from_model_2, v.world_from_model_3);
    var out: MeshOut;
    out.clip = globals.clip_from_world * world_from_model * vec4<f32>(v.position, 1.0);
    out.normal = (world_from_model * vec4<f32>(v.normal, 0.0)).xyz;
    out.color = v.color;
    return out;
}

@fragment
fn fs_mesh(v: MeshOut) -> @location(0) vec4<f32> {
    let n = normalize(v.normal);
    // Two-sided: models' windings vary.
    let lit = abs(dot(n, globals.light.xyz));
    let shade = 0.5 + 0.5 * lit;
    return vec4<f32>(v.color.rgb * shade, 1.0);
}

struct LineIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
};

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_line(v: LineIn) -> LineOut {
    var out: LineOut;
    out.clip = globals.clip_from_world * vec4<f32>(v.position, 1.0);
    out.color = v.color;
    return out;
}

@fragment
fn fs_line(v: LineOut) -> @location(0) vec4<f32> {
    return v.color;
}
