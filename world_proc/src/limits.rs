//! What a run needs of the machine, known from the mission before anything starts, and the
//! check against the machine's limits: a run that cannot fit is refused at once, with what it
//! needs, the limit, and how to raise it, instead of failing half-started.
//!
//! The figures per agent (a UAV or the base station) were measured on hover and flocking
//! missions of 1 to 100 UAVs (docs/design.md, "What a run needs"): the world holds 55 + 4.3
//! descriptors per agent (a child's last-words file among them), the radio 70 + 1.1, an agent 49 + 0.2; the run's shared memory is
//! 12.5 MB and 171 KB per agent at full size. The check asks for a margin over them: a
//! tenth or so at 100 agents, more at a few.

use model::mission::Mission;

/// What a run of a mission needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Needs {
    /// Agents: UAVs and the base station.
    pub agents: u64,
    /// Open files of the world process.
    pub world_fds: u64,
    /// Open files of the radio process.
    pub radio_fds: u64,
    /// Open files of one agent process.
    pub agent_fds: u64,
    /// Memory maps of the world process.
    pub world_maps: u64,
    /// Bytes of `/dev/shm` at the full size of every segment (tmpfs files are sparse: a
    /// segment that does not fit fails only when a page of it is first touched).
    pub shm_bytes: u64,
    /// Processes the run starts: the agents, the radio, a host gateway.
    pub processes: u64,
}

/// Open files of the world: a base and tenths per agent; likewise the radio's, an agent's,
/// and the world's memory maps.
const WORLD_FDS: (u64, u64) = (64, 46);
const RADIO_FDS: (u64, u64) = (80, 13);
const AGENT_FDS: (u64, u64) = (56, 3);
const WORLD_MAPS: (u64, u64) = (80, 40);
/// Shared memory: a base and a part per agent, bytes.
const SHM_BYTES: (u64, u64) = (14 << 20, 192 << 10);

impl Needs {
    /// What a run of `mission` needs.
    pub fn of(mission: &Mission) -> Self {
        Self::of_agents((mission.agents.len() + usize::from(mission.base_station.is_some())) as u64)
    }

    /// What a run of `agents` agents needs.
    pub fn of_agents(agents: u64) -> Self {
        let per = |(base, tenths_per_agent): (u64, u64)| {
            base.saturating_add(tenths_per_agent.saturating_mul(agents).div_ceil(10))
        };
        Self {
            agents,
            world_fds: per(WORLD_FDS),
            radio_fds: per(RADIO_FDS),
            agent_fds: per(AGENT_FDS),
            world_maps: per(WORLD_MAPS),
            shm_bytes: SHM_BYTES
                .0
                .saturating_add(SHM_BYTES.1.saturating_mul(agents)),
            processes: agents.saturating_add(2),
        }
    }

    /// Open files of the run's most demanding process (the world's, but for a few agents
    /// the radio's), and which it is.
    pub fn open_files(&self) -> (u64, &'static str) {
        [
            (self.world_fds, "world"),
            (self.radio_fds, "radio"),
            (self.agent_fds, "agent"),
        ]
        .into_iter()
        .max_by_key(|(n, _)| *n)
        .unwrap_or((self.world_fds, "world"))
    }
}

/// A limit of this machine the run does not fit.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Shortfall {
    /// The hard limit of open files (every process of the run raises its soft limit to it)
    /// is below what the run's most demanding process needs.
    #[error(
        "the run needs {need} open files in its {process} process ({agents} agents); the hard limit is {hard}: raise it (`prlimit --pid $$ --nofile={need}:{need}` as root, a nofile line in /etc/security/limits.conf, or the container's nofile ulimit), or run with --ignore-limits"
    )]
    FileDescriptors {
        /// What that process needs.
        need: u64,
        /// Which process needs the most: `world`, `radio` or `agent`.
        process: &'static str,
        /// The hard limit.
        hard: u64,
        /// The run's agents.
        agents: u64,
    },
    /// `/dev/shm` has less room than the run's segments at their full size.
    #[error(
        "the run needs {need_mib} MiB of /dev/shm ({agents} agents); {free_mib} MiB are free: make it larger (`mount -o remount,size=1G /dev/shm` as root; in Docker --shm-size), remove what dead runs left (`uavsim clean`), or run with --ignore-limits"
    )]
    SharedMemory {
        /// MiB needed (rounded up).
        need_mib: u64,
        /// MiB free (rounded down).
        free_mib: u64,
        /// The run's agents.
        agents: u64,
    },
    /// The user may start fewer processes (threads included) than the run adds.
    #[error(
        "the run starts {need} processes and this user may start {room} more (RLIMIT_NPROC {limit}): raise it (`ulimit -u {}`), or run with --ignore-limits",
        limit.saturating_add(need.saturating_sub(*room))
    )]
    Processes {
        /// Processes the run starts.
        need: u64,
        /// How many more this user may start now.
        room: u64,
        /// The limit.
        limit: u64,
    },
    /// A process may hold fewer memory maps than the world needs.
    #[error(
        "the run needs {need} memory maps in its world process; vm.max_map_count is {limit}: raise it (`sysctl vm.max_map_count={need}` as root), or run with --ignore-limits"
    )]
    MemoryMaps {
        /// What the world needs.
        need: u64,
        /// The limit.
        limit: u64,
    },
}

/// The limits of this machine that a run must fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Hard limit of open files; `None` for unlimited.
    pub open_files_hard: Option<u64>,
    /// Free bytes of `/dev/shm`; `None` when it cannot be read.
    pub shm_free_bytes: Option<u64>,
    /// RLIMIT_NPROC and the tasks this user runs now; `None` when unlimited or not enforced
    /// (root).
    pub processes: Option<(u64, u64)>,
    /// vm.max_map_count; `None` when it cannot be read.
    pub max_maps: Option<u64>,
}

impl Limits {
    /// This machine's, now.
    pub fn of_this_machine() -> Self {
        Self {
            open_files_hard: hard_limit(libc::RLIMIT_NOFILE),
            shm_free_bytes: free_bytes(std::path::Path::new("/dev/shm")),
            processes: processes_limit(),
            max_maps: std::fs::read_to_string("/proc/sys/vm/max_map_count")
                .ok()
                .and_then(|t| t.trim().parse().ok()),
        }
    }

    /// The first limit `needs` does not fit, if any.
    pub fn check(&self, needs: &Needs) -> Result<(), Shortfall> {
        let (need, process) = needs.open_files();
        if let Some(hard) = self.open_files_hard
            && hard < need
        {
            return Err(Shortfall::FileDescriptors {
                need,
                process,
                hard,
                agents: needs.agents,
            });
        }
        if let Some(free) = self.shm_free_bytes
            && free < needs.shm_bytes
        {
            const MIB: u64 = 1024 * 1024;
            return Err(Shortfall::SharedMemory {
                need_mib: needs.shm_bytes.div_ceil(MIB),
                free_mib: free / MIB,
                agents: needs.agents,
            });
        }
        if let Some((limit, running)) = self.processes {
            let room = limit.saturating_sub(running);
            if room < needs.processes {
                return Err(Shortfall::Processes {
                    need: needs.processes,
                    room,
                    limit,
                });
            }
        }
        if let Some(limit) = self.max_maps
            && limit < needs.world_maps
        {
            return Err(Shortfall::MemoryMaps {
                need: needs.world_maps,
                limit,
            });
        }
        Ok(())
    }
}

/// The limit of `resource`, soft or hard; `None` when unlimited or unreadable.
fn limit_of(resource: libc::__rlimit_resource_t, soft: bool) -> Option<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit with a valid rlimit struct.
    let rc = unsafe { libc::getrlimit(resource, &mut limit) };
    let value = if soft { limit.rlim_cur } else { limit.rlim_max };
    (rc == 0 && value != libc::RLIM_INFINITY).then_some(value)
}

/// The hard limit of `resource` (every process of a run raises its soft open-file limit to
/// it).
fn hard_limit(resource: libc::__rlimit_resource_t) -> Option<u64> {
    limit_of(resource, false)
}

/// How close to its open-file limit a process is taken to have run out: iceoryx2 opens a
/// few descriptors for each connection it tries, and gives up on the one that fails.
const OPEN_FILES_SLACK: u64 = 8;

/// The open files of the live process `pid` and its soft limit, when it has (all but
/// [`OPEN_FILES_SLACK`]) none left: the mark of a start-up that stalled for want of them
/// (a run started with `--ignore-limits`).
pub fn out_of_open_files(pid: u32) -> Option<(u64, u64)> {
    let open = match std::fs::read_dir(format!("/proc/{pid}/fd")) {
        Ok(fds) => fds.count() as u64,
        // This process cannot open even the listing: it is out of them itself.
        Err(e) if e.raw_os_error() == Some(libc::EMFILE) && pid == std::process::id() => {
            let soft = limit_of(libc::RLIMIT_NOFILE, true)?;
            return Some((soft, soft));
        }
        Err(_) => return None,
    };
    let limits = std::fs::read_to_string(format!("/proc/{pid}/limits")).ok()?;
    let soft = limits
        .lines()
        .find_map(|l| l.strip_prefix("Max open files"))?
        .split_whitespace()
        .next()?
        .parse::<u64>()
        .ok()?;
    (open + OPEN_FILES_SLACK >= soft).then_some((open, soft))
}

/// Free bytes of the filesystem that holds `path`, for an unprivileged user.
pub fn free_bytes(path: &std::path::Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt as _;
    let path = std::ffi::CString::new(path.as_os_str().as_bytes()).ok()?;
    // SAFETY: statvfs fills the zeroed struct; the path is NUL-terminated.
    let mut stat: libc::statvfs = unsafe { std::mem::zeroed() };
    let rc = unsafe { libc::statvfs(path.as_ptr(), &mut stat) };
    (rc == 0).then(|| stat.f_bavail.saturating_mul(stat.f_frsize))
}

/// RLIMIT_NPROC and this user's tasks now; `None` for root (not enforced) or no limit.
fn processes_limit() -> Option<(u64, u64)> {
    // SAFETY: getuid cannot fail.
    let uid = unsafe { libc::getuid() };
    if uid == 0 {
        return None;
    }
    // The kernel enforces the soft limit, which nothing of uavsim raises.
    let limit = limit_of(libc::RLIMIT_NPROC, true)?;
    Some((limit, tasks_of(uid)))
}

/// Tasks (threads) of processes whose real user is `uid`, from /proc.
fn tasks_of(uid: u32) -> u64 {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return 0;
    };
    entries
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().parse::<u32>().is_ok())
        .filter_map(|e| std::fs::read_to_string(e.path().join("status")).ok())
        .filter(|status| {
            status
                .lines()
                .find_map(|l| l.strip_prefix("Uid:"))
                .and_then(|ids| ids.split_whitespace().next())
                .and_then(|id| id.parse::<u32>().ok())
                == Some(uid)
        })
        .map(|status| {
            status
                .lines()
                .find_map(|l| l.strip_prefix("Threads:"))
                .and_then(|n| n.trim().parse::<u64>().ok())
                .unwrap_or(1)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn needs(agents: u64) -> Needs {
        Needs::of_agents(agents)
    }

    const ROOMY: Limits = Limits {
        open_files_hard: None,
        shm_free_bytes: None,
        processes: None,
        max_maps: None,
    };

    #[test]
    fn the_needs_cover_what_was_measured() {
        // Measured (world, radio, agent descriptors; world maps) at 1, 10, 20, 40, 100 UAVs
        // hovering, and for flocking.ini (10 UAVs and a base station).
        for (agents, world, radio, agent, maps) in [
            (1, 60, 72, 49, 65),
            (10, 97, 81, 49, 92),
            (20, 139, 93, 51, 124),
            (40, 227, 117, 55, 187),
            (100, 483, 187, 67, 372),
            (11, 105, 88, 56, 106),
        ] {
            let n = needs(agents);
            assert!(
                n.world_fds >= world && n.world_fds <= world * 13 / 10 + 16,
                "{n:?}"
            );
            assert!(n.radio_fds >= radio && n.agent_fds >= agent, "{n:?}");
            assert!(n.world_maps >= maps, "{n:?}");
        }
        // The measured shared memory at full size: 12.5 MB and 171 KB an agent.
        assert!(needs(100).shm_bytes >= 29_450 * 1024);
    }

    #[test]
    fn a_process_is_out_of_open_files_only_near_its_limit() {
        let me = std::process::id();
        assert_eq!(out_of_open_files(me), None, "the tests run far below it");
        assert_eq!(out_of_open_files(u32::MAX), None, "no such process");
    }

    #[test]
    fn for_a_few_agents_the_radio_needs_the_most_open_files() {
        assert_eq!(needs(1).open_files(), (needs(1).radio_fds, "radio"));
        assert_eq!(needs(100).open_files(), (needs(100).world_fds, "world"));
    }

    #[test]
    fn each_limit_refuses_just_below_the_need_and_passes_at_it() {
        let n = needs(100);
        let fds = |hard| Limits {
            open_files_hard: Some(hard),
            ..ROOMY
        };
        assert_eq!(fds(n.world_fds).check(&n), Ok(()));
        assert_eq!(
            fds(n.world_fds - 1).check(&n),
            Err(Shortfall::FileDescriptors {
                need: n.world_fds,
                process: "world",
                hard: n.world_fds - 1,
                agents: 100
            })
        );
        let shm = |free| Limits {
            shm_free_bytes: Some(free),
            ..ROOMY
        };
        assert_eq!(shm(n.shm_bytes).check(&n), Ok(()));
        assert!(matches!(
            shm(n.shm_bytes - 1).check(&n),
            Err(Shortfall::SharedMemory { .. })
        ));
        let procs = |limit, running| Limits {
            processes: Some((limit, running)),
            ..ROOMY
        };
        assert_eq!(procs(1000 + n.processes, 1000).check(&n), Ok(()));
        let short = procs(999 + n.processes, 1000).check(&n).unwrap_err();
        assert!(
            short
                .to_string()
                .contains(&format!("ulimit -u {}", 1000 + n.processes)),
            "{short}"
        );
        let maps = |limit| Limits {
            max_maps: Some(limit),
            ..ROOMY
        };
        assert_eq!(maps(n.world_maps).check(&n), Ok(()));
        assert!(matches!(
            maps(n.world_maps - 1).check(&n),
            Err(Shortfall::MemoryMaps { .. })
        ));
        assert_eq!(ROOMY.check(&n), Ok(()));
    }

    #[test]
    fn a_refusal_names_the_need_the_limit_and_the_command() {
        let e = Shortfall::FileDescriptors {
            need: 422,
            process: "world",
            hard: 256,
            agents: 100,
        };
        let text = e.to_string();
        for part in [
            "422 open files",
            "the hard limit is 256",
            "--nofile=422:422",
            "in its world process",
            "--ignore-limits",
        ] {
            assert!(text.contains(part), "{text}");
        }
    }
}
