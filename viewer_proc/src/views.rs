//! A view as a pane or a screenshot shows it: its kind and its cameras' state.

use crate::camera::{OrbitCamera, TopCamera, ViewKind, chase_clip_from_world};
use crate::render::SKY_COLOR;
use crate::scene::Scene;
use glam::{DMat4, DQuat, DVec3};
use model::wire::BodyState;

/// One view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// What it shows.
    pub kind: ViewKind,
    /// The orbit camera (used by [`ViewKind::Orbit`]).
    pub orbit: OrbitCamera,
    /// The top camera (used by [`ViewKind::Top`]).
    pub top: TopCamera,
}

impl View {
    /// A view of `kind` framing the whole of `scene`.
    pub fn framing(kind: ViewKind, scene: &Scene) -> Self {
        let (centre, side) = scene.extent();
        Self {
            kind,
            orbit: OrbitCamera::framing(centre, side),
            top: TopCamera::framing(centre, side),
        }
    }

    /// Clip from world for a target of `aspect`; `None` for a chase view of a UAV that is
    /// not in `bodies`.
    pub fn clip_from_world(
        &self,
        scene: &Scene,
        bodies: &[BodyState],
        aspect: f64,
    ) -> Option<DMat4> {
        match self.kind {
            ViewKind::Orbit => Some(self.orbit.clip_from_world(aspect)),
            ViewKind::Top => Some(self.top.clip_from_world(aspect)),
            ViewKind::Chase(id) => {
                let slot = bodies.iter().position(|b| b.agent_id == id)?;
                let b = &bodies[slot];
                let [x, y, z, w] = b.world_from_body_xyzw;
                let back = scene.uav_scale(slot) * 8.0;
                Some(chase_clip_from_world(
                    DVec3::from_array(b.position_m),
                    DQuat::from_xyzw(x, y, z, w).normalize(),
                    back,
                    aspect,
                ))
            }
        }
    }

    /// What the view is cleared to: sky for perspective views, ground-like for the top view.
    pub fn clear_color(&self) -> [f64; 3] {
        match self.kind {
            ViewKind::Top => [0.62, 0.68, 0.58],
            _ => SKY_COLOR,
        }
    }

    /// A title for the pane.
    pub fn title(&self) -> String {
        match self.kind {
            ViewKind::Orbit => "3D".to_string(),
            ViewKind::Top => "top".to_string(),
            ViewKind::Chase(id) => format!("chase UAV {id}"),
        }
    }
}
