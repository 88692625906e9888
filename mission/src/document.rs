//! The INI text as sections of entries with their line numbers.
//!
//! rust-ini reads the text. Two things it does not do the QSettings way are handled here:
//! a `; comment` after a value is part of the value for rust-ini (QSettings drops it), and
//! rust-ini reports no line numbers for keys, so they come from a scan of the raw text.
//! Escapes are off: with them `1\agentId` would read as `1<BEL>gentId`.

use crate::MissionError;
use std::collections::HashMap;

/// One `key=value` line.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The key as written.
    pub key: String,
    /// The value, without a trailing comment or surrounding quotes.
    pub value: String,
    /// 1-based line.
    pub line: usize,
}

/// A section with every entry of every header of that name (compared without case).
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// The name as first written.
    pub name: String,
    /// The line of its first header.
    pub line: usize,
    /// Entries in file order.
    pub entries: Vec<Entry>,
}

/// A parsed mission file.
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    /// The file, for error messages.
    pub file: String,
    /// Sections in file order; keys before any header form a section named `General`.
    pub sections: Vec<Section>,
}

/// Lines of each (section, key), both lowercase, in file order.
type KeyLines = HashMap<(String, String), Vec<usize>>;
/// Line of each section's first header, lowercase.
type HeaderLines = HashMap<String, usize>;

/// Where each key and section header sits in the raw text.
fn line_index(text: &str) -> (KeyLines, HeaderLines) {
    let mut keys = KeyLines::new();
    let mut headers = HashMap::new();
    let mut section = "general".to_string();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with(';') || line.starts_with('#') {
            continue;
        }
        if let Some(rest) = line.strip_prefix('[') {
            section = rest.split(']').next().unwrap_or("").trim().to_lowercase();
            headers.entry(section.clone()).or_insert(i + 1);
            continue;
        }
        // rust-ini splits at the first '=' or ':'.
        if let Some(at) = line.find(['=', ':']) {
            let key = line[..at].trim().to_lowercase();
            keys.entry((section.clone(), key)).or_default().push(i + 1);
        }
    }
    (keys, headers)
}

/// A value the QSettings way: a `;` outside quotes starts a comment; quotes are removed.
pub fn clean_value(raw: &str) -> String {
    let mut in_quotes = false;
    let mut end = raw.len();
    for (i, c) in raw.char_indices() {
        match c {
            '"' => in_quotes = !in_quotes,
            ';' if !in_quotes => {
                end = i;
                break;
            }
            _ => {}
        }
    }
    let value = raw[..end].trim();
    match value.strip_prefix('"').and_then(|v| v.strip_suffix('"')) {
        Some(inner) => inner.to_string(),
        None => value.to_string(),
    }
}

/// Lines rust-ini would misreport (an unclosed header runs on to the end of the file) or
/// take silently.
fn refuse_malformed_lines(text: &str, file: &str) -> Result<(), MissionError> {
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        let problem = if line.is_empty() || line.starts_with(';') || line.starts_with('#') {
            None
        } else if line.starts_with('[') {
            (!line.ends_with(']')).then_some("a section header: expected '[Name]'")
        } else if !line.contains('=') {
            Some("expected 'key=value', a '[Section]' header or a '; comment'")
        } else if line.starts_with('=') {
            Some("a value without a key: expected 'key=value'")
        } else {
            None
        };
        if let Some(detail) = problem {
            return Err(MissionError::Syntax {
                file: file.to_string(),
                line: i + 1,
                detail: format!("not a valid INI line, {detail}: '{line}'"),
            });
        }
    }
    Ok(())
}

impl Document {
    /// Parses `text` (the contents of `file`).
    pub fn parse(text: &str, file: &str) -> Result<Self, MissionError> {
        refuse_malformed_lines(text, file)?;
        let options = ini::ParseOption {
            enabled_quote: false,
            enabled_escape: false,
            ..Default::default()
        };
        let ini = ini::Ini::load_from_str_opt(text, options).map_err(|e| MissionError::Syntax {
            file: file.to_string(),
            line: e.line,
            detail: format!("not a valid INI line ({})", e.msg),
        })?;
        let (key_lines, header_lines) = line_index(text);
        let mut used: HashMap<(String, String), usize> = HashMap::new();
        let mut sections: Vec<Section> = Vec::new();
        for (name, properties) in ini.iter() {
            // rust-ini always has a section for keys before any header, mostly empty.
            if name.is_none() && properties.is_empty() {
                continue;
            }
            let name = name.unwrap_or("General");
            let lower = name.to_lowercase();
            let position = match sections.iter().position(|s| s.name.to_lowercase() == lower) {
                Some(p) => p,
                None => {
                    sections.push(Section {
                        name: name.to_string(),
                        line: header_lines.get(&lower).copied().unwrap_or(1),
                        entries: Vec::new(),
                    });
                    sections.len() - 1
                }
            };
            for (key, value) in properties.iter() {
                let id = (lower.clone(), key.trim().to_lowercase());
                let nth = used.entry(id.clone()).or_insert(0);
                let line = key_lines
                    .get(&id)
                    .and_then(|lines| lines.get(*nth))
                    .copied()
                    .unwrap_or(sections[position].line);
                *nth += 1;
                sections[position].entries.push(Entry {
                    key: key.trim().to_string(),
                    value: clean_value(value),
                    line,
                });
            }
        }
        for section in &mut sections {
            section.entries.sort_by_key(|e| e.line);
        }
        let document = Self {
            file: file.to_string(),
            sections,
        };
        document.refuse_duplicate_keys()?;
        Ok(document)
    }

    /// The section named `name` (without case).
    pub fn section(&self, name: &str) -> Option<&Section> {
        self.sections
            .iter()
            .find(|s| s.name.eq_ignore_ascii_case(name))
    }

    fn refuse_duplicate_keys(&self) -> Result<(), MissionError> {
        for section in &self.sections {
            let mut seen: HashMap<String, usize> = HashMap::new();
            for entry in &section.entries {
                if let Some(first_line) = seen.insert(entry.key.to_lowercase(), entry.line) {
                    return Err(MissionError::DuplicateKey {
                        file: self.file.clone(),
                        line: entry.line,
                        section: section.name.clone(),
                        key: entry.key.clone(),
                        first_line,
                    });
                }
            }
        }
        Ok(())
    }
}

impl Section {
    /// The entry `key` (without case).
    pub fn get(&self, key: &str) -> Option<&Entry> {
        self.entries
            .iter()
            .find(|e| e.key.eq_ignore_ascii_case(key))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qsettings_comments_and_quotes() {
        assert_eq!(
            clean_value("false ; start simulation automatically"),
            "false"
        );
        assert_eq!(clean_value("1;"), "1");
        assert_eq!(clean_value("\"a;b\" ; c"), "a;b");
        assert_eq!(clean_value("@Point(0 0)"), "@Point(0 0)");
    }

    #[test]
    fn array_keys_keep_their_backslash_and_lines() {
        let text = "[Global]\nmissionType=x\n\n[UavAgents]\nsize=1 ; n\n1\\agentId=1;\n1\\initialPos=@Point(0 0)\n";
        let doc = Document::parse(text, "t.ini").unwrap();
        let agents = doc.section("uavagents").unwrap();
        assert_eq!(agents.line, 4);
        let e = agents.get("1\\agentId").unwrap();
        assert_eq!((e.value.as_str(), e.line), ("1", 6));
        assert_eq!(agents.get("size").unwrap().value, "1");
        assert_eq!(agents.get("1\\initialPos").unwrap().line, 7);
    }

    #[test]
    fn duplicate_keys_are_refused_with_both_lines() {
        let text = "[Global]\nseed=1\nseed=2\n";
        let err = Document::parse(text, "d.ini").unwrap_err().to_string();
        assert_eq!(err, "d.ini:3: [Global] seed is already set on line 2");
    }

    #[test]
    fn syntax_errors_have_a_line() {
        let err = Document::parse("[Global]\nseed=1\n[broken\n", "s.ini").unwrap_err();
        assert!(matches!(err, MissionError::Syntax { line: 3, .. }), "{err}");
    }
}
