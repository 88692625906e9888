//! What the viewer draws, built once from the mission on the CPU: the ground (terrain mesh or
//! a flat plane), obstacles placed in the world, the areas to explore as grids, the X-quad
//! model, and the scene's bounds. Per frame only the UAVs' poses and the coverage change.

use glam::{DMat4, DQuat, DVec3, Vec3};
use model::coverage::AreaGrid;
use model::mission::Mission;
use std::path::{Path, PathBuf};

/// The X quadrotor drawn for every UAV, arm length 1, body frame FLU.
static QUAD_OBJ: &str = include_str!("../../assets/quad.obj");

/// A vertex of a flat-shaded mesh.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Position, m (world frame, or model frame for the UAV model).
    pub position: [f32; 3],
    /// Unit normal of its triangle.
    pub normal: [f32; 3],
}

/// Triangles with one normal each, ready for a vertex buffer.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshData {
    /// Three vertices per triangle.
    pub vertices: Vec<Vertex>,
}

impl MeshData {
    /// `mesh` moved by `world_from_model`, flat-shaded.
    pub fn from_obj(mesh: &mission::obj::Mesh, world_from_model: DMat4) -> Self {
        let mut vertices = Vec::with_capacity(mesh.triangles.len() * 3);
        for t in &mesh.triangles {
            let p = t.map(|i| {
                world_from_model.transform_point3(DVec3::from_array(mesh.vertices[i as usize]))
            });
            let n = (p[1] - p[0])
                .cross(p[2] - p[0])
                .normalize_or_zero()
                .as_vec3();
            for v in p {
                vertices.push(Vertex {
                    position: v.as_vec3().to_array(),
                    normal: n.to_array(),
                });
            }
        }
        Self { vertices }
    }

    /// Appends `other`.
    pub fn extend(&mut self, other: &MeshData) {
        self.vertices.extend_from_slice(&other.vertices);
    }

    /// A horizontal rectangle at height `z`, facing up.
    pub fn rectangle(x0: f32, y0: f32, x1: f32, y1: f32, z: f32) -> Self {
        let n = [0.0, 0.0, 1.0];
        let v = |x: f32, y: f32| Vertex {
            position: [x, y, z],
            normal: n,
        };
        Self {
            vertices: vec![
                v(x0, y0),
                v(x1, y0),
                v(x1, y1),
                v(x0, y0),
                v(x1, y1),
                v(x0, y1),
            ],
        }
    }
}

/// The static scene of a mission.
pub struct Scene {
    /// The terrain, or a flat ground plane under everything.
    pub ground: MeshData,
    /// True when `ground` is a terrain mesh.
    pub has_terrain: bool,
    /// Every obstacle, already placed.
    pub obstacles: MeshData,
    /// The UAV model (arm length 1).
    pub quad: MeshData,
    /// The areas to explore as grids (cells of the mission's `cellSize`).
    pub areas: Vec<AreaGrid>,
    /// Per area, per cell: the ground height under its centre, m.
    pub cell_heights: Vec<Vec<f32>>,
    /// The base station's position, when there is one.
    pub base_station: Option<DVec3>,
    /// Arm length of every UAV's airframe, m, by slot.
    pub arm_m: Vec<f64>,
    /// Smallest and largest corner of everything placed, m.
    pub bounds: (DVec3, DVec3),
    /// Models that could not be loaded (drawn as nothing), with why.
    pub warnings: Vec<String>,
    /// The mission's `[Wind]`, drawn as an arrow; `None` in calm air.
    pub wind: Option<model::wind::WindSpec>,
    terrain: Option<mission::obj::Mesh>,
}

/// A model path of the mission, resolved against the world's working directory.
fn model_path(path: &str, working_dir: Option<&Path>) -> PathBuf {
    let p = PathBuf::from(path);
    match working_dir {
        Some(dir) if p.is_relative() => dir.join(p),
        _ => p,
    }
}

/// The mesh drawn for every UAV, scaled to the shipped quad's horizontal reach (arm 1 plus a
/// rotor): the mission's `[World] uavModel`, or the shipped X quad.
fn uav_model(
    named: Option<&str>,
    working_dir: Option<&Path>,
    warnings: &mut Vec<String>,
) -> MeshData {
    let shipped = mission::obj::parse(QUAD_OBJ);
    let reach = |m: &mission::obj::Mesh| {
        m.vertices
            .iter()
            .map(|v| v[0].abs().max(v[1].abs()))
            .fold(0.0f64, f64::max)
    };
    let quad_reach = shipped.as_ref().map_or(1.0, reach);
    if let Some(path) = named {
        let path = model_path(path, working_dir);
        match mission::obj::load(&path) {
            Ok(m) => {
                let scale = quad_reach / reach(&m).max(1e-9);
                return MeshData::from_obj(&m, DMat4::from_scale(DVec3::splat(scale)));
            }
            Err(e) => warnings.push(format!("{}: {e}; drawing the shipped quad", path.display())),
        }
    }
    match shipped {
        Ok(m) => MeshData::from_obj(&m, DMat4::IDENTITY),
        Err(e) => {
            warnings.push(format!("the shipped quad model: {e}"));
            MeshData::default()
        }
    }
}

/// The smallest box that holds every point grown into it, m.
struct Bounds {
    lo: DVec3,
    hi: DVec3,
}

impl Bounds {
    /// A box that holds nothing yet.
    fn empty() -> Self {
        Self {
            lo: DVec3::splat(f64::INFINITY),
            hi: DVec3::splat(f64::NEG_INFINITY),
        }
    }

    /// Grows the box to hold `p`.
    fn grow(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    /// Smallest and largest corner; 20 m around the origin when nothing was grown into it.
    fn corners(&self) -> (DVec3, DVec3) {
        if self.lo.is_finite() {
            (self.lo, self.hi)
        } else {
            (DVec3::splat(-10.0), DVec3::splat(10.0))
        }
    }
}

/// Where the agents start, the areas' corners and the base station, m.
fn placed_bounds(mission: &Mission, areas: &[AreaGrid], base_station: Option<DVec3>) -> Bounds {
    let mut bounds = Bounds::empty();
    for a in &mission.agents {
        bounds.grow(DVec3::from_array(a.initial_pos_m));
    }
    for g in areas {
        let (w, l) = (g.area.size_m[0] / 2.0, g.area.size_m[1] / 2.0);
        for (u, v) in [(-w, -l), (w, -l), (w, l), (-w, l)] {
            let (x, y) = g.to_world(u, v);
            bounds.grow(DVec3::new(x, y, 0.0));
        }
    }
    if let Some(b) = base_station {
        bounds.grow(b);
    }
    bounds
}

/// The OBJ model at `path` (relative to `working_dir`), or `None` with a warning that says
/// why it cannot be loaded.
fn load_model(
    path: &str,
    working_dir: Option<&Path>,
    warnings: &mut Vec<String>,
) -> Option<mission::obj::Mesh> {
    let path = model_path(path, working_dir);
    mission::obj::load(&path)
        .map_err(|e| warnings.push(format!("{}: {e}", path.display())))
        .ok()
}

/// Every obstacle of `mission` placed in the world; one that cannot be loaded is left out
/// with a warning.
fn placed_obstacles(
    mission: &Mission,
    working_dir: Option<&Path>,
    warnings: &mut Vec<String>,
) -> MeshData {
    let mut obstacles = MeshData::default();
    for o in &mission.world.obstacles {
        if let Some(mesh) = load_model(&o.model, working_dir, warnings) {
            let placed = DMat4::from_scale_rotation_translation(
                DVec3::splat(o.scale),
                // A heading turns the model clockwise seen from above.
                DQuat::from_rotation_z(-o.heading_deg.to_radians()),
                DVec3::from_array(o.position_m),
            );
            obstacles.extend(&MeshData::from_obj(&mesh, placed));
        }
    }
    obstacles
}

/// The terrain's mesh (and true), or a flat plane under `lo`..`hi` with room around it on
/// every side as wide as the larger of its sides, 20 m at least (and false).
fn ground_mesh(terrain: Option<&mission::obj::Mesh>, lo: DVec3, hi: DVec3) -> (MeshData, bool) {
    match terrain {
        Some(mesh) => (MeshData::from_obj(mesh, DMat4::IDENTITY), true),
        None => {
            let margin_m = (hi - lo).truncate().max_element().max(20.0);
            (
                MeshData::rectangle(
                    (lo.x - margin_m) as f32,
                    (lo.y - margin_m) as f32,
                    (hi.x + margin_m) as f32,
                    (hi.y + margin_m) as f32,
                    0.0,
                ),
                false,
            )
        }
    }
}

impl Scene {
    /// The scene of `mission`; relative model paths start at `working_dir`.
    pub fn new(mission: &Mission, working_dir: Option<&Path>) -> Self {
        let mut warnings = Vec::new();
        let areas = AreaGrid::all(&mission.areas, mission.camera.cell_size_m);
        let base_station = mission
            .base_station
            .as_ref()
            .map(|b| DVec3::from_array(b.position_m));
        let mut bounds = placed_bounds(mission, &areas, base_station);
        let obstacles = placed_obstacles(mission, working_dir, &mut warnings);
        for v in &obstacles.vertices {
            bounds.grow(Vec3::from_array(v.position).as_dvec3());
        }
        let terrain = mission
            .world
            .terrain
            .as_ref()
            .and_then(|t| load_model(t, working_dir, &mut warnings));
        let (lo, hi) = bounds.corners();
        let (ground, has_terrain) = ground_mesh(terrain.as_ref(), lo, hi);
        let quad = uav_model(
            mission.world.uav_model.as_deref(),
            working_dir,
            &mut warnings,
        );
        let mut scene = Self {
            ground,
            has_terrain,
            obstacles,
            quad,
            cell_heights: Vec::new(),
            areas,
            base_station,
            arm_m: mission.agents.iter().map(|a| a.airframe.arm_m).collect(),
            bounds: (lo, hi),
            warnings,
            wind: mission.wind.clone(),
            terrain,
        };
        scene.cell_heights = scene.cell_heights_m();
        scene
    }

    /// Per area, per cell: the ground height under the cell's centre, m.
    fn cell_heights_m(&self) -> Vec<Vec<f32>> {
        self.areas
            .iter()
            .map(|g| {
                (0..g.len())
                    .map(|c| {
                        let (u, v) = g.cell_centre(c);
                        let (x, y) = g.to_world(u, v);
                        self.ground_height(x, y) as f32
                    })
                    .collect()
            })
            .collect()
    }

    /// Height of the ground under (x, y), m: the terrain's, or 0.
    pub fn ground_height(&self, x: f64, y: f64) -> f64 {
        let Some(mesh) = &self.terrain else {
            return 0.0;
        };
        let mut best: Option<f64> = None;
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
            // Barycentric coordinates of (x, y) in the triangle seen from above.
            let d = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
            if d.abs() < 1e-12 {
                continue;
            }
            let l1 = ((b[1] - c[1]) * (x - c[0]) + (c[0] - b[0]) * (y - c[1])) / d;
            let l2 = ((c[1] - a[1]) * (x - c[0]) + (a[0] - c[0]) * (y - c[1])) / d;
            let l3 = 1.0 - l1 - l2;
            if l1 >= -1e-9 && l2 >= -1e-9 && l3 >= -1e-9 {
                let z = l1 * a[2] + l2 * b[2] + l3 * c[2];
                best = Some(best.map_or(z, |w: f64| w.max(z)));
            }
        }
        best.unwrap_or(0.0)
    }

    /// Centre of the scene and the side of a square that holds it, m.
    pub fn extent(&self) -> (DVec3, f64) {
        let (lo, hi) = self.bounds;
        let centre = (lo + hi) / 2.0;
        (
            DVec3::new(centre.x, centre.y, 0.0),
            (hi - lo).truncate().max_element().max(10.0),
        )
    }

    /// How much larger than life UAVs are drawn so that they stay visible at the scene's
    /// scale: an arm at least 1/80 of the scene's side. The inspector gives the real size.
    pub fn uav_scale(&self, slot: usize) -> f64 {
        let arm = self.arm_m.get(slot).copied().unwrap_or(0.1).max(1e-3);
        let (_, side) = self.extent();
        arm.max(side / 80.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quad_model_ships_and_is_an_x() {
        let mesh = mission::obj::parse(QUAD_OBJ).unwrap();
        let (lo, hi) = mesh.bounds();
        // Arms of length 1 at ±45° with rotor discs of radius 0.42 at their tips.
        assert!(
            (hi[0] - (std::f64::consts::FRAC_1_SQRT_2 + 0.42)).abs() < 1e-3,
            "{hi:?}"
        );
        assert!((lo[1] + hi[1]).abs() < 1e-3, "symmetric left and right");
        assert!(hi[2] < 0.2 && lo[2] > -0.2, "flat");
    }

    #[test]
    fn a_model_named_in_the_mission_is_drawn_at_the_quads_size_and_a_broken_one_falls_back() {
        let dir = std::env::temp_dir();
        let name = format!("uavsim-scene-{}.obj", std::process::id());
        std::fs::write(dir.join(&name), "v -10 -5 0\nv 10 -5 0\nv 0 5 1\nf 1 2 3\n").unwrap();
        let mut warnings = Vec::new();
        let m = uav_model(Some(&name), Some(&dir), &mut warnings);
        std::fs::remove_file(dir.join(&name)).unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(m.vertices.len(), 3);
        let reach = m
            .vertices
            .iter()
            .map(|v| v.position[0].abs())
            .fold(0.0f32, f32::max);
        assert!(
            (reach - (std::f32::consts::FRAC_1_SQRT_2 + 0.42)).abs() < 1e-3,
            "{reach}"
        );
        let fallback = uav_model(Some("/no/such.obj"), None, &mut warnings);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert_eq!(fallback, uav_model(None, None, &mut Vec::new()));
    }

    #[test]
    fn rectangles_face_up() {
        let r = MeshData::rectangle(0.0, 0.0, 2.0, 1.0, 0.5);
        assert_eq!(r.vertices.len(), 6);
        for t in r.vertices.chunks(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|v| Vec3::from_array(v.position));
            assert!(
                (b - a).cross(c - a).z > 0.0,
                "counter-clockwise seen from above"
            );
        }
    }
}
