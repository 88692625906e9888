//! What a run needs of the machine, known from the mission before anything starts, and the
//! check against the machine's limits: a run that cannot fit is refused at once, with what it
//! needs, the limit, and how to raise it, instead of failing half-started.
//!
//! The figures per agent (a UAV or the base station) were measured on hover and flocking
//! missions of 1 to 100 UAVs (docs/design.md, "What a run needs"), and carry a margin of
//! about a tenth: the world holds 54 + 3.3 descriptors per agent, the radio 70 + 1.1, an
//! agent 49 + 0.2; the run's shared memory is 12.5 MB and 171 KB per agent at full size.

use protocol::mission::Mission;

/// What a run of a mission needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Needs {
    /// Agents: UAVs and the base station.
    pub agents: u64,
    /// Open files of the world process (the largest of any process of the run).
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

impl Needs {
    /// What a run of `mission` needs.
    pub fn of(mission: &Mission) -> Self {
        Self::of_agents((mission.agents.len() + usize::from(mission.base_station.is_some())) as u64)
    }

    /// What a run of `agents` agents needs.
    pub fn of_agents(agents: u64) -> Self {
        let per =
            |base: u64, tenths_per_agent: u64| base + (tenths_per_agent * agents).div_ceil(10);
        Self {
            agents,
            world_fds: per(72, 35),
            radio_fds: per(80, 13),
            agent_fds: per(56, 3),
            world_maps: per(80, 40),
            shm_bytes: 14 * 1024 * 1024 + 192 * 1024 * agents,
            processes: agents + 2,
        }
    }
}

/// A limit of this machine the run does not fit.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Shortfall {
    /// The hard limit of open files (every process of the run raises its soft limit to it)
    /// is below what the world process needs.
    #[error(
        "the run needs {need} open files in its world process (72 + 3.5 per agent, {agents} agents); the hard limit is {hard}: raise it (`ulimit -Hn {need}` as root, then `ulimit -n {need}`; in a container its nofile limit), or run with --ignore-limits"
    )]
    FileDescriptors {
        /// What the world needs.
        need: u64,
        /// The hard limit.
        hard: u64,
        /// The run's agents.
        agents: u64,
    },
    /// `/dev/shm` has less room than the run's segments at their full size.
    #[error(
        "the run needs {need_mib} MiB of /dev/shm (14 MiB + 192 KiB per agent, {agents} agents); {free_mib} MiB are free: make it larger (`mount -o remount,size=1G /dev/shm` as root; in Docker --shm-size), remove what dead runs left (`uavsim clean`), or run with --ignore-limits"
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
        limit + (need - room)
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
            shm_free_bytes: shm_free_bytes(),
            processes: processes_limit(),
            max_maps: std::fs::read_to_string("/proc/sys/vm/max_map_count")
                .ok()
                .and_then(|t| t.trim().parse().ok()),
        }
    }

    /// The first limit `needs` does not fit, if any.
    pub fn check(&self, needs: &Needs) -> Result<(), Shortfall> {
        if let Some(hard) = self.open_files_hard
            && hard < needs.world_fds
        {
            return Err(Shortfall::FileDescriptors {
                need: needs.world_fds,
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

/// The hard limit of `resource`; `None` when unlimited or unreadable.
fn hard_limit(resource: libc::__rlimit_resource_t) -> Option<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit with a valid rlimit struct.
    let rc = unsafe { libc::getrlimit(resource, &mut limit) };
    (rc == 0 && limit.rlim_max != libc::RLIM_INFINITY).then_some(limit.rlim_max)
}

/// Free bytes of /dev/shm.
fn shm_free_bytes() -> Option<u64> {
    let mut stat: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: a NUL-terminated path and a valid statvfs struct.
    let rc = unsafe { libc::statvfs(c"/dev/shm".as_ptr(), &mut stat) };
    (rc == 0).then(|| stat.f_bavail * stat.f_frsize)
}

/// RLIMIT_NPROC and this user's tasks now; `None` for root (not enforced) or no limit.
fn processes_limit() -> Option<(u64, u64)> {
    // SAFETY: getuid cannot fail.
    let uid = unsafe { libc::getuid() };
    if uid == 0 {
        return None;
    }
    let limit = hard_limit(libc::RLIMIT_NPROC)?;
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
            (10, 87, 81, 49, 92),
            (20, 120, 93, 51, 124),
            (40, 186, 117, 55, 186),
            (100, 384, 182, 67, 372),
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
            hard: 256,
            agents: 100,
        };
        let text = e.to_string();
        for part in [
            "422 open files",
            "the hard limit is 256",
            "ulimit -Hn 422",
            "--ignore-limits",
        ] {
            assert!(text.contains(part), "{text}");
        }
    }
}
