//! The clients of a relay, as the feed's thread sees them: a bounded queue each, fed
//! without waiting, and the counts of what each was sent and lost.

use crate::wire::Channel;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, MutexGuard};

/// What goes to a client's thread.
#[derive(Debug, Clone)]
pub(crate) enum Outgoing {
    /// The run's channels (the first announcement).
    Advertise(Arc<Vec<Channel>>),
    /// A message on a channel.
    Message(Arc<Latest>),
    /// The simulated time now, ns.
    Time(u64),
    /// The run ended.
    End,
}

/// A message as the relay keeps it: the newest of each channel waits for clients that
/// subscribe later (the scene is sent once, at the start or when it changes).
#[derive(Debug)]
pub(crate) struct Latest {
    /// The relay's count of messages: a client skips one it was sent as the newest.
    pub(crate) number: u64,
    /// The channel.
    pub(crate) channel: u16,
    /// Simulated time, ns.
    pub(crate) time_ns: u64,
    /// The JSON.
    pub(crate) bytes: Box<[u8]>,
}

/// What a client was sent and lost, and the channels it subscribes to (only their messages
/// take places in its queue).
#[derive(Debug, Default)]
pub(crate) struct ClientStats {
    /// Message frames sent.
    pub(crate) sent: AtomicU64,
    /// Items its full queue could not take.
    pub(crate) dropped: AtomicU64,
    /// Its subscribed channels.
    pub(crate) wanted: Mutex<std::collections::HashSet<u16>>,
}

impl ClientStats {
    /// Whether `item` is for this client: a message of a channel it does not subscribe to
    /// is not.
    fn wants(&self, item: &Outgoing) -> bool {
        match item {
            Outgoing::Message(m) => self
                .wanted
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .contains(&m.channel),
            _ => true,
        }
    }

    /// Sets whether it subscribes to `channel`.
    pub(crate) fn want(&self, channel: u16, wanted: bool) {
        let mut set = self
            .wanted
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if wanted {
            set.insert(channel);
        } else {
            set.remove(&channel);
        }
    }
}

/// A client's end of its queue.
pub(crate) struct Client {
    pub(crate) id: u64,
    pub(crate) queue: Receiver<Outgoing>,
    pub(crate) stats: Arc<ClientStats>,
}

struct Entry {
    id: u64,
    queue: SyncSender<Outgoing>,
    stats: Arc<ClientStats>,
}

#[derive(Default)]
struct State {
    entries: Vec<Entry>,
    next_id: u64,
    channels: Option<Arc<Vec<Channel>>>,
    /// The newest message of each channel.
    latest: std::collections::HashMap<u16, Arc<Latest>>,
    messages: u64,
    /// Totals of the clients that left.
    sent: u64,
    dropped: u64,
    served: u64,
}

/// Every client of the relay.
pub(crate) struct Clients {
    run: String,
    queue_items: usize,
    max_clients: usize,
    state: Mutex<State>,
}

/// The relay's counts at its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Totals {
    /// Clients that connected.
    pub clients: u64,
    /// Message frames sent to them.
    pub sent: u64,
    /// Items dropped because a client's queue was full.
    pub dropped: u64,
}

impl Clients {
    pub(crate) fn new(run: &str, queue_items: usize, max_clients: usize) -> Self {
        Self {
            run: run.to_string(),
            queue_items: queue_items.max(1),
            max_clients,
            state: Mutex::new(State::default()),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // A client thread that panicked leaves consistent data: every change is one push
        // or one retain.
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    pub(crate) fn run(&self) -> &str {
        &self.run
    }

    pub(crate) fn max(&self) -> usize {
        self.max_clients
    }

    pub(crate) fn is_full(&self) -> bool {
        self.lock().entries.len() >= self.max_clients
    }

    /// The channels, once the world announced them.
    pub(crate) fn channels(&self) -> Option<Arc<Vec<Channel>>> {
        self.lock().channels.clone()
    }

    /// Keeps the world's channels; the clients connected get them.
    pub(crate) fn set_channels(&self, channels: Vec<Channel>) {
        let channels = Arc::new(channels);
        self.lock().channels = Some(channels.clone());
        self.broadcast(&Outgoing::Advertise(channels));
    }

    /// A new client's queue.
    pub(crate) fn join(&self) -> Client {
        let (tx, rx) = sync_channel(self.queue_items);
        let stats = Arc::new(ClientStats::default());
        let mut state = self.lock();
        let id = state.next_id;
        state.next_id += 1;
        state.served += 1;
        state.entries.push(Entry {
            id,
            queue: tx,
            stats: stats.clone(),
        });
        Client {
            id,
            queue: rx,
            stats,
        }
    }

    /// Client `id` left: its counts go to the totals.
    pub(crate) fn leave(&self, id: u64) {
        let mut state = self.lock();
        if let Some(i) = state.entries.iter().position(|e| e.id == id) {
            let e = state.entries.swap_remove(i);
            state.sent += e.stats.sent.load(Ordering::Relaxed);
            state.dropped += e.stats.dropped.load(Ordering::Relaxed);
        }
    }

    /// Hands a message to every client's queue, and keeps it as its channel's newest.
    pub(crate) fn message(&self, channel: u16, time_ns: u64, bytes: &[u8]) {
        let mut state = self.lock();
        state.messages += 1;
        let latest = Arc::new(Latest {
            number: state.messages,
            channel,
            time_ns,
            bytes: bytes.into(),
        });
        state.latest.insert(channel, latest.clone());
        Self::hand_out(&state, &Outgoing::Message(latest));
    }

    /// The newest message of `channel`, if one came.
    pub(crate) fn latest(&self, channel: u16) -> Option<Arc<Latest>> {
        self.lock().latest.get(&channel).cloned()
    }

    /// Hands `item` to every client's queue without waiting: a full queue drops it.
    pub(crate) fn broadcast(&self, item: &Outgoing) {
        Self::hand_out(&self.lock(), item);
    }

    fn hand_out(state: &State, item: &Outgoing) {
        for e in state.entries.iter().filter(|e| e.stats.wants(item)) {
            match e.queue.try_send(item.clone()) {
                Ok(()) | Err(TrySendError::Disconnected(_)) => {}
                Err(TrySendError::Full(_)) => {
                    e.stats.dropped.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
    }

    /// Clients connected now.
    pub(crate) fn connected(&self) -> usize {
        self.lock().entries.len()
    }

    /// The counts so far, of every client that connected.
    pub(crate) fn totals(&self) -> Totals {
        let state = self.lock();
        let live = |f: fn(&ClientStats) -> &AtomicU64| {
            state
                .entries
                .iter()
                .map(|e| f(&e.stats).load(Ordering::Relaxed))
                .sum::<u64>()
        };
        Totals {
            clients: state.served,
            sent: state.sent + live(|s| &s.sent),
            dropped: state.dropped + live(|s| &s.dropped),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_queue_drops_and_counts_without_waiting() {
        let clients = Clients::new("r", 2, 4);
        let c = clients.join();
        for t in 0..5 {
            clients.broadcast(&Outgoing::Time(t));
        }
        assert_eq!(c.stats.dropped.load(Ordering::Relaxed), 3);
        assert!(matches!(c.queue.try_recv(), Ok(Outgoing::Time(0))));
        assert!(matches!(c.queue.try_recv(), Ok(Outgoing::Time(1))));
        assert!(c.queue.try_recv().is_err());
        clients.leave(c.id);
        assert_eq!(
            clients.totals(),
            Totals {
                clients: 1,
                sent: 0,
                dropped: 3
            }
        );
        assert_eq!(clients.connected(), 0);
    }

    #[test]
    fn places_are_limited() {
        let clients = Clients::new("r", 2, 1);
        assert!(!clients.is_full());
        let c = clients.join();
        assert!(clients.is_full());
        clients.leave(c.id);
        assert!(!clients.is_full());
    }
}
