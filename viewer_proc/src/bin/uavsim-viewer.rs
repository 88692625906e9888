//! `uavsim-viewer`: the viewer's own executable. `uavsim view` and `uavsim run --viewer`
//! start it, so that the headless simulator builds without the GPU stack; it can also be
//! run by itself with the same arguments as `uavsim view`.

use clap::Parser;
use protocol::ipc;
use protocol::ipc::ChooseError;
use std::path::PathBuf;
use std::process::ExitCode;
use viewer_proc::screenshot::ScreenshotError;
use viewer_proc::session::AttachError;

/// Exit code for bad input: a flag or a run name that cannot be used.
const EXIT_BAD_INPUT: u8 = 2;

/// Watch a running simulation in 3D and steer it (or, with --screenshot, write one frame).
#[derive(Parser)]
#[command(name = "uavsim view", version)]
struct ViewArgs {
    /// The run's name; with one simulation running it may be left out.
    sim: Option<String>,
    /// Render one frame of the live state offscreen to this PNG, then exit (no window).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// The view of the screenshot: 3d, top or agent:ID.
    #[arg(long, default_value = "3d")]
    view: String,
    /// Size of the screenshot, WIDTHxHEIGHT pixels (each 1 to 16384).
    #[arg(long, default_value = "1280x720")]
    size: String,
    /// Seconds to wait for the simulation to appear (0 to 3600; `uavsim run --viewer` uses it).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    wait: f64,
    /// Play a finished run from its results folder instead (read-only: a timeline to scrub,
    /// pause and speed up; no run control).
    #[arg(long, value_name = "RESULTS", conflicts_with_all = ["sim", "wait"])]
    replay: Option<PathBuf>,
    /// With --replay: the simulated time to start at, or of the screenshot, s (0 to the
    /// run's end).
    #[arg(
        long,
        value_name = "SECONDS",
        requires = "replay",
        allow_negative_numbers = true
    )]
    at: Option<f64>,
}

/// The largest side of a screenshot, pixels (wgpu's usual texture limit).
const MAX_SIDE_PX: u32 = 16_384;
/// The longest wait for a simulation to appear, s.
const MAX_WAIT_S: f64 = 3600.0;

/// Views the run the command line names.
fn main() -> ExitCode {
    let args = ViewArgs::parse();
    view(&args)
}

/// Says why the viewer stopped, with every cause; exit code 1.
fn fail(e: &anyhow::Error) -> ExitCode {
    eprintln!("uavsim: error: {e:#}");
    ExitCode::FAILURE
}

/// Refuses a bad command line with `message`; exit code 2.
fn bad_input(message: &str) -> ExitCode {
    eprintln!("uavsim: error: {message}");
    ExitCode::from(EXIT_BAD_INPUT)
}

/// WIDTHxHEIGHT in pixels, each side within 1..=MAX_SIDE_PX.
fn parse_size(text: &str) -> Option<(u32, u32)> {
    let (w, h) = text.split_once('x')?;
    let (w, h) = (w.parse::<u32>().ok()?, h.parse::<u32>().ok()?);
    let side = 1..=MAX_SIDE_PX;
    (side.contains(&w) && side.contains(&h)).then_some((w, h))
}

/// A window on a running simulation, or one frame of it as a PNG.
fn view(args: &ViewArgs) -> ExitCode {
    let prefix = ipc::prefix_from_env();
    let kind = match viewer_proc::ViewKind::parse(&args.view) {
        Ok(k) => k,
        Err(e) => return bad_input(&format!("--view: {e}")),
    };
    let Some((width, height)) = parse_size(&args.size) else {
        return bad_input(&format!(
            "--size: expected WIDTHxHEIGHT in pixels, each 1 to {MAX_SIDE_PX}, such as 1280x720, found '{}'",
            args.size
        ));
    };
    if let Some(dir) = &args.replay {
        return replay(args, dir, kind, (width, height));
    }
    if !(args.wait.is_finite() && (0.0..=MAX_WAIT_S).contains(&args.wait)) {
        return bad_input(&format!(
            "--wait: expected seconds from 0 to {MAX_WAIT_S}, found {}",
            args.wait
        ));
    }
    let name = match pick_simulation(&prefix, args.sim.as_deref(), args.wait) {
        Ok(n) => n,
        Err(message) => return bad_input(&message),
    };
    let session = match viewer_proc::Session::attach(&prefix, &name) {
        Ok(s) => s,
        Err(e) => return bad_input(&e.to_string()),
    };
    match &args.screenshot {
        Some(path) => {
            let options = viewer_proc::ScreenshotOptions {
                view: kind,
                width,
                height,
            };
            match viewer_proc::screenshot(&session, &options, path) {
                Ok(shot) => {
                    println!(
                        "uavsim: wrote {} ({width}x{height}, {} view of {name} at tick {}, drawn by {})",
                        path.display(),
                        args.view,
                        shot.tick,
                        shot.adapter
                    );
                    ExitCode::SUCCESS
                }
                Err(ScreenshotError::UnknownAgent(id)) => {
                    bad_input(&format!("--view agent:{id}: no UAV with id {id} in {name}"))
                }
                Err(e) => fail(&e.into()),
            }
        }
        None => match viewer_proc::app::run(session, kind) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(&e.into()),
        },
    }
}

/// `--replay RESULTS`: a window on the finished run, or one frame of it as a PNG.
fn replay(
    args: &ViewArgs,
    dir: &std::path::Path,
    kind: viewer_proc::ViewKind,
    (width, height): (u32, u32),
) -> ExitCode {
    let mut replay = match viewer_proc::replay::Replay::load(dir) {
        Ok(r) => r,
        Err(e) => return bad_input(&format!("--replay: {e}")),
    };
    let end = replay.end_s();
    let at = args.at.unwrap_or(0.0);
    if !(at.is_finite() && (0.0..=end).contains(&at)) {
        return bad_input(&format!(
            "--at: expected seconds from 0 to {end} (the run's last sample), found {at}"
        ));
    }
    replay.seek(at);
    let Some(path) = &args.screenshot else {
        return match viewer_proc::app::replay(replay, kind) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(&e.into()),
        };
    };
    let options = viewer_proc::ScreenshotOptions {
        view: kind,
        width,
        height,
    };
    let drawn =
        viewer_proc::screenshot::render_replay(&replay, at, &options).and_then(|(pixels, shot)| {
            viewer_proc::screenshot::write_png(path, &pixels, width, height)?;
            Ok(shot)
        });
    match drawn {
        Ok(shot) => {
            println!(
                "uavsim: wrote {} ({width}x{height}, {} view of the replay of {} at tick {}, drawn by {})",
                path.display(),
                args.view,
                replay.run,
                shot.tick,
                shot.adapter
            );
            ExitCode::SUCCESS
        }
        Err(ScreenshotError::UnknownAgent(id)) => bad_input(&format!(
            "--view agent:{id}: no UAV with id {id} in {}",
            replay.run
        )),
        Err(e) => fail(&e.into()),
    }
}

/// The simulation to view: the one named, the only one running, or the user's pick.
fn pick_simulation(prefix: &str, name: Option<&str>, wait_s: f64) -> Result<String, String> {
    use std::io::IsTerminal as _;
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs_f64(wait_s);
    loop {
        match viewer_proc::choose(prefix, name) {
            Ok(n) => return Ok(n),
            Err(AttachError::Choose(ChooseError::Ambiguous(names)))
                if std::io::stdin().is_terminal() =>
            {
                return ask_which(&names);
            }
            Err(e) if std::time::Instant::now() >= deadline => return Err(e.to_string()),
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(100)),
        }
    }
}

/// Asks on the terminal which of several running simulations to view.
fn ask_which(names: &[String]) -> Result<String, String> {
    eprintln!("uavsim: several simulations are running:");
    for (i, n) in names.iter().enumerate() {
        eprintln!("  {}  {n}", i + 1);
    }
    eprint!("view which (1-{})? ", names.len());
    let mut line = String::new();
    std::io::stdin()
        .read_line(&mut line)
        .map_err(|e| e.to_string())?;
    line.trim()
        .parse::<usize>()
        .ok()
        .and_then(|k| names.get(k.wrapping_sub(1)).cloned())
        .ok_or_else(|| format!("expected a number from 1 to {}", names.len()))
}

#[cfg(test)]
mod tests {
    use super::parse_size;

    #[test]
    fn sizes_within_the_range_are_taken_and_others_refused() {
        assert_eq!(parse_size("1280x720"), Some((1280, 720)));
        assert_eq!(parse_size("1x16384"), Some((1, 16384)));
        for bad in ["0x10", "10x0", "16385x10", "100by100", "x", "-1x5", ""] {
            assert_eq!(parse_size(bad), None, "{bad}");
        }
    }
}
