//! Mission files: the INI dialect that Qt's `QSettings` writes, as in the paper's Listing 1.
//!
//! ```ini
//! [Global]
//! missionType=uav/hover
//! autoStart=true ; a comment after a value, as QSettings allows
//!
//! [UavAgents]
//! size=2
//! 1\agentId=1
//! 1\initialPos=@Point(0 0)
//! 2\agentId=2
//! 2\initialPos=@Point(2 2)
//! ```
//!
//! [`load`] reads a file and resolves it against a [`BehaviourCatalog`] into a
//! [`model::mission::Mission`] with every default filled in. Every error names the file,
//! the line where there is one, and what was expected. The keys are listed in
//! `docs/mission-files.md`.

// A mission error names file, line, section, key and what was expected: it is large, and
// it happens once per run at most, so it is not boxed.
#![allow(clippy::result_large_err)]

mod document;
mod error;
pub mod obj;
mod overrides;
mod resolve;
/// The range of every number a mission file holds, for the command line's overrides too.
pub use resolve::bounds;
mod values;

pub use error::MissionError;
use model::mission::{BehaviourCatalog, Mission};
pub use overrides::{Override, OverrideError};
use std::path::Path;

/// Reads and resolves the mission file at `path`.
pub fn load(path: &Path, catalog: &dyn BehaviourCatalog) -> Result<Mission, MissionError> {
    load_with(path, catalog, &[])
}

/// Reads the mission file at `path` with `overrides` applied in order, as if the file held
/// those values (`uavsim run --set`, `uavsim sweep`); a refusal names the file and the line
/// of the key in it (a key the file lacks: its section's header).
pub fn load_with(
    path: &Path,
    catalog: &dyn BehaviourCatalog,
    overrides: &[Override],
) -> Result<Mission, MissionError> {
    load_source(path, catalog, overrides).map(|loaded| loaded.mission)
}

/// A mission resolved from its file, and the digest of the bytes it was read from.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// The resolved mission.
    pub mission: Mission,
    /// [`model::mission::digest_hex`] of the file's bytes as read: a relay that names
    /// another mission is refused.
    pub digest: String,
}

/// [`load_with`], and the digest of the very bytes it resolved: the file is read once.
pub fn load_source(
    path: &Path,
    catalog: &dyn BehaviourCatalog,
    overrides: &[Override],
) -> Result<Loaded, MissionError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| MissionError::Read {
        file: file.clone(),
        source,
    })?;
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let mut document = document::Document::parse(&text, &file)?;
    for o in overrides {
        document.apply(o);
    }
    Ok(Loaded {
        mission: resolve::resolve(&document, base_dir, catalog)?,
        digest: model::mission::digest_hex(text.as_bytes()),
    })
}

/// Resolves mission text; `file` names it in errors and `base_dir` anchors relative paths.
pub fn parse(
    text: &str,
    file: &str,
    base_dir: &Path,
    catalog: &dyn BehaviourCatalog,
) -> Result<Mission, MissionError> {
    let document = document::Document::parse(text, file)?;
    resolve::resolve(&document, base_dir, catalog)
}
