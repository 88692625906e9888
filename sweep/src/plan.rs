//! The runs of a sweep: every combination of the swept values (the first key changes
//! slowest), each with every seed, and the folder each run's results go to.

use crate::spec::SweptKey;
use mission::Override;
use std::path::PathBuf;

/// One run of the sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlannedRun {
    /// Index of its combination in [`Plan::combinations`].
    pub combination: usize,
    /// The seed.
    pub seed: u64,
    /// Its results folder, relative to the sweep's folder: `runs/longLoss=0.2/seed-3`.
    pub dir: PathBuf,
}

/// Every run of a sweep, in the order they are run and listed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    /// The swept keys, in the order given.
    pub keys: Vec<SweptKey>,
    /// Column names of the keys in tables and folder names: the key alone, or
    /// `Section.key` where two swept keys share a name.
    pub labels: Vec<String>,
    /// Every combination: the index of each key's value.
    pub combinations: Vec<Vec<usize>>,
    /// Every run.
    pub runs: Vec<PlannedRun>,
}

impl Plan {
    /// Plans `keys` × `seeds`.
    pub fn new(keys: Vec<SweptKey>, seeds: &[u64]) -> Self {
        let labels = labels(&keys);
        let combinations = combinations(&keys);
        let mut runs = Vec::with_capacity(combinations.len() * seeds.len());
        for (c, combination) in combinations.iter().enumerate() {
            let folder = combination_folder(&keys, &labels, combination);
            for &seed in seeds {
                runs.push(PlannedRun {
                    combination: c,
                    seed,
                    dir: PathBuf::from("runs")
                        .join(&folder)
                        .join(format!("seed-{seed}")),
                });
            }
        }
        Self {
            keys,
            labels,
            combinations,
            runs,
        }
    }

    /// The values of combination `c`, one per key.
    pub fn values(&self, c: usize) -> Vec<&str> {
        self.combinations[c]
            .iter()
            .zip(&self.keys)
            .map(|(&v, key)| key.values[v].as_str())
            .collect()
    }

    /// The overrides that make combination `c`.
    pub fn overrides(&self, c: usize) -> Vec<Override> {
        self.combinations[c]
            .iter()
            .zip(&self.keys)
            .map(|(&v, key)| key.set(v))
            .collect()
    }

    /// Combination `c` as a person reads it: `longLoss=0.2, recovery=false` (or `mission`
    /// when nothing is swept).
    pub fn describe(&self, c: usize) -> String {
        if self.keys.is_empty() {
            return "the mission as written".to_string();
        }
        self.labels
            .iter()
            .zip(self.values(c))
            .map(|(label, value)| format!("{label}={value}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Each key's label: the key alone unless another swept key has the same name.
fn labels(keys: &[SweptKey]) -> Vec<String> {
    keys.iter()
        .map(|k| {
            let shared = keys
                .iter()
                .filter(|other| other.key.eq_ignore_ascii_case(&k.key))
                .count()
                > 1;
            if shared { k.path() } else { k.key.clone() }
        })
        .collect()
}

/// The cartesian product of the keys' values, the last key changing fastest.
fn combinations(keys: &[SweptKey]) -> Vec<Vec<usize>> {
    let mut all: Vec<Vec<usize>> = vec![Vec::new()];
    for key in keys {
        all = all
            .into_iter()
            .flat_map(|prefix| {
                (0..key.values.len()).map(move |v| {
                    let mut next = prefix.clone();
                    next.push(v);
                    next
                })
            })
            .collect();
    }
    all
}

/// `longLoss=0.2,recovery=false`; `all` when nothing is swept.
fn combination_folder(keys: &[SweptKey], labels: &[String], combination: &[usize]) -> String {
    if keys.is_empty() {
        return "all".to_string();
    }
    combination
        .iter()
        .zip(keys.iter().zip(labels))
        .map(|(&v, (key, label))| format!("{}={}", escape(label), escape(&key.values[v])))
        .collect::<Vec<_>>()
        .join(",")
}

/// A name part that is safe in a path and keeps the separators `=` and `,` unambiguous:
/// other characters than letters, digits and `-_.+@()` as `%XX`, and a leading `.`.
fn escape(text: &str) -> String {
    let mut out = String::new();
    for (i, byte) in text.bytes().enumerate() {
        let keep = byte.is_ascii_alphanumeric()
            || matches!(byte, b'-' | b'_' | b'+' | b'@' | b'(' | b')')
            || (byte == b'.' && i > 0);
        if keep {
            out.push(byte as char);
        } else {
            out.push_str(&format!("%{byte:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::parse_set;

    fn plan(sets: &[&str], seeds: &[u64]) -> Plan {
        Plan::new(sets.iter().map(|s| parse_set(s).unwrap()).collect(), seeds)
    }

    #[test]
    fn every_combination_with_every_seed() {
        let p = plan(
            &["Global.longLoss=0,0.2", "Behaviour.recovery=true,false"],
            &[1, 2],
        );
        assert_eq!(p.combinations.len(), 4);
        assert_eq!(p.runs.len(), 8);
        assert_eq!(p.values(1), ["0", "false"]);
        assert_eq!(
            p.runs[3].dir,
            PathBuf::from("runs/longLoss=0,recovery=false/seed-2")
        );
        assert_eq!(p.describe(2), "longLoss=0.2, recovery=true");
        assert_eq!(p.overrides(2)[1].to_string(), "Behaviour.recovery=true");
    }

    #[test]
    fn nothing_swept_is_one_combination() {
        let p = plan(&[], &[4, 5]);
        assert_eq!(p.combinations, vec![Vec::<usize>::new()]);
        assert_eq!(p.runs[1].dir, PathBuf::from("runs/all/seed-5"));
    }

    #[test]
    fn shared_key_names_keep_their_section_and_odd_characters_are_escaped() {
        let p = plan(
            &[
                "Global.speed=1",
                "Behaviour.speed=2",
                "UavAgents.1\\x=a/b,..",
            ],
            &[1],
        );
        assert_eq!(p.labels, ["Global.speed", "Behaviour.speed", "1\\x"]);
        assert_eq!(
            p.runs[0].dir,
            PathBuf::from("runs/Global.speed=1,Behaviour.speed=2,1%5Cx=a%2Fb/seed-1")
        );
        assert!(p.runs[1].dir.to_str().unwrap().contains("1%5Cx=%2E./"));
    }
}
