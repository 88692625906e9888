//! Values set from outside the file: `uavsim run --set SECTION.KEY=VALUE` and the values a
//! sweep tries. An override replaces the file's value of that key, or adds the key (to its
//! section, or to a section appended after the file's last line); the mission is then
//! resolved as if the file said so, with every check a written value gets.

use crate::document::{Document, Entry, Section};
use std::fmt;
use std::str::FromStr;

/// One `SECTION.KEY=VALUE`. Section and key are matched without case, as in the file.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Override {
    /// The section, without brackets (`Global`).
    pub section: String,
    /// The key as in the file, array index included (`longLoss`, `3\behaviour`).
    pub key: String,
    /// The value as it would be written after `=`.
    pub value: String,
}

/// Why a `SECTION.KEY=VALUE` text is not one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OverrideError {
    /// No `=` between the key and the value.
    #[error("'{text}': expected SECTION.KEY=VALUE (no '=')")]
    NoValue {
        /// The text as given.
        text: String,
    },
    /// No `.` between the section and the key.
    #[error("'{text}': expected SECTION.KEY=VALUE, for instance Global.longLoss=0.2 (no '.')")]
    NoSection {
        /// The text as given.
        text: String,
    },
    /// The section, the key or the value is empty, or the section has characters a
    /// section header cannot hold.
    #[error("'{text}': {what}")]
    Malformed {
        /// The text as given.
        text: String,
        /// What is wrong.
        what: &'static str,
    },
}

impl Override {
    /// `SECTION.KEY`, the name a sweep gives the key.
    pub fn path(&self) -> String {
        format!("{}.{}", self.section, self.key)
    }

    /// Parses `SECTION.KEY`, checking what [`FromStr`] checks of the two.
    pub fn parse_path(text: &str) -> Result<(String, String), OverrideError> {
        let (section, key) = text
            .split_once('.')
            .ok_or_else(|| OverrideError::NoSection {
                text: text.to_string(),
            })?;
        let malformed = |what| OverrideError::Malformed {
            text: text.to_string(),
            what,
        };
        let (section, key) = (section.trim(), key.trim());
        if section.is_empty() {
            return Err(malformed("the section is empty"));
        }
        if section.contains(['[', ']', '=', ';', '#']) {
            return Err(malformed(
                "a section name cannot hold '[', ']', '=', ';' or '#'",
            ));
        }
        if key.is_empty() {
            return Err(malformed("the key is empty"));
        }
        if key.contains([';', '#', ':', '=']) || key.starts_with('[') {
            return Err(malformed(
                "a key cannot hold ';', '#', ':' or '=', nor start with '['",
            ));
        }
        Ok((section.to_string(), key.to_string()))
    }

    /// Checks a value as a file line could hold it.
    pub fn check_value(text: &str, value: &str) -> Result<(), OverrideError> {
        let malformed = |what| OverrideError::Malformed {
            text: text.to_string(),
            what,
        };
        if value.trim().is_empty() {
            return Err(malformed("the value is empty"));
        }
        if value.contains(['\n', '\r']) {
            return Err(malformed("the value holds a line break"));
        }
        Ok(())
    }
}

impl FromStr for Override {
    type Err = OverrideError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (path, value) = text.split_once('=').ok_or_else(|| OverrideError::NoValue {
            text: text.to_string(),
        })?;
        let (section, key) = Self::parse_path(path).map_err(|e| match e {
            // The path's own messages quote only the path; quote the whole text.
            OverrideError::NoSection { .. } => OverrideError::NoSection {
                text: text.to_string(),
            },
            OverrideError::Malformed { what, .. } => OverrideError::Malformed {
                text: text.to_string(),
                what,
            },
            other => other,
        })?;
        Self::check_value(text, value)?;
        Ok(Self {
            section,
            key,
            value: value.trim().to_string(),
        })
    }
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}={}", self.section, self.key, self.value)
    }
}

impl Document {
    /// Applies `o`: the value replaces the file's (its line kept, so a refusal points at the
    /// key in the file); a new key takes its section's header line; a new section goes after
    /// the file's last line.
    pub fn apply(&mut self, o: &Override) {
        let end_line = self
            .sections
            .iter()
            .flat_map(|s| std::iter::once(s.line).chain(s.entries.iter().map(|e| e.line)))
            .max()
            .unwrap_or(0)
            + 1;
        let section = match self
            .sections
            .iter()
            .position(|s| s.name.eq_ignore_ascii_case(&o.section))
        {
            Some(i) => &mut self.sections[i],
            None => {
                self.sections.push(Section {
                    name: o.section.clone(),
                    line: end_line,
                    entries: Vec::new(),
                });
                let last = self.sections.len() - 1;
                &mut self.sections[last]
            }
        };
        match section
            .entries
            .iter_mut()
            .find(|e| e.key.eq_ignore_ascii_case(&o.key))
        {
            Some(entry) => entry.value = o.value.clone(),
            None => {
                let line = section.line;
                section.entries.push(Entry {
                    key: o.key.clone(),
                    value: o.value.clone(),
                    line,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_section_key_and_value() {
        let o: Override = "Global.longLoss=0.2".parse().unwrap();
        assert_eq!(
            (o.section.as_str(), o.key.as_str(), o.value.as_str()),
            ("Global", "longLoss", "0.2")
        );
        let o: Override = "UavAgents.3\\behaviour=x.py".parse().unwrap();
        assert_eq!(o.key, "3\\behaviour");
        let o: Override = "Global.initialPos=@Point(1 2)".parse().unwrap();
        assert_eq!(o.value, "@Point(1 2)");
        assert_eq!(o.to_string(), "Global.initialPos=@Point(1 2)");
    }

    #[test]
    fn refuses_what_is_not_section_key_value() {
        assert!(matches!(
            "Global.seed".parse::<Override>(),
            Err(OverrideError::NoValue { .. })
        ));
        assert!(matches!(
            "seed=3".parse::<Override>(),
            Err(OverrideError::NoSection { .. })
        ));
        for bad in [
            ".seed=3",
            "Global.=3",
            "Global.seed=",
            "Global.seed= ",
            "[G].seed=1",
        ] {
            assert!(
                matches!(
                    bad.parse::<Override>(),
                    Err(OverrideError::Malformed { .. })
                ),
                "{bad}"
            );
        }
    }

    #[test]
    fn replaces_adds_and_appends() {
        let text = "[Global]\nmissionType=x\nseed=1\n[UavAgents]\nsize=1\n";
        let mut doc = Document::parse(text, "t.ini").unwrap();
        doc.apply(&"global.SEED=5".parse().unwrap());
        doc.apply(&"Global.duration=3".parse().unwrap());
        doc.apply(&"Behaviour.speed=2".parse().unwrap());
        let global = doc.section("Global").unwrap();
        let seed = global.get("seed").unwrap();
        assert_eq!((seed.value.as_str(), seed.line), ("5", 3));
        assert_eq!(global.get("duration").unwrap().line, 1);
        let behaviour = doc.section("behaviour").unwrap();
        assert_eq!(behaviour.line, 6);
        assert_eq!(behaviour.get("speed").unwrap().value, "2");
    }
}
