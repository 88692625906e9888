//! `uavsim bench --hosts N`: what a second host costs a tick. N UAVs hover here, against
//! the same mission with N/2 of them on a relay (`uavsim host`) under an iceoryx2 prefix of
//! its own, linked to the world only by Zenoh on 127.0.0.1. Beside the cost of a tick, the
//! CPU time of the relay and of the world's gateway, sampled from /proc while they run.

use super::{Cost, measure, median_of, mission, read_cost};
use anyhow::{Context as _, bail};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// How often the CPU times of relay and gateway are sampled.
const SAMPLE_EVERY: Duration = Duration::from_millis(20);

/// CPU time (user + system) of `pid` so far, s; `None` once it is gone.
fn cpu_s(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The fields after the command name, which may hold spaces, start after its ')'.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    // SAFETY: sysconf has no memory effects.
    let per_s = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as f64;
    Some(ticks / per_s)
}

/// The pid of the gateway of run `run`, once it runs.
fn gateway_pid(run: &str) -> Option<u32> {
    let needle = format!("gateway --run {run}");
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid = e.file_name().to_string_lossy().parse::<u32>().ok()?;
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
        String::from_utf8_lossy(&cmdline)
            .replace('\0', " ")
            .contains(&needle)
            .then_some(pid)
    })
}

/// One run with half the UAVs on a relay: its cost, and the CPU seconds of relay and
/// gateway.
fn measure_remote(
    exe: &Path,
    dir: &Path,
    text: &str,
    n: usize,
) -> anyhow::Result<(Cost, f64, f64)> {
    let mission = dir.join(format!("hosts-{n}.ini"));
    std::fs::write(
        &mission,
        text.replacen("[Global]\n", "[Global]\nhosts=world,b\n", 1),
    )
    .with_context(|| format!("cannot write {}", mission.display()))?;
    let out = dir.join(format!("hosts-{n}"));
    let name = format!("bench-{}-hosts-{n}", std::process::id());
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let relay_prefix = format!("{}b_", protocol::ipc::prefix_from_env());
    let mut world = Command::new(exe)
        .arg("run")
        .arg(&mission)
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--name", &name, "--listen", &endpoint])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot start {}", exe.display()))?;
    let relay = Command::new(exe)
        .env(protocol::ipc::PREFIX_ENV, &relay_prefix)
        .args(["host", "--connect", &endpoint, "--name", "b"])
        .stderr(Stdio::piped())
        .spawn()
        .context("cannot start the relay")?;
    let (mut relay_cpu, mut gateway_cpu, mut gateway) = (0.0f64, 0.0f64, None);
    while world.try_wait()?.is_none() {
        gateway = gateway.or_else(|| gateway_pid(&name));
        if let Some(s) = gateway.and_then(cpu_s) {
            gateway_cpu = s;
        }
        if let Some(s) = cpu_s(relay.id()) {
            relay_cpu = relay_cpu.max(s);
        }
        std::thread::sleep(SAMPLE_EVERY);
    }
    let world = world.wait_with_output()?;
    let relay_out = relay.wait_with_output()?;
    if !world.status.success() || !relay_out.status.success() {
        bail!(
            "the run with {} of {n} UAVs on a relay failed ({}):\n{}\nrelay:\n{}",
            n / 2,
            world.status,
            String::from_utf8_lossy(&world.stderr),
            String::from_utf8_lossy(&relay_out.stderr)
        );
    }
    Ok((read_cost(&out)?, relay_cpu, gateway_cpu))
}

/// Prints the table of `n` UAVs here against `n / 2` here and `n / 2` on a relay.
pub fn run(
    exe: &Path,
    dir: &Path,
    n: usize,
    seconds: f64,
    repeat: usize,
    control: u32,
) -> anyhow::Result<()> {
    if n < 2 {
        bail!("--hosts: expected at least 2 UAVs (half of them fly on the relay)");
    }
    let text = mission(n, seconds, "hover", true, control);
    let ticks = model::ticks_in(seconds).max(1) as f64;
    println!(
        "hosts: {n} UAVs here, against {} here and {} on a relay under another iceoryx2 prefix,\n\
         linked over Zenoh on 127.0.0.1 (TCP); relay and gateway: their own CPU time\n",
        n - n / 2,
        n / 2
    );
    println!(
        "{:>5} {:>12} {:>13} {:>11} {:>9} {:>14} {:>16}",
        "N",
        "local µs/t",
        "2 hosts µs/t",
        "added µs/t",
        "RTF",
        "relay CPU µs/t",
        "gateway CPU µs/t"
    );
    let mut local = Vec::with_capacity(repeat);
    let mut remote = Vec::with_capacity(repeat);
    let mut relay = Vec::with_capacity(repeat);
    let mut gateway = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        local.push(measure(exe, dir, "local", &text, n, false)?.per_tick_us);
        let (cost, relay_s, gateway_s) = measure_remote(exe, dir, &text, n)?;
        remote.push(cost.per_tick_us);
        relay.push(relay_s * 1e6 / ticks);
        gateway.push(gateway_s * 1e6 / ticks);
    }
    let (local, remote) = (median_of(local), median_of(remote));
    println!(
        "{n:>5} {local:>12.1} {remote:>13.1} {:>11.1} {:>9.2} {:>14.1} {:>16.1}",
        remote - local,
        seconds * 1e6 / (remote * ticks),
        median_of(relay),
        median_of(gateway),
    );
    // The floor under the added cost: Zenoh's own round trip between two processes here.
    let host_exe = exe.with_file_name("uavsim-host");
    let ping = Command::new(&host_exe)
        .args(["ping", "--rounds", "1000", "--bytes"])
        .arg((n * 152 + 64).to_string())
        .output()
        .with_context(|| format!("cannot start {}", host_exe.display()))?;
    if !ping.status.success() {
        bail!(
            "{} ping failed: {}",
            host_exe.display(),
            String::from_utf8_lossy(&ping.stderr)
        );
    }
    println!();
    print!("{}", String::from_utf8_lossy(&ping.stdout));
    Ok(())
}
