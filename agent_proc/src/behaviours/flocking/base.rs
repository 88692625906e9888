//! The flock's base station: holds pictures, acknowledges them by id, tells the flock which
//! cells it holds (as the UAVs' report notes place them).

use super::Params;
use super::knowledge::Knowledge;
use super::messages::{FlockMessage, ReportNote};
use crate::behaviour::{StationContext, log_line};
use crate::radio::Report;
use model::camera::PictureId;
use model::coverage::AreaGrid;
use std::collections::{BTreeMap, BTreeSet};

/// Bits of one `Confirmed` chunk (200 bytes: well under a frame).
const CHUNK_CELLS: usize = 1600;

/// The base station's state.
pub struct Base {
    params: Params,
    knowledge: Knowledge,
    /// Cells it holds, per area.
    held_cells: Vec<Vec<bool>>,
    /// Every picture held.
    held: BTreeSet<PictureId>,
    /// Acknowledgements to send, by receiver.
    acks: BTreeMap<u32, Vec<PictureId>>,
    /// `Confirmed` chunks waiting for room in a tick: (area, first cell).
    chunks: Vec<(usize, usize)>,
    first_tick: u64,
    /// The tick of the last step (`behaviourRate`).
    last_tick: Option<u64>,
}

impl Base {
    /// The base station.
    pub fn new(params: Params, ctx: &StationContext<'_>) -> Self {
        let grids: Vec<AreaGrid> = AreaGrid::all(ctx.areas, ctx.camera.cell_size_m);
        let held_cells = grids.iter().map(|g| vec![false; g.len()]).collect();
        Self {
            params,
            knowledge: Knowledge::new(grids, ctx.camera),
            held_cells,
            held: BTreeSet::new(),
            acks: BTreeMap::new(),
            chunks: Vec::new(),
            first_tick: ctx.tick,
            last_tick: None,
        }
    }

    /// One tick.
    pub fn step(&mut self, ctx: &mut StationContext<'_>) {
        for message in ctx.radio.reports::<ReportNote>().into_iter().flatten() {
            let Report { ids, note } = message.body;
            for (k, id) in ids.into_iter().enumerate() {
                if self.held.insert(id)
                    && let Some(&[x, y, z]) = note.get(k)
                {
                    let half = ctx.camera.half_footprint_m(f64::from(z));
                    for (grid, cells) in self.knowledge.grids.iter().zip(self.held_cells.iter_mut())
                    {
                        grid.cells_under(f64::from(x), f64::from(y), half, |c| cells[c] = true);
                    }
                }
                // Acknowledged even when held already: the sender stops resending.
                self.acks.entry(message.from).or_default().push(id);
            }
        }
        let step = crate::behaviours::step_ticks(self.last_tick, ctx.tick);
        self.last_tick = Some(ctx.tick);
        let since = ctx.tick - self.first_tick;
        if crate::behaviours::due(since, self.params.confirm_ticks, step) && self.chunks.is_empty()
        {
            for (a, grid) in self.knowledge.grids.iter().enumerate() {
                for first in (0..grid.len()).step_by(CHUNK_CELLS) {
                    self.chunks.push((a, first));
                }
            }
        }
        // Acknowledgements first, then the coverage, as far as the frame limit lets.
        while ctx.radio.frames_left() > 0
            && let Some((&to, _)) = self.acks.iter().next()
        {
            let ids = self.acks.remove(&to).unwrap_or_default();
            if ctx
                .radio
                .send_to(to, &FlockMessage::Ack { ids: ids.clone() })
                .is_err()
            {
                self.acks.insert(to, ids);
                return;
            }
        }
        while ctx.radio.frames_left() > 0
            && let Some(&(area, first)) = self.chunks.first()
        {
            let cells = &self.held_cells[area];
            let last = (first + CHUNK_CELLS).min(cells.len());
            let mut bits = vec![0u8; (last - first).div_ceil(8)];
            for (i, held) in cells[first..last].iter().enumerate() {
                if *held {
                    bits[i / 8] |= 1 << (i % 8);
                }
            }
            let message = FlockMessage::Confirmed {
                area: area as u32,
                first_cell: first as u32,
                bits,
            };
            if ctx.radio.broadcast(&message).is_err() {
                return;
            }
            self.chunks.remove(0);
        }
    }

    /// Logs what the base station holds.
    pub fn finish(&self, ctx: &StationContext<'_>) {
        let fractions: Vec<String> = self
            .held_cells
            .iter()
            .map(|cells| {
                format!(
                    "{:.1} %",
                    100.0 * cells.iter().filter(|c| **c).count() as f64 / cells.len().max(1) as f64
                )
            })
            .collect();
        log_line(&format!(
            "uavsim flock base station {}: {} pictures held; areas covered {}",
            ctx.agent.id,
            self.held.len(),
            fractions.join(", ")
        ));
    }
}
