//! The window's egui panels: run control on top, the agent list on the left, the inspector
//! and manual flight on the right, the views in the middle. Every control goes through the
//! world's control channel.

use crate::camera::ViewKind;
use crate::joystick::stick;
use crate::live::Live;
use crate::render::{DEAD_COLOR, Target, uav_color};
use crate::views::View;
use egui::{Color32, RichText, Sense, Ui};
use glam::{DQuat, DVec3};
use protocol::control::ManualMode;
use protocol::wire::{AgentStatus, RunPhase};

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

fn color32(c: [f32; 4]) -> Color32 {
    Color32::from_rgb(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
    )
}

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

fn run_bar(ui: &mut Ui, live: &mut Live, panes: &mut Vec<Pane>) {
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new(&live.session.run).strong());
        let phase = live.snapshot.as_ref().and_then(|s| s.phase());
        let paused = live.status.as_ref().is_some_and(|s| s.paused);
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
                s.header.sim_time_s, live.session.mission.duration_s, s.header.tick
            ));
        }
        ui.label(match live.rtf {
            Some(r) => format!("RTF {r:.1}"),
            None => "RTF –".to_string(),
        });
        if let Some(c) = &live.coverage {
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
            ui.label(format!(
                "coverage {:.1} %",
                100.0 * held as f64 / total.max(1) as f64
            ));
        }
        ui.separator();
        ui.add_enabled_ui(!live.ended, |ui| {
            if paused {
                if ui.button("Start").clicked() {
                    let r = live.session.resume();
                    live.report("resumed", r);
                }
            } else if ui.button("Pause").clicked() {
                let r = live.session.pause();
                live.report("paused", r);
            }
            let id = egui::Id::unique("uavsim step ticks");
            let mut ticks: u64 = ui.data(|d| d.get_temp(id)).unwrap_or(40);
            if ui.button("Step").clicked() {
                let r = live.session.step(ticks);
                live.report(&format!("stepping {ticks} ticks"), r);
            }
            ui.add(
                egui::DragValue::new(&mut ticks)
                    .range(1..=400_000)
                    .suffix(" ticks"),
            );
            ui.data_mut(|d| d.insert_temp(id, ticks));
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
            if response.changed() {
                let r = live.session.pace(pace);
                live.report(&format!("pace {pace:.2}"), r);
            }
        });
        ui.separator();
        ui.menu_button("Add view", |ui| {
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
        });
        if let Some(m) = &live.message {
            ui.separator();
            ui.label(RichText::new(m).italics());
        }
    });
}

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
                    RichText::new(format!("{label} ({})", a.status))
                        .color(Color32::from_rgb(200, 80, 80))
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

const MODES: [&str; 5] = [
    "manual",
    "attitude",
    "speed + climb rate",
    "speed + altitude",
    "speed + altitude + heading",
];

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
    let is_base = entry.as_ref().is_some_and(|e| e.base_station);
    ui.label(
        RichText::new(if is_base {
            format!("base station {id}")
        } else {
            format!("UAV {id}")
        })
        .strong(),
    );
    if let Some(e) = &entry {
        ui.label(format!("status: {}", e.status));
        if let Some(c) = &e.cause {
            ui.label(RichText::new(c).color(Color32::from_rgb(200, 80, 80)));
        }
    }
    egui::Grid::new("inspect").num_columns(2).striped(true).show(ui, |ui| {
        if let Some(b) = body {
            let [x, y, z, w] = b.world_from_body_xyzw;
            let (yaw, pitch, roll) = DQuat::from_xyzw(x, y, z, w)
                .normalize()
                .to_euler(glam::EulerRot::ZYX);
            let p = b.position_m;
            let v = DVec3::from_array(b.vel_in_world_m_s);
            let row = |ui: &mut Ui, k: &str, v: String| {
                ui.label(k);
                ui.label(v);
                ui.end_row();
            };
            row(ui, "position", format!("{:.2}, {:.2}, {:.2} m", p[0], p[1], p[2]));
            row(ui, "velocity", format!("{:.2}, {:.2}, {:.2} m/s  ({:.2})", v.x, v.y, v.z, v.length()));
            row(
                ui,
                "attitude",
                format!(
                    "roll {:.1}°  pitch {:.1}°  heading {:.1}°",
                    roll.to_degrees(),
                    pitch.to_degrees(),
                    // Shown to one decimal: 359.97 reads as 0.0, not 360.0.
                    {
                        let h = protocol::frames::heading_deg_from_yaw(yaw);
                        if h >= 359.95 { 0.0 } else { h }
                    }
                ),
            );
            let r = b.rate_in_body_rad_s;
            row(ui, "body rates", format!("{:.2}, {:.2}, {:.2} rad/s", r[0], r[1], r[2]));
            let t = b.motor_thrust_n;
            row(ui, "motors", format!("{:.3} {:.3} {:.3} {:.3} N", t[0], t[1], t[2], t[3]));
            row(ui, "battery", format!("{:.1} %", f64::from(b.battery_fraction) * 100.0));
            if b.faults != 0 {
                let mut f = Vec::new();
                if b.faults & protocol::wire::fault_bits::PROPELLER != 0 {
                    f.push("motor failed");
                }
                if b.faults & protocol::wire::fault_bits::BATTERY_DRAIN != 0 {
                    f.push("battery drain");
                }
                if b.faults & protocol::wire::fault_bits::BATTERY_EMPTY != 0 {
                    f.push("battery empty");
                }
                row(ui, "faults", f.join(", "));
            }
            if let Some(i) = live.session.mission.agents.iter().position(|a| a.id == id) {
                let a = &live.session.mission.agents[i];
                row(ui, "airframe", format!("{} (arm {:.3} m)", a.model, a.airframe.arm_m));
                row(ui, "behaviour", a.behaviour.clone());
            }
        }
        if let Some(e) = &entry {
            if let (Some(m), Some(s)) = (e.mode, e.setpoint) {
                ui.label("mode");
                ui.label(MODES.get(m as usize).copied().unwrap_or("?"));
                ui.end_row();
                ui.label("setpoint");
                ui.label(format!("{:.2} {:.2} {:.2} {:.2}", s[0], s[1], s[2], s[3]));
                ui.end_row();
            }
            if let Some(r) = &e.radio {
                ui.label("radio");
                ui.label(format!(
                    "sent {}  delivered {}  received {}\nlost: range {}  loss {}  dead {}\nrefused: size {}  rate {}",
                    r.sent,
                    r.delivered,
                    r.received,
                    r.lost_out_of_range,
                    r.lost_loss_draw,
                    r.lost_receiver_dead,
                    r.refused_over_size,
                    r.refused_over_rate
                ));
                ui.end_row();
            }
        }
    });
    let alive = entry.as_ref().is_some_and(|e| e.status == "alive");
    ui.add_enabled_ui(alive && !live.ended, |ui| {
        if ui
            .button(RichText::new("Kill").color(Color32::from_rgb(220, 70, 70)))
            .on_hover_text("the agent dies with cause manual")
            .clicked()
        {
            if live.manual.flying == Some(id) {
                live.manual.flying = None;
            }
            let r = live.session.kill(id);
            live.report(&format!("killed {id}"), r);
        }
    });
}

fn manual_flight(ui: &mut Ui, live: &mut Live) {
    ui.heading("Fly by hand");
    let Some(id) = live.selected else {
        return;
    };
    let is_uav = live.session.mission.agents.iter().any(|a| a.id == id);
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
    bodies: &[protocol::wire::BodyState],
) {
    let rect = response.rect;
    let d = response.drag_delta();
    let view = &mut pane.view;
    match view.kind {
        ViewKind::Orbit => {
            if response.dragged_by(egui::PointerButton::Primary) {
                view.orbit.rotate(f64::from(d.x), f64::from(d.y));
            }
            if response.dragged_by(egui::PointerButton::Secondary) {
                view.orbit
                    .pan(f64::from(d.x), f64::from(d.y), f64::from(rect.height()));
            }
        }
        ViewKind::Top => {
            if response.dragged() {
                view.top
                    .pan(f64::from(d.x), f64::from(d.y), f64::from(rect.height()));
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
    let aspect = f64::from(rect.width()) / f64::from(rect.height().max(1.0));
    let Some(clip) = view.clip_from_world(&live.scene, bodies, aspect) else {
        return;
    };
    let to_screen = |p: DVec3| {
        let c = clip * p.extend(1.0);
        (c.w > 0.0).then(|| {
            let n = c.truncate() / c.w;
            egui::pos2(
                rect.left() + (n.x as f32 + 1.0) / 2.0 * rect.width(),
                rect.top() + (1.0 - n.y as f32) / 2.0 * rect.height(),
            )
        })
    };
    let painter = ui.painter_at(rect);
    let mut nearest: Option<(f32, u32)> = None;
    let click = response
        .clicked()
        .then(|| response.interact_pointer_pos())
        .flatten();
    for b in bodies {
        let Some(s) = to_screen(DVec3::from_array(b.position_m)) else {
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
    if let Some((_, id)) = nearest {
        live.selected = Some(id);
    }
}
