//! The radio's keys of `[Global]`: whether it runs, its two channels, its frame limits.

use super::bounds;
use super::context::Ctx;
use super::keys::Keys;
use crate::MissionError;
use model::mission::RadioParams;
use std::ops::RangeInclusive;

/// The radio's parameters, over [`RadioParams::default`].
pub fn radio_params(ctx: &Ctx, global: &Keys) -> Result<RadioParams, MissionError> {
    let defaults = RadioParams::default();
    let probability = |field: &str, default: f64| {
        global.read(field, default, |at, v| {
            ctx.in_range(at, v, bounds::PROBABILITY, "a probability")
        })
    };
    // Latencies are rounded to whole ticks by the radio, so 0 still means one tick.
    let latency = |field: &str, default: f64| {
        global.read(field, default, |at, v| {
            ctx.in_range(at, v, bounds::LATENCY_S, "a latency in seconds")
        })
    };
    let (max_frame_bytes, max_frames_per_tick) = frame_limits(ctx, global, &defaults)?;
    Ok(RadioParams {
        enabled: global.read("radio", defaults.enabled, |at, v| ctx.boolean(at, v))?,
        short_range_m: global.read("shortRange", defaults.short_range_m, |at, v| {
            ctx.in_range(at, v, bounds::LENGTH_M, "a positive number of metres")
        })?,
        short_latency_s: latency("shortLatency", defaults.short_latency_s)?,
        short_loss: probability("shortLoss", defaults.short_loss)?,
        long_latency_s: latency("longLatency", defaults.long_latency_s)?,
        long_loss: probability("longLoss", defaults.long_loss)?,
        max_frame_bytes,
        max_frames_per_tick,
        propagation: defaults.propagation,
    })
}

/// What one frame limit is, for the refusals.
const FRAME_BYTES: &str = "a whole number of bytes";
/// What the other is.
const FRAMES: &str = "a whole number of frames";

/// `maxFrameSize` and `maxFramesPerTick`, each in its range, and their product (an agent's
/// uplink buffer per tick) at most [`bounds::MAX_TICK_PAYLOAD_BYTES`]. A limit of 0 would
/// refuse every frame: the radio off is `radio=false`.
fn frame_limits(
    ctx: &Ctx,
    global: &Keys,
    defaults: &RadioParams,
) -> Result<(u32, u32), MissionError> {
    let limit = |field: &str, default: u32, range: RangeInclusive<u64>, what: &str| {
        global.read(field, default, |at, v| ctx.whole_in(at, v, range, what))
    };
    let bytes = limit(
        "maxFrameSize",
        defaults.max_frame_bytes,
        bounds::FRAME_BYTES,
        FRAME_BYTES,
    )?;
    let frames = limit(
        "maxFramesPerTick",
        defaults.max_frames_per_tick,
        bounds::FRAMES_PER_TICK,
        FRAMES,
    )?;
    if u64::from(bytes) * u64::from(frames) > bounds::MAX_TICK_PAYLOAD_BYTES {
        // The key written last is refused (the defaults fit together), with the range the
        // other one leaves it.
        let size = global.get("maxFrameSize");
        let count = global.get("maxFramesPerTick");
        let on_count = match (size, count) {
            (Some(s), Some(c)) => c.line > s.line,
            (s, _) => s.is_none(),
        };
        let (entry, what, own, other_key, other) = if on_count {
            (
                count,
                FRAMES,
                bounds::FRAMES_PER_TICK,
                "maxFrameSize",
                u64::from(bytes),
            )
        } else {
            (
                size,
                FRAME_BYTES,
                bounds::FRAME_BYTES,
                "maxFramesPerTick",
                u64::from(frames),
            )
        };
        if let Some(entry) = entry {
            let most = (bounds::MAX_TICK_PAYLOAD_BYTES / other).min(*own.end());
            let range = format!(
                "{} as {other_key}={other} and maxFrameSize × maxFramesPerTick is at most {}",
                bounds::whole(&(*own.start()..=most)),
                bounds::MAX_TICK_PAYLOAD_BYTES
            );
            return Err(ctx.out_of_range(global.at(entry), what, &entry.value, &range));
        }
    }
    Ok((bytes, frames))
}
