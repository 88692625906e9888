//! The agent process: reads its launch from standard input, joins the barrier, and runs
//! behaviour and controller once per tick until the world says the run is over.
//!
//! A user's own agent executable is a `main` that calls [`run`] with its behaviour; the
//! built-in `uavsim agent` calls [`run_builtin`].

use crate::behaviour::{Behaviour, BehaviourError, Context};
use crate::behaviours;
use crate::control::{ControllerParams, FlightController, Setpoint, VehicleState};
use crate::radio::Radio;
use core::time::Duration;
use protocol::lockstep::AgentLink;
use protocol::mission::{AgentLaunch, AgentRole};
use protocol::radio_link::InboxReader;
use protocol::rng::Rng;
use protocol::services::RunNamespace;
use protocol::wire::{AgentCommand, AgentStatus, CommandKind, RunPhase, state_flags};
use protocol::{TICK_S, ipc, signals};
use std::io::Read;
use std::process::ExitCode;

/// How long one wait for a tick lasts before the loop checks for termination requests and
/// its parent. A running world wakes the agent long before.
const WAIT_SLICE: Duration = Duration::from_millis(100);

/// Why an agent process stopped early.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// Standard input did not hold a launch description (the world starts agents).
    #[error(
        "cannot read the launch description on standard input ({0}); agents are started by `uavsim run`"
    )]
    Launch(String),
    /// Signal handling could not be set up.
    #[error("cannot set up signal handling: {0}")]
    Signals(std::io::Error),
    /// The iceoryx2 configuration was refused.
    #[error(transparent)]
    Config(#[from] ipc::ConfigError),
    /// The iceoryx2 node could not be created.
    #[error(transparent)]
    Node(#[from] ipc::NodeError),
    /// The run name was refused.
    #[error(transparent)]
    Namespace(#[from] protocol::services::NamespaceError),
    /// The world's services could not be opened.
    #[error(transparent)]
    Open(#[from] protocol::lockstep::OpenError),
    /// Sending or receiving failed.
    #[error(transparent)]
    Transfer(#[from] protocol::lockstep::TransferError),
    /// The behaviour refused to start.
    #[error("behaviour: {0}")]
    Behaviour(#[from] BehaviourError),
}

/// Runs the built-in behaviour named in the launch description (`uavsim agent`).
pub fn run_builtin() -> ExitCode {
    run(|agent| behaviours::create(&agent.behaviour, agent))
}

/// Runs an agent whose behaviour `make` builds from its mission entry; returns the process's
/// exit code (0 when the world ended the run).
pub fn run<B, F>(make: F) -> ExitCode
where
    B: Behaviour,
    F: FnOnce(&protocol::mission::AgentSpec) -> Result<B, BehaviourError>,
{
    let launch = match read_launch() {
        Ok(launch) => launch,
        Err(e) => {
            eprintln!("uavsim agent: error: {e}");
            return ExitCode::from(2);
        }
    };
    match run_launch(&launch, make) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("uavsim agent {}: error: {e}", launch.agent.id);
            ExitCode::FAILURE
        }
    }
}

fn read_launch() -> Result<AgentLaunch, AgentError> {
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .map_err(|e| AgentError::Launch(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| AgentError::Launch(e.to_string()))
}

fn run_launch<B, F>(launch: &AgentLaunch, make: F) -> Result<(), AgentError>
where
    B: Behaviour,
    F: FnOnce(&protocol::mission::AgentSpec) -> Result<B, BehaviourError>,
{
    let parent = signals::parent_pid();
    signals::install_termination_handlers().map_err(AgentError::Signals)?;
    // The world may die without a word: the kernel then sends SIGTERM.
    if !signals::terminate_with_parent(parent).map_err(AgentError::Signals)? {
        return Ok(());
    }
    let config = ipc::config(&launch.ipc_prefix)?;
    let node = ipc::create_node(&config, &ipc::agent_node_name(launch.agent.id))?;
    let ns = RunNamespace::new(&launch.run_name)?;
    let link = AgentLink::open(
        &node,
        &ns,
        launch.slot as usize,
        launch.radio.max_uplink_bytes(),
    )?;
    let radio_link = if launch.radio.enabled {
        Some(InboxReader::open(&node, &ns)?)
    } else {
        None
    };

    let agent = &launch.agent;
    let slot = launch.slot as usize;
    let mut behaviour = if launch.bare {
        None
    } else {
        Some(make(agent)?)
    };
    let mut controller = FlightController::new(
        ControllerParams::default(),
        agent.airframe,
        launch.gravity_m_s2,
    );
    let mut rng = Rng::for_stream(launch.seed, u64::from(agent.id));
    let mut radio = Radio::new(launch.radio, launch.role, launch.base_station_id);
    let station_state = VehicleState::at_rest(glam::DVec3::from_array(agent.initial_pos_m), 0.0);
    let mut last_state = station_state;
    let mut initialised = false;
    let mut last_tick: Option<u64> = None;
    let mut uplink_bytes: Vec<u8> = Vec::new();

    link.send(
        AgentCommand {
            slot: launch.slot,
            kind: CommandKind::Ready as u32,
            ..Default::default()
        },
        &[],
    )?;

    loop {
        // The parent is checked only when a wait ends without a tick or a signal arrives
        // (the kernel sends SIGTERM when the world dies): no system call on the fast path.
        let woken = link.wait(WAIT_SLICE)?;
        let signalled = signals::termination_signal().is_some();
        if (!woken || signalled) && signals::parent_pid() != parent {
            // The world died without ending the run: remove what it left behind (every
            // orphaned agent tries; iceoryx2 lets one of them do it).
            drop(link);
            drop(radio_link);
            ipc::cleanup_dead_nodes(&config, &ipc::world_node_name(&launch.run_name));
            return Ok(());
        }
        if signalled {
            return Ok(());
        }
        let Some(sample) = link.latest_state()? else {
            continue;
        };
        let header = *sample.user_header();
        match RunPhase::from_wire(header.phase) {
            Some(RunPhase::Running) => {}
            // The world waits for a resume; so does the agent.
            Some(RunPhase::Paused) => continue,
            Some(RunPhase::Finished) => {
                if let (Some(behaviour), true) = (behaviour.as_mut(), initialised) {
                    radio.inbox_buffer().clear();
                    radio.begin_tick();
                    let mut ctx = Context {
                        tick: header.tick,
                        sim_time_s: header.sim_time_s,
                        state: &last_state,
                        rng: &mut rng,
                        agent,
                        role: launch.role,
                        radio: &mut radio,
                        areas: &launch.areas,
                        camera: launch.camera,
                    };
                    behaviour.finish(&mut ctx);
                }
                return Ok(());
            }
            _ => return Ok(()),
        }
        if last_tick.is_some_and(|t| header.tick <= t) {
            continue;
        }
        let mut manual = (0, [0.0; 4]);
        let state = match launch.role {
            AgentRole::Uav => {
                let Some(body) = sample.payload().get(slot).copied() else {
                    return Ok(());
                };
                if body.status() != AgentStatus::Alive {
                    return Ok(());
                }
                manual = (body.manual_mode, body.manual_axes);
                VehicleState::from_body(&body)
            }
            AgentRole::BaseStation => {
                if AgentStatus::from_wire(header.base_station as u8) != Some(AgentStatus::Alive) {
                    return Ok(());
                }
                station_state
            }
        };
        drop(sample);
        let mut command = AgentCommand {
            tick: header.tick,
            slot: launch.slot,
            kind: match launch.role {
                AgentRole::Uav => CommandKind::Motors as u32,
                AgentRole::BaseStation => CommandKind::Done as u32,
            },
            ..Default::default()
        };
        if let Some(behaviour) = behaviour.as_mut() {
            match &radio_link {
                Some(r) if header.flags & state_flags::INBOX != 0 => {
                    if r.take(header.tick, launch.slot, radio.inbox_buffer())?
                        .is_err()
                    {
                        radio.count_malformed();
                    }
                }
                // No inbox this tick (or no radio): nothing to receive.
                _ => radio.inbox_buffer().clear(),
            }
            radio.begin_tick();
            let dt_s = last_tick.map_or(TICK_S, |t| (header.tick - t) as f64 * TICK_S);
            let mut ctx = Context {
                tick: header.tick,
                sim_time_s: header.sim_time_s,
                state: &state,
                rng: &mut rng,
                agent,
                role: launch.role,
                radio: &mut radio,
                areas: &launch.areas,
                camera: launch.camera,
            };
            if !initialised {
                behaviour.init(&mut ctx)?;
                initialised = true;
            }
            // Flown by hand, the behaviour still steps (its radio and plans go on) but the
            // person's input flies the UAV.
            let from_behaviour = behaviour.step(&mut ctx);
            let setpoint =
                Setpoint::from_manual(manual.0, manual.1, state.yaw_rad).unwrap_or(from_behaviour);
            if launch.role == AgentRole::Uav {
                let out = controller.update(&state, &setpoint, dt_s);
                command.motors = out.motors.map(|m| m as f32);
                command.mode = out.mode as u32;
                command.setpoint = setpoint.values().map(|v| v as f32);
            }
            // Frames leave with the command; the world hands them to the radio.
            if radio_link.is_some()
                && let Some((uplink, payload)) = radio.end_tick(header.tick, launch.slot)
            {
                command.uplink = 1;
                command.frame_count = uplink.frame_count;
                command.refused_oversize = uplink.refused_oversize;
                command.refused_rate = uplink.refused_rate;
                command.malformed = uplink.malformed;
                uplink_bytes = payload;
            }
        }
        link.send(command, &uplink_bytes)?;
        uplink_bytes.clear();
        last_state = state;
        last_tick = Some(header.tick);
    }
}
