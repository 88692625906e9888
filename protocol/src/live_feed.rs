//! The live feed: the run's Foxglove channels as the world builds them for `run.mcap`,
//! published for live relays (`uavsim foxglove`). Observers only: the feed never waits for
//! a reader, and what it carries never goes back into the run.
//!
//! One sample is a batch of records, each
//! `[kind u8][channel u16][log time ns u64][length u32][bytes]` (little-endian) after the
//! batch's sequence number (u64): a relay that falls behind loses whole batches (the
//! service overwrites the oldest, never blocks the world) and sees the gap in the numbers.
//! The world fills batches only while a relay subscribes.

use crate::lockstep::{OpenError, TransferError, describe};
use crate::services::RunNamespace;
use iceoryx2::prelude::{AllocationStrategy, Node, ipc};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

/// Relays that may subscribe at once (each serves any number of WebSocket clients).
pub const MAX_RELAYS: usize = 4;

/// Batches a relay's queue holds before the oldest is overwritten. Every place is a sample
/// as large as the largest batch (the scene with its terrain), for every relay: kept small,
/// so that a relay that falls behind touches little shared memory.
const RELAY_QUEUE_BATCHES: usize = 8;

/// How often the world looks for relays that died with their port still registered.
const DEAD_RELAY_SWEEP: std::time::Duration = std::time::Duration::from_secs(1);

/// Bytes of a record's head: kind, channel, log time, length.
const RECORD_HEAD_BYTES: usize = 1 + 2 + 8 + 4;

type FeedService = PortFactory<ipc::Service, [u8], ()>;

/// What a record carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordKind {
    /// A message on a channel.
    Message,
    /// The channels and schemas, as JSON (`channel` is 0): sent when a relay asks.
    Announce,
    /// The run ended; nothing follows.
    End,
}

impl RecordKind {
    fn byte(self) -> u8 {
        match self {
            Self::Message => 1,
            Self::Announce => 2,
            Self::End => 3,
        }
    }

    fn of(byte: u8) -> Option<Self> {
        match byte {
            1 => Some(Self::Message),
            2 => Some(Self::Announce),
            3 => Some(Self::End),
            _ => None,
        }
    }
}

/// One record of a batch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Record<'a> {
    /// What it is.
    pub kind: RecordKind,
    /// The channel, as numbered in the announcement.
    pub channel: u16,
    /// Simulated time of the message, ns.
    pub log_time_ns: u64,
    /// The message (JSON).
    pub bytes: &'a [u8],
}

/// A batch that does not parse (from a relay's point of view: a world of another version).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BatchError {
    /// Fewer bytes than a sequence number.
    #[error("a live-feed batch of {0} bytes has no sequence number")]
    NoSequence(usize),
    /// A record's head or bytes run past the batch's end.
    #[error("a live-feed record at byte {at} runs past the batch's {len} bytes")]
    Truncated {
        /// Where the record starts.
        at: usize,
        /// The batch's length.
        len: usize,
    },
    /// A record of a kind this version does not know.
    #[error("a live-feed record at byte {at} has unknown kind {kind}")]
    UnknownKind {
        /// Where the record starts.
        at: usize,
        /// Its kind byte.
        kind: u8,
    },
}

/// Appends a record to `batch`.
pub fn push_record(batch: &mut Vec<u8>, record: Record<'_>) {
    batch.push(record.kind.byte());
    batch.extend_from_slice(&record.channel.to_le_bytes());
    batch.extend_from_slice(&record.log_time_ns.to_le_bytes());
    // Messages are far below 4 GiB (the largest, a terrain's triangles, is megabytes).
    let len = u32::try_from(record.bytes.len()).unwrap_or(u32::MAX);
    batch.extend_from_slice(&len.to_le_bytes());
    batch.extend_from_slice(&record.bytes[..len as usize]);
}

/// The sequence number of `batch` and its records, each checked.
pub fn parse_batch(
    batch: &[u8],
) -> Result<(u64, impl Iterator<Item = Result<Record<'_>, BatchError>>), BatchError> {
    let Some((seq, mut rest)) = batch.split_first_chunk::<8>() else {
        return Err(BatchError::NoSequence(batch.len()));
    };
    let len = batch.len();
    let mut failed = false;
    let records = std::iter::from_fn(move || {
        if failed || rest.is_empty() {
            return None;
        }
        let at = len - rest.len();
        let parsed = parse_record(rest, at, len);
        match parsed {
            Ok((record, tail)) => {
                rest = tail;
                Some(Ok(record))
            }
            Err(e) => {
                failed = true;
                Some(Err(e))
            }
        }
    });
    Ok((u64::from_le_bytes(*seq), records))
}

fn parse_record(bytes: &[u8], at: usize, len: usize) -> Result<(Record<'_>, &[u8]), BatchError> {
    let truncated = BatchError::Truncated { at, len };
    let Some((head, rest)) = bytes.split_first_chunk::<RECORD_HEAD_BYTES>() else {
        return Err(truncated);
    };
    let kind = RecordKind::of(head[0]).ok_or(BatchError::UnknownKind { at, kind: head[0] })?;
    let channel = u16::from_le_bytes([head[1], head[2]]);
    let mut time = [0; 8];
    time.copy_from_slice(&head[3..11]);
    let size = u32::from_le_bytes([head[11], head[12], head[13], head[14]]) as usize;
    if rest.len() < size {
        return Err(truncated);
    }
    let (message, tail) = rest.split_at(size);
    Ok((
        Record {
            kind,
            channel,
            log_time_ns: u64::from_le_bytes(time),
            bytes: message,
        },
        tail,
    ))
}

/// The world's end of the feed.
pub struct LiveFeedPublisher {
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, [u8], ()>,
    service: FeedService,
    batch: Vec<u8>,
    sequence: u64,
    next_sweep: std::time::Instant,
}

impl LiveFeedPublisher {
    /// Creates the run's feed (the world, beside its other services).
    pub fn create(
        node: &Node<ipc::Service>,
        ns: &RunNamespace,
        nodes: usize,
    ) -> Result<Self, crate::lockstep::CreateError> {
        let name = ns.live_feed()?;
        let service = node
            .service_builder(&name)
            .publish_subscribe::<[u8]>()
            .max_publishers(1)
            .max_subscribers(MAX_RELAYS)
            .max_nodes(nodes)
            .history_size(0)
            .subscriber_max_buffer_size(RELAY_QUEUE_BATCHES)
            .subscriber_max_borrowed_samples(2)
            .enable_safe_overflow(true)
            .create()
            .map_err(|e| crate::lockstep::service_create_error(&name, ns, e))?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(64 * 1024)
            // A batch grows with the swarm, and the scene with its terrain.
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| crate::lockstep::CreateError::Port {
                service: name.to_string(),
                detail: describe(e),
            })?;
        Ok(Self {
            publisher,
            service,
            batch: Vec::new(),
            sequence: 0,
            next_sweep: std::time::Instant::now(),
        })
    }

    /// True while a relay subscribes: only then are batches filled. A relay killed with
    /// its port registered is swept out (at most once a second), so that it neither keeps
    /// the feed on nor holds a place.
    pub fn listening(&mut self) -> bool {
        use iceoryx2::service::port_factory::PortFactory as _;
        let subscribed = self.service.dynamic_config().number_of_subscribers() > 0;
        let now = std::time::Instant::now();
        if subscribed && now >= self.next_sweep {
            self.next_sweep = now + DEAD_RELAY_SWEEP;
            self.service.try_cleanup_dead_nodes();
            return self.service.dynamic_config().number_of_subscribers() > 0;
        }
        subscribed
    }

    /// Adds a record to the batch being filled.
    pub fn push(&mut self, record: Record<'_>) {
        if self.batch.is_empty() {
            self.batch.extend_from_slice(&self.sequence.to_le_bytes());
        }
        push_record(&mut self.batch, record);
    }

    /// Sends the batch being filled, if it holds a record.
    pub fn publish(&mut self) -> Result<(), TransferError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        use iceoryx2::port::update_connections::UpdateConnections as _;
        // A relay that just subscribed gets this batch, not only the next.
        self.publisher
            .update_connections()
            .map_err(|e| TransferError::Connect(describe(e)))?;
        let sample = self.publisher.loan_slice_uninit(self.batch.len());
        let result = sample.map_err(TransferError::from).and_then(|sample| {
            sample.write_from_slice(&self.batch).send()?;
            Ok(())
        });
        self.batch.clear();
        self.sequence += 1;
        result
    }
}

/// A relay's end of the feed.
pub struct LiveFeedSubscriber {
    subscriber: iceoryx2::port::subscriber::Subscriber<ipc::Service, [u8], ()>,
    _service: FeedService,
}

impl LiveFeedSubscriber {
    /// Subscribes to a running world's feed; fails with [`OpenError::Port`] when
    /// [`MAX_RELAYS`] relays are subscribed.
    pub fn open(node: &Node<ipc::Service>, ns: &RunNamespace) -> Result<Self, OpenError> {
        let name = ns.live_feed()?;
        let service = node
            .service_builder(&name)
            .publish_subscribe::<[u8]>()
            .open()
            .map_err(|e| OpenError::Service {
                service: name.to_string(),
                detail: describe(e),
            })?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(RELAY_QUEUE_BATCHES)
            .create()
            .map_err(|e| OpenError::Port {
                service: name.to_string(),
                detail: format!("{} (a run takes at most {MAX_RELAYS} relays)", describe(e)),
            })?;
        Ok(Self {
            subscriber,
            _service: service,
        })
    }

    /// The next batch received, handed to `take`; false when none waits.
    pub fn receive(&self, take: impl FnOnce(&[u8])) -> Result<bool, TransferError> {
        match self.subscriber.receive()? {
            Some(sample) => {
                take(sample.payload());
                Ok(true)
            }
            None => Ok(false),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(kind: RecordKind, channel: u16, t: u64, bytes: &[u8]) -> Record<'_> {
        Record {
            kind,
            channel,
            log_time_ns: t,
            bytes,
        }
    }

    #[test]
    fn a_batch_reads_back_record_by_record() {
        let mut batch = 7u64.to_le_bytes().to_vec();
        push_record(&mut batch, record(RecordKind::Announce, 0, 0, b"{}"));
        push_record(
            &mut batch,
            record(RecordKind::Message, 3, 2_500_000, b"[1,2]"),
        );
        push_record(&mut batch, record(RecordKind::End, 0, 5, b""));
        let (seq, records) = parse_batch(&batch).unwrap();
        assert_eq!(seq, 7);
        let records: Vec<_> = records.collect::<Result<_, _>>().unwrap();
        assert_eq!(
            records,
            vec![
                record(RecordKind::Announce, 0, 0, b"{}"),
                record(RecordKind::Message, 3, 2_500_000, b"[1,2]"),
                record(RecordKind::End, 0, 5, b""),
            ]
        );
    }

    #[test]
    fn a_broken_batch_is_an_error_never_a_panic() {
        assert_eq!(
            parse_batch(&[1, 2, 3]).err(),
            Some(BatchError::NoSequence(3))
        );
        let mut batch = 0u64.to_le_bytes().to_vec();
        push_record(&mut batch, record(RecordKind::Message, 1, 1, b"abcdef"));
        for cut in 9..batch.len() {
            let (_, mut records) = parse_batch(&batch[..cut]).unwrap();
            assert_eq!(
                records.next(),
                Some(Err(BatchError::Truncated { at: 8, len: cut }))
            );
            assert_eq!(records.next(), None);
        }
        batch[8] = 9;
        let (_, mut records) = parse_batch(&batch).unwrap();
        assert_eq!(
            records.next(),
            Some(Err(BatchError::UnknownKind { at: 8, kind: 9 }))
        );
    }
}
