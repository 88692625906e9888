//! Flying a UAV by hand: two on-screen sticks (left: throttle and yaw, right: pitch and roll),
//! or a gamepad through gilrs (the same layout; feature `gamepad`, which builds against
//! libudev). Centred sticks mean level flight at hover thrust; the sticks spring back when
//! let go.

use egui::{Color32, Pos2, Sense, Stroke, Ui, Vec2};

/// The axes a person gives, each −1..1, sticks centred at 0.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sticks {
    /// Left stick, right positive: yaw (positive turns left, counter-clockwise).
    pub yaw: f32,
    /// Left stick, up positive: more thrust than hover.
    pub throttle: f32,
    /// Right stick, right positive: roll right.
    pub roll: f32,
    /// Right stick, up positive: pitch nose down (fly forward).
    pub pitch: f32,
}

impl Sticks {
    /// The axes of the control request (roll, pitch, yaw −1..1, throttle 0..1), with the
    /// throttle stick centred on `hover_thrust` (the fraction of full thrust that hovers).
    pub fn axes(&self, hover_thrust: f32) -> [f32; 4] {
        let t = self.throttle.clamp(-1.0, 1.0);
        let hover = hover_thrust.clamp(0.05, 0.95);
        let throttle = if t >= 0.0 {
            hover + t * (1.0 - hover)
        } else {
            hover + t * hover
        };
        // Stick left is yaw left (counter-clockwise), which is positive in the FLU frame.
        [
            self.roll.clamp(-1.0, 1.0),
            self.pitch.clamp(-1.0, 1.0),
            -self.yaw.clamp(-1.0, 1.0),
            throttle,
        ]
    }

    /// True when every stick is centred.
    pub fn centred(&self) -> bool {
        [self.yaw, self.throttle, self.roll, self.pitch]
            .iter()
            .all(|a| a.abs() < 0.02)
    }
}

/// Draws one on-screen stick of `size` points; while dragged its knob follows the pointer
/// and `value` (x right, y up, each −1..1) with it; let go, it springs back to the centre.
pub fn stick(ui: &mut Ui, id: &str, size: f32, value: &mut (f32, f32)) -> egui::Response {
    let (rect, response) = ui.allocate_exact_size(Vec2::splat(size), Sense::drag());
    let centre = rect.center();
    let radius = size / 2.0 - 4.0;
    if response.dragged() {
        if let Some(p) = response.interact_pointer_pos() {
            let d = (p - centre) / radius;
            let d = if d.length() > 1.0 { d.normalized() } else { d };
            *value = (d.x, -d.y);
        }
    } else {
        *value = (0.0, 0.0);
    }
    let painter = ui.painter_at(rect);
    painter.circle(
        centre,
        radius,
        Color32::from_gray(40),
        Stroke::new(1.5, Color32::from_gray(140)),
    );
    painter.line_segment(
        [
            centre - Vec2::new(radius, 0.0),
            centre + Vec2::new(radius, 0.0),
        ],
        Stroke::new(1.0, Color32::from_gray(80)),
    );
    painter.line_segment(
        [
            centre - Vec2::new(0.0, radius),
            centre + Vec2::new(0.0, radius),
        ],
        Stroke::new(1.0, Color32::from_gray(80)),
    );
    let knob = Pos2::new(centre.x + value.0 * radius, centre.y - value.1 * radius);
    painter.circle_filled(knob, size * 0.12, Color32::from_rgb(250, 220, 60));
    painter.text(
        rect.left_top() + Vec2::new(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        id,
        egui::FontId::proportional(11.0),
        Color32::from_gray(200),
    );
    response
}

/// Gamepads through gilrs, when the system has them.
pub struct Gamepads {
    #[cfg(feature = "gamepad")]
    gilrs: Option<gilrs::Gilrs>,
    /// Why there are none, when gilrs could not start (or was not built in).
    pub problem: Option<String>,
}

impl Default for Gamepads {
    fn default() -> Self {
        Self::new()
    }
}

impl Gamepads {
    /// Without the `gamepad` feature: the on-screen sticks only.
    #[cfg(not(feature = "gamepad"))]
    pub fn new() -> Self {
        Self {
            problem: Some(
                "built without the gamepad feature (cargo ... --features gamepad)".into(),
            ),
        }
    }

    /// Without the `gamepad` feature there is never a gamepad.
    #[cfg(not(feature = "gamepad"))]
    pub fn poll(&mut self) -> Option<(String, Sticks)> {
        None
    }

    /// Starts gilrs; without gamepad support the viewer works with the on-screen sticks.
    #[cfg(feature = "gamepad")]
    pub fn new() -> Self {
        match gilrs::Gilrs::new() {
            Ok(g) => Self {
                gilrs: Some(g),
                problem: None,
            },
            Err(e) => Self {
                gilrs: None,
                problem: Some(e.to_string()),
            },
        }
    }

    /// The first connected gamepad's name and sticks, after handling pending events.
    #[cfg(feature = "gamepad")]
    pub fn poll(&mut self) -> Option<(String, Sticks)> {
        let g = self.gilrs.as_mut()?;
        while g.next_event().is_some() {}
        let (_, pad) = g.gamepads().find(|(_, p)| p.is_connected())?;
        let dead = |v: f32| if v.abs() < 0.08 { 0.0 } else { v };
        Some((
            pad.name().to_string(),
            Sticks {
                yaw: dead(pad.value(gilrs::Axis::LeftStickX)),
                throttle: dead(pad.value(gilrs::Axis::LeftStickY)),
                roll: dead(pad.value(gilrs::Axis::RightStickX)),
                pitch: dead(pad.value(gilrs::Axis::RightStickY)),
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centred_sticks_hover_and_full_sticks_reach_the_limits() {
        let centred = Sticks::default();
        assert!(centred.centred());
        assert_eq!(centred.axes(0.4), [0.0, 0.0, 0.0, 0.4]);
        let full = Sticks {
            yaw: 1.0,
            throttle: 1.0,
            roll: -1.0,
            pitch: 1.0,
        };
        assert_eq!(full.axes(0.4), [-1.0, 1.0, -1.0, 1.0]);
        let down = Sticks {
            throttle: -1.0,
            ..Default::default()
        };
        assert_eq!(down.axes(0.4)[3], 0.0);
    }
}
