//! Agents on other hosts, from the command line: `uavsim run --listen` checks what the
//! world's gateway will need, and `uavsim host` becomes the relay (`uavsim-host relay`).

use crate::{RunArgs, bad_input, companion_exe};
use model::mission::Mission;
use std::path::PathBuf;
use std::process::ExitCode;
use world_proc::HostsOptions;

/// Names the host executable, instead of `uavsim-host` beside `uavsim`.
const HOST_ENV: &str = "UAVSIM_HOST_EXE";

/// `uavsim-host`, or how to build it.
fn host_exe() -> Result<PathBuf, String> {
    companion_exe(
        "uavsim-host",
        HOST_ENV,
        "agents on other hosts need uavsim-host, its own executable, so that the simulator \
         builds without Zenoh; build it with `cargo build --release -p uavsim-host` (a few \
         minutes) and run this again",
    )
}

/// What the world's gateway needs for `mission` with the flags of `args`: `None` when every
/// agent flies here. A flag the mission cannot use, a bad endpoint, an unreadable key or
/// a missing executable is refused (exit 2) before anything starts.
/// `digest` is that of the mission file's bytes, as read for `mission`.
pub fn options(
    args: &RunArgs,
    mission: &Mission,
    digest: String,
) -> Result<Option<HostsOptions>, ExitCode> {
    let hosts = mission.hosts();
    let file = args.file.display();
    let Some(listen) = &args.listen else {
        if !hosts.is_empty() {
            return Err(bad_input(&format!(
                "{file} places agents on other hosts ({}) ([Global] hosts or N\\host): start it with --listen ENDPOINT (for instance --listen tcp/0.0.0.0:7447) and a relay on each host (uavsim host)",
                hosts.join(", ")
            )));
        }
        for (flag, given) in [
            ("--key-file", args.key_file.is_some()),
            ("--zenoh-config", args.zenoh_config.is_some()),
        ] {
            if given {
                return Err(bad_input(&format!("{flag} is for a run with --listen")));
            }
        }
        return Ok(None);
    };
    if hosts.is_empty() {
        return Err(bad_input(&format!(
            "--listen: {file} places no agent on another host ([Global] hosts or N\\host)"
        )));
    }
    model::hosts::check_endpoint(listen).map_err(|e| bad_input(&format!("--listen: {e}")))?;
    let key = match &args.key_file {
        Some(path) => {
            Some(model::hosts::read_key(path).map_err(|e| bad_input(&format!("--key-file: {e}")))?)
        }
        None => None,
    };
    if let Some(path) = &args.zenoh_config
        && !path.is_file()
    {
        return Err(bad_input(&format!(
            "--zenoh-config: {} is not a file",
            path.display()
        )));
    }
    let exe = host_exe().map_err(|e| bad_input(&format!("--listen: {e}")))?;
    Ok(Some(HostsOptions {
        listen: listen.clone(),
        exe,
        zenoh_config: args.zenoh_config.clone(),
        key,
        mission_digest: digest,
    }))
}

/// `uavsim host ARGS`: becomes the relay, `uavsim-host relay ARGS`, which starts this
/// executable for the built-in behaviours.
pub fn relay(args: &[std::ffi::OsString]) -> ExitCode {
    let mut all: Vec<std::ffi::OsString> = vec!["relay".into()];
    if let Ok(me) = std::env::current_exe() {
        all.extend(["--uavsim-exe".into(), me.into()]);
    }
    all.extend(args.iter().cloned());
    crate::become_companion(host_exe(), "relay", all)
}
