//! Terrain and obstacle models: OBJ files read with tobj into one triangle mesh.
//!
//! Coordinates are taken as they are written, in metres with z up (the world's ENU frame);
//! every object and group of the file goes into the one mesh, faces triangulated.

use std::path::Path;

/// A triangle mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions, m.
    pub vertices: Vec<[f64; 3]>,
    /// Triangles as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

/// Why an OBJ file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ObjError {
    /// The file could not be read.
    #[error("cannot be read: {0}")]
    Read(std::io::Error),
    /// tobj refused the contents.
    #[error("is not a valid OBJ file ({0})")]
    Parse(String),
    /// It holds no face.
    #[error("has no faces")]
    Empty,
    /// A coordinate is not a finite number.
    #[error("has a vertex that is not a finite number")]
    NotFinite,
}

impl Mesh {
    /// The smallest box holding every vertex: (min, max), m.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        (lo, hi)
    }
}

/// A mesh placed in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedMesh {
    /// The mesh, in its own coordinates (m, z up).
    pub mesh: Mesh,
    /// Where its origin goes, m.
    pub position_m: [f64; 3],
    /// Rotation about z, rad (counter-clockwise).
    pub yaw_rad: f64,
    /// Uniform scale.
    pub scale: f64,
}

impl PlacedMesh {
    /// The mesh where it is placed: its vertices in the world frame (ENU), m. Physics and the
    /// radio's line of sight both take the world's geometry from here.
    pub fn world_vertices_m(&self) -> Vec<glam::DVec3> {
        let rotation = glam::DQuat::from_rotation_z(self.yaw_rad);
        let offset = glam::DVec3::from_array(self.position_m);
        self.mesh
            .vertices
            .iter()
            .map(|v| offset + rotation * (glam::DVec3::from_array(*v) * self.scale))
            .collect()
    }
}

/// The static world: terrain (or flat ground) and obstacles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Geometry {
    /// The terrain; `None` for a flat ground at z = 0.
    pub terrain: Option<Mesh>,
    /// Obstacles.
    pub obstacles: Vec<PlacedMesh>,
}

/// An OBJ file of the mission's world that cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("the model {path} {source}")]
pub struct GeometryError {
    /// The OBJ file.
    pub path: String,
    /// Why.
    pub source: ObjError,
}

impl Geometry {
    /// Loads the terrain and obstacles of a mission's world, placed.
    pub fn load(world: &model::mission::WorldSpec) -> Result<Self, GeometryError> {
        let read = |path: &str| {
            load(Path::new(path)).map_err(|source| GeometryError {
                path: path.to_string(),
                source,
            })
        };
        let terrain = match &world.terrain {
            Some(path) => Some(read(path)?),
            None => None,
        };
        let mut obstacles = Vec::new();
        for o in &world.obstacles {
            obstacles.push(PlacedMesh {
                mesh: read(&o.model)?,
                position_m: o.position_m,
                // A heading turns the model clockwise seen from above.
                yaw_rad: -o.heading_deg.to_radians(),
                scale: o.scale,
            });
        }
        Ok(Self { terrain, obstacles })
    }
}

/// Reads the OBJ file at `path`.
pub fn load(path: &Path) -> Result<Mesh, ObjError> {
    // tobj says only "open file failed": ask the file system first for the reason.
    std::fs::metadata(path).map_err(ObjError::Read)?;
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj(path, &options).map_err(|e| ObjError::Parse(e.to_string()))?;
    merge(models)
}

/// Reads OBJ text (a model shipped inside a binary); materials are ignored.
pub fn parse(text: &str) -> Result<Mesh, ObjError> {
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = std::io::BufReader::new(text.as_bytes());
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::GenericFailure)
    })
    .map_err(|e| ObjError::Parse(e.to_string()))?;
    merge(models)
}

/// One mesh of every model, with the checks both readers share.
fn merge(models: Vec<tobj::Model>) -> Result<Mesh, ObjError> {
    let mut mesh = Mesh::default();
    for model in models {
        let m = model.mesh;
        let base = mesh.vertices.len() as u32;
        for p in m.positions.chunks_exact(3) {
            let v = [p[0], p[1], p[2]];
            if v.iter().any(|x| !x.is_finite()) {
                return Err(ObjError::NotFinite);
            }
            mesh.vertices.push(v);
        }
        let count = m.positions.len() / 3;
        for t in m.indices.chunks_exact(3) {
            if t.iter().any(|i| *i as usize >= count) {
                return Err(ObjError::Parse(
                    "a face refers to a vertex that does not exist".into(),
                ));
            }
            mesh.triangles.push([base + t[0], base + t[1], base + t[2]]);
        }
    }
    if mesh.triangles.is_empty() {
        return Err(ObjError::Empty);
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let path = std::env::temp_dir().join(format!("uavsim-obj-{}-{name}", std::process::id()));
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn quads_are_triangulated_and_objects_merged() {
        let path = write(
            "ok.obj",
            "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 5 6 7\n",
        );
        let mesh = load(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(mesh.vertices.len(), 7);
        assert_eq!(mesh.triangles.len(), 3);
        assert_eq!(mesh.bounds(), ([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]));
        let text = "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 5 6 7\n";
        assert_eq!(parse(text).unwrap(), mesh, "text and file read alike");
        assert!(parse("v 0 0 0\n").is_err());
    }

    #[test]
    fn broken_files_are_refused() {
        let missing = load(Path::new("/no/such.obj")).unwrap_err().to_string();
        assert!(missing.contains("No such file"), "{missing}");
        for (name, text) in [
            ("noface.obj", "v 0 0 0\nv 1 0 0\n"),
            ("bad.obj", "v 0 0 zero\nf 1 1 1\n"),
            ("oob.obj", "v 0 0 0\nf 1 2 3\n"),
        ] {
            let path = write(name, text);
            let err = load(&path);
            std::fs::remove_file(&path).unwrap();
            assert!(err.is_err(), "{name}");
        }
    }
}
