//! The radio's keys of `[Global]`: whether it runs, its two channels, its frame limits.

use super::context::Ctx;
use super::keys::Keys;
use crate::MissionError;
use crate::values;
use protocol::mission::RadioParams;

/// The radio's parameters, over [`RadioParams::default`].
pub fn radio_params(ctx: &Ctx, global: &Keys) -> Result<RadioParams, MissionError> {
    let defaults = RadioParams::default();
    let probability = |field: &str, default: f64| {
        global.read(field, default, |at, v| {
            ctx.number_where(at, v, "a probability from 0 to 1", |p| {
                (0.0..=1.0).contains(&p)
            })
        })
    };
    // Latencies are rounded to whole ticks by the radio, so 0 still means one tick.
    let latency = |field: &str, default: f64| {
        global.read(field, default, |at, v| {
            ctx.at_least(
                at,
                v,
                0.0,
                "a latency of at least 0 s (rounded to whole ticks, at least one)",
            )
        })
    };
    // A limit of 0 would refuse every frame: the radio off is `radio=false`.
    let limit = |field: &str, default: u32, expected: &str| {
        global.read(field, default, |at, v| {
            values::unsigned(v)
                .and_then(|n| u32::try_from(n).ok())
                .filter(|n| *n >= 1)
                .ok_or_else(|| ctx.invalid(at, expected, v))
        })
    };
    Ok(RadioParams {
        enabled: global.read("radio", defaults.enabled, |at, v| ctx.boolean(at, v))?,
        short_range_m: global.read("shortRange", defaults.short_range_m, |at, v| {
            ctx.positive(at, v, "metres")
        })?,
        short_latency_s: latency("shortLatency", defaults.short_latency_s)?,
        short_loss: probability("shortLoss", defaults.short_loss)?,
        long_latency_s: latency("longLatency", defaults.long_latency_s)?,
        long_loss: probability("longLoss", defaults.long_loss)?,
        max_frame_bytes: limit(
            "maxFrameSize",
            defaults.max_frame_bytes,
            "a whole number of bytes of at least 1",
        )?,
        max_frames_per_tick: limit(
            "maxFramesPerTick",
            defaults.max_frames_per_tick,
            "a whole number of frames of at least 1",
        )?,
    })
}
