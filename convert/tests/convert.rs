//! `uavsim-convert --to parquet` on small CSVs: the rows read back from the Parquet file
//! with the Arrow reader are the CSV's, typed; bad files are refused with the line and the
//! column, and leave nothing at the output's path.

use arrow_array::{Array, Float64Array, RecordBatch, StringArray, UInt32Array};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const HEADER: &str = "time_s,agent_id,status,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,roll_deg,pitch_deg,heading_deg,battery\n";

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("uavsim-convert-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn convert(args: &[&Path]) -> Output {
    convert_with(args, &[])
}

fn convert_with(args: &[&Path], extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uavsim-convert"))
        .args(args)
        .args(["--to", "parquet"])
        .args(extra)
        .output()
        .unwrap()
}

fn read(path: &Path) -> Vec<RecordBatch> {
    let file = std::fs::File::open(path).unwrap();
    ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap()
        .map(Result::unwrap)
        .collect()
}

/// The CSV's data lines in the file's order: whole samples of at least `window` rows, by
/// UAV then time within.
fn in_file_order(csv: &str, window: usize) -> Vec<&str> {
    let key = |l: &&str| {
        let f: Vec<&str> = l.split(',').collect();
        (
            f[1].parse::<u32>().unwrap(),
            f[0].parse::<f64>().unwrap().to_bits(),
        )
    };
    let mut out = Vec::new();
    let mut group: Vec<&str> = Vec::new();
    for line in csv.lines().skip(1) {
        let time = line.split(',').next().unwrap();
        if group.len() >= window && group.last().unwrap().split(',').next() != Some(time) {
            group.sort_by_key(key);
            out.append(&mut group);
        }
        group.push(line);
    }
    group.sort_by_key(key);
    out.append(&mut group);
    out
}

#[test]
fn every_row_reads_back_as_the_csv_holds_it() {
    let d = dir("rows");
    let mut csv = HEADER.to_string();
    // Seven UAVs, 10000 samples, with the numbers a run prints.
    let rows = 70_000;
    for i in 0..rows {
        let t = (i / 7) as f64 * 0.1;
        let status = if i % 13 == 0 { "crashed" } else { "alive" };
        csv += &format!(
            "{t:.4},{},{status},{:.4},{:.4},{:.4},0.0000,-0.0001,{:.4},{:.2},{:.2},{:.2},{:.4}\n",
            i % 7 + 1,
            (i as f64).sin() * 123.4567,
            -(i as f64) * 0.0001,
            1.0 + (i as f64 * 0.01).cos(),
            (i as f64) * -1e-4,
            (i % 360) as f64 - 180.0,
            0.25,
            359.99,
            1.0 - i as f64 * 1e-6
        );
    }
    std::fs::write(d.join("trajectories.csv"), &csv).unwrap();
    // One window, and windows of 1000 rows: 143 samples of 7 UAVs each, whole (the last
    // has the 10000 - 69 * 143 samples left).
    for (window, groups) in [(None, 1), (Some(1000), 70)] {
        let extra: Vec<String> = window
            .iter()
            .flat_map(|w| ["--window-rows".to_string(), w.to_string()])
            .collect();
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        let out = convert_with(&[&d], &extra);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("{rows} rows")));
        let file = std::fs::File::open(d.join("trajectories.parquet")).unwrap();
        let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
        assert_eq!(builder.metadata().num_row_groups(), groups);
        check_rows(&d, &csv, window.unwrap_or(usize::MAX), rows);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// The file's rows are the CSV's, in the file's order, typed.
fn check_rows(d: &Path, csv: &str, window: usize, rows: usize) {
    let batches = read(&d.join("trajectories.parquet"));
    let schema = batches[0].schema();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    assert_eq!(names, HEADER.trim().split(',').collect::<Vec<_>>());
    let mut lines = in_file_order(csv, window).into_iter();
    let mut seen = 0;
    for b in &batches {
        let column = |i: usize| b.column(i);
        let ids = column(1).as_any().downcast_ref::<UInt32Array>().unwrap();
        let statuses = arrow_cast_status(column(2).as_ref());
        for (r, status) in statuses.iter().enumerate() {
            let line = lines.next().unwrap();
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(ids.value(r).to_string(), fields[1]);
            assert_eq!(status, fields[2]);
            for c in (0..fields.len()).filter(|&c| c != 1 && c != 2) {
                let x = column(c)
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .unwrap()
                    .value(r);
                assert_eq!(
                    x,
                    fields[c].parse::<f64>().unwrap(),
                    "row {seen} column {c}"
                );
            }
            seen += 1;
        }
    }
    assert_eq!(seen, rows);
}

/// The statuses of a dictionary column as strings.
fn arrow_cast_status(array: &dyn Array) -> Vec<String> {
    let dict = array
        .as_any()
        .downcast_ref::<arrow_array::DictionaryArray<arrow_array::types::UInt8Type>>()
        .unwrap();
    let values = dict
        .values()
        .as_any()
        .downcast_ref::<StringArray>()
        .unwrap();
    dict.keys()
        .iter()
        .map(|k| values.value(k.unwrap() as usize).to_string())
        .collect()
}

#[test]
fn bad_files_are_refused_with_their_line_and_leave_nothing() {
    let d = dir("bad");
    let row = "0.1000,1,alive,1.0,2.0,3.0,0,0,0,0,0,0,1.0";
    for (text, says) in [
        (String::new(), "empty, no header line"),
        ("time_s,x_m\n".to_string(), "no column 'agent_id'"),
        (
            format!("{HEADER}{row}\n0.2,1,alive,1.0\n"),
            "line 3: 4 fields, the header has 13",
        ),
        (
            format!("{HEADER}{}\n", row.replace("2.0", "two")),
            "line 2: y_m 'two' is not a number",
        ),
        (
            format!("{HEADER}{}\n", row.replace(",1,", ",-1,")),
            "line 2: agent_id '-1' is not an agent id",
        ),
        (
            format!("{HEADER}{}\n", row.replace("3.0", "inf")),
            "line 2: z_m 'inf' is not a finite number",
        ),
    ] {
        std::fs::write(d.join("trajectories.csv"), &text).unwrap();
        let out = convert(&[&d]);
        assert_eq!(out.status.code(), Some(1), "{says}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(says), "{stderr}");
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left, ["trajectories.csv"], "{says}");
    }
    let out = convert_with(&[&d], &["--window-rows", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("--window-rows: expected rows from 1 to 100000000, found 0")
    );
    // Not a results folder.
    let out = convert(&[&d.join("nowhere")]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is not a run's results folder"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_estimate_not_sent_is_null_and_nothing_else_may_be_empty() {
    let d = dir("est");
    let header = "time_s,agent_id,status,x_m,y_m,z_m,est_x_m,est_y_m,est_z_m,vx_m_s,vy_m_s,vz_m_s,roll_deg,pitch_deg,heading_deg,battery\n";
    let csv = format!(
        "{header}0.0000,1,alive,1.0,2.0,3.0,1.1,2.1,3.1,0,0,0,0,0,0,1.0\n0.1000,1,alive,1.0,2.0,3.0,,,,0,0,0,0,0,0,1.0\n"
    );
    std::fs::write(d.join("trajectories.csv"), &csv).unwrap();
    let out = convert(&[&d]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let batches = read(&d.join("trajectories.parquet"));
    let est = batches[0]
        .column(6)
        .as_any()
        .downcast_ref::<Float64Array>()
        .unwrap();
    assert_eq!((est.value(0), est.is_null(1)), (1.1, true));
    assert!(batches[0].schema().field(6).is_nullable());
    assert!(!batches[0].schema().field(3).is_nullable());
    std::fs::write(
        d.join("trajectories.csv"),
        csv.replace("1.0,2.0,3.0,,", ",2.0,3.0,,"),
    )
    .unwrap();
    let out = convert(&[&d]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 3: x_m '' is not a number"));
    std::fs::remove_dir_all(&d).unwrap();
}
