//! `trajectories.csv` as `trajectories.parquet`: the same columns in the same order, typed
//! (`agent_id` u32, `status` a string, every other column f64, each the number the CSV
//! holds; an estimate the UAV did not send, empty in the CSV, is null), so that pandas,
//! polars and pyarrow read it without conversion.
//!
//! **Rows by UAV within a time window.** The CSV's rows go by time, then UAV. The file's go
//! by window, then UAV, then time: each row group holds whole samples (at least
//! `window_rows` rows, [`WINDOW_ROWS`] by default, so every sample of most runs), with every
//! UAV's track in it contiguous. One UAV's consecutive numbers repeat and differ little:
//! with dictionary encoding and LZ4, the file of a 1000-UAV run was three times smaller than
//! its CSV (in the CSV's order, where different UAVs alternate, 11 % larger).
//! `sort_values(["time_s", "agent_id"])` gives the CSV's order back.
//!
//! LZ4 rather than ZSTD: ZSTD made that file 10 to 18 % smaller, but pandas read it 1.5 to
//! 1.7 times more slowly (docs/parquet.md).

use arrow_array::builder::{Float64Builder, StringDictionaryBuilder, UInt32Builder};
use arrow_array::types::UInt8Type;
use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, UInt32Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows of a window by default: the samples in a row group, sorted by UAV, come to at least
/// this many (128 MiB of numbers to sort at 16 columns).
pub const WINDOW_ROWS: usize = 1 << 20;

/// Why a conversion failed; nothing is left at the output's path.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// The CSV could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The CSV.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The CSV has no header line.
    #[error("{0}: empty, no header line")]
    Empty(PathBuf),
    /// The header lacks a column every trajectories.csv has.
    #[error("{path}: the header has no column '{column}' (is this a trajectories.csv?)")]
    MissingColumn {
        /// The CSV.
        path: PathBuf,
        /// The column.
        column: &'static str,
    },
    /// A row has another number of fields than the header.
    #[error("{path} line {line}: {found} fields, the header has {expected}")]
    FieldCount {
        /// The CSV.
        path: PathBuf,
        /// Its line, from 1.
        line: u64,
        /// Fields found.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A field is not a number of its column's type.
    #[error("{path} line {line}: {column} '{value}' is not {expected}")]
    BadValue {
        /// The CSV.
        path: PathBuf,
        /// Its line, from 1.
        line: u64,
        /// The column.
        column: String,
        /// The field.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
    /// Arrow or Parquet refused the data or could not write it.
    #[error("cannot write {path}: {detail}")]
    Write {
        /// The Parquet file.
        path: PathBuf,
        /// Why.
        detail: String,
    },
}

/// What a conversion wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Converted {
    /// Rows written.
    pub rows: u64,
    /// Bytes of the CSV.
    pub csv_bytes: u64,
    /// Bytes of the Parquet file.
    pub parquet_bytes: u64,
}

/// A column's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Id,
    Status,
    Number,
    /// An estimate (`est_*`): empty where the UAV sent none.
    OptionalNumber,
}

impl Kind {
    fn of(column: &str) -> Self {
        match column {
            "agent_id" => Kind::Id,
            "status" => Kind::Status,
            c if c.starts_with("est_") => Kind::OptionalNumber,
            _ => Kind::Number,
        }
    }

    fn data_type(self) -> DataType {
        match self {
            Kind::Id => DataType::UInt32,
            Kind::Status => {
                DataType::Dictionary(Box::new(DataType::UInt8), Box::new(DataType::Utf8))
            }
            Kind::Number | Kind::OptionalNumber => DataType::Float64,
        }
    }

    fn nullable(self) -> bool {
        self == Kind::OptionalNumber
    }
}

enum Builder {
    Id(UInt32Builder),
    Status(StringDictionaryBuilder<UInt8Type>),
    /// Floats, and whether an empty field is null.
    Number(Float64Builder, bool),
}

impl Builder {
    fn new(kind: Kind) -> Self {
        match kind {
            Kind::Id => Builder::Id(UInt32Builder::new()),
            Kind::Status => Builder::Status(StringDictionaryBuilder::new()),
            Kind::Number => Builder::Number(Float64Builder::new(), false),
            Kind::OptionalNumber => Builder::Number(Float64Builder::new(), true),
        }
    }

    /// Appends `value`; the expected type when it is not one.
    fn push(&mut self, value: &str) -> Result<(), &'static str> {
        match self {
            Builder::Id(b) => {
                b.append_value(value.parse().map_err(|_| "an agent id (0 to 4294967295)")?)
            }
            Builder::Status(b) => {
                // Statuses are a handful of words: the dictionary of u8 keys holds them.
                b.append(value).map_err(|_| "one of at most 256 statuses")?;
            }
            Builder::Number(b, true) if value.is_empty() => b.append_null(),
            Builder::Number(b, _) => {
                // Rust's parse rounds correctly: the f64 is the one the text names.
                let x: f64 = value.parse().map_err(|_| "a number")?;
                if !x.is_finite() {
                    return Err("a finite number");
                }
                b.append_value(x);
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> ArrayRef {
        match self {
            Builder::Id(b) => Arc::new(b.finish()),
            Builder::Status(b) => Arc::new(b.finish()),
            Builder::Number(b, _) => Arc::new(b.finish()),
        }
    }
}

/// Converts the trajectories CSV at `csv` into Parquet at `out`, in row groups of whole
/// samples of at least `window_rows` rows; written whole or not at all (through a
/// temporary file beside it).
pub fn trajectories(csv: &Path, out: &Path, window_rows: usize) -> Result<Converted, ConvertError> {
    let temporary = out.with_extension("parquet.part");
    let result = write(csv, &temporary, window_rows).and_then(|rows| {
        std::fs::rename(&temporary, out).map_err(|e| ConvertError::Write {
            path: out.to_path_buf(),
            detail: e.to_string(),
        })?;
        Ok(rows)
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    let rows = result?;
    let size = |p: &Path| std::fs::metadata(p).map_or(0, |m| m.len());
    Ok(Converted {
        rows,
        csv_bytes: size(csv),
        parquet_bytes: size(out),
    })
}

fn write(csv: &Path, out: &Path, window_rows: usize) -> Result<u64, ConvertError> {
    let read_error = |source| ConvertError::Read {
        path: csv.to_path_buf(),
        source,
    };
    let write_error = |e: parquet::errors::ParquetError| ConvertError::Write {
        path: out.to_path_buf(),
        detail: e.to_string(),
    };
    let file = std::fs::File::open(csv).map_err(read_error)?;
    let mut lines = BufReader::with_capacity(1 << 20, file).lines();
    let header = lines
        .next()
        .transpose()
        .map_err(read_error)?
        .ok_or_else(|| ConvertError::Empty(csv.to_path_buf()))?;
    let columns: Vec<String> = header.split(',').map(str::to_string).collect();
    for column in ["time_s", "agent_id", "status"] {
        if !columns.iter().any(|c| c == column) {
            return Err(ConvertError::MissingColumn {
                path: csv.to_path_buf(),
                column,
            });
        }
    }
    let kinds: Vec<Kind> = columns.iter().map(|c| Kind::of(c)).collect();
    let schema = Arc::new(Schema::new(
        columns
            .iter()
            .zip(&kinds)
            .map(|(c, k)| Field::new(c, k.data_type(), k.nullable()))
            .collect::<Vec<_>>(),
    ));
    let output = std::fs::File::create(out).map_err(|e| ConvertError::Write {
        path: out.to_path_buf(),
        detail: e.to_string(),
    })?;
    let mut writer = ArrowWriter::try_new(output, schema.clone(), Some(properties(window_rows)))
        .map_err(write_error)?;
    let mut builders: Vec<Builder> = kinds.iter().map(|&k| Builder::new(k)).collect();
    let time_column = columns.iter().position(|c| c == "time_s").unwrap_or(0);
    let mut in_window = 0;
    let mut window_time = String::new();
    let mut rows = 0u64;
    for (i, line) in lines.enumerate() {
        let line = line.map_err(read_error)?;
        let number = i as u64 + 2;
        // A window ends with its last whole sample.
        let time = line.split(',').nth(time_column).unwrap_or_default();
        if in_window >= window_rows && time != window_time {
            write_window(&mut writer, &schema, &mut builders).map_err(write_error)?;
            in_window = 0;
        }
        if time != window_time {
            window_time.clear();
            window_time.push_str(time);
        }
        let mut fields = 0;
        for (field, value) in line.split(',').enumerate() {
            fields += 1;
            let Some(builder) = builders.get_mut(field) else {
                continue;
            };
            builder
                .push(value)
                .map_err(|expected| ConvertError::BadValue {
                    path: csv.to_path_buf(),
                    line: number,
                    column: columns[field].clone(),
                    value: value.to_string(),
                    expected,
                })?;
        }
        if fields != columns.len() {
            return Err(ConvertError::FieldCount {
                path: csv.to_path_buf(),
                line: number,
                found: fields,
                expected: columns.len(),
            });
        }
        in_window += 1;
        rows += 1;
    }
    if in_window > 0 {
        write_window(&mut writer, &schema, &mut builders).map_err(write_error)?;
    }
    writer.close().map_err(write_error)?;
    Ok(rows)
}

/// Writes the window's rows as one row group, sorted by UAV, then time.
fn write_window(
    writer: &mut ArrowWriter<std::fs::File>,
    schema: &Arc<Schema>,
    builders: &mut [Builder],
) -> Result<(), parquet::errors::ParquetError> {
    let arrays: Vec<ArrayRef> = builders.iter_mut().map(Builder::finish).collect();
    let batch = RecordBatch::try_new(schema.clone(), arrays)?;
    let order = by_uav_then_time(&batch);
    let sorted = arrow_select::take::take_record_batch(&batch, &order)?;
    writer.write(&sorted)?;
    // One row group per window.
    writer.flush()
}

/// The rows' indexes by agent id, then time (stable: rows of one UAV and time, which a
/// results file never has twice, keep their order).
fn by_uav_then_time(batch: &RecordBatch) -> UInt32Array {
    let ids = batch
        .column_by_name("agent_id")
        .and_then(|c| c.as_any().downcast_ref::<UInt32Array>());
    let times = batch
        .column_by_name("time_s")
        .and_then(|c| c.as_any().downcast_ref::<Float64Array>());
    let mut order: Vec<u32> = (0..batch.num_rows() as u32).collect();
    if let (Some(ids), Some(times)) = (ids, times) {
        order.sort_by(|&a, &b| {
            let (a, b) = (a as usize, b as usize);
            ids.value(a)
                .cmp(&ids.value(b))
                .then(times.value(a).total_cmp(&times.value(b)))
        });
    }
    UInt32Array::from(order)
}

/// LZ4 (raw, as Parquet now names it) and dictionaries, with a row group per window.
fn properties(window_rows: usize) -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::LZ4_RAW)
        // A window is a sample longer than its rows at most: never split.
        .set_max_row_group_size(window_rows.saturating_mul(2).max(1 << 16))
        .build()
}
