//! The Zenoh session between hosts: how it is configured, and the key expressions of a run.
//!
//! Both ends are Zenoh peers with multicast scouting and gossip off: the gateway listens on
//! the run's one endpoint, a relay connects to it and listens on nothing, so no packet
//! goes anywhere but that endpoint. A configuration file (`--zenoh-config`) is read first,
//! for TLS or access control; these settings are applied over it.

use std::path::Path;
use zenoh::Wait as _;

/// Why a session could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The configuration file could not be read or is not Zenoh's.
    #[error("cannot read the Zenoh configuration {path}: {detail}")]
    Config {
        /// The file.
        path: String,
        /// What Zenoh reported.
        detail: String,
    },
    /// A setting was refused (an endpoint Zenoh cannot parse, for instance).
    #[error("Zenoh refused the setting {key} = {value}: {detail}")]
    Setting {
        /// The configuration key.
        key: String,
        /// Its value, JSON5.
        value: String,
        /// What Zenoh reported.
        detail: String,
    },
    /// The session could not be opened (the endpoint is taken, or nobody listens there).
    #[error("cannot open the Zenoh session ({role} {endpoint}): {detail}")]
    Open {
        /// `listening on` or `connecting to`.
        role: &'static str,
        /// The endpoint.
        endpoint: String,
        /// What Zenoh reported.
        detail: String,
    },
}

/// Which end of the link a session is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End<'a> {
    /// The gateway: listens on the endpoint.
    Listen(&'a str),
    /// A relay: connects to the endpoint.
    Connect(&'a str),
}

/// Opens the session of one end, from the file `base` if given.
pub fn open(end: End, base: Option<&Path>) -> Result<zenoh::Session, LinkError> {
    let mut config = match base {
        Some(path) => zenoh::Config::from_file(path).map_err(|e| LinkError::Config {
            path: path.display().to_string(),
            detail: e.to_string(),
        })?,
        None => zenoh::Config::default(),
    };
    let (listen, connect, role, endpoint) = match end {
        End::Listen(e) => (json_list(Some(e)), json_list(None), "listening on", e),
        End::Connect(e) => (json_list(None), json_list(Some(e)), "connecting to", e),
    };
    let settings = [
        ("mode", "\"peer\"".to_string()),
        ("scouting/multicast/enabled", "false".to_string()),
        ("scouting/gossip/enabled", "false".to_string()),
        ("listen/endpoints", listen),
        ("connect/endpoints", connect),
        // A relay may start before the world listens: it tries for ten seconds, every
        // tenth of a second at first, then says that it cannot reach it.
        ("connect/exit_on_failure", "true".to_string()),
        ("connect/timeout_ms", "10000".to_string()),
        (
            "connect/retry",
            "{ period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2 }".to_string(),
        ),
        ("listen/exit_on_failure", "true".to_string()),
    ];
    for (key, value) in settings {
        config
            .insert_json5(key, &value)
            .map_err(|e| LinkError::Setting {
                key: key.to_string(),
                value: value.clone(),
                detail: e.to_string(),
            })?;
    }
    zenoh::open(config).wait().map_err(|e| LinkError::Open {
        role,
        endpoint: endpoint.to_string(),
        detail: e.to_string(),
    })
}

fn json_list(endpoint: Option<&str>) -> String {
    match endpoint {
        Some(e) => serde_json::Value::from(vec![e]).to_string(),
        None => "[]".to_string(),
    }
}

/// Where a relay asks to join (any run: it learns the run's name from the answer).
pub const JOIN: &str = "uavsim/hosts/join";

/// The key expressions of one host of one run.
pub struct HostKeys {
    /// Gateway → relay: states.
    pub down: String,
    /// Relay → gateway: commands.
    pub up: String,
    /// The relay's liveliness token: gone when the relay is.
    pub relay: String,
}

impl HostKeys {
    /// The keys of host `name` in run `run` (both checked names: letters, digits, `-`,
    /// `_`, `.`).
    pub fn new(run: &str, name: &str) -> Self {
        let root = format!("uavsim/run/{run}/host/{name}");
        Self {
            down: format!("{root}/down"),
            up: format!("{root}/up"),
            relay: format!("{root}/relay"),
        }
    }
}

/// The gateway's liveliness token in run `run`: gone when the gateway (or its world) is.
pub fn gateway_token(run: &str) -> String {
    format!("uavsim/run/{run}/gateway")
}
