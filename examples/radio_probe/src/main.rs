//! A user agent that exercises the radio: it sends on a schedule and logs every frame it
//! receives (and every send the radio refused) as JSON lines, for experiments and for the
//! workspace's end-to-end tests. It runs on a UAV (hovering, or flying `waypoints`) or as the
//! base station.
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

use agent_proc::{Behaviour, BehaviourError, Context, Radio, Setpoint, Station, StationContext};
use protocol::mission::{AgentSpec, ParamValue};
use protocol::radio::{Channel, Destination};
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
