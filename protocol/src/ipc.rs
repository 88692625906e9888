//! iceoryx2 configuration shared by every process of a run, and cleanup of what dead
//! processes leave behind.
//!
//! All uavsim processes use one iceoryx2 prefix (default [`DEFAULT_PREFIX`], or the value of
//! [`PREFIX_ENV`]), so iceoryx2 keeps one `<prefix>...global_mgmt` file in `/dev/shm`, not one
//! per run. Runs are kept apart by their service names instead ([`crate::services`]).
//! Automatic dead-node scans on every node and service creation are switched off: with a
//! hundred agents they cost O(N²) file operations at start-up. The world scans once when it
//! starts, after an agent dies, and when it ends ([`cleanup_dead_nodes`]).

use iceoryx2::config::Config;
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::prelude::*;

/// The iceoryx2 prefix used when [`PREFIX_ENV`] is not set.
pub const DEFAULT_PREFIX: &str = "uavsim_";

/// Every uavsim node's name starts with this; cleanup looks only at these.
pub const NODE_NAME_PREFIX: &str = "uavsim-";

/// The node name of the world of run `run_name`.
pub fn world_node_name(run_name: &str) -> String {
    format!("{NODE_NAME_PREFIX}world-{run_name}")
}

/// The node name of the radio of run `run_name`.
pub fn radio_node_name(run_name: &str) -> String {
    format!("{NODE_NAME_PREFIX}radio-{run_name}")
}

/// The node name of agent `id`.
pub fn agent_node_name(id: u32) -> String {
    format!("{NODE_NAME_PREFIX}agent-{id}")
}

/// Environment variable that overrides the prefix (tests give each run its own).
pub const PREFIX_ENV: &str = "UAVSIM_IPC_PREFIX";

/// Errors of [`config`].
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The prefix is not a valid file name part (letters, digits, `_`, `-`, `.`; at most 32).
    #[error("invalid iceoryx2 prefix '{0}': use up to 32 letters, digits, '_', '-' or '.'")]
    InvalidPrefix(String),
}

/// Errors of [`create_node`].
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The node name is too long or holds characters iceoryx2 refuses.
    #[error("invalid node name '{0}'")]
    InvalidName(String),
    /// iceoryx2 could not create the node.
    #[error("cannot create iceoryx2 node '{name}': {source:?}")]
    Create {
        /// The node's name.
        name: String,
        /// What iceoryx2 reported.
        source: iceoryx2::node::NodeCreationFailure,
    },
}

/// The prefix from [`PREFIX_ENV`], or [`DEFAULT_PREFIX`].
pub fn prefix_from_env() -> String {
    std::env::var(PREFIX_ENV).unwrap_or_else(|_| DEFAULT_PREFIX.to_string())
}

/// The iceoryx2 configuration every process of a run uses.
pub fn config(prefix: &str) -> Result<Config, ConfigError> {
    let valid = !prefix.is_empty()
        && prefix.len() <= 32
        && prefix
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if !valid {
        return Err(ConfigError::InvalidPrefix(prefix.to_string()));
    }
    let mut config = Config::default();
    config.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|_| ConfigError::InvalidPrefix(prefix.into()))?;
    config.global.node.cleanup_dead_nodes_on_creation = false;
    config.global.node.cleanup_dead_nodes_on_destruction = false;
    config.global.service.cleanup_dead_nodes_on_open = false;
    Ok(config)
}

/// Creates a node named `name` (shown by iceoryx2's tools) without iceoryx2's own signal
/// handling: [`crate::signals`] owns SIGINT and SIGTERM.
pub fn create_node(config: &Config, name: &str) -> Result<Node<ipc::Service>, NodeError> {
    let node_name = NodeName::new(name).map_err(|_| NodeError::InvalidName(name.to_string()))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|source| NodeError::Create {
            name: name.to_string(),
            source,
        })
}

/// Why a process could not take its place in a run: the setup that the world, every agent
/// and the radio do first ([`join_run`]).
#[derive(Debug, thiserror::Error)]
pub enum JoinError {
    /// Signal handling could not be set up.
    #[error("cannot set up signal handling: {0}")]
    Signals(std::io::Error),
    /// The iceoryx2 configuration was refused.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The process's iceoryx2 node could not be created.
    #[error(transparent)]
    Node(#[from] NodeError),
    /// The run name was refused.
    #[error(transparent)]
    Namespace(#[from] crate::services::NamespaceError),
}

/// A process's place in a run: the configuration, its node and the run's namespace.
pub struct Joined {
    /// The configuration every process of the run uses.
    pub config: Config,
    /// This process's node.
    pub node: Node<ipc::Service>,
    /// The run's service names.
    pub ns: crate::services::RunNamespace,
}

/// Takes SIGINT and SIGTERM over ([`crate::signals`]), then creates the node `node_name`
/// under `prefix` for the run `run_name`.
pub fn join_run(prefix: &str, node_name: &str, run_name: &str) -> Result<Joined, JoinError> {
    crate::signals::install_termination_handlers().map_err(JoinError::Signals)?;
    let config = config(prefix)?;
    let node = create_node(&config, node_name)?;
    let ns = crate::services::RunNamespace::new(run_name)?;
    Ok(Joined { config, node, ns })
}

/// Removes what the dead world of run `run_name` left: its iceoryx2 resources and the
/// run's tick barrier file. Every orphaned child of the world tries; one of them does it.
pub fn cleanup_after_world(config: &Config, prefix: &str, run_name: &str) {
    cleanup_dead_nodes(config, &world_node_name(run_name));
    let _ = std::fs::remove_file(crate::barrier::path(prefix, run_name));
}

/// The run names of the live worlds under `config`'s prefix, sorted.
pub fn running_simulations(config: &Config) -> Vec<String> {
    let world = world_node_name("");
    let mut names = Vec::new();
    let _ = Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Alive(view) = state
            && let Some(details) = view.details()
            && let Some(run) = details.name().as_str().strip_prefix(&world)
        {
            names.push(run.to_string());
        }
        CallbackProgression::Continue
    });
    names.sort();
    names
}

/// Why no simulation could be chosen to attach to.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ChooseError {
    /// The iceoryx2 configuration of the prefix could not be set up.
    #[error("cannot set up shared memory: {0}")]
    Config(String),
    /// No simulation runs under this prefix.
    #[error("no simulation is running (start one with `uavsim run FILE`)")]
    NoneRunning,
    /// Several run, and none was named.
    #[error("several simulations are running; name one: {}", .0.join(", "))]
    Ambiguous(Vec<String>),
    /// The named simulation does not run.
    #[error("no simulation named '{name}' is running; running: {}", if .running.is_empty() { "none".to_string() } else { .running.join(", ") })]
    NotRunning {
        /// The name given.
        name: String,
        /// Those that do run.
        running: Vec<String>,
    },
}

/// The simulation to attach to under `prefix`: `name`, or the only one running.
pub fn choose_simulation(prefix: &str, name: Option<&str>) -> Result<String, ChooseError> {
    let config = config(prefix).map_err(|e| ChooseError::Config(e.to_string()))?;
    let names = running_simulations(&config);
    match name {
        Some(n) if names.iter().any(|r| r == n) => Ok(n.to_string()),
        Some(n) => Err(ChooseError::NotRunning {
            name: n.to_string(),
            running: names,
        }),
        None => match names.as_slice() {
            [] => Err(ChooseError::NoneRunning),
            [one] => Ok(one.clone()),
            _ => Err(ChooseError::Ambiguous(names)),
        },
    }
}

/// Removes the barrier files under `prefix` of runs no live world holds (worlds killed before
/// their agents could clean up after them); returns the removed files' runs, and what could
/// not be removed.
pub fn remove_stale_barriers(config: &Config, prefix: &str) -> (Vec<String>, Vec<String>) {
    let running = running_simulations(config);
    let (mut removed, mut failed) = (Vec::new(), Vec::new());
    for (run, path) in crate::barrier::runs_with_files(prefix) {
        if running.contains(&run) {
            continue;
        }
        match std::fs::remove_file(&path) {
            Ok(()) => removed.push(run),
            Err(e) => failed.push(format!("{}: {e}", path.display())),
        }
    }
    (removed, failed)
}

/// What [`cleanup_dead_nodes`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CleanupReport {
    /// Names of dead nodes whose resources were removed.
    pub removed: Vec<String>,
    /// Names of dead nodes that could not be cleaned (another process is at it, or no
    /// permission).
    pub failed: Vec<String>,
}

impl CleanupReport {
    /// True when nothing was found.
    pub fn is_empty(&self) -> bool {
        self.removed.is_empty() && self.failed.is_empty()
    }
}

/// Removes the shared memory, ports and services of every dead node under `config`'s prefix.
/// Nodes whose name starts with `only_names_starting_with` are considered; pass `""` for all.
pub fn cleanup_dead_nodes(config: &Config, only_names_starting_with: &str) -> CleanupReport {
    let mut dead = Vec::new();
    // A listing error leaves the report empty: cleanup is best effort and runs again later.
    let _ = Node::<ipc::Service>::list(config, |state| {
        if let NodeState::Dead(view) = state {
            let name = view
                .details()
                .as_ref()
                .map(|d| d.name().as_str().to_string())
                .unwrap_or_default();
            if name.starts_with(only_names_starting_with) {
                dead.push((name, view));
            }
        }
        CallbackProgression::Continue
    });
    let mut report = CleanupReport::default();
    for (name, view) in dead {
        match view.try_remove_stale_resources() {
            Ok(()) => report.removed.push(name),
            Err(_) => report.failed.push(name),
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_checked() {
        assert!(config("uavsim_").is_ok());
        assert!(config("t-1.2_").is_ok());
        for bad in ["", "a/b", "sp ace", &"p".repeat(33)] {
            assert!(
                matches!(config(bad), Err(ConfigError::InvalidPrefix(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn config_disables_automatic_scans() {
        let c = config("x_").unwrap();
        assert_eq!(c.global.prefix.as_bytes(), b"x_");
        assert!(!c.global.node.cleanup_dead_nodes_on_creation);
        assert!(!c.global.service.cleanup_dead_nodes_on_open);
    }
}
