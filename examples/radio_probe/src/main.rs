//! A user agent that exercises the radio and the camera: it sends on a schedule, takes
//! pictures and reports (or relays, or forges) their ids, and logs every frame it receives
//! (and every send the radio refused) as JSON lines, for experiments and for the workspace's
//! end-to-end tests. It runs on a UAV (hovering, or flying `waypoints`) or as the base
//! station.
//!
//! Parameters (all optional):
//!
//! | key | meaning |
//! |---|---|
//! | `send` | `broadcast`, `base`, `to:<id>`, or `none` (default) |
//! | `everyTicks` | send every this many ticks (default 40) |
//! | `startTick`, `stopTick` | send only from / before these ticks |
//! | `burst` | frames per send (default 1) |
//! | `size` | payload bytes per frame (default 8) |
//! | `raw` | send bytes that are no message at all (default false) |
//! | `log` | file to append the JSON lines to |
//! | `altitude`, `waypoints`, `speed` | where to fly |
//! | `pictures` | take a picture every camera interval (default false) |
//! | `report` | what to do with picture ids, on the `everyTicks` schedule: `none` (default), `base` (report its own to the base station), `to:<id>` (report them to that UAV), `relay` (forward every report it receives to the base station at once), `forge` (report the `forge` ids to the base station) |
//! | `forge` | the ids a forger reports, `agent:seq agent:seq ...` |
//! | `claimAltitude` | the altitude its report notes claim for its pictures, m (default: the true one) |

use agent_proc::{
    Behaviour, BehaviourError, Context, PictureId, PictureReport, Radio, Setpoint, Station,
    StationContext,
};
use model::mission::{AgentSpec, ParamValue};
use model::radio::{Channel, Destination};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::process::ExitCode;

/// What probes send.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Probe {
    /// The sender's running number.
    seq: u64,
    /// Filler, `size` bytes.
    payload: Vec<u8>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Send {
    None,
    Broadcast,
    Base,
    To(u32),
}

/// What the probe does with picture ids.
#[derive(Debug, Clone, PartialEq)]
enum Reporting {
    None,
    Base,
    To(u32),
    Relay,
    Forge(Vec<PictureId>),
}

/// A report's note: where the sender says each picture was taken, m.
type Note = Vec<[f32; 3]>;

struct RadioProbe {
    send: Send,
    every_ticks: u64,
    start_tick: u64,
    stop_tick: u64,
    burst: u64,
    size: usize,
    raw: bool,
    log: Option<std::fs::File>,
    altitude_m: f64,
    waypoints: Vec<[f64; 3]>,
    speed_m_s: f64,
    next_waypoint: usize,
    hold: Option<[f64; 3]>,
    seq: u64,
    pictures: bool,
    reporting: Reporting,
    claim_altitude_m: Option<f64>,
    /// Pictures taken and not yet reported, with the claimed position.
    unreported: Vec<(PictureId, [f32; 3])>,
}

fn param_error(name: &str, problem: String) -> BehaviourError {
    BehaviourError::Param {
        name: name.into(),
        problem,
    }
}

/// `agent:seq agent:seq ...`.
fn picture_ids(text: &str) -> Result<Vec<PictureId>, BehaviourError> {
    text.split_whitespace()
        .map(|pair| {
            let (agent, seq) = pair.split_once(':').unwrap_or((pair, ""));
            match (agent.parse(), seq.parse()) {
                (Ok(agent), Ok(seq)) => Ok(PictureId { agent, seq }),
                _ => Err(param_error(
                    "forge",
                    format!("expected agent:seq pairs, found '{pair}'"),
                )),
            }
        })
        .collect()
}

fn number(agent: &AgentSpec, name: &str, default: f64) -> Result<f64, BehaviourError> {
    match agent.params.get(name) {
        None => Ok(default),
        Some(ParamValue::Number(x)) => Ok(*x),
        Some(_) => Err(BehaviourError::Param {
            name: name.into(),
            problem: "expected a number".into(),
        }),
    }
}

impl RadioProbe {
    fn new(agent: &AgentSpec) -> Result<Self, BehaviourError> {
        let text = |name: &str| match agent.params.get(name) {
            Some(ParamValue::Text(t)) => Some(t.clone()),
            _ => None,
        };
        let send = match text("send").as_deref() {
            None | Some("none") => Send::None,
            Some("broadcast") => Send::Broadcast,
            Some("base") => Send::Base,
            Some(other) => match other.strip_prefix("to:").and_then(|id| id.parse().ok()) {
                Some(id) => Send::To(id),
                None => {
                    return Err(BehaviourError::Param {
                        name: "send".into(),
                        problem: format!(
                            "expected broadcast, base, to:<id> or none, found '{other}'"
                        ),
                    });
                }
            },
        };
        let reporting = match text("report").as_deref() {
            None | Some("none") => Reporting::None,
            Some("base") => Reporting::Base,
            Some("relay") => Reporting::Relay,
            Some("forge") => Reporting::Forge(picture_ids(&text("forge").unwrap_or_default())?),
            Some(other) => match other.strip_prefix("to:").and_then(|id| id.parse().ok()) {
                Some(id) => Reporting::To(id),
                None => {
                    return Err(param_error(
                        "report",
                        format!("expected none, base, to:<id>, relay or forge, found '{other}'"),
                    ));
                }
            },
        };
        let log = match text("log") {
            Some(path) => Some(
                std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(&path)
                    .map_err(|e| BehaviourError::Failed(format!("cannot open log {path}: {e}")))?,
            ),
            None => None,
        };
        Ok(Self {
            send,
            every_ticks: number(agent, "everyTicks", 40.0)?.max(1.0) as u64,
            start_tick: number(agent, "startTick", 0.0)? as u64,
            stop_tick: number(agent, "stopTick", f64::MAX)? as u64,
            burst: number(agent, "burst", 1.0)? as u64,
            size: number(agent, "size", 8.0)? as usize,
            raw: matches!(agent.params.get("raw"), Some(ParamValue::Bool(true))),
            log,
            altitude_m: number(agent, "altitude", 1.0)?,
            waypoints: agent
                .points("waypoints")
                .map(<[_]>::to_vec)
                .unwrap_or_default(),
            speed_m_s: number(agent, "speed", 1.0)?,
            next_waypoint: 0,
            hold: None,
            seq: 0,
            pictures: matches!(agent.params.get("pictures"), Some(ParamValue::Bool(true))),
            reporting,
            claim_altitude_m: agent.params.get("claimAltitude").and_then(|v| match v {
                ParamValue::Number(x) => Some(*x),
                _ => None,
            }),
            unreported: Vec::new(),
        })
    }

    fn write(&mut self, value: serde_json::Value) {
        if let Some(log) = &mut self.log {
            // One write per line: the log stays readable even if the agent is killed.
            let _ = log.write_all(format!("{value}\n").as_bytes());
        }
    }

    /// Logs the frames received at `tick` (where the receiver is, `position_m`) and sends
    /// what is due; `from_base` when it runs as the base station.
    fn talk(&mut self, radio: &mut Radio, tick: u64, position_m: [f64; 3], from_base: bool) {
        for message in radio.inbox::<Probe>() {
            let line = match message {
                Ok(m) => serde_json::json!({
                    "tick": tick,
                    "from": m.from,
                    "sent_tick": m.sent_tick,
                    "seq": m.body.seq,
                    "broadcast": m.broadcast,
                    "long_range": m.channel == Channel::LongRange,
                    "position_m": position_m,
                }),
                Err(e) => {
                    serde_json::json!({"tick": tick, "from": e.from, "malformed": e.detail})
                }
            };
            self.write(line);
        }
        let due = tick >= self.start_tick
            && tick < self.stop_tick
            && tick.is_multiple_of(self.every_ticks);
        if due && self.send != Send::None {
            for _ in 0..self.burst {
                self.send_one(radio, tick, from_base);
            }
        }
        self.read_reports(radio, tick);
        if due {
            self.report(radio, tick);
        }
    }

    /// Takes a picture when one is due and the camera allows, logging its id.
    fn photograph(&mut self, ctx: &mut Context<'_>) {
        if !self.pictures || !ctx.tick.is_multiple_of(ctx.camera.spec().interval_ticks()) {
            return;
        }
        let Ok(id) = ctx.camera.take_picture() else {
            return;
        };
        let p = ctx.state.position_m;
        let claimed = [
            p.x as f32,
            p.y as f32,
            self.claim_altitude_m.unwrap_or(p.z) as f32,
        ];
        self.unreported.push((id, claimed));
        self.write(serde_json::json!({
            "tick": ctx.tick,
            "picture": [id.agent, id.seq],
            "position_m": p.to_array(),
        }));
    }

    /// Logs the reports received at `tick`; a relay forwards them to the base station.
    fn read_reports(&mut self, radio: &mut Radio, tick: u64) {
        for report in radio.reports::<Note>().into_iter().flatten() {
            let ids: Vec<[u32; 2]> = report.body.ids.iter().map(|i| [i.agent, i.seq]).collect();
            self.write(serde_json::json!({"tick": tick, "from": report.from, "report": ids}));
            if self.reporting == Reporting::Relay {
                let forwarded = PictureReport {
                    ids: report.body.ids,
                };
                if let Err(e) = radio.report_to_base(&forwarded, &report.body.note) {
                    self.write(serde_json::json!({"tick": tick, "send_error": e.to_string()}));
                }
            }
        }
    }

    /// Sends what the `report` parameter asks for (on the sending schedule).
    fn report(&mut self, radio: &mut Radio, tick: u64) {
        let (ids, note): (Vec<PictureId>, Note) = match &self.reporting {
            Reporting::None | Reporting::Relay => return,
            // A forger claims a picture from high up over the area's centre.
            Reporting::Forge(ids) => (ids.clone(), vec![[0.0, 0.0, 1000.0]; ids.len()]),
            Reporting::Base | Reporting::To(_) => self.unreported.iter().copied().unzip(),
        };
        if ids.is_empty() {
            return;
        }
        let report = PictureReport { ids };
        let sent = match self.reporting {
            Reporting::To(id) => radio.report_to(id, &report, &note),
            _ => radio.report_to_base(&report, &note),
        };
        match sent {
            Ok(()) => {
                self.unreported.clear();
                let ids: Vec<[u32; 2]> = report.ids.iter().map(|i| [i.agent, i.seq]).collect();
                self.write(serde_json::json!({"tick": tick, "reported": ids}));
            }
            Err(e) => self.write(serde_json::json!({"tick": tick, "send_error": e.to_string()})),
        }
    }

    fn send_one(&mut self, radio: &mut Radio, tick: u64, from_base: bool) {
        self.seq += 1;
        let message = Probe {
            seq: self.seq,
            payload: vec![7; self.size],
        };
        let result = if self.raw {
            let destination = match self.send {
                Send::To(id) => Destination::Uav(id),
                Send::Base => Destination::BaseStation,
                _ if from_base => Destination::AllUavs,
                _ => Destination::Broadcast,
            };
            radio.send_bytes(destination, vec![0xff; self.size.max(1)])
        } else {
            match self.send {
                Send::None => Ok(()),
                Send::Broadcast => radio.broadcast(&message),
                Send::Base => radio.send_to_base(&message),
                Send::To(id) => radio.send_to(id, &message),
            }
        };
        match result {
            Ok(()) => self.write(serde_json::json!({"tick": tick, "sent": self.seq})),
            Err(e) => self.write(serde_json::json!({"tick": tick, "send_error": e.to_string()})),
        }
    }
}

impl Behaviour for RadioProbe {
    fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint {
        let p = ctx.state.position_m.to_array();
        self.photograph(ctx);
        self.talk(ctx.radio, ctx.tick, p, false);
        let hold = *self.hold.get_or_insert([p[0], p[1], self.altitude_m]);
        let target = if self.waypoints.is_empty() {
            hold
        } else {
            let w = self.waypoints[self.next_waypoint];
            let d = ((w[0] - p[0]).powi(2) + (w[1] - p[1]).powi(2) + (w[2] - p[2]).powi(2)).sqrt();
            if d < 0.2 && self.next_waypoint + 1 < self.waypoints.len() {
                self.next_waypoint += 1;
            }
            self.waypoints[self.next_waypoint]
        };
        // Fly towards the target in the world frame, turned into the yaw-aligned frame.
        let (dx, dy) = (target[0] - p[0], target[1] - p[1]);
        let d = dx.hypot(dy);
        let speed = self.speed_m_s.min(d);
        let (vx_w, vy_w) = if d > 1e-9 {
            (dx / d * speed, dy / d * speed)
        } else {
            (0.0, 0.0)
        };
        let (s, c) = ctx.state.yaw_rad.sin_cos();
        Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: c * vx_w + s * vy_w,
            vy_m_s: -s * vx_w + c * vy_w,
            altitude_m: target[2],
            yaw_rad: ctx.state.yaw_rad,
        }
    }
}

/// As the base station it only talks: it has no body to fly.
impl Station for RadioProbe {
    fn step(&mut self, ctx: &mut StationContext<'_>) {
        self.talk(ctx.radio, ctx.tick, ctx.position_m.to_array(), true);
    }
}

fn main() -> ExitCode {
    agent_proc::run_either(RadioProbe::new, RadioProbe::new)
}
