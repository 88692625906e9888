//! A test tool: a UAV agent written on protocol's raw types rather than agent_proc, so that it
//! can send what agent_proc never would. It joins the run like any user executable (its
//! launch on standard input), answers every tick with its motors off (it stays where it
//! stands, on the ground), and misbehaves as its `attack` parameter says:
//!
//! | `attack` | what it sends besides |
//! |---|---|
//! | `none` (default) | nothing: an honest agent, for a run to compare with |
//! | `foreign` | at start-up, after its own `ready`, a `ready` in the name of slot `victim`; every tick from `fromTick` to `toTick` (excluded) a full-throttle command in the name of slot `victim` and one in the name of slot 4294967295; at `fromTick` it also tries to open a publisher of its own for `victim`'s slot, and logs how that went |
//! | `frames_max` | its command of `fromTick` announces 4294967295 frames |
//! | `over_rate` | ... carries `maxFramesPerTick + 1` frames |
//! | `oversize` | ... carries a frame of `maxFrameSize + 1` bytes |
//! | `short_payload` | ... announces 3 frames and carries 1 |
//! | `trailing` | ... announces 1 frame and carries 2 |
//! | `unflagged` | ... carries a frame without the uplink flag |
//! | `hog` | from `fromTick` on, allocates and touches 16 MiB more every tick, until an allocation fails (its memory limit) |
//!
//! Parameters: `attack`, `fromTick` (default 10), `toTick` (default `fromTick + 100`),
//! `victim` (a slot, default 0), `log` (a file for JSON lines on what it did).

use intruder::{Attack, NO_SLOT, broken_command, motors, ready};
use model::mission::{AgentLaunch, AgentSpec, ParamValue};
use model::wire::{AgentStatus, RunPhase};
use protocol::lockstep::AgentLink;
use protocol::{ipc, signals};
use std::io::Write as _;
use std::process::ExitCode;
use std::time::Duration;

// As uavsim's own agents: an allocation over the memory limit exits with the code that says so.
#[global_allocator]
static ALLOCATOR: protocol::attach::ExitWhenOutOfMemory = protocol::attach::ExitWhenOutOfMemory;

/// How long one wait for a tick lasts before the loop looks at signals and its parent.
const WAIT_SLICE: Duration = Duration::from_millis(100);

/// Why the intruder stopped early.
#[derive(Debug, thiserror::Error)]
enum IntruderError {
    /// It could not attach to the run, or lost it.
    #[error(transparent)]
    Attach(#[from] protocol::attach::AttachError),
    /// A parameter is not what it should be.
    #[error("parameter {name}: {problem}")]
    Param {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// The log could not be written.
    #[error("cannot write the log {path}: {source}")]
    Log {
        /// The log file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

protocol::attach_error_conversions!(IntruderError);

/// The intruder's parameters.
#[derive(Debug, Clone)]
struct Plan {
    attack: Attack,
    from_tick: u64,
    to_tick: u64,
    victim: u32,
    log: Option<String>,
}

impl Plan {
    fn new(agent: &AgentSpec) -> Result<Self, IntruderError> {
        let attack = match agent.params.get("attack") {
            None => Attack::None,
            Some(ParamValue::Text(t)) => Attack::from_name(t)
                .ok_or_else(|| param("attack", format!("unknown attack '{t}'")))?,
            Some(_) => return Err(param("attack", "expected a name".into())),
        };
        let from_tick = number(agent, "fromTick", 10)?;
        Ok(Self {
            attack,
            from_tick,
            to_tick: number(agent, "toTick", from_tick + 100)?,
            victim: u32::try_from(number(agent, "victim", 0)?)
                .map_err(|_| param("victim", "not a slot".into()))?,
            log: match agent.params.get("log") {
                Some(ParamValue::Text(t)) => Some(t.clone()),
                _ => None,
            },
        })
    }
}

fn param(name: &'static str, problem: String) -> IntruderError {
    IntruderError::Param { name, problem }
}

/// A whole non-negative number parameter.
fn number(agent: &AgentSpec, name: &'static str, default: u64) -> Result<u64, IntruderError> {
    match agent.params.get(name) {
        None => Ok(default),
        Some(ParamValue::Number(x)) if *x >= 0.0 && x.fract() == 0.0 && *x < 1e15 => Ok(*x as u64),
        Some(_) => Err(param(name, "expected a whole number of at least 0".into())),
    }
}

/// The JSON lines of the `log` parameter.
struct Log(Option<(String, std::fs::File)>);

impl Log {
    fn open(path: Option<&str>) -> Result<Self, IntruderError> {
        let Some(path) = path else {
            return Ok(Self(None));
        };
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|source| IntruderError::Log {
                path: path.to_string(),
                source,
            })?;
        Ok(Self(Some((path.to_string(), file))))
    }

    fn line(&mut self, value: serde_json::Value) -> Result<(), IntruderError> {
        let Some((path, file)) = &mut self.0 else {
            return Ok(());
        };
        writeln!(file, "{value}").map_err(|source| IntruderError::Log {
            path: path.clone(),
            source,
        })
    }
}

/// Joins the run `launch` describes and answers every tick until the run ends (or the
/// world kills it).
fn run(launch: &AgentLaunch) -> Result<(), IntruderError> {
    let plan = Plan::new(&launch.agent)?;
    let mut log = Log::open(plan.log.as_deref())?;
    let parent = signals::parent_pid();
    let ipc::Joined { node, ns, .. } = ipc::join_run(
        &launch.ipc_prefix,
        &ipc::agent_node_name(launch.agent.id),
        &launch.run_name,
    )?;
    if !signals::terminate_with_parent(parent).map_err(ipc::JoinError::Signals)? {
        return Ok(());
    }
    let slot = launch.slot;
    let broken = broken_command(plan.attack, slot, plan.from_tick, &launch.radio);
    // Room for the broken payload too: the slice is sized once.
    let room = launch
        .radio
        .max_uplink_bytes()
        .max(broken.as_ref().map_or(0, |(_, p)| p.len()));
    let link = AgentLink::open(&node, &ns, slot as usize, room, &launch.ipc_prefix)?;
    link.send(ready(slot), &[])?;
    if plan.attack == Attack::Foreign {
        link.send(ready(plan.victim), &[])?;
    }
    let mut last_tick = None;
    let mut hoard: Vec<Vec<u8>> = Vec::new();
    loop {
        let woken = link.wait(WAIT_SLICE)?;
        if signals::termination_signal().is_some() || (!woken && signals::parent_pid() != parent) {
            return Ok(());
        }
        let Some(sample) = link.latest_state()? else {
            continue;
        };
        let header = *sample.user_header();
        match header.phase().ok() {
            Some(RunPhase::Running) => {}
            Some(RunPhase::Paused) => continue,
            _ => return Ok(()),
        }
        let alive = sample
            .payload()
            .get(slot as usize)
            .is_some_and(|b| b.status() == AgentStatus::Alive);
        drop(sample);
        if !alive {
            return Ok(());
        }
        let tick = header.tick;
        if last_tick.is_some_and(|t| tick <= t) {
            continue;
        }
        last_tick = Some(tick);
        if plan.attack == Attack::Hog && tick >= plan.from_tick {
            // Touched, so that the pages are really there (vec! of zeros may map lazily).
            hoard.push(vec![1u8; 16 << 20]);
        }
        if plan.attack == Attack::Foreign && (plan.from_tick..plan.to_tick).contains(&tick) {
            // At most three samples a tick with its own: the world's queue of each
            // publisher holds four, and an overflow would lose one uncounted.
            link.send(motors(plan.victim, tick, [1.0; 4]), &[])?;
            link.send(motors(NO_SLOT, tick, [1.0; 4]), &[])?;
            if tick == plan.from_tick {
                let outcome = match AgentLink::open(
                    &node,
                    &ns,
                    plan.victim as usize,
                    room,
                    &launch.ipc_prefix,
                ) {
                    Ok(_) => serde_json::json!({"tick": tick, "second_publisher": "opened"}),
                    Err(e) => serde_json::json!({
                        "tick": tick,
                        "second_publisher": "refused",
                        "error": e.to_string(),
                    }),
                };
                log.line(outcome)?;
            }
        }
        match &broken {
            Some((command, payload)) if tick == plan.from_tick => {
                log.line(serde_json::json!({"tick": tick, "sent": "broken command"}))?;
                link.send(*command, payload)?;
            }
            _ => link.send(motors(slot, tick, [0.0; 4]), &[])?,
        }
    }
}

fn main() -> ExitCode {
    let launch: AgentLaunch = match model::mission::read_launch() {
        Ok(launch) => launch,
        Err(e) => {
            eprintln!("intruder: error: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&launch) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("intruder {}: error: {e}", launch.agent.id);
            ExitCode::FAILURE
        }
    }
}
