//! The viewer's attachment to a running simulation: a read-only observer of the world's
//! state and a client of its control channel. Never part of the lockstep: attaching,
//! detaching or dying changes nothing in the run.

use core::time::Duration;
use iceoryx2::prelude::{Node, ipc};
use model::mission::Mission;
use model::wire::{BodyState, RunPhase, StateHeader};
use protocol::control::{
    ControlClient, ControlReply, ControlRequest, CoverageCells, ManualMode, RunStatus,
};
use protocol::ipc::{ChooseError, choose_simulation, running_simulations};
use protocol::lockstep::StateObserver;
use protocol::services::RunNamespace;

/// How long the viewer waits for the world to answer a request.
const REPLY_TIMEOUT: Duration = Duration::from_secs(3);

/// Why the viewer could not attach.
#[derive(Debug, thiserror::Error)]
pub enum AttachError {
    /// The iceoryx2 configuration or node could not be set up.
    #[error("cannot set up shared memory: {0}")]
    Ipc(String),
    /// No simulation could be chosen (none runs, several do, or not the one named).
    #[error(transparent)]
    Choose(#[from] ChooseError),
    /// The simulation runs but did not answer.
    #[error("simulation '{name}' did not answer: {detail}")]
    NoAnswer {
        /// Its name.
        name: String,
        /// Why.
        detail: String,
    },
}

/// Why a request failed.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The world did not answer (it ended, or is stuck).
    #[error("{0}")]
    Request(#[from] protocol::control::RequestError),
    /// The world refused the request; why.
    #[error("refused: {0}")]
    Refused(String),
}

/// The newest state of the run.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Tick, time, phase.
    pub header: StateHeader,
    /// Every UAV, in slot order.
    pub bodies: Vec<BodyState>,
}

impl Snapshot {
    /// The run's phase.
    pub fn phase(&self) -> Option<RunPhase> {
        self.header.phase().ok()
    }
}

/// An attached viewer.
pub struct Session {
    /// The run's name.
    pub run: String,
    /// The resolved mission, as the world describes it.
    pub mission: Mission,
    /// The world's working directory: the mission's relative model paths start there.
    pub working_dir: Option<std::path::PathBuf>,
    observer: StateObserver,
    /// The newest state received, kept for when nothing newer has come.
    last: std::cell::RefCell<Option<Snapshot>>,
    control: ControlClient,
    // Ports borrow nothing from the node, but it must outlive them.
    _node: Node<ipc::Service>,
}

/// The simulation to attach to: `name`, or the only one running.
pub fn choose(prefix: &str, name: Option<&str>) -> Result<String, AttachError> {
    Ok(choose_simulation(prefix, name)?)
}

impl Session {
    /// Attaches to the running simulation `run` under `prefix`.
    pub fn attach(prefix: &str, run: &str) -> Result<Self, AttachError> {
        let config = protocol::ipc::config(prefix).map_err(|e| AttachError::Ipc(e.to_string()))?;
        let not_running = || {
            AttachError::Choose(ChooseError::NotRunning {
                name: run.to_string(),
                running: running_simulations(&config),
            })
        };
        let ns = RunNamespace::new(run).map_err(|_| not_running())?;
        let node = protocol::ipc::create_node(
            &config,
            &format!("{}viewer", protocol::ipc::NODE_NAME_PREFIX),
        )
        .map_err(|e| AttachError::Ipc(e.to_string()))?;
        let observer = StateObserver::open(&node, &ns).map_err(|_| not_running())?;
        let control = ControlClient::open(&node, &ns).map_err(|_| not_running())?;
        let reply = control
            .request(&ControlRequest::Describe, REPLY_TIMEOUT)
            .map_err(|e| AttachError::NoAnswer {
                name: run.to_string(),
                detail: e.to_string(),
            })?;
        let working_dir = reply.working_dir.map(std::path::PathBuf::from);
        let Some(mission) = reply.mission else {
            return Err(AttachError::NoAnswer {
                name: run.to_string(),
                detail: reply
                    .error
                    .unwrap_or_else(|| "no mission in the reply".into()),
            });
        };
        Ok(Self {
            run: run.to_string(),
            mission: *mission,
            working_dir,
            observer,
            last: std::cell::RefCell::new(None),
            control,
            _node: node,
        })
    }

    /// The newest state published (at once after attaching: the world keeps the last one),
    /// or the last one received when nothing newer came.
    pub fn latest(&self) -> Option<Snapshot> {
        if let Some(sample) = self.observer.latest_state().ok().flatten() {
            *self.last.borrow_mut() = Some(Snapshot {
                header: *sample.user_header(),
                bodies: sample.payload().to_vec(),
            });
        }
        self.last.borrow().clone()
    }

    /// Waits up to `timeout` for a first state.
    pub fn wait_for_state(&self, timeout: Duration) -> Option<Snapshot> {
        let deadline = std::time::Instant::now() + timeout;
        loop {
            if let Some(s) = self.latest() {
                return Some(s);
            }
            if std::time::Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Sends `request` on the control channel; a reply that is not ok is an error.
    fn request(&self, request: &ControlRequest) -> Result<ControlReply, ControlError> {
        let reply = self.control.request(request, REPLY_TIMEOUT)?;
        if reply.ok {
            Ok(reply)
        } else {
            Err(ControlError::Refused(reply.error.unwrap_or_default()))
        }
    }

    /// Sends `request` and returns the run status its reply carries.
    fn status_of(&self, request: &ControlRequest) -> Result<RunStatus, ControlError> {
        self.request(request)?
            .status
            .ok_or_else(|| ControlError::Refused("no status in the reply".into()))
    }

    /// Where the run is: tick, pause, pace, every agent.
    pub fn status(&self) -> Result<RunStatus, ControlError> {
        self.status_of(&ControlRequest::Status)
    }

    /// Pauses before the next tick.
    pub fn pause(&self) -> Result<RunStatus, ControlError> {
        self.status_of(&ControlRequest::Pause)
    }

    /// Starts or resumes.
    pub fn resume(&self) -> Result<RunStatus, ControlError> {
        self.status_of(&ControlRequest::Resume)
    }

    /// Steps exactly `ticks` ticks, then pauses.
    pub fn step(&self, ticks: u64) -> Result<RunStatus, ControlError> {
        self.status_of(&ControlRequest::Step { ticks })
    }

    /// Simulated seconds per wall second; 0 as fast as possible.
    pub fn pace(&self, factor: f64) -> Result<RunStatus, ControlError> {
        self.status_of(&ControlRequest::Pace { factor })
    }

    /// Kills agent `id` (cause `manual`).
    pub fn kill(&self, id: u32) -> Result<RunStatus, ControlError> {
        self.status_of(&ControlRequest::Kill { agent: id })
    }

    /// Flies UAV `id` by hand with `axes` (roll, pitch, yaw, throttle), or releases it. The
    /// world drops the input a second after the last call.
    pub fn manual(&self, id: u32, mode: ManualMode, axes: [f32; 4]) -> Result<(), ControlError> {
        self.request(&ControlRequest::Manual {
            agent: id,
            mode,
            axes,
        })
        .map(|_| ())
    }

    /// The cells the base station holds and those lost; `None` without coverage.
    pub fn coverage(&self) -> Result<Option<CoverageCells>, ControlError> {
        Ok(self.request(&ControlRequest::Coverage)?.coverage)
    }
}
