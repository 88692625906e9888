//! Built-in behaviours, selected by name in a mission file.

mod chatter;
mod flocking;
mod hover;
mod logger;
mod waypoints;

use crate::behaviour::{Behaviour, BehaviourError};
use glam::{DVec2, DVec3};
use protocol::mission::{AgentSpec, BehaviourCatalog, ParamSpec, RunsOn};

pub use chatter::{Chatter, ChatterMessage};
pub use hover::Hover;
pub use logger::{Heard, Logger};
pub use waypoints::Waypoints;

/// A built-in behaviour: its name, its parameters and how to make one.
pub struct Builtin {
    /// The name a mission file uses.
    pub name: &'static str,
    /// One line for `--help` and the documentation.
    pub doc: &'static str,
    /// The parameters it takes.
    pub params: &'static [ParamSpec],
    /// Where it can run.
    pub runs_on: RunsOn,
    /// UAVs running it need a base station.
    pub needs_base_station: bool,
    /// Makes one for `agent`, whose parameters the mission reader has already checked.
    pub create: fn(&AgentSpec) -> Result<Box<dyn Behaviour>, BehaviourError>,
}

/// Every built-in behaviour.
pub const BUILTINS: [Builtin; 5] = [
    hover::BUILTIN,
    waypoints::BUILTIN,
    chatter::BUILTIN,
    logger::BUILTIN,
    flocking::BUILTIN,
];

/// The built-in behaviours as the mission reader sees them.
#[derive(Debug, Clone, Copy, Default)]
pub struct Catalog;

impl BehaviourCatalog for Catalog {
    fn params_of(&self, name: &str) -> Option<&'static [ParamSpec]> {
        BUILTINS.iter().find(|b| b.name == name).map(|b| b.params)
    }

    fn names(&self) -> Vec<&'static str> {
        BUILTINS.iter().map(|b| b.name).collect()
    }

    fn needs_base_station(&self, name: &str) -> bool {
        BUILTINS
            .iter()
            .any(|b| b.name == name && b.needs_base_station)
    }

    fn runs_on(&self, name: &str) -> RunsOn {
        BUILTINS
            .iter()
            .find(|b| b.name == name)
            .map_or(RunsOn::Both, |b| b.runs_on)
    }
}

/// A new built-in behaviour named `name` for `agent`.
pub fn create(name: &str, agent: &AgentSpec) -> Result<Box<dyn Behaviour>, BehaviourError> {
    let builtin = BUILTINS
        .iter()
        .find(|b| b.name == name)
        .ok_or_else(|| BehaviourError::Failed(format!("no built-in behaviour named '{name}'")))?;
    (builtin.create)(agent)
}

/// Horizontal velocity (yaw-aligned frame, m/s) that flies from `position_m` towards
/// `target_m` at up to `speed_m_s`, slowing down over the last metres.
pub(crate) fn velocity_towards(
    position_m: DVec3,
    target_m: DVec3,
    yaw_rad: f64,
    speed_m_s: f64,
) -> DVec2 {
    const APPROACH_GAIN_1_S: f64 = 1.0;
    let to_target = (target_m - position_m).truncate();
    let distance = to_target.length();
    if distance < 1e-9 {
        return DVec2::ZERO;
    }
    let speed = speed_m_s.min(APPROACH_GAIN_1_S * distance);
    let in_world = to_target / distance * speed;
    DVec2::from_angle(-yaw_rad).rotate(in_world)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catalog_lists_builtins_with_their_parameters() {
        let names = Catalog.names();
        assert_eq!(
            names,
            vec![
                "hover",
                "waypoints",
                "chatter",
                "logger",
                "FullAgentWithBaseStation"
            ]
        );
        assert_eq!(Catalog.runs_on("logger"), RunsOn::BaseStation);
        assert_eq!(Catalog.runs_on("hover"), RunsOn::Uav);
        assert!(
            Catalog
                .params_of("hover")
                .unwrap()
                .iter()
                .any(|p| p.name == "altitude")
        );
        assert!(Catalog.params_of("nope").is_none());
    }

    #[test]
    fn approach_velocity_is_in_the_yaw_frame_and_slows_down() {
        let north = core::f64::consts::FRAC_PI_2;
        // Target 10 m north, UAV facing north: straight ahead at full speed.
        let v = velocity_towards(DVec3::ZERO, DVec3::new(0.0, 10.0, 5.0), north, 2.0);
        assert!((v - DVec2::new(2.0, 0.0)).length() < 1e-12, "{v}");
        // Target 0.5 m east while facing north: to the right (negative y), slowly.
        let v = velocity_towards(DVec3::ZERO, DVec3::new(0.5, 0.0, 0.0), north, 2.0);
        assert!((v - DVec2::new(0.0, -0.5)).length() < 1e-12, "{v}");
    }
}
