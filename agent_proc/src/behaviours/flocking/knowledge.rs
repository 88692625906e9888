//! What a flock member knows about coverage: which members swept which cells (from their
//! heartbeats), which cells the base station holds (from its broadcasts), and so which cells
//! the flock still needs to photograph.

use super::messages::Picture;
use model::coverage::{AreaGrid, CameraSpec};
use std::collections::BTreeMap;

/// Coverage knowledge over every area of the mission.
#[derive(Debug, Clone)]
pub struct Knowledge {
    /// The areas' grids.
    pub grids: Vec<AreaGrid>,
    camera: CameraSpec,
    /// Per area, per cell: a bit per member that photographed it.
    sweepers: Vec<Vec<u64>>,
    /// Per area, per cell: the base station holds a picture of it.
    confirmed: Vec<Vec<bool>>,
    /// Members' bits, given in order of first sight (64 at most).
    bits: BTreeMap<u32, u64>,
    /// Bits of members whose cells are given up on: they failed, and their unconfirmed cells
    /// count as unswept (recovery).
    written_off: u64,
}

impl Knowledge {
    /// Knowledge over `grids` with `camera`.
    pub fn new(grids: Vec<AreaGrid>, camera: CameraSpec) -> Self {
        let sweepers = grids.iter().map(|g| vec![0; g.len()]).collect();
        let confirmed = grids.iter().map(|g| vec![false; g.len()]).collect();
        Self {
            grids,
            camera,
            sweepers,
            confirmed,
            bits: BTreeMap::new(),
            written_off: 0,
        }
    }

    fn bit(&mut self, member: u32) -> u64 {
        let next = self.bits.len();
        *self
            .bits
            .entry(member)
            .or_insert(if next < 64 { 1 << next } else { 0 })
    }

    /// `member` took `picture`.
    pub fn swept(&mut self, member: u32, picture: &Picture) {
        let bit = self.bit(member);
        let [x, y, z] = picture.position_m.map(f64::from);
        let half = self.camera.half_footprint_m(z);
        for (grid, sweepers) in self.grids.iter().zip(self.sweepers.iter_mut()) {
            grid.cells_under(x, y, half, |c| sweepers[c] |= bit);
        }
    }

    /// The base station says it holds pictures of the cells whose bits are set, in `area`
    /// from `first_cell`.
    pub fn confirm(&mut self, area: usize, first_cell: usize, bits: &[u8]) {
        let Some(confirmed) = self.confirmed.get_mut(area) else {
            return;
        };
        for (byte_index, byte) in bits.iter().enumerate() {
            for k in 0..8 {
                let cell = first_cell + byte_index * 8 + k;
                if byte & (1 << k) != 0
                    && let Some(c) = confirmed.get_mut(cell)
                {
                    *c = true;
                }
            }
        }
    }

    /// The base station acknowledged `picture`: it holds the cells under it.
    pub fn held(&mut self, picture: &Picture) {
        let [x, y, z] = picture.position_m.map(f64::from);
        let half = self.camera.half_footprint_m(z);
        for (grid, confirmed) in self.grids.iter().zip(self.confirmed.iter_mut()) {
            grid.cells_under(x, y, half, |c| confirmed[c] = true);
        }
    }

    /// True when `picture` shows some cell the base station is not known to hold.
    pub fn adds_to_base(&self, picture: &Picture) -> bool {
        let [x, y, z] = picture.position_m.map(f64::from);
        let half = self.camera.half_footprint_m(z);
        let mut adds = false;
        for (grid, confirmed) in self.grids.iter().zip(&self.confirmed) {
            grid.cells_under(x, y, half, |c| adds |= !confirmed[c]);
        }
        adds
    }

    /// From now on, cells that only `member` (and others written off) photographed and that the
    /// base station does not hold count as unswept: the flock goes back for them.
    pub fn write_off(&mut self, member: u32) {
        let bit = self.bit(member);
        self.written_off |= bit;
    }

    /// True when cell `cell` of `area` still needs a picture.
    pub fn needed(&self, area: usize, cell: usize) -> bool {
        let sweepers = self.sweepers[area][cell];
        !self.confirmed[area][cell] && (sweepers == 0 || sweepers & !self.written_off == 0)
    }

    /// Every cell of `area` that still needs a picture.
    pub fn needed_cells(&self, area: usize) -> Vec<usize> {
        (0..self.grids[area].len())
            .filter(|c| self.needed(area, *c))
            .collect()
    }

    /// Fraction of `area` the base station holds.
    pub fn confirmed_fraction(&self, area: usize) -> f64 {
        let c = &self.confirmed[area];
        c.iter().filter(|x| **x).count() as f64 / c.len().max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::coverage::Area;

    fn knowledge() -> Knowledge {
        let area = Area {
            id: 1,
            center_m: [0.0, 0.0],
            size_m: [20.0, 20.0],
            heading_deg: 0.0,
        };
        Knowledge::new(vec![AreaGrid::new(&area, 2.0)], CameraSpec::default())
    }

    fn picture(x: f32, y: f32) -> Picture {
        Picture {
            id: model::camera::PictureId { agent: 7, seq: 1 },
            tick: 0,
            position_m: [x, y, 5.0],
        }
    }

    #[test]
    fn swept_cells_are_no_longer_needed_until_their_only_sweeper_is_written_off() {
        let mut k = knowledge();
        assert_eq!(k.needed_cells(0).len(), 100);
        k.swept(7, &picture(-5.0, -5.0));
        k.swept(8, &picture(5.0, 5.0));
        let left = k.needed_cells(0).len();
        assert!(left < 100);
        k.write_off(7);
        let after = k.needed_cells(0).len();
        assert!(after > left, "7's cells are needed again");
        // Cells 7 shared with 8 stay covered; confirmed cells never come back.
        k.swept(8, &picture(-5.0, -5.0));
        assert_eq!(k.needed_cells(0).len(), left);
        let p = picture(5.0, 5.0);
        assert!(k.adds_to_base(&p));
        k.held(&p);
        assert!(!k.adds_to_base(&p), "held cells add nothing");
        k.confirm(0, 0, &[0xff; 13]);
        assert!(k.needed_cells(0).is_empty());
        assert_eq!(k.confirmed_fraction(0), 1.0);
    }
}
