//! `uavsim foxglove`: a running simulation's Foxglove channels, live over the Foxglove
//! WebSocket protocol, for Foxglove, Lichtblick or any client of the protocol.
//!
//! The relay is an observer: it subscribes to the world's live feed
//! ([`protocol::live_feed`]), which carries the messages the world builds for `run.mcap`,
//! asks the world once (a control request that changes nothing) to announce its channels
//! and scene, and serves any number of WebSocket clients, each with a thread and a bounded
//! queue. Nothing it does reaches the run: the world never waits for the feed, and a client
//! that stops reading loses messages (counted, and told in a status message), never slows
//! the run. A relay counts as one of the feed's [`protocol::live_feed::MAX_RELAYS`]
//! subscribers and one iceoryx2 node, whatever its clients.

mod client;
mod clients;
pub mod wire;

pub use clients::Totals;

use clients::{Clients, Outgoing};
use protocol::control::{ControlClient, ControlRequest};
use protocol::live_feed::{LiveFeedSubscriber, RecordKind, parse_batch};
use protocol::services::RunNamespace;
use std::net::TcpListener;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How long the relay waits for the world's answers.
const REPLY_TIMEOUT: Duration = Duration::from_secs(3);
/// How long a relay asks a world that is starting to announce its channels.
const ANNOUNCE_WAIT: Duration = Duration::from_secs(300);
/// How long a relay waits for the services of a world that just started.
const ATTACH_WAIT: Duration = Duration::from_secs(5);
/// How long the feed's thread sleeps when no batch waits.
const POLL_SLICE: Duration = Duration::from_millis(2);
/// How often the relay looks whether the world still runs.
const LIVENESS_EVERY: Duration = Duration::from_secs(1);
/// How long clients get to take what is queued once the run ended.
const DRAIN_AT_END: Duration = Duration::from_secs(2);

/// What a relay is given.
#[derive(Debug)]
pub struct RelayOptions {
    /// The iceoryx2 prefix of the run.
    pub prefix: String,
    /// The run's name.
    pub run: String,
    /// The bound listener clients connect to.
    pub listener: TcpListener,
    /// Items each client's queue holds before the newest are dropped (a sample of 1000
    /// UAVs is about 1010 messages).
    pub queue_items: usize,
    /// Clients served at once; more are refused at their handshake (HTTP 503).
    pub max_clients: usize,
}

impl RelayOptions {
    /// The defaults: 8192 queued items, 16 clients.
    pub fn new(prefix: String, run: String, listener: TcpListener) -> Self {
        Self {
            prefix,
            run,
            listener,
            queue_items: 8192,
            max_clients: 16,
        }
    }
}

/// Why the relay stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RelayEnd {
    /// The run ended and said so.
    RunEnded,
    /// The world went away without a word (killed).
    WorldGone,
    /// SIGINT or SIGTERM.
    Interrupted,
}

/// Why a relay could not start, or stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RelayError {
    /// The iceoryx2 configuration or node could not be set up.
    #[error("cannot set up shared memory: {0}")]
    Ipc(String),
    /// The run's name is not one a run can have.
    #[error(transparent)]
    Namespace(#[from] protocol::services::NamespaceError),
    /// The run's feed or control channel could not be opened (it is not running, or
    /// [`protocol::live_feed::MAX_RELAYS`] relays are attached).
    #[error("cannot attach to run '{run}': {source}")]
    Open {
        /// The run.
        run: String,
        /// Why.
        source: protocol::lockstep::OpenError,
    },
    /// The world did not answer the announce request.
    #[error("run '{run}' did not answer: {detail}")]
    NoAnswer {
        /// The run.
        run: String,
        /// Why.
        detail: String,
    },
    /// The feed could not be read.
    #[error("cannot read the live feed: {0}")]
    Feed(#[from] protocol::lockstep::TransferError),
    /// The listener could not be read.
    #[error("cannot serve clients: {0}")]
    Listen(std::io::Error),
}

/// What a relay did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RelayReport {
    /// Why it stopped.
    pub end: RelayEnd,
    /// Its clients' counts.
    pub totals: Totals,
    /// Batches of the feed lost because the relay fell behind the world.
    pub batches_lost: u64,
    /// Records of the feed that could not be read (a world of another version).
    pub bad_records: u64,
}

/// A relay attached to its run, not yet serving.
pub struct Relay {
    opts: RelayOptions,
    config: iceoryx2::config::Config,
    feed: LiveFeedSubscriber,
    /// The batch that carried the announcement: the channels, the scene.
    announcement: Vec<u8>,
    // Ports borrow nothing from the node, but it must outlive them.
    _node: iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>,
}

impl Relay {
    /// Attaches to the run: subscribes to its feed and has the world announce its
    /// channels.
    pub fn attach(opts: RelayOptions) -> Result<Self, RelayError> {
        let config =
            protocol::ipc::config(&opts.prefix).map_err(|e| RelayError::Ipc(e.to_string()))?;
        let ns = RunNamespace::new(&opts.run)?;
        let node = protocol::ipc::create_node(
            &config,
            &format!("{}foxglove", protocol::ipc::NODE_NAME_PREFIX),
        )
        .map_err(|e| RelayError::Ipc(e.to_string()))?;
        let open_error = |source| RelayError::Open {
            run: opts.run.clone(),
            source,
        };
        // The world's node shows before its services: a relay started with the run waits.
        let deadline = Instant::now() + ATTACH_WAIT;
        let feed = loop {
            match LiveFeedSubscriber::open(&node, &ns) {
                Ok(feed) => break feed,
                Err(protocol::lockstep::OpenError::Service { .. }) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => return Err(open_error(e)),
            }
        };
        // Subscribed first: the announcement comes on the feed. The control client is let
        // go once it came: it would hold one of the places of the tools.
        let control = ControlClient::open(&node, &ns).map_err(open_error)?;
        let announcement = wait_for_announcement(&control, &feed, &config, &opts.run)?;
        drop(control);
        Ok(Self {
            opts,
            config,
            feed,
            announcement,
            _node: node,
        })
    }

    /// Serves clients until the run ends, the world is gone or a signal comes.
    pub fn serve(self) -> Result<RelayReport, RelayError> {
        let Self {
            opts,
            config,
            feed,
            announcement,
            ..
        } = self;
        let clients = Arc::new(Clients::new(&opts.run, opts.queue_items, opts.max_clients));
        let listener = opts.listener.try_clone().map_err(RelayError::Listen)?;
        let accepting = clients.clone();
        std::thread::Builder::new()
            .name("foxglove-accept".into())
            .spawn(move || accept(&listener, &accepting))
            .map_err(RelayError::Listen)?;
        let mut relay = Feed {
            clients,
            last_sequence: None,
            latest_time_ns: 0,
            batches_lost: 0,
            bad_records: 0,
            announced: false,
        };
        // The scene of the announcement is the first that clients get.
        relay.relay_batch(&announcement);
        let end = relay.pump(&feed, &config, &opts.run)?;
        if end == RelayEnd::RunEnded {
            relay.drain();
        }
        Ok(RelayReport {
            end,
            totals: relay.clients.totals(),
            batches_lost: relay.batches_lost,
            bad_records: relay.bad_records,
        })
    }
}

/// Asks the world to announce its channels and returns the batch that carried the
/// announcement. A batch that the relay did not read in time is overwritten: the question is
/// asked again until an announcement is read.
fn wait_for_announcement(
    control: &ControlClient,
    feed: &LiveFeedSubscriber,
    config: &iceoryx2::config::Config,
    run: &str,
) -> Result<Vec<u8>, RelayError> {
    let deadline = Instant::now() + ANNOUNCE_WAIT;
    loop {
        ask_for_announcement(control, config, run, deadline)?;
        let asked = Instant::now();
        while asked.elapsed() < REPLY_TIMEOUT {
            let mut found = None;
            while feed.receive(|batch| {
                if found.is_none() && has_announcement(batch) {
                    found = Some(batch.to_vec());
                }
            })? {}
            if let Some(batch) = found {
                return Ok(batch);
            }
            std::thread::sleep(POLL_SLICE);
        }
        if Instant::now() >= deadline {
            return Err(RelayError::NoAnswer {
                run: run.to_string(),
                detail: "no announcement came on the live feed".into(),
            });
        }
    }
}

/// True when `batch` holds the world's announcement.
fn has_announcement(batch: &[u8]) -> bool {
    parse_batch(batch).is_ok_and(|(_, mut records)| {
        records.any(|r| r.is_ok_and(|r| r.kind == RecordKind::Announce))
    })
}

/// Asks the world to announce its channels. A world still starting (its agents coming up)
/// answers once it serves its control channel: the request is sent again while it runs,
/// until `deadline`.
fn ask_for_announcement(
    control: &ControlClient,
    config: &iceoryx2::config::Config,
    run: &str,
    deadline: Instant,
) -> Result<(), RelayError> {
    let no_answer = |detail: String| RelayError::NoAnswer {
        run: run.to_string(),
        detail,
    };
    loop {
        match control.request(&ControlRequest::Announce, REPLY_TIMEOUT) {
            Ok(reply) if reply.ok => return Ok(()),
            Ok(reply) => return Err(no_answer(reply.error.unwrap_or_default())),
            Err(protocol::control::RequestError::Timeout(_))
                if Instant::now() < deadline
                    && protocol::ipc::running_simulations(config)
                        .iter()
                        .any(|r| r == run) => {}
            Err(e) => return Err(no_answer(e.to_string())),
        }
    }
}

/// Accepts clients, a thread each, for as long as the process lives.
fn accept(listener: &TcpListener, clients: &Arc<Clients>) {
    for stream in listener.incoming() {
        match stream {
            Ok(stream) => {
                let clients = clients.clone();
                let spawned = std::thread::Builder::new()
                    .name("foxglove-client".into())
                    .spawn(move || client::serve(stream, clients));
                if let Err(e) = spawned {
                    log::warn!("cannot serve a Foxglove client: {e}");
                }
            }
            Err(e) => log::warn!("cannot accept a Foxglove client: {e}"),
        }
    }
}

/// The feed's thread: batches in, clients' queues out.
struct Feed {
    clients: Arc<Clients>,
    last_sequence: Option<u64>,
    latest_time_ns: u64,
    batches_lost: u64,
    bad_records: u64,
    announced: bool,
}

impl Feed {
    /// Relays batches until the run ends, the world is gone or a signal comes.
    fn pump(
        &mut self,
        feed: &LiveFeedSubscriber,
        config: &iceoryx2::config::Config,
        run: &str,
    ) -> Result<RelayEnd, RelayError> {
        let mut last_look = Instant::now();
        loop {
            if protocol::signals::termination_signal().is_some() {
                return Ok(RelayEnd::Interrupted);
            }
            let mut ended = false;
            let got = feed.receive(|batch| ended = self.relay_batch(batch))?;
            if ended {
                return Ok(RelayEnd::RunEnded);
            }
            if got {
                continue;
            }
            if last_look.elapsed() >= LIVENESS_EVERY {
                last_look = Instant::now();
                if !protocol::ipc::running_simulations(config)
                    .iter()
                    .any(|r| r == run)
                {
                    self.clients.broadcast(&Outgoing::End);
                    return Ok(RelayEnd::WorldGone);
                }
            }
            std::thread::sleep(POLL_SLICE);
        }
    }

    /// Hands a batch's records to the clients; true at the run's end.
    fn relay_batch(&mut self, batch: &[u8]) -> bool {
        let Ok((sequence, records)) = parse_batch(batch) else {
            self.bad_records += 1;
            return false;
        };
        if let Some(last) = self.last_sequence
            && sequence > last + 1
        {
            self.batches_lost += sequence - last - 1;
        }
        self.last_sequence = Some(sequence);
        let mut newest = None;
        for record in records {
            let Ok(record) = record else {
                self.bad_records += 1;
                break;
            };
            match record.kind {
                RecordKind::Announce => match wire::parse_announcement(record.bytes) {
                    Ok(channels) => {
                        if !self.announced {
                            self.announced = true;
                            self.clients.set_channels(channels);
                        }
                    }
                    Err(e) => {
                        log::warn!("{e}");
                        self.bad_records += 1;
                    }
                },
                // Until the channels are known, clients cannot subscribe to anything.
                RecordKind::Message if self.announced => {
                    newest = newest.max(Some(record.log_time_ns));
                    self.clients
                        .message(record.channel, record.log_time_ns, record.bytes);
                }
                RecordKind::Message => {}
                RecordKind::End => {
                    self.clients.broadcast(&Outgoing::End);
                    return true;
                }
            }
        }
        if let Some(t) = newest
            && t > self.latest_time_ns
        {
            self.latest_time_ns = t;
            self.clients.broadcast(&Outgoing::Time(t));
        }
        false
    }

    /// Gives the clients a moment to send what is queued and close.
    fn drain(&self) {
        let deadline = Instant::now() + DRAIN_AT_END;
        while self.clients.connected() > 0 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}
