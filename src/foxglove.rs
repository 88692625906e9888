//! `uavsim foxglove` and `uavsim run --foxglove`: a run's channels live over the Foxglove
//! WebSocket protocol (the relay is `foxglove_relay`; this is its command line).

use std::net::{SocketAddr, TcpListener};
use std::process::ExitCode;

/// Where the relay listens unless told otherwise: this machine only.
pub const DEFAULT_LISTEN: &str = "127.0.0.1:8765";

/// The longest wait for a simulation to appear, s.
const MAX_WAIT_S: f64 = 3600.0;

/// `uavsim foxglove`'s arguments.
#[derive(clap::Args)]
pub struct FoxgloveArgs {
    /// The run to serve (see `uavsim list`) [default: the only one running].
    sim: Option<String>,
    /// Address and port to serve on. The default serves this machine only; any other
    /// address lets everyone who reaches it watch the run (the protocol has no
    /// authentication).
    #[arg(long, default_value = DEFAULT_LISTEN)]
    listen: String,
    /// Seconds to wait for the simulation to appear (0 to 3600).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    wait: f64,
    /// Messages each client's queue holds before newer ones are dropped for it (1 to
    /// 1000000; a sample of 1000 UAVs is about 1010 messages).
    #[arg(long, default_value_t = 8192)]
    queue: usize,
    /// Clients served at once (1 to 1000); more are refused at their handshake.
    #[arg(long, default_value_t = 16)]
    max_clients: usize,
    /// Serve on this inherited, bound socket instead of --listen (`uavsim run --foxglove`).
    #[arg(long, hide = true)]
    listen_fd: Option<i32>,
}

/// Binds `address` (`--listen`, `--foxglove`): refused with a message that names the flag
/// when it is not an address and port, or cannot be bound.
pub fn bind(flag: &str, address: &str) -> Result<TcpListener, String> {
    let addr: SocketAddr = address.parse().map_err(|_| {
        format!("{flag}: expected ADDRESS:PORT such as {DEFAULT_LISTEN}, found '{address}'")
    })?;
    let listener =
        TcpListener::bind(addr).map_err(|e| format!("{flag}: cannot listen on {addr}: {e}"))?;
    if !addr.ip().is_loopback() {
        log::warn!(
            "{flag}: serving the run on {addr}: anyone who can reach it can watch the run, without a password"
        );
    }
    Ok(listener)
}

/// The listener's address as a client writes it.
pub fn url_of(listener: &TcpListener) -> String {
    listener
        .local_addr()
        .map_or_else(|_| "?".into(), |a| format!("ws://{a}"))
}

/// `uavsim foxglove`.
pub fn serve(args: FoxgloveArgs) -> ExitCode {
    if !(args.wait.is_finite() && (0.0..=MAX_WAIT_S).contains(&args.wait)) {
        return crate::bad_input(&format!(
            "--wait: expected seconds from 0 to {MAX_WAIT_S}, found {}",
            args.wait
        ));
    }
    if !(1..=1_000_000).contains(&args.queue) {
        return crate::bad_input(&format!(
            "--queue: expected messages from 1 to 1000000, found {}",
            args.queue
        ));
    }
    if !(1..=1000).contains(&args.max_clients) {
        return crate::bad_input(&format!(
            "--max-clients: expected clients from 1 to 1000, found {}",
            args.max_clients
        ));
    }
    let listener = match args.listen_fd {
        Some(fd) => inherited(fd),
        None => bind("--listen", &args.listen),
    };
    let listener = match listener {
        Ok(l) => l,
        Err(message) => return crate::bad_input(&message),
    };
    let prefix = protocol::ipc::prefix_from_env();
    let run = match wait_for(&prefix, args.sim.as_deref(), args.wait) {
        Ok(run) => run,
        Err(e) => return crate::fail(&anyhow::Error::new(e)),
    };
    if let Err(e) = protocol::signals::install_termination_handlers() {
        return crate::fail(&anyhow::Error::new(e).context("cannot handle signals"));
    }
    let url = url_of(&listener);
    let opts = foxglove_relay::RelayOptions {
        queue_items: args.queue,
        max_clients: args.max_clients,
        ..foxglove_relay::RelayOptions::new(prefix, run.clone(), listener)
    };
    let relay = match foxglove_relay::Relay::attach(opts) {
        Ok(relay) => relay,
        Err(e) => return crate::fail(&anyhow::Error::new(e)),
    };
    println!("uavsim foxglove: serving run {run} on {url}");
    // The line above is how scripts and tests learn a port chosen by the system (:0).
    let _ = std::io::Write::flush(&mut std::io::stdout());
    match relay.serve() {
        Ok(report) => {
            let t = report.totals;
            eprintln!(
                "uavsim foxglove: run {run}: {:?}; {} clients, {} messages sent, {} dropped, {} batches lost, {} bad records",
                report.end, t.clients, t.sent, t.dropped, report.batches_lost, report.bad_records
            );
            ExitCode::SUCCESS
        }
        Err(e) => crate::fail(&anyhow::Error::new(e)),
    }
}

/// The socket `uavsim run --foxglove` bound and handed down.
fn inherited(fd: i32) -> Result<TcpListener, String> {
    use std::os::fd::FromRawFd as _;
    // SAFETY: fcntl on any number is safe; it fails on one that is not open.
    if fd < 3 || unsafe { libc::fcntl(fd, libc::F_GETFD) } < 0 {
        return Err(format!("--listen-fd: {fd} is not an open socket"));
    }
    // SAFETY: the parent bound this socket and handed it to this process alone.
    let listener = unsafe { TcpListener::from_raw_fd(fd) };
    listener
        .local_addr()
        .map_err(|e| format!("--listen-fd: {fd} is not a listening socket: {e}"))?;
    Ok(listener)
}

/// The run to serve: the one named, or the only one running, waiting up to `wait_s`.
fn wait_for(
    prefix: &str,
    name: Option<&str>,
    wait_s: f64,
) -> Result<String, protocol::ipc::ChooseError> {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs_f64(wait_s);
    loop {
        match protocol::ipc::choose_simulation(prefix, name) {
            Ok(run) => return Ok(run),
            Err(e) if std::time::Instant::now() >= deadline => return Err(e),
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(50)),
        }
    }
}

/// Starts the relay of `uavsim run --foxglove` on `listener`, as a process of its own that
/// waits up to `wait_s` for the run `run` to appear.
pub fn spawn_relay(
    exe: &std::path::Path,
    run: &str,
    listener: TcpListener,
    wait_s: f64,
) -> std::io::Result<()> {
    use std::os::fd::AsRawFd as _;
    use std::os::unix::process::CommandExt as _;
    let fd = listener.as_raw_fd();
    let mut command = std::process::Command::new(exe);
    command.args([
        "foxglove",
        run,
        "--listen-fd",
        &fd.to_string(),
        "--wait",
        &wait_s.min(MAX_WAIT_S).to_string(),
    ]);
    // SAFETY: only fcntl runs between fork and exec, which is async-signal-safe.
    unsafe {
        command.pre_exec(move || {
            // The listener is close-on-exec: the relay keeps it.
            if libc::fcntl(fd, libc::F_SETFD, 0) < 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    command.spawn()?;
    // The relay holds it now.
    drop(listener);
    Ok(())
}
