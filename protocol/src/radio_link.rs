//! The ports around the radio process. The world creates every radio service when it creates
//! the run (so their sizes are the world's); the radio and the agents open them.
//!
//! Tick n with the radio: agents' frames ride with their commands. Once every agent answered
//! tick n, the world hands the radio those frames (`radio/uplinks`, one batch) and `state(n)`
//! (`radio/route`) and wakes it, then steps physics. Meanwhile the radio routes the
//! frames sent at n with the positions of `state(n)` (where everyone was when they left),
//! publishes the inbox of every frame due at n + 1 and its counters as of n + 1, and signals
//! done. At tick n + 1 the world publishes `state(n + 1)`, waits for counters that say n + 1
//! (usually there already: the radio worked while physics stepped), and wakes the agents,
//! which read `state(n + 1)` and their inbox together.

use crate::lockstep::{
    CreateError, Notifiers, OpenError, TransferError, describe, service_create_error, wait_on,
};
use crate::services::{RunNamespace, ServiceSizes};
use core::ops::Range;
use core::time::Duration;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use model::radio::{
    InFrame, InboxHeader, RadioCounters, RadioStatsHeader, UPLINK_RECORD_HEAD, UplinkBatchHeader,
    UplinkHeader, WireError, inbox_frames_into, uplink_record_head, uplinks_in,
};
use model::wire::{BodyState, StateHeader};

type BytesService<H> = publish_subscribe::PortFactory<ipc::Service, [u8], H>;
type StatsService = publish_subscribe::PortFactory<ipc::Service, [RadioCounters], RadioStatsHeader>;
type EventService = event::PortFactory<ipc::Service>;

/// A stats sample: the counters of every agent.
pub type StatsSample = Sample<ipc::Service, [RadioCounters], RadioStatsHeader>;

/// The tick of the radio's first stats sample, which says that it is connected and ready.
pub const RADIO_READY_TICK: u64 = u64::MAX;

/// Size of the first inbox slice; it doubles when a tick needs more.
const INITIAL_INBOX_BYTES: usize = 4 * 1024;

/// Size of the first uplink batch slice; it doubles when a tick needs more.
const INITIAL_UPLINKS_BYTES: usize = 4 * 1024;

fn open_error(service: &ServiceName, e: impl core::fmt::Display) -> OpenError {
    OpenError::Service {
        service: service.to_string(),
        detail: describe(e),
    }
}

fn port_error(service: &ServiceName, e: impl core::fmt::Display) -> OpenError {
    OpenError::Port {
        service: service.to_string(),
        detail: describe(e),
    }
}

/// The world's end: hands the radio a state to route with, waits for it, reads its counters.
pub struct WorldRadioLink {
    route: Publisher<ipc::Service, [BodyState], StateHeader>,
    uplinks: Publisher<ipc::Service, [u8], UplinkBatchHeader>,
    tick: Notifier<ipc::Service>,
    done: Listener<ipc::Service>,
    stats: Subscriber<ipc::Service, [RadioCounters], RadioStatsHeader>,
    body_count: usize,
    _services: (
        crate::lockstep::StateService,
        EventService,
        EventService,
        BytesService<UplinkBatchHeader>,
        BytesService<InboxHeader>,
        StatsService,
    ),
}

/// A service the world writes once a tick for the radio alone: one publisher, the radio and a
/// spare subscriber, only the newest sample kept.
fn world_to_radio<T, H>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
    ns: &RunNamespace,
    sizes: ServiceSizes,
) -> Result<publish_subscribe::PortFactory<ipc::Service, [T], H>, CreateError>
where
    T: core::fmt::Debug + IceoryxSend + ZeroCopySend,
    H: core::fmt::Debug + ZeroCopySend,
{
    node.service_builder(name)
        .publish_subscribe::<[T]>()
        .user_header::<H>()
        .max_publishers(1)
        .max_subscribers(2)
        .max_nodes(sizes.nodes())
        .history_size(0)
        .subscriber_max_buffer_size(1)
        .enable_safe_overflow(true)
        .create()
        .map_err(|e| service_create_error(name, ns, e))
}

/// Opens a run's service of `[T]` samples with the user header `H`.
fn open_slices<T, H>(
    node: &Node<ipc::Service>,
    name: &ServiceName,
) -> Result<publish_subscribe::PortFactory<ipc::Service, [T], H>, OpenError>
where
    T: core::fmt::Debug + IceoryxSend + ZeroCopySend,
    H: core::fmt::Debug + ZeroCopySend,
{
    node.service_builder(name)
        .publish_subscribe::<[T]>()
        .user_header::<H>()
        .open()
        .map_err(|e| open_error(name, e))
}

/// Creates the run's `radio/inbox` service: one publisher (the radio, or a host relay's
/// copy of it), every agent and the observers subscribed.
fn create_inbox_service(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
    sizes: ServiceSizes,
) -> Result<BytesService<InboxHeader>, CreateError> {
    let inbox_name = ns.radio_inbox()?;
    node.service_builder(&inbox_name)
        .publish_subscribe::<[u8]>()
        .user_header::<InboxHeader>()
        .max_publishers(1)
        .max_subscribers(sizes.agents + crate::services::MAX_OBSERVERS)
        .max_nodes(sizes.nodes())
        .history_size(0)
        // An agent takes its inbox every tick, after the radio is done: the newest is all
        // it needs, and every extra sample costs shared memory per subscriber.
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(1)
        .enable_safe_overflow(true)
        .create()
        .map_err(|e| service_create_error(&inbox_name, ns, e))
}

/// The inboxes of a run whose radio is elsewhere: a host relay creates the service on its
/// host and publishes there, byte for byte, what the radio published beside the world.
pub struct InboxPublisher {
    inbox: Publisher<ipc::Service, [u8], InboxHeader>,
    _service: BytesService<InboxHeader>,
}

impl InboxPublisher {
    /// Creates the run's `radio/inbox` service and its one publisher.
    pub fn create(
        node: &Node<ipc::Service>,
        ns: &RunNamespace,
        sizes: ServiceSizes,
    ) -> Result<Self, CreateError> {
        let service = create_inbox_service(node, ns, sizes)?;
        let inbox = service
            .publisher_builder()
            .initial_max_slice_len(INITIAL_INBOX_BYTES)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| CreateError::Port {
                service: service.name().to_string(),
                detail: describe(e),
            })?;
        Ok(Self {
            inbox,
            _service: service,
        })
    }

    /// Publishes the inbox of one tick.
    pub fn publish(&self, header: InboxHeader, payload: &[u8]) -> Result<(), TransferError> {
        let mut sample = self.inbox.loan_slice_uninit(payload.len())?;
        *sample.user_header_mut() = header;
        sample.write_from_slice(payload).send()?;
        Ok(())
    }
}

impl WorldRadioLink {
    /// Creates the run's radio services.
    pub fn create(
        node: &Node<ipc::Service>,
        ns: &RunNamespace,
        sizes: ServiceSizes,
    ) -> Result<Self, CreateError> {
        let event = |name: ServiceName| {
            node.service_builder(&name)
                .event()
                .event_id_max_value(0)
                .max_notifiers(2)
                .max_listeners(2)
                .max_nodes(sizes.nodes())
                .create()
                .map_err(|e| service_create_error(&name, ns, e))
        };
        let tick_name = ns.radio_tick_event()?;
        let done_name = ns.radio_done_event()?;
        let tick_service = event(tick_name)?;
        let done_service = event(done_name)?;
        let route_name = ns.radio_route()?;
        let route_service = world_to_radio::<BodyState, StateHeader>(node, &route_name, ns, sizes)?;
        let uplinks_name = ns.radio_uplinks()?;
        let uplinks_service =
            world_to_radio::<u8, UplinkBatchHeader>(node, &uplinks_name, ns, sizes)?;
        let inbox_service = create_inbox_service(node, ns, sizes)?;
        let stats_name = ns.radio_stats()?;
        let stats_service = node
            .service_builder(&stats_name)
            .publish_subscribe::<[RadioCounters]>()
            .user_header::<RadioStatsHeader>()
            .max_publishers(1)
            .max_subscribers(1 + crate::services::MAX_OBSERVERS)
            .max_nodes(sizes.nodes())
            .history_size(1)
            .subscriber_max_buffer_size(2)
            .enable_safe_overflow(true)
            .create()
            .map_err(|e| service_create_error(&stats_name, ns, e))?;
        let port = |name: &ServiceName, e: String| CreateError::Port {
            service: name.to_string(),
            detail: e,
        };
        let route = route_service
            .publisher_builder()
            .initial_max_slice_len(sizes.bodies.max(1))
            .max_loaned_samples(1)
            .create()
            .map_err(|e| port(&route_name, describe(e)))?;
        let uplinks = uplinks_service
            .publisher_builder()
            .initial_max_slice_len(INITIAL_UPLINKS_BYTES)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| port(&uplinks_name, describe(e)))?;
        let tick = tick_service
            .notifier_builder()
            .create()
            .map_err(|e| port(&tick_name, describe(e)))?;
        let done = done_service
            .listener_builder()
            .create()
            .map_err(|e| port(&done_name, describe(e)))?;
        let stats = stats_service
            .subscriber_builder()
            .create()
            .map_err(|e| port(&stats_name, describe(e)))?;
        Ok(Self {
            route,
            uplinks,
            tick,
            done,
            stats,
            body_count: sizes.bodies,
            _services: (
                route_service,
                tick_service,
                done_service,
                uplinks_service,
                inbox_service,
                stats_service,
            ),
        })
    }

    /// Hands `state(n)` and the uplinks of tick n to the radio and wakes it: it routes the
    /// frames sent at n with that state and fills the inboxes of n + 1. Each uplink is its
    /// header and where its frames lie in `frames`; they are copied once, straight into the
    /// radio's batch (its records as [`model::radio::put_uplink`] lays them out).
    pub fn route(
        &self,
        header: StateHeader,
        bodies: &[BodyState],
        uplinks: &[(UplinkHeader, Range<usize>)],
        frames: &[u8],
    ) -> Result<(), TransferError> {
        if bodies.len() != self.body_count {
            return Err(TransferError::BodyCount {
                given: bodies.len(),
                expected: self.body_count,
            });
        }
        let mut bytes = 0;
        for (_, range) in uplinks {
            if range.start > range.end || range.end > frames.len() {
                return Err(TransferError::UplinkOutOfRange {
                    start: range.start,
                    end: range.end,
                    len: frames.len(),
                });
            }
            bytes += UPLINK_RECORD_HEAD + range.len();
        }
        let mut batch = self.uplinks.loan_slice_uninit(bytes)?;
        *batch.user_header_mut() = UplinkBatchHeader {
            tick: header.tick,
            uplink_count: uplinks.len() as u32,
            reserved: 0,
        };
        let mut at = batch.payload_mut().iter_mut();
        for (uplink, range) in uplinks {
            let payload = &frames[range.clone()];
            let head = uplink_record_head(uplink, payload.len());
            // The record's bytes first: a zip takes from its first iterator before it finds
            // the second empty, and no cell of the loan may be skipped.
            for (byte, cell) in head.iter().chain(payload).zip(at.by_ref()) {
                cell.write(*byte);
            }
        }
        if at.len() != 0 {
            // Sized as the records' sum, the loan is full; a loan left short is never sent.
            return Err(TransferError::UplinkOutOfRange {
                start: bytes - at.len(),
                end: bytes,
                len: frames.len(),
            });
        }
        // SAFETY: every byte of the loan was written above (none is left in `at`).
        unsafe { batch.assume_init() }.send()?;
        let sample = self.route.loan_slice_uninit(bodies.len())?;
        let mut sample = sample.write_from_fn(|i| bodies[i]);
        *sample.user_header_mut() = header;
        sample.send()?;
        self.wake_radio()
    }

    /// Wakes the radio without a state to route: it looks at the newest state's phase (the
    /// end of the run).
    pub fn wake_radio(&self) -> Result<(), TransferError> {
        self.tick.notify().map_err(TransferError::Notify)?;
        Ok(())
    }

    /// Blocks until the radio signals, or `timeout`; true when woken.
    pub fn wait(&self, timeout: Duration) -> Result<bool, TransferError> {
        wait_on(&self.done, timeout, Notifiers::Many)
    }

    /// The newest counters the radio published.
    pub fn latest_stats(&self) -> Result<Option<StatsSample>, TransferError> {
        let mut latest = None;
        while let Some(sample) = self.stats.receive()? {
            latest = Some(sample);
        }
        Ok(latest)
    }
}

/// The radio process's end.
pub struct RadioLink {
    state: Subscriber<ipc::Service, [BodyState], StateHeader>,
    route: Subscriber<ipc::Service, [BodyState], StateHeader>,
    tick: Listener<ipc::Service>,
    done: Notifier<ipc::Service>,
    uplinks: Subscriber<ipc::Service, [u8], UplinkBatchHeader>,
    inbox: Publisher<ipc::Service, [u8], InboxHeader>,
    stats: Publisher<ipc::Service, [RadioCounters], RadioStatsHeader>,
    _services: (
        crate::lockstep::StateService,
        crate::lockstep::StateService,
        EventService,
        EventService,
        BytesService<UplinkBatchHeader>,
        BytesService<InboxHeader>,
        StatsService,
    ),
}

impl RadioLink {
    /// Opens a running world's radio services for `agents` counters.
    pub fn open(
        node: &Node<ipc::Service>,
        ns: &RunNamespace,
        agents: usize,
    ) -> Result<Self, OpenError> {
        let state_service = crate::lockstep::open_state(node, ns)?;
        let event = |name: ServiceName| {
            node.service_builder(&name)
                .event()
                .open()
                .map_err(|e| open_error(&name, e))
        };
        let tick_name = ns.radio_tick_event()?;
        let done_name = ns.radio_done_event()?;
        let tick_service = event(tick_name)?;
        let done_service = event(done_name)?;
        let route_name = ns.radio_route()?;
        let route_service = open_slices::<BodyState, StateHeader>(node, &route_name)?;
        let uplinks_name = ns.radio_uplinks()?;
        let uplinks_service = open_slices::<u8, UplinkBatchHeader>(node, &uplinks_name)?;
        let uplinks = uplinks_service
            .subscriber_builder()
            .create()
            .map_err(|e| port_error(&uplinks_name, e))?;
        let inbox_name = ns.radio_inbox()?;
        let inbox_service = open_slices::<u8, InboxHeader>(node, &inbox_name)?;
        let stats_name = ns.radio_stats()?;
        let stats_service = open_slices::<RadioCounters, RadioStatsHeader>(node, &stats_name)?;
        let state_name = ns.state()?;
        Ok(Self {
            state: state_service
                .subscriber_builder()
                .buffer_size(1)
                .create()
                .map_err(|e| port_error(&state_name, e))?,
            route: route_service
                .subscriber_builder()
                .buffer_size(1)
                .create()
                .map_err(|e| port_error(&route_name, e))?,
            tick: tick_service
                .listener_builder()
                .create()
                .map_err(|e| port_error(&tick_name, e))?,
            done: done_service
                .notifier_builder()
                .create()
                .map_err(|e| port_error(&done_name, e))?,
            uplinks,
            inbox: inbox_service
                .publisher_builder()
                .initial_max_slice_len(INITIAL_INBOX_BYTES)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .max_loaned_samples(1)
                .create()
                .map_err(|e| port_error(&inbox_name, e))?,
            stats: stats_service
                .publisher_builder()
                // The totals, and two channels counted apart.
                .initial_max_slice_len(agents.max(1) * 3)
                .max_loaned_samples(1)
                .create()
                .map_err(|e| port_error(&stats_name, e))?,
            _services: (
                state_service,
                route_service,
                tick_service,
                done_service,
                uplinks_service,
                inbox_service,
                stats_service,
            ),
        })
    }

    /// Blocks until the world signals a tick, or `timeout`; true when woken.
    pub fn wait(&self, timeout: Duration) -> Result<bool, TransferError> {
        wait_on(&self.tick, timeout, Notifiers::One)
    }

    /// The state the world handed over to route with, if a new one came.
    pub fn take_route(&self) -> Result<Option<crate::lockstep::StateSample>, TransferError> {
        crate::lockstep::newest_state(&self.route)
    }

    /// The newest world state.
    pub fn latest_state(&self) -> Result<Option<crate::lockstep::StateSample>, TransferError> {
        crate::lockstep::newest_state(&self.state)
    }

    /// Hands every uplink of the batch of `tick` to `f` (header, frames); `Err` when the batch
    /// is torn (its uplinks up to the tear were handed over).
    pub fn take_uplinks(
        &self,
        tick: u64,
        mut f: impl FnMut(&UplinkHeader, &[u8]),
    ) -> Result<Result<(), WireError>, TransferError> {
        let mut result = Ok(());
        while let Some(sample) = self.uplinks.receive()? {
            if sample.user_header().tick != tick {
                continue;
            }
            for uplink in uplinks_in(sample.payload()) {
                match uplink {
                    Ok((header, frames)) => f(&header, frames),
                    Err(e) => result = Err(e),
                }
            }
        }
        Ok(result)
    }

    /// Publishes the inbox of one tick.
    pub fn publish_inbox(&self, header: InboxHeader, payload: &[u8]) -> Result<(), TransferError> {
        let mut sample = self.inbox.loan_slice_uninit(payload.len())?;
        *sample.user_header_mut() = header;
        sample.write_from_slice(payload).send()?;
        Ok(())
    }

    /// Publishes the counters of every agent as of `tick`, and the next tick with frames due:
    /// `counters` holds the totals of every agent, then, for each of `channel_count`
    /// channels counted apart (0 or 2), every agent's counters on it.
    pub fn publish_stats(
        &self,
        tick: u64,
        next_due_tick: u64,
        counters: &[RadioCounters],
        channel_count: u32,
    ) -> Result<(), TransferError> {
        let mut sample = self.stats.loan_slice_uninit(counters.len())?;
        *sample.user_header_mut() = RadioStatsHeader {
            tick,
            next_due_tick,
            agent_count: (counters.len() / (1 + channel_count as usize)) as u32,
            channel_count,
        };
        sample.write_from_slice(counters).send()?;
        Ok(())
    }

    /// Tells the world the inboxes of this tick are ready.
    pub fn signal_done(&self) -> Result<(), TransferError> {
        self.done.notify().map_err(TransferError::Notify)?;
        Ok(())
    }
}

/// A reader of the inboxes: an agent's end (its frames leave with its command, see
/// [`crate::lockstep::AgentLink::send`]), or a read-only observer (the world scores what the
/// base station received).
pub struct InboxReader {
    inbox: Subscriber<ipc::Service, [u8], InboxHeader>,
    _service: BytesService<InboxHeader>,
}

impl InboxReader {
    /// Subscribes to a running world's inboxes.
    pub fn open(node: &Node<ipc::Service>, ns: &RunNamespace) -> Result<Self, OpenError> {
        let name = ns.radio_inbox()?;
        let service = open_slices::<u8, InboxHeader>(node, &name)?;
        Ok(Self {
            inbox: service
                .subscriber_builder()
                .create()
                .map_err(|e| port_error(&name, e))?,
            _service: service,
        })
    }

    /// The frames delivered to `receiver` at `tick`, copied into `frames` (emptied first; its
    /// buffers are reused); older inboxes are dropped.
    pub fn take(
        &self,
        tick: u64,
        receiver: u32,
        frames: &mut Vec<InFrame>,
    ) -> Result<Result<(), WireError>, TransferError> {
        // The buffer holds one sample, the newest: one receive finds it.
        if let Some(sample) = self
            .inbox
            .receive()?
            .filter(|sample| sample.user_header().tick == tick)
        {
            return Ok(inbox_frames_into(
                sample.user_header(),
                sample.payload(),
                receiver,
                frames,
            ));
        }
        frames.clear();
        Ok(Ok(()))
    }

    /// Hands the whole inbox of `tick`, every receiver's row, to `f` (header and payload, see
    /// [`model::radio::InboxRow`]) when there is one; older inboxes are dropped. The world
    /// reads it so to follow picture reports to every receiver.
    pub fn read<R>(
        &self,
        tick: u64,
        f: impl FnOnce(&InboxHeader, &[u8]) -> R,
    ) -> Result<Option<R>, TransferError> {
        Ok(self
            .inbox
            .receive()?
            .filter(|sample| sample.user_header().tick == tick)
            .map(|sample| f(sample.user_header(), sample.payload())))
    }
}
