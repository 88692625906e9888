//! The line of sight between two points through the mission's terrain and obstacles: the
//! radio's own copy of the world's static meshes (placed as physics places them, with parry's
//! bounding-volume tree, which rapier brings), and a cache by the pair of position cells,
//! since a compact flock of 100 asks about some 5,000 links a tick and moves a few centimetres
//! between two.
//!
//! The answer for two cells is the one for the first pair of points asked in them: within a
//! cell of [`CELL_M`] the line of sight is taken as the same. Both ends are pulled in by
//! [`END_MARGIN_M`], so that a base station standing on the terrain does not block itself.

use crate::fast_hash::FastHash;
use mission::obj::Geometry;
use rapier3d_f64::math::Vector;
use rapier3d_f64::parry::query::{Ray, RayCast};
use rapier3d_f64::parry::shape::TriMesh;
use std::collections::HashMap;

/// Side of the cache's cells, m.
pub const CELL_M: f64 = 1.0;

/// How far each end of a link is pulled towards the other before the test, m.
pub const END_MARGIN_M: f64 = 0.05;

/// Entries the cache holds before it starts over (some 50 MB).
const CACHE_LIMIT: usize = 1 << 20;

type Cell = [i64; 3];

/// The static meshes and the cache.
pub struct Sight {
    meshes: Vec<TriMesh>,
    /// Each mesh's bounding box (min, max), m: a link whose own box misses every one is
    /// clear without a lookup.
    boxes: Vec<([f64; 3], [f64; 3])>,
    cache: HashMap<(Cell, Cell), bool, FastHash>,
    /// Tests run and answers from the cache, for the benchmark.
    pub tests: u64,
    /// Answers the cache gave.
    pub hits: u64,
}

impl Sight {
    /// The line of sight through `geometry`'s terrain and obstacles (a flat ground blocks
    /// nothing above it). A mesh parry refuses (no triangle left) blocks nothing, as it
    /// collides with nothing in physics.
    pub fn new(geometry: &Geometry) -> Self {
        let mut meshes = Vec::new();
        if let Some(terrain) = &geometry.terrain {
            let vertices = terrain
                .vertices
                .iter()
                .map(|v| Vector::from_array(*v))
                .collect();
            if let Ok(mesh) = TriMesh::new(vertices, terrain.triangles.clone()) {
                meshes.push(mesh);
            }
        }
        for obstacle in &geometry.obstacles {
            if let Ok(mesh) =
                TriMesh::new(obstacle.world_vertices_m(), obstacle.mesh.triangles.clone())
            {
                meshes.push(mesh);
            }
        }
        let boxes = meshes
            .iter()
            .map(|m| {
                let aabb = m.local_aabb();
                (aabb.mins.to_array(), aabb.maxs.to_array())
            })
            .collect();
        Self {
            meshes,
            boxes,
            cache: HashMap::default(),
            tests: 0,
            hits: 0,
        }
    }

    /// True when no mesh can block anything.
    pub fn is_empty(&self) -> bool {
        self.meshes.is_empty()
    }

    /// Whether a mesh's box meets the box `low`..`high` (m): if not, no link between two
    /// points in it is blocked.
    pub fn may_block_within(&self, low: [f64; 3], high: [f64; 3]) -> bool {
        self.boxes
            .iter()
            .any(|(l, h)| (0..3).all(|k| high[k] >= l[k] && low[k] <= h[k]))
    }

    /// Whether a mesh lies between `a_m` and `b_m` (world frame, m); a point that is not a
    /// number sees nothing.
    pub fn blocked(&mut self, a_m: [f64; 3], b_m: [f64; 3]) -> bool {
        if self.meshes.is_empty() {
            return false;
        }
        if !a_m.iter().chain(&b_m).all(|c| c.is_finite()) {
            return true;
        }
        let misses = |(low, high): &([f64; 3], [f64; 3])| {
            (0..3).any(|k| a_m[k].max(b_m[k]) < low[k] || a_m[k].min(b_m[k]) > high[k])
        };
        if self.boxes.iter().all(misses) {
            return false;
        }
        let (ca, cb) = (cell(a_m), cell(b_m));
        let key = if ca <= cb { (ca, cb) } else { (cb, ca) };
        if let Some(&answer) = self.cache.get(&key) {
            self.hits += 1;
            return answer;
        }
        self.tests += 1;
        let answer = self.segment_blocked(a_m, b_m);
        if self.cache.len() >= CACHE_LIMIT {
            self.cache.clear();
        }
        self.cache.insert(key, answer);
        answer
    }

    /// The test itself, uncached.
    pub fn segment_blocked(&self, a_m: [f64; 3], b_m: [f64; 3]) -> bool {
        let a = Vector::from_array(a_m);
        let b = Vector::from_array(b_m);
        let length_m = (b - a).length();
        if length_m <= 2.0 * END_MARGIN_M {
            return false;
        }
        let dir = (b - a) / length_m;
        let ray = Ray::new(a + dir * END_MARGIN_M, dir);
        let max_m = length_m - 2.0 * END_MARGIN_M;
        self.meshes
            .iter()
            .any(|mesh| mesh.intersects_local_ray(&ray, max_m))
    }
}

fn cell(at_m: [f64; 3]) -> Cell {
    at_m.map(|c| (c / CELL_M).floor() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mission::obj::{Mesh, PlacedMesh};

    /// A box of `half_m` half-sides centred at `centre_m`, as an obstacle.
    fn cube(centre_m: [f64; 3], half_m: f64) -> PlacedMesh {
        let mut vertices = Vec::new();
        for i in 0..8 {
            let corner = |bit: usize| if i & bit == 0 { -half_m } else { half_m };
            vertices.push([corner(1), corner(2), corner(4)]);
        }
        // Twelve triangles over the six faces (winding does not matter to a ray).
        let faces = [
            [0, 1, 3, 2],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 3, 7, 5],
        ];
        let mut triangles = Vec::new();
        for [a, b, c, d] in faces {
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
        PlacedMesh {
            mesh: Mesh {
                vertices,
                triangles,
            },
            position_m: centre_m,
            yaw_rad: 0.0,
            scale: 1.0,
        }
    }

    fn one_building() -> Sight {
        Sight::new(&Geometry {
            terrain: None,
            obstacles: vec![cube([0.0, 0.0, 10.0], 10.0)],
        })
    }

    #[test]
    fn a_link_through_an_obstacle_is_blocked_and_one_beside_it_is_not() {
        let mut s = one_building();
        // Through the middle.
        assert!(s.blocked([-30.0, 0.0, 5.0], [30.0, 0.0, 5.0]));
        // Beside it (2 m clear of its side), over it, and ending in front of it.
        assert!(!s.blocked([-30.0, 12.0, 5.0], [30.0, 12.0, 5.0]));
        assert!(!s.blocked([-30.0, 0.0, 25.0], [30.0, 0.0, 25.0]));
        assert!(!s.blocked([-30.0, 0.0, 5.0], [-11.0, 0.0, 5.0]));
        // Either way round, the same.
        assert!(s.blocked([30.0, 0.0, 5.0], [-30.0, 0.0, 5.0]));
        // A point that is not a number sees nothing.
        assert!(s.blocked([f64::NAN; 3], [0.0; 3]));
    }

    #[test]
    fn the_cache_answers_for_its_cells() {
        let mut s = one_building();
        assert!(s.blocked([-30.0, 0.0, 5.0], [30.0, 0.0, 5.0]));
        assert!(s.blocked([-29.6, 0.2, 5.3], [30.2, 0.7, 5.9]));
        assert_eq!((s.tests, s.hits), (1, 1));
        // The uncached test agrees for these points.
        assert!(s.segment_blocked([-29.6, 0.2, 5.3], [30.2, 0.7, 5.9]));
    }

    #[test]
    fn a_terrain_hill_blocks_the_valley_behind_it_and_its_own_surface_does_not() {
        // A ridge along y: z = 20 at x = 0 falling to 0 at x = ±50, 200 m long.
        let vertices = vec![
            [-50.0, -100.0, 0.0],
            [-50.0, 100.0, 0.0],
            [0.0, -100.0, 20.0],
            [0.0, 100.0, 20.0],
            [50.0, -100.0, 0.0],
            [50.0, 100.0, 0.0],
        ];
        let triangles = vec![[0, 1, 3], [0, 3, 2], [2, 3, 5], [2, 5, 4]];
        let mut s = Sight::new(&Geometry {
            terrain: Some(Mesh {
                vertices,
                triangles,
            }),
            obstacles: Vec::new(),
        });
        // 3 m above the slopes on either side, under the crest between.
        assert!(s.blocked([-45.0, 0.0, 5.0], [45.0, 0.0, 5.0]));
        assert!(!s.blocked([-45.0, 0.0, 30.0], [45.0, 0.0, 30.0]));
        // A station on the slope, talking to a UAV above it.
        assert!(!s.blocked([-25.0, 0.0, 10.0], [-25.0, 0.0, 40.0]));
        assert!(Sight::new(&Geometry::default()).is_empty());
    }
}
