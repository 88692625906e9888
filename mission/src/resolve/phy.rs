//! `[Radio]`: the propagation model and, under `logDistance`, each channel's physical layer
//! (`short…` and `long…` keys) and whether the line of sight counts.

use super::bounds;
use super::context::Ctx;
use super::keys::Keys;
use crate::MissionError;
use crate::document::Section;
use model::mission::PropagationModel;
use model::phy::{ChannelPhy, LogDistanceParams, Modulation};

/// A channel's keys, without their `short`/`long` prefix.
const CHANNEL_KEYS: [&str; 23] = [
    "TxPower",
    "ReferenceDistance",
    "ReferenceLoss",
    "PathLossExponent",
    "Shadowing",
    "ShadowingTime",
    "Sensitivity",
    "NoiseFloor",
    "Bandwidth",
    "Modulation",
    "BitRate",
    "Overhead",
    "Queue",
    "BackoffSlot",
    "BackoffExponent",
    "MaxBackoffExponent",
    "MaxBackoffs",
    "CarrierSense",
    "CcaThreshold",
    "Turnaround",
    "ReadyJitter",
    "CaptureThreshold",
    "BlockedLoss",
];

/// The keys of `[Radio]` beyond the channels'.
const OWN_KEYS: [&str; 2] = ["propagation", "lineOfSight"];

/// Every key `[Radio]` takes, in the order a refusal lists them.
fn all_keys() -> Vec<String> {
    let mut all: Vec<String> = OWN_KEYS.iter().map(|k| k.to_string()).collect();
    for prefix in ["short", "long"] {
        all.extend(CHANNEL_KEYS.iter().map(|k| format!("{prefix}{k}")));
    }
    all
}

/// The propagation model; [`PropagationModel::Disk`] without the section. Under `disk` every
/// other key of the section is refused: it would change nothing.
pub fn propagation(ctx: &Ctx, section: Option<&Section>) -> Result<PropagationModel, MissionError> {
    let Some(section) = section else {
        return Ok(PropagationModel::Disk);
    };
    let keys = Keys::whole(section);
    keys.refuse_unknown(ctx, &all_keys())?;
    let log_distance = keys.read("propagation", false, |at, v| match v.trim() {
        "disk" => Ok(false),
        "logDistance" => Ok(true),
        _ => Err(ctx.invalid(at, "disk or logDistance", v)),
    })?;
    if !log_distance {
        if let Some(e) = section.entries.iter().find(|e| e.key != "propagation") {
            let expected = format!("no {} unless propagation=logDistance", e.key);
            return Err(ctx.invalid(keys.at(e), &expected, &e.value));
        }
        return Ok(PropagationModel::Disk);
    }
    let defaults = LogDistanceParams::default();
    Ok(PropagationModel::LogDistance(LogDistanceParams {
        short: channel(ctx, &keys, "short", defaults.short)?,
        long: channel(ctx, &keys, "long", defaults.long)?,
        line_of_sight: keys.read("lineOfSight", defaults.line_of_sight, |at, v| {
            ctx.boolean(at, v)
        })?,
    }))
}

/// One channel's keys over `defaults`.
fn channel(
    ctx: &Ctx,
    keys: &Keys,
    prefix: &str,
    defaults: ChannelPhy,
) -> Result<ChannelPhy, MissionError> {
    let number = |key: &str, default: f64, range: bounds::Range, what: &str| {
        keys.read(&format!("{prefix}{key}"), default, |at, v| {
            ctx.in_range(at, v, range, what)
        })
    };
    let whole = |key: &str, default: u32, range: std::ops::RangeInclusive<u64>, what: &str| {
        keys.read(&format!("{prefix}{key}"), default, |at, v| {
            ctx.whole_in(at, v, range, what)
        })
    };
    let phy = ChannelPhy {
        tx_power_dbm: number("TxPower", defaults.tx_power_dbm, bounds::POWER_DBM, DBM)?,
        reference_distance_m: number(
            "ReferenceDistance",
            defaults.reference_distance_m,
            bounds::REFERENCE_DISTANCE_M,
            "a distance in metres",
        )?,
        reference_loss_db: number(
            "ReferenceLoss",
            defaults.reference_loss_db,
            bounds::LOSS_DB,
            DB,
        )?,
        path_loss_exponent: number(
            "PathLossExponent",
            defaults.path_loss_exponent,
            bounds::PATH_LOSS_EXPONENT,
            "a path-loss exponent",
        )?,
        shadowing_sigma_db: number(
            "Shadowing",
            defaults.shadowing_sigma_db,
            bounds::SHADOWING_DB,
            "a standard deviation in dB",
        )?,
        shadowing_coherence_s: number(
            "ShadowingTime",
            defaults.shadowing_coherence_s,
            bounds::SHADOWING_TIME_S,
            "a time in seconds",
        )?,
        sensitivity_dbm: number(
            "Sensitivity",
            defaults.sensitivity_dbm,
            bounds::POWER_DBM,
            DBM,
        )?,
        noise_floor_dbm: number(
            "NoiseFloor",
            defaults.noise_floor_dbm,
            bounds::POWER_DBM,
            DBM,
        )?,
        bandwidth_hz: number(
            "Bandwidth",
            defaults.bandwidth_hz,
            bounds::BANDWIDTH_HZ,
            "a bandwidth in Hz",
        )?,
        modulation: keys.read(
            &format!("{prefix}Modulation"),
            defaults.modulation,
            |at, v| match v.trim() {
                "oqpsk" => Ok(Modulation::Oqpsk),
                "bpsk" => Ok(Modulation::Bpsk),
                "fsk" => Ok(Modulation::Fsk),
                _ => Err(ctx.invalid(at, "oqpsk, bpsk or fsk", v)),
            },
        )?,
        bit_rate_bps: keys.read(
            &format!("{prefix}BitRate"),
            defaults.bit_rate_bps,
            |at, v| {
                if v.trim() == "unlimited" {
                    return Ok(None);
                }
                let what = "a bit rate in bit/s, or unlimited";
                ctx.in_range(at, v, bounds::BIT_RATE_BPS, what).map(Some)
            },
        )?,
        overhead_bytes: whole(
            "Overhead",
            defaults.overhead_bytes,
            bounds::OVERHEAD_BYTES,
            "a whole number of bytes",
        )?,
        queue_frames: whole(
            "Queue",
            defaults.queue_frames,
            bounds::QUEUE_FRAMES,
            "a whole number of frames",
        )?,
        backoff_slot_s: number(
            "BackoffSlot",
            defaults.backoff_slot_s,
            bounds::BACKOFF_SLOT_S,
            "a time in seconds",
        )?,
        backoff_exponent: whole(
            "BackoffExponent",
            defaults.backoff_exponent,
            bounds::BACKOFF_EXPONENT,
            "a whole exponent",
        )?,
        max_backoff_exponent: whole(
            "MaxBackoffExponent",
            defaults.max_backoff_exponent,
            bounds::BACKOFF_EXPONENT,
            "a whole exponent",
        )?,
        max_backoffs: whole(
            "MaxBackoffs",
            defaults.max_backoffs,
            bounds::BACKOFFS,
            "a whole number of tries",
        )?,
        carrier_sense: keys.read(
            &format!("{prefix}CarrierSense"),
            defaults.carrier_sense,
            |at, v| ctx.boolean(at, v),
        )?,
        cca_threshold_dbm: number(
            "CcaThreshold",
            defaults.cca_threshold_dbm,
            bounds::POWER_DBM,
            DBM,
        )?,
        turnaround_s: number(
            "Turnaround",
            defaults.turnaround_s,
            bounds::BACKOFF_SLOT_S,
            "a time in seconds",
        )?,
        ready_jitter_s: number(
            "ReadyJitter",
            defaults.ready_jitter_s,
            bounds::READY_JITTER_S,
            "a time in seconds",
        )?,
        capture_threshold_db: number(
            "CaptureThreshold",
            defaults.capture_threshold_db,
            bounds::CAPTURE_DB,
            DB,
        )?,
        blocked_loss_db: number("BlockedLoss", defaults.blocked_loss_db, bounds::LOSS_DB, DB)?,
    };
    // The exponent grows from the first to the largest: a largest below the first is a
    // mistake in one of them (the one written).
    if phy.max_backoff_exponent < phy.backoff_exponent {
        let max_key = format!("{prefix}MaxBackoffExponent");
        let min_key = format!("{prefix}BackoffExponent");
        let e = keys.get(&max_key).or_else(|| keys.get(&min_key));
        if let Some(e) = e {
            let expected = format!(
                "{max_key} at least {min_key} ({} and {} here)",
                phy.max_backoff_exponent, phy.backoff_exponent
            );
            return Err(ctx.invalid(keys.at(e), &expected, &e.value));
        }
    }
    Ok(phy)
}

/// What a power is, for the refusals.
const DBM: &str = "a power in dBm";
/// What a loss or a ratio is.
const DB: &str = "a ratio in dB";
