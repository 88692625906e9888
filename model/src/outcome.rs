//! Why an agent left the run, as the results, the control channel and the sweep tables name
//! it.

use serde::Serialize;

/// Why an agent left the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DeathCause {
    /// It touched another UAV (both die).
    Collision,
    /// It hit the terrain or an obstacle too fast or too tilted.
    Terrain,
    /// A failed motor brought it down.
    Propeller,
    /// Its battery ran out.
    Battery,
    /// An injected software fault killed its process.
    Software,
    /// Its process exited or was killed.
    Crashed,
    /// It missed the watchdog and was killed.
    Hung,
    /// A kill request on the control channel.
    Manual,
    /// It sent a command whose frames break the mission's limits or disagree with the
    /// command's header; the world killed it.
    Protocol,
    /// The host it flew on failed: its relay died, hung or lost the link to the world.
    Host,
    /// It could not allocate memory: over `[Global] agentMemoryLimit`.
    Memory,
}

impl DeathCause {
    /// Every cause, in the order tables list them.
    pub const ALL: [DeathCause; 11] = [
        DeathCause::Collision,
        DeathCause::Terrain,
        DeathCause::Propeller,
        DeathCause::Battery,
        DeathCause::Software,
        DeathCause::Crashed,
        DeathCause::Hung,
        DeathCause::Manual,
        DeathCause::Protocol,
        DeathCause::Host,
        DeathCause::Memory,
    ];
}

/// The name of a cause in results and replies.
pub fn cause_name(cause: DeathCause) -> &'static str {
    match cause {
        DeathCause::Collision => "collision",
        DeathCause::Terrain => "terrain",
        DeathCause::Propeller => "propeller",
        DeathCause::Battery => "battery",
        DeathCause::Software => "software",
        DeathCause::Crashed => "crashed",
        DeathCause::Hung => "hung",
        DeathCause::Manual => "manual",
        DeathCause::Protocol => "protocol",
        DeathCause::Host => "host",
        DeathCause::Memory => "memory",
    }
}
