//! A flock member: heartbeats, membership, pictures and their upload, following the
//! formation, and — when it is the lowest live id — leading.

use super::Params;
use super::knowledge::Knowledge;
use super::messages::{FlockMessage, Heartbeat, Lead, Picture, ReportNote};
use super::plan::{Formation, Lane, next_lane};
use crate::behaviour::{Context, log_line};
use crate::behaviours::velocity_towards;
use crate::behaviours::{due, step_ticks};
use crate::control::Setpoint;
use glam::DVec3;
use model::camera::PictureReport;
use model::coverage::AreaGrid;
use std::collections::{BTreeMap, BTreeSet};

/// A member is lagging when farther than this from its place; the centre then slows, m.
const LAG_M: f64 = 4.0;
/// How fast the centre moves while members lag, as a fraction of the speed.
const LAG_SLOWDOWN: f64 = 0.3;
/// The formation spans at most this fraction of the short range, so that every member hears
/// every other.
const RANGE_MARGIN: f64 = 0.8;
/// Speed at which a member steers away from one at zero distance, m/s.
const SEPARATION_SPEED_M_S: f64 = 2.0;
/// Pictures repeated in each heartbeat (a lost heartbeat then loses nothing).
const HEARTBEAT_PICTURES: usize = 2;

/// The leader's own state; any member can take it over from the last lead it heard.
#[derive(Debug, Clone)]
struct Leading {
    area: usize,
    centre: [f64; 2],
    lane: Option<Lane>,
    /// The centre reached the lane's start and flies along it.
    on_lane: bool,
    done: bool,
    /// The members when the lane was planned: a change replans.
    planned_for: Vec<u32>,
}

/// One UAV of the flock.
pub struct Member {
    params: Params,
    id: u32,
    knowledge: Knowledge,
    /// Members heard: id → (tick last heard, position).
    heard: BTreeMap<u32, (u64, [f64; 3])>,
    failed: BTreeSet<u32>,
    /// Failures whose cells are written off once the recovery delay has passed: (id, tick).
    pending_write_offs: Vec<(u32, u64)>,
    /// Pictures not yet acknowledged, with the tick they were last sent.
    backlog: Vec<(Picture, Option<u64>)>,
    recent: Vec<Picture>,
    acknowledged: usize,
    leading: Option<Leading>,
    /// The last plan heard from the leader (or made, when leading), and when.
    lead: Option<(u64, u32, Lead)>,
    start: [f64; 2],
    /// The first tick this member led at, after the gathering time.
    led_from: Option<u64>,
    yaw_rad: f64,
    half_footprint_m: f64,
    spacing_m: f64,
    short_range_m: f64,
    first_tick: u64,
    /// The tick of the last step, and the ticks this step spans (`behaviourRate`).
    last_tick: Option<u64>,
    step_ticks: u64,
}

impl Member {
    /// A member at its start.
    pub fn new(params: Params, ctx: &Context<'_>) -> Self {
        let camera = *ctx.camera.spec();
        let grids: Vec<AreaGrid> = AreaGrid::all(ctx.areas, camera.cell_size_m);
        let half_footprint_m = camera.half_footprint_m(params.altitude_m);
        Self {
            params,
            id: ctx.agent.id,
            knowledge: Knowledge::new(grids, camera),
            heard: BTreeMap::new(),
            failed: BTreeSet::new(),
            pending_write_offs: Vec::new(),
            backlog: Vec::new(),
            recent: Vec::new(),
            acknowledged: 0,
            leading: None,
            lead: None,
            start: [ctx.state.position_m.x, ctx.state.position_m.y],
            led_from: None,
            yaw_rad: ctx.state.yaw_rad,
            half_footprint_m,
            spacing_m: 2.0 * half_footprint_m * (1.0 - params.overlap),
            short_range_m: ctx.radio.params().short_range_m,
            first_tick: ctx.tick,
            last_tick: None,
            step_ticks: 1,
        }
    }

    /// Live members, this one included, sorted by id.
    fn alive(&self, tick: u64) -> Vec<u32> {
        let mut alive: Vec<u32> = self
            .heard
            .iter()
            .filter(|(id, (last, _))| {
                !self.failed.contains(id)
                    && tick.saturating_sub(*last) <= self.params.heartbeat_timeout_ticks
            })
            .map(|(id, _)| *id)
            .collect();
        alive.push(self.id);
        alive.sort_unstable();
        alive.dedup();
        alive
    }

    fn read_inbox(&mut self, ctx: &mut Context<'_>) {
        for message in ctx.radio.inbox::<FlockMessage>().into_iter().flatten() {
            match message.body {
                FlockMessage::Heartbeat(h) => {
                    // A member taken for failed that is heard again (it was out of range) is
                    // back; the cells written off for it stay needed until the base holds them.
                    self.failed.remove(&message.from);
                    self.pending_write_offs
                        .retain(|(id, _)| *id != message.from);
                    self.heard
                        .insert(message.from, (ctx.tick, h.position_m.map(f64::from)));
                    for p in &h.pictures {
                        self.knowledge.swept(message.from, p);
                    }
                    if let Some(lead) = h.lead {
                        // The lowest id that leads is the leader.
                        let take = match &self.lead {
                            Some((_, by, _)) => message.from <= *by || self.failed.contains(by),
                            None => true,
                        };
                        if take {
                            self.lead = Some((ctx.tick, message.from, lead));
                        }
                    }
                }
                FlockMessage::Ack { ids } => {
                    let knowledge = &mut self.knowledge;
                    let mut acknowledged = 0;
                    self.backlog.retain(|(p, _)| {
                        let acked = ids.contains(&p.id);
                        if acked {
                            knowledge.held(p);
                            acknowledged += 1;
                        }
                        !acked
                    });
                    self.acknowledged += acknowledged;
                }
                FlockMessage::Confirmed {
                    area,
                    first_cell,
                    bits,
                } => {
                    self.knowledge
                        .confirm(area as usize, first_cell as usize, &bits);
                }
            }
        }
    }

    /// Members not heard for the timeout have failed; their cells are written off later.
    fn update_membership(&mut self, tick: u64) {
        let timeout = self.params.heartbeat_timeout_ticks;
        let newly: Vec<u32> = self
            .heard
            .iter()
            .filter(|(id, (last, _))| {
                !self.failed.contains(id) && tick.saturating_sub(*last) > timeout
            })
            .map(|(id, _)| *id)
            .collect();
        for id in newly {
            self.failed.insert(id);
            self.pending_write_offs.push((id, tick));
        }
        let delay = self.params.recovery_delay_ticks;
        let recovery = self.params.recovery;
        let due: Vec<u32> = self
            .pending_write_offs
            .iter()
            .filter(|(_, at)| tick >= at + delay)
            .map(|(id, _)| *id)
            .collect();
        self.pending_write_offs.retain(|(_, at)| tick < at + delay);
        if recovery {
            for id in due {
                self.knowledge.write_off(id);
            }
        }
    }

    /// A picture on every multiple of the camera's interval, when the camera allows (it
    /// refuses below its minimum altitude).
    fn take_picture(&mut self, ctx: &mut Context<'_>) {
        if !due(
            ctx.tick,
            ctx.camera.spec().interval_ticks(),
            self.step_ticks,
        ) {
            return;
        }
        let Ok(id) = ctx.camera.take_picture() else {
            return;
        };
        let p = ctx.state.position_m;
        let picture = Picture {
            id,
            tick: ctx.tick,
            position_m: [p.x as f32, p.y as f32, p.z as f32],
        };
        self.knowledge.swept(self.id, &picture);
        // Only pictures of ground the base station lacks are worth the link.
        if self.knowledge.adds_to_base(&picture) {
            self.backlog.push((picture, None));
        }
        self.recent.push(picture);
        if self.recent.len() > HEARTBEAT_PICTURES {
            self.recent.remove(0);
        }
    }

    fn upload(&mut self, ctx: &mut Context<'_>) {
        let since = ctx.tick - self.first_tick;
        if !due(since, self.params.upload_ticks, self.step_ticks) || !ctx.radio.has_base_station() {
            return;
        }
        // Pictures of ground the base station already holds are not worth the link.
        let knowledge = &self.knowledge;
        self.backlog.retain(|(p, _)| knowledge.adds_to_base(p));
        let retry = self.params.retry_ticks;
        let tick = ctx.tick;
        let batch: Vec<usize> = self
            .backlog
            .iter()
            .enumerate()
            .filter(|(_, (_, sent))| sent.is_none_or(|s| tick >= s + retry))
            .take(self.params.upload_batch)
            .map(|(i, _)| i)
            .collect();
        if batch.is_empty() {
            return;
        }
        // The world scores the ids; the positions tell the base station what it holds.
        let report = PictureReport {
            ids: batch.iter().map(|i| self.backlog[*i].0.id).collect(),
        };
        let note: ReportNote = batch
            .iter()
            .map(|i| self.backlog[*i].0.position_m)
            .collect();
        if ctx.radio.report_to_base(&report, &note).is_ok() {
            for i in batch {
                self.backlog[i].1 = Some(tick);
            }
        }
    }

    fn heartbeat(&mut self, ctx: &mut Context<'_>, lead: Option<Lead>) {
        let since = ctx.tick - self.first_tick;
        if !due(since, self.params.heartbeat_ticks, self.step_ticks) {
            return;
        }
        let p = ctx.state.position_m;
        let heartbeat = Heartbeat {
            position_m: [p.x as f32, p.y as f32, p.z as f32],
            pictures: self.recent.clone(),
            lead,
        };
        // A refused heartbeat (over the rate limit) is simply sent at the next period.
        let _ = ctx.radio.broadcast(&FlockMessage::Heartbeat(heartbeat));
    }

    fn formation(&self, members: usize) -> Formation {
        // Closer than the cameras would like when the radio's range demands it.
        let in_range = RANGE_MARGIN * self.short_range_m / (members.max(2) - 1) as f64;
        Formation {
            members,
            spacing_m: self.spacing_m.min(in_range),
            half_footprint_m: self.half_footprint_m,
        }
    }

    /// Where `member` belongs under `lead`, m (x, y).
    fn place(&self, lead: &Lead, member: u32) -> Option<[f64; 2]> {
        let rank = lead.members.iter().position(|m| *m == member)?;
        let grid = self.knowledge.grids.get(lead.area as usize)?;
        let offset = self.formation(lead.members.len()).offset_m(rank);
        Some([
            f64::from(lead.centre_m[0]) + offset * grid.across[0],
            f64::from(lead.centre_m[1]) + offset * grid.across[1],
        ])
    }

    /// The leader's step: plan lanes over the needed cells and move the flock's centre.
    fn lead_step(&mut self, ctx: &Context<'_>, alive: &[u32]) -> Lead {
        // The flock's centre moves by the time this step spans, at any behaviour rate.
        let dt = self.step_ticks as f64 * model::TICK_S;
        let gathering = ctx.tick < self.first_tick + self.params.gather_ticks;
        let everyone_up = alive.iter().all(|m| {
            let z = if *m == self.id {
                ctx.state.position_m.z
            } else {
                self.heard.get(m).map_or(0.0, |h| h.1[2])
            };
            z >= self.params.altitude_m - 1.0
        });
        let mut leading = self.leading.take().unwrap_or_else(|| {
            // Taking over: carry on from the last plan heard, else from where the flock is.
            let centre = match &self.lead {
                Some((_, _, lead)) => [f64::from(lead.centre_m[0]), f64::from(lead.centre_m[1])],
                None => {
                    let n = alive.len() as f64;
                    let (sx, sy) = alive.iter().fold((0.0, 0.0), |(sx, sy), m| {
                        let p = if *m == self.id {
                            [ctx.state.position_m.x, ctx.state.position_m.y, 0.0]
                        } else {
                            self.heard.get(m).map_or([0.0; 3], |h| h.1)
                        };
                        (sx + p[0], sy + p[1])
                    });
                    [sx / n, sy / n]
                }
            };
            Leading {
                area: self.lead.as_ref().map_or(0, |(_, _, l)| l.area as usize),
                centre,
                lane: None,
                on_lane: false,
                done: false,
                planned_for: Vec::new(),
            }
        });
        if leading.planned_for != alive {
            leading.lane = None;
            leading.on_lane = false;
            leading.planned_for = alive.to_vec();
        }
        if !gathering && everyone_up {
            self.advance(&mut leading, ctx, alive, dt);
        }
        let lead = Lead {
            members: alive.to_vec(),
            centre_m: [leading.centre[0] as f32, leading.centre[1] as f32],
            area: leading
                .area
                .min(self.knowledge.grids.len().saturating_sub(1)) as u32,
            done: leading.done,
        };
        self.leading = Some(leading);
        lead
    }

    fn advance(&mut self, leading: &mut Leading, ctx: &Context<'_>, alive: &[u32], dt: f64) {
        let areas = self.knowledge.grids.len();
        if leading.lane.is_none() {
            leading.done = true;
            // The first area with needed cells, from the current one on, then from the start
            // (recovery may reopen an earlier area).
            for a in (leading.area..areas).chain(0..leading.area.min(areas)) {
                let needed = self.knowledge.needed_cells(a);
                let grid = &self.knowledge.grids[a];
                let (u, v) = grid.to_area(leading.centre[0], leading.centre[1]);
                if let Some(lane) = next_lane(grid, &needed, &self.formation(alive.len()), u, v) {
                    leading.area = a;
                    leading.lane = Some(lane);
                    leading.on_lane = false;
                    leading.done = false;
                    break;
                }
            }
        }
        let Some(lane) = leading.lane else { return };
        let grid = &self.knowledge.grids[leading.area];
        let (u, v) = grid.to_area(leading.centre[0], leading.centre[1]);
        let on_lane = leading.on_lane;
        let (target_u, target_v) = if on_lane {
            (lane.u, lane.v_to)
        } else {
            (lane.u, lane.v_from)
        };
        let lagging = alive.iter().any(|m| {
            let here = if *m == self.id {
                Some([ctx.state.position_m.x, ctx.state.position_m.y])
            } else {
                self.heard.get(m).map(|h| [h.1[0], h.1[1]])
            };
            let lead = Lead {
                members: alive.to_vec(),
                centre_m: [leading.centre[0] as f32, leading.centre[1] as f32],
                area: leading.area as u32,
                done: false,
            };
            match (here, self.place(&lead, *m)) {
                (Some(h), Some(p)) => (h[0] - p[0]).hypot(h[1] - p[1]) > LAG_M,
                _ => false,
            }
        });
        let speed = if lagging {
            self.params.speed_m_s * LAG_SLOWDOWN
        } else {
            self.params.speed_m_s
        };
        let (du, dv) = (target_u - u, target_v - v);
        let d = du.hypot(dv);
        let step = speed * dt;
        let (nu, nv) = if d <= step {
            (target_u, target_v)
        } else {
            (u + du / d * step, v + dv / d * step)
        };
        let (x, y) = grid.to_world(nu, nv);
        leading.centre = [x, y];
        if d <= step {
            if on_lane {
                // End of the lane: plan the next with what the flock has swept meanwhile.
                leading.lane = None;
            }
            leading.on_lane = !on_lane;
        }
    }

    /// Velocity away from every member heard nearer than the separation, in the yaw frame,
    /// m/s: stronger the nearer it is.
    fn separation(&self, ctx: &Context<'_>) -> glam::DVec2 {
        let here = ctx.state.position_m;
        let sep = self.params.separation_m;
        let mut away = glam::DVec2::ZERO;
        for (id, (_, p)) in &self.heard {
            if self.failed.contains(id) {
                continue;
            }
            let d = DVec3::from_array(*p) - here;
            let distance = d.length();
            if distance < sep && distance > 1e-6 {
                let push = SEPARATION_SPEED_M_S * (sep - distance) / sep;
                away -= d.truncate().normalize_or_zero() * push;
            }
        }
        glam::DVec2::from_angle(-ctx.state.yaw_rad).rotate(away)
    }

    /// One tick of a member.
    pub fn step(&mut self, ctx: &mut Context<'_>) -> Setpoint {
        self.step_ticks = step_ticks(self.last_tick, ctx.tick);
        self.last_tick = Some(ctx.tick);
        self.read_inbox(ctx);
        self.update_membership(ctx.tick);
        self.take_picture(ctx);
        let alive = self.alive(ctx.tick);
        let leader = alive[0];
        let lead = if leader == self.id {
            if self.led_from.is_none() && ctx.tick >= self.first_tick + self.params.gather_ticks {
                self.led_from = Some(ctx.tick);
            }
            let lead = self.lead_step(ctx, &alive);
            self.lead = Some((ctx.tick, self.id, lead.clone()));
            Some(lead)
        } else {
            self.leading = None;
            None
        };
        self.heartbeat(ctx, lead);
        self.upload(ctx);

        let here = ctx.state.position_m;
        let target_xy = self
            .lead
            .as_ref()
            .filter(|(_, by, _)| !self.failed.contains(by))
            .and_then(|(_, _, lead)| self.place(lead, self.id))
            .unwrap_or(self.start);
        let target = DVec3::new(target_xy[0], target_xy[1], self.params.altitude_m);
        // Below altitude, climb in place first: the formation forms in the air.
        let climbing = here.z < self.params.altitude_m - 1.0;
        let v = if climbing {
            velocity_towards(
                here,
                DVec3::new(here.x, here.y, 0.0),
                ctx.state.yaw_rad,
                0.0,
            )
        } else {
            velocity_towards(here, target, ctx.state.yaw_rad, 1.5 * self.params.speed_m_s)
                + self.separation(ctx)
        };
        Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: v.x,
            vy_m_s: v.y,
            altitude_m: self.params.altitude_m,
            yaw_rad: self.yaw_rad,
        }
    }

    /// Logs what this member did.
    pub fn finish(&self, ctx: &Context<'_>) {
        let confirmed: Vec<String> = (0..self.knowledge.grids.len())
            .map(|a| format!("{:.1} %", 100.0 * self.knowledge.confirmed_fraction(a)))
            .collect();
        let led = self.led_from.map_or(String::new(), |t| {
            format!("; led from {:.1} s", model::sim_time_s(t))
        });
        log_line(&format!(
            "uavsim flock {}: {} pictures taken, {} acknowledged, {} not delivered; failed members seen: {:?}; \
             the base station said it holds {}{led}",
            self.id,
            ctx.camera.pictures_taken(),
            self.acknowledged,
            self.backlog.len(),
            self.failed,
            confirmed.join(", "),
        ));
    }
}
