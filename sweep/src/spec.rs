//! What a sweep is asked for: the seeds (`--seeds 1..10`, `--seeds 1,5,9`) and the values
//! of each swept key (`--set Global.longLoss=0,0.2,0.4`), checked before anything runs.

use mission::{Override, OverrideError};

/// The most runs one sweep may plan (combinations × seeds).
pub const MAX_RUNS: usize = 100_000;
/// The most runs at a time (`--jobs`).
pub const MAX_JOBS: usize = 64;

/// One swept key and the values it takes, in the order given.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweptKey {
    /// The section, as given (`Global`).
    pub section: String,
    /// The key, as given (`longLoss`).
    pub key: String,
    /// Its values, in the order given, none twice.
    pub values: Vec<String>,
}

impl SweptKey {
    /// `SECTION.KEY`.
    pub fn path(&self) -> String {
        format!("{}.{}", self.section, self.key)
    }

    /// The override that gives this key its `index`th value.
    pub fn set(&self, index: usize) -> Override {
        Override {
            section: self.section.clone(),
            key: self.key.clone(),
            value: self.values[index].clone(),
        }
    }
}

/// Why a `--seeds`, `--set` or `--jobs` argument is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SpecError {
    /// `--seeds` is neither `A..B` nor a list of whole numbers.
    #[error("--seeds '{text}': {why} (expected A..B, both included, or a list such as 1,5,9; seeds from 0 to {max})", max = u64::MAX)]
    Seeds {
        /// The argument as given.
        text: String,
        /// What is wrong.
        why: String,
    },
    /// `--set` is not `SECTION.KEY=V1,V2,...`.
    #[error("--set {0}")]
    Set(#[from] OverrideError),
    /// A value is given twice for one key.
    #[error("--set {path}: the value '{value}' is given twice")]
    RepeatedValue {
        /// `SECTION.KEY`.
        path: String,
        /// The value.
        value: String,
    },
    /// One key is swept by two `--set` arguments.
    #[error("--set {path}: the key is already swept by another --set (give all its values in one)")]
    RepeatedKey {
        /// `SECTION.KEY`.
        path: String,
    },
    /// Too many runs.
    #[error(
        "the sweep has {runs} runs ({combinations} combinations × {seeds} seeds): at most {MAX_RUNS}"
    )]
    TooManyRuns {
        /// Combinations × seeds.
        runs: u128,
        /// Combinations of values.
        combinations: u128,
        /// Seeds.
        seeds: usize,
    },
    /// `--jobs` outside 1..=MAX_JOBS.
    #[error("--jobs {0}: expected from 1 to {MAX_JOBS} runs at a time")]
    Jobs(usize),
}

/// Parses `--seeds`: `A..B` (both included, A ≤ B) or `S1,S2,...` (none twice).
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, SpecError> {
    let refuse = |why: String| SpecError::Seeds {
        text: text.to_string(),
        why,
    };
    let seed = |s: &str| {
        s.trim()
            .parse::<u64>()
            .map_err(|_| refuse(format!("'{}' is not a whole number from 0", s.trim())))
    };
    if let Some((a, b)) = text.split_once("..") {
        let (first, last) = (seed(a)?, seed(b.strip_prefix('=').unwrap_or(b))?);
        if first > last {
            return Err(refuse(format!("{first} is above {last}")));
        }
        let count = u128::from(last - first) + 1;
        if count > MAX_RUNS as u128 {
            return Err(refuse(format!("{count} seeds: at most {MAX_RUNS}")));
        }
        return Ok((first..=last).collect());
    }
    let mut seeds = Vec::new();
    for part in text.split(',') {
        let s = seed(part)?;
        if seeds.contains(&s) {
            return Err(refuse(format!("{s} is given twice")));
        }
        seeds.push(s);
    }
    Ok(seeds)
}

/// Splits a `--set` value list at commas; `\,` is a comma inside a value (as in
/// `faults=propeller@5\,battery@9`).
fn split_values(list: &str) -> Vec<String> {
    let mut values = vec![String::new()];
    let mut chars = list.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&',') => {
                chars.next();
                if let Some(v) = values.last_mut() {
                    v.push(',');
                }
            }
            ',' => values.push(String::new()),
            c => {
                if let Some(v) = values.last_mut() {
                    v.push(c);
                }
            }
        }
    }
    values.into_iter().map(|v| v.trim().to_string()).collect()
}

/// Parses one `--set SECTION.KEY=V1,V2,...`.
pub fn parse_set(text: &str) -> Result<SweptKey, SpecError> {
    let (path, list) = text.split_once('=').ok_or_else(|| OverrideError::NoValue {
        text: text.to_string(),
    })?;
    let (section, key) = Override::parse_path(path)?;
    let mut values: Vec<String> = Vec::new();
    for value in split_values(list) {
        Override::check_value(text, &value)?;
        if values.contains(&value) {
            return Err(SpecError::RepeatedValue {
                path: format!("{section}.{key}"),
                value,
            });
        }
        values.push(value);
    }
    Ok(SweptKey {
        section,
        key,
        values,
    })
}

/// Parses every `--set`, refusing a key swept twice (sections and keys without case).
pub fn parse_sets(texts: &[String]) -> Result<Vec<SweptKey>, SpecError> {
    let mut keys: Vec<SweptKey> = Vec::new();
    for text in texts {
        let swept = parse_set(text)?;
        if keys.iter().any(|k| {
            k.section.eq_ignore_ascii_case(&swept.section) && k.key.eq_ignore_ascii_case(&swept.key)
        }) {
            return Err(SpecError::RepeatedKey { path: swept.path() });
        }
        keys.push(swept);
    }
    Ok(keys)
}

/// Checks `--jobs`.
pub fn check_jobs(jobs: usize) -> Result<usize, SpecError> {
    if (1..=MAX_JOBS).contains(&jobs) {
        Ok(jobs)
    } else {
        Err(SpecError::Jobs(jobs))
    }
}

/// Checks that combinations × seeds stays within [`MAX_RUNS`].
pub fn check_size(keys: &[SweptKey], seeds: usize) -> Result<usize, SpecError> {
    let combinations = keys
        .iter()
        .fold(1_u128, |n, k| n.saturating_mul(k.values.len() as u128));
    let runs = combinations.saturating_mul(seeds as u128);
    if runs > MAX_RUNS as u128 {
        return Err(SpecError::TooManyRuns {
            runs,
            combinations,
            seeds,
        });
    }
    Ok(runs as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_as_a_range_or_a_list() {
        assert_eq!(parse_seeds("1..4").unwrap(), vec![1, 2, 3, 4]);
        assert_eq!(parse_seeds("3..=3").unwrap(), vec![3]);
        assert_eq!(parse_seeds("1,5,9").unwrap(), vec![1, 5, 9]);
        assert_eq!(parse_seeds(" 7 ").unwrap(), vec![7]);
        let max = u64::MAX.to_string();
        assert_eq!(
            parse_seeds(&format!("{max}..{max}")).unwrap(),
            vec![u64::MAX]
        );
    }

    #[test]
    fn bad_seeds_are_refused() {
        for bad in [
            "",
            "a..3",
            "5..2",
            "1,,2",
            "1,2,1",
            "-1",
            "0..100000",
            "1.5",
        ] {
            assert!(
                matches!(parse_seeds(bad), Err(SpecError::Seeds { .. })),
                "{bad}"
            );
        }
        assert!(parse_seeds("0..99999").is_ok());
    }

    #[test]
    fn sets_split_at_commas_with_escapes() {
        let k = parse_set("Global.longLoss=0, 0.2,0.4").unwrap();
        assert_eq!(k.path(), "Global.longLoss");
        assert_eq!(k.values, ["0", "0.2", "0.4"]);
        let k = parse_set("UavAgents.4\\faults=propeller@5\\,battery@9,none@1").unwrap();
        assert_eq!(k.key, "4\\faults");
        assert_eq!(k.values, ["propeller@5,battery@9", "none@1"]);
        assert_eq!(k.set(1).to_string(), "UavAgents.4\\faults=none@1");
    }

    #[test]
    fn bad_sets_are_refused() {
        for bad in [
            "Global.longLoss",
            "longLoss=1",
            "Global.=1",
            "Global.x=1,,2",
            "Global.x=",
        ] {
            assert!(matches!(parse_set(bad), Err(SpecError::Set(_))), "{bad}");
        }
        assert!(matches!(
            parse_set("Global.x=1,2,1"),
            Err(SpecError::RepeatedValue { .. })
        ));
        let texts = ["Global.seed=1".to_string(), "global.SEED=2".to_string()];
        assert!(matches!(
            parse_sets(&texts),
            Err(SpecError::RepeatedKey { .. })
        ));
    }

    #[test]
    fn jobs_and_size_have_ranges() {
        assert!(check_jobs(0).is_err() && check_jobs(65).is_err());
        assert_eq!(check_jobs(64).unwrap(), 64);
        let keys = vec![
            parse_set("G.a=1,2,3").unwrap(),
            parse_set("G.b=x,y").unwrap(),
        ];
        assert_eq!(check_size(&keys, 10).unwrap(), 60);
        assert!(matches!(
            check_size(&keys, MAX_RUNS),
            Err(SpecError::TooManyRuns { runs: 600_000, .. })
        ));
    }
}
