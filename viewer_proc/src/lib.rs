//! The viewer: its own process, never part of the lockstep. It attaches to a running
//! simulation as a read-only observer of the world's state and a client of the control
//! channel, draws the scene with wgpu (3D orbit, top and chase views, several at once),
//! shows panels with egui (agents, inspector, run control), flies a UAV by hand (on-screen
//! stick or a gamepad through gilrs), and renders screenshots offscreen.
//!
//! Attaching, detaching or killing a viewer changes nothing in the run: it only reads the
//! state, and what it asks through the control channel (pause, kill, manual flight) is what
//! any other client could ask.

pub mod app;
pub mod camera;
pub mod gpu;
pub mod joystick;
pub mod live;
pub mod panels;
pub mod render;
pub mod replay;
pub mod scene;
pub mod screenshot;
pub mod session;
pub mod views;
pub mod wind;

pub use camera::ViewKind;
pub use screenshot::{ScreenshotOptions, screenshot};
pub use session::{Session, choose};
