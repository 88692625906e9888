//! `uavsim-convert` (`uavsim convert RESULTS --to parquet`): a finished run's results in
//! other formats. Its own executable, so that the simulator never builds Arrow.

mod parquet;

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;

/// Exit code of a refused argument (as `uavsim`'s).
const EXIT_BAD_INPUT: u8 = 2;

/// The formats a run converts to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Format {
    /// `trajectories.parquet`: trajectories.csv's columns, typed.
    Parquet,
}

/// Convert a run's results: trajectories.csv to trajectories.parquet beside it.
#[derive(Parser)]
#[command(name = "uavsim convert", version)]
struct Cli {
    /// The results folder of a run (results/NAME), or its trajectories.csv.
    results: PathBuf,
    /// The format.
    #[arg(long, value_enum)]
    to: Format,
    /// Where to write [default: trajectories.parquet beside the CSV].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Rows of a row group (whole samples, sorted by UAV within; 1 to 100000000).
    #[arg(long, default_value_t = parquet::WINDOW_ROWS)]
    window_rows: usize,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if !(1..=100_000_000).contains(&cli.window_rows) {
        eprintln!(
            "uavsim convert: error: --window-rows: expected rows from 1 to 100000000, found {}",
            cli.window_rows
        );
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    let csv = if cli.results.is_dir() {
        cli.results.join("trajectories.csv")
    } else {
        cli.results.clone()
    };
    if !csv.is_file() {
        eprintln!(
            "uavsim convert: error: {} is not a run's results folder (no {})",
            cli.results.display(),
            csv.display()
        );
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    let out = cli
        .out
        .unwrap_or_else(|| csv.with_file_name("trajectories.parquet"));
    if out == csv {
        eprintln!(
            "uavsim convert: error: --out: {} is the CSV itself; name another file",
            out.display()
        );
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    match cli.to {
        Format::Parquet => match parquet::trajectories(&csv, &out, cli.window_rows) {
            Ok(c) => {
                println!(
                    "uavsim convert: {} rows to {} ({:.1} MB, the CSV {:.1} MB)",
                    c.rows,
                    out.display(),
                    c.parquet_bytes as f64 / 1e6,
                    c.csv_bytes as f64 / 1e6
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("uavsim convert: error: {e}");
                ExitCode::FAILURE
            }
        },
    }
}
