//! The window's egui panels: run control on top, the agent list on the left, the inspector
//! and manual flight on the right, the views in the middle. Every control goes through the
//! world's control channel. A replay has its timeline on top instead, and no control of the
//! run (no kill, no sticks).

use crate::camera::ViewKind;
use crate::joystick::stick;
use crate::live::Live;
use crate::render::{DEAD_COLOR, Target, uav_color};
use crate::views::View;
use egui::{Color32, RichText, Sense, Ui};
use glam::{DMat4, DQuat, DVec3};
use model::wire::{AgentStatus, BodyState, RunPhase};
use protocol::control::{AgentStatusEntry, ManualMode};

/// One view in the window, with the texture it is drawn into.
pub struct Pane {
    /// What it shows, with its cameras.
    pub view: View,
    /// Its target, once drawn.
    pub target: Option<Target>,
    /// The texture egui shows, once registered.
    pub texture: Option<egui::TextureId>,
    /// The size egui gave it in the last frame, pixels.
    pub wanted_px: (u32, u32),
    /// True when closed from its title bar.
    pub closed: bool,
}

impl Pane {
    /// A pane of `view`.
    pub fn new(view: View) -> Self {
        Self {
            view,
            target: None,
            texture: None,
            wanted_px: (640, 480),
            closed: false,
        }
    }
}

/// `c` (RGBA 0..1) as egui's colour, opaque.
fn color32(c: [f32; 4]) -> Color32 {
    Color32::from_rgb(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
    )
}

/// Text of a failure: a cause, a dead agent's name.
const FAILURE_TEXT: Color32 = Color32::from_rgb(200, 80, 80);
/// The wind's line: the blue of its arrow.
const WIND_TEXT: Color32 = Color32::from_rgb(40, 115, 240);

/// The whole window.
pub fn show(ui: &mut Ui, live: &mut Live, panes: &mut Vec<Pane>, pixels_per_point: f32) {
    egui::Panel::top("run").show(ui, |ui| run_bar(ui, live, panes));
    egui::Panel::left("agents")
        .resizable(true)
        .default_size(170.0)
        .show(ui, |ui| agent_list(ui, live));
    egui::Panel::right("inspector")
        .resizable(true)
        .default_size(290.0)
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                inspector(ui, live);
                ui.separator();
                manual_flight(ui, live);
            });
        });
    egui::CentralPanel::default().show(ui, |ui| views(ui, live, panes, pixels_per_point));
}

/// The bar on top: what the run is doing, its controls, more views, the last message.
fn run_bar(ui: &mut Ui, live: &mut Live, panes: &mut Vec<Pane>) {
    ui.horizontal_wrapped(|ui| {
        let paused = live.status.as_ref().is_some_and(|s| s.paused);
        run_state(ui, live, paused);
        ui.separator();
        if let Some(replay) = live.replay_mut() {
            timeline(ui, replay);
        } else {
            ui.add_enabled_ui(!live.ended, |ui| {
                pause_button(ui, live, paused);
                step_control(ui, live);
                pace_control(ui, live);
            });
        }
        ui.separator();
        ui.menu_button("Add view", |ui| add_view_menu(ui, live, panes));
        if let Some(m) = &live.message {
            ui.separator();
            ui.label(RichText::new(m).italics());
        }
    });
}

/// A replay's controls: play or pause, the speed, and the time to scrub.
fn timeline(ui: &mut Ui, replay: &mut crate::replay::Replay) {
    let label = if replay.clock.playing {
        "Pause"
    } else {
        "Play"
    };
    if ui.button(label).clicked() {
        if !replay.clock.playing && replay.clock.t_s >= replay.end_s() {
            replay.seek(0.0);
        }
        replay.clock.playing = !replay.clock.playing;
    }
    egui::ComboBox::from_id_salt("uavsim replay speed")
        .selected_text(format!("{}×", replay.clock.speed))
        .show_ui(ui, |ui| {
            for speed in crate::replay::SPEEDS {
                ui.selectable_value(&mut replay.clock.speed, speed, format!("{speed}×"));
            }
        });
    let mut t = replay.clock.t_s;
    let end = replay.end_s();
    ui.spacing_mut().slider_width = 360.0;
    let slider = egui::Slider::new(&mut t, 0.0..=end.max(0.0025))
        .suffix(" s")
        .fixed_decimals(1);
    if ui.add(slider).changed() {
        replay.seek(t);
    }
}

/// The run's name, phase, time, real-time factor and, where scored, coverage.
fn run_state(ui: &mut Ui, live: &Live, paused: bool) {
    ui.label(RichText::new(live.run_name()).strong());
    if live.session().is_none() {
        ui.label("replay");
    }
    let phase = live.snapshot.as_ref().and_then(|s| s.phase());
    let state = match (live.ended, phase, paused) {
        (true, Some(RunPhase::Finished), _) => "finished",
        (true, _, _) => "ended",
        (_, _, true) | (_, Some(RunPhase::Paused), _) => "paused",
        _ => "running",
    };
    ui.label(state);
    if let Some(s) = &live.snapshot {
        ui.label(format!(
            "t = {:.2} / {:.0} s   tick {}",
            s.header.sim_time_s,
            live.mission().duration_s,
            s.header.tick
        ));
    }
    ui.label(match live.rtf {
        Some(r) => format!("RTF {r:.1}"),
        None => "RTF –".to_string(),
    });
    if let Some(percent) = coverage_percent(live) {
        ui.label(format!("coverage {percent:.1} %"));
    }
    if let Some(wind) = &live.mission().wind {
        let t_s = live.snapshot.as_ref().map_or(0.0, |s| s.header.sim_time_s);
        ui.label(RichText::new(crate::wind::describe(wind, t_s)).color(WIND_TEXT));
    }
}

/// The share of all areas' cells that the base station holds, %: `None` without coverage.
fn coverage_percent(live: &Live) -> Option<f64> {
    let c = live.coverage.as_ref()?;
    let (held, total) =
        c.areas
            .iter()
            .zip(&live.scene.areas)
            .fold((0usize, 0usize), |(h, t), (a, g)| {
                let n = (0..g.len())
                    .filter(|i| protocol::control::bit(&a.held, *i))
                    .count();
                (h + n, t + g.len())
            });
    Some(100.0 * held as f64 / total.max(1) as f64)
}

/// Start when `paused`, else Pause.
fn pause_button(ui: &mut Ui, live: &mut Live, paused: bool) {
    let Some(session) = live.session() else {
        return;
    };
    if paused {
        if ui.button("Start").clicked() {
            let r = session.resume();
            live.report("resumed", r);
        }
    } else if ui.button("Pause").clicked() {
        let r = session.pause();
        live.report("paused", r);
    }
}

/// Step, and how many ticks a step is (kept in egui's memory between frames).
fn step_control(ui: &mut Ui, live: &mut Live) {
    let id = egui::Id::unique("uavsim step ticks");
    let mut ticks: u64 = ui.data(|d| d.get_temp(id)).unwrap_or(40);
    if let Some(session) = live.session()
        && ui.button("Step").clicked()
    {
        let r = session.step(ticks);
        live.report(&format!("stepping {ticks} ticks"), r);
    }
    ui.add(
        egui::DragValue::new(&mut ticks)
            .range(1..=400_000)
            .suffix(" ticks"),
    );
    ui.data_mut(|d| d.insert_temp(id, ticks));
}

/// The pace, times real time (0 as fast as it goes), sent as soon as it is changed.
fn pace_control(ui: &mut Ui, live: &mut Live) {
    ui.label("pace");
    let mut pace = live.status.as_ref().map_or(0.0, |s| s.pace);
    let response = ui.add(
        egui::DragValue::new(&mut pace)
            .range(0.0..=1000.0)
            .speed(0.05)
            .custom_formatter(|v, _| {
                if v == 0.0 {
                    "max".to_string()
                } else {
                    format!("{v:.2}×")
                }
            }),
    );
    if let (true, Some(session)) = (response.changed(), live.session()) {
        let r = session.pace(pace);
        live.report(&format!("pace {pace:.2}"), r);
    }
}

/// The "Add view" menu: a 3D or top view, or a chase view of the selected UAV.
fn add_view_menu(ui: &mut Ui, live: &Live, panes: &mut Vec<Pane>) {
    let scene = &live.scene;
    if ui.button("3D").clicked() {
        panes.push(Pane::new(View::framing(ViewKind::Orbit, scene)));
        ui.close();
    }
    if ui.button("Top").clicked() {
        panes.push(Pane::new(View::framing(ViewKind::Top, scene)));
        ui.close();
    }
    if let Some(id) = live.selected
        && ui.button(format!("Chase UAV {id}")).clicked()
    {
        panes.push(Pane::new(View::framing(ViewKind::Chase(id), scene)));
        ui.close();
    }
}

/// Every agent with its colour and status; a click selects it.
fn agent_list(ui: &mut Ui, live: &mut Live) {
    ui.heading("Agents");
    egui::ScrollArea::vertical().show(ui, |ui| {
        let entries = live
            .status
            .as_ref()
            .map(|s| s.agents.clone())
            .unwrap_or_default();
        for (slot, a) in entries.iter().enumerate() {
            ui.horizontal(|ui| {
                let alive = a.status == "alive";
                let colour = if a.base_station {
                    Color32::from_rgb(40, 50, 140)
                } else if alive {
                    color32(uav_color(slot))
                } else {
                    color32(DEAD_COLOR)
                };
                let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), Sense::hover());
                ui.painter().rect_filled(rect, 2.0, colour);
                let label = if a.base_station {
                    format!("base {}", a.id)
                } else {
                    format!("UAV {}", a.id)
                };
                let text = if alive {
                    RichText::new(label)
                } else {
                    RichText::new(format!("{label} ({})", a.status)).color(FAILURE_TEXT)
                };
                let response = ui.selectable_label(live.selected == Some(a.id), text);
                let response = match &a.cause {
                    Some(cause) => response.on_hover_text(cause),
                    None => response,
                };
                if response.clicked() {
                    live.selected = Some(a.id);
                }
                if a.manual {
                    ui.label("(by hand)");
                }
            });
        }
    });
}

/// The controller's modes by number, as the status reports them.
const MODES: [&str; 5] = [
    "manual",
    "attitude",
    "speed + climb rate",
    "speed + altitude",
    "speed + altitude + heading",
];

/// The selected agent: what it is, its state, its controller and radio, and Kill.
fn inspector(ui: &mut Ui, live: &mut Live) {
    ui.heading("Inspector");
    let Some(id) = live.selected else {
        ui.label("select an agent");
        return;
    };
    let entry = live.entry(id).cloned();
    let body = live
        .snapshot
        .as_ref()
        .and_then(|s| s.bodies.iter().find(|b| b.agent_id == id).copied());
    inspector_title(ui, id, entry.as_ref());
    egui::Grid::new("inspect")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            // A replay's states hold what the results kept: no rates, thrusts or faults.
            let full = live.session().is_some();
            if let Some(b) = &body {
                pose_rows(ui, b, full);
                estimate_row(ui, b, entry.as_ref());
                power_rows(ui, b, full);
                airframe_rows(ui, live, id);
            }
            if let Some(e) = &entry {
                control_rows(ui, e);
                radio_row(ui, e);
            }
        });
    let alive = entry.as_ref().is_some_and(|e| e.status == "alive");
    kill_button(ui, live, id, alive);
}

/// Which agent `id` is, its status and, once it failed, why.
fn inspector_title(ui: &mut Ui, id: u32, entry: Option<&AgentStatusEntry>) {
    let is_base = entry.is_some_and(|e| e.base_station);
    ui.label(
        RichText::new(if is_base {
            format!("base station {id}")
        } else {
            format!("UAV {id}")
        })
        .strong(),
    );
    if let Some(e) = entry {
        ui.label(format!("status: {}", e.status));
        if let Some(c) = &e.cause {
            ui.label(RichText::new(c).color(FAILURE_TEXT));
        }
    }
}

/// One row of the inspector's grid: `key` and its `value`.
fn grid_row(ui: &mut Ui, key: &str, value: String) {
    ui.label(key);
    ui.label(value);
    ui.end_row();
}

/// Position, velocity, attitude and, with the `full` state of a live run, body rates.
fn pose_rows(ui: &mut Ui, b: &BodyState, full: bool) {
    let [x, y, z, w] = b.world_from_body_xyzw;
    let (yaw_rad, pitch_rad, roll_rad) = DQuat::from_xyzw(x, y, z, w)
        .normalize()
        .to_euler(glam::EulerRot::ZYX);
    let p = b.position_m;
    let v = DVec3::from_array(b.vel_in_world_m_s);
    grid_row(
        ui,
        "position",
        format!("{:.2}, {:.2}, {:.2} m", p[0], p[1], p[2]),
    );
    grid_row(
        ui,
        "velocity",
        format!(
            "{:.2}, {:.2}, {:.2} m/s  ({:.2})",
            v.x,
            v.y,
            v.z,
            v.length()
        ),
    );
    grid_row(
        ui,
        "attitude",
        format!(
            "roll {:.1}°  pitch {:.1}°  heading {:.1}°",
            roll_rad.to_degrees(),
            pitch_rad.to_degrees(),
            shown_heading_deg(yaw_rad)
        ),
    );
    let r = b.rate_in_body_rad_s;
    grid_row(
        ui,
        "body rates",
        if full {
            format!("{:.2}, {:.2}, {:.2} rad/s", r[0], r[1], r[2])
        } else {
            NOT_IN_RESULTS.to_string()
        },
    );
}

/// What a replay shows for what the results do not keep.
const NOT_IN_RESULTS: &str = "– (not in the results)";

/// The heading of `yaw_rad`, as shown to one decimal: 359.97 reads as 0.0, not 360.0.
fn shown_heading_deg(yaw_rad: f64) -> f64 {
    let heading_deg = model::frames::heading_deg_from_yaw(yaw_rad);
    if heading_deg >= 359.95 {
        0.0
    } else {
        heading_deg
    }
}

/// With sensors other than `ideal`: where the UAV believes it is (its state estimate, as
/// its last command said) and how far that is from where it is.
fn estimate_row(ui: &mut Ui, b: &BodyState, entry: Option<&AgentStatusEntry>) {
    if let Some(e) = entry.and_then(|e| e.estimate_m) {
        let off_m = (DVec3::from_array(e) - DVec3::from_array(b.position_m)).length();
        grid_row(
            ui,
            "estimate",
            format!(
                "{:.2}, {:.2}, {:.2} m  (off by {off_m:.2} m)",
                e[0], e[1], e[2]
            ),
        );
    }
}

/// Motor thrusts (with the `full` state of a live run), battery and, while there are any,
/// faults.
fn power_rows(ui: &mut Ui, b: &BodyState, full: bool) {
    let t = b.motor_thrust_n;
    grid_row(
        ui,
        "motors",
        if full {
            format!("{:.3} {:.3} {:.3} {:.3} N", t[0], t[1], t[2], t[3])
        } else {
            NOT_IN_RESULTS.to_string()
        },
    );
    grid_row(
        ui,
        "battery",
        format!("{:.1} %", f64::from(b.battery_fraction) * 100.0),
    );
    if b.faults != 0 {
        grid_row(ui, "faults", fault_names(b.faults).join(", "));
    }
}

/// The faults set in `faults` ([`model::wire::fault_bits`]), in words.
fn fault_names(faults: u32) -> Vec<&'static str> {
    use model::wire::fault_bits;
    [
        (fault_bits::PROPELLER, "motor failed"),
        (fault_bits::BATTERY_DRAIN, "battery drain"),
        (fault_bits::BATTERY_EMPTY, "battery empty"),
    ]
    .into_iter()
    .filter(|(bit, _)| faults & bit != 0)
    .map(|(_, name)| name)
    .collect()
}

/// The airframe and behaviour the mission gives UAV `id`.
fn airframe_rows(ui: &mut Ui, live: &Live, id: u32) {
    if let Some(a) = live.mission().agents.iter().find(|a| a.id == id) {
        grid_row(
            ui,
            "airframe",
            format!("{} (arm {:.3} m)", a.model, a.airframe.arm_m),
        );
        grid_row(ui, "behaviour", a.behaviour.clone());
    }
}

/// The controller's mode and setpoint, while the agent sends them.
fn control_rows(ui: &mut Ui, e: &AgentStatusEntry) {
    if let (Some(m), Some(s)) = (e.mode, e.setpoint) {
        ui.label("mode");
        ui.label(MODES.get(m as usize).copied().unwrap_or("?"));
        ui.end_row();
        grid_row(
            ui,
            "setpoint",
            format!("{:.2} {:.2} {:.2} {:.2}", s[0], s[1], s[2], s[3]),
        );
    }
}

/// The agent's radio counters, once it has any.
fn radio_row(ui: &mut Ui, e: &AgentStatusEntry) {
    if let Some(r) = &e.radio {
        grid_row(
            ui,
            "radio",
            format!(
                "sent {}  delivered {}  received {}\nlost: range {}  loss {}  dead {}\n\
                 refused: size {}  rate {}",
                r.sent,
                r.delivered,
                r.received,
                r.lost_out_of_range,
                r.lost_loss_draw,
                r.lost_receiver_dead,
                r.refused_over_size,
                r.refused_over_rate
            ),
        );
        // The logDistance model's causes, when it counts any.
        let physical = [
            r.lost_below_sensitivity,
            r.lost_blocked,
            r.lost_faded,
            r.lost_collided,
            r.lost_queue_overflow,
            r.lost_channel_access,
        ];
        if physical.iter().any(|n| *n > 0) {
            grid_row(
                ui,
                "air",
                format!(
                    "weak {}  blocked {}  faded {}\ncollided {}  queue {}  busy {}",
                    physical[0], physical[1], physical[2], physical[3], physical[4], physical[5]
                ),
            );
        }
    }
}

/// Kill, for an `alive` agent of a run that goes on; a UAV flown by hand is let go first.
fn kill_button(ui: &mut Ui, live: &mut Live, id: u32, alive: bool) {
    if live.session().is_none() {
        return;
    }
    ui.add_enabled_ui(alive && !live.ended, |ui| {
        if ui
            .button(RichText::new("Kill").color(Color32::from_rgb(220, 70, 70)))
            .on_hover_text("the agent dies with cause manual")
            .clicked()
        {
            if live.manual.flying == Some(id) {
                live.manual.flying = None;
            }
            if let Some(session) = live.session() {
                let r = session.kill(id);
                live.report(&format!("killed {id}"), r);
            }
        }
    });
}

/// Taking the selected UAV over, its mode and the on-screen sticks.
fn manual_flight(ui: &mut Ui, live: &mut Live) {
    ui.heading("Fly by hand");
    let Some(id) = live.selected else {
        return;
    };
    if live.session().is_none() {
        ui.label("a replay: read-only");
        return;
    }
    let is_uav = live.mission().agents.iter().any(|a| a.id == id);
    let alive = live.entry(id).is_some_and(|e| e.status == "alive");
    if !is_uav {
        ui.label("select a UAV");
        return;
    }
    ui.horizontal(|ui| {
        ui.radio_value(&mut live.manual.mode, ManualMode::Attitude, "attitude");
        ui.radio_value(&mut live.manual.mode, ManualMode::Manual, "manual");
    });
    ui.horizontal(|ui| match live.manual.flying {
        Some(flying) => {
            if ui.button(format!("Release UAV {flying}")).clicked() {
                live.release();
            }
        }
        None => {
            if ui
                .add_enabled(
                    alive && !live.ended,
                    egui::Button::new(format!("Take control of UAV {id}")),
                )
                .clicked()
            {
                live.take_control(id);
            }
        }
    });
    ui.horizontal(|ui| {
        stick(ui, "throttle / yaw", 110.0, &mut live.manual.left);
        stick(ui, "pitch / roll", 110.0, &mut live.manual.right);
    });
    match (&live.manual.pad, &live.manual.gamepads.problem) {
        (Some(name), _) => ui.label(format!("gamepad: {name}")),
        (None, Some(p)) => ui.label(format!("no gamepad support: {p}")),
        (None, None) => ui.label("no gamepad connected"),
    };
    ui.label(
        RichText::new(
            "Centred sticks hold level at hover thrust (attitude) or hover thrust with no torque \
             (manual). Releasing hands the UAV back to its behaviour.",
        )
        .small(),
    );
}

/// The open panes in a grid of two columns, each with its title bar.
fn views(ui: &mut Ui, live: &mut Live, panes: &mut Vec<Pane>, pixels_per_point: f32) {
    panes.retain(|p| !p.closed);
    if panes.is_empty() {
        ui.label("no view open: Add view");
        return;
    }
    let available = ui.available_size();
    let columns = if panes.len() == 1 { 1 } else { 2 };
    let rows = panes.len().div_ceil(columns);
    let cell = egui::vec2(
        available.x / columns as f32 - 6.0,
        available.y / rows as f32 - 26.0,
    );
    let bodies = live
        .snapshot
        .as_ref()
        .map(|s| s.bodies.clone())
        .unwrap_or_default();
    egui::Grid::new("views")
        .spacing(egui::vec2(6.0, 2.0))
        .show(ui, |ui| {
            for (k, pane) in panes.iter_mut().enumerate() {
                ui.vertical(|ui| {
                    ui.horizontal(|ui| {
                        ui.label(RichText::new(pane.view.title()).strong());
                        if ui
                            .small_button("×")
                            .on_hover_text("close this view")
                            .clicked()
                        {
                            pane.closed = true;
                        }
                    });
                    pane.wanted_px = (
                        (cell.x * pixels_per_point).max(16.0) as u32,
                        (cell.y * pixels_per_point).max(16.0) as u32,
                    );
                    let Some(texture) = pane.texture else {
                        ui.allocate_exact_size(cell, Sense::hover());
                        return;
                    };
                    let image = egui::Image::new(egui::load::SizedTexture::new(texture, cell))
                        .sense(Sense::click_and_drag());
                    let response = ui.add(image);
                    steer(ui, &response, pane, live, &bodies);
                });
                if (k + 1) % columns == 0 {
                    ui.end_row();
                }
            }
        });
}

/// Mouse on a view: drag rotates (orbit) or pans (top), right-drag pans, the wheel zooms, a
/// click selects the nearest UAV; labels name the UAVs.
fn steer(
    ui: &Ui,
    response: &egui::Response,
    pane: &mut Pane,
    live: &mut Live,
    bodies: &[BodyState],
) {
    let view = &mut pane.view;
    move_camera(ui, response, view);
    let rect = response.rect;
    let aspect = f64::from(rect.width()) / f64::from(rect.height().max(1.0));
    let Some(clip) = view.clip_from_world(&live.scene, bodies, aspect) else {
        return;
    };
    if let Some(id) = label_uavs(ui, response, clip, bodies) {
        live.selected = Some(id);
    }
}

/// Drags and the wheel on `response` move `view`'s cameras.
fn move_camera(ui: &Ui, response: &egui::Response, view: &mut View) {
    let height_px = f64::from(response.rect.height());
    let d = response.drag_delta();
    match view.kind {
        ViewKind::Orbit => {
            if response.dragged_by(egui::PointerButton::Primary) {
                view.orbit.rotate(f64::from(d.x), f64::from(d.y));
            }
            if response.dragged_by(egui::PointerButton::Secondary) {
                view.orbit.pan(f64::from(d.x), f64::from(d.y), height_px);
            }
        }
        ViewKind::Top => {
            if response.dragged() {
                view.top.pan(f64::from(d.x), f64::from(d.y), height_px);
            }
        }
        ViewKind::Chase(_) => {}
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            let factor = (-f64::from(scroll) * 0.002).exp();
            view.orbit.zoom(factor);
            view.top.zoom(factor);
        }
    }
}

/// Where `position_m` lies in `rect` as `clip` sees it; `None` behind the camera.
fn to_screen(clip: DMat4, rect: egui::Rect, position_m: DVec3) -> Option<egui::Pos2> {
    let c = clip * position_m.extend(1.0);
    (c.w > 0.0).then(|| {
        let n = c.truncate() / c.w;
        egui::pos2(
            rect.left() + (n.x as f32 + 1.0) / 2.0 * rect.width(),
            rect.top() + (1.0 - n.y as f32) / 2.0 * rect.height(),
        )
    })
}

/// Writes each UAV's id beside it in the view `response` shows through `clip`; returns the
/// UAV clicked on (the nearest within 20 points of the click), if any.
fn label_uavs(
    ui: &Ui,
    response: &egui::Response,
    clip: DMat4,
    bodies: &[BodyState],
) -> Option<u32> {
    let rect = response.rect;
    let painter = ui.painter_at(rect);
    let mut nearest: Option<(f32, u32)> = None;
    let click = response
        .clicked()
        .then(|| response.interact_pointer_pos())
        .flatten();
    for b in bodies {
        let Some(s) = to_screen(clip, rect, DVec3::from_array(b.position_m)) else {
            continue;
        };
        if !rect.contains(s) {
            continue;
        }
        let dead = b.status() != AgentStatus::Alive;
        painter.text(
            s + egui::vec2(8.0, -8.0),
            egui::Align2::LEFT_BOTTOM,
            b.agent_id.to_string(),
            egui::FontId::proportional(12.0),
            if dead {
                Color32::from_rgb(200, 60, 60)
            } else {
                Color32::BLACK
            },
        );
        if let Some(c) = click {
            let dist = (c - s).length();
            if dist < 20.0 && nearest.is_none_or(|(d, _)| dist < d) {
                nearest = Some((dist, b.agent_id));
            }
        }
    }
    nearest.map(|(_, id)| id)
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::wire::fault_bits;

    #[test]
    fn faults_are_named_in_bit_order() {
        assert!(fault_names(0).is_empty());
        assert_eq!(fault_names(fault_bits::BATTERY_DRAIN), ["battery drain"]);
        assert_eq!(
            fault_names(fault_bits::PROPELLER | fault_bits::BATTERY_EMPTY),
            ["motor failed", "battery empty"]
        );
    }

    #[test]
    fn a_heading_just_short_of_north_reads_as_north() {
        // Yaw 90.03° (CCW from east) is heading 359.97° (clockwise from north).
        assert_eq!(shown_heading_deg(90.03f64.to_radians()), 0.0);
        assert!((shown_heading_deg(0.0) - 90.0).abs() < 1e-9);
        assert!((shown_heading_deg(90.1f64.to_radians()) - 359.9).abs() < 1e-9);
    }
}
