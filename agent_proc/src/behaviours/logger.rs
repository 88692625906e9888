//! `logger`: the default base-station behaviour. It logs the first frame from each agent and
//! aggregates what it receives; at the end of the run it prints the tally.

use super::{Builtin, Create};
use crate::behaviour::{Station, StationContext, log_line};
use std::collections::BTreeMap;

pub(super) const BUILTIN: Builtin = Builtin {
    name: "logger",
    doc: "base station: log the first frame from each agent, count everything received",
    needs_base_station: false,
    params: &[],
    create: Create::Station(|_| Ok(Box::new(Logger::default()))),
};

/// What the base station heard from one agent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Heard {
    /// Frames received.
    pub frames: u64,
    /// Bytes received.
    pub bytes: u64,
    /// Tick of the first frame.
    pub first_tick: u64,
    /// Tick of the last frame.
    pub last_tick: u64,
}

/// Logs and aggregates frames by sender.
#[derive(Debug, Clone, Default)]
pub struct Logger {
    heard: BTreeMap<u32, Heard>,
}

impl Logger {
    /// What was heard so far, by sender id.
    pub fn heard(&self) -> &BTreeMap<u32, Heard> {
        &self.heard
    }
}

impl Station for Logger {
    fn step(&mut self, ctx: &mut StationContext<'_>) {
        for frame in ctx.radio.frames() {
            let entry = self.heard.entry(frame.from).or_insert_with(|| {
                log_line(&format!(
                    "uavsim base station {}: first frame from agent {} at {:.3} s",
                    ctx.agent.id, frame.from, ctx.sim_time_s
                ));
                Heard {
                    first_tick: ctx.tick,
                    ..Default::default()
                }
            });
            entry.frames += 1;
            entry.bytes += frame.bytes.len() as u64;
            entry.last_tick = ctx.tick;
        }
    }

    fn finish(&mut self, ctx: &mut StationContext<'_>) {
        let mut table = format!(
            "uavsim base station {}: received from {} agent(s)",
            ctx.agent.id,
            self.heard.len()
        );
        for (id, h) in &self.heard {
            table += &format!(
                "\n  agent {id}: {} frames, {} bytes, {:.3} s to {:.3} s",
                h.frames,
                h.bytes,
                model::sim_time_s(h.first_tick),
                model::sim_time_s(h.last_tick)
            );
        }
        // One write, so that the table stays in one piece beside other agents' logs.
        log_line(&table);
    }
}
