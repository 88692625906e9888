//! Areas to explore as grids of cells, and what a downward camera covers: the geometry that
//! behaviours plan with and the world scores coverage with. Both compute the same cells from
//! the same pose; the world's pose is the true one.
//!
//! An area's frame: `v` along its heading (the sweep lanes), `u` across it, to the right;
//! origin at the centre. Cells are `cell_size_m` squares, `u` index first.

use serde::{Deserialize, Serialize};

/// A rectangle to explore.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Area {
    /// `areaId`.
    pub id: u32,
    /// Centre (x east, y north), m.
    pub center_m: [f64; 2],
    /// Width and height, m (width across `heading_deg`, height along it).
    pub size_m: [f64; 2],
    /// Direction of the long sweep lanes, degrees clockwise from north.
    pub heading_deg: f64,
}

/// The mission's camera: a UAV's behaviour may take a picture of the ground under it at most
/// every `interval_s`, while above `min_altitude_m` ([`crate::camera::check`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraSpec {
    /// Full field of view of the square sensor, degrees.
    pub fov_deg: f64,
    /// Side of a coverage cell, m.
    pub cell_size_m: f64,
    /// Time between two pictures, s (rounded to whole ticks).
    pub interval_s: f64,
    /// No pictures below this altitude, m.
    pub min_altitude_m: f64,
}

impl Default for CameraSpec {
    /// 60° field of view, 2 m cells, a picture a second above 2 m.
    fn default() -> Self {
        Self {
            fov_deg: 60.0,
            cell_size_m: 2.0,
            interval_s: 1.0,
            min_altitude_m: 2.0,
        }
    }
}

impl CameraSpec {
    /// Ticks between pictures, at least one.
    pub fn interval_ticks(&self) -> u64 {
        crate::ticks_in(self.interval_s).max(1)
    }

    /// Half the side of the footprint on the ground from `altitude_m`, m.
    pub fn half_footprint_m(&self, altitude_m: f64) -> f64 {
        altitude_m.max(0.0) * (self.fov_deg.to_radians() / 2.0).tan()
    }
}

/// Every cell of `grid` a picture from `position_m` (world frame, m) with `camera` shows;
/// none for a pose that is not finite.
pub fn footprint(grid: &AreaGrid, camera: &CameraSpec, position_m: [f64; 3], f: impl FnMut(usize)) {
    let [x, y, z] = position_m;
    // `half_footprint_m` takes a NaN altitude for 0 m.
    if z.is_finite() {
        grid.cells_under(x, y, camera.half_footprint_m(z), f);
    }
}

/// One area as a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct AreaGrid {
    /// The area.
    pub area: Area,
    /// Cells across (`u`).
    pub nu: usize,
    /// Cells along (`v`).
    pub nv: usize,
    /// Side of a cell, m.
    pub cell_m: f64,
    /// Unit vector along the heading (x, y).
    pub along: [f64; 2],
    /// Unit vector across, to the right of the heading.
    pub across: [f64; 2],
}

impl AreaGrid {
    /// The grid of `area` with cells of `cell_m`.
    pub fn new(area: &Area, cell_m: f64) -> Self {
        let h = area.heading_deg.to_radians();
        let [w, l] = area.size_m;
        Self {
            area: area.clone(),
            nu: (w / cell_m).ceil().max(1.0) as usize,
            nv: (l / cell_m).ceil().max(1.0) as usize,
            cell_m,
            along: [h.sin(), h.cos()],
            across: [h.cos(), -h.sin()],
        }
    }

    /// The grids of every area in `areas`, with cells of `cell_m`.
    pub fn all(areas: &[Area], cell_m: f64) -> Vec<Self> {
        areas.iter().map(|a| Self::new(a, cell_m)).collect()
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nu * self.nv
    }

    /// True when the grid has no cell (never: a grid has at least one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Area of a cell, m².
    pub fn cell_area_m2(&self) -> f64 {
        self.cell_m * self.cell_m
    }

    /// World (x, y) to area (u, v).
    pub fn to_area(&self, x: f64, y: f64) -> (f64, f64) {
        let (dx, dy) = (x - self.area.center_m[0], y - self.area.center_m[1]);
        (
            dx * self.across[0] + dy * self.across[1],
            dx * self.along[0] + dy * self.along[1],
        )
    }

    /// Area (u, v) to world (x, y).
    pub fn to_world(&self, u: f64, v: f64) -> (f64, f64) {
        (
            self.area.center_m[0] + u * self.across[0] + v * self.along[0],
            self.area.center_m[1] + u * self.across[1] + v * self.along[1],
        )
    }

    /// Centre of cell `index` in the area frame (u, v).
    pub fn cell_centre(&self, index: usize) -> (f64, f64) {
        let (iu, iv) = (index % self.nu, index / self.nu);
        (
            -self.area.size_m[0] / 2.0 + (iu as f64 + 0.5) * self.cell_m,
            -self.area.size_m[1] / 2.0 + (iv as f64 + 0.5) * self.cell_m,
        )
    }

    /// Every cell whose centre lies under a footprint of half side `half_m` centred below
    /// (x, y); the footprint's sides run along and across the area. A footprint with a
    /// coordinate or size that is not finite covers nothing.
    pub fn cells_under(&self, x: f64, y: f64, half_m: f64, mut f: impl FnMut(usize)) {
        // Clamping NaN bounds to the grid's would cover every cell.
        if !(x.is_finite() && y.is_finite() && half_m.is_finite()) {
            return;
        }
        let (u, v) = self.to_area(x, y);
        let u0 = -self.area.size_m[0] / 2.0;
        let v0 = -self.area.size_m[1] / 2.0;
        // Cell i's centre is at u0 + (i + 0.5)·cell; keep those within [u − half, u + half].
        let range = |c: f64, origin: f64, n: usize| {
            let lo = ((c - half_m - origin) / self.cell_m - 0.5).ceil().max(0.0);
            let hi = ((c + half_m - origin) / self.cell_m - 0.5)
                .floor()
                .min(n as f64 - 1.0);
            (lo as i64, hi as i64)
        };
        let (ulo, uhi) = range(u, u0, self.nu);
        let (vlo, vhi) = range(v, v0, self.nv);
        for iv in vlo..=vhi {
            for iu in ulo..=uhi {
                f(iv as usize * self.nu + iu as usize);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(heading_deg: f64) -> Area {
        Area {
            id: 1,
            center_m: [50.0, 50.0],
            size_m: [80.0, 100.0],
            heading_deg,
        }
    }

    #[test]
    fn frames_round_trip_and_follow_the_heading() {
        let g = AreaGrid::new(&area(60.0), 2.0);
        assert_eq!((g.nu, g.nv, g.len()), (40, 50, 2000));
        let (u, v) = g.to_area(70.0, 40.0);
        let (x, y) = g.to_world(u, v);
        assert!((x - 70.0).abs() < 1e-9 && (y - 40.0).abs() < 1e-9);
        // Heading 0: along is north, across is east.
        let g = AreaGrid::new(&area(0.0), 2.0);
        assert_eq!(g.to_area(51.0, 53.0), (1.0, 3.0));
    }

    #[test]
    fn a_footprint_covers_the_cells_whose_centres_it_holds() {
        let g = AreaGrid::new(&area(0.0), 2.0);
        let mut cells = Vec::new();
        // Centre of the area, 3 m half side: centres at ±1, ±3 → 4 × 4 cells... within ±3.
        g.cells_under(50.0, 50.0, 3.0, |c| cells.push(c));
        assert_eq!(cells.len(), 16);
        let mut none = Vec::new();
        g.cells_under(500.0, 50.0, 3.0, |c| none.push(c));
        assert!(none.is_empty());
        let mut corner = Vec::new();
        g.cells_under(10.0, 0.0, 1.5, |c| corner.push(c));
        assert_eq!(corner, vec![0]);
        let camera = CameraSpec::default();
        assert!((camera.half_footprint_m(10.0) - 10.0 * 30f64.to_radians().tan()).abs() < 1e-12);
    }

    #[test]
    fn a_footprint_of_a_pose_that_is_not_finite_is_empty() {
        let g = AreaGrid::new(&area(30.0), 2.0);
        let camera = CameraSpec::default();
        let count = |p: [f64; 3]| {
            let mut n = 0;
            footprint(&g, &camera, p, |_| n += 1);
            n
        };
        assert!(count([50.0, 50.0, 8.0]) > 0);
        for bad in [
            [f64::NAN, 50.0, 8.0],
            [50.0, f64::NAN, 8.0],
            [50.0, 50.0, f64::NAN],
            [50.0, 50.0, f64::INFINITY],
            [f64::NEG_INFINITY, 50.0, 8.0],
        ] {
            assert_eq!(count(bad), 0, "{bad:?}");
        }
        // Not the whole grid, as the clamped NaN bounds once gave.
        let mut n = 0;
        g.cells_under(f64::NAN, f64::NAN, 3.0, |_| n += 1);
        assert_eq!(n, 0);
    }
}
