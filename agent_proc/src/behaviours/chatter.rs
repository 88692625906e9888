//! `chatter`: the radio demonstration. A UAV flies its waypoints (or hovers) and broadcasts
//! its position every `period`; every `reportEvery` broadcasts it also reports to the base
//! station. The base station answers every `answerEvery`-th report of each UAV.

use super::{Builtin, Create, velocity_towards};
use crate::behaviour::{
    Behaviour, BehaviourError, Context, Station, StationContext, log_line, number_param,
};
use crate::control::Setpoint;
use glam::DVec3;
use model::mission::{AgentSpec, ParamKind, ParamSpec};
use serde::{Deserialize, Serialize};

pub(super) const BUILTIN: Builtin = Builtin {
    name: "chatter",
    doc: "fly waypoints or hover and broadcast the position; the base station answers",
    needs_base_station: false,
    params: &[
        ParamSpec {
            name: "altitude",
            kind: ParamKind::PositiveNumber,
            default: Some("1.0"),
            doc: "hover altitude when there are no waypoints, m",
        },
        ParamSpec {
            name: "waypoints",
            kind: ParamKind::Points,
            default: Some(""),
            doc: "points to fly in a loop, 'x y z, ...' in metres (optional)",
        },
        ParamSpec {
            name: "speed",
            kind: ParamKind::PositiveNumber,
            default: Some("1.0"),
            doc: "horizontal speed between waypoints, m/s",
        },
        ParamSpec {
            name: "period",
            kind: ParamKind::PositiveNumber,
            default: Some("0.1"),
            doc: "time between two position broadcasts, s (rounded to whole ticks)",
        },
        ParamSpec {
            name: "reportEvery",
            kind: ParamKind::PositiveNumber,
            default: Some("5"),
            doc: "every this many broadcasts, also report to the base station",
        },
        ParamSpec {
            name: "answerEvery",
            kind: ParamKind::PositiveNumber,
            default: Some("2"),
            doc: "the base station answers every this many reports of a UAV",
        },
        ParamSpec {
            name: "json",
            kind: ParamKind::Bool,
            // Optional without a default, so that missions that do not set it keep their
            // resolved parameters (and results) as they were.
            default: Some(""),
            doc: "true: speak JSON, as Python agents do, instead of postcard (optional, false): {\"Position\": {\"position_m\": [x, y, z]}}, {\"Ack\": {\"reports\": n}}",
        },
    ],
    create: Create::Both {
        uav: |agent| Ok(Box::new(Chatter::new(agent)?)),
        station: |agent| Ok(Box::new(ChatterStation::new(agent)?)),
    },
};

/// What chatter agents say.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ChatterMessage {
    /// Where the sender is, m.
    Position {
        /// Position, world frame, m.
        position_m: [f64; 3],
    },
    /// The base station's answer: how many reports it has from the receiver.
    Ack {
        /// Reports received from the receiver so far.
        reports: u64,
    },
}

/// Frames heard per sender, sorted by id. Every UAV hears every other one every period, in
/// the same order each time: the slot after the last hit is tried first, so a tick of
/// broadcasts costs one compare per frame instead of a tree search (a `BTreeMap` here was
/// the largest single cost of the radio benchmark at 100 UAVs).
#[derive(Debug, Clone, Default)]
struct Tally {
    entries: Vec<(u32, u64)>,
    hint: usize,
}

impl Tally {
    /// The count of `id`, inserted at zero when new.
    fn count(&mut self, id: u32) -> &mut u64 {
        let at = match self.entries.get(self.hint) {
            Some((hinted, _)) if *hinted == id => self.hint,
            _ => match self.entries.binary_search_by_key(&id, |(k, _)| *k) {
                Ok(at) => at,
                Err(at) => {
                    self.entries.insert(at, (id, 0));
                    at
                }
            },
        };
        self.hint = at + 1;
        &mut self.entries[at].1
    }
}

/// "Every n" parameter `name` of `agent`, a whole number of at least 1.
fn every(agent: &AgentSpec, name: &str) -> Result<u64, BehaviourError> {
    number_param(agent, name).map(|v| v.round().max(1.0) as u64)
}

/// "id: count, ..." of a tally, or `none` when it is empty.
fn listed(tally: &Tally, none: &str) -> String {
    if tally.entries.is_empty() {
        return none.to_string();
    }
    let entries: Vec<String> = tally
        .entries
        .iter()
        .map(|(id, n)| format!("{id}: {n}"))
        .collect();
    entries.join(", ")
}

/// The chatter behaviour of a UAV.
#[derive(Debug, Clone)]
pub struct Chatter {
    altitude_m: f64,
    waypoints: Vec<DVec3>,
    speed_m_s: f64,
    period_ticks: u64,
    report_every: u64,
    next: usize,
    hold: Option<(DVec3, f64)>,
    broadcasts: u64,
    /// Positions heard, by sender.
    heard: Tally,
    acks: u64,
    refused: u64,
    /// Messages in JSON rather than postcard.
    json: bool,
    /// The tick of the last step (`behaviourRate`).
    last_tick: Option<u64>,
}

/// Sends `message` to `destination` in the encoding the agent speaks.
fn send(
    radio: &mut crate::Radio,
    json: bool,
    to: Option<u32>,
    message: &ChatterMessage,
) -> Result<(), crate::SendError> {
    match (json, to) {
        (false, None) => radio.broadcast(message),
        (true, None) => radio.broadcast_json(message),
        (false, Some(id)) => radio.send_to(id, message),
        (true, Some(id)) => radio.send_to_json(id, message),
    }
}

/// This tick's messages in the encoding the agent speaks; frames that are not chatter are
/// skipped (and counted as malformed).
fn received(radio: &mut crate::Radio, json: bool) -> Vec<crate::Message<ChatterMessage>> {
    if json {
        radio.inbox_json().into_iter().flatten().collect()
    } else {
        radio.inbox().into_iter().flatten().collect()
    }
}

impl Chatter {
    /// A chatter behaviour from the UAV's parameters.
    pub fn new(agent: &AgentSpec) -> Result<Self, BehaviourError> {
        Ok(Self {
            altitude_m: number_param(agent, "altitude")?,
            waypoints: agent
                .points("waypoints")
                .map(|p| p.iter().map(|w| DVec3::from_array(*w)).collect())
                .unwrap_or_default(),
            speed_m_s: number_param(agent, "speed")?,
            period_ticks: model::ticks_in(number_param(agent, "period")?).max(1),
            report_every: every(agent, "reportEvery")?,
            next: 0,
            hold: None,
            broadcasts: 0,
            heard: Tally::default(),
            acks: 0,
            refused: 0,
            json: agent.flag("json").unwrap_or(false),
            last_tick: None,
        })
    }
}

impl Chatter {
    /// Counts a message heard.
    fn hear(&mut self, message: &crate::Message<ChatterMessage>) {
        match message.body {
            ChatterMessage::Position { .. } => *self.heard.count(message.from) += 1,
            ChatterMessage::Ack { .. } => self.acks += 1,
        }
    }
}

impl Behaviour for Chatter {
    fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint {
        if self.json {
            for message in received(ctx.radio, true) {
                self.hear(&message);
            }
        } else {
            // Decoded as the iterator reaches them: no list a tick on the busy postcard path.
            for message in ctx.radio.messages::<ChatterMessage>().flatten() {
                self.hear(&message);
            }
        }
        let step = super::step_ticks(self.last_tick, ctx.tick);
        self.last_tick = Some(ctx.tick);
        if super::due(ctx.tick, self.period_ticks, step) {
            let position = ChatterMessage::Position {
                position_m: ctx.state.position_m.to_array(),
            };
            self.broadcasts += 1;
            if send(ctx.radio, self.json, None, &position).is_err() {
                self.refused += 1;
            }
            if ctx.radio.has_base_station()
                && self.broadcasts.is_multiple_of(self.report_every)
                && if self.json {
                    ctx.radio.send_to_base_json(&position)
                } else {
                    ctx.radio.send_to_base(&position)
                }
                .is_err()
            {
                self.refused += 1;
            }
        }
        let (hold, yaw) = *self.hold.get_or_insert((
            DVec3::new(
                ctx.state.position_m.x,
                ctx.state.position_m.y,
                self.altitude_m,
            ),
            ctx.state.yaw_rad,
        ));
        let target = if self.waypoints.is_empty() {
            hold
        } else {
            if (self.waypoints[self.next] - ctx.state.position_m).length() < 0.3 {
                self.next = (self.next + 1) % self.waypoints.len();
            }
            self.waypoints[self.next]
        };
        let v = velocity_towards(
            ctx.state.position_m,
            target,
            ctx.state.yaw_rad,
            self.speed_m_s,
        );
        Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: v.x,
            vy_m_s: v.y,
            altitude_m: target.z,
            yaw_rad: yaw,
        }
    }

    fn finish(&mut self, ctx: &mut Context<'_>) {
        log_line(&format!(
            "uavsim chatter {}: {} broadcasts, {} answers from the base station, {} refused sends; heard {}",
            ctx.agent.id,
            self.broadcasts,
            self.acks,
            self.refused,
            listed(&self.heard, "nobody")
        ));
    }
}

/// The chatter behaviour of the base station: it answers every `answerEvery`-th report of
/// each UAV.
#[derive(Debug, Clone)]
pub struct ChatterStation {
    answer_every: u64,
    /// Reports received, by sender.
    reports: Tally,
    refused: u64,
    /// Messages in JSON rather than postcard.
    json: bool,
}

impl ChatterStation {
    /// A chatter base station from its parameters.
    pub fn new(agent: &AgentSpec) -> Result<Self, BehaviourError> {
        Ok(Self {
            answer_every: every(agent, "answerEvery")?,
            reports: Tally::default(),
            refused: 0,
            json: agent.flag("json").unwrap_or(false),
        })
    }
}

impl Station for ChatterStation {
    fn step(&mut self, ctx: &mut StationContext<'_>) {
        for message in received(ctx.radio, self.json) {
            if let ChatterMessage::Position { .. } = message.body {
                let reports = self.reports.count(message.from);
                *reports += 1;
                if reports.is_multiple_of(self.answer_every) {
                    let ack = ChatterMessage::Ack { reports: *reports };
                    if send(ctx.radio, self.json, Some(message.from), &ack).is_err() {
                        self.refused += 1;
                    }
                }
            }
        }
    }

    fn finish(&mut self, ctx: &mut StationContext<'_>) {
        log_line(&format!(
            "uavsim chatter base station {}: reports {}; {} answers refused",
            ctx.agent.id,
            listed(&self.reports, "none"),
            self.refused
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::Tally;

    #[test]
    fn tally_counts_by_id_in_any_order_and_stays_sorted() {
        let mut t = Tally::default();
        for round in 0..3 {
            for id in [5, 2, 9, 2] {
                *t.count(id) += 1;
            }
            // Senders heard in the same order as the round before hit the hint.
            assert_eq!(t.entries.len(), 3, "round {round}");
        }
        *t.count(1) += 10;
        assert_eq!(t.entries, vec![(1, 10), (2, 6), (5, 3), (9, 3)]);
    }
}
