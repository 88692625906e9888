//! The gathered results: one row per run read from its `summary.json` and `timing.json`
//! (`sweep.csv`), and per combination the statistics of every number over its completed
//! runs (`summary.csv`, `summary.json`).

use crate::plan::Plan;
use crate::stats::Stats;
use model::outcome::{DeathCause, cause_name};
use serde::Serialize;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// How a run ended, as `summary.json` says, or that it left none.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// `completed`, `failed` or `interrupted`.
    pub end: String,
    /// Why it failed: the world's `failure`, or what happened to a run without results.
    pub failure: Option<String>,
}

/// One run's line of `sweep.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Index of the run in [`Plan::runs`].
    pub run: usize,
    /// How it ended.
    pub outcome: Outcome,
    /// One value per [`metric_names`] entry, as written in the run's files (`None`: the
    /// run has no such number, for instance no coverage without areas).
    pub metrics: Vec<Option<serde_json::Number>>,
}

impl Row {
    /// A run that left no `summary.json`: its numbers are empty.
    pub fn without_results(run: usize, failure: String) -> Self {
        Self {
            run,
            outcome: Outcome {
                end: "failed".into(),
                failure: Some(failure),
            },
            metrics: vec![None; metric_names().len()],
        }
    }

    /// Reads the row of the run whose results are in `dir`.
    pub fn read(run: usize, dir: &Path) -> Result<Self, String> {
        let summary = read_json(&dir.join("summary.json"))?;
        // timing.json holds only the wall time; a run without it still has its row.
        let timing = read_json(&dir.join("timing.json")).unwrap_or(Value::Null);
        let end = summary["end"]
            .as_str()
            .ok_or_else(|| format!("{}: no 'end'", dir.join("summary.json").display()))?
            .to_string();
        let failure = summary["failure"].as_str().map(str::to_string);
        Ok(Self {
            run,
            outcome: Outcome { end, failure },
            metrics: metrics_of(&summary, &timing),
        })
    }
}

fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: not JSON: {e}", path.display()))
}

/// The radio counters of `summary.json`'s `radio_totals`, in the order the results write
/// them (a test checks the list against the counters).
const RADIO: [&str; 10] = [
    "sent",
    "delivered",
    "lost_out_of_range",
    "lost_loss_draw",
    "lost_receiver_dead",
    "refused_over_size",
    "refused_over_rate",
    "rejected_malformed_uplink",
    "received",
    "received_malformed",
];

/// The causes of loss the `logDistance` radio model adds to `radio_totals` (left out there
/// when zero, so a run of that model reads a missing cause as 0).
const RADIO_CAUSES: [&str; 6] = [
    "lost_below_sensitivity",
    "lost_blocked",
    "lost_faded",
    "lost_collided",
    "lost_queue_overflow",
    "lost_channel_access",
];

/// The swarm metrics of `summary.json`'s `swarm` (with `swarmMetrics=true`).
const SWARM: [&str; 8] = [
    "mean_order",
    "min_distance_m",
    "max_pairs_within_safety",
    "mean_union",
    "min_union",
    "mean_algebraic_connectivity",
    "min_algebraic_connectivity",
    "mean_neighbours",
];

/// Columns that only some missions have: the `logDistance` model's causes of loss, and the
/// swarm metrics. `sweep.csv` writes a group when some run of the sweep has it, so that the
/// table of a mission without them keeps its columns.
const OPTIONAL: [(&str, usize); 2] = [("radio_causes", RADIO_CAUSES.len()), ("swarm", SWARM.len())];

/// Coverage numbers, as `summary.json` names them under `coverage`.
const COVERAGE: [(&str, &str); 8] = [
    ("coverage_fraction", "total_fraction"),
    ("time_to_90_s", "time_to_90_s"),
    ("time_to_99_s", "time_to_99_s"),
    ("time_to_100_s", "time_to_100_s"),
    ("lost_area_m2", "lost_area_m2"),
    ("recovered_area_m2", "recovered_area_m2"),
    ("pictures_taken", "pictures_taken"),
    ("pictures_delivered", "pictures_delivered"),
];

/// The numbers of a row, in column order: the UAVs, alive and dead by cause, coverage,
/// radio totals (and the `logDistance` causes), closest approach, simulated time, the swarm
/// metrics, and the wall time last (the one number that differs between machines).
pub fn metric_names() -> Vec<String> {
    let mut names = vec!["uavs".to_string(), "alive".to_string()];
    names.extend(DeathCause::ALL.map(|c| format!("dead_{}", cause_name(c))));
    names.extend(COVERAGE.map(|(name, _)| name.to_string()));
    names.extend(RADIO.map(|f| format!("radio_{f}")));
    names.extend(RADIO_CAUSES.map(|f| format!("radio_{f}")));
    names.push("closest_approach_m".into());
    names.push("sim_time_s".into());
    names.extend(SWARM.map(|f| format!("swarm_{f}")));
    names.push("wall_s".into());
    names
}

/// Where each optional group of [`OPTIONAL`] starts in [`metric_names`].
fn optional_ranges() -> [core::ops::Range<usize>; 2] {
    let names = metric_names();
    let start = |first: &str| names.iter().position(|n| n == first).unwrap_or(names.len());
    let causes = start("radio_lost_below_sensitivity");
    let swarm = start("swarm_mean_order");
    [causes..causes + OPTIONAL[0].1, swarm..swarm + OPTIONAL[1].1]
}

/// The columns of [`metric_names`] that `rows` write: every one but an optional group no
/// row has a value in.
pub fn present_metrics(rows: &[Row]) -> Vec<usize> {
    let groups = optional_ranges();
    (0..metric_names().len())
        .filter(|m| {
            groups.iter().find(|g| g.contains(m)).is_none_or(|g| {
                rows.iter()
                    .any(|r| g.clone().any(|k| r.metrics[k].is_some()))
            })
        })
        .collect()
}

fn number(v: &Value) -> Option<serde_json::Number> {
    match v {
        Value::Number(n) => Some(n.clone()),
        _ => None,
    }
}

fn count(n: usize) -> Option<serde_json::Number> {
    Some(serde_json::Number::from(n as u64))
}

fn metrics_of(summary: &Value, timing: &Value) -> Vec<Option<serde_json::Number>> {
    let agents = summary["agents"]
        .as_array()
        .map(Vec::as_slice)
        .unwrap_or(&[]);
    let mut out = vec![count(agents.len()), number(&summary["agents_alive"])];
    for cause in DeathCause::ALL {
        let name = cause_name(cause);
        out.push(count(
            agents
                .iter()
                .filter(|a| a["status"] != "alive" && a["cause"] == name)
                .count(),
        ));
    }
    let coverage = &summary["coverage"];
    out.extend(COVERAGE.map(|(_, field)| number(&coverage[field])));
    let radio = &summary["radio_totals"];
    out.extend(RADIO.map(|f| number(&radio[f])));
    // A run of the `logDistance` model has channel totals; its zero causes are left out.
    let causes = !summary["radio_channel_totals"].is_null();
    out.extend(RADIO_CAUSES.map(|f| match &radio[f] {
        Value::Null if causes => count(0),
        v => number(v),
    }));
    out.push(number(&summary["closest_approach"]["distance_m"]));
    out.push(number(&summary["sim_time_s"]));
    let swarm = &summary["swarm"];
    out.extend(SWARM.map(|f| number(&swarm[f])));
    out.push(number(&timing["wall_s"]));
    out
}

/// A CSV field, quoted when it must be (RFC 4180).
fn field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// `sweep.csv`: the swept values, the seed, how the run ended and why, then its numbers.
pub fn sweep_csv(plan: &Plan, rows: &[Row]) -> String {
    let mut header: Vec<String> = plan.labels.iter().map(|l| field(l)).collect();
    header.extend(["seed", "end", "failure"].map(String::from));
    let present = present_metrics(rows);
    let names = metric_names();
    header.extend(present.iter().map(|m| names[*m].clone()));
    let mut out = header.join(",");
    out.push('\n');
    for row in rows {
        let run = &plan.runs[row.run];
        let mut cells: Vec<String> = plan
            .values(run.combination)
            .into_iter()
            .map(field)
            .collect();
        cells.push(run.seed.to_string());
        cells.push(row.outcome.end.clone());
        cells.push(field(row.outcome.failure.as_deref().unwrap_or("")));
        cells.extend(present.iter().map(|m| {
            row.metrics[*m]
                .as_ref()
                .map(|n| n.to_string())
                .unwrap_or_default()
        }));
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// One number's statistics in a combination.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricStats {
    /// The column of `sweep.csv`.
    pub metric: String,
    /// Its statistics over the completed runs that have it.
    #[serde(flatten)]
    pub stats: Stats,
}

/// One combination of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CombinationSummary {
    /// The swept values, by `SECTION.KEY`.
    pub values: serde_json::Map<String, Value>,
    /// Runs in the table.
    pub runs: usize,
    /// Of those, completed.
    pub completed: usize,
    /// Of those, failed (the world's failure, or no results).
    pub failed: usize,
    /// Every number that some completed run has.
    pub metrics: Vec<MetricStats>,
}

/// `summary.json` of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSummary {
    /// The mission file as given.
    pub mission: String,
    /// The swept keys, `SECTION.KEY`, in order.
    pub keys: Vec<String>,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Runs planned.
    pub runs_planned: usize,
    /// Runs in the table.
    pub runs: usize,
    /// Every combination, in plan order.
    pub combinations: Vec<CombinationSummary>,
}

/// The statistics of every combination over its rows; only completed runs count.
pub fn summarise(plan: &Plan, rows: &[Row], mission: &str, seeds: &[u64]) -> SweepSummary {
    let names = metric_names();
    let combinations = (0..plan.combinations.len())
        .map(|c| {
            let mine: Vec<&Row> = rows
                .iter()
                .filter(|r| plan.runs[r.run].combination == c)
                .collect();
            let completed: Vec<&Row> = mine
                .iter()
                .copied()
                .filter(|r| r.outcome.end == "completed")
                .collect();
            let metrics = names
                .iter()
                .enumerate()
                .filter_map(|(m, name)| {
                    let values: Vec<f64> = completed
                        .iter()
                        .filter_map(|r| r.metrics[m].as_ref().and_then(|n| n.as_f64()))
                        .collect();
                    Stats::of(&values).map(|stats| MetricStats {
                        metric: name.clone(),
                        stats,
                    })
                })
                .collect();
            CombinationSummary {
                values: plan
                    .keys
                    .iter()
                    .zip(plan.values(c))
                    .map(|(k, v)| (k.path(), Value::String(v.to_string())))
                    .collect(),
                runs: mine.len(),
                completed: completed.len(),
                failed: mine.iter().filter(|r| r.outcome.end == "failed").count(),
                metrics,
            }
        })
        .collect();
    SweepSummary {
        mission: mission.to_string(),
        keys: plan.keys.iter().map(|k| k.path()).collect(),
        seeds: seeds.to_vec(),
        runs_planned: plan.runs.len(),
        runs: rows.len(),
        combinations,
    }
}

/// A number for the tables: six decimals at most, no trailing zeros.
fn decimal(x: f64) -> String {
    let text = format!("{x:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".into()
    } else {
        text.to_string()
    }
}

/// `summary.csv`: a line per combination and number.
pub fn summary_csv(plan: &Plan, summary: &SweepSummary) -> String {
    let mut out: String = plan
        .labels
        .iter()
        .map(|l| field(l) + ",")
        .collect::<String>();
    out.push_str("runs,completed,failed,metric,count,mean,std_dev,min,max,ci95_low,ci95_high\n");
    for (c, combination) in summary.combinations.iter().enumerate() {
        let values: String = plan.values(c).into_iter().map(|v| field(v) + ",").collect();
        for m in &combination.metrics {
            let s = &m.stats;
            let opt = |x: Option<f64>| x.map(decimal).unwrap_or_default();
            let _ = writeln!(
                out,
                "{values}{},{},{},{},{},{},{},{},{},{},{}",
                combination.runs,
                combination.completed,
                combination.failed,
                m.metric,
                s.count,
                decimal(s.mean),
                opt(s.std_dev),
                decimal(s.min),
                decimal(s.max),
                opt(s.ci95_low),
                opt(s.ci95_high)
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::parse_set;

    fn plan() -> Plan {
        Plan::new(vec![parse_set("Global.longLoss=0,0.5").unwrap()], &[1, 2])
    }

    fn summary_json(alive: u64, fraction: f64, end: &str) -> Value {
        serde_json::json!({
            "end": end,
            "failure": if end == "failed" { Value::from("the radio, said the test") } else { Value::Null },
            "agents_alive": alive,
            "sim_time_s": 10.0,
            "agents": [
                {"status": "alive", "cause": null},
                {"status": "dead", "cause": "propeller"},
                {"status": "crashed", "cause": "software"}
            ],
            "coverage": {"total_fraction": fraction, "time_to_90_s": null},
            "radio_totals": {"sent": 5, "delivered": 4},
        })
    }

    fn row(run: usize, alive: u64, fraction: f64, end: &str) -> Row {
        let timing = serde_json::json!({"wall_s": 1.25});
        let s = summary_json(alive, fraction, end);
        Row {
            run,
            outcome: Outcome {
                end: end.into(),
                failure: s["failure"].as_str().map(String::from),
            },
            metrics: metrics_of(&s, &timing),
        }
    }

    fn column(name: &str) -> usize {
        metric_names().iter().position(|n| n == name).unwrap()
    }

    #[test]
    fn a_row_counts_deaths_by_cause_and_keeps_numbers_as_written() {
        let r = row(0, 1, 0.75, "completed");
        let get = |n| r.metrics[column(n)].as_ref().map(|x| x.to_string());
        assert_eq!(get("uavs").as_deref(), Some("3"));
        assert_eq!(get("dead_propeller").as_deref(), Some("1"));
        assert_eq!(get("dead_software").as_deref(), Some("1"));
        assert_eq!(get("dead_collision").as_deref(), Some("0"));
        assert_eq!(get("coverage_fraction").as_deref(), Some("0.75"));
        assert_eq!(get("time_to_90_s"), None);
        assert_eq!(get("radio_sent").as_deref(), Some("5"));
        assert_eq!(metric_names().last().map(String::as_str), Some("wall_s"));
        assert_eq!(get("wall_s").as_deref(), Some("1.25"));
    }

    #[test]
    fn the_table_has_a_line_per_run_with_its_failure_quoted() {
        let p = plan();
        let rows = vec![row(0, 1, 0.5, "completed"), row(3, 1, 0.5, "failed")];
        let csv = sweep_csv(&p, &rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[0].starts_with("longLoss,seed,end,failure,uavs,alive,dead_collision,"));
        assert!(lines[1].starts_with("0,1,completed,,3,1,0,"));
        assert!(
            lines[2].starts_with("0.5,2,failed,\"the radio, said the test\",3,"),
            "{}",
            lines[2]
        );
    }

    #[test]
    fn statistics_count_completed_runs_only() {
        let p = plan();
        let rows = vec![
            row(0, 1, 0.5, "completed"),
            row(1, 3, 1.0, "completed"),
            row(2, 2, 0.25, "completed"),
            row(3, 0, 0.0, "failed"),
            Row::without_results(3, "no results".into()),
        ];
        let s = summarise(&p, &rows, "m.ini", &[1, 2]);
        let first = &s.combinations[0];
        assert_eq!((first.runs, first.completed, first.failed), (2, 2, 0));
        let alive = first.metrics.iter().find(|m| m.metric == "alive").unwrap();
        assert_eq!((alive.stats.count, alive.stats.mean), (2, 2.0));
        let second = &s.combinations[1];
        assert_eq!((second.runs, second.completed, second.failed), (3, 1, 2));
        assert!(second.metrics.iter().all(|m| m.stats.count == 1));
        assert!(!second.metrics.iter().any(|m| m.metric == "time_to_90_s"));
        let csv = summary_csv(&p, &s);
        assert!(csv.starts_with("longLoss,runs,completed,failed,metric,count,mean,"));
        assert!(csv.contains("\n0,2,2,0,alive,2,2,1.414214,1,3,"), "{csv}");
        assert!(
            csv.contains("\n0.5,3,1,2,coverage_fraction,1,0.25,,0.25,0.25,,\n"),
            "{csv}"
        );
    }

    #[test]
    fn the_radio_columns_are_every_counter() {
        let counters = serde_json::to_value(model::radio::RadioCounters::default()).unwrap();
        let mut fields: Vec<&str> = counters
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        let mut listed = RADIO.to_vec();
        fields.sort_unstable();
        listed.sort_unstable();
        assert_eq!(fields, listed);
    }

    #[test]
    fn decimals_are_short() {
        assert_eq!(decimal(0.1 + 0.2), "0.3");
        assert_eq!(decimal(2.0), "2");
        assert_eq!(decimal(-0.0000001), "0");
        assert_eq!(decimal(70.125), "70.125");
    }
}

#[cfg(test)]
mod optional_columns {
    use super::*;

    fn row(summary: Value) -> Row {
        Row {
            run: 0,
            outcome: Outcome {
                end: "completed".into(),
                failure: None,
            },
            metrics: metrics_of(&summary, &Value::Null),
        }
    }

    fn columns(rows: &[Row]) -> Vec<String> {
        let names = metric_names();
        present_metrics(rows)
            .into_iter()
            .map(|m| names[m].clone())
            .collect()
    }

    #[test]
    fn a_disk_mission_without_metrics_keeps_its_columns() {
        let plain = row(serde_json::json!({"radio_totals": {"sent": 3}}));
        let names = columns(&[plain]);
        assert!(names.iter().all(|n| !n.starts_with("swarm_")), "{names:?}");
        assert!(!names.iter().any(|n| n == "radio_lost_collided"));
        assert_eq!(names.last().map(String::as_str), Some("wall_s"));
        assert!(names.iter().any(|n| n == "radio_sent"));
    }

    #[test]
    fn causes_and_swarm_metrics_appear_when_a_run_has_them_and_a_left_out_cause_is_zero() {
        let plain = row(serde_json::json!({"radio_totals": {"sent": 3}}));
        let rich = row(serde_json::json!({
            "radio_totals": {"sent": 3, "lost_collided": 2},
            "radio_channel_totals": {"short_range": {}, "long_range": {}},
            "swarm": {"mean_order": 0.5, "min_union": 1.0}
        }));
        let names = columns(&[plain.clone(), rich.clone()]);
        let at = |name: &str| metric_names().iter().position(|n| n == name).unwrap();
        assert!(names.iter().any(|n| n == "radio_lost_collided"));
        assert!(names.iter().any(|n| n == "swarm_mean_order"));
        assert_eq!(names.last().map(String::as_str), Some("wall_s"));
        // The rich run: its causes, a left-out one as 0; the plain run: empty cells.
        assert_eq!(rich.metrics[at("radio_lost_collided")], count(2));
        assert_eq!(rich.metrics[at("radio_lost_faded")], count(0));
        assert_eq!(plain.metrics[at("radio_lost_faded")], None);
        assert_eq!(
            rich.metrics[at("swarm_mean_order")]
                .as_ref()
                .and_then(|n| n.as_f64()),
            Some(0.5)
        );
        assert_eq!(rich.metrics[at("swarm_mean_union")], None);
    }
}
