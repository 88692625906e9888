//! Built-in behaviours, selected by name in a mission file.

mod chatter;
mod flocking;
mod hover;
mod logger;
mod waypoints;

use crate::behaviour::{Behaviour, BehaviourError, Station};
use glam::{DVec2, DVec3};
use model::mission::{AgentSpec, BehaviourCatalog, ParamSpec, RunsOn};

pub use chatter::{Chatter, ChatterMessage, ChatterStation};
pub use hover::Hover;
pub use logger::{Heard, Logger};
pub use waypoints::Waypoints;

/// Makes a built-in's UAV behaviour for an agent whose parameters the mission reader has
/// already checked.
pub type MakeUav = fn(&AgentSpec) -> Result<Box<dyn Behaviour>, BehaviourError>;

/// Makes a built-in's base station behaviour for the base station's entry, whose
/// parameters the mission reader has already checked.
pub type MakeStation = fn(&AgentSpec) -> Result<Box<dyn Station>, BehaviourError>;

/// How a built-in makes its behaviour, for each role it runs on.
#[derive(Clone, Copy)]
pub enum Create {
    /// It runs on UAVs only.
    Uav(MakeUav),
    /// It runs on the base station only.
    Station(MakeStation),
    /// It runs on either, with one behaviour for each.
    Both {
        /// The UAVs' behaviour.
        uav: MakeUav,
        /// The base station's.
        station: MakeStation,
    },
}

/// A built-in behaviour: its name, its parameters and how to make one.
pub struct Builtin {
    /// The name a mission file uses.
    pub name: &'static str,
    /// One line for `--help` and the documentation.
    pub doc: &'static str,
    /// The parameters it takes.
    pub params: &'static [ParamSpec],
    /// UAVs running it need a base station.
    pub needs_base_station: bool,
    /// How to make one, for each role it runs on.
    pub create: Create,
}

impl Builtin {
    /// Where it can run.
    pub fn runs_on(&self) -> RunsOn {
        match self.create {
            Create::Uav(_) => RunsOn::Uav,
            Create::Station(_) => RunsOn::BaseStation,
            Create::Both { .. } => RunsOn::Both,
        }
    }

    /// Its UAV behaviour maker, when it runs on UAVs.
    fn uav(&self) -> Option<MakeUav> {
        match self.create {
            Create::Uav(uav) | Create::Both { uav, .. } => Some(uav),
            Create::Station(_) => None,
        }
    }

    /// Its base station behaviour maker, when it runs on the base station.
    fn station(&self) -> Option<MakeStation> {
        match self.create {
            Create::Station(station) | Create::Both { station, .. } => Some(station),
            Create::Uav(_) => None,
        }
    }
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
        find(name).map(|b| b.params)
    }

    fn names(&self) -> Vec<&'static str> {
        BUILTINS.iter().map(|b| b.name).collect()
    }

    fn needs_base_station(&self, name: &str) -> bool {
        find(name).is_some_and(|b| b.needs_base_station)
    }

    fn runs_on(&self, name: &str) -> RunsOn {
        find(name).map_or(RunsOn::Both, Builtin::runs_on)
    }
}

/// The built-in named `name`.
fn find(name: &str) -> Option<&'static Builtin> {
    BUILTINS.iter().find(|b| b.name == name)
}

/// The built-in named `name`, or an error that says there is none.
fn builtin(name: &str) -> Result<&'static Builtin, BehaviourError> {
    find(name)
        .ok_or_else(|| BehaviourError::Failed(format!("no built-in behaviour named '{name}'")))
}

/// A new built-in UAV behaviour named `name` for `agent`.
pub fn create(name: &str, agent: &AgentSpec) -> Result<Box<dyn Behaviour>, BehaviourError> {
    let make = builtin(name)?.uav().ok_or_else(|| {
        BehaviourError::Failed(format!(
            "the built-in behaviour '{name}' runs on the base station only"
        ))
    })?;
    make(agent)
}

/// A new built-in base station behaviour named `name` for the base station's entry `agent`.
pub fn create_station(name: &str, agent: &AgentSpec) -> Result<Box<dyn Station>, BehaviourError> {
    let make = builtin(name)?.station().ok_or_else(|| {
        BehaviourError::Failed(format!("the built-in behaviour '{name}' runs on UAVs only"))
    })?;
    make(agent)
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

/// True at the first step at or after each multiple of `period_ticks` of `ticks` (ticks since
/// some start), for a behaviour that steps every `step_ticks` ticks (`behaviourRate`,
/// `controlRate`): at 400 Hz exactly the multiples, at a lower rate none is skipped.
pub(crate) fn due(ticks: u64, period_ticks: u64, step_ticks: u64) -> bool {
    ticks % period_ticks.max(1) < step_ticks.max(1)
}

/// Ticks since a behaviour's last step (1 before its first): the step it takes now.
pub(crate) fn step_ticks(last: Option<u64>, tick: u64) -> u64 {
    last.map_or(1, |t| tick.saturating_sub(t).max(1))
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
        assert_eq!(Catalog.runs_on("nope"), RunsOn::Both);
        assert!(Catalog.needs_base_station("FullAgentWithBaseStation"));
    }

    #[test]
    fn each_role_gets_the_builtins_that_run_on_it() {
        let agent = model::mission::BaseStationSpec {
            id: 9,
            position_m: [0.0; 3],
            behaviour: "logger".into(),
            executable: None,
            params: Default::default(),
            behaviour_period_ticks: model::mission::EVERY_TICK,
        }
        .as_agent();
        assert!(create_station("logger", &agent).is_ok());
        let on_uav = create("logger", &agent).err().map(|e| e.to_string());
        assert_eq!(
            on_uav.as_deref(),
            Some("the built-in behaviour 'logger' runs on the base station only")
        );
        assert!(create_station("hover", &agent).is_err());
        assert!(create("nope", &agent).is_err());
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
