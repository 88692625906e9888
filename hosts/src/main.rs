//! `uavsim-host`: agents on other hosts, over Zenoh. Two roles, one executable:
//!
//! - `uavsim-host gateway`: started by the world of a run with `--listen`; speaks in the run
//!   for every agent on another host (its launch description on stdin);
//! - `uavsim-host relay` (what `uavsim host` becomes): joins such a run from another host
//!   and flies the agents the mission places there.
//!
//! The protocol between them is in docs/hosts.md.

mod gateway;
mod link;
mod message;
mod ping;
mod relay;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Exit code for bad input or a refusal: nothing was started.
const EXIT_BAD_INPUT: u8 = 2;

#[derive(Parser)]
#[command(
    name = "uavsim host",
    version,
    about = "Fly a run's agents on this host: join a run started with `uavsim run FILE --listen ENDPOINT`"
)]
struct Cli {
    #[command(subcommand)]
    command: Role,
}

#[derive(Subcommand)]
enum Role {
    /// Join a run and fly the agents its mission places on this host.
    Relay(RelayArgs),
    /// The world's side (started by the world, its launch description on stdin).
    #[command(hide = true)]
    Gateway {
        /// The run (shown by `ps`; the launch description is authoritative).
        #[arg(long)]
        run: Option<String>,
    },
    /// Zenoh's own round trip between two processes of this machine, as the link is set up
    /// (`uavsim bench --hosts` prints it).
    Ping {
        /// Round trips measured.
        #[arg(long, default_value_t = 2000)]
        rounds: usize,
        /// Bytes of each message (20 UAVs' state is about 3 KB).
        #[arg(long, default_value_t = 3100)]
        bytes: usize,
    },
    /// The other end of `ping`.
    #[command(hide = true)]
    Echo {
        /// The endpoint of `ping`.
        #[arg(long)]
        connect: String,
        /// Who answers.
        #[arg(long, value_enum)]
        echo: ping::Echo,
    },
}

#[derive(clap::Args)]
struct RelayArgs {
    /// The world's endpoint, as its `--listen` (tcp/ADDRESS:PORT or tls/ADDRESS:PORT).
    #[arg(long, value_name = "ENDPOINT")]
    connect: String,
    /// This host's name, as the mission places agents on it ([Global] hosts, N\host).
    #[arg(long)]
    name: String,
    /// The run's key, when it was started with --key-file.
    #[arg(long, value_name = "FILE")]
    key_file: Option<PathBuf>,
    /// Join only the run of this name.
    #[arg(long)]
    run: Option<String>,
    /// Join only a run of this mission file (compared byte for byte, by digest).
    #[arg(long, value_name = "FILE")]
    mission: Option<PathBuf>,
    /// A Zenoh configuration file (JSON5) to start from, for TLS or access control.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
    /// `uavsim`, for the built-in behaviours [default: beside this executable].
    #[arg(long, value_name = "PATH")]
    uavsim_exe: Option<PathBuf>,
}

fn main() -> ExitCode {
    // Levels from RUST_LOG (the world hands its own to the gateway).
    protocol::logging::init("uavsim", 0);
    match Cli::parse().command {
        Role::Gateway { .. } => match gateway::run() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("uavsim: error: host gateway: {e}");
                ExitCode::from(EXIT_BAD_INPUT)
            }
        },
        Role::Relay(args) => relay(args),
        Role::Ping { rounds, bytes } => ping(rounds, bytes),
        Role::Echo { connect, echo } => match ping::echo(&connect, echo) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("uavsim: error: {e}");
                ExitCode::FAILURE
            }
        },
    }
}

/// `uavsim-host ping`: prints the round trip with either echo.
fn ping(rounds: usize, bytes: usize) -> ExitCode {
    if rounds == 0 || bytes > 16 << 20 {
        return bad_input("--rounds: at least 1; --bytes: at most 16 MiB");
    }
    for (echo, who) in [
        (ping::Echo::Callback, "echoed by Zenoh's receiving thread"),
        (
            ping::Echo::Thread,
            "echoed from a thread it is handed to (as a relay does)",
        ),
    ] {
        match ping::measure(rounds, bytes, echo) {
            Ok(rtts) => println!(
                "zenoh round trip on 127.0.0.1, {bytes} bytes, {who}: median {:.1} µs, 90 % {:.1} µs",
                rtts[rtts.len() / 2],
                rtts[rtts.len() * 9 / 10]
            ),
            Err(e) => {
                eprintln!("uavsim: error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}

fn bad_input(message: &str) -> ExitCode {
    eprintln!("uavsim: error: {message}");
    ExitCode::from(EXIT_BAD_INPUT)
}

/// `uavsim host`: checks its flags, then joins and flies.
fn relay(args: RelayArgs) -> ExitCode {
    if let Err(e) = model::hosts::check_endpoint(&args.connect) {
        return bad_input(&format!("--connect: {e}"));
    }
    if let Err(e) = check_host_name(&args.name) {
        return bad_input(&format!("--name: {e}"));
    }
    if let Some(run) = &args.run
        && let Err(e) = protocol::services::RunNamespace::new(run)
    {
        return bad_input(&format!("--run: {e}"));
    }
    let key = match args
        .key_file
        .as_deref()
        .map(model::hosts::read_key)
        .transpose()
    {
        Ok(key) => key,
        Err(e) => return bad_input(&format!("--key-file: {e}")),
    };
    let mission_digest = match &args.mission {
        Some(path) => match std::fs::read(path) {
            Ok(bytes) => Some(model::mission::digest_hex(&bytes)),
            Err(e) => return bad_input(&format!("--mission: cannot read {}: {e}", path.display())),
        },
        None => None,
    };
    if let Some(path) = &args.zenoh_config
        && !path.is_file()
    {
        return bad_input(&format!("--zenoh-config: {} is not a file", path.display()));
    }
    let uavsim_exe = args.uavsim_exe.clone().or_else(|| {
        std::env::current_exe()
            .ok()
            .and_then(|exe| exe.parent().map(|dir| dir.join("uavsim")))
    });
    let Some(uavsim_exe) = uavsim_exe.filter(|p| p.is_file()) else {
        return bad_input("--uavsim-exe: no uavsim executable beside uavsim-host; name it");
    };
    if let Err(e) = protocol::signals::install_termination_handlers() {
        eprintln!("uavsim: error: cannot set up signal handling: {e}");
        return ExitCode::FAILURE;
    }
    let opts = relay::RelayOptions {
        connect: args.connect,
        name: args.name,
        key,
        run: args.run,
        mission_digest,
        zenoh_config: args.zenoh_config,
        uavsim_exe,
    };
    match relay::run(&opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is_refusal() => bad_input(&e.to_string()),
        Err(e) => {
            eprintln!("uavsim: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A host name: 1 to 32 letters, digits, `-` or `_`, and not `world` (the world's own).
fn check_host_name(name: &str) -> Result<(), String> {
    if !model::hosts::is_host_name(name) {
        return Err(format!(
            "expected 1 to 32 letters, digits, '-' or '_', found {name:?}"
        ));
    }
    if name == model::hosts::WORLD_HOST {
        return Err("'world' is the world's own host; a relay has another name".to_string());
    }
    Ok(())
}
