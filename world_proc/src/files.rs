//! The files of a run's results as they are written: CSV files row by row while the run
//! flies, flushed on simulated time, spools of exact numbers for the plots drawn at the end,
//! and the error of writing any of them.
//!
//! Neither keeps the run's history in memory: a world that is killed leaves every row up to
//! its last flush, and its memory does not grow with the length of the run.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write as _};
use std::os::unix::fs::FileExt as _;
use std::path::{Path, PathBuf};

/// Errors of writing the results: `Recorder::open`, `Coverage::open` and
/// [`crate::output::write_all`].
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    /// A file or folder could not be written (a CSV file's first failed write while the run
    /// flew is reported at its end).
    #[error("cannot write {path}: {source}")]
    Write {
        /// The path.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// What the plots draw could not be read back from its spool (an unlinked file beside
    /// the results).
    #[error("cannot read {path}: {source}")]
    Read {
        /// The spool's path when it had a name.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// The plot could not be drawn.
    #[error("cannot draw {path}: {detail}")]
    Plot {
        /// The path.
        path: PathBuf,
        /// What the plotting library reported.
        detail: String,
    },
}

/// Simulated time between flushes of the CSV files, s: a killed world leaves every row up
/// to the last flush.
pub const FLUSH_INTERVAL_S: f64 = 5.0;

/// Bytes buffered per CSV file between writes.
const CSV_BUFFER: usize = 64 * 1024;

/// Records per spool block: what a key keeps in memory before it goes to disk.
const SPOOL_BLOCK_RECORDS: usize = 512;

/// When a stream written as the run flies goes out to its file: at the first tick of each
/// [`FLUSH_INTERVAL_S`] simulated, the same ticks for every stream.
pub(crate) struct FlushSchedule {
    every_ticks: u64,
    next_tick: u64,
}

impl FlushSchedule {
    /// The first flush [`FLUSH_INTERVAL_S`] in.
    pub(crate) fn new() -> Self {
        let every_ticks = model::ticks_in(FLUSH_INTERVAL_S).max(1);
        Self {
            every_ticks,
            next_tick: every_ticks,
        }
    }

    /// True when a flush is due once the rows of `tick` are in (then the next is due at
    /// the next multiple of the interval).
    pub(crate) fn due(&mut self, tick: u64) -> bool {
        if tick < self.next_tick {
            return false;
        }
        self.next_tick = (tick / self.every_ticks + 1) * self.every_ticks;
        true
    }
}

/// A CSV file written row by row: each row goes to the buffer whole, and the buffer goes to
/// the file when full and at least every [`FLUSH_INTERVAL_S`] simulated, so the file only
/// ever ends between rows (but for a kill in the middle of a write). A write that fails (a
/// full disk) cuts the file back to its last complete row and keeps the error for the world,
/// which ends the run at once ([`CsvStream::take_error`]).
pub(crate) struct CsvStream {
    path: PathBuf,
    /// `None` after a failed write: the rest is dropped.
    out: Option<BufWriter<File>>,
    /// Bytes handed to the buffer so far, header included.
    accepted: u64,
    /// Bytes known to be in the file, ending between two rows.
    on_disk: u64,
    /// The row being formatted: written to the buffer in one piece.
    line: String,
    flushes: FlushSchedule,
    error: Option<std::io::Error>,
}

impl CsvStream {
    /// Creates (or truncates) `dir/name` and writes `header` to it at once.
    pub(crate) fn create(dir: &Path, name: &str, header: &str) -> Result<Self, ResultsError> {
        let path = dir.join(name);
        let started = File::create(&path).and_then(|file| {
            let mut out = BufWriter::with_capacity(CSV_BUFFER, file);
            out.write_all(header.as_bytes())?;
            out.flush()?;
            Ok(out)
        });
        let out = started.map_err(|source| ResultsError::Write {
            path: path.clone(),
            source,
        })?;
        let header_bytes = header.len() as u64;
        Ok(Self {
            path,
            out: Some(out),
            accepted: header_bytes,
            on_disk: header_bytes,
            line: String::new(),
            flushes: FlushSchedule::new(),
            error: None,
        })
    }

    /// Writes the row `format` puts in its (empty) line, newline included.
    pub(crate) fn row(&mut self, format: impl FnOnce(&mut String)) {
        let Some(out) = self.out.as_mut() else {
            return;
        };
        self.line.clear();
        format(&mut self.line);
        match out.write_all(self.line.as_bytes()) {
            Ok(()) => {
                self.accepted += self.line.len() as u64;
                // The buffer holds whole rows and goes out whole: the rest is in the file.
                self.on_disk = self.accepted - out.buffer().len() as u64;
            }
            Err(e) => self.fail(e),
        }
    }

    /// The rows of `tick` are all written: flushes when a flush is due.
    pub(crate) fn tick_done(&mut self, tick: u64) {
        if self.flushes.due(tick) {
            self.flush();
        }
    }

    /// Writes the buffer to the file.
    fn flush(&mut self) {
        match self.out.as_mut().map(BufWriter::flush) {
            Some(Ok(())) => self.on_disk = self.accepted,
            Some(Err(e)) => self.fail(e),
            None => {}
        }
    }

    /// The first failed write of the run, once: the file ends at its last complete row and
    /// takes no more rows.
    pub(crate) fn take_error(&mut self) -> Option<ResultsError> {
        take_write_error(&mut self.error, &self.path)
    }

    /// Flushes what is left; the first error of the run not yet taken, if any.
    pub(crate) fn finish(mut self) -> Result<(), ResultsError> {
        self.flush();
        self.take_error().map_or(Ok(()), Err)
    }

    fn fail(&mut self, e: std::io::Error) {
        // The buffer is dropped (what it holds may end in the middle of a row), and the file
        // cut back to its last complete row: a failed write may have put part of one there.
        // Cutting frees space, so it works on a full disk too.
        if let Some(out) = self.out.take() {
            let (file, _) = out.into_parts();
            let _ = file.set_len(self.on_disk);
        }
        self.error.get_or_insert(e);
    }
}

impl Drop for CsvStream {
    /// A stream dropped unfinished (a run that ends on an error) flushes what it holds, and
    /// is cut back to its last complete row if that fails: no path leaves half a row.
    fn drop(&mut self) {
        self.flush();
    }
}

/// The first failed write of a file kept in `error`, once, as the error that names `path`.
fn take_write_error(error: &mut Option<std::io::Error>, path: &Path) -> Option<ResultsError> {
    error.take().map(|source| ResultsError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Records of `width` exact numbers per key (a UAV, a series), appended while the run flies
/// and read back per key at the end, for the plots: they draw the numbers the run computed,
/// not the rounded ones the CSV files print.
///
/// Records wait in memory in blocks of [`SPOOL_BLOCK_RECORDS`] per key; a full block goes to
/// an unlinked file (nothing is left behind, even by a killed world), headed by the offset of
/// the key's block before it, so that memory holds one offset and one block per key.
pub(crate) struct Spool {
    path: PathBuf,
    /// `None` after a failed write; the error is reported at the end.
    file: Option<File>,
    width: usize,
    /// Per key: the records not yet on disk.
    pending: Vec<Vec<f64>>,
    /// Per key: where its last block on disk starts.
    last_block: Vec<Option<u64>>,
    /// Where the next block goes.
    end: u64,
    /// The block being encoded (kept for its allocation).
    bytes: Vec<u8>,
    error: Option<std::io::Error>,
}

/// Marks the first block of a key (no block before it).
const NO_BLOCK: u64 = u64::MAX;

impl Spool {
    /// A spool of `keys` keys in `dir`, under a name of `stem` and this process's id.
    pub(crate) fn create(
        dir: &Path,
        stem: &str,
        keys: usize,
        width: usize,
    ) -> Result<Self, ResultsError> {
        let path = dir.join(format!(".{stem}-{}.spool", std::process::id()));
        let write_error = |source| ResultsError::Write {
            path: path.clone(),
            source,
        };
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(&path)
            .map_err(write_error)?;
        // The open file stays readable; the name goes at once.
        std::fs::remove_file(&path).map_err(write_error)?;
        Ok(Self {
            path,
            file: Some(file),
            width: width.max(1),
            pending: vec![Vec::new(); keys],
            last_block: vec![None; keys],
            end: 0,
            bytes: Vec::new(),
            error: None,
        })
    }

    /// Appends the record `values` (`width` numbers) to `key`.
    pub(crate) fn push(&mut self, key: usize, values: &[f64]) {
        if self.file.is_none() {
            return;
        }
        let Some(pending) = self.pending.get_mut(key) else {
            return;
        };
        pending.extend_from_slice(values);
        if pending.len() >= SPOOL_BLOCK_RECORDS * self.width {
            self.spill(key);
        }
    }

    /// Writes the pending block of `key` to the file.
    fn spill(&mut self, key: usize) {
        let Some(file) = &self.file else {
            return;
        };
        let previous = self.last_block[key].unwrap_or(NO_BLOCK);
        let pending = &mut self.pending[key];
        self.bytes.clear();
        self.bytes.extend_from_slice(&previous.to_le_bytes());
        self.bytes
            .extend_from_slice(&(pending.len() as u64).to_le_bytes());
        for v in pending.iter() {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        pending.clear();
        match file.write_all_at(&self.bytes, self.end) {
            Ok(()) => {
                self.last_block[key] = Some(self.end);
                self.end += self.bytes.len() as u64;
            }
            Err(e) => {
                self.file = None;
                self.error.get_or_insert(e);
            }
        }
    }

    /// The first error of the run not yet taken, if any.
    pub(crate) fn take_error(&mut self) -> Option<ResultsError> {
        take_write_error(&mut self.error, &self.path)
    }

    /// Every number of `key`, record after record, in the order they came.
    pub(crate) fn read(&self, key: usize) -> Result<Vec<f64>, ResultsError> {
        let read_error = |source| ResultsError::Read {
            path: self.path.clone(),
            source,
        };
        let (Some(file), Some(pending)) = (&self.file, self.pending.get(key)) else {
            return Ok(Vec::new());
        };
        // Blocks are chained from the last to the first.
        let mut blocks = Vec::new();
        let mut at = self.last_block[key];
        while let Some(offset) = at {
            let mut head = [0u8; 16];
            file.read_exact_at(&mut head, offset).map_err(read_error)?;
            let [previous, count] = [&head[..8], &head[8..]].map(|b| {
                let mut word = [0u8; 8];
                word.copy_from_slice(b);
                u64::from_le_bytes(word)
            });
            blocks.push((offset + 16, count as usize));
            at = (previous != NO_BLOCK).then_some(previous);
        }
        let total = blocks.iter().map(|b| b.1).sum::<usize>() + pending.len();
        let mut values = Vec::with_capacity(total);
        let mut bytes = Vec::new();
        for (offset, count) in blocks.into_iter().rev() {
            bytes.resize(count * 8, 0);
            file.read_exact_at(&mut bytes, offset).map_err(read_error)?;
            values.extend(bytes.chunks_exact(8).map(|b| {
                let mut word = [0u8; 8];
                word.copy_from_slice(b);
                f64::from_le_bytes(word)
            }));
        }
        values.extend_from_slice(pending);
        Ok(values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("uavsim-stream-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_spool_gives_back_every_record_of_a_key_exactly_and_leaves_no_file() {
        let dir = scratch("spool");
        let mut spool = Spool::create(&dir, "t", 3, 2).unwrap();
        let n = SPOOL_BLOCK_RECORDS * 3 + 7;
        let value = |key: usize, i: usize| (key as f64 + 0.1) * (i as f64 + 1.0 / 3.0);
        for i in 0..n {
            for key in 0..3 {
                // Key 2 records half as often, so that blocks of keys interleave unevenly.
                if key < 2 || i % 2 == 0 {
                    spool.push(key, &[value(key, i), -value(key, i)]);
                }
            }
        }
        assert!(spool.take_error().is_none());
        for key in 0..3 {
            let expected: Vec<f64> = (0..n)
                .filter(|i| key < 2 || i % 2 == 0)
                .flat_map(|i| [value(key, i), -value(key, i)])
                .collect();
            let got = spool.read(key).unwrap();
            assert_eq!(got.len(), expected.len());
            assert!(
                got.iter()
                    .zip(&expected)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        }
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_stream_flushes_whole_rows_on_simulated_time() {
        let dir = scratch("csv");
        let mut csv = CsvStream::create(&dir, "x.csv", "t\n").unwrap();
        let every = model::ticks_in(FLUSH_INTERVAL_S);
        let on_disk = || std::fs::read_to_string(dir.join("x.csv")).unwrap();
        for tick in 0..every {
            csv.row(|l| l.push_str(&format!("{tick}\n")));
            csv.tick_done(tick);
        }
        assert_eq!(on_disk(), "t\n", "the header alone before the first flush");
        csv.row(|l| l.push_str(&format!("{every}\n")));
        csv.tick_done(every);
        let flushed = on_disk();
        assert_eq!(flushed.lines().count(), every as usize + 2);
        assert!(flushed.ends_with(&format!("\n{every}\n")));
        csv.row(|l| l.push_str("last\n"));
        csv.finish().unwrap();
        assert!(on_disk().ends_with("\nlast\n"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
