//! Writes a run's results folder at its end: the CSV files the run streamed are finished,
//! then `mission.json`, `summary.json`, `timing.json` and the plots.

use crate::files::ResultsError;
use crate::results::{Records, Summary, Timing};
use model::mission::Mission;
use serde::Serialize;
use std::path::Path;

/// Finishes the CSV files the run streamed into `dir` (`trajectories.csv`,
/// `radio_traffic.csv` with a radio, `coverage.csv` with coverage) and writes
/// `mission.json`, `summary.json`, `timing.json`, `trajectories.png` and, with coverage,
/// `coverage.png` and `coverage_map.png`.
pub fn write_all(
    dir: &Path,
    mission: &Mission,
    summary: &Summary,
    records: Records,
    timing: &Timing,
) -> Result<(), ResultsError> {
    let Records {
        mut recorder,
        mut coverage,
        mut swarm,
        mcap,
    } = records;
    std::fs::create_dir_all(dir).map_err(|source| ResultsError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    recorder.finish_files()?;
    if let Some(coverage) = coverage.as_mut() {
        coverage.finish_files()?;
    }
    if let Some(swarm) = swarm.as_mut() {
        swarm.finish()?;
    }
    write(&dir.join("mission.json"), &json(mission))?;
    let summary_json = json(summary);
    write(&dir.join("summary.json"), &summary_json)?;
    if let Some(mcap) = mcap {
        mcap.finish(Some(String::from_utf8_lossy(&summary_json).into_owned()))?;
    }
    write(&dir.join("timing.json"), &json(timing))?;
    let plotted = |name: &str, draw: &dyn Fn(&Path) -> Result<(), String>| {
        let png = dir.join(name);
        draw(&png).map_err(|detail| ResultsError::Plot { path: png, detail })
    };
    let track = |slot: usize| recorder.track_of(slot).map_err(|e| e.to_string());
    plotted("trajectories.png", &|png| {
        crate::plot::trajectories(png, mission, summary, &track)
    })?;
    if let Some(coverage) = &coverage {
        let samples = coverage.samples()?;
        plotted("coverage.png", &|png| {
            crate::plot::coverage_over_time(png, mission, summary, &samples)
        })?;
        plotted("coverage_map.png", &|png| {
            crate::plot::coverage_map(png, mission, summary, coverage)
        })?;
    }
    if let Some(swarm) = &swarm {
        plotted("swarm.png", &|png| {
            crate::plot::swarm_over_time(png, mission, summary, swarm.points())
        })?;
    }
    Ok(())
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ResultsError> {
    std::fs::write(path, bytes).map_err(|source| ResultsError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn json(value: &impl Serialize) -> Vec<u8> {
    // Serialising plain data structs to JSON cannot fail.
    let mut bytes = serde_json::to_vec_pretty(value).unwrap_or_default();
    bytes.push(b'\n');
    bytes
}
