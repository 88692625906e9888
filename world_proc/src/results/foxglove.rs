//! The run's Foxglove stream: its channels in Foxglove's well-known schemas, JSON-encoded,
//! so that Foxglove and Lichtblick show them with no extension. It goes to `run.mcap`
//! (`[Global] mcap=true`) and to the live feed while a relay (`uavsim foxglove`) listens;
//! with neither it builds no message a sample (the scene and the channel list are made once).
//!
//! Channels, registered in this order (ids follow it, so two runs give the same bytes):
//! - `/tf` (`foxglove.FrameTransforms`): `world` → `uav_<id>` of every live UAV, each sample;
//! - `/scene/world` (`foxglove.SceneUpdate`): terrain, obstacles, areas and the base
//!   station, once at time 0;
//! - `/scene/uavs`: a drawn quadrotor per UAV in its colour, locked to its frame, sent at
//!   time 0 and whenever a UAV dies (dead ones grey, with their cause);
//! - `/events` (`foxglove.Log`): deaths with cause, injected faults, manual take-overs,
//!   pictures taken;
//! - `/estimates` (`foxglove.PosesInFrame`, with sensors): what each UAV believed;
//! - `/scene/wind` (with wind): an arrow of the air met at each live UAV;
//! - `/radio` (`uavsim.RadioCounters`, with a radio): totals and per-UAV counters;
//! - `/radio/links` (`foxglove.SceneUpdate`, with a radio): a line between every two agents
//!   a frame was delivered between since the last sample;
//! - `/coverage/area_<id>` (`foxglove.Grid`, with coverage): 0 open, 1 lost, 2 held,
//!   3 held again after a loss; every second simulated;
//! - `/uav/<id>/state` (`uavsim.UavState`): the row of `trajectories.csv`, the same numbers
//!   as written there, for Foxglove's Plot panel.
//!
//! Every log time is the simulated time of its tick, in nanoseconds. The mission is the
//! metadata `mission` at the start and the summary the metadata `summary` at the end. Chunks
//! are LZ4 and closed at least every [`crate::files::FLUSH_INTERVAL_S`] simulated, as the CSV files are
//! flushed: a killed world leaves a log readable up to its last closed chunk.
//!
//! The live feed gets the same messages, in batches (one per group of rows, one per
//! sample's extras), and on a relay's [`FoxgloveStream::announce`] the channels and the
//! scene again; nothing sent to the feed reaches the file.

use crate::coverage::Coverage;
use crate::files::{FlushSchedule, ResultsError};
use crate::physics::UavState;
use crate::results::{attitude_deg, fixed};
use foxglove_msgs as fx;
use glam::{DQuat, DVec3};
use mcap_log::{Compression, McapError, Writer, WriterOptions};
use mission::obj::Geometry;
use model::mission::Mission;
use model::radio::RadioCounters;
use model::wire::AgentStatus;
use protocol::live_feed::{LiveFeedPublisher, Record, RecordKind};
use std::fmt::Write as _;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The file's name in the results folder.
pub const MCAP_FILE: &str = "run.mcap";

/// Simulated time between two coverage grids, s.
const COVERAGE_INTERVAL_S: f64 = 1.0;

/// The JSON schema of `/uav/<id>/state`.
const UAV_STATE_SCHEMA: &str = r#"{"title":"uavsim.UavState","description":"A UAV's row of trajectories.csv","type":"object","properties":{"time_s":{"type":"number","description":"simulated time, s"},"agent_id":{"type":"integer"},"status":{"type":"string"},"position_m":{"type":"object","description":"centre of mass, ENU world frame, m","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"velocity_m_s":{"type":"object","description":"world frame, m/s","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"speed_m_s":{"type":"number"},"altitude_m":{"type":"number","description":"z above the world's zero, m"},"roll_deg":{"type":"number"},"pitch_deg":{"type":"number"},"heading_deg":{"type":"number","description":"compass heading, 0 north, clockwise"},"battery":{"type":"number","description":"charge left, 0..1"},"estimate_m":{"type":"object","description":"with sensors: the UAV's estimate of its position, m","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"estimation_error_m":{"type":"number","description":"with sensors: distance from the estimate to the truth, m"}}}"#;

/// The JSON schema of `/radio`.
const RADIO_SCHEMA: &str = r#"{"title":"uavsim.RadioCounters","description":"The radio's counters, cumulative","type":"object","properties":{"time_s":{"type":"number"},"sent":{"type":"integer"},"delivered":{"type":"integer"},"lost":{"type":"integer"},"received":{"type":"integer"},"agents":{"type":"array","items":{"type":"object","properties":{"agent_id":{"type":"integer"},"sent":{"type":"integer"},"delivered":{"type":"integer"},"lost":{"type":"integer"},"received":{"type":"integer"}}}}}}"#;

/// Channel ids.
struct Channels {
    tf: u16,
    scene_world: u16,
    scene_uavs: u16,
    events: u16,
    estimates: Option<u16>,
    wind: Option<u16>,
    radio: Option<u16>,
    links: Option<u16>,
    /// By area, in mission order.
    coverage: Vec<u16>,
    /// By UAV slot.
    state: Vec<u16>,
}

/// What the scene draws of a UAV.
struct UavLook {
    id: u32,
    arm_m: f64,
    prop_radius_m: f64,
    color: fx::Color,
    /// Its status as last drawn, and the cause of its death.
    status: AgentStatus,
    cause: Option<String>,
}

/// `run.mcap` being written.
struct McapFile {
    path: PathBuf,
    writer: Writer<BufWriter<File>>,
}

/// The Foxglove stream of a run ([module docs](self)).
pub struct FoxgloveStream {
    /// With `mcap=true`: `None` once a write failed (the error is kept) or the log is
    /// finished.
    file: Option<McapFile>,
    error: Option<ResultsError>,
    /// The live feed; `None` once it failed (it only ever costs a warning).
    live: Option<LiveFeedPublisher>,
    /// True while a relay listens: refreshed after each batch.
    live_on: bool,
    /// The channels and schemas as JSON, for relays.
    announcement: String,
    /// `/scene/world`, kept for relays that join later.
    world_scene: Vec<u8>,
    channels: Channels,
    uavs: Vec<UavLook>,
    /// The transforms and estimates of the sample being written.
    transforms: Vec<fx::FrameTransform>,
    estimates: Vec<fx::Pose>,
    /// Chunks close at the CSV files' flushes.
    flushes: FlushSchedule,
    next_coverage_tick: u64,
    /// Events since the last sample's rows: (tick, level, text).
    events: Vec<(u64, fx::LogLevel, String)>,
    /// Scratch for one message.
    json: String,
}

impl FoxgloveStream {
    /// Starts the stream: with `mcap_dir`, `run.mcap` there, its channels registered, the
    /// mission as metadata; with `live`, the feed. The scene at time 0 goes to both.
    pub fn create(
        mcap_dir: Option<&Path>,
        live: Option<LiveFeedPublisher>,
        mission: &Mission,
        geometry: &Geometry,
        with_coverage: bool,
    ) -> Result<Self, ResultsError> {
        let registry = Registry::of(mission, with_coverage);
        let file = mcap_dir
            .map(|dir| open_file(dir, mission, &registry))
            .transpose()?;
        let uavs = mission
            .agents
            .iter()
            .enumerate()
            .map(|(slot, a)| UavLook {
                id: a.id,
                arm_m: a.airframe.arm_m,
                prop_radius_m: a.airframe.prop_radius_m,
                color: slot_color(slot),
                status: AgentStatus::Alive,
                cause: None,
            })
            .collect();
        let mut live = live;
        let live_on = live.as_mut().is_some_and(LiveFeedPublisher::listening);
        let mut log = Self {
            file,
            error: None,
            live,
            live_on,
            announcement: registry.announcement(),
            world_scene: Vec::new(),
            channels: registry.channels,
            uavs,
            transforms: Vec::new(),
            estimates: Vec::new(),
            flushes: FlushSchedule::new(),
            next_coverage_tick: 0,
            events: Vec::new(),
            json: String::new(),
        };
        // Plain data structs always serialise.
        log.world_scene = serde_json::to_vec(&world_scene(mission, geometry)).unwrap_or_default();
        let world = std::mem::take(&mut log.world_scene);
        log.raw(log.channels.scene_world, 0, &world);
        log.world_scene = world;
        log.draw_uavs(0, Target::Both);
        log.publish_live();
        log.take_error().map_or(Ok(log), Err)
    }

    /// True while the stream goes somewhere (a file, or a relay listens): callers skip
    /// gathering what it would take otherwise.
    pub fn writing(&self) -> bool {
        self.file.is_some() || self.live_on
    }

    /// A relay just subscribed at `tick`: the channels, the scene and the UAVs go to the
    /// feed again (never to the file).
    pub fn announce(&mut self, tick: u64) {
        let Some(live) = self.live.as_mut() else {
            return;
        };
        self.live_on = live.listening();
        if !self.live_on {
            return;
        }
        live.push(Record {
            kind: RecordKind::Announce,
            channel: 0,
            log_time_ns: model::sim_time_ns(tick),
            bytes: self.announcement.as_bytes(),
        });
        live.push(Record {
            kind: RecordKind::Message,
            channel: self.channels.scene_world,
            log_time_ns: model::sim_time_ns(tick),
            bytes: &self.world_scene,
        });
        self.draw_uavs(tick, Target::Live);
        self.publish_live();
    }

    /// The row of the live UAV in `slot` at `tick`: its transform and estimate for the
    /// sample, and its state message now.
    pub fn uav_row(&mut self, tick: u64, slot: usize, s: &UavState, estimate_m: Option<[f64; 3]>) {
        if !self.writing() {
            return;
        }
        let (Some(look), Some(&channel)) = (self.uavs.get(slot), self.channels.state.get(slot))
        else {
            return;
        };
        let stamp = stamp(tick);
        let q = s.world_from_body;
        self.transforms.push(fx::FrameTransform {
            timestamp: stamp,
            parent_frame_id: "world".into(),
            child_frame_id: frame_of(look.id),
            translation: s.position_m.to_array().into(),
            rotation: quaternion(q),
        });
        if let Some(e) = estimate_m {
            self.estimates.push(fx::Pose {
                position: e.into(),
                orientation: quaternion(q),
            });
        }
        let id = look.id;
        self.json_message(channel, tick, |out, _| {
            state_json(out, tick, id, s, estimate_m)
        });
    }

    /// Every row of `tick` is in: its transforms and estimates go out, and the chunk is
    /// closed when a flush is due.
    pub fn rows_done(&mut self, tick: u64) {
        self.write_events();
        if self.writing() {
            let transforms = fx::FrameTransforms {
                transforms: std::mem::take(&mut self.transforms),
            };
            self.message(self.channels.tf, tick, &transforms);
            if let Some(channel) = self.channels.estimates {
                let poses = fx::PosesInFrame {
                    timestamp: stamp(tick),
                    frame_id: "world".into(),
                    poses: std::mem::take(&mut self.estimates),
                };
                self.message(channel, tick, &poses);
            }
            self.transforms = transforms.transforms;
            self.transforms.clear();
            self.estimates.clear();
        }
        if self.flushes.due(tick) {
            self.end_chunk();
        }
        self.publish_live();
    }

    /// What the world adds to the sample at `tick`: the agents' statuses (`(slot, status,
    /// cause)` of every UAV, taken in even when nothing is written, for a relay's scene),
    /// the air each live UAV met, the radio's counters by slot, the coverage.
    pub fn sample(&mut self, tick: u64, world: SampleExtras<'_>) {
        self.note_statuses(tick, world.statuses);
        if !self.writing() {
            self.publish_live();
            return;
        }
        if let (Some(channel), Some(winds)) = (self.channels.wind, world.winds) {
            let update = wind_scene(tick, winds);
            self.message(channel, tick, &update);
        }
        if let (Some(channel), Some(counters)) = (self.channels.radio, world.radio) {
            self.json_message(channel, tick, |out, uavs| {
                radio_json(out, tick, counters, uavs);
            });
        }
        if let (Some(channel), Some((lines, total))) = (self.channels.links, world.links) {
            let update = links_scene(tick, lines, total);
            self.message(channel, tick, &update);
        }
        if let Some(coverage) = world.coverage
            && tick >= self.next_coverage_tick
        {
            self.next_coverage_tick = tick + model::ticks_in(COVERAGE_INTERVAL_S).max(1);
            for (area, grid) in coverage_grids(tick, coverage).into_iter().enumerate() {
                if let Some(&channel) = self.channels.coverage.get(area) {
                    self.message(channel, tick, &grid);
                }
            }
        }
        self.publish_live();
    }

    /// An event at `tick` on `/events`, its text formatted only while the stream is
    /// written. It waits for the sample's rows: events of one tick come in the order the
    /// agents' commands arrived, which the scheduler decides, so they are written sorted.
    pub fn event(&mut self, tick: u64, level: fx::LogLevel, message: impl FnOnce() -> String) {
        if self.writing() {
            self.events.push((tick, level, message()));
        }
    }

    /// Writes the events waiting, by tick, then level, then text: the same order every run.
    fn write_events(&mut self) {
        let mut events = std::mem::take(&mut self.events);
        events.sort_by(|a, b| (a.0, a.1 as u8, &a.2).cmp(&(b.0, b.1 as u8, &b.2)));
        for (tick, level, message) in events.drain(..) {
            let log = fx::Log {
                timestamp: stamp(tick),
                level,
                message,
                name: "world".into(),
                file: String::new(),
                line: 0,
            };
            self.message(self.channels.events, tick, &log);
        }
        self.events = events;
    }

    /// The first write that failed, once.
    pub fn take_error(&mut self) -> Option<ResultsError> {
        self.error.take()
    }

    /// Closes the log: the summary as metadata (when the run has one), the index and the
    /// footer. Errors of the run not yet taken come first.
    pub fn finish(mut self, summary_json: Option<String>) -> Result<(), ResultsError> {
        self.write_events();
        self.end_live();
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let Some(McapFile { path, mut writer }) = self.file.take() else {
            return Ok(());
        };
        if let Some(json) = summary_json {
            writer
                .write_metadata("summary", &[("summary.json".into(), json)])
                .map_err(|e| write_error(&path, e))?;
        }
        writer.finish().map_err(|e| write_error(&path, e))?;
        Ok(())
    }

    /// Tells relays that the run ended.
    fn end_live(&mut self) {
        if let Some(live) = self.live.as_mut() {
            live.push(Record {
                kind: RecordKind::End,
                channel: 0,
                log_time_ns: 0,
                bytes: &[],
            });
        }
        self.publish_live();
    }

    /// Sends the feed's batch, and looks again whether a relay listens. A failure costs a
    /// warning and the feed, never the run.
    fn publish_live(&mut self) {
        let Some(live) = self.live.as_mut() else {
            return;
        };
        match live.publish() {
            Ok(()) => self.live_on = live.listening(),
            Err(e) => {
                log::warn!("the live feed failed ({e}); relays get nothing more of this run");
                self.live = None;
                self.live_on = false;
            }
        }
    }

    /// Redraws the UAVs when one died since the last sample.
    fn note_statuses(
        &mut self,
        tick: u64,
        statuses: &mut dyn Iterator<Item = (usize, AgentStatus, Option<String>)>,
    ) {
        let mut changed = false;
        for (slot, status, cause) in statuses {
            if let Some(look) = self.uavs.get_mut(slot)
                && look.status != status
            {
                look.status = status;
                look.cause = cause;
                changed = true;
            }
        }
        if changed && self.writing() {
            self.draw_uavs(tick, Target::Both);
        }
    }

    /// Every UAV's model on `/scene/uavs`, to `target`.
    fn draw_uavs(&mut self, tick: u64, target: Target) {
        let update = fx::SceneUpdate {
            deletions: Vec::new(),
            entities: self.uavs.iter().map(|u| uav_entity(tick, u)).collect(),
        };
        // Plain data structs always serialise.
        let bytes = serde_json::to_vec(&update).unwrap_or_default();
        match target {
            Target::Both => self.raw(self.channels.scene_uavs, tick, &bytes),
            Target::Live => self.raw_live(self.channels.scene_uavs, tick, &bytes),
        }
    }

    /// `value` as JSON on `channel` at `tick`.
    fn message(&mut self, channel: u16, tick: u64, value: &impl serde::Serialize) {
        // Plain data structs always serialise.
        let bytes = serde_json::to_vec(value).unwrap_or_default();
        self.raw(channel, tick, &bytes);
    }

    /// The JSON `fill` writes (it sees the UAVs) on `channel` at `tick`, formatted in the
    /// log's scratch string.
    fn json_message(
        &mut self,
        channel: u16,
        tick: u64,
        fill: impl FnOnce(&mut String, &[UavLook]),
    ) {
        let mut json = std::mem::take(&mut self.json);
        json.clear();
        fill(&mut json, &self.uavs);
        self.raw(channel, tick, json.as_bytes());
        self.json = json;
    }

    /// `bytes` on `channel` at `tick`, to the file and the feed.
    fn raw(&mut self, channel: u16, tick: u64, bytes: &[u8]) {
        if let Some(f) = self.file.as_mut()
            && let Err(e) = f.writer.write(channel, model::sim_time_ns(tick), bytes)
        {
            self.fail(e);
        }
        self.raw_live(channel, tick, bytes);
    }

    /// `bytes` on `channel` at `tick`, to the feed only.
    fn raw_live(&mut self, channel: u16, tick: u64, bytes: &[u8]) {
        if let (true, Some(live)) = (self.live_on, self.live.as_mut()) {
            live.push(Record {
                kind: RecordKind::Message,
                channel,
                log_time_ns: model::sim_time_ns(tick),
                bytes,
            });
        }
    }

    fn end_chunk(&mut self) {
        if let Some(Err(e)) = self.file.as_mut().map(|f| f.writer.end_chunk()) {
            self.fail(e);
        }
    }

    /// Keeps the first error and stops writing the file.
    fn fail(&mut self, e: McapError) {
        if let Some(f) = self.file.take()
            && self.error.is_none()
        {
            self.error = Some(write_error(&f.path, e));
        }
    }
}

/// Where a message goes.
#[derive(Clone, Copy)]
enum Target {
    /// The file and the feed.
    Both,
    /// The feed only (what a relay that joined late missed).
    Live,
}

/// What the world adds to a sample ([`FoxgloveStream::sample`]).
pub struct SampleExtras<'a> {
    /// Every UAV: slot, status, and the cause of its death as text.
    pub statuses: &'a mut dyn Iterator<Item = (usize, AgentStatus, Option<String>)>,
    /// With wind: each live UAV's position and the air it met, m/s.
    pub winds: Option<Vec<(DVec3, DVec3)>>,
    /// With a radio: the counters by agent slot.
    pub radio: Option<&'a [RadioCounters]>,
    /// With a radio, while written: a line (its ends) for each pair of agents a frame was
    /// delivered between since the last sample, and how many pairs there were in all (more
    /// than the lines when capped).
    pub links: Option<(Vec<(DVec3, DVec3)>, usize)>,
    /// With coverage: the world's coverage.
    pub coverage: Option<&'a Coverage>,
}

fn write_error(path: &Path, e: McapError) -> ResultsError {
    let source = match e {
        McapError::Io(io) => io,
        other => std::io::Error::other(other),
    };
    ResultsError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// `run.mcap` in `dir`, its channels registered and the mission written as metadata.
fn open_file(dir: &Path, mission: &Mission, registry: &Registry) -> Result<McapFile, ResultsError> {
    let path = dir.join(MCAP_FILE);
    let io = |e: McapError| write_error(&path, e);
    let file = File::create(&path).map_err(|source| ResultsError::Write {
        path: path.clone(),
        source,
    })?;
    let options = WriterOptions {
        library: concat!("uavsim ", env!("CARGO_PKG_VERSION")).to_string(),
        compression: Compression::Lz4,
        ..WriterOptions::default()
    };
    let mut writer = Writer::new(BufWriter::with_capacity(1 << 16, file), options).map_err(io)?;
    registry.add_to(&mut writer).map_err(io)?;
    let mission_json = serde_json::to_string(mission).unwrap_or_default();
    writer
        .write_metadata("mission", &[("mission.json".into(), mission_json)])
        .map_err(io)?;
    Ok(McapFile { path, writer })
}

/// A schema as the file and the feed's announcement give it.
struct SchemaSpec {
    name: &'static str,
    json_schema: &'static str,
}

/// A channel: its topic and the index of its schema in [`Registry::schemas`].
struct ChannelSpec {
    topic: String,
    schema: usize,
}

/// Every schema and channel of a run, in their fixed order: a channel's id is its index,
/// a schema's its index plus one (MCAP's ids), in the file and in the feed alike.
struct Registry {
    schemas: Vec<SchemaSpec>,
    specs: Vec<ChannelSpec>,
    channels: Channels,
}

impl Registry {
    fn of(mission: &Mission, with_coverage: bool) -> Self {
        let json = |s: fx::Schema| SchemaSpec {
            name: s.name,
            json_schema: s.json_schema,
        };
        let schemas = vec![
            json(fx::FRAME_TRANSFORMS),
            json(fx::SCENE_UPDATE),
            json(fx::GRID),
            json(fx::POSES_IN_FRAME),
            json(fx::LOG),
            SchemaSpec {
                name: "uavsim.UavState",
                json_schema: UAV_STATE_SCHEMA,
            },
            SchemaSpec {
                name: "uavsim.RadioCounters",
                json_schema: RADIO_SCHEMA,
            },
        ];
        let [tf_s, scene_s, grid_s, poses_s, log_s, state_s, radio_s] = [0, 1, 2, 3, 4, 5, 6];
        let mut specs: Vec<ChannelSpec> = Vec::new();
        let mut channel = |schema: usize, topic: String| {
            specs.push(ChannelSpec { topic, schema });
            // Far fewer channels than 65536: a mission has at most a few thousand UAVs.
            u16::try_from(specs.len() - 1).unwrap_or(u16::MAX)
        };
        let tf = channel(tf_s, "/tf".into());
        let scene_world = channel(scene_s, "/scene/world".into());
        let scene_uavs = channel(scene_s, "/scene/uavs".into());
        let events = channel(log_s, "/events".into());
        let with_sensors = mission.agents.iter().any(|a| a.sensors.is_some());
        let estimates = with_sensors.then(|| channel(poses_s, "/estimates".into()));
        let wind = mission
            .wind
            .is_some()
            .then(|| channel(scene_s, "/scene/wind".into()));
        let radio = mission
            .radio
            .enabled
            .then(|| channel(radio_s, "/radio".into()));
        let links = mission
            .radio
            .enabled
            .then(|| channel(scene_s, "/radio/links".into()));
        let coverage = if with_coverage {
            mission
                .areas
                .iter()
                .map(|a| channel(grid_s, format!("/coverage/area_{}", a.id)))
                .collect()
        } else {
            Vec::new()
        };
        let state = mission
            .agents
            .iter()
            .map(|a| channel(state_s, format!("/uav/{}/state", a.id)))
            .collect();
        Self {
            schemas,
            specs,
            channels: Channels {
                tf,
                scene_world,
                scene_uavs,
                events,
                estimates,
                wind,
                radio,
                links,
                coverage,
                state,
            },
        }
    }

    /// Registers every schema and channel with `w`, in order.
    fn add_to(&self, w: &mut Writer<BufWriter<File>>) -> Result<(), McapError> {
        let mut ids = Vec::with_capacity(self.schemas.len());
        for s in &self.schemas {
            ids.push(w.add_schema(s.name, "jsonschema", s.json_schema.as_bytes())?);
        }
        for c in &self.specs {
            w.add_channel(ids[c.schema], &c.topic, "json", &[])?;
        }
        Ok(())
    }

    /// The feed's announcement: `{"schemas":[{"id","name","encoding","data"}],
    /// "channels":[{"id","topic","encoding","schema_id"}]}`.
    fn announcement(&self) -> String {
        let schemas: Vec<serde_json::Value> = self
            .schemas
            .iter()
            .enumerate()
            .map(|(i, s)| {
                serde_json::json!({
                    "id": i + 1,
                    "name": s.name,
                    "encoding": "jsonschema",
                    "data": s.json_schema,
                })
            })
            .collect();
        let channels: Vec<serde_json::Value> = self
            .specs
            .iter()
            .enumerate()
            .map(|(id, c)| {
                serde_json::json!({
                    "id": id,
                    "topic": c.topic,
                    "encoding": "json",
                    "schema_id": c.schema + 1,
                })
            })
            .collect();
        serde_json::json!({ "schemas": schemas, "channels": channels }).to_string()
    }
}

/// The frame of UAV `id`.
fn frame_of(id: u32) -> String {
    format!("uav_{id}")
}

fn stamp(tick: u64) -> fx::Time {
    fx::Time::from_nanos(model::sim_time_ns(tick))
}

fn quaternion(q: DQuat) -> fx::Quaternion {
    fx::Quaternion {
        x: q.x,
        y: q.y,
        z: q.z,
        w: q.w,
    }
}

fn rgba(r: u8, g: u8, b: u8, a: f64) -> fx::Color {
    fx::Color {
        r: f64::from(r) / 255.0,
        g: f64::from(g) / 255.0,
        b: f64::from(b) / 255.0,
        a,
    }
}

/// The colour of the UAV in `slot`: the plots' and the viewer's (plotters' Palette99).
fn slot_color(slot: usize) -> fx::Color {
    use plotters::style::{Color as _, Palette as _, Palette99};
    let c = Palette99::pick(slot).to_rgba();
    rgba(c.0, c.1, c.2, 1.0)
}

/// A UAV's state message: the numbers of its `trajectories.csv` row, as printed there.
fn state_json(out: &mut String, tick: u64, id: u32, s: &UavState, estimate_m: Option<[f64; 3]>) {
    let [roll_deg, pitch_deg, heading_deg] = attitude_deg(s);
    let p = s.position_m;
    let v = s.vel_in_world_m_s;
    let xyz = |out: &mut String, [x, y, z]: [f64; 3]| {
        let _ = write!(
            out,
            r#"{{"x":{},"y":{},"z":{}}}"#,
            fixed(x, 4),
            fixed(y, 4),
            fixed(z, 4)
        );
    };
    let _ = write!(
        out,
        r#"{{"time_s":{},"agent_id":{id},"status":"alive","position_m":"#,
        fixed(model::sim_time_s(tick), 4)
    );
    xyz(out, p.to_array());
    out.push_str(r#","velocity_m_s":"#);
    xyz(out, v.to_array());
    let _ = write!(
        out,
        r#","speed_m_s":{},"altitude_m":{},"roll_deg":{},"pitch_deg":{},"heading_deg":{},"battery":{}"#,
        fixed(v.length(), 4),
        fixed(p.z, 4),
        fixed(roll_deg, 2),
        fixed(pitch_deg, 2),
        fixed(heading_deg, 2),
        fixed(s.battery_fraction, 4),
    );
    if let Some(e) = estimate_m {
        out.push_str(r#","estimate_m":"#);
        xyz(out, e);
        let error = (DVec3::from_array(e) - p).length();
        let _ = write!(out, r#","estimation_error_m":{}"#, fixed(error, 4));
    }
    out.push('}');
}

/// The radio's counters: totals, then each agent's.
fn radio_json(out: &mut String, tick: u64, counters: &[RadioCounters], uavs: &[UavLook]) {
    let t = crate::results::totals(counters);
    let _ = write!(
        out,
        r#"{{"time_s":{},"sent":{},"delivered":{},"lost":{},"received":{},"agents":["#,
        fixed(model::sim_time_s(tick), 4),
        t.sent,
        t.delivered,
        t.lost(),
        t.received
    );
    for (slot, (c, u)) in counters.iter().zip(uavs).enumerate() {
        if slot > 0 {
            out.push(',');
        }
        let _ = write!(
            out,
            r#"{{"agent_id":{},"sent":{},"delivered":{},"lost":{},"received":{}}}"#,
            u.id,
            c.sent,
            c.delivered,
            c.lost(),
            c.received
        );
    }
    out.push_str("]}");
}

/// A UAV drawn as a quadrotor in its frame: two crossed arms, four rotor discs, a body and
/// its id above it; grey with its cause once dead.
fn uav_entity(tick: u64, u: &UavLook) -> fx::SceneEntity {
    let alive = u.status == AgentStatus::Alive;
    let color = if alive {
        u.color
    } else {
        rgba(110, 110, 110, 1.0)
    };
    let arm = u.arm_m;
    let thick = (arm * 0.12).max(0.005);
    let arms = [45.0_f64, -45.0].map(|deg| fx::CubePrimitive {
        pose: fx::Pose {
            position: fx::Vector3::default(),
            orientation: quaternion(DQuat::from_rotation_z(deg.to_radians())),
        },
        size: [2.0 * arm, thick, thick].into(),
        color,
    });
    let d = arm / std::f64::consts::SQRT_2;
    let disc = 2.0 * u.prop_radius_m.max(arm * 0.3);
    let rotors = [[d, d], [-d, d], [-d, -d], [d, -d]].map(|[x, y]| fx::CylinderPrimitive {
        pose: fx::Pose::at([x, y, thick]),
        size: [disc, disc, thick * 0.3].into(),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: fx::Color { a: 0.6, ..color },
    });
    let body = fx::CubePrimitive {
        pose: fx::Pose::default(),
        size: [arm * 0.6, arm * 0.6, thick * 2.0].into(),
        color,
    };
    let text = match (&u.cause, alive) {
        (_, true) => u.id.to_string(),
        (Some(cause), false) => format!("{} {}: {cause}", u.id, u.status.as_str()),
        (None, false) => format!("{} {}", u.id, u.status.as_str()),
    };
    fx::SceneEntity {
        timestamp: stamp(tick),
        frame_id: frame_of(u.id),
        id: frame_of(u.id),
        frame_locked: true,
        metadata: vec![fx::KeyValuePair {
            key: "status".into(),
            value: u.status.as_str().into(),
        }],
        cubes: [arms.to_vec(), vec![body]].concat(),
        cylinders: rotors.to_vec(),
        texts: vec![fx::TextPrimitive {
            pose: fx::Pose::at([0.0, 0.0, arm + 0.3]),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: fx::Color { a: 1.0, ..color },
            text,
        }],
        ..fx::SceneEntity::default()
    }
}

/// The static world: terrain and obstacles as triangles, areas as outlines just above
/// z = 0, the base station as a mast.
fn world_scene(mission: &Mission, geometry: &Geometry) -> fx::SceneUpdate {
    let mut entities = Vec::new();
    let entity = |id: String| fx::SceneEntity {
        frame_id: "world".into(),
        id,
        frame_locked: true,
        ..fx::SceneEntity::default()
    };
    let mesh = |vertices: Vec<DVec3>, triangles: &[[u32; 3]], color: fx::Color| {
        fx::TriangleListPrimitive {
            pose: fx::Pose::default(),
            points: vertices.iter().map(|v| v.to_array().into()).collect(),
            color,
            colors: Vec::new(),
            indices: triangles.iter().flatten().copied().collect(),
        }
    };
    if let Some(terrain) = &geometry.terrain {
        let vertices = terrain
            .vertices
            .iter()
            .map(|v| DVec3::from_array(*v))
            .collect();
        entities.push(fx::SceneEntity {
            triangles: vec![mesh(vertices, &terrain.triangles, rgba(120, 150, 95, 1.0))],
            ..entity("terrain".into())
        });
    }
    for (i, o) in geometry.obstacles.iter().enumerate() {
        entities.push(fx::SceneEntity {
            triangles: vec![mesh(
                o.world_vertices_m(),
                &o.mesh.triangles,
                rgba(150, 140, 130, 1.0),
            )],
            ..entity(format!("obstacle_{i}"))
        });
    }
    for a in &mission.areas {
        let h = a.heading_deg.to_radians();
        let (along, across) = (
            DVec3::new(h.sin(), h.cos(), 0.0),
            DVec3::new(h.cos(), -h.sin(), 0.0),
        );
        let c = DVec3::new(a.center_m[0], a.center_m[1], 0.1);
        let [w, l] = a.size_m;
        let points = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]].map(|[u, v]| {
            (c + across * (u * w / 2.0) + along * (v * l / 2.0))
                .to_array()
                .into()
        });
        entities.push(fx::SceneEntity {
            lines: vec![fx::LinePrimitive {
                line_type: fx::LineType::Loop,
                pose: fx::Pose::default(),
                thickness: 2.0,
                scale_invariant: true,
                points: points.to_vec(),
                color: rgba(255, 200, 40, 1.0),
                colors: Vec::new(),
                indices: Vec::new(),
            }],
            ..entity(format!("area_{}", a.id))
        });
    }
    if let Some(b) = &mission.base_station {
        let [x, y, z] = b.position_m;
        let mast_m = 2.0;
        entities.push(fx::SceneEntity {
            cylinders: vec![fx::CylinderPrimitive {
                pose: fx::Pose::at([x, y, z - mast_m / 2.0]),
                size: [0.4, 0.4, mast_m].into(),
                bottom_scale: 1.0,
                top_scale: 0.3,
                color: rgba(40, 40, 40, 1.0),
            }],
            texts: vec![fx::TextPrimitive {
                pose: fx::Pose::at([x, y, z + 0.5]),
                billboard: true,
                font_size: 14.0,
                scale_invariant: true,
                color: rgba(20, 20, 20, 1.0),
                text: format!("base station {}", b.id),
            }],
            ..entity("base_station".into())
        });
    }
    fx::SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// An arrow of the air met at each live UAV, 1 m per m/s, along the wind.
fn wind_scene(tick: u64, winds: Vec<(DVec3, DVec3)>) -> fx::SceneUpdate {
    let arrows = winds
        .into_iter()
        .filter(|(_, w)| w.length() > 1e-6)
        .map(|(at, w)| {
            let speed = w.length();
            fx::ArrowPrimitive {
                pose: fx::Pose {
                    position: at.to_array().into(),
                    orientation: quaternion(DQuat::from_rotation_arc(DVec3::X, w / speed)),
                },
                shaft_length: speed * 0.8,
                shaft_diameter: 0.05,
                head_length: speed * 0.2,
                head_diameter: 0.15,
                color: rgba(60, 120, 230, 0.8),
            }
        })
        .collect();
    fx::SceneUpdate {
        deletions: Vec::new(),
        entities: vec![fx::SceneEntity {
            timestamp: stamp(tick),
            frame_id: "world".into(),
            id: "wind".into(),
            arrows,
            ..fx::SceneEntity::default()
        }],
    }
}

/// The radio's links since the last sample as one line list, with how many there were.
fn links_scene(tick: u64, lines: Vec<(DVec3, DVec3)>, total: usize) -> fx::SceneUpdate {
    let drawn = lines.len();
    // To the millimetre: a line's ends need no more, and the JSON is half as long.
    let mm = |v: DVec3| fx::Vector3::from(((v * 1000.0).round() / 1000.0).to_array());
    let points = lines
        .into_iter()
        .flat_map(|(a, b)| [mm(a), mm(b)])
        .collect();
    fx::SceneUpdate {
        deletions: Vec::new(),
        entities: vec![fx::SceneEntity {
            timestamp: stamp(tick),
            frame_id: "world".into(),
            id: "radio_links".into(),
            metadata: vec![
                fx::KeyValuePair {
                    key: "links".into(),
                    value: total.to_string(),
                },
                fx::KeyValuePair {
                    key: "drawn".into(),
                    value: drawn.to_string(),
                },
            ],
            lines: vec![fx::LinePrimitive {
                line_type: fx::LineType::List,
                pose: fx::Pose {
                    position: fx::Vector3::default(),
                    orientation: quaternion(DQuat::IDENTITY),
                },
                thickness: 1.5,
                scale_invariant: true,
                points,
                color: rgba(250, 160, 40, 0.6),
                colors: Vec::new(),
                indices: Vec::new(),
            }],
            ..fx::SceneEntity::default()
        }],
    }
}

/// Each area's cells as a grid in its own frame: 0 open, 1 lost, 2 held, 3 held again.
fn coverage_grids(tick: u64, coverage: &Coverage) -> Vec<fx::Grid> {
    let mut grids: Vec<(model::coverage::AreaGrid, Vec<u8>)> = Vec::new();
    for (grid, cell, received, lost, recovered) in coverage.cells() {
        if grids.last().is_none_or(|(g, _)| g.area.id != grid.area.id) {
            grids.push((grid.clone(), Vec::with_capacity(grid.len())));
        }
        let value = match (received.is_some(), lost, recovered) {
            (true, _, true) => 3,
            (true, _, false) => 2,
            (false, true, _) => 1,
            (false, false, _) => 0,
        };
        if let Some((_, cells)) = grids.last_mut() {
            debug_assert_eq!(cells.len(), cell);
            cells.push(value);
        }
    }
    grids
        .into_iter()
        .map(|(g, cells)| {
            let (x, y) = g.to_world(-g.area.size_m[0] / 2.0, -g.area.size_m[1] / 2.0);
            let h = g.area.heading_deg.to_radians();
            fx::Grid {
                timestamp: stamp(tick),
                frame_id: "world".into(),
                pose: fx::Pose {
                    position: [x, y, 0.05].into(),
                    // Columns run across (u), rows along (v): the area's heading turns
                    // the grid clockwise.
                    orientation: quaternion(DQuat::from_rotation_z(-h)),
                },
                column_count: g.nu as u32,
                cell_size: fx::Vector2 {
                    x: g.cell_m,
                    y: g.cell_m,
                },
                row_stride: g.nu as u32,
                cell_stride: 1,
                fields: vec![fx::PackedElementField {
                    name: "coverage".into(),
                    offset: 0,
                    numeric_type: fx::UINT8,
                }],
                data: fx::base64(&cells),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::coverage::Area;

    /// A grid's cell, placed by Foxglove's rule (the pose's corner, then column·cell along
    /// the pose's x and row·cell along its y), lies where the area says the cell is.
    #[test]
    fn a_grid_cell_lies_where_its_area_puts_it_whatever_the_heading() {
        for heading_deg in [0.0, 30.0, 90.0, 200.0] {
            let area = Area {
                id: 4,
                center_m: [10.0, -5.0],
                size_m: [12.0, 8.0],
                heading_deg,
            };
            let coverage = Coverage::of(
                std::slice::from_ref(&area),
                model::coverage::CameraSpec::default(),
                vec![1, 2],
            );
            let grids = coverage_grids(40, &coverage);
            assert_eq!(grids.len(), 1);
            let g = &grids[0];
            let model = model::coverage::AreaGrid::new(&area, g.cell_size.x);
            assert_eq!(g.column_count as usize, model.nu);
            assert_eq!(fx::base64(&vec![0; model.len()]), g.data);
            let o = g.pose.orientation;
            let rotation = DQuat::from_xyzw(o.x, o.y, o.z, o.w);
            let corner = DVec3::new(g.pose.position.x, g.pose.position.y, 0.0);
            for cell in [0, 1, model.nu, model.len() - 1] {
                let (col, row) = (cell % model.nu, cell / model.nu);
                let local = DVec3::new(col as f64 + 0.5, row as f64 + 0.5, 0.0) * g.cell_size.x;
                let placed = corner + rotation * local;
                let (u, v) = model.cell_centre(cell);
                let (x, y) = model.to_world(u, v);
                assert!(
                    (placed.x - x).abs() < 1e-9 && (placed.y - y).abs() < 1e-9,
                    "heading {heading_deg}, cell {cell}: {placed} against ({x}, {y})"
                );
            }
        }
    }
}
