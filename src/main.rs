//! `uavsim`: the command line of the simulator. Every process of a run is this one binary:
//! `uavsim run` is the world, which starts one `uavsim agent` per UAV and a `uavsim radio`.

mod bench;
mod floor;
mod foxglove;
mod hosts;

use anyhow::Context as _;
use clap::{Args, Parser, Subcommand};
use protocol::ipc;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit code for bad input: a mission file, a flag or a run name that cannot be used.
const EXIT_BAD_INPUT: u8 = 2;
/// Names the viewer's executable, instead of `uavsim-viewer` beside `uavsim`.
const VIEWER_ENV: &str = "UAVSIM_VIEWER";
/// Names the converter's executable, instead of `uavsim-convert` beside `uavsim`.
const CONVERT_ENV: &str = "UAVSIM_CONVERT";
/// Exit code of a run stopped by SIGINT or SIGTERM (128 + SIGINT, as shells do).
const EXIT_INTERRUPTED: u8 = 130;

#[derive(Parser)]
#[command(
    name = "uavsim",
    version,
    about = "A simulator for swarms of quadrotor UAVs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Say more: -v debug (and iceoryx2's warnings), -vv trace. RUST_LOG, when set, decides
    /// instead (`warn`, `debug`, `iceoryx2=warn`).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,
    /// Say less: warnings and errors only.
    #[arg(short = 'q', global = true, conflicts_with = "verbose")]
    terse: bool,
}

impl Cli {
    /// -1 with -q, else the number of -v.
    fn verbosity(&self) -> i8 {
        if self.terse {
            -1
        } else {
            i8::try_from(self.verbose).unwrap_or(i8::MAX)
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Fly a mission headless and write its results.
    Run(RunArgs),
    /// Check a mission file and print the resolved mission as JSON.
    Check {
        /// The mission file (INI).
        file: PathBuf,
        /// Sets a mission value as if the file said so (repeatable): Global.longLoss=0.2.
        #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
        set: Vec<mission::Override>,
    },
    /// Run a mission over many seeds and values, gathered into one table with plots.
    ///
    /// Every combination of the --set values runs with every seed, as an ordinary
    /// `uavsim run` with its results in OUT/runs/<values>/seed-<N>/; OUT/sweep.csv has a row
    /// per run, OUT/summary.csv and OUT/summary.json the statistics per combination,
    /// OUT/plots/ the plots. Started again with the same arguments, a sweep runs only what
    /// is missing.
    Sweep(SweepArgs),
    /// Measure the cost of a tick against the floors beneath it: the bare futex barrier,
    /// the barrier with the data, and the bare lockstep.
    Bench(bench::BenchArgs),
    /// Remove what dead uavsim processes left in shared memory.
    Clean,
    /// List the running simulations.
    List,
    /// Watch a running simulation in 3D and steer it (or, with --screenshot, write one frame).
    ///
    /// The viewer is its own executable, `uavsim-viewer` beside `uavsim` (built by
    /// `cargo build --release -p viewer_proc`); every argument goes to it
    /// (`uavsim view --help` lists them).
    #[command(disable_help_flag = true)]
    View {
        /// The viewer's arguments: [SIM | --replay RESULTS [--at S]] [--screenshot FILE.png]
        /// [--view 3d|top|agent:ID] [--size WxH] [--wait S].
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<std::ffi::OsString>,
    },
    /// Convert a finished run's results: `--to parquet` writes trajectories.parquet.
    ///
    /// The converter is its own executable, `uavsim-convert` beside `uavsim` (built by
    /// `cargo build --release -p uavsim-convert`), so that the simulator never builds Arrow;
    /// every argument goes to it (`uavsim convert --help` lists them).
    #[command(disable_help_flag = true)]
    Convert {
        /// The converter's arguments: RESULTS --to parquet [--out FILE].
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<std::ffi::OsString>,
    },
    /// Serve a running simulation live to Foxglove or Lichtblick (Foxglove WebSocket protocol).
    ///
    /// The channels are those of run.mcap (docs/foxglove.md); open the URL it prints in
    /// Foxglove with "Open connection", "Foxglove WebSocket". Attaching or leaving changes
    /// nothing in the run.
    Foxglove(foxglove::FoxgloveArgs),
    /// Fly this host's agents of a run on another host (`uavsim run FILE --listen ...`).
    ///
    /// The relay is its own executable, `uavsim-host` beside `uavsim` (built by
    /// `cargo build --release -p uavsim-host`); every argument goes to it
    /// (`uavsim host --help` lists them): --connect tcp/ADDRESS:PORT --name NAME
    /// [--key-file FILE] [--run NAME] [--mission FILE] [--zenoh-config FILE].
    #[command(disable_help_flag = true)]
    Host {
        /// The relay's arguments.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<std::ffi::OsString>,
    },
    /// Control a running simulation (named as `uavsim run` printed it; see `uavsim list`).
    Ctl {
        /// The run's name.
        sim: String,
        #[command(subcommand)]
        action: CtlAction,
    },
    /// The radio process, started by the world with its launch description on stdin.
    #[command(hide = true)]
    Radio {
        /// The run (shown by `ps`; the launch description is authoritative).
        #[arg(long)]
        run: Option<String>,
    },
    /// An agent of the bench's reference floors (started by `uavsim bench`).
    #[command(hide = true)]
    FloorAgent {
        /// What the floor exchanges.
        #[arg(long, value_enum)]
        kind: floor::FloorKind,
        /// The iceoryx2 prefix.
        #[arg(long)]
        prefix: String,
        /// The floor's run name.
        #[arg(long)]
        run: String,
        /// This agent's slot.
        #[arg(long)]
        slot: u32,
    },
    /// One agent process, started by the world with its launch description on stdin.
    #[command(hide = true)]
    Agent {
        /// The run (shown by `ps`; the launch description is authoritative).
        #[arg(long)]
        run: Option<String>,
        /// The agent's id (shown by `ps`).
        #[arg(long)]
        id: Option<u32>,
    },
}

#[derive(Subcommand, Clone, Copy)]
enum CtlAction {
    /// Print where the run is, as JSON: tick, time, paused, pace, every agent's status.
    Status,
    /// Pause before the next tick.
    Pause,
    /// Resume stepping.
    Resume,
    /// Step exactly K ticks, then pause.
    Step {
        /// Ticks to step.
        ticks: u64,
    },
    /// Kill the agent with this id (cause: manual).
    Kill {
        /// Agent id.
        id: u32,
    },
    /// Set the pacing: 0 as fast as possible, 1 real time, 4 four times real time.
    Pace {
        /// Simulated seconds per wall second.
        #[arg(allow_negative_numbers = true)]
        factor: f64,
    },
    /// Print the resolved mission of the run, as JSON.
    Describe,
}

#[derive(Args, Clone)]
struct RunArgs {
    /// The mission file (INI).
    file: PathBuf,
    /// Results folder [default: results/RUN-NAME].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Simulated duration in seconds, instead of the mission's.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Seed, instead of the mission's.
    #[arg(long)]
    seed: Option<u64>,
    /// Sets a mission value as if the file said so (repeatable): Global.longLoss=0.2.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<mission::Override>,
    /// Name of the run, unique among running simulations [default: file stem and a suffix].
    #[arg(long)]
    name: Option<String>,
    /// Pacing: 0 as fast as possible (the default), 1 real time, 4 four times real time.
    #[arg(long, allow_negative_numbers = true)]
    pace: Option<f64>,
    /// Start at once, even when the mission says autoStart=false (as the paper's batch runs do).
    #[arg(long)]
    start: bool,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
    /// Start even when the machine's limits (open files, /dev/shm, processes, memory maps)
    /// look too small for the mission.
    #[arg(long)]
    ignore_limits: bool,
    /// Open a viewer on the run (a process of its own; closing it leaves the run going).
    #[arg(long)]
    viewer: bool,
    /// Serve the run live over the Foxglove WebSocket protocol on ADDRESS:PORT, such as
    /// 127.0.0.1:8765 (a relay process of its own; see `uavsim foxglove`).
    #[arg(long, value_name = "ADDRESS:PORT")]
    foxglove: Option<String>,
    /// Benchmark floor: no physics and no control, agents answer at once.
    #[arg(long, hide = true)]
    bare: bool,
    /// Let relays on other hosts join on this Zenoh endpoint (tcp/ADDRESS:PORT or
    /// tls/ADDRESS:PORT): the mission's agents placed on a host (`[Global] hosts`,
    /// `N\host`) fly there.
    #[arg(long, value_name = "ENDPOINT")]
    listen: Option<String>,
    /// With --listen: a relay must present the key in this file to join.
    #[arg(long, value_name = "FILE")]
    key_file: Option<PathBuf>,
    /// With --listen: a Zenoh configuration file (JSON5) to start from, for TLS or access
    /// control.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
}

#[derive(Args)]
struct SweepArgs {
    /// The mission file (INI).
    file: PathBuf,
    /// Seeds: A..B (both included) or a list 1,5,9 [default: the mission's seed].
    #[arg(long)]
    seeds: Option<String>,
    /// A swept key and its values (repeatable): Global.longLoss=0,0.2,0.4; `\,` is a comma
    /// inside a value.
    #[arg(long = "set", value_name = "SECTION.KEY=V1,V2,...")]
    set: Vec<String>,
    /// The sweep's folder.
    #[arg(long)]
    out: PathBuf,
    /// Runs at a time (one run already keeps two cores busy).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Simulated duration of every run in seconds, instead of the mission's.
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Start every run at once, even when the mission says autoStart=false.
    #[arg(long)]
    start: bool,
}

// Agents run in this executable: an allocation over their memory limit ends one with the
// exit code that says so, not an abort.
#[global_allocator]
static ALLOCATOR: protocol::attach::ExitWhenOutOfMemory = protocol::attach::ExitWhenOutOfMemory;

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Agents and the radio name themselves when they start.
    if !matches!(cli.command, Command::Agent { .. } | Command::Radio { .. }) {
        let program = match cli.command {
            Command::Sweep(_) => "uavsim sweep",
            _ => "uavsim",
        };
        protocol::logging::init(program, cli.verbosity());
    }
    match cli.command {
        Command::Agent { .. } => agent_proc::run_builtin(),
        Command::FloorAgent {
            kind,
            prefix,
            run,
            slot,
        } => match floor::agent(kind, &prefix, &run, slot) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(&e),
        },
        Command::Radio { .. } => radio_proc::run(),
        Command::Check { file, set } => match load_mission(&file, &set).and_then(|loaded| {
            check_python(&loaded.mission)?;
            Ok(loaded.mission)
        }) {
            Ok(mission) => match serde_json::to_string_pretty(&mission) {
                Ok(json) => {
                    println!("{json}");
                    ExitCode::SUCCESS
                }
                Err(e) => fail(&e.into()),
            },
            Err(code) => code,
        },
        Command::Run(args) => run(args),
        Command::Sweep(args) => sweep(args),
        Command::Bench(args) => match bench::run(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(&e),
        },
        Command::Clean => clean(),
        Command::List => list(),
        Command::View { args } => view(&args),
        Command::Host { args } => hosts::relay(&args),
        Command::Foxglove(args) => foxglove::serve(args),
        Command::Convert { args } => convert(&args),
        Command::Ctl { sim, action } => ctl(&sim, action),
    }
}

fn fail(e: &anyhow::Error) -> ExitCode {
    let text = error_text(e);
    // A child of a run (a floor agent, the gateway) leaves it for the world to name.
    protocol::last_words::say(&text);
    eprintln!("uavsim: error: {text}");
    ExitCode::FAILURE
}

/// An error and its causes on one line, each cause once: many of the libraries' errors
/// print their source in their own message as well as giving it as their source.
fn error_text(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.ends_with(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}

fn bad_input(message: &str) -> ExitCode {
    protocol::last_words::say(message);
    eprintln!("uavsim: error: {message}");
    ExitCode::from(EXIT_BAD_INPUT)
}

/// Reads and resolves a mission file with the command line's `--set` values; a refusal is
/// printed and becomes exit code 2.
fn load_mission(file: &Path, set: &[mission::Override]) -> Result<mission::Loaded, ExitCode> {
    mission::load_source(file, &agent_proc::behaviours::Catalog, set).map_err(|e| {
        if set.is_empty() {
            bad_input(&e.to_string())
        } else {
            let given: Vec<String> = set.iter().map(|o| format!("--set {o}")).collect();
            bad_input(&format!("{e} (with {})", given.join(" ")))
        }
    })
}

/// The mission with the command line's overrides, or the reason they are refused.
fn resolved(args: &RunArgs) -> Result<mission::Loaded, ExitCode> {
    let mut loaded = load_mission(&args.file, &args.set)?;
    let mission = &mut loaded.mission;
    if let Some(duration) = args.duration {
        let range = mission::bounds::DURATION_S;
        if !range.contains(duration) {
            return Err(bad_input(&format!(
                "--duration: expected a positive number of seconds, found {duration:?} (range: {range})"
            )));
        }
        mission.duration_s = duration;
    }
    if let Some(seed) = args.seed {
        mission.seed = seed;
    }
    if args.start {
        mission.auto_start = true;
    }
    if let Some(pace) = args.pace
        && let Err(e) = protocol::control::check_pace(pace)
    {
        return Err(bad_input(&format!("--pace: {e}")));
    }
    Ok(loaded)
}

/// A run name from the mission file's stem and a suffix no other running run has.
fn default_run_name(file: &Path) -> String {
    let stem: String = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into())
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '-'
            }
        })
        .take(40)
        .collect();
    // The wall clock only picks a name here; nothing simulated depends on it.
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    let suffix = (std::process::id().wrapping_mul(2_654_435_761) ^ nanos) & 0xff_ffff;
    format!("{stem}-{suffix:06x}")
}

/// Loads the mission's Python behaviours as their agents will; a refusal is printed and
/// becomes exit code 2.
fn check_python(mission: &model::mission::Mission) -> Result<(), ExitCode> {
    world_proc::python::check_behaviours(mission).map_err(|e| bad_input(&e.to_string()))
}

/// `uavsim run`: reads and resolves the mission once, checks everything, then flies it in
/// this process (the world's: its pid is the run's).
fn run(args: RunArgs) -> ExitCode {
    let mission::Loaded { mission, digest } = match resolved(&args) {
        Ok(loaded) => loaded,
        Err(code) => return code,
    };
    if let Err(code) = check_python(&mission) {
        return code;
    }
    let needs = world_proc::limits::Needs::of(&mission);
    match world_proc::limits::Limits::of_this_machine().check(&needs) {
        Err(short) if !args.ignore_limits => return bad_input(&short.to_string()),
        Err(short) => log::warn!("{short} (ignored: --ignore-limits)"),
        Ok(()) => {}
    }
    let hosts = match hosts::options(&args, &mission, digest) {
        Ok(hosts) => hosts,
        Err(code) => return code,
    };
    let name = args
        .name
        .clone()
        .unwrap_or_else(|| default_run_name(&args.file));
    if let Err(e) = protocol::services::RunNamespace::new(&name) {
        return bad_input(&format!("--name: {e}"));
    }
    let uavsim_exe = match std::env::current_exe().context("cannot find the uavsim executable") {
        Ok(exe) => exe,
        Err(e) => return fail(&e),
    };
    if args.viewer {
        // Its own process: it waits for the world to come up, and the run never waits for it.
        let viewer = match viewer_exe() {
            Ok(viewer) => viewer,
            Err(message) => {
                eprintln!("uavsim: error: --viewer: {message}");
                return ExitCode::FAILURE;
            }
        };
        let startup_s = mission.startup_timeout_s + 5.0;
        if let Err(e) = std::process::Command::new(&viewer)
            .args([name.as_str(), "--wait", &startup_s.min(3600.0).to_string()])
            .spawn()
        {
            return fail(&anyhow::Error::new(e).context("cannot start the viewer"));
        }
    }
    if let Some(address) = &args.foxglove {
        let listener = match foxglove::bind("--foxglove", address) {
            Ok(l) => l,
            Err(message) => return bad_input(&message),
        };
        eprintln!(
            "uavsim: Foxglove: {} (open it in Foxglove: Open connection, Foxglove WebSocket)",
            foxglove::url_of(&listener)
        );
        let startup_s = mission.startup_timeout_s + 5.0;
        if let Err(e) = foxglove::spawn_relay(&uavsim_exe, &name, listener, startup_s) {
            return fail(&anyhow::Error::new(e).context("cannot start the Foxglove relay"));
        }
    }
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&name));
    let options = world_proc::WorldOptions {
        hosts,
        run_name: name.clone(),
        ipc_prefix: ipc::prefix_from_env(),
        uavsim_exe,
        out_dir: Some(out_dir.clone()),
        bare: args.bare,
        pace: args.pace.unwrap_or(0.0),
        progress: if args.quiet {
            world_proc::ProgressMode::Quiet
        } else {
            world_proc::ProgressMode::Auto
        },
    };
    fly(&mission, &options, &out_dir)
}

/// Flies `mission` as the world and says how the run ended.
fn fly(
    mission: &model::mission::Mission,
    options: &world_proc::WorldOptions,
    out_dir: &Path,
) -> ExitCode {
    let name = &options.run_name;
    println!(
        "uavsim: run {name}: {} UAV(s), {} s simulated, results in {}",
        mission.agents.len(),
        mission.duration_s,
        out_dir.display()
    );
    match world_proc::run(mission, options) {
        Ok(report) if !report.results_complete => {
            eprintln!(
                "uavsim: {name} stopped at once by a second interrupt at {:.1} s simulated: the results in {} are incomplete",
                report.summary.sim_time_s,
                out_dir.display()
            );
            ExitCode::from(EXIT_INTERRUPTED)
        }
        Ok(report) => {
            let s = &report.summary;
            let t = &report.timing;
            eprintln!(
                "uavsim: {name} {}: {:.1} s simulated in {:.1} s (RTF {:.1}), {}/{} UAV(s) alive",
                match s.end {
                    world_proc::results::RunEnd::Completed => "completed",
                    world_proc::results::RunEnd::Interrupted => "interrupted",
                    world_proc::results::RunEnd::Failed => "failed",
                },
                s.sim_time_s,
                t.wall_s,
                t.real_time_factor,
                s.agents_alive,
                s.agents.len()
            );
            match s.end {
                world_proc::results::RunEnd::Completed => ExitCode::SUCCESS,
                world_proc::results::RunEnd::Interrupted => ExitCode::from(EXIT_INTERRUPTED),
                world_proc::results::RunEnd::Failed => ExitCode::FAILURE,
            }
        }
        Err(e @ world_proc::WorldError::Link(protocol::lockstep::CreateError::RunNameTaken(_))) => {
            bad_input(&e.to_string())
        }
        Err(e) => fail(&e.into()),
    }
}

/// `uavsim sweep`: runs what the sweep folder lacks, then writes its tables and plots.
fn sweep(args: SweepArgs) -> ExitCode {
    let uavsim_exe = match std::env::current_exe() {
        Ok(exe) => exe,
        Err(e) => return fail(&anyhow::Error::new(e).context("cannot find the uavsim executable")),
    };
    let options = sweep::SweepOptions {
        mission: args.file,
        seeds: args.seeds,
        sets: args.set,
        out: args.out,
        jobs: args.jobs,
        duration_s: args.duration,
        start: args.start,
        uavsim_exe,
        catalog: &agent_proc::behaviours::Catalog,
    };
    match sweep::run(&options) {
        Ok(report) => {
            let table = options.out.join("sweep.csv");
            eprintln!(
                "uavsim sweep: {} of {} run(s) in {}: {} completed, {} failed; statistics in {}, plots in {}",
                report.rows,
                report.planned,
                table.display(),
                report.rows - report.failed,
                report.failed,
                options.out.join("summary.csv").display(),
                options.out.join("plots").display()
            );
            if report.interrupted {
                eprintln!(
                    "uavsim sweep: interrupted; the same command runs the {} run(s) still missing",
                    report.missing
                );
                ExitCode::from(EXIT_INTERRUPTED)
            } else if report.failed > 0 {
                ExitCode::FAILURE
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) if e.is_bad_input() => bad_input(&e.to_string()),
        Err(e) => fail(&e.into()),
    }
}

/// `uavsim clean`: removes what dead processes left under this prefix.
fn clean() -> ExitCode {
    let prefix = ipc::prefix_from_env();
    let config = match ipc::config(&prefix) {
        Ok(c) => c,
        Err(e) => return bad_input(&e.to_string()),
    };
    let mut report = ipc::cleanup_dead_nodes(&config, ipc::NODE_NAME_PREFIX);
    // Tick barriers whose world is gone (a world SIGKILLed before its agents noticed).
    let (removed, failed) = protocol::ipc::remove_stale_barriers(&config, &prefix);
    report.removed.extend(
        removed
            .iter()
            .map(|run| format!("the tick barrier of {run}")),
    );
    report.failed.extend(failed);
    println!(
        "uavsim: removed what {} dead process(es) left{}",
        report.removed.len(),
        if report.removed.is_empty() {
            String::new()
        } else {
            format!(": {}", report.removed.join(", "))
        }
    );
    if !report.failed.is_empty() {
        eprintln!("uavsim: could not clean: {}", report.failed.join(", "));
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

/// A control client of the running simulation `sim`, or the message to print.
fn control_client(
    sim: &str,
) -> Result<
    (
        iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>,
        protocol::control::ControlClient,
    ),
    String,
> {
    let config = ipc::config(&ipc::prefix_from_env()).map_err(|e| e.to_string())?;
    let ns = protocol::services::RunNamespace::new(sim).map_err(|e| e.to_string())?;
    let node = ipc::create_node(&config, &format!("{}ctl", ipc::NODE_NAME_PREFIX))
        .map_err(|e| e.to_string())?;
    match protocol::control::ControlClient::open(&node, &ns) {
        Ok(client) => Ok((node, client)),
        Err(_) => {
            let names = protocol::ipc::running_simulations(&config);
            Err(if names.is_empty() {
                format!("no simulation named '{sim}' is running (none is)")
            } else {
                format!(
                    "no simulation named '{sim}' is running; running: {}",
                    names.join(", ")
                )
            })
        }
    }
}

/// The viewer's executable, `uavsim-viewer`: where `UAVSIM_VIEWER` says, else beside this
/// executable (where cargo builds it), else on `PATH`.
fn viewer_exe() -> Result<PathBuf, String> {
    companion_exe(
        "uavsim-viewer",
        VIEWER_ENV,
        "the viewer is not built: it is its own executable, uavsim-viewer, so that the \
         headless simulator builds without the GPU stack; build it with \
         `cargo build --release -p viewer_proc` (a few minutes) and run this again",
    )
}

/// An executable of uavsim's beside this one: where the variable `env` says, else beside
/// this executable (where cargo builds it), else on `PATH`; `missing` says how to build it.
fn companion_exe(name: &str, env: &str, missing: &str) -> Result<PathBuf, String> {
    if let Some(path) = std::env::var_os(env) {
        let path = PathBuf::from(path);
        return if path.is_file() {
            Ok(path)
        } else {
            Err(format!(
                "{env}={} names no file; unset it to use the {name} built beside uavsim",
                path.display()
            ))
        };
    }
    let beside = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(|dir| dir.join(name)));
    let on_path: Vec<PathBuf> = std::env::var_os("PATH")
        .map(|paths| {
            std::env::split_paths(&paths)
                .map(|dir| dir.join(name))
                .collect()
        })
        .unwrap_or_default();
    beside
        .into_iter()
        .chain(on_path)
        .find(|path| path.is_file())
        .ok_or_else(|| missing.to_string())
}

/// `uavsim view ARGS`: becomes the viewer, `uavsim-viewer ARGS`.
fn view(args: &[std::ffi::OsString]) -> ExitCode {
    become_companion(viewer_exe(), "viewer", args)
}

/// `uavsim convert ARGS`: becomes the converter, `uavsim-convert ARGS`.
fn convert(args: &[std::ffi::OsString]) -> ExitCode {
    let exe = companion_exe(
        "uavsim-convert",
        CONVERT_ENV,
        "the converter is not built: it is its own executable, uavsim-convert, so that the \
         simulator builds without Arrow; build it with `cargo build --release -p uavsim-convert` \
         (about 2 minutes) and run this again",
    );
    become_companion(exe, "converter", args)
}

/// Becomes the companion executable `exe` with `args` (exec); `what` names it when it is
/// missing or cannot start.
fn become_companion(
    exe: Result<PathBuf, String>,
    what: &str,
    args: impl IntoIterator<Item = impl AsRef<std::ffi::OsStr>>,
) -> ExitCode {
    let exe = match exe {
        Ok(exe) => exe,
        Err(message) => {
            eprintln!("uavsim: error: {message}");
            return ExitCode::FAILURE;
        }
    };
    // exec only returns on failure; on success this process is the companion.
    let e = std::process::Command::new(&exe).args(args).exec();
    fail(&anyhow::Error::new(e).context(format!("cannot start the {what} {}", exe.display())))
}

/// `uavsim list`: one line per running simulation.
fn list() -> ExitCode {
    let config = match ipc::config(&ipc::prefix_from_env()) {
        Ok(c) => c,
        Err(e) => return bad_input(&e.to_string()),
    };
    for name in protocol::ipc::running_simulations(&config) {
        let line = match control_client(&name) {
            Ok((_node, client)) => match client.request(
                &protocol::control::ControlRequest::Status,
                std::time::Duration::from_secs(2),
            ) {
                Ok(protocol::control::ControlReply {
                    status: Some(s), ..
                }) => {
                    let alive = s.agents.iter().filter(|a| a.status == "alive").count();
                    format!(
                        "{name}\t{:.1}/{:.1} s\t{alive}/{} alive\t{}",
                        s.sim_time_s,
                        s.duration_s,
                        s.agents.len(),
                        if s.paused { "paused" } else { "running" }
                    )
                }
                _ => format!("{name}\t(no answer)"),
            },
            Err(_) => format!("{name}\t(no control channel)"),
        };
        println!("{line}");
    }
    ExitCode::SUCCESS
}

/// `uavsim ctl SIM ACTION`.
fn ctl(sim: &str, action: CtlAction) -> ExitCode {
    use protocol::control::ControlRequest;
    let request = match action {
        CtlAction::Status => ControlRequest::Status,
        CtlAction::Pause => ControlRequest::Pause,
        CtlAction::Resume => ControlRequest::Resume,
        CtlAction::Step { ticks } => ControlRequest::Step { ticks },
        CtlAction::Kill { id } => ControlRequest::Kill { agent: id },
        CtlAction::Pace { factor } => ControlRequest::Pace { factor },
        CtlAction::Describe => ControlRequest::Describe,
    };
    let (_node, client) = match control_client(sim) {
        Ok(c) => c,
        Err(message) => return bad_input(&message),
    };
    let reply = match client.request(&request, std::time::Duration::from_secs(5)) {
        Ok(r) => r,
        Err(e) => return fail(&anyhow::anyhow!("{sim}: {e}")),
    };
    if !reply.ok {
        return bad_input(&format!("{sim}: {}", reply.error.unwrap_or_default()));
    }
    let printed = match (action, reply.mission, reply.status) {
        (CtlAction::Describe, Some(mission), _) => serde_json::to_string_pretty(&mission),
        (_, _, Some(status)) => serde_json::to_string_pretty(&status),
        _ => Ok(String::new()),
    };
    match printed {
        Ok(text) => {
            println!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => fail(&e.into()),
    }
}

#[cfg(test)]
mod tests {
    use super::error_text;

    #[test]
    fn an_error_names_each_cause_once() {
        let full = world_proc::results::ResultsError::Write {
            path: "/r/trajectories.csv".into(),
            source: std::io::Error::from_raw_os_error(libc::ENOSPC),
        };
        assert_eq!(
            error_text(&anyhow::Error::new(full)),
            "cannot write /r/trajectories.csv: No space left on device (os error 28)"
        );
        let chained = anyhow::anyhow!("inner").context("outer");
        assert_eq!(error_text(&chained), "outer: inner");
    }
}
