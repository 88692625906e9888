//! The tick barrier: one futex(2) word the world bumps to wake every agent of a tick, and a
//! count the agents raise as they answer, of which only the last wakes the world.
//!
//! It lives in a shared memory file of the run, `/dev/shm/<prefix>barrier_<run>.uavsim`,
//! owner-only, which the world creates with its services and removes when it ends; agents
//! of a world that died remove it after it, as they do its services, and `uavsim clean`
//! removes one no live world holds. The data (state, commands, frames) stays on iceoryx2:
//! the barrier only wakes, and every process re-reads the samples after a wake, so a
//! spurious or merged wake is harmless.
//!
//! Why not iceoryx2's events: each is a Unix datagram socket, so a tick cost a send and a
//! poll per agent, and the world was woken once per agent instead of once per tick. Why not
//! iceoryx2's semaphore events: their timed wait spins before it sleeps (`iceoryx2-bb-posix`
//! `UnnamedSemaphore::timed_wait` on a monotonic clock), and waits must block.

use std::fs::OpenOptions;
use std::os::fd::AsRawFd as _;
use std::os::unix::fs::OpenOptionsExt as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

/// The words of the barrier, each on a cache line of its own: agents write `arrived`, the
/// world writes the others.
#[repr(C, align(64))]
struct Line(AtomicU32);

#[repr(C)]
struct Words {
    /// `MAGIC`, once the world has set the rest up.
    magic: Line,
    /// The tick generation: the world adds one to wake the agents (agents wait on it).
    seq: Line,
    /// Agents that answered since the world last opened a tick (the world waits on it).
    arrived: Line,
    /// Answers the world waits for this tick: the agent that makes `arrived` reach it wakes
    /// the world.
    expected: Line,
}

/// "UVB1": a barrier of this layout.
const MAGIC: u32 = 0x3142_5655;
/// The file's size: one page.
const FILE_BYTES: usize = 4096;

/// Why the barrier could not be made or joined.
#[derive(Debug, thiserror::Error)]
pub enum BarrierError {
    /// The shared memory file could not be created, opened, sized or mapped.
    #[error("the run's tick barrier {path}: {source}")]
    File {
        /// The file.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not a barrier this version of uavsim made.
    #[error("the run's tick barrier {0} is not one this version of uavsim made")]
    Foreign(String),
}

/// The barrier's file of run `run_name` under the iceoryx2 prefix `prefix`.
pub fn path(prefix: &str, run_name: &str) -> PathBuf {
    Path::new(crate::shm::SHM_DIR).join(format!("{prefix}barrier_{run_name}.uavsim"))
}

/// The run names of the barrier files under `prefix` (for `uavsim clean`).
pub fn runs_with_files(prefix: &str) -> Vec<(String, PathBuf)> {
    let start = format!("{prefix}barrier_");
    crate::shm::shm_files(prefix)
        .into_iter()
        .filter_map(|p| {
            let name = p.file_name()?.to_str()?.to_string();
            let run = name
                .strip_prefix(&start)?
                .strip_suffix(".uavsim")?
                .to_string();
            Some((run, p))
        })
        .collect()
}

/// A mapped barrier file.
struct Mapping {
    words: *const Words,
}

// SAFETY: the mapping is only accessed through atomics.
unsafe impl Send for Mapping {}
// SAFETY: as above.
unsafe impl Sync for Mapping {}

impl Mapping {
    fn map(file: &std::fs::File, path: &Path) -> Result<Self, BarrierError> {
        // SAFETY: a fresh shared read-write mapping of a file at least FILE_BYTES long.
        let ptr = unsafe {
            libc::mmap(
                core::ptr::null_mut(),
                FILE_BYTES,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                file.as_raw_fd(),
                0,
            )
        };
        if ptr == libc::MAP_FAILED {
            return Err(BarrierError::File {
                path: path.display().to_string(),
                source: std::io::Error::last_os_error(),
            });
        }
        Ok(Self {
            words: ptr.cast::<Words>(),
        })
    }

    fn words(&self) -> &Words {
        // SAFETY: the mapping is page aligned, FILE_BYTES long and lives as long as self.
        unsafe { &*self.words }
    }
}

impl Drop for Mapping {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `map`, unmapped once.
        unsafe { libc::munmap(self.words as *mut libc::c_void, FILE_BYTES) };
    }
}

/// How a futex wait ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Waited {
    /// Woken, or the word had already changed.
    Woken,
    /// The timeout passed.
    TimedOut,
    /// A signal arrived: the caller looks for termination requests.
    Interrupted,
}

/// Sleeps in the kernel while `word` holds `value`, for up to `timeout`.
fn futex_wait(word: &AtomicU32, value: u32, timeout: Duration) -> Waited {
    let ts = libc::timespec {
        tv_sec: timeout.as_secs().min(i64::MAX as u64) as libc::time_t,
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: FUTEX_WAIT on a 4-byte aligned word of a shared mapping, with a relative
    // timeout; the kernel only reads the word.
    let r = unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAIT,
            value,
            &ts as *const libc::timespec,
            core::ptr::null::<u32>(),
            0u32,
        )
    };
    if r == 0 {
        return Waited::Woken;
    }
    match std::io::Error::last_os_error().raw_os_error() {
        Some(libc::ETIMEDOUT) => Waited::TimedOut,
        Some(libc::EINTR) => Waited::Interrupted,
        // EAGAIN: the word no longer held `value`.
        _ => Waited::Woken,
    }
}

/// Wakes up to `count` waiters on `word`.
fn futex_wake(word: &AtomicU32, count: i32) {
    // SAFETY: FUTEX_WAKE on a word of a shared mapping.
    unsafe {
        libc::syscall(
            libc::SYS_futex,
            word.as_ptr(),
            libc::FUTEX_WAKE,
            count,
            core::ptr::null::<libc::timespec>(),
            core::ptr::null::<u32>(),
            0u32,
        )
    };
}

/// The world's end of the barrier; removes the file when dropped.
pub struct WorldBarrier {
    map: Mapping,
    path: PathBuf,
}

impl WorldBarrier {
    /// Creates the barrier of run `run_name`, replacing a file a dead run of that name left
    /// (the caller holds the run's name: its services exist). `agents` answers are awaited
    /// first: their `ready`.
    pub fn create(prefix: &str, run_name: &str, agents: u32) -> Result<Self, BarrierError> {
        let path = path(prefix, run_name);
        let file_error = |source| BarrierError::File {
            path: path.display().to_string(),
            source,
        };
        let _ = std::fs::remove_file(&path);
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(&path)
            .map_err(file_error)?;
        let barrier = Self {
            map: {
                file.set_len(FILE_BYTES as u64).map_err(file_error)?;
                Mapping::map(&file, &path)?
            },
            path,
        };
        let w = barrier.map.words();
        w.seq.0.store(0, Ordering::Relaxed);
        w.arrived.0.store(0, Ordering::Relaxed);
        w.expected.0.store(agents, Ordering::Relaxed);
        w.magic.0.store(MAGIC, Ordering::Release);
        Ok(barrier)
    }

    /// Opens a tick: `expected` answers are awaited, and every agent is woken (one system
    /// call, whatever their number).
    pub fn open_tick(&self, expected: u32) {
        let w = self.map.words();
        w.arrived.0.store(0, Ordering::SeqCst);
        w.expected.0.store(expected, Ordering::SeqCst);
        w.seq.0.fetch_add(1, Ordering::SeqCst);
        futex_wake(&w.seq.0, i32::MAX);
    }

    /// Sets the answers awaited this tick (an agent died since it was opened: one fewer).
    pub fn expect(&self, expected: u32) {
        self.map
            .words()
            .expected
            .0
            .store(expected, Ordering::SeqCst);
    }

    /// Blocks until every awaited answer has come, or `timeout`; true when they have (or a
    /// signal ended the wait), false on the timeout. The world then reads the commands.
    pub fn wait(&self, timeout: Duration) -> bool {
        let w = self.map.words();
        let arrived = w.arrived.0.load(Ordering::SeqCst);
        if arrived >= w.expected.0.load(Ordering::SeqCst) {
            return true;
        }
        match futex_wait(&w.arrived.0, arrived, timeout) {
            Waited::TimedOut => false,
            Waited::Woken | Waited::Interrupted => true,
        }
    }
}

impl Drop for WorldBarrier {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// An agent's end of the barrier.
pub struct AgentBarrier {
    map: Mapping,
    /// The generation the agent last saw (only this agent reads and writes it).
    seen: AtomicU32,
}

impl AgentBarrier {
    /// Joins the barrier of run `run_name` (the world has created it before it started the
    /// agent).
    pub fn open(prefix: &str, run_name: &str) -> Result<Self, BarrierError> {
        let path = path(prefix, run_name);
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(&path)
            .map_err(|source| BarrierError::File {
                path: path.display().to_string(),
                source,
            })?;
        let len = file.metadata().map(|m| m.len()).unwrap_or(0);
        if len < FILE_BYTES as u64 {
            return Err(BarrierError::Foreign(path.display().to_string()));
        }
        let map = Mapping::map(&file, &path)?;
        if map.words().magic.0.load(Ordering::Acquire) != MAGIC {
            return Err(BarrierError::Foreign(path.display().to_string()));
        }
        let seen = map.words().seq.0.load(Ordering::SeqCst);
        Ok(Self {
            map,
            seen: AtomicU32::new(seen),
        })
    }

    /// Blocks until the world opens a tick not seen yet, or `timeout`; true when it has (or
    /// a signal ended the wait).
    pub fn wait(&self, timeout: Duration) -> bool {
        let w = self.map.words();
        let seen = self.seen.load(Ordering::Relaxed);
        let now = w.seq.0.load(Ordering::SeqCst);
        if now != seen {
            self.seen.store(now, Ordering::Relaxed);
            return true;
        }
        let waited = futex_wait(&w.seq.0, seen, timeout);
        let now = w.seq.0.load(Ordering::SeqCst);
        self.seen.store(now, Ordering::Relaxed);
        now != seen || waited == Waited::Interrupted
    }

    /// Counts this agent's answer; the last one awaited wakes the world.
    pub fn arrive(&self) {
        let w = self.map.words();
        let arrived = w.arrived.0.fetch_add(1, Ordering::SeqCst) + 1;
        if arrived >= w.expected.0.load(Ordering::SeqCst) {
            futex_wake(&w.arrived.0, 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    fn run_name(tag: &str) -> String {
        format!("barrier-test-{tag}-{}", std::process::id())
    }

    #[test]
    fn the_last_answer_wakes_the_world_and_a_tick_wakes_every_agent() {
        let (prefix, run) = ("ut_barrier_", run_name("wake"));
        let world = WorldBarrier::create(prefix, &run, 3).unwrap();
        let agents: Vec<AgentBarrier> = (0..3)
            .map(|_| AgentBarrier::open(prefix, &run).unwrap())
            .collect();
        // Start-up: three readies awaited.
        agents[0].arrive();
        agents[1].arrive();
        assert!(!world.wait(Duration::from_millis(20)), "two of three");
        agents[2].arrive();
        assert!(world.wait(Duration::from_secs(5)));
        // A tick: every agent sees it once.
        world.open_tick(2);
        for a in &agents {
            assert!(a.wait(Duration::from_secs(5)));
            assert!(!a.wait(Duration::from_millis(5)), "the same tick twice");
        }
        agents[0].arrive();
        assert!(!world.wait(Duration::from_millis(5)));
        agents[1].arrive();
        assert!(world.wait(Duration::from_millis(5)));
        let file = path(prefix, &run);
        assert!(file.exists());
        drop(world);
        assert!(!file.exists(), "the world removes its barrier");
    }

    #[test]
    fn waits_block_across_threads_and_time_out() {
        let (prefix, run) = ("ut_barrier_", run_name("threads"));
        let world = WorldBarrier::create(prefix, &run, 1).unwrap();
        let agent = AgentBarrier::open(prefix, &run).unwrap();
        let started = Instant::now();
        assert!(!agent.wait(Duration::from_millis(30)));
        assert!(started.elapsed() >= Duration::from_millis(25));
        std::thread::scope(|s| {
            s.spawn(|| {
                assert!(agent.wait(Duration::from_secs(5)));
                agent.arrive();
            });
            std::thread::sleep(Duration::from_millis(20));
            world.open_tick(1);
            assert!(world.wait(Duration::from_secs(5)));
        });
    }

    #[test]
    fn a_file_that_is_not_a_barrier_is_refused() {
        let (prefix, run) = ("ut_barrier_", run_name("foreign"));
        let file = path(prefix, &run);
        std::fs::write(&file, b"not a barrier").unwrap();
        assert!(matches!(
            AgentBarrier::open(prefix, &run),
            Err(BarrierError::Foreign(_))
        ));
        std::fs::remove_file(&file).unwrap();
        assert!(matches!(
            AgentBarrier::open(prefix, &run),
            Err(BarrierError::File { .. })
        ));
        let listed = {
            let _world = WorldBarrier::create(prefix, &run, 0).unwrap();
            runs_with_files(prefix)
        };
        assert!(listed.iter().any(|(r, _)| *r == run), "{listed:?}");
    }
}
