//! The radio links of the Foxglove stream: which pairs of agents a frame was delivered
//! between since the last sample, read from the radio's inboxes while the stream is written
//! (`/radio/links`, drawn as lines). Pairs are unordered: a line for either direction.

use protocol::radio_link::InboxReader;
use protocol::services::RunNamespace;

/// Lines a sample draws at most; the rest are counted, not drawn. A hundred UAVs in range
/// of each other have 4950 links: drawn, their JSON alone cost a tenth of every tick, and a
/// thousand lines already fill the view.
pub(super) const MAX_LINKS_DRAWN: usize = 1000;

/// The pairs delivered between since the last [`RadioLinks::take`].
pub(super) struct RadioLinks {
    reader: InboxReader,
    /// Agents: UAV slots, then the base station.
    agents: usize,
    /// (agent id, slot), sorted by id.
    slot_of: Vec<(u32, usize)>,
    /// Bit `a * agents + b` (a < b): a frame went between slots a and b.
    bits: Vec<u64>,
    any: bool,
    /// The inbox's senders by frame index, as slots (scratch kept between inboxes).
    senders: Vec<usize>,
}

impl RadioLinks {
    /// Watches the inboxes of the run for the agents with `ids` (by slot).
    pub(super) fn open(
        node: &iceoryx2::node::Node<iceoryx2::service::ipc::Service>,
        ns: &RunNamespace,
        ids: Vec<u32>,
    ) -> Result<Self, protocol::lockstep::OpenError> {
        let agents = ids.len();
        let mut slot_of: Vec<(u32, usize)> =
            ids.into_iter().enumerate().map(|(s, id)| (id, s)).collect();
        slot_of.sort_unstable();
        Ok(Self {
            reader: InboxReader::open(node, ns)?,
            agents,
            slot_of,
            bits: vec![0; (agents * agents).div_ceil(64)],
            any: false,
            senders: Vec::new(),
        })
    }

    /// Marks every pair of the inbox of `tick` (none when the radio filled none then). An
    /// inbox that does not parse is skipped: the agents report it, this only draws.
    pub(super) fn note_inbox(
        &mut self,
        tick: u64,
    ) -> Result<(), protocol::lockstep::TransferError> {
        let Self {
            reader,
            agents,
            slot_of,
            bits,
            any,
            senders,
        } = self;
        let agents = *agents;
        reader.read(tick, |header, payload| {
            let Ok(first) = model::radio::InboxRow::new(header, payload, 0) else {
                return;
            };
            // Each frame's sender once; then each receiver's row is a scan of its bits.
            senders.clear();
            senders.extend(first.senders().map(|id| {
                slot_of
                    .binary_search_by_key(&id, |&(id, _)| id)
                    .map_or(usize::MAX, |i| slot_of[i].1)
            }));
            for to in 0..(header.receiver_count as usize).min(agents) {
                let Ok(row) = model::radio::InboxRow::new(header, payload, to as u32) else {
                    return;
                };
                for (w, mut word) in row.bitmap_words().enumerate() {
                    while word != 0 {
                        let frame = 64 * w + word.trailing_zeros() as usize;
                        word &= word - 1;
                        let from = senders.get(frame).copied().unwrap_or(usize::MAX);
                        if from < agents {
                            let bit = from.min(to) * agents + from.max(to);
                            bits[bit / 64] |= 1 << (bit % 64);
                            *any = true;
                        }
                    }
                }
            }
        })?;
        Ok(())
    }

    /// The pairs (slot a < slot b) marked since the last call, in order, at most
    /// [`MAX_LINKS_DRAWN`], and how many there were in all; the marks are cleared.
    pub(super) fn take(&mut self) -> (Vec<(usize, usize)>, usize) {
        let mut pairs = Vec::new();
        let mut total = 0;
        if !self.any {
            return (pairs, total);
        }
        for (w, word) in self.bits.iter_mut().enumerate() {
            let mut bits = std::mem::take(word);
            while bits != 0 {
                let bit = w * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                total += 1;
                if pairs.len() < MAX_LINKS_DRAWN {
                    pairs.push((bit / self.agents, bit % self.agents));
                }
            }
        }
        self.any = false;
        (pairs, total)
    }
}
