//! What every section's reader shares: the errors that name the file, and the checks of
//! one value (a number in range, an id, a point), each written once with its wording.

use crate::MissionError;
use crate::document::{Entry, Section};
use crate::values;
use protocol::airframe::{Airframe, PRESETS};
use protocol::mission::BehaviourCatalog;
use std::path::{Path, PathBuf};

/// How an interval of whole ticks is described (`sampleInterval`, `pictureInterval`).
pub const ONE_TICK_OR_MORE: &str = "a number of seconds of at least 0.0025 (one tick)";

/// The mission being read: its file (for errors), its folder and the behaviours known.
pub struct Ctx<'a> {
    /// The file, as errors name it.
    pub file: &'a str,
    /// The folder relative paths (OBJ models, agent executables) are taken from.
    pub base_dir: &'a Path,
    /// The built-in behaviours.
    pub catalog: &'a dyn BehaviourCatalog,
}

/// Where a value came from, for error messages.
#[derive(Clone, Copy)]
pub struct At<'a> {
    /// The section as written.
    pub section: &'a str,
    /// The key, with its array index (`3\agentId`).
    pub key: &'a str,
    /// 1-based line.
    pub line: usize,
}

impl<'a> At<'a> {
    /// The place of `entry` in `section`.
    pub fn of(section: &'a Section, entry: &'a Entry) -> Self {
        Self {
            section: &section.name,
            key: &entry.key,
            line: entry.line,
        }
    }
}

impl Ctx<'_> {
    /// `found` at `at` is not `expected`.
    pub fn invalid(&self, at: At, expected: &str, found: &str) -> MissionError {
        MissionError::InvalidValue {
            file: self.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            expected: expected.to_string(),
            found: found.to_string(),
        }
    }

    /// `section` (whose header or entry starts on `line`) lacks `key`.
    pub fn missing_key(
        &self,
        section: &str,
        line: usize,
        key: &str,
        expected: &str,
    ) -> MissionError {
        MissionError::MissingKey {
            file: self.file.to_string(),
            line,
            section: section.to_string(),
            key: key.to_string(),
            expected: expected.to_string(),
        }
    }

    /// The key at `at` is none of `expected`.
    pub fn unknown_key<S: AsRef<str>>(&self, at: At, expected: &[S]) -> MissionError {
        MissionError::UnknownKey {
            file: self.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            expected: expected
                .iter()
                .map(AsRef::as_ref)
                .collect::<Vec<_>>()
                .join(", "),
        }
    }

    /// The id at `at` was already taken on `first_line`.
    pub fn duplicate_id(&self, at: At, id: u32, first_line: usize) -> MissionError {
        MissionError::DuplicateId {
            file: self.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            id,
            first_line,
        }
    }

    /// A number for which `fits` holds, else refused as not `expected`.
    pub fn number_where(
        &self,
        at: At,
        value: &str,
        expected: &str,
        fits: impl Fn(f64) -> bool,
    ) -> Result<f64, MissionError> {
        values::number(value)
            .filter(|x| fits(*x))
            .ok_or_else(|| self.invalid(at, expected, value))
    }

    /// Any finite number (a heading in degrees, an elevation in metres).
    pub fn number(&self, at: At, value: &str) -> Result<f64, MissionError> {
        self.number_where(at, value, "a number", |_| true)
    }

    /// A number of at least `min`, else refused as not `expected`.
    pub fn at_least(
        &self,
        at: At,
        value: &str,
        min: f64,
        expected: &str,
    ) -> Result<f64, MissionError> {
        self.number_where(at, value, expected, |x| x >= min)
    }

    /// A number above 0, of `unit` (named in the refusal).
    pub fn positive(&self, at: At, value: &str, unit: &str) -> Result<f64, MissionError> {
        self.number_where(at, value, &format!("a positive number of {unit}"), |x| {
            x > 0.0
        })
    }

    /// A height above the ground, m: a UAV's start or the base station's.
    pub fn height(&self, at: At, value: &str) -> Result<f64, MissionError> {
        self.at_least(at, value, 0.0, "a height above the ground of at least 0 m")
    }

    /// `true` or `false`.
    pub fn boolean(&self, at: At, value: &str) -> Result<bool, MissionError> {
        values::boolean(value).ok_or_else(|| self.invalid(at, "true or false", value))
    }

    /// An agent's or an area's id: it must fit `u32`.
    pub fn id(&self, at: At, value: &str) -> Result<u32, MissionError> {
        values::unsigned(value)
            .and_then(|v| u32::try_from(v).ok())
            .ok_or_else(|| self.invalid(at, "a whole number from 0 to 4294967295", value))
    }

    /// `@Point(x y)`, m.
    pub fn point(&self, at: At, value: &str) -> Result<[f64; 2], MissionError> {
        values::point(value)
            .ok_or_else(|| self.invalid(at, "@Point(x y) with two numbers in metres", value))
    }

    /// The airframe preset `name`.
    pub fn model(&self, at: At, name: &str) -> Result<Airframe, MissionError> {
        Airframe::preset(name).ok_or_else(|| MissionError::UnknownModel {
            file: self.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            model: name.to_string(),
            known: PRESETS.join(", "),
        })
    }

    /// `value` as a path: relative ones are taken from the mission's folder (left as written
    /// when that is the current folder, so that errors show the path as the user wrote it).
    pub fn path(&self, value: &str) -> PathBuf {
        if self.base_dir == Path::new(".") {
            PathBuf::from(value)
        } else {
            self.base_dir.join(value)
        }
    }
}
