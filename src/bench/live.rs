//! The live table of `uavsim bench` (`--foxglove-agents`): a hover of N UAVs with the radio
//! on and rows at 10 Hz, without and with a Foxglove server (`--foxglove`) and one client
//! that subscribes to every channel and reads all it is sent, in turns: what a live client
//! adds to a tick. Beside it, the world's own work for the feed, timed in this process.

use super::{Cost, medians, mission, read_cost};
use anyhow::{Context as _, bail};
use std::io::{BufRead as _, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

/// What the bench's client received.
#[derive(Debug, Default, Clone, Copy)]
struct Received {
    /// Message frames.
    messages: u64,
    /// Their bytes.
    bytes: u64,
    /// `/tf` messages: one a sample.
    transforms: u64,
}

/// A Foxglove client on `url` that subscribes to every advertised channel and reads until
/// the server closes the connection.
fn read_everything(url: &str) -> anyhow::Result<Received> {
    use tungstenite::client::IntoClientRequest as _;
    let mut request = url.into_client_request()?;
    request.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        tungstenite::http::HeaderValue::from_static(foxglove_relay::wire::SUBPROTOCOL),
    );
    let (mut ws, _) = tungstenite::connect(request).context("the bench's Foxglove client")?;
    let mut got = Received::default();
    let mut tf_subscription = None;
    loop {
        match ws.read() {
            Ok(tungstenite::Message::Text(text)) => {
                let json: serde_json::Value = serde_json::from_str(text.as_str())?;
                if json["op"] == "advertise" {
                    let channels = json["channels"].as_array().cloned().unwrap_or_default();
                    let subscriptions: Vec<serde_json::Value> = channels
                        .iter()
                        .enumerate()
                        .map(|(i, c)| {
                            if c["topic"] == "/tf" {
                                tf_subscription = Some(i as u32);
                            }
                            serde_json::json!({ "id": i, "channelId": c["id"] })
                        })
                        .collect();
                    let subscribe =
                        serde_json::json!({ "op": "subscribe", "subscriptions": subscriptions });
                    ws.send(tungstenite::Message::text(subscribe.to_string()))?;
                }
            }
            Ok(tungstenite::Message::Binary(frame)) if frame.first() == Some(&1) => {
                got.messages += 1;
                got.bytes += frame.len() as u64;
                let sub = frame
                    .get(1..5)
                    .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
                if sub.is_some() && sub == tf_subscription {
                    got.transforms += 1;
                }
            }
            Ok(tungstenite::Message::Close(_)) => return Ok(got),
            Ok(_) => {}
            Err(tungstenite::Error::ConnectionClosed | tungstenite::Error::AlreadyClosed) => {
                return Ok(got);
            }
            Err(e) => return Err(e.into()),
        }
    }
}

/// One run of `text` with a Foxglove server and the bench's client reading from it.
fn measure_live(exe: &Path, dir: &Path, text: &str, n: usize) -> anyhow::Result<(Cost, Received)> {
    let label = "live";
    let mission = dir.join(format!("{label}-{n}.ini"));
    std::fs::write(&mission, text)
        .with_context(|| format!("cannot write {}", mission.display()))?;
    let out = dir.join(format!("{label}-{n}"));
    let name = format!("bench-{}-{label}-{n}", std::process::id());
    let mut child = Command::new(exe)
        .arg("run")
        .arg(&mission)
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--name", &name, "--foxglove", "127.0.0.1:0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot start {}", exe.display()))?;
    let stderr = child.stderr.take().context("the run's standard error")?;
    let mut lines = BufReader::new(stderr).lines();
    let url = loop {
        let Some(line) = lines.next().transpose()? else {
            bail!("the live run with {n} UAVs printed no Foxglove address");
        };
        if let Some(rest) = line.strip_prefix("uavsim: Foxglove: ") {
            break rest.split(' ').next().unwrap_or_default().to_string();
        }
    };
    let client = std::thread::spawn(move || read_everything(&url));
    // The rest of its standard error, for a failure.
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    let status = child.wait()?;
    if !status.success() {
        bail!(
            "the live run with {n} UAVs failed ({status}):\n{}",
            rest.join("\n")
        );
    }
    let received = client
        .join()
        .map_err(|_| anyhow::anyhow!("the bench's client panicked"))??;
    Ok((read_cost(&out)?, received))
}

/// What one sample of `n` UAVs costs the world while a relay listens, µs: the messages
/// built as for run.mcap, batched and published on the feed, taken by a subscriber here.
fn feed_us_per_sample(dir: &Path, n: usize) -> anyhow::Result<f64> {
    use protocol::live_feed::{LiveFeedPublisher, LiveFeedSubscriber};
    let prefix = format!("bench{}live_", std::process::id());
    let config = protocol::ipc::config(&prefix)?;
    let node = protocol::ipc::create_node(&config, "uavsim-bench-live")?;
    let ns = protocol::services::RunNamespace::new("bench-live")?;
    let publisher = LiveFeedPublisher::create(&node, &ns, 8)?;
    let subscriber = LiveFeedSubscriber::open(&node, &ns)?;
    let drain = || {
        let mut bytes = 0;
        while subscriber.receive(|b| bytes += b.len()).unwrap_or(false) {}
        bytes
    };
    let per_sample = super::mcap::time_samples(dir, n, None, Some(publisher), || {
        drain();
    })?;
    Ok(per_sample)
}

/// Prints the table for `sizes`.
pub fn table(
    exe: &Path,
    dir: &Path,
    sizes: &[usize],
    seconds: f64,
    repeat: usize,
    control_rate: u32,
) -> anyhow::Result<()> {
    println!(
        "\nlive: a hover with the radio on and rows at 10 Hz, without and with a Foxglove server and a client reading every channel, in turns\n"
    );
    println!(
        "{:>5} {:>12} {:>12} {:>9} {:>10} {:>13} {:>14} {:>12} {:>11}",
        "N",
        "off µs/t",
        "live µs/t",
        "+live",
        "samples",
        "MB/sim min",
        "feed µs/sample",
        "feed µs/t",
        "feed share"
    );
    for &n in sizes {
        let text = mission(n, seconds, "hover", true, control_rate);
        let mut off = Vec::with_capacity(repeat);
        let mut live = Vec::with_capacity(repeat);
        let mut received = Received::default();
        for _ in 0..repeat {
            off.push(super::measure(exe, dir, "off", &text, n, false)?);
            let (cost, got) = measure_live(exe, dir, &text, n)?;
            live.push(cost);
            received = got;
        }
        let (without, with) = medians((off, live));
        let per_sample_us = feed_us_per_sample(dir, n)?;
        // Rows at 10 Hz: a sample every 40 ticks.
        let per_tick_us = per_sample_us / 40.0;
        let samples = (seconds * 10.0).round() as u64 + 1;
        println!(
            "{n:>5} {:>12.1} {:>12.1} {:>8.1}% {:>10} {:>13.1} {:>14.0} {:>12.1} {:>10.1}%",
            without.per_tick_us,
            with.per_tick_us,
            100.0 * (with.per_tick_us - without.per_tick_us) / without.per_tick_us,
            format!("{}/{samples}", received.transforms),
            received.bytes as f64 / 1e6 * 60.0 / seconds,
            per_sample_us,
            per_tick_us,
            100.0 * per_tick_us / without.per_tick_us,
        );
    }
    Ok(())
}
