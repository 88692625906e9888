//! The control channel: requests to a running world (pause, resume, step, kill, pace, status,
//! describe) and its replies, as JSON over iceoryx2 request-response, so that any tool — the
//! CLI, a viewer, a script with iceoryx2's bindings — can drive a run.
//!
//! A request is one JSON object with a `command` field, for instance
//! `{"command":"step","ticks":40}`; the reply is `{"ok":true,...}` or
//! `{"ok":false,"error":"..."}`. After sending, a client notifies the `control/wake` event
//! so that a paused world, which blocks, sees the request at once.
//!
//! The channel takes [`MAX_CLIENTS`] clients at once. The world refuses requests over
//! [`MAX_REQUEST_BYTES`] unread. A tool killed while connected keeps its place until its dead
//! node is removed: the world does that when the channel is full (looking every
//! [`DEAD_CLIENT_SWEEP`]) and when it ends, and a client that finds the channel full waits up
//! to [`OPEN_WAIT`] for a place.

use crate::lockstep::{
    CreateError, Notifiers, OpenError, TransferError, describe, service_create_error, wait_on,
};
use crate::services::RunNamespace;
use core::time::Duration;
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::port::client::Client;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::{Notifier, NotifierCreateError};
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::EventOpenError;
use iceoryx2::service::builder::request_response::RequestResponseOpenError;
use iceoryx2::service::header::payload_header::PayloadHeader;
use iceoryx2::service::port_factory::client::ClientCreateError;
use iceoryx2::service::port_factory::{event, request_response};
use model::mission::Mission;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Largest request, bytes: the world refuses a longer one without reading it (the longest
/// real request, `manual`, is about 120 bytes).
pub const MAX_REQUEST_BYTES: usize = 4096;

/// Clients the control channel takes at once (`uavsim ctl`, `uavsim list`, viewers,
/// scripts): iceoryx2's max clients of `control` and max notifiers of `control/wake`.
pub const MAX_CLIENTS: usize = 8;

/// Nodes on each control service: the world's and one per client, with as many again for
/// tools that opened the service and got no place.
const MAX_NODES: usize = 2 * MAX_CLIENTS;

/// How often, at most, the world looks at a full channel for dead clients: what a dead client
/// left counts against [`MAX_CLIENTS`] until it is removed.
pub const DEAD_CLIENT_SWEEP: Duration = Duration::from_millis(250);

/// How long [`ControlClient::open`] waits for a place on a full channel: long enough for the
/// world to sweep dead clients out ([`DEAD_CLIENT_SWEEP`]).
pub const OPEN_WAIT: Duration = Duration::from_secs(1);

type ControlService = request_response::PortFactory<ipc::Service, [u8], (), [u8], ()>;
type EventService = event::PortFactory<ipc::Service>;

/// What a client asks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControlRequest {
    /// Where the run is: tick, time, pause, pace, every agent's status.
    Status,
    /// Stop stepping before the next tick.
    Pause,
    /// Step again.
    Resume,
    /// Step exactly `ticks` ticks, then pause.
    Step {
        /// How many.
        ticks: u64,
    },
    /// Kill the UAV (or the base station) with agent id `agent`: it dies with cause `manual`.
    Kill {
        /// Its agent id.
        agent: u32,
    },
    /// Pacing: 0 as fast as possible, 1 real time, 4 four times real time.
    Pace {
        /// Simulated seconds per wall second; 0 for no pacing.
        factor: f64,
    },
    /// The resolved mission, for late joiners such as a viewer.
    Describe,
    /// Which cells the base station holds and which were lost (missions with areas).
    Coverage,
    /// Send the live feed's announcement (its channels and schemas) and the scene again: a
    /// relay (`uavsim foxglove`) that just subscribed to the feed asks. Changes nothing in
    /// the run.
    Announce,
    /// Fly the UAV with agent id `agent` by hand, or hand it back to its behaviour. The
    /// world holds the input for one second of wall time: a client that stops sending (a
    /// viewer closed or killed) hands the UAV back.
    Manual {
        /// Its agent id.
        agent: u32,
        /// `manual` (axes straight to the mixer), `attitude` (angles and thrust), `release`.
        mode: ManualMode,
        /// Roll, pitch, yaw -1..1 and throttle 0..1.
        axes: [f32; 4],
    },
}

model::wire_enum::wire_enum! {
    /// How a UAV flown by hand takes its axes.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub enum ManualMode: u8 {
        /// Back to its behaviour.
        Release = 0,
        /// The paper's manual mode: throttle and torques straight to the mixer.
        Manual = 1,
        /// Roll and pitch angles (±30° at full stick), a yaw rate and collective thrust.
        Attitude = 2,
    }
}

impl ManualMode {
    /// The mode of a [`model::wire::BodyState::manual_mode`] byte; unknown reads as release
    /// (a UAV is never flown by hand on a value this version does not know).
    pub fn from_wire(value: u8) -> Self {
        Self::try_from(value).unwrap_or(Self::Release)
    }
}

/// Coverage as the world scores it, for a viewer's overlay.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoverageCells {
    /// Side of a cell, m.
    pub cell_size_m: f64,
    /// Per area, in mission order.
    pub areas: Vec<AreaCells>,
}

/// One area's cells, as bit sets in cell order (`u` index first; see `model::coverage`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AreaCells {
    /// `areaId`.
    pub id: u32,
    /// Bit set: the base station holds a picture of the cell.
    pub held: Vec<u8>,
    /// Bit set: the cell's only pictures died with a failed UAV.
    pub lost: Vec<u8>,
}

/// Bit `index` of a bit set.
pub fn bit(bits: &[u8], index: usize) -> bool {
    bits.get(index / 8)
        .is_some_and(|b| b & (1 << (index % 8)) != 0)
}

/// A bit set of `flags`.
pub fn bits_of(flags: impl ExactSizeIterator<Item = bool>) -> Vec<u8> {
    let mut bits = vec![0u8; flags.len().div_ceil(8)];
    for (i, f) in flags.enumerate() {
        if f {
            bits[i / 8] |= 1 << (i % 8);
        }
    }
    bits
}

/// One agent in a status reply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentStatusEntry {
    /// Agent id.
    pub id: u32,
    /// `alive`, `dead`, `crashed` or `hung`.
    pub status: String,
    /// Why it left the run, when it did.
    pub cause: Option<String>,
    /// True for the base station.
    pub base_station: bool,
    /// The control mode of its last command (`ControlMode` in agent_proc), while alive.
    #[serde(default)]
    pub mode: Option<u32>,
    /// The setpoint of its last command (meaning by mode).
    #[serde(default)]
    pub setpoint: Option<[f32; 4]>,
    /// Its radio counters, with a radio.
    #[serde(default)]
    pub radio: Option<model::radio::RadioCounters>,
    /// True while flown by hand.
    #[serde(default)]
    pub manual: bool,
    /// With sensors other than `ideal`: the position its last command said it believed it
    /// was at (its state estimate), world frame, m; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate_m: Option<[f64; 3]>,
}

/// Where a run is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunStatus {
    /// The run's name.
    pub run: String,
    /// The next tick to be stepped.
    pub tick: u64,
    /// Its simulated time, s.
    pub sim_time_s: f64,
    /// The mission's duration, s.
    pub duration_s: f64,
    /// True while paused.
    pub paused: bool,
    /// Pacing factor (0: as fast as possible).
    pub pace: f64,
    /// Every agent, UAVs in mission order, then the base station.
    pub agents: Vec<AgentStatusEntry>,
}

/// A reply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlReply {
    /// True when the request was carried out.
    pub ok: bool,
    /// Why not, when `ok` is false.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The run's status after the request (every successful reply has it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub status: Option<RunStatus>,
    /// The mission, for `describe`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mission: Option<Box<Mission>>,
    /// The cells, for `coverage`.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub coverage: Option<CoverageCells>,
    /// For `describe`: the world's working directory, against which the mission's relative
    /// model paths resolve.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub working_dir: Option<String>,
}

impl ControlReply {
    /// A refusal.
    pub fn error(message: impl Into<String>) -> Self {
        Self {
            ok: false,
            error: Some(message.into()),
            status: None,
            mission: None,
            coverage: None,
            working_dir: None,
        }
    }
}

/// The slowest pacing but 0 (as fast as possible): simulated seconds per wall second.
pub const MIN_PACE: f64 = 1e-3;
/// The fastest pacing asked for: beyond it, pace 0 (as fast as possible) is what is meant.
pub const MAX_PACE: f64 = 1e6;

/// A pacing factor outside its range: neither 0 nor [`MIN_PACE`] to [`MAX_PACE`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("expected 0 (as fast as possible) or a factor from {MIN_PACE} to {MAX_PACE}, found {0}")]
pub struct PaceOutOfRange(pub f64);

/// Why a control request is refused; its text is the reply's `error`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RequestRefused {
    /// Not JSON, or not one of the requests (an unknown command, a field missing, unknown
    /// or of the wrong type); the text is the JSON reader's.
    #[error("malformed request: {0}")]
    Malformed(String),
    /// `pace` with a factor outside its range (a pace of 1e-300 asked for waits beyond
    /// what a clock can time).
    #[error("pace: {0}")]
    Pace(#[from] PaceOutOfRange),
    /// `step` of 0 ticks.
    #[error("step: expected at least 1 tick")]
    NoTicks,
    /// `manual` with an axis that is not a finite number.
    #[error("manual: expected finite axes")]
    ManualAxes,
}

impl From<RequestRefused> for String {
    fn from(refused: RequestRefused) -> Self {
        refused.to_string()
    }
}

/// Checks a pacing factor: 0 (as fast as possible), or [`MIN_PACE`] to [`MAX_PACE`]
/// simulated seconds per wall second (NaN and infinities are outside).
pub fn check_pace(factor: f64) -> Result<f64, PaceOutOfRange> {
    if factor == 0.0 || (MIN_PACE..=MAX_PACE).contains(&factor) {
        Ok(factor)
    } else {
        Err(PaceOutOfRange(factor))
    }
}

/// Reads a request; the error says what is wrong with it, for the reply.
pub fn parse_request(bytes: &[u8]) -> Result<ControlRequest, RequestRefused> {
    let request: ControlRequest =
        serde_json::from_slice(bytes).map_err(|e| RequestRefused::Malformed(e.to_string()))?;
    match &request {
        ControlRequest::Pace { factor } => Ok(check_pace(*factor).map(|_| request)?),
        ControlRequest::Step { ticks: 0 } => Err(RequestRefused::NoTicks),
        ControlRequest::Manual { axes, .. } if axes.iter().any(|a| !a.is_finite()) => {
            Err(RequestRefused::ManualAxes)
        }
        _ => Ok(request),
    }
}

/// What one [`ControlServer::serve`] did.
#[derive(Debug, Default)]
pub struct Served {
    /// Requests carried out or refused.
    pub requests: usize,
    /// Transfer errors on the way: a reply lost (at most one per request), or requests that
    /// could not be received this time (they wait for the next call). The others were served.
    pub errors: Vec<TransferError>,
}

/// The world's end of the control channel.
pub struct ControlServer {
    server: Server<ipc::Service, [u8], (), [u8], ()>,
    wake: Listener<ipc::Service>,
    service: ControlService,
    wake_service: EventService,
    /// When [`Self::sweep_dead_clients`] looks next.
    next_sweep: Instant,
}

impl ControlServer {
    /// Creates the run's control services.
    pub fn create(node: &Node<ipc::Service>, ns: &RunNamespace) -> Result<Self, CreateError> {
        let name = ns.control()?;
        let service = node
            .service_builder(&name)
            .request_response::<[u8], [u8]>()
            .max_servers(1)
            .max_clients(MAX_CLIENTS)
            .max_active_requests_per_client(2)
            .max_nodes(MAX_NODES)
            .enable_safe_overflow_for_requests(true)
            .enable_safe_overflow_for_responses(true)
            .create()
            .map_err(|e| service_create_error(&name, ns, e))?;
        let wake_name = ns.control_wake()?;
        let wake_service = node
            .service_builder(&wake_name)
            .event()
            .event_id_max_value(0)
            .max_notifiers(MAX_CLIENTS)
            .max_listeners(1)
            .max_nodes(MAX_NODES)
            .create()
            .map_err(|e| service_create_error(&wake_name, ns, e))?;
        let port = |e: String| CreateError::Port {
            service: name.to_string(),
            detail: e,
        };
        Ok(Self {
            server: service
                .server_builder()
                .initial_max_slice_len(64 * 1024)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(|e| port(describe(e)))?,
            wake: wake_service
                .listener_builder()
                .create()
                .map_err(|e| port(describe(e)))?,
            service,
            wake_service,
            next_sweep: Instant::now(),
        })
    }

    /// Answers every pending request with `handle` (bytes in, reply out); a request over
    /// [`MAX_REQUEST_BYTES`] gets an error reply and never reaches `handle`. Never blocks,
    /// and never fails: what went wrong with one request is in [`Served::errors`].
    pub fn serve(&mut self, mut handle: impl FnMut(&[u8]) -> ControlReply) -> Served {
        self.sweep_dead_clients();
        let mut served = Served::default();
        let mut receive_failed = false;
        loop {
            let request = match self.server.receive() {
                Ok(Some(request)) => request,
                Ok(None) => break,
                // A client could not be connected: iceoryx2 connects the others and reports
                // it once per change of clients, so one more try receives theirs.
                Err(e) => {
                    served.errors.push(e.into());
                    if receive_failed {
                        break;
                    }
                    receive_failed = true;
                    continue;
                }
            };
            // The length the client wrote in the header, read before a slice of it exists.
            let len = request.header().number_of_elements();
            let reply = if len > MAX_REQUEST_BYTES as u64 {
                ControlReply::error(format!(
                    "request of {len} bytes refused: the limit is {MAX_REQUEST_BYTES} bytes"
                ))
            } else {
                handle(request.payload())
            };
            served.requests += 1;
            // A client that let go of its request (fire and forget, timed out) reads no reply.
            if request.is_connected()
                && let Err(e) = send_reply(&request, &reply)
            {
                served.errors.push(e);
            }
        }
        served
    }

    /// When the channel is full, so that a new client cannot get a place, removes what dead
    /// clients left on both control services; it looks at most every [`DEAD_CLIENT_SWEEP`],
    /// as a sweep costs about 0.15 ms per node of the services.
    fn sweep_dead_clients(&mut self) {
        let now = Instant::now();
        if now < self.next_sweep {
            return;
        }
        self.next_sweep = now + DEAD_CLIENT_SWEEP;
        let full = self.service.dynamic_config().number_of_clients() >= MAX_CLIENTS
            || self.wake_service.dynamic_config().number_of_notifiers() >= MAX_CLIENTS;
        if full {
            self.remove_dead_clients();
        }
    }

    /// Removes the ports and nodes of dead clients from both control services. Best effort: a
    /// node that another process is cleaning is its job, one that cannot be cleaned is tried
    /// again next time.
    fn remove_dead_clients(&self) {
        self.service.try_cleanup_dead_nodes();
        self.wake_service.try_cleanup_dead_nodes();
    }

    /// Blocks until a client announces a request, or `timeout`; true when woken.
    pub fn wait(&self, timeout: Duration) -> Result<bool, TransferError> {
        wait_on(&self.wake, timeout, Notifiers::Many)
    }
}

impl Drop for ControlServer {
    /// A dead client would keep the services, and their files in `/dev/shm`, after the
    /// world's ports are gone.
    fn drop(&mut self) {
        self.remove_dead_clients();
    }
}

/// Sends `reply` as the response to `request`.
fn send_reply(
    request: &ActiveRequest<ipc::Service, [u8], (), [u8], ()>,
    reply: &ControlReply,
) -> Result<(), TransferError> {
    let bytes = serde_json::to_vec(reply).unwrap_or_else(|_| b"{\"ok\":false}".to_vec());
    let response = request.loan_slice_uninit(bytes.len())?;
    response.write_from_slice(&bytes).send()?;
    Ok(())
}

/// Errors of [`ControlClient::request`].
#[derive(Debug, thiserror::Error)]
pub enum RequestError {
    /// The request could not be sent.
    #[error("cannot send the request: {0}")]
    Send(String),
    /// No reply came in time (the world is gone, or stuck).
    #[error("no reply within {0:?}")]
    Timeout(Duration),
    /// The reply is not a reply.
    #[error("the reply is not valid: {0}")]
    BadReply(String),
    /// The request has this many bytes, over [`MAX_REQUEST_BYTES`].
    #[error("a request of {0} bytes is over the limit of {MAX_REQUEST_BYTES} bytes")]
    TooLarge(usize),
}

/// A tool's end of the control channel.
pub struct ControlClient {
    client: Client<ipc::Service, [u8], (), [u8], ()>,
    wake: Notifier<ipc::Service>,
    _services: (ControlService, EventService),
}

/// Why one try of [`ControlClient::open`] failed.
enum OpenAttempt {
    /// Every place is taken: worth another try once the world swept dead clients out.
    Full(OpenError),
    /// Anything else (no such run, for one).
    Failed(OpenError),
}

impl OpenAttempt {
    fn new(full: bool, e: OpenError) -> Self {
        if full { Self::Full(e) } else { Self::Failed(e) }
    }
}

impl ControlClient {
    /// Opens the control channel of the running run `ns`; on a full channel it tries again
    /// for up to [`OPEN_WAIT`], as the world frees the places of dead clients.
    pub fn open(node: &Node<ipc::Service>, ns: &RunNamespace) -> Result<Self, OpenError> {
        let deadline = Instant::now() + OPEN_WAIT;
        loop {
            match Self::try_open(node, ns) {
                Ok(client) => return Ok(client),
                Err(OpenAttempt::Full(_)) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(OpenAttempt::Full(e) | OpenAttempt::Failed(e)) => return Err(e),
            }
        }
    }

    fn try_open(node: &Node<ipc::Service>, ns: &RunNamespace) -> Result<Self, OpenAttempt> {
        let name = ns.control().map_err(|e| OpenAttempt::Failed(e.into()))?;
        let wake_name = ns
            .control_wake()
            .map_err(|e| OpenAttempt::Failed(e.into()))?;
        let service_error = |name: &ServiceName, full: bool, e: String| {
            OpenAttempt::new(
                full,
                OpenError::Service {
                    service: name.to_string(),
                    detail: e,
                },
            )
        };
        let port_error = |name: &ServiceName, full: bool, e: String| {
            OpenAttempt::new(
                full,
                OpenError::Port {
                    service: name.to_string(),
                    detail: e,
                },
            )
        };
        let service = node
            .service_builder(&name)
            .request_response::<[u8], [u8]>()
            .open()
            .map_err(|e| {
                let full = e == RequestResponseOpenError::ExceedsMaxNumberOfNodes;
                service_error(&name, full, describe(e))
            })?;
        let wake_service = node
            .service_builder(&wake_name)
            .event()
            .open()
            .map_err(|e| {
                let full = e == EventOpenError::ExceedsMaxNumberOfNodes;
                service_error(&wake_name, full, describe(e))
            })?;
        let client = service
            .client_builder()
            .initial_max_slice_len(MAX_REQUEST_BYTES)
            .create()
            .map_err(|e| {
                let full = e == ClientCreateError::ExceedsMaxSupportedClients;
                port_error(&name, full, describe(e))
            })?;
        let wake = wake_service.notifier_builder().create().map_err(|e| {
            let full = e == NotifierCreateError::ExceedsMaxSupportedNotifiers;
            port_error(&wake_name, full, describe(e))
        })?;
        Ok(Self {
            client,
            wake,
            _services: (service, wake_service),
        })
    }

    /// Sends raw request bytes and waits up to `timeout` for the reply.
    pub fn request_bytes(
        &self,
        bytes: &[u8],
        timeout: Duration,
    ) -> Result<ControlReply, RequestError> {
        if bytes.len() > MAX_REQUEST_BYTES {
            return Err(RequestError::TooLarge(bytes.len()));
        }
        let request = self
            .client
            .loan_slice_uninit(bytes.len())
            .map_err(|e| RequestError::Send(describe(e)))?;
        let pending = request
            .write_from_slice(bytes)
            .send()
            .map_err(|e| RequestError::Send(describe(e)))?;
        self.wake
            .notify()
            .map_err(|e| RequestError::Send(describe(e)))?;
        let deadline = std::time::Instant::now() + timeout;
        // A tool, not the simulation path: polling the reply every millisecond is fine.
        loop {
            if let Some(response) = pending
                .receive()
                .map_err(|e| RequestError::BadReply(describe(e)))?
            {
                return serde_json::from_slice(response.payload())
                    .map_err(|e| RequestError::BadReply(e.to_string()));
            }
            if std::time::Instant::now() > deadline {
                return Err(RequestError::Timeout(timeout));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Sends `request` and waits up to `timeout` for the reply.
    pub fn request(
        &self,
        request: &ControlRequest,
        timeout: Duration,
    ) -> Result<ControlReply, RequestError> {
        let bytes = serde_json::to_vec(request).map_err(|e| RequestError::Send(e.to_string()))?;
        self.request_bytes(&bytes, timeout)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_read_and_refuse() {
        assert_eq!(
            parse_request(br#"{"command":"status"}"#),
            Ok(ControlRequest::Status)
        );
        assert_eq!(
            parse_request(br#"{"command":"step","ticks":40}"#),
            Ok(ControlRequest::Step { ticks: 40 })
        );
        assert_eq!(
            parse_request(br#"{"command":"kill","agent":3}"#),
            Ok(ControlRequest::Kill { agent: 3 })
        );
        assert!(
            parse_request(br#"{"command":"step","ticks":0}"#)
                .unwrap_err()
                .to_string()
                .contains("at least 1 tick")
        );
        for bad in ["-1", "1e-300", "0.000999", "1000001", "1e300"] {
            let request = format!(r#"{{"command":"pace","factor":{bad}}}"#);
            let e = parse_request(request.as_bytes()).unwrap_err().to_string();
            assert!(
                e.contains("pace") && e.contains("from 0.001 to 1000000"),
                "{e}"
            );
        }
        for good in [0.0, MIN_PACE, 1.0, MAX_PACE] {
            let request = format!(r#"{{"command":"pace","factor":{good}}}"#);
            assert_eq!(
                parse_request(request.as_bytes()),
                Ok(ControlRequest::Pace { factor: good })
            );
        }
        for garbage in [
            &b"\xff\xfe"[..],
            b"{}",
            b"{\"command\":\"fly\"}",
            b"[1,2]",
            b"{\"command\":\"kill\"}",
        ] {
            assert!(
                parse_request(garbage)
                    .unwrap_err()
                    .to_string()
                    .starts_with("malformed request"),
                "{garbage:?}"
            );
        }
    }

    #[test]
    fn replies_are_json_objects() {
        let r = serde_json::to_string(&ControlReply::error("no agent with id 7")).unwrap();
        assert_eq!(r, r#"{"ok":false,"error":"no agent with id 7"}"#);
    }
}
