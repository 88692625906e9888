//! The agent process: reads its launch from standard input, joins the barrier, and runs its
//! behaviour once per tick until the world says the run is over.
//!
//! Each tick goes the way of an ARGoS control step: wait for the tick, read the state and the
//! inbox, step the behaviour, turn its setpoint into motor commands (on a UAV), send the
//! command with the frames sent and the picture the camera took.
//!
//! A user's UAV executable is a `main` that calls [`run`] with its behaviour; a base
//! station's calls [`run_station`], and one the mission may name for either calls
//! [`run_either`]. The built-in `uavsim agent` calls [`run_builtin`].

use crate::behaviour::{Behaviour, BehaviourError, Context, Station, StationContext};
use crate::behaviours;
use crate::camera::Camera;
use crate::control::{ControllerParams, FlightController, Setpoint, Truth, VehicleState};
use crate::estimator::{Estimator, EstimatorParams};
use crate::radio::Radio;
use crate::sensors::{SensorReadings, SensorSuite};
use core::time::Duration;
use glam::DVec3;
use model::TICK_S;
use model::mission::{AgentLaunch, AgentRole, AgentSpec};
use model::rng::Rng;
use model::wire::{AgentCommand, AgentStatus, CommandKind, RunPhase, StateHeader};
use protocol::lockstep::{AgentLink, StateSample};
use protocol::radio_link::InboxReader;
use protocol::{ipc, signals};
use std::process::ExitCode;

/// How long one wait for a tick lasts before the loop checks for termination requests and
/// its parent. A running world wakes the agent long before.
const WAIT_SLICE: Duration = Duration::from_millis(100);
/// After a termination signal, how long the agent looks for its parent's death before it
/// takes the signal for a request to stop (see [`signals::parent_gone`]).
const PARENT_SETTLE: Duration = Duration::from_millis(100);

/// Why an agent process stopped early.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// Its launch, joining the run, the world's services or a transfer failed.
    #[error(transparent)]
    Attach(#[from] protocol::attach::AttachError),
    /// The behaviour refused to start.
    #[error("behaviour: {0}")]
    Behaviour(#[from] BehaviourError),
}

protocol::attach_error_conversions!(AgentError);

/// Where the UAV of `launch` stands at the start, as it knows from the mission: its
/// estimator starts there (the frame's bottom on flat ground; a terrain's height the
/// first fix corrects).
fn start_state(launch: &AgentLaunch) -> VehicleState {
    let [x, y, z] = launch.agent.initial_pos_m;
    let hz = launch.agent.airframe.frame_half_extents_m[2];
    VehicleState::at_rest(
        DVec3::new(x, y, z + hz),
        model::frames::yaw_from_heading_deg(launch.agent.initial_heading_deg),
    )
}

/// Runs the built-in behaviour named in the launch description (`uavsim agent`).
pub fn run_builtin() -> ExitCode {
    run_either(
        |agent| behaviours::create(&agent.behaviour, agent),
        |agent| behaviours::create_station(&agent.behaviour, agent),
    )
}

/// Runs a UAV whose behaviour `make` builds from its mission entry; returns the process's
/// exit code (0 when the world ended the run). Named as the base station's behaviour, it
/// refuses to start.
pub fn run<B, F>(make: F) -> ExitCode
where
    B: Behaviour,
    F: FnOnce(&AgentSpec) -> Result<B, BehaviourError>,
{
    run_either(make, |_| -> Result<Box<dyn Station>, _> {
        Err(wrong_role(
            "a UAV behaviour (agent_proc::run)",
            "the base station",
        ))
    })
}

/// Runs the base station, whose behaviour `make` builds from its mission entry; returns the
/// process's exit code (0 when the world ended the run). Named as a UAV's behaviour, it
/// refuses to start.
pub fn run_station<S, F>(make: F) -> ExitCode
where
    S: Station,
    F: FnOnce(&AgentSpec) -> Result<S, BehaviourError>,
{
    run_either(
        |_| -> Result<Box<dyn Behaviour>, _> {
            Err(wrong_role(
                "a base station behaviour (agent_proc::run_station)",
                "a UAV",
            ))
        },
        make,
    )
}

/// Runs an agent the mission may name for UAVs and for the base station: `make_uav` or
/// `make_station` builds its behaviour from its mission entry, as the launch's role says.
/// Returns the process's exit code (0 when the world ended the run).
pub fn run_either<B, S, FU, FS>(make_uav: FU, make_station: FS) -> ExitCode
where
    B: Behaviour,
    S: Station,
    FU: FnOnce(&AgentSpec) -> Result<B, BehaviourError>,
    FS: FnOnce(&AgentSpec) -> Result<S, BehaviourError>,
{
    ExitCode::from(run_agent(make_uav, make_station))
}

/// [`run_either`] for a host that exits on its own (the Python package): the exit code as a
/// number, 0 when the world ended the run, 1 when the agent failed, 2 without a launch
/// description on standard input.
pub fn run_agent<B, S, FU, FS>(make_uav: FU, make_station: FS) -> u8
where
    B: Behaviour,
    S: Station,
    FU: FnOnce(&AgentSpec) -> Result<B, BehaviourError>,
    FS: FnOnce(&AgentSpec) -> Result<S, BehaviourError>,
{
    // The world hands its levels down as RUST_LOG; a user's executable starts here too.
    protocol::logging::init("uavsim agent", 0);
    let launch: AgentLaunch = match model::mission::read_launch() {
        Ok(launch) => launch,
        Err(e) => {
            log::error!("{e}");
            return 2;
        }
    };
    protocol::logging::set_program(&format!("uavsim agent {}", launch.agent.id));
    match run_launch(&launch, make_uav, make_station) {
        Ok(()) => 0,
        Err(e) => {
            log::error!("{e}");
            match e {
                AgentError::Behaviour(BehaviourError::OutOfMemory(_)) => {
                    protocol::attach::EXIT_OUT_OF_MEMORY
                }
                _ => 1,
            }
        }
    }
}

/// The refusal of an executable built for one role and named for the other.
fn wrong_role(built_as: &str, named_for: &str) -> BehaviourError {
    BehaviourError::Failed(format!(
        "this executable is {built_as}, but the mission names it for {named_for}"
    ))
}

/// Joins the run `launch` describes and runs the agent's loop to its end.
fn run_launch<B, S>(
    launch: &AgentLaunch,
    make_uav: impl FnOnce(&AgentSpec) -> Result<B, BehaviourError>,
    make_station: impl FnOnce(&AgentSpec) -> Result<S, BehaviourError>,
) -> Result<(), AgentError>
where
    B: Behaviour,
    S: Station,
{
    let parent = signals::parent_pid();
    let ipc::Joined { config, node, ns } = ipc::join_run(
        &launch.ipc_prefix,
        &ipc::agent_node_name(launch.agent.id),
        &launch.run_name,
    )?;
    // The world may die without a word: the kernel then sends SIGTERM.
    if !signals::terminate_with_parent(parent).map_err(ipc::JoinError::Signals)? {
        return Ok(());
    }
    let link = AgentLink::open(
        &node,
        &ns,
        launch.slot as usize,
        launch.radio.max_uplink_bytes(),
        &launch.ipc_prefix,
    )?;
    let inbox = if launch.radio.enabled {
        Some(InboxReader::open(&node, &ns)?)
    } else {
        None
    };
    let mind = Mind::make(launch, make_uav, make_station)?;
    // `run` consumes the loop: its ports on the world's services are closed before the
    // cleanup removes those.
    if let End::CleanUpAfterWorld = AgentLoop::new(launch, parent, link, inbox, mind).run()? {
        // Every orphaned agent tries; iceoryx2 lets one of them do it.
        ipc::cleanup_after_world(&config, &launch.ipc_prefix, &launch.run_name);
    }
    Ok(())
}

/// The behaviour an agent runs: a UAV's or the base station's.
enum Mind<B, S> {
    /// A UAV's: its setpoints fly the UAV.
    Uav(B),
    /// The base station's.
    Station(S),
}

impl<B, S> Mind<B, S> {
    /// The behaviour for `launch`'s role; none in a bare run.
    fn make(
        launch: &AgentLaunch,
        make_uav: impl FnOnce(&AgentSpec) -> Result<B, BehaviourError>,
        make_station: impl FnOnce(&AgentSpec) -> Result<S, BehaviourError>,
    ) -> Result<Option<Self>, BehaviourError> {
        if launch.bare {
            return Ok(None);
        }
        Ok(Some(match launch.role {
            AgentRole::Uav => Self::Uav(make_uav(&launch.agent)?),
            AgentRole::BaseStation => Self::Station(make_station(&launch.agent)?),
        }))
    }
}

/// What the loop does after reading the state.
// A tick with sensor readings is larger than the other variants; it is made once a tick and
// moved once, where a box would allocate every tick.
#[allow(clippy::large_enum_variant)]
enum Next {
    /// Compute this tick.
    Tick(Tick),
    /// Nothing new (no state yet, a state already answered, a paused run): wait again.
    Skip,
    /// The run reached its end: let the behaviour finish, then exit.
    Finish(StateHeader),
    /// Exit now: this agent is dead, or the world's phase is unknown.
    Exit,
}

/// How the loop ended.
enum End {
    /// Nothing is left to do: the run is over for this agent, or it was asked to stop.
    Done,
    /// The world died without ending the run: what it left behind must be removed.
    CleanUpAfterWorld,
}

/// The viewer's manual input: a `ManualMode` value (0: the behaviour flies) and the axes.
type ManualInput = (u8, [f32; 4]);

/// What the agent read of one running tick.
struct Tick {
    /// The tick number.
    number: u64,
    /// Its simulated time, s.
    sim_time_s: f64,
    /// The agent's state as its controller and behaviour see it: the estimate, or the exact
    /// state of its UAV (ideal sensors), or the base station's (at rest where it stands).
    state: VehicleState,
    /// The true altitude, m: the camera's rule is the world's, on the true pose.
    true_altitude_m: f64,
    /// This tick's sensor readings, unless the sensors are ideal.
    sensors: Option<SensorReadings>,
    /// The viewer's input, when a person flies this UAV.
    manual: ManualInput,
    /// The behaviour steps at this tick (`behaviourRate`); between, the controller flies the
    /// last setpoint.
    due: bool,
}

/// What a behaviour's context is made of, besides the tick and the state.
struct Env<'a> {
    launch: &'a AgentLaunch,
    radio: Radio,
    camera: Camera,
    rng: Rng,
}

impl Env<'_> {
    /// A UAV behaviour's context for tick `tick` in `state`.
    fn uav_context<'c>(
        &'c mut self,
        tick: u64,
        sim_time_s: f64,
        state: &'c VehicleState,
        sensors: Option<&'c SensorReadings>,
    ) -> Context<'c> {
        Context {
            tick,
            sim_time_s,
            state,
            sensors,
            rng: &mut self.rng,
            agent: &self.launch.agent,
            radio: &mut self.radio,
            areas: &self.launch.areas,
            camera: &mut self.camera,
        }
    }

    /// The base station behaviour's context for tick `tick`.
    fn station_context(&mut self, tick: u64, sim_time_s: f64) -> StationContext<'_> {
        StationContext {
            tick,
            sim_time_s,
            position_m: self.position_m(),
            rng: &mut self.rng,
            agent: &self.launch.agent,
            radio: &mut self.radio,
            areas: &self.launch.areas,
            camera: self.launch.camera,
        }
    }

    /// The agent's start position; the base station's for good, m.
    fn position_m(&self) -> DVec3 {
        DVec3::from_array(self.launch.agent.initial_pos_m)
    }
}

/// One agent's loop, and what it keeps from tick to tick.
struct AgentLoop<'a, B, S> {
    /// The world's process id: another parent means the world died.
    parent: u32,
    link: AgentLink,
    /// This tick's frames, when the mission has a radio.
    inbox: Option<InboxReader>,
    /// The behaviour; none in a bare run (no physics, no control: the benchmark's floor).
    mind: Option<Mind<B, S>>,
    controller: FlightController,
    env: Env<'a>,
    /// `init` has run.
    initialised: bool,
    /// The state of the last tick computed, which `finish` sees.
    last_state: VehicleState,
    last_tick: Option<u64>,
    /// Ticks between two steps of the behaviour (`behaviourRate`), and the first tick.
    period_ticks: u64,
    first_tick: Option<u64>,
    /// The behaviour's last setpoint, flown at the ticks it does not step.
    setpoint: Option<Setpoint>,
    /// Frames delivered at ticks the behaviour did not step: its next step reads them.
    carried: Vec<model::radio::InFrame>,
    /// A UAV's sensors and estimator, unless its sensors are ideal.
    senses: Option<Senses>,
}

/// What a UAV with real sensors reads and believes.
struct Senses {
    suite: SensorSuite,
    estimator: Estimator,
}

impl Senses {
    /// The sensors of `launch`'s UAV, its noise from the agent's sensor stream; `None` for
    /// ideal sensors, a base station, or a bare run.
    fn of(launch: &AgentLaunch, start: &VehicleState) -> Option<Self> {
        let spec = launch.agent.sensors.as_ref()?;
        if launch.role != AgentRole::Uav || launch.bare {
            return None;
        }
        let rng = Rng::for_stream(launch.seed, model::rng::stream::sensors(launch.agent.id));
        let params = EstimatorParams::default();
        let mut suite = SensorSuite::new(spec, launch.gravity_m_s2, rng);
        let mut estimator = Estimator::new(spec, params, launch.gravity_m_s2, start);
        // Power-on at rest, before tick 0.
        let samples = model::ticks_in(params.rest_calibration_s);
        if samples > 0 {
            estimator.calibrate_gyro(suite.gyro_mean_at_rest(start.world_from_body, samples));
        }
        Some(Self { suite, estimator })
    }

    /// The readings of `tick` from `truth`, and the estimate after `dt_s`.
    fn sense(&mut self, tick: u64, truth: &Truth, dt_s: f64) -> (VehicleState, SensorReadings) {
        let readings = self.suite.update(tick, truth);
        (self.estimator.update(&readings, dt_s, truth), readings)
    }
}

impl<'a, B: Behaviour, S: Station> AgentLoop<'a, B, S> {
    /// The loop of the agent `launch` describes, before its first tick.
    fn new(
        launch: &'a AgentLaunch,
        parent: u32,
        link: AgentLink,
        inbox: Option<InboxReader>,
        mind: Option<Mind<B, S>>,
    ) -> Self {
        let agent = &launch.agent;
        let env = Env {
            launch,
            radio: Radio::new(launch.radio, launch.role, launch.base_station_id),
            camera: Camera::new(launch.camera, agent.id),
            rng: Rng::for_stream(launch.seed, u64::from(agent.id)),
        };
        Self {
            parent,
            link,
            inbox,
            mind,
            controller: FlightController::new(
                ControllerParams::default(),
                agent.airframe,
                launch.gravity_m_s2,
            ),
            last_state: VehicleState::at_rest(env.position_m(), 0.0),
            senses: Senses::of(launch, &start_state(launch)),
            env,
            initialised: false,
            last_tick: None,
            period_ticks: u64::from(agent.behaviour_period_ticks.max(1)),
            first_tick: None,
            setpoint: None,
            carried: Vec::new(),
        }
    }

    /// Joins the barrier, then computes every tick the world hands over until the end.
    fn run(mut self) -> Result<End, AgentError> {
        self.send_ready()?;
        loop {
            if let Some(exit) = self.wait()? {
                return Ok(exit);
            }
            match self.read()? {
                Next::Tick(tick) => {
                    let setpoint = self.behave(&tick)?;
                    let command = self.control(&tick, setpoint);
                    self.send(&tick, command)?;
                }
                Next::Skip => {}
                Next::Finish(header) => {
                    self.finish(&header);
                    return Ok(End::Done);
                }
                Next::Exit => return Ok(End::Done),
            }
        }
    }

    /// Tells the world the agent is there: the barrier counts it.
    fn send_ready(&self) -> Result<(), AgentError> {
        let ready = AgentCommand {
            slot: self.env.launch.slot,
            kind: CommandKind::Ready.into(),
            ..Default::default()
        };
        self.link.send(ready, &[])?;
        Ok(())
    }

    /// Waits for a tick, a slice at most; `Some` when the agent must stop instead.
    fn wait(&self) -> Result<Option<End>, AgentError> {
        // The parent is checked only when a wait ends without a tick or a signal arrives
        // (the kernel sends SIGTERM when the world dies): no system call on the fast path.
        let woken = self.link.wait(WAIT_SLICE)?;
        let signalled = signals::termination_signal().is_some();
        let settle = if signalled {
            PARENT_SETTLE
        } else {
            Duration::ZERO
        };
        if (!woken || signalled) && signals::parent_gone(self.parent, settle) {
            return Ok(Some(End::CleanUpAfterWorld));
        }
        Ok(signalled.then_some(End::Done))
    }

    /// Reads the newest state and, for a tick to compute, this agent's inbox.
    fn read(&mut self) -> Result<Next, AgentError> {
        let Some(sample) = self.link.latest_state()? else {
            return Ok(Next::Skip);
        };
        let header = *sample.user_header();
        match header.phase().ok() {
            Some(RunPhase::Running) => {}
            // The world waits for a resume; so does the agent.
            Some(RunPhase::Paused) => return Ok(Next::Skip),
            Some(RunPhase::Finished) => return Ok(Next::Finish(header)),
            _ => return Ok(Next::Exit),
        }
        if self.last_tick.is_some_and(|t| header.tick <= t) {
            return Ok(Next::Skip);
        }
        let Some((truth, manual)) = self.sense(&sample) else {
            return Ok(Next::Exit);
        };
        drop(sample);
        let first = *self.first_tick.get_or_insert(header.tick);
        let due = (header.tick - first).is_multiple_of(self.period_ticks);
        let dt_s = self
            .last_tick
            .map_or(TICK_S, |t| (header.tick - t) as f64 * TICK_S);
        let (state, sensors) = match self.senses.as_mut() {
            Some(senses) => {
                let (estimate, readings) = senses.sense(header.tick, &truth, dt_s);
                (estimate, Some(readings))
            }
            None => (truth.state(), None),
        };
        if self.mind.is_some() {
            self.receive(&header, due)?;
        }
        Ok(Next::Tick(Tick {
            number: header.tick,
            sim_time_s: header.sim_time_s,
            state,
            true_altitude_m: truth.position_m.z,
            sensors,
            manual,
            due,
        }))
    }

    /// This agent's true state in a running tick's `sample`; `None` once it is no longer
    /// alive.
    fn sense(&self, sample: &StateSample) -> Option<(Truth, ManualInput)> {
        let launch = self.env.launch;
        match launch.role {
            AgentRole::Uav => {
                let body = sample.payload().get(launch.slot as usize).copied()?;
                (body.status() == AgentStatus::Alive).then(|| {
                    let manual = (body.manual_mode, body.manual_axes);
                    (Truth::from_body(&body), manual)
                })
            }
            AgentRole::BaseStation => {
                let status = sample.user_header().base_station_status();
                let at_rest = Truth::from(&VehicleState::at_rest(self.env.position_m(), 0.0));
                (status == Some(AgentStatus::Alive)).then_some((at_rest, (0, [0.0; 4])))
            }
        }
    }

    /// Puts the frames delivered at `header`'s tick in the radio and starts its tick; at a
    /// tick the behaviour does not step (not `due`), they wait for its next step, after
    /// those that already wait.
    fn receive(&mut self, header: &StateHeader, due: bool) -> Result<(), AgentError> {
        let radio = &mut self.env.radio;
        match &self.inbox {
            Some(reader) if header.has_inbox() => {
                let frames = radio.inbox_buffer();
                if reader
                    .take(header.tick, self.env.launch.slot, frames)?
                    .is_err()
                {
                    radio.count_malformed();
                }
            }
            // No inbox this tick (or no radio): nothing to receive.
            _ => radio.inbox_buffer().clear(),
        }
        if !due {
            self.carried.append(radio.inbox_buffer());
        } else if !self.carried.is_empty() {
            let frames = radio.inbox_buffer();
            self.carried.append(frames);
            std::mem::swap(frames, &mut self.carried);
        }
        radio.begin_tick();
        Ok(())
    }

    /// Steps the behaviour (after `init`, the first time) at a tick it is due: the setpoint
    /// a UAV's asks for, then held until its next step; none from the base station's, nor in
    /// a bare run. A behaviour's error is reported to the world before the agent exits.
    fn behave(&mut self, tick: &Tick) -> Result<Option<Setpoint>, AgentError> {
        if self.mind.is_some() && !tick.due {
            return Ok(self.setpoint);
        }
        match self.step_behaviour(tick) {
            Ok(setpoint) => {
                self.initialised = true;
                self.setpoint = setpoint;
                Ok(setpoint)
            }
            Err(e) => {
                // Out of memory, the exit code says so: a report would make it `software`.
                if !matches!(e, BehaviourError::OutOfMemory(_)) {
                    self.report_failure(tick.number, &e)?;
                }
                Err(e.into())
            }
        }
    }

    fn step_behaviour(&mut self, tick: &Tick) -> Result<Option<Setpoint>, BehaviourError> {
        let first = !self.initialised;
        Ok(match &mut self.mind {
            None => None,
            Some(Mind::Uav(behaviour)) => {
                self.env
                    .camera
                    .begin_tick(tick.number, tick.true_altitude_m);
                let mut ctx = self.env.uav_context(
                    tick.number,
                    tick.sim_time_s,
                    &tick.state,
                    tick.sensors.as_ref(),
                );
                if first {
                    behaviour.init(&mut ctx)?;
                }
                Some(behaviour.try_step(&mut ctx)?)
            }
            Some(Mind::Station(station)) => {
                let mut ctx = self.env.station_context(tick.number, tick.sim_time_s);
                if first {
                    station.init(&mut ctx)?;
                }
                station.try_step(&mut ctx)?;
                None
            }
        })
    }

    /// Tells the world the behaviour failed at `tick` (the world marks the agent `crashed`,
    /// cause `software`, with `error` as the detail), instead of a command for the tick.
    fn report_failure(&self, tick: u64, error: &BehaviourError) -> Result<(), AgentError> {
        let text = error.to_string();
        let mut end = text.len().min(model::wire::MAX_FAILURE_BYTES);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        let failed = AgentCommand {
            tick,
            slot: self.env.launch.slot,
            kind: CommandKind::Failed.into(),
            ..Default::default()
        };
        self.link.send(failed, &text.as_bytes()[..end])?;
        Ok(())
    }

    /// The command that answers `tick`: on a UAV with a setpoint, the flight controller's
    /// motor commands for it.
    fn control(&mut self, tick: &Tick, setpoint: Option<Setpoint>) -> AgentCommand {
        let launch = self.env.launch;
        let kind = match launch.role {
            AgentRole::Uav => CommandKind::Motors,
            AgentRole::BaseStation => CommandKind::Done,
        };
        let mut command = AgentCommand {
            tick: tick.number,
            slot: launch.slot,
            kind: kind.into(),
            // The world takes the picture from the true pose of this tick.
            picture: self.env.camera.end_tick(),
            ..Default::default()
        };
        if launch.role == AgentRole::Uav {
            // What the UAV believes, for the world's results (estimation error, trajectories).
            command.estimated = 1;
            command.estimated_position_m = tick.state.position_m.to_array();
        }
        let Some(from_behaviour) = setpoint else {
            return command;
        };
        // Flown by hand, the behaviour still steps (its radio and plans go on) but the
        // person's input flies the UAV.
        let (mode, axes) = tick.manual;
        let setpoint =
            Setpoint::from_manual(mode, axes, tick.state.yaw_rad).unwrap_or(from_behaviour);
        let dt_s = self
            .last_tick
            .map_or(TICK_S, |t| (tick.number - t) as f64 * TICK_S);
        let out = self.controller.update(&tick.state, &setpoint, dt_s);
        command.motors = out.motors.map(|m| m as f32);
        command.mode = out.mode.into();
        command.setpoint = setpoint.values().map(|v| v as f32);
        command
    }

    /// Sends `command` with the frames the behaviour sent this tick, and keeps the tick.
    fn send(&mut self, tick: &Tick, mut command: AgentCommand) -> Result<(), AgentError> {
        let mut uplink_bytes = Vec::new();
        // Frames leave with the command; the world hands them to the radio.
        if self.inbox.is_some()
            && self.mind.is_some()
            && let Some((uplink, payload)) =
                self.env.radio.end_tick(tick.number, self.env.launch.slot)
        {
            command.uplink = 1;
            command.frame_count = uplink.frame_count;
            command.refused_oversize = uplink.refused_oversize;
            command.refused_rate = uplink.refused_rate;
            command.malformed = uplink.malformed;
            uplink_bytes = payload;
        }
        self.link.send(command, &uplink_bytes)?;
        self.last_state = tick.state;
        self.last_tick = Some(tick.number);
        Ok(())
    }

    /// The run's end: the behaviour, if it ever started, logs what it gathered.
    fn finish(&mut self, header: &StateHeader) {
        if !self.initialised {
            return;
        }
        // Nothing is delivered at the end, and nothing sent or taken then leaves.
        self.env.radio.inbox_buffer().clear();
        self.env.radio.begin_tick();
        self.env.camera.close();
        match &mut self.mind {
            Some(Mind::Uav(behaviour)) => {
                let mut ctx =
                    self.env
                        .uav_context(header.tick, header.sim_time_s, &self.last_state, None);
                behaviour.finish(&mut ctx);
            }
            Some(Mind::Station(station)) => {
                station.finish(&mut self.env.station_context(header.tick, header.sim_time_s));
            }
            None => {}
        }
    }
}
