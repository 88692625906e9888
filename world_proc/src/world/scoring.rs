//! The scoring part of the world, for a mission with areas and a base station: the pictures
//! the UAVs take (from their true pose), what reaches the base station (read from its inbox),
//! the ground lost with a UAV that dies, and the coverage the results report.

use super::WorldError;
use crate::coverage::{Coverage, CoverageSummary};
use crate::results::ResultsError;
use model::mission::Mission;
use model::wire::BodyState;
use protocol::radio_link::InboxReader;
use protocol::services::RunNamespace;

/// Coverage scored from the base station's inbox.
pub(super) struct Scoring {
    coverage: Coverage,
    base_inbox: InboxReader,
}

impl Scoring {
    /// The scoring of `mission`, watching the base station's inbox; `None` for a mission
    /// without areas or without a base station.
    pub(super) fn open(
        mission: &Mission,
        node: &iceoryx2::node::Node<iceoryx2::service::ipc::Service>,
        ns: &RunNamespace,
    ) -> Result<Option<Self>, WorldError> {
        let Some(coverage) = Coverage::new(mission) else {
            return Ok(None);
        };
        Ok(Some(Self {
            coverage,
            base_inbox: InboxReader::open(node, ns).map_err(WorldError::Observer)?,
        }))
    }

    /// The base station's slot.
    pub(super) fn base_slot(&self) -> usize {
        self.coverage.base_slot() as usize
    }

    /// The UAV in `slot` takes picture `seq` at `tick` from `body`, its true pose then.
    pub(super) fn take_picture(
        &mut self,
        slot: usize,
        tick: u64,
        seq: u32,
        body: &BodyState,
    ) -> Option<model::camera::PictureId> {
        self.coverage.take_picture(slot, tick, seq, body)
    }

    /// The coverage as it stands.
    pub(super) fn coverage(&self) -> &crate::coverage::Coverage {
        &self.coverage
    }

    /// Follows the picture reports delivered to the base station at `tick` and scores them
    /// while `base_alive` (a base station that died never read its inbox).
    pub(super) fn score_base_inbox(
        &mut self,
        tick: u64,
        base_alive: bool,
    ) -> Result<(), WorldError> {
        let coverage = &mut self.coverage;
        self.base_inbox.read(tick, |header, payload| {
            coverage.observe_inbox(tick, header, payload, base_alive)
        })?;
        Ok(())
    }

    /// The UAV in `slot` died; `alive` says, by slot, who still flies.
    pub(super) fn on_death(&mut self, slot: usize, alive: &[bool]) {
        self.coverage.on_death(slot, alive);
    }

    /// A row of `coverage.csv` at `tick`.
    pub(super) fn sample(&mut self, tick: u64) {
        self.coverage.sample(tick);
    }

    /// Opens `coverage.csv` in the results folder `dir`.
    pub(super) fn open_results(&mut self, dir: &std::path::Path) -> Result<(), ResultsError> {
        self.coverage.open(dir)
    }

    /// The first write that failed, once.
    pub(super) fn take_error(&mut self) -> Option<ResultsError> {
        self.coverage.take_error()
    }

    /// What the control channel's `coverage` request answers.
    pub(super) fn snapshot(&self) -> protocol::control::CoverageCells {
        self.coverage.snapshot()
    }

    /// The coverage of `summary.json`.
    pub(super) fn summary(&self) -> CoverageSummary {
        self.coverage.summary()
    }

    /// The coverage, handed over for its files and plots.
    pub(super) fn into_coverage(self) -> Coverage {
        self.coverage
    }
}
