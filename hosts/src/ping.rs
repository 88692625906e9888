//! `uavsim-host ping`: Zenoh's own round trip between two processes of this machine, with the
//! link's settings (peers, scouting off, express, blocking): the floor under what a relay adds
//! to a tick. The echo comes either from Zenoh's receiving thread itself or, as the relay and
//! the gateway do it, from another thread the message is handed to; the difference is what
//! one hand-over costs.

use crate::link::{self, End};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use zenoh::Wait as _;

const DOWN: &str = "uavsim/ping/down";
const UP: &str = "uavsim/ping/up";

/// Why a measurement failed.
#[derive(Debug, thiserror::Error)]
pub enum PingError {
    /// The link could not be opened.
    #[error(transparent)]
    Link(#[from] link::LinkError),
    /// The echoing process could not be started, or did not echo.
    #[error("the echo: {0}")]
    Echo(String),
    /// A Zenoh port could not be declared or a message sent.
    #[error("Zenoh: {0}")]
    Zenoh(String),
}

fn zenoh_error(e: impl core::fmt::Display) -> PingError {
    PingError::Zenoh(e.to_string())
}

/// How the echo answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Echo {
    /// From Zenoh's receiving thread, in the callback.
    Callback,
    /// From the main thread, to which the callback hands the message (as the relay does).
    Thread,
}

/// `rounds` round trips of `bytes` each through an echo of kind `echo`, a tenth more first
/// to warm up: the round trips, µs, sorted.
pub fn measure(rounds: usize, bytes: usize, echo: Echo) -> Result<Vec<f64>, PingError> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_err(|e| PingError::Echo(e.to_string()))?
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let session = link::open(End::Listen(&endpoint), None)?;
    let exe = std::env::current_exe().map_err(|e| PingError::Echo(e.to_string()))?;
    let kind = match echo {
        Echo::Callback => "callback",
        Echo::Thread => "thread",
    };
    let mut child = Command::new(exe)
        .args(["echo", "--connect", &endpoint, "--echo", kind])
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| PingError::Echo(e.to_string()))?;
    let (tx, rx) = mpsc::channel();
    let _up = session
        .declare_subscriber(UP)
        .callback(move |_| {
            let _ = tx.send(Instant::now());
        })
        .wait()
        .map_err(zenoh_error)?;
    let down = session
        .declare_publisher(DOWN)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .express(true)
        .wait()
        .map_err(zenoh_error)?;
    let payload = vec![7u8; bytes];
    // Until the echo has connected and answers.
    let deadline = Instant::now() + Duration::from_secs(15);
    loop {
        down.put(payload.clone()).wait().map_err(zenoh_error)?;
        if rx.recv_timeout(Duration::from_millis(100)).is_ok() {
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            return Err(PingError::Echo("no echo within 15 s".into()));
        }
    }
    while rx.try_recv().is_ok() {}
    let mut rtts = Vec::with_capacity(rounds);
    for _ in 0..rounds + rounds / 10 {
        let sent = Instant::now();
        down.put(payload.clone()).wait().map_err(zenoh_error)?;
        let back = rx
            .recv_timeout(Duration::from_secs(2))
            .map_err(|_| PingError::Echo("an echo did not come within 2 s".into()))?;
        rtts.push((back - sent).as_secs_f64() * 1e6);
    }
    let _ = child.kill();
    let _ = child.wait();
    // The first tenth warms up.
    let mut rtts = rtts.split_off(rounds / 10);
    rtts.sort_by(f64::total_cmp);
    Ok(rtts)
}

/// The echoing process: sends back on `UP` whatever comes on `DOWN`, until killed.
pub fn echo(connect: &str, echo: Echo) -> Result<(), PingError> {
    let session = link::open(End::Connect(connect), None)?;
    let up = session
        .declare_publisher(UP)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .express(true)
        .wait()
        .map_err(zenoh_error)?;
    match echo {
        Echo::Callback => {
            let _down = session
                .declare_subscriber(DOWN)
                .callback(move |sample| {
                    let _ = up.put(sample.payload().to_bytes().into_owned()).wait();
                })
                .wait()
                .map_err(zenoh_error)?;
            loop {
                std::thread::sleep(Duration::from_secs(3600));
            }
        }
        Echo::Thread => {
            let (tx, rx) = mpsc::channel();
            let _down = session
                .declare_subscriber(DOWN)
                .callback(move |sample| {
                    let _ = tx.send(sample.payload().to_bytes().into_owned());
                })
                .wait()
                .map_err(zenoh_error)?;
            while let Ok(bytes) = rx.recv() {
                up.put(bytes).wait().map_err(zenoh_error)?;
            }
            Ok(())
        }
    }
}
