//! The bench's reference floors, with the process count of the swarm they stand beside: the
//! bare futex barrier of a run with no data (`futex`), and the same barrier with the state
//! and the commands of every tick over iceoryx2 (`data`: the lockstep's own links, without
//! anything the world or the agents do besides). uavsim's bare lockstep (`uavsim run
//! --bare`) is that plus the run's own logic; the simulator is that plus physics and control.
//!
//! This process is the world; its agents are `uavsim floor-agent` children.

use anyhow::{Context as _, bail};
use model::wire::{AgentCommand, BodyState, CommandKind, RunPhase, StateHeader};
use protocol::barrier::{AgentBarrier, WorldBarrier};
use protocol::ipc;
use protocol::lockstep::{AgentLink, WorldLink};
use protocol::services::ServiceSizes;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// What a floor exchanges each tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FloorKind {
    /// The barrier alone.
    Futex,
    /// The barrier, the state and the commands.
    Data,
}

/// How long a floor agent waits at most before it looks for a termination request.
const SLICE: Duration = Duration::from_millis(100);

/// The agent of a floor: waits for each tick, (with data) reads the state and sends a
/// command, answers; exits on SIGTERM.
pub fn agent(kind: FloorKind, prefix: &str, run: &str, slot: u32) -> anyhow::Result<()> {
    let joined = ipc::join_run(prefix, &ipc::agent_node_name(slot), run)?;
    let link = match kind {
        FloorKind::Data => Some(AgentLink::open(
            &joined.node,
            &joined.ns,
            slot as usize,
            0,
            prefix,
        )?),
        FloorKind::Futex => None,
    };
    let barrier = match kind {
        FloorKind::Futex => Some(AgentBarrier::open(prefix, run)?),
        FloorKind::Data => None,
    };
    let answer = |tick: u64| AgentCommand {
        tick,
        slot,
        kind: CommandKind::Done.into(),
        ..Default::default()
    };
    if let Some(link) = &link {
        link.send(
            AgentCommand {
                slot,
                kind: CommandKind::Ready.into(),
                ..Default::default()
            },
            &[],
        )?;
    }
    if let Some(b) = &barrier {
        b.arrive();
    }
    let mut last = None;
    loop {
        if protocol::signals::termination_signal().is_some() {
            return Ok(());
        }
        match (&link, &barrier) {
            (Some(link), _) => {
                if !link.wait(SLICE)? {
                    continue;
                }
                let Some(sample) = link.latest_state()? else {
                    continue;
                };
                let tick = sample.user_header().tick;
                if last == Some(tick) {
                    continue;
                }
                drop(sample);
                last = Some(tick);
                link.send(answer(tick), &[])?;
            }
            (None, Some(b)) => {
                if b.wait(SLICE) {
                    b.arrive();
                }
            }
            (None, None) => bail!("a floor agent needs a barrier"),
        }
    }
}

/// Starts `n` floor agents of `kind` for run `run`.
fn spawn(
    exe: &Path,
    kind: FloorKind,
    prefix: &str,
    run: &str,
    n: usize,
) -> anyhow::Result<Vec<Child>> {
    let kind_arg = match kind {
        FloorKind::Futex => "futex",
        FloorKind::Data => "data",
    };
    (0..n)
        .map(|slot| {
            Command::new(exe)
                .args([
                    "floor-agent",
                    "--kind",
                    kind_arg,
                    "--prefix",
                    prefix,
                    "--run",
                    run,
                ])
                .args(["--slot", &slot.to_string()])
                .stdin(Stdio::null())
                .spawn()
                .with_context(|| format!("cannot start {}", exe.display()))
        })
        .collect()
}

fn stop(children: &mut [Child]) {
    for c in children.iter() {
        // SAFETY: kill(2) with the pid of a child of ours not yet reaped.
        unsafe { libc::kill(c.id() as libc::pid_t, libc::SIGTERM) };
    }
    for c in children.iter_mut() {
        let _ = c.wait();
    }
}

/// Waits until the barrier's awaited answers are in, or fails after `limit`.
fn await_answers(
    wait: impl Fn(Duration) -> anyhow::Result<bool>,
    limit: Duration,
) -> anyhow::Result<()> {
    let deadline = Instant::now() + limit;
    while !wait(Duration::from_millis(10))? {
        if Instant::now() > deadline {
            bail!("floor agents did not answer within {} s", limit.as_secs());
        }
    }
    Ok(())
}

/// Runs a floor of `n` agents for `ticks` ticks; the cost of a tick, µs.
pub fn measure(exe: &Path, kind: FloorKind, n: usize, ticks: u64) -> anyhow::Result<f64> {
    let prefix = ipc::prefix_from_env();
    let run = format!("floor-{}-{n}", std::process::id());
    let joined = ipc::join_run(&prefix, &ipc::world_node_name(&run), &run)?;
    let elapsed = match kind {
        FloorKind::Futex => {
            let barrier = WorldBarrier::create(&prefix, &run, n as u32)?;
            let mut children = spawn(exe, kind, &prefix, &run, n)?;
            let result = (|| {
                await_answers(|t| Ok(barrier.wait(t)), Duration::from_secs(120))?;
                let started = Instant::now();
                for _ in 0..ticks {
                    barrier.open_tick(n as u32);
                    await_answers(|t| Ok(barrier.wait(t)), Duration::from_secs(10))?;
                }
                Ok::<_, anyhow::Error>(started.elapsed())
            })();
            stop(&mut children);
            result?
        }
        FloorKind::Data => {
            let sizes = ServiceSizes {
                agents: n,
                bodies: n,
            };
            let link = WorldLink::create(&joined.node, &joined.ns, sizes, &prefix)?;
            let mut children = spawn(exe, kind, &prefix, &run, n)?;
            let bodies = vec![BodyState::default(); n];
            let result = (|| {
                let answered = |link: &WorldLink, tick: Option<u64>| -> anyhow::Result<usize> {
                    let mut count = 0;
                    link.drain(|_, c, _| {
                        if tick.is_none_or(|t| c.tick == t && c.kind() == Ok(CommandKind::Done)) {
                            count += 1;
                        }
                    })?;
                    Ok(count)
                };
                let mut ready = 0;
                let deadline = Instant::now() + Duration::from_secs(120);
                while ready < n {
                    link.wait(Duration::from_millis(10))?;
                    ready += answered(&link, None)?;
                    if Instant::now() > deadline {
                        bail!("floor agents did not connect");
                    }
                }
                let started = Instant::now();
                for tick in 0..ticks {
                    let header = StateHeader {
                        tick,
                        sim_time_s: model::sim_time_s(tick),
                        phase: RunPhase::Running.into(),
                        body_count: n as u32,
                        ..Default::default()
                    };
                    link.publish(header, &bodies)?;
                    link.wake_agents(n as u32)?;
                    let mut got = 0;
                    let deadline = Instant::now() + Duration::from_secs(10);
                    while got < n {
                        link.wait(Duration::from_millis(10))?;
                        got += answered(&link, Some(tick))?;
                        if Instant::now() > deadline {
                            bail!("floor agents did not answer tick {tick}");
                        }
                    }
                }
                Ok::<_, anyhow::Error>(started.elapsed())
            })();
            stop(&mut children);
            drop(link);
            result?
        }
    };
    ipc::cleanup_dead_nodes(&joined.config, ipc::NODE_NAME_PREFIX);
    Ok(elapsed.as_secs_f64() * 1e6 / ticks.max(1) as f64)
}
