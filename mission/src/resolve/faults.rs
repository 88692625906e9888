//! Fault keys: random rates (`faultPropeller`, ... in `[Global]` and per UAV) and a UAV's
//! faults at fixed times (`i\faults`).

use super::bounds;
use super::context::{At, Ctx};
use super::keys::Keys;
use crate::MissionError;
use crate::values;
use model::mission::{FaultKind, FaultRates, ScheduledFault};

/// How a schedule must be written; every malformed item is refused with the whole value.
const SCHEDULE: &str = "faults as 'kind@seconds, ...' with kind propeller, propeller:0 to propeller:3, battery or software";

/// Fault rates, per hour of flight, from `keys` over `defaults` (a UAV's over `[Global]`'s,
/// `[Global]`'s over none).
pub fn rates(ctx: &Ctx, keys: &Keys, defaults: FaultRates) -> Result<FaultRates, MissionError> {
    let rate = |field: &str, default: f64| {
        keys.read(field, default, |at, v| {
            ctx.in_range(at, v, bounds::FAULT_RATE_PER_H, "a rate per hour of flight")
        })
    };
    Ok(FaultRates {
        propeller_per_h: rate("faultPropeller", defaults.propeller_per_h)?,
        battery_per_h: rate("faultBattery", defaults.battery_per_h)?,
        software_per_h: rate("faultSoftware", defaults.software_per_h)?,
    })
}

/// `kind[:motor]@seconds, ...`, for instance `propeller:2@12.5, battery@30`.
pub fn schedule(ctx: &Ctx, at: At, value: &str) -> Result<Vec<ScheduledFault>, MissionError> {
    value
        .split(',')
        .map(|item| {
            scheduled_fault(item).ok_or_else(|| {
                let range = format!("seconds {}", bounds::FAULT_AT_S);
                ctx.out_of_range(at, SCHEDULE, value, &range)
            })
        })
        .collect()
}

/// One item of a schedule; `None` when it is not one.
fn scheduled_fault(item: &str) -> Option<ScheduledFault> {
    let (what, when) = item.trim().split_once('@')?;
    let at_s = values::number(when).filter(|t| bounds::FAULT_AT_S.contains(*t))?;
    let (kind, motor) = match what.trim().split_once(':') {
        // Motors are numbered 0 to 3 (docs/mission-files.md gives their places).
        Some(("propeller", m)) => (
            FaultKind::Propeller,
            Some(m.trim().parse::<u8>().ok().filter(|m| *m < 4)?),
        ),
        Some(_) => return None,
        None => match what.trim() {
            "propeller" => (FaultKind::Propeller, None),
            "battery" => (FaultKind::Battery, None),
            "software" => (FaultKind::Software, None),
            _ => return None,
        },
    };
    Some(ScheduledFault { kind, at_s, motor })
}
