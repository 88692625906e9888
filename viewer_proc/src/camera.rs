//! The three views' cameras, in the world frame (ENU, z up): an orbit camera around a target,
//! a top view looking straight down with north up, and a chase view behind one UAV.
//! Matrices map to wgpu's clip space (depth 0..1).

use glam::dcamera::rh::proj::directx as proj;
use glam::dcamera::rh::view::look_at_mat4;
use glam::{DMat4, DQuat, DVec2, DVec3};

/// Which view a pane or a screenshot shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewKind {
    /// The 3D scene with the orbit camera.
    Orbit,
    /// From above, north up, orthographic.
    Top,
    /// Behind and above the UAV with this agent id, looking where it heads.
    Chase(u32),
}

impl ViewKind {
    /// `3d`, `top` or `agent:ID`.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "3d" => Ok(Self::Orbit),
            "top" => Ok(Self::Top),
            _ => text
                .strip_prefix("agent:")
                .and_then(|id| id.parse().ok())
                .map(Self::Chase)
                .ok_or_else(|| format!("expected a view of 3d, top or agent:ID, found '{text}'")),
        }
    }
}

/// Field of view of the perspective views, vertical, rad.
const FOV_Y_RAD: f64 = 0.9;

/// An orbit camera: drag to rotate, wheel to zoom, right-drag to pan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at, m.
    pub target_m: DVec3,
    /// Distance from the target, m.
    pub distance_m: f64,
    /// Azimuth of the eye around the target, rad counter-clockwise from east.
    pub azimuth_rad: f64,
    /// Elevation of the eye above the target's horizon, rad.
    pub elevation_rad: f64,
}

impl OrbitCamera {
    /// Looking at `centre` from the south-west and above, far enough to see a square of `side`.
    pub fn framing(centre: DVec3, side: f64) -> Self {
        Self {
            target_m: centre,
            // The square's half-diagonal within the vertical field of view, with a margin.
            distance_m: side * 1.6 + 5.0,
            azimuth_rad: -2.2,
            elevation_rad: 0.6,
        }
    }

    /// The eye's position, m.
    pub fn eye_m(&self) -> DVec3 {
        let (se, ce) = self.elevation_rad.sin_cos();
        let (sa, ca) = self.azimuth_rad.sin_cos();
        self.target_m + DVec3::new(ce * ca, ce * sa, se) * self.distance_m
    }

    /// Turns the eye by a drag of (`dx`, `dy`) points.
    pub fn rotate(&mut self, dx: f64, dy: f64) {
        self.azimuth_rad -= dx * 0.008;
        self.elevation_rad = (self.elevation_rad + dy * 0.008).clamp(0.05, 1.55);
    }

    /// Zooms by `factor` (below 1 comes closer).
    pub fn zoom(&mut self, factor: f64) {
        self.distance_m = (self.distance_m * factor).clamp(0.5, 1.0e5);
    }

    /// Moves the target by a drag of (`dx`, `dy`) points in a view `height_px` tall.
    pub fn pan(&mut self, dx: f64, dy: f64, height_px: f64) {
        let per_point = 2.0 * self.distance_m * (FOV_Y_RAD / 2.0).tan() / height_px.max(1.0);
        let forward = (self.target_m - self.eye_m())
            .truncate()
            .normalize_or_zero();
        let right = DVec2::new(forward.y, -forward.x);
        let shift = -right * dx * per_point + forward * dy * per_point;
        self.target_m += shift.extend(0.0);
    }

    /// Clip from world for a view of `aspect` (width / height).
    pub fn clip_from_world(&self, aspect: f64) -> DMat4 {
        let eye = self.eye_m();
        let near = (self.distance_m * 0.01).max(0.05);
        let far = self.distance_m * 20.0 + 1000.0;
        proj::perspective(FOV_Y_RAD, aspect, near, far) * look_at_mat4(eye, self.target_m, DVec3::Z)
    }
}

/// The top view: orthographic, north up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopCamera {
    /// The point at the centre of the view, m.
    pub centre_m: DVec2,
    /// Ground shown along the view's shorter side, m.
    pub span_m: f64,
}

impl TopCamera {
    /// The whole of a square of `side` around `centre`, with a margin.
    pub fn framing(centre: DVec3, side: f64) -> Self {
        Self {
            centre_m: centre.truncate(),
            span_m: side * 1.15,
        }
    }

    /// Width and height of the ground shown in a view of `aspect`, m.
    pub fn shown_m(&self, aspect: f64) -> (f64, f64) {
        if aspect >= 1.0 {
            (self.span_m * aspect, self.span_m)
        } else {
            (self.span_m, self.span_m / aspect)
        }
    }

    /// Clip from world for a view of `aspect`.
    pub fn clip_from_world(&self, aspect: f64) -> DMat4 {
        let (w, h) = self.shown_m(aspect);
        let eye = self.centre_m.extend(5000.0);
        proj::orthographic(-w / 2.0, w / 2.0, -h / 2.0, h / 2.0, 1.0, 10000.0)
            * look_at_mat4(eye, self.centre_m.extend(0.0), DVec3::Y)
    }

    /// The pixel (x right, y down) at which ground point `p` appears in a view of
    /// `width` × `height` pixels.
    pub fn pixel_of(&self, p: DVec2, width: u32, height: u32) -> (f64, f64) {
        let (w, h) = self.shown_m(f64::from(width) / f64::from(height.max(1)));
        let x = (p.x - (self.centre_m.x - w / 2.0)) / w * f64::from(width);
        let y = ((self.centre_m.y + h / 2.0) - p.y) / h * f64::from(height);
        (x, y)
    }

    /// Zooms by `factor` about the centre.
    pub fn zoom(&mut self, factor: f64) {
        self.span_m = (self.span_m * factor).clamp(1.0, 1.0e5);
    }

    /// Moves by a drag of (`dx`, `dy`) points in a view `height_px` tall.
    pub fn pan(&mut self, dx: f64, dy: f64, height_px: f64) {
        let per_point = self.span_m / height_px.max(1.0);
        self.centre_m += DVec2::new(-dx, dy) * per_point;
    }
}

/// Clip from world behind the UAV at `position_m` with orientation `world_from_body`, at a
/// distance of `back_m`, for a view of `aspect`.
pub fn chase_clip_from_world(
    position_m: DVec3,
    world_from_body: DQuat,
    back_m: f64,
    aspect: f64,
) -> DMat4 {
    let forward = (world_from_body * DVec3::X)
        .truncate()
        .normalize_or(DVec2::X);
    let eye = position_m - forward.extend(0.0) * back_m + DVec3::Z * back_m * 0.45;
    let target = position_m + forward.extend(0.0) * back_m;
    proj::perspective(FOV_Y_RAD, aspect, (back_m * 0.05).max(0.01), 5000.0)
        * look_at_mat4(eye, target, DVec3::Z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn to_ndc(m: DMat4, p: DVec3) -> DVec3 {
        let c = m * p.extend(1.0);
        c.truncate() / c.w
    }

    #[test]
    fn views_parse_and_refuse() {
        assert_eq!(ViewKind::parse("3d"), Ok(ViewKind::Orbit));
        assert_eq!(ViewKind::parse("top"), Ok(ViewKind::Top));
        assert_eq!(ViewKind::parse("agent:7"), Ok(ViewKind::Chase(7)));
        assert!(ViewKind::parse("agent:x").unwrap_err().contains("agent:ID"));
    }

    #[test]
    fn the_top_view_puts_north_up_and_east_right_and_agrees_with_pixel_of() {
        let top = TopCamera {
            centre_m: DVec2::new(10.0, 5.0),
            span_m: 20.0,
        };
        let m = top.clip_from_world(2.0);
        let east = to_ndc(m, DVec3::new(30.0, 5.0, 0.0));
        assert!((east.x - 1.0).abs() < 1e-9 && east.y.abs() < 1e-9, "{east}");
        let north = to_ndc(m, DVec3::new(10.0, 15.0, 3.0));
        assert!((north.y - 1.0).abs() < 1e-9, "{north}");
        assert!((0.0..=1.0).contains(&north.z));
        let (x, y) = top.pixel_of(DVec2::new(30.0, 15.0), 800, 400);
        assert!((x - 800.0).abs() < 1e-9 && y.abs() < 1e-9);
        let (x, y) = top.pixel_of(DVec2::new(10.0, 5.0), 800, 400);
        assert!((x - 400.0).abs() < 1e-9 && (y - 200.0).abs() < 1e-9);
    }

    #[test]
    fn the_orbit_camera_sees_its_target_at_the_centre_and_keeps_above_the_horizon() {
        let mut cam = OrbitCamera::framing(DVec3::new(5.0, 5.0, 0.0), 50.0);
        let c = to_ndc(cam.clip_from_world(1.5), cam.target_m);
        assert!(c.x.abs() < 1e-9 && c.y.abs() < 1e-9 && (0.0..1.0).contains(&c.z));
        cam.rotate(0.0, -1.0e6);
        assert!(cam.eye_m().z > cam.target_m.z);
        let before = cam.target_m;
        cam.pan(100.0, 0.0, 500.0);
        assert!((cam.target_m - before).length() > 0.0);
        assert!(
            (cam.target_m.z - before.z).abs() < 1e-12,
            "panning stays level"
        );
    }

    #[test]
    fn the_chase_view_looks_where_the_uav_heads() {
        let north = DQuat::from_rotation_z(core::f64::consts::FRAC_PI_2);
        let m = chase_clip_from_world(DVec3::ZERO, north, 3.0, 1.0);
        let ahead = to_ndc(m, DVec3::new(0.0, 10.0, 0.0));
        assert!(
            ahead.x.abs() < 1e-9 && (0.0..1.0).contains(&ahead.z),
            "{ahead}"
        );
        let behind = m * DVec3::new(0.0, -10.0, 0.0).extend(1.0);
        assert!(behind.w < 0.0, "behind the eye");
    }
}
