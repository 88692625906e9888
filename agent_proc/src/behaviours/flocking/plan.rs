//! The leader's plan: lawnmower lanes along an area's heading, as wide as the flock's swath,
//! flown only where cells are still needed.

use model::coverage::AreaGrid;

/// A lane in an area's frame: fly from `(u, v_from)` to `(u, v_to)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lane {
    /// Across position of the flock's centre, m.
    pub u: f64,
    /// Start along the heading, m.
    pub v_from: f64,
    /// End along the heading, m.
    pub v_to: f64,
}

/// The formation's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Formation {
    /// Members in the formation.
    pub members: usize,
    /// Distance between neighbours across the lane, m.
    pub spacing_m: f64,
    /// Half the side of one member's camera footprint, m.
    pub half_footprint_m: f64,
}

impl Formation {
    /// Width of ground one pass covers, less the overlap kept between passes, m.
    pub fn swath_m(&self) -> f64 {
        (self.members.max(1) - 1) as f64 * self.spacing_m
            + self.spacing_m.min(2.0 * self.half_footprint_m)
    }

    /// Across offset of the member in formation place `rank` from the centre, m.
    pub fn offset_m(&self, rank: usize) -> f64 {
        (rank as f64 - (self.members.max(1) - 1) as f64 / 2.0) * self.spacing_m
    }
}

/// The lane through `needed` cells of `grid` whose nearer end is nearest to the flock centre
/// at `(u, v)`, flown from that end; `None` when nothing is needed.
pub fn next_lane(
    grid: &AreaGrid,
    needed: &[usize],
    formation: &Formation,
    u: f64,
    v: f64,
) -> Option<Lane> {
    let swath = formation.swath_m();
    let w = grid.area.size_m[0];
    // Evenly spaced lanes, as few as the swath allows: lane k covers the band
    // u in [-w/2 + k·band, -w/2 + (k+1)·band], no wider than the swath.
    let lanes_across = (w / swath).ceil().max(1.0);
    let band = w / lanes_across;
    // Per lane: (v min, v max, u min, u max) of its needed cells.
    let mut lanes: Vec<(f64, f64, f64, f64)> = Vec::new();
    let mut index: Vec<usize> = Vec::new();
    for cell in needed {
        let (cu, cv) = grid.cell_centre(*cell);
        let k = (((cu + w / 2.0) / band)
            .floor()
            .clamp(0.0, lanes_across - 1.0)) as usize;
        match index.iter().position(|i| *i == k) {
            Some(p) => {
                let l = &mut lanes[p];
                *l = (l.0.min(cv), l.1.max(cv), l.2.min(cu), l.3.max(cu));
            }
            None => {
                index.push(k);
                lanes.push((cv, cv, cu, cu));
            }
        }
    }
    // Start a little before the first needed cell and end a little after the last.
    let margin = formation.half_footprint_m * 0.5;
    let mut best: Option<(f64, Lane)> = None;
    for (lo, hi, ulo, uhi) in lanes {
        // Centred on what is needed in the band (the swath is at least as wide), but kept
        // inside the area where the swath allows: ground outside it is not worth a picture.
        let inside = ((w - swath) / 2.0).max(0.0);
        let lane_u = ((ulo + uhi) / 2.0).clamp(-inside, inside);
        for (from, to) in [(lo - margin, hi + margin), (hi + margin, lo - margin)] {
            let d = (lane_u - u).hypot(from - v);
            let lane = Lane {
                u: lane_u,
                v_from: from,
                v_to: to,
            };
            if best.is_none_or(|(bd, _)| d < bd - 1e-9) {
                best = Some((d, lane));
            }
        }
    }
    best.map(|(_, lane)| lane)
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::coverage::Area;

    fn grid() -> AreaGrid {
        AreaGrid::new(
            &Area {
                id: 1,
                center_m: [0.0, 0.0],
                size_m: [40.0, 20.0],
                heading_deg: 0.0,
            },
            2.0,
        )
    }

    #[test]
    fn lanes_are_as_wide_as_the_swath_and_start_at_the_nearer_end() {
        let g = grid();
        let f = Formation {
            members: 2,
            spacing_m: 8.0,
            half_footprint_m: 5.0,
        };
        assert_eq!(f.swath_m(), 16.0);
        assert_eq!((f.offset_m(0), f.offset_m(1)), (-4.0, 4.0));
        let all: Vec<usize> = (0..g.len()).collect();
        let lane = next_lane(&g, &all, &f, -20.0, -15.0).unwrap();
        // Three bands of 13.3 m; the swath stays inside the area: |u| ≤ (40 − 16) / 2.
        assert_eq!(
            lane.u, -12.0,
            "first band: cells −19 to −7, their middle −13, kept inside"
        );
        assert!(lane.v_from < lane.v_to, "flown from the near end: {lane:?}");
        let lane = next_lane(&g, &all, &f, 30.0, 15.0).unwrap();
        assert_eq!(lane.u, 12.0, "the last band: cells 7 to 19, kept inside");
        assert!(lane.v_from > lane.v_to);
        assert!(next_lane(&g, &[], &f, 0.0, 0.0).is_none());
    }

    #[test]
    fn a_swath_nearly_as_wide_as_the_area_flies_two_lanes_inside_it() {
        // The README's flock: 80 m across, a 74 m swath. Two lanes, each inside the area.
        let g = AreaGrid::new(
            &Area {
                id: 1,
                center_m: [0.0, 0.0],
                size_m: [80.0, 100.0],
                heading_deg: 60.0,
            },
            2.0,
        );
        let f = Formation {
            members: 10,
            spacing_m: 7.4,
            half_footprint_m: 4.6,
        };
        let all: Vec<usize> = (0..g.len()).collect();
        let lane = next_lane(&g, &all, &f, 40.0, -60.0).unwrap();
        assert!((lane.u - 3.0).abs() < 1e-9, "{lane:?}");
        let right: Vec<usize> = all
            .iter()
            .copied()
            .filter(|c| g.cell_centre(*c).0 > 0.0)
            .collect();
        let lane = next_lane(&g, &right, &f, 0.0, 60.0).unwrap();
        assert!(
            (lane.u - 3.0).abs() < 1e-9 && lane.v_from > lane.v_to,
            "{lane:?}"
        );
        let left: Vec<usize> = all
            .iter()
            .copied()
            .filter(|c| g.cell_centre(*c).0 < 0.0)
            .collect();
        let lane = next_lane(&g, &left, &f, 0.0, 60.0).unwrap();
        assert!((lane.u + 3.0).abs() < 1e-9, "{lane:?}");
    }

    #[test]
    fn only_needed_cells_are_flown() {
        let g = grid();
        let f = Formation {
            members: 1,
            spacing_m: 8.0,
            half_footprint_m: 5.0,
        };
        // One cell near the top right.
        let cell = (g.nv - 1) * g.nu + (g.nu - 1);
        let lane = next_lane(&g, &[cell], &f, 0.0, 0.0).unwrap();
        let (cu, cv) = g.cell_centre(cell);
        assert!((lane.u - cu).abs() <= f.swath_m() / 2.0);
        assert!(
            (lane.v_from - cv).abs() <= 3.0 && (lane.v_to - cv).abs() <= 3.0,
            "{lane:?}"
        );
    }
}
