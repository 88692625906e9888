//! What every section's reader shares: the errors that name the file, and the checks of
//! one value (a number in its range, an id, a point), each written once with its wording.

use super::bounds::{self, Range};
use crate::MissionError;
use crate::document::{Entry, Section};
use crate::values;
use model::airframe::{Airframe, PRESETS};
use model::mission::BehaviourCatalog;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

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

    /// `found` at `at` is not `expected`, or lies outside `range`.
    pub fn out_of_range(&self, at: At, expected: &str, found: &str, range: &str) -> MissionError {
        MissionError::OutOfRange {
            file: self.file.to_string(),
            line: at.line,
            section: at.section.to_string(),
            key: at.key.to_string(),
            expected: expected.to_string(),
            found: found.to_string(),
            range: range.to_string(),
        }
    }

    /// A finite number in `range`; `what` says what it is (with its unit) in the refusal.
    pub fn in_range(
        &self,
        at: At,
        value: &str,
        range: Range,
        what: &str,
    ) -> Result<f64, MissionError> {
        values::number(value)
            .filter(|x| range.contains(*x))
            .ok_or_else(|| self.out_of_range(at, what, value, &range.to_string()))
    }

    /// A whole number in `range`, as `T` (which holds the whole range); `what` says what it
    /// counts in the refusal.
    pub fn whole_in<T: TryFrom<u64>>(
        &self,
        at: At,
        value: &str,
        range: RangeInclusive<u64>,
        what: &str,
    ) -> Result<T, MissionError> {
        values::unsigned(value)
            .filter(|n| range.contains(n))
            .and_then(|n| T::try_from(n).ok())
            .ok_or_else(|| self.out_of_range(at, what, value, &bounds::whole(&range)))
    }

    /// `controlRate`: one of [`bounds::CONTROL_RATES_HZ`]; the ticks between two barriers.
    pub fn control_period(&self, at: At, value: &str) -> Result<u32, MissionError> {
        let rates = bounds::CONTROL_RATES_HZ;
        values::number(value)
            .and_then(|hz| rates.iter().find(|r| f64::from(**r) == hz))
            .map(|hz| (model::TICKS_PER_S as u32) / hz)
            .ok_or_else(|| {
                let list: Vec<String> = rates.iter().map(ToString::to_string).collect();
                self.out_of_range(
                    at,
                    "a control rate in Hz",
                    value,
                    &format!("one of {}", list.join(", ")),
                )
            })
    }

    /// A behaviour period (ticks) that the control period divides, as a behaviour steps only
    /// at barriers.
    pub fn behaviour_within_control(
        &self,
        at: At,
        value: &str,
        period: u32,
        control_period: u32,
    ) -> Result<u32, MissionError> {
        if period.is_multiple_of(control_period) {
            return Ok(period);
        }
        let control_hz = model::TICKS_PER_S / f64::from(control_period);
        Err(self.out_of_range(
            at,
            &format!("a rate in Hz that divides controlRate ({control_hz} Hz) by a whole number"),
            value,
            &format!("{control_hz} Hz divided by 1, 2, 3, ..."),
        ))
    }

    /// `behaviourRate`: Hz, 400 divided by a whole number; the ticks between two steps.
    pub fn behaviour_period(&self, at: At, value: &str) -> Result<u32, MissionError> {
        let range = bounds::BEHAVIOUR_RATE_HZ;
        let refuse = || {
            self.out_of_range(
                at,
                "a rate in Hz that divides 400 by a whole number (400, 200, 100, 80, 50, ...)",
                value,
                &range.to_string(),
            )
        };
        let hz = self
            .in_range(at, value, range, "a rate in Hz")
            .map_err(|_| refuse())?;
        let period = model::TICKS_PER_S / hz;
        let whole = period.round();
        if (period - whole).abs() > 1e-9 * whole {
            return Err(refuse());
        }
        Ok(whole as u32)
    }

    /// A height above the ground, m: a UAV's start or the base station's.
    pub fn height(&self, at: At, value: &str) -> Result<f64, MissionError> {
        self.in_range(
            at,
            value,
            bounds::HEIGHT_M,
            "a height above the ground in metres",
        )
    }

    /// A heading, degrees clockwise from north.
    pub fn heading(&self, at: At, value: &str) -> Result<f64, MissionError> {
        self.in_range(at, value, bounds::HEADING_DEG, "a heading in degrees")
    }

    /// `true` or `false`.
    pub fn boolean(&self, at: At, value: &str) -> Result<bool, MissionError> {
        values::boolean(value).ok_or_else(|| self.invalid(at, "true or false", value))
    }

    /// An agent's or an area's id: it must fit `u32`.
    pub fn id(&self, at: At, value: &str) -> Result<u32, MissionError> {
        self.whole_in(at, value, 0..=u64::from(u32::MAX), "a whole number")
    }

    /// `@Point(x y)`, m, each coordinate in [`bounds::COORDINATE_M`].
    pub fn point(&self, at: At, value: &str) -> Result<[f64; 2], MissionError> {
        let range = bounds::COORDINATE_M;
        values::point(value)
            .filter(|p| p.iter().all(|x| range.contains(*x)))
            .ok_or_else(|| {
                self.out_of_range(
                    at,
                    "@Point(x y) with two numbers in metres",
                    value,
                    &format!("{range} each"),
                )
            })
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
