//! What the window knows of the run, refreshed every frame: the latest state, the status
//! and coverage from the control channel (polled a few times a second), trails, the
//! selection, the measured real-time factor, and manual flight. A finished run replayed
//! ([`Replay`]) gives the same, read-only, from its results at the replay clock's time.

use crate::joystick::{Gamepads, Sticks};
use crate::replay::Replay;
use crate::scene::Scene;
use crate::session::{Session, Snapshot};
use model::wire::RunPhase;
use protocol::control::{AgentStatusEntry, CoverageCells, ManualMode, RunStatus};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// How often the status is asked for.
const STATUS_EVERY: Duration = Duration::from_millis(200);
/// How often the coverage is asked for.
const COVERAGE_EVERY: Duration = Duration::from_millis(1000);
/// How often a manual input is sent while flying by hand (the world holds one for 1 s).
const MANUAL_EVERY: Duration = Duration::from_millis(100);
/// Simulated time between two points of a trail, s.
const TRAIL_STEP_S: f64 = 0.25;
/// Points kept per trail.
const TRAIL_POINTS: usize = 240;

/// Flying the selected UAV by hand.
pub struct Manual {
    /// The UAV flown, when one is.
    pub flying: Option<u32>,
    /// Manual (straight to the mixer) or attitude.
    pub mode: ManualMode,
    /// The on-screen left stick (yaw, throttle).
    pub left: (f32, f32),
    /// The on-screen right stick (roll, pitch).
    pub right: (f32, f32),
    /// Gamepads through gilrs.
    pub gamepads: Gamepads,
    /// The gamepad in use, when one is connected.
    pub pad: Option<String>,
    last_sent: Option<Instant>,
}

impl Manual {
    /// The sticks now: a connected gamepad's when it is moved, else the on-screen ones.
    pub fn sticks(&mut self) -> Sticks {
        let screen = Sticks {
            yaw: self.left.0,
            throttle: self.left.1,
            roll: self.right.0,
            pitch: self.right.1,
        };
        match self.gamepads.poll() {
            Some((name, pad)) => {
                self.pad = Some(name);
                if pad.centred() { screen } else { pad }
            }
            None => {
                self.pad = None;
                screen
            }
        }
    }
}

/// Where the window's run comes from.
pub enum Source {
    /// A running simulation, attached (its ports are large: boxed, as the replay is).
    Attached(Box<Session>),
    /// A finished run's results, replayed.
    Replay(Box<Replay>),
}

/// The run as the window shows it.
pub struct Live {
    /// The attachment, or the replay.
    pub source: Source,
    /// The static scene.
    pub scene: Scene,
    /// The latest state.
    pub snapshot: Option<Snapshot>,
    /// The latest status.
    pub status: Option<RunStatus>,
    /// The latest coverage.
    pub coverage: Option<CoverageCells>,
    /// Recent positions per slot.
    pub trails: Vec<Vec<[f32; 3]>>,
    /// The selected agent's id.
    pub selected: Option<u32>,
    /// The last problem or confirmation, for the status line.
    pub message: Option<String>,
    /// True once the world is gone or finished.
    pub ended: bool,
    /// Simulated seconds per wall second over the last second or so.
    pub rtf: Option<f64>,
    /// Manual flight.
    pub manual: Manual,
    samples: VecDeque<(Instant, f64)>,
    last_status: Option<Instant>,
    last_coverage: Option<Instant>,
    last_trail_time: Vec<f64>,
}

impl Live {
    /// The window's view of `session`.
    pub fn new(session: Session) -> Self {
        Self::of(Source::Attached(Box::new(session)))
    }

    /// The window's view of a finished run: relative model paths start from the current
    /// folder, as `uavsim run` would have had them.
    pub fn replay(replay: Replay) -> Self {
        Self::of(Source::Replay(Box::new(replay)))
    }

    fn of(source: Source) -> Self {
        let (mission, working_dir) = match &source {
            Source::Attached(s) => (&s.mission, s.working_dir.as_deref()),
            Source::Replay(r) => (&r.mission, None),
        };
        let scene = Scene::new(mission, working_dir);
        let n = mission.agents.len();
        let selected = mission.agents.first().map(|a| a.id);
        let message = (!scene.warnings.is_empty()).then(|| scene.warnings.join("; "));
        Self {
            scene,
            snapshot: None,
            status: None,
            coverage: None,
            trails: vec![Vec::new(); n],
            selected,
            message,
            ended: false,
            rtf: None,
            manual: Manual {
                flying: None,
                mode: ManualMode::Attitude,
                left: (0.0, 0.0),
                right: (0.0, 0.0),
                gamepads: Gamepads::new(),
                pad: None,
                last_sent: None,
            },
            samples: VecDeque::new(),
            last_status: None,
            last_coverage: None,
            last_trail_time: vec![f64::NEG_INFINITY; n],
            source,
        }
    }

    /// The run's name.
    pub fn run_name(&self) -> &str {
        match &self.source {
            Source::Attached(s) => &s.run,
            Source::Replay(r) => &r.run,
        }
    }

    /// The resolved mission.
    pub fn mission(&self) -> &model::mission::Mission {
        match &self.source {
            Source::Attached(s) => &s.mission,
            Source::Replay(r) => &r.mission,
        }
    }

    /// The attachment, when the run is live (every control needs one).
    pub fn session(&self) -> Option<&Session> {
        match &self.source {
            Source::Attached(s) => Some(s),
            Source::Replay(_) => None,
        }
    }

    /// The replay, when the run is a finished one.
    pub fn replay_mut(&mut self) -> Option<&mut Replay> {
        match &mut self.source {
            Source::Attached(_) => None,
            Source::Replay(r) => Some(r),
        }
    }

    /// Reads the newest state, and asks for status, coverage and manual input when due;
    /// a replay moves its clock on and shows the state of its time.
    pub fn update(&mut self) {
        let now = Instant::now();
        if self.session().is_none() {
            self.update_replay(now);
            return;
        }
        if let Some(s) = self.session().and_then(Session::latest) {
            let t = s.header.sim_time_s;
            self.add_trail_points(&s);
            self.samples.push_back((now, t));
            while self.samples.len() > 2
                && self
                    .samples
                    .front()
                    .is_some_and(|(w, _)| now - *w > Duration::from_millis(1500))
            {
                self.samples.pop_front();
            }
            if let (Some((w0, t0)), Some((w1, t1))) = (self.samples.front(), self.samples.back()) {
                let wall = (*w1 - *w0).as_secs_f64();
                if wall > 0.2 {
                    self.rtf = Some((t1 - t0) / wall);
                }
            }
            if s.phase().is_some_and(RunPhase::is_over) {
                self.ended = true;
            }
            self.snapshot = Some(s);
        }
        if self.ended {
            return;
        }
        if self.last_status.is_none_or(|t| now - t >= STATUS_EVERY) {
            self.last_status = Some(now);
            match self.session().map(Session::status) {
                None => {}
                Some(Ok(s)) => self.status = Some(s),
                Some(Err(e)) => {
                    self.ended = true;
                    self.message = Some(format!("the simulation no longer answers ({e})"));
                }
            }
        }
        if !self.scene.areas.is_empty()
            && self.last_coverage.is_none_or(|t| now - t >= COVERAGE_EVERY)
        {
            self.last_coverage = Some(now);
            if let Some(Ok(c)) = self.session().map(Session::coverage) {
                self.coverage = c;
            }
        }
        self.send_manual(now);
    }

    /// The replay's state at its clock's time; trails start over when it is moved back.
    fn update_replay(&mut self, now: Instant) {
        let Source::Replay(replay) = &mut self.source else {
            return;
        };
        replay.advance(now);
        let snapshot = replay.snapshot_at(replay.clock.t_s);
        self.status = Some(replay.status_at(&snapshot));
        self.coverage = replay.coverage_at(replay.clock.t_s).cloned();
        self.rtf = replay.clock.playing.then_some(replay.clock.speed);
        self.add_trail_points(&snapshot);
        self.snapshot = Some(snapshot);
    }

    /// Adds `s`'s positions to the trails (every `TRAIL_STEP_S`); a state older than the
    /// last one starts them over.
    fn add_trail_points(&mut self, s: &Snapshot) {
        let t = s.header.sim_time_s;
        if self
            .snapshot
            .as_ref()
            .is_none_or(|old| old.header.sim_time_s > t)
        {
            self.trails.iter_mut().for_each(Vec::clear);
            self.last_trail_time
                .iter_mut()
                .for_each(|x| *x = f64::NEG_INFINITY);
        }
        for (slot, b) in s.bodies.iter().enumerate() {
            if slot < self.trails.len()
                && b.status() == model::wire::AgentStatus::Alive
                && t - self.last_trail_time[slot] >= TRAIL_STEP_S
            {
                let trail = &mut self.trails[slot];
                trail.push(b.position_m.map(|x| x as f32));
                if trail.len() > TRAIL_POINTS {
                    trail.remove(0);
                }
                self.last_trail_time[slot] = t;
            }
        }
    }

    /// Sends the sticks of the UAV flown by hand, at most every `MANUAL_EVERY`; an error
    /// ends manual flight with a message.
    fn send_manual(&mut self, now: Instant) {
        let Some(id) = self.manual.flying else {
            return;
        };
        let Source::Attached(session) = &self.source else {
            self.manual.flying = None;
            return;
        };
        if self
            .manual
            .last_sent
            .is_some_and(|t| now - t < MANUAL_EVERY)
        {
            return;
        }
        self.manual.last_sent = Some(now);
        let hover = self.hover_thrust(id);
        let axes = self.manual.sticks().axes(hover);
        if let Err(e) = session.manual(id, self.manual.mode, axes) {
            self.manual.flying = None;
            self.message = Some(format!("manual flight of UAV {id} stopped: {e}"));
        }
    }

    /// Takes UAV `id` over by hand.
    pub fn take_control(&mut self, id: u32) {
        self.manual.flying = Some(id);
        self.manual.last_sent = None;
        self.message = Some(format!("flying UAV {id} by hand"));
    }

    /// Hands the UAV flown by hand back to its behaviour.
    pub fn release(&mut self) {
        if let (Some(id), Source::Attached(session)) = (self.manual.flying.take(), &self.source) {
            self.message = Some(match session.manual(id, ManualMode::Release, [0.0; 4]) {
                Ok(()) => format!("UAV {id} is back with its behaviour"),
                Err(e) => format!("releasing UAV {id}: {e}"),
            });
        }
    }

    /// Fraction of full thrust that holds UAV `id` in a hover.
    pub fn hover_thrust(&self, id: u32) -> f32 {
        let mission = self.mission();
        mission.agents.iter().find(|a| a.id == id).map_or(0.5, |a| {
            let f = a.airframe;
            (f.mass_kg * mission.gravity_m_s2 / (4.0 * f.max_thrust_per_motor_n)) as f32
        })
    }

    /// The status entry of agent `id`.
    pub fn entry(&self, id: u32) -> Option<&AgentStatusEntry> {
        self.status.as_ref()?.agents.iter().find(|a| a.id == id)
    }

    /// Reports the outcome of a request on the status line.
    pub fn report<T, E: std::fmt::Display>(&mut self, what: &str, result: Result<T, E>) {
        match result {
            Ok(_) => self.message = Some(what.to_string()),
            Err(e) => self.message = Some(format!("{what}: {e}")),
        }
        self.last_status = None;
    }
}
