//! The keys of one place, a whole section or one entry of a QSettings array (`size=N`,
//! `i\field=value`), and the checks every place shares: unknown keys, required keys,
//! unique ids, and the array's own (its size, entries outside it, entries missing).

use super::bounds;
use super::context::{At, Ctx};
use crate::MissionError;
use crate::document::{Entry, Section};
use std::collections::{BTreeMap, HashMap};

/// The keys of a whole section, or of one array entry (`3\agentId` read as `agentId`).
pub struct Keys<'a> {
    /// The section they stand in.
    pub section: &'a Section,
    /// The array entry's 1-based index; `None` for a whole section.
    pub index: Option<usize>,
    /// The first line (the header's, or the entry's first key's): where a missing key is
    /// reported.
    pub line: usize,
    /// Each key without its index, with its entry, in file order.
    pub fields: Vec<(&'a str, &'a Entry)>,
}

impl<'a> Keys<'a> {
    /// Every key of `section`.
    pub fn whole(section: &'a Section) -> Self {
        Self {
            section,
            index: None,
            line: section.line,
            fields: section
                .entries
                .iter()
                .map(|e| (e.key.as_str(), e))
                .collect(),
        }
    }

    /// What stands before a field in its key: `3\` in an array, nothing in a section.
    pub fn prefix(&self) -> String {
        self.index.map(|i| format!("{i}\\")).unwrap_or_default()
    }

    /// The entry of `field` (without case).
    pub fn get(&self, field: &str) -> Option<&'a Entry> {
        self.fields
            .iter()
            .find(|(f, _)| f.eq_ignore_ascii_case(field))
            .map(|(_, e)| *e)
    }

    /// Where `entry` stands, for errors.
    pub fn at(&self, entry: &'a Entry) -> At<'a> {
        At::of(self.section, entry)
    }

    /// `field` read by `read`, or `default` when it is not written.
    pub fn read<T>(
        &self,
        field: &str,
        default: T,
        read: impl FnOnce(At<'a>, &'a str) -> Result<T, MissionError>,
    ) -> Result<T, MissionError> {
        match self.get(field) {
            Some(e) => read(self.at(e), &e.value),
            None => Ok(default),
        }
    }

    /// The refusal of a place without `field`.
    pub fn missing(&self, ctx: &Ctx, field: &str, expected: &str) -> MissionError {
        let key = format!("{}{field}", self.prefix());
        ctx.missing_key(&self.section.name, self.line, &key, expected)
    }

    /// The entry of `field`, which must be written.
    pub fn required(
        &self,
        ctx: &Ctx,
        field: &str,
        expected: &str,
    ) -> Result<&'a Entry, MissionError> {
        self.get(field)
            .ok_or_else(|| self.missing(ctx, field, expected))
    }

    /// The `@Point(x y)` of `field`, m, which must be written; `what` says what the point
    /// is when it is missing.
    pub fn required_point(
        &self,
        ctx: &Ctx,
        field: &str,
        what: &str,
    ) -> Result<[f64; 2], MissionError> {
        let entry = self.required(ctx, field, &format!("{what} @Point(x y) in metres"))?;
        ctx.point(self.at(entry), &entry.value)
    }

    /// Refuses the first field that is none of `known` (a typo, usually), listing them.
    pub fn refuse_unknown<S: AsRef<str>>(
        &self,
        ctx: &Ctx,
        known: &[S],
    ) -> Result<(), MissionError> {
        let is_known = |field: &str| known.iter().any(|k| k.as_ref().eq_ignore_ascii_case(field));
        match self.fields.iter().find(|(field, _)| !is_known(field)) {
            Some((_, entry)) => {
                let prefix = self.prefix();
                let expected: Vec<String> = known
                    .iter()
                    .map(|k| format!("{prefix}{}", k.as_ref()))
                    .collect();
                Err(ctx.unknown_key(self.at(entry), &expected))
            }
            None => Ok(()),
        }
    }
}

/// The ids a section has given out, with the line of each, to refuse a second use.
#[derive(Default)]
pub struct UniqueIds {
    first_line: HashMap<u32, usize>,
}

impl UniqueIds {
    /// Takes the id of `keys`' `field`, which must be written.
    pub fn claim_required(
        &mut self,
        ctx: &Ctx,
        keys: &Keys,
        field: &str,
        expected: &str,
    ) -> Result<u32, MissionError> {
        let entry = keys.required(ctx, field, expected)?;
        let id = ctx.id(keys.at(entry), &entry.value)?;
        self.claim(ctx, keys.at(entry), id)?;
        Ok(id)
    }

    /// Takes `id`, written at `at`; refused when an earlier entry took it.
    pub fn claim(&mut self, ctx: &Ctx, at: At, id: u32) -> Result<(), MissionError> {
        match self.first_line.insert(id, at.line) {
            Some(first_line) => Err(ctx.duplicate_id(at, id, first_line)),
            None => Ok(()),
        }
    }
}

/// Splits `size=N` and `i\field=value` keys into entries 1..=N, in index order; refuses a
/// missing or bad `size`, keys of no entry, entries outside 1..=N and entries not written.
/// `fields` are listed when a key is not an entry's; `first_key` names a missing entry.
pub fn array<'a>(
    ctx: &Ctx,
    section: &'a Section,
    first_key: &str,
    fields: &[&str],
) -> Result<Vec<Keys<'a>>, MissionError> {
    let (size_entry, size) = array_size(ctx, section)?;
    let by_index = entries_by_index(ctx, section, size, fields)?;
    // Every index is in 1..=size, so the count of those missing needs no list of them.
    let missing_count = size - by_index.len();
    if missing_count > 0 {
        let missing: Vec<usize> = (1..=size)
            .filter(|i| !by_index.contains_key(i))
            .take(bounds::MISSING_LISTED)
            .collect();
        return Err(MissionError::MissingEntries {
            file: ctx.file.to_string(),
            line: size_entry.line,
            section: section.name.clone(),
            size,
            more: missing_count - missing.len(),
            missing,
            first_key: first_key.to_string(),
        });
    }
    Ok(by_index.into_values().collect())
}

/// The `size` entry and its value, in [`bounds::ARRAY_SIZE`]: checked before anything is
/// sized from it.
fn array_size<'a>(ctx: &Ctx, section: &'a Section) -> Result<(&'a Entry, usize), MissionError> {
    let size_entry =
        Keys::whole(section).required(ctx, "size", "the number of entries (size=N)")?;
    let size = ctx.whole_in(
        At::of(section, size_entry),
        &size_entry.value,
        bounds::ARRAY_SIZE,
        "a whole number of entries",
    )?;
    Ok((size_entry, size))
}

/// Every key but `size` grouped by its index, which must lie in 1..=`size`.
fn entries_by_index<'a>(
    ctx: &Ctx,
    section: &'a Section,
    size: usize,
    fields: &[&str],
) -> Result<BTreeMap<usize, Keys<'a>>, MissionError> {
    let mut by_index: BTreeMap<usize, Keys<'a>> = BTreeMap::new();
    for entry in &section.entries {
        if entry.key.eq_ignore_ascii_case("size") {
            continue;
        }
        let parsed = entry
            .key
            .split_once('\\')
            .and_then(|(i, field)| i.parse::<usize>().ok().map(|i| (i, field)));
        let Some((index, field)) = parsed else {
            let expected: Vec<String> = std::iter::once("size".to_string())
                .chain(fields.iter().map(|f| format!("N\\{f}")))
                .collect();
            return Err(ctx.unknown_key(At::of(section, entry), &expected));
        };
        if index == 0 || index > size {
            return Err(MissionError::EntryOutOfRange {
                file: ctx.file.to_string(),
                line: entry.line,
                section: section.name.clone(),
                key: entry.key.clone(),
                index,
                size,
            });
        }
        let slot = by_index.entry(index).or_insert(Keys {
            section,
            index: Some(index),
            line: entry.line,
            fields: Vec::new(),
        });
        slot.fields.push((field, entry));
    }
    Ok(by_index)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::Document;
    use model::mission::{BehaviourCatalog, ParamSpec};
    use std::path::Path;

    struct NoBehaviours;

    impl BehaviourCatalog for NoBehaviours {
        fn params_of(&self, _: &str) -> Option<&'static [ParamSpec]> {
            None
        }
        fn names(&self) -> Vec<&'static str> {
            Vec::new()
        }
    }

    fn ctx() -> Ctx<'static> {
        Ctx {
            file: "k.ini",
            base_dir: Path::new("."),
            catalog: &NoBehaviours,
        }
    }

    fn refusal(text: &str) -> String {
        let doc = Document::parse(text, "k.ini").unwrap();
        let section = &doc.sections[0];
        let ctx = ctx();
        let result = array(&ctx, section, "id", &["id", "name"]).and_then(|items| {
            let mut ids = UniqueIds::default();
            for item in &items {
                item.refuse_unknown(&ctx, &["id", "name"])?;
                ids.claim_required(&ctx, item, "id", "an id")?;
            }
            Ok(())
        });
        result.unwrap_err().to_string()
    }

    #[test]
    fn array_entries_are_checked_once_for_every_section() {
        assert_eq!(
            refusal("[A]\nsize=2\n1\\id=1\n"),
            "k.ini:2: [A] size=2 but entries 2 are missing: expected keys such as 2\\id for each of 1..=2"
        );
        assert_eq!(
            refusal("[A]\nsize=1\n1\\id=1\n1\\nam=x\n"),
            "k.ini:4: [A] unknown key '1\\nam': expected one of 1\\id, 1\\name"
        );
        assert_eq!(
            refusal("[A]\nsize=1\nid=1\n"),
            "k.ini:3: [A] unknown key 'id': expected one of size, N\\id, N\\name"
        );
        assert_eq!(
            refusal("[A]\nsize=2\n1\\id=4\n2\\id=4\n"),
            "k.ini:4: [A] 2\\id: id 4 is already used on line 3"
        );
        assert_eq!(
            refusal("[A]\nsize=1\n1\\name=x\n"),
            "k.ini:3: [A] has no 1\\id: expected an id"
        );
        assert_eq!(
            refusal("[A]\nsize=0\n"),
            "k.ini:2: [A] size: expected a whole number of entries, found '0' (range: from 1 to 10000)"
        );
    }

    #[test]
    fn a_whole_section_reads_its_keys_without_a_prefix() {
        let doc = Document::parse("[A]\nx=2\n", "k.ini").unwrap();
        let keys = Keys::whole(&doc.sections[0]);
        let ctx = ctx();
        let number = |at, v: &str| ctx.heading(at, v);
        assert_eq!(keys.read("X", 0.0, number).unwrap(), 2.0);
        assert_eq!(keys.read("y", 7.0, number).unwrap(), 7.0);
        assert_eq!(
            keys.required_point(&ctx, "p", "the point")
                .unwrap_err()
                .to_string(),
            "k.ini:1: [A] has no p: expected the point @Point(x y) in metres"
        );
    }
}
