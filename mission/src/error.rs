//! The one error of reading a mission file.

/// Why a mission file was refused. Every variant names the file, and the line where the
/// problem sits when there is one (1-based).
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// The file could not be read (not found, no permission, not UTF-8).
    #[error("{file}: cannot read the mission file: {source}")]
    Read {
        /// The file.
        file: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The text is not INI (for instance a line that is neither `[section]` nor `key=value`).
    #[error("{file}:{line}: {detail}")]
    Syntax {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// What the INI reader expected.
        detail: String,
    },
    /// A required section is absent.
    #[error("{file}: missing section [{section}]: expected {expected}")]
    MissingSection {
        /// The file.
        file: String,
        /// The section.
        section: String,
        /// What the section must hold.
        expected: String,
    },
    /// A required key is absent.
    #[error("{file}:{line}: [{section}] has no {key}: expected {expected}")]
    MissingKey {
        /// The file.
        file: String,
        /// The section's header line (or the array entry's first line).
        line: usize,
        /// The section.
        section: String,
        /// The key, with its array index (`3\agentId`).
        key: String,
        /// What the key must hold.
        expected: String,
    },
    /// A value that is not a number has the wrong form (a boolean that is neither `true`
    /// nor `false`, say); numbers are [`MissionError::OutOfRange`].
    #[error("{file}:{line}: [{section}] {key}: expected {expected}, found '{found}'")]
    InvalidValue {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// What the key must hold.
        expected: String,
        /// The value as written.
        found: String,
    },
    /// A number is not one, is not finite, or lies outside its documented range.
    #[error(
        "{file}:{line}: [{section}] {key}: expected {expected}, found '{found}' (range: {range})"
    )]
    OutOfRange {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// What the key must hold, with its unit.
        expected: String,
        /// The value as written.
        found: String,
        /// Where the value must lie, as docs/mission-files.md writes it.
        range: String,
    },
    /// An array's `size` counts entries that are not written.
    #[error(
        "{file}:{line}: [{section}] size={size} but entries {} are missing: expected keys \
         such as {}\\{first_key} for each of 1..={size}",
        listed(.missing, *.more),
        .missing.first().copied().unwrap_or(1)
    )]
    MissingEntries {
        /// The file.
        file: String,
        /// The line of `size`.
        line: usize,
        /// The section.
        section: String,
        /// The declared size.
        size: usize,
        /// The first 1-based indices without any key (a few; `more` counts the rest).
        missing: Vec<usize>,
        /// How many more are missing than `missing` lists.
        more: usize,
        /// The key every entry needs.
        first_key: String,
    },
    /// The areas' coverage grids would hold more cells than the world and the agents keep.
    #[error(
        "{file}:{line}: [{section}] {key}: this area makes {cells} cells of {cell_size_m} m, \
         {total} in all areas: expected at most {max} cells in all areas (a larger [Global] \
         cellSize, or smaller areas)"
    )]
    TooManyCells {
        /// The file.
        file: String,
        /// The line of the area's size.
        line: usize,
        /// The section.
        section: String,
        /// The key (`2\rectSize`).
        key: String,
        /// The cells of this area.
        cells: u64,
        /// `[Global] cellSize`, m.
        cell_size_m: f64,
        /// The cells of this area and those before it.
        total: u64,
        /// The most all areas may hold.
        max: u64,
    },
    /// An array entry's index is 0 or above `size`.
    #[error("{file}:{line}: [{section}] {key}: entry {index} is outside 1..={size} (size={size})")]
    EntryOutOfRange {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// The entry's index.
        index: usize,
        /// The declared size.
        size: usize,
    },
    /// Two entries share an id.
    #[error("{file}:{line}: [{section}] {key}: id {id} is already used on line {first_line}")]
    DuplicateId {
        /// The file.
        file: String,
        /// The line of the second use.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// The id.
        id: u32,
        /// The line of the first use.
        first_line: usize,
    },
    /// A key is written twice in one section.
    #[error("{file}:{line}: [{section}] {key} is already set on line {first_line}")]
    DuplicateKey {
        /// The file.
        file: String,
        /// The line of the second one.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// The line of the first one.
        first_line: usize,
    },
    /// A section this reader does not know; usually a typo.
    #[error("{file}:{line}: unknown section [{section}]: expected one of {expected}")]
    UnknownSection {
        /// The file.
        file: String,
        /// The header's line.
        line: usize,
        /// The section as written.
        section: String,
        /// The sections that are accepted.
        expected: String,
    },
    /// A key this section (or this behaviour) does not take; usually a typo.
    #[error("{file}:{line}: [{section}] unknown key '{key}': expected one of {expected}")]
    UnknownKey {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// The keys that are accepted there.
        expected: String,
    },
    /// The airframe preset does not exist.
    #[error("{file}:{line}: [{section}] {key}: unknown model '{model}': expected one of {known}")]
    UnknownModel {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// The name as written.
        model: String,
        /// The presets.
        known: String,
    },
    /// No built-in behaviour has this name (and it is not a path).
    #[error(
        "{file}:{line}: [{section}] {key}: unknown behaviour '{behaviour}': expected one of \
         {known}, or the path of an agent executable (containing '/')"
    )]
    UnknownBehaviour {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// The name as written.
        behaviour: String,
        /// The built-in behaviours.
        known: String,
    },
    /// A built-in behaviour set on the wrong kind of agent (a base-station behaviour on a UAV).
    #[error("{file}:{line}: [{section}] behaviour '{behaviour}' runs only on {runs_on}")]
    WrongRole {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The behaviour.
        behaviour: String,
        /// Where it runs.
        runs_on: String,
    },
    /// A terrain or obstacle model cannot be used.
    #[error("{file}:{line}: [{section}] {key}: the OBJ file '{path}' {problem}")]
    BadModel {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// The resolved path.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The behaviour names an agent executable that is not there or cannot be run.
    #[error("{file}:{line}: [{section}] {key}: agent executable '{path}' {problem}")]
    BadExecutable {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// The resolved path.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The behaviour names a Python behaviour file (`.py`) that is not there or cannot be
    /// read.
    #[error("{file}:{line}: [{section}] {key}: Python behaviour '{path}' {problem}")]
    BadPythonBehaviour {
        /// The file.
        file: String,
        /// The line.
        line: usize,
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// The resolved path.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
}

/// Indices as a refusal lists them: `3, 4, 5`, then `and 7 more` when some are left out.
fn listed(indices: &[usize], more: usize) -> String {
    let list = indices
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    if more == 0 {
        list
    } else {
        format!("{list} and {more} more")
    }
}
