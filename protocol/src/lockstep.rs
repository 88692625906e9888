//! Both ends of the lockstep: the world's ([`WorldLink`]: publish the state, wake the
//! agents, collect their commands) and an agent's ([`AgentLink`]: wait for the tick, read the
//! state, send the command). The step order they take part in is written down once, in
//! `docs/protocol.md` (section 4, "The tick protocol").
//!
//! The data travels on iceoryx2; the waking is the run's futex barrier
//! ([`crate::barrier`]): one wake of every agent per tick, and one of the world when the last
//! awaited answer is in. Wakes carry nothing; the truth is in the samples, which carry their
//! tick, and a process re-checks them after every wake, so a spurious wake costs nothing but
//! a look. No port here ever blocks on a receiver: both publishers overflow. Observers may
//! still listen to the `world/tick` event, which the world notifies every tick.

use crate::barrier::{AgentBarrier, BarrierError, WorldBarrier};
use crate::services::{RunNamespace, ServiceSizes};
use core::time::Duration;
use iceoryx2::identifiers::UniquePublisherId;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::FileDescriptorBased;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::{event, publish_subscribe};
use model::wire::{AgentCommand, BodyState, StateHeader};

pub(crate) type StateService =
    publish_subscribe::PortFactory<ipc::Service, [BodyState], StateHeader>;
pub(crate) type CommandService = publish_subscribe::PortFactory<ipc::Service, [u8], AgentCommand>;
type EventService = event::PortFactory<ipc::Service>;

/// The events carry no information but the wake-up itself, so one id suffices. Every wait
/// drains a counter per possible id: iceoryx2's default of 256 ids cost a sixth of the
/// lockstep's time at 100 agents.
const EVENT_ID_MAX: usize = 0;

/// A subscriber of the world state.
pub(crate) type StateSubscriber = Subscriber<ipc::Service, [BodyState], StateHeader>;

/// A world state sample: header plus one [`BodyState`] per UAV.
pub type StateSample = Sample<ipc::Service, [BodyState], StateHeader>;

/// Errors of [`WorldLink::create`].
#[derive(Debug, thiserror::Error)]
pub enum CreateError {
    /// The namespace gave an invalid service name.
    #[error(transparent)]
    Namespace(#[from] crate::services::NamespaceError),
    /// A live run already uses this run name.
    #[error("a run named '{0}' is already running")]
    RunNameTaken(String),
    /// iceoryx2 could not create a service.
    #[error("cannot create service {service}: {detail}")]
    Service {
        /// The service's name.
        service: String,
        /// What iceoryx2 reported.
        detail: String,
    },
    /// iceoryx2 could not create a port.
    #[error("cannot create a port of {service}: {detail}")]
    Port {
        /// The service's name.
        service: String,
        /// What iceoryx2 reported.
        detail: String,
    },
    /// The run's tick barrier could not be created.
    #[error(transparent)]
    Barrier(#[from] BarrierError),
}

/// Errors of [`AgentLink::open`] and [`StateObserver::open`].
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The namespace gave an invalid service name.
    #[error(transparent)]
    Namespace(#[from] crate::services::NamespaceError),
    /// The service does not exist (the run is not running) or has another layout.
    #[error("cannot open service {service}: {detail}")]
    Service {
        /// The service's name.
        service: String,
        /// What iceoryx2 reported.
        detail: String,
    },
    /// iceoryx2 could not create a port (for instance, too many observers).
    #[error("cannot create a port of {service}: {detail}")]
    Port {
        /// The service's name.
        service: String,
        /// What iceoryx2 reported.
        detail: String,
    },
    /// The run's tick barrier could not be joined.
    #[error(transparent)]
    Barrier(#[from] BarrierError),
}

/// Errors while the barrier runs.
#[derive(Debug, thiserror::Error)]
pub enum TransferError {
    /// No shared memory left to loan a sample.
    #[error("cannot loan a sample: {0}")]
    Loan(#[from] iceoryx2::port::LoanError),
    /// A sample could not be delivered.
    #[error("cannot send: {0}")]
    Send(#[from] iceoryx2::port::SendError),
    /// Samples could not be received.
    #[error("cannot receive: {0}")]
    Receive(#[from] iceoryx2::port::ReceiveError),
    /// An event could not be sent.
    #[error("cannot notify: {0:?}")]
    Notify(iceoryx2::port::notifier::NotifierNotifyError),
    /// Waiting on an event failed.
    #[error("cannot wait for an event: {0}")]
    Wait(iceoryx2::port::listener::ListenerWaitError),
    /// Polling an event's socket failed.
    #[error("cannot poll for an event: {0}")]
    Poll(std::io::Error),
    /// New subscribers could not be connected.
    #[error("cannot connect new subscribers: {0}")]
    Connect(String),
    /// The body slice does not match the run's size.
    #[error("state holds {given} bodies but the run has {expected}")]
    BodyCount {
        /// Bodies given.
        given: usize,
        /// Bodies the run was created with.
        expected: usize,
    },
    /// An uplink handed to the radio names frames outside the bytes given with it.
    #[error("an uplink's frames at {start}..{end} lie outside the {len} bytes given")]
    UplinkOutOfRange {
        /// Where its frames start.
        start: usize,
        /// Where they end.
        end: usize,
        /// The bytes given.
        len: usize,
    },
}

/// What iceoryx2 reported, for a message (its errors display as `Type::Variant`).
pub(crate) fn describe(e: impl core::fmt::Display) -> String {
    e.to_string()
}

/// iceoryx2's errors of creating a service, told apart by their variants: which of them
/// means that a live service of that name exists (another run holds the name).
pub(crate) trait ServiceCreateFailure: core::fmt::Display {
    /// True for the variant `AlreadyExists`.
    fn already_exists(&self) -> bool;
}

impl ServiceCreateFailure
    for iceoryx2::service::builder::publish_subscribe::PublishSubscribeCreateError
{
    fn already_exists(&self) -> bool {
        matches!(self, Self::AlreadyExists)
    }
}

impl ServiceCreateFailure for iceoryx2::service::builder::event::EventCreateError {
    fn already_exists(&self) -> bool {
        matches!(self, Self::AlreadyExists)
    }
}

impl ServiceCreateFailure
    for iceoryx2::service::builder::request_response::RequestResponseCreateError
{
    fn already_exists(&self) -> bool {
        matches!(self, Self::AlreadyExists)
    }
}

/// The [`CreateError`] for `service` of the run `ns` that iceoryx2 could not create.
pub(crate) fn service_create_error(
    service: &ServiceName,
    ns: &RunNamespace,
    e: impl ServiceCreateFailure,
) -> CreateError {
    if e.already_exists() {
        CreateError::RunNameTaken(ns.run_name().to_string())
    } else {
        CreateError::Service {
            service: service.to_string(),
            detail: describe(e),
        }
    }
}

/// Who notifies the event a listener waits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Notifiers {
    /// Several processes, at any time (agents answering the world, control clients).
    Many,
    /// Only the world, and only once the waiter has answered the last notification (the
    /// tick events of agents and radio).
    One,
}

/// Waits on `listener` for up to `timeout`; true when woken by an event (or a signal).
///
/// iceoryx2's own `timed_wait` switches the socket between blocking and non-blocking and
/// sets a receive timeout on every call: seven system calls per wait. Polling the socket
/// instead keeps it non-blocking for good, which takes two to four, and a process that
/// waits every tick feels the difference.
///
/// iceoryx2 can leave a notification marked pending without a datagram to poll for, when
/// one notifier's notify overlaps the listener's drain of another's; with
/// [`Notifiers::Many`] the wait looks for it first (two system calls). A listener with
/// [`Notifiers::One`] drains before it answers, and the one notifier notifies again only
/// after the answer, so nothing can be pending unseen and the wait goes straight to the
/// poll: a hundred agents save two hundred system calls a tick.
pub(crate) fn wait_on(
    listener: &Listener<ipc::Service>,
    timeout: Duration,
    notifiers: Notifiers,
) -> Result<bool, TransferError> {
    use iceoryx2::port::listener::ListenerWaitError;
    let take = || match listener.try_wait(|_| {}) {
        Ok(n) => Ok(n > 0),
        Err(ListenerWaitError::InterruptSignal) => Ok(true),
        Err(e) => Err(TransferError::Wait(e)),
    };
    if notifiers == Notifiers::Many && take()? {
        return Ok(true);
    }
    // SAFETY: the descriptor belongs to the listener, which outlives this call; poll only
    // reads it.
    let fd = unsafe { listener.file_descriptor().native_handle() };
    let mut pfd = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    let ts = libc::timespec {
        tv_sec: timeout.as_secs() as libc::time_t,
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: one valid pollfd, a valid timespec, no signal mask change.
    let ready = unsafe { libc::ppoll(&mut pfd, 1, &ts, core::ptr::null()) };
    if ready < 0 {
        let error = std::io::Error::last_os_error();
        return match error.raw_os_error() {
            // A signal ends the wait early: the caller checks for termination requests.
            Some(libc::EINTR) => Ok(true),
            _ => Err(TransferError::Poll(error)),
        };
    }
    if ready == 0 {
        return Ok(false);
    }
    take()?;
    Ok(true)
}

/// The newest state sample of `subscriber`, whose buffer holds one sample (`buffer_size(1)`):
/// a newer sample replaces an unread one, so one receive is all it takes (a second, to see
/// that nothing follows, cost an agent a cache miss a tick).
pub(crate) fn newest_state(
    subscriber: &Subscriber<ipc::Service, [BodyState], StateHeader>,
) -> Result<Option<StateSample>, TransferError> {
    Ok(subscriber.receive()?)
}

/// The publisher a command came from: the world binds each slot to the publisher of its
/// `ready` command and drops what any other sends in that slot's name.
///
/// It is the id of the connection the subscriber received the sample through, which
/// iceoryx2 keeps on the receiving side, not the sample header's `publisher_id`, which the
/// sender writes along with the rest of the sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CommandOrigin(UniquePublisherId);

/// The world's end: publishes state, wakes agents, collects commands.
pub struct WorldLink {
    state: Publisher<ipc::Service, [BodyState], StateHeader>,
    tick: Notifier<ipc::Service>,
    /// One subscriber per command group.
    commands: Vec<Subscriber<ipc::Service, [u8], AgentCommand>>,
    barrier: WorldBarrier,
    body_count: usize,
    // Ports keep their services alive, but holding the factories makes that explicit.
    _services: (StateService, Vec<CommandService>, EventService),
}

impl WorldLink {
    /// Creates the run's services and its tick barrier (under the iceoryx2 `prefix`); fails
    /// with [`CreateError::RunNameTaken`] when another live run holds the name.
    pub fn create(
        node: &Node<ipc::Service>,
        ns: &RunNamespace,
        sizes: ServiceSizes,
        prefix: &str,
    ) -> Result<Self, CreateError> {
        let state_name = ns.state()?;
        let state_service = node
            .service_builder(&state_name)
            .publish_subscribe::<[BodyState]>()
            .user_header::<StateHeader>()
            .max_publishers(1)
            .max_subscribers(sizes.state_subscribers())
            .max_nodes(sizes.nodes())
            .history_size(1)
            .subscriber_max_buffer_size(2)
            .subscriber_max_borrowed_samples(2)
            .enable_safe_overflow(true)
            .create()
            .map_err(|e| service_create_error(&state_name, ns, e))?;
        let mut command_services = Vec::with_capacity(sizes.groups());
        for group in 0..sizes.groups() {
            let commands_name = ns.commands(group)?;
            command_services.push(
                node.service_builder(&commands_name)
                    .publish_subscribe::<[u8]>()
                    .user_header::<AgentCommand>()
                    .max_publishers(sizes.group_ports())
                    .max_subscribers(2)
                    .max_nodes(sizes.nodes())
                    .history_size(0)
                    .subscriber_max_buffer_size(4)
                    .enable_safe_overflow(true)
                    .create()
                    .map_err(|e| service_create_error(&commands_name, ns, e))?,
            );
        }
        let tick_name = ns.tick_event()?;
        let tick_service = node
            .service_builder(&tick_name)
            .event()
            .event_id_max_value(EVENT_ID_MAX)
            .max_notifiers(2)
            .max_listeners(sizes.tick_listeners())
            .max_nodes(sizes.nodes())
            .create()
            .map_err(|e| service_create_error(&tick_name, ns, e))?;

        let port = |service: &ServiceName, e: String| CreateError::Port {
            service: service.to_string(),
            detail: e,
        };
        let state = state_service
            .publisher_builder()
            .initial_max_slice_len(sizes.bodies.max(1))
            .max_loaned_samples(1)
            .create()
            .map_err(|e| port(&state_name, describe(e)))?;
        let tick = tick_service
            .notifier_builder()
            .create()
            .map_err(|e| port(&tick_name, describe(e)))?;
        let mut commands = Vec::with_capacity(command_services.len());
        for service in &command_services {
            commands.push(
                service
                    .subscriber_builder()
                    .create()
                    .map_err(|e| port(service.name(), describe(e)))?,
            );
        }
        // After the services: holding them, this run owns its name, and a barrier file of
        // the name is a dead run's.
        let barrier = WorldBarrier::create(prefix, ns.run_name(), sizes.agents as u32)?;
        Ok(Self {
            state,
            tick,
            commands,
            barrier,
            body_count: sizes.bodies,
            _services: (state_service, command_services, tick_service),
        })
    }

    /// Hands the last state to subscribers that joined since it was published (a viewer
    /// attaching to a paused run): iceoryx2 delivers history only when the publisher looks.
    pub fn update_connections(&self) -> Result<(), TransferError> {
        use iceoryx2::port::update_connections::UpdateConnections as _;
        self.state
            .update_connections()
            .map_err(|e| TransferError::Connect(describe(e)))
    }

    /// Publishes `state(n)` (step 1); the agents are woken by [`WorldLink::wake_agents`]
    /// once the radio has filled their inboxes.
    pub fn publish(&self, header: StateHeader, bodies: &[BodyState]) -> Result<(), TransferError> {
        if bodies.len() != self.body_count {
            return Err(TransferError::BodyCount {
                given: bodies.len(),
                expected: self.body_count,
            });
        }
        let mut sample = self.state.loan_slice_uninit(bodies.len())?;
        *sample.user_header_mut() = header;
        let sample = sample.write_from_fn(|i| bodies[i]);
        sample.send()?;
        Ok(())
    }

    /// Wakes every agent for the state just published (step 3); the world's wait then
    /// ends when `expected` of them (the live ones) have answered. Observers listening to
    /// `world/tick` are notified too.
    pub fn wake_agents(&self, expected: u32) -> Result<(), TransferError> {
        self.barrier.open_tick(expected);
        self.tick.notify().map_err(TransferError::Notify)?;
        Ok(())
    }

    /// Sets the answers awaited this tick, when agents died since it was opened.
    pub fn expect(&self, expected: u32) {
        self.barrier.expect(expected);
    }

    /// Blocks until every awaited answer has come, or `timeout`; true when woken.
    pub fn wait(&self, timeout: Duration) -> Result<bool, TransferError> {
        Ok(self.barrier.wait(timeout))
    }

    /// Hands every command received so far to `f`, with the publisher that sent it and the
    /// frames it carries (step 3).
    pub fn drain(
        &self,
        mut f: impl FnMut(CommandOrigin, &AgentCommand, &[u8]),
    ) -> Result<(), TransferError> {
        for group in &self.commands {
            while let Some(sample) = group.receive()? {
                f(
                    CommandOrigin(sample.origin()),
                    sample.user_header(),
                    sample.payload(),
                );
            }
        }
        Ok(())
    }
}

pub(crate) fn open_state(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
) -> Result<StateService, OpenError> {
    let name = ns.state()?;
    node.service_builder(&name)
        .publish_subscribe::<[BodyState]>()
        .user_header::<StateHeader>()
        .open()
        .map_err(|e| OpenError::Service {
            service: name.to_string(),
            detail: describe(e),
        })
}

/// Opens a running world's state with a subscriber that keeps only the newest sample (what
/// every reader but the world wants).
pub(crate) fn subscribe_state(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
) -> Result<(StateService, StateSubscriber), OpenError> {
    let service = open_state(node, ns)?;
    let state = service
        .subscriber_builder()
        .buffer_size(1)
        .create()
        .map_err(|e| OpenError::Port {
            service: ns.root() + "/world/state",
            detail: describe(e),
        })?;
    Ok((service, state))
}

/// Opens command group `group` of a running world.
pub(crate) fn open_commands(
    node: &Node<ipc::Service>,
    ns: &RunNamespace,
    group: usize,
) -> Result<CommandService, OpenError> {
    let name = ns.commands(group)?;
    node.service_builder(&name)
        .publish_subscribe::<[u8]>()
        .user_header::<AgentCommand>()
        .open()
        .map_err(|e| OpenError::Service {
            service: name.to_string(),
            detail: describe(e),
        })
}

/// A publisher of one agent's commands on `service`, whose frames of one tick take at most
/// `max_uplink_bytes` (its failure report, at most [`model::wire::MAX_FAILURE_BYTES`], fits
/// too).
pub(crate) fn command_publisher(
    service: &CommandService,
    max_uplink_bytes: usize,
) -> Result<Publisher<ipc::Service, [u8], AgentCommand>, OpenError> {
    service
        .publisher_builder()
        .initial_max_slice_len(max_uplink_bytes.max(model::wire::MAX_FAILURE_BYTES))
        .max_loaned_samples(1)
        .create()
        .map_err(|e| OpenError::Port {
            service: service.name().to_string(),
            detail: describe(e),
        })
}

/// An agent's end: waits for ticks, reads state, answers.
pub struct AgentLink {
    state: Subscriber<ipc::Service, [BodyState], StateHeader>,
    commands: Publisher<ipc::Service, [u8], AgentCommand>,
    barrier: AgentBarrier,
    _services: (StateService, CommandService),
}

impl AgentLink {
    /// Opens the services of a running world for the agent in `slot`, whose frames of one
    /// tick take at most `max_uplink_bytes` (its failure report, at most
    /// [`model::wire::MAX_FAILURE_BYTES`], fits too), and joins its tick barrier (under the
    /// iceoryx2 `prefix`).
    pub fn open(
        node: &Node<ipc::Service>,
        ns: &RunNamespace,
        slot: usize,
        max_uplink_bytes: usize,
        prefix: &str,
    ) -> Result<Self, OpenError> {
        let (state_service, state) = subscribe_state(node, ns)?;
        let command_service = open_commands(node, ns, crate::services::group_of(slot))?;
        let commands = command_publisher(&command_service, max_uplink_bytes)?;
        let barrier = AgentBarrier::open(prefix, ns.run_name())?;
        Ok(Self {
            state,
            commands,
            barrier,
            _services: (state_service, command_service),
        })
    }

    /// Blocks until the world opens a tick this agent has not seen, or `timeout`; true when
    /// woken (or a signal came).
    pub fn wait(&self, timeout: Duration) -> Result<bool, TransferError> {
        Ok(self.barrier.wait(timeout))
    }

    /// The newest state received, dropping older ones.
    pub fn latest_state(&self) -> Result<Option<StateSample>, TransferError> {
        newest_state(&self.state)
    }

    /// Publishes a command with the frames the agent sent this tick (`uplink`, empty for
    /// none) and counts the answer at the barrier (step 3): the last one awaited wakes the
    /// world. One sample carries both command and frames: a sample is what costs.
    pub fn send(&self, command: AgentCommand, uplink: &[u8]) -> Result<(), TransferError> {
        let mut sample = self.commands.loan_slice_uninit(uplink.len())?;
        *sample.user_header_mut() = command;
        sample.write_from_slice(uplink).send()?;
        self.barrier.arrive();
        Ok(())
    }
}

/// A read-only observer of a run's state (a viewer, `uavsim ctl`): never part of the barrier.
pub struct StateObserver {
    state: Subscriber<ipc::Service, [BodyState], StateHeader>,
    _service: StateService,
}

impl StateObserver {
    /// Subscribes to a running world's state; the newest state arrives at once (history 1).
    pub fn open(node: &Node<ipc::Service>, ns: &RunNamespace) -> Result<Self, OpenError> {
        let (service, state) = subscribe_state(node, ns)?;
        Ok(Self {
            state,
            _service: service,
        })
    }

    /// The newest state received so far.
    pub fn latest_state(&self) -> Result<Option<StateSample>, TransferError> {
        newest_state(&self.state)
    }
}
