//! `[Wind]`: the mean wind, its change with height, Dryden turbulence and discrete gusts.

use super::bounds;
use super::context::{At, Ctx};
use super::keys::Keys;
use crate::MissionError;
use crate::document::Section;
use crate::values;
use model::wind::{Gust, Shear, Turbulence, WindSpec};

/// Every key `[Wind]` takes.
const KEYS: [&str; 8] = [
    "speed",
    "direction",
    "referenceHeight",
    "shear",
    "shearExponent",
    "shearGradient",
    "turbulence",
    "gusts",
];

/// The power law's exponent over open, level ground.
pub const DEFAULT_SHEAR_EXPONENT: f64 = 1.0 / 7.0;

/// The wind, over [`WindSpec::default`] (calm air); `None` without the section. Gusts must
/// end within the run of `duration_s`.
pub fn wind(
    ctx: &Ctx,
    section: Option<&Section>,
    duration_s: f64,
) -> Result<Option<WindSpec>, MissionError> {
    let Some(section) = section else {
        return Ok(None);
    };
    let keys = Keys::whole(section);
    keys.refuse_unknown(ctx, &KEYS)?;
    let mut wind = WindSpec::default();
    wind.speed_m_s = keys.read("speed", wind.speed_m_s, |at, v| {
        ctx.in_range(at, v, bounds::WIND_SPEED_M_S, "a wind speed in m/s")
    })?;
    wind.from_deg = keys.read("direction", wind.from_deg, |at, v| {
        ctx.in_range(
            at,
            v,
            bounds::HEADING_DEG,
            "the direction the wind blows from, in degrees clockwise from north",
        )
    })?;
    wind.reference_height_m = keys.read("referenceHeight", wind.reference_height_m, |at, v| {
        ctx.in_range(at, v, bounds::LENGTH_M, "a height in metres")
    })?;
    wind.shear = shear(ctx, &keys)?;
    wind.turbulence = keys.read("turbulence", wind.turbulence, |at, v| {
        turbulence(ctx, at, v)
    })?;
    let from_deg = wind.from_deg;
    wind.gusts = keys.read("gusts", Vec::new(), |at, v| {
        gusts(ctx, at, v, duration_s, from_deg)
    })?;
    Ok(Some(wind))
}

/// `shear` with the key of its law: `shearExponent` for `power`, `shearGradient` for
/// `linear`; the other law's key is refused (it would do nothing).
fn shear(ctx: &Ctx, keys: &Keys) -> Result<Shear, MissionError> {
    let law = keys.read("shear", "none", |at, v| match v.trim() {
        "none" => Ok("none"),
        "power" => Ok("power"),
        "linear" => Ok("linear"),
        _ => Err(ctx.invalid(at, "none, power or linear", v)),
    })?;
    for (key, needs) in [("shearExponent", "power"), ("shearGradient", "linear")] {
        if law != needs
            && let Some(e) = keys.get(key)
        {
            let expected = format!("no {key} unless shear={needs}");
            return Err(ctx.invalid(keys.at(e), &expected, &e.value));
        }
    }
    Ok(match law {
        "power" => Shear::PowerLaw {
            exponent: keys.read("shearExponent", DEFAULT_SHEAR_EXPONENT, |at, v| {
                ctx.in_range(at, v, bounds::SHEAR_EXPONENT, "an exponent")
            })?,
        },
        "linear" => Shear::Linear {
            gradient_per_s: keys.read("shearGradient", 0.0, |at, v| {
                ctx.in_range(at, v, bounds::SHEAR_GRADIENT_PER_S, "a gradient in (m/s)/m")
            })?,
        },
        _ => Shear::None,
    })
}

/// `none`, `light`, `moderate`, `severe`, or σ in m/s.
fn turbulence(ctx: &Ctx, at: At, value: &str) -> Result<Turbulence, MissionError> {
    match value.trim().to_ascii_lowercase().as_str() {
        "none" => return Ok(Turbulence::None),
        "light" => return Ok(Turbulence::Light),
        "moderate" => return Ok(Turbulence::Moderate),
        "severe" => return Ok(Turbulence::Severe),
        _ => {}
    }
    let range = bounds::TURBULENCE_SIGMA_M_S;
    values::number(value)
        .filter(|s| range.contains(*s))
        .map(|sigma_m_s| Turbulence::Sigma { sigma_m_s })
        .ok_or_else(|| {
            ctx.out_of_range(
                at,
                "none, light, moderate, severe or a standard deviation in m/s",
                value,
                &range.to_string(),
            )
        })
}

/// `start duration amplitude [direction], ...`: each gust within the run of `run_s`, from
/// the mean wind's direction unless it names its own.
fn gusts(
    ctx: &Ctx,
    at: At,
    value: &str,
    run_s: f64,
    from_deg: f64,
) -> Result<Vec<Gust>, MissionError> {
    let refuse = || {
        ctx.out_of_range(
            at,
            "gusts as 'start duration amplitude [direction], ...' in s, s, m/s and degrees",
            value,
            &format!(
                "each within the run, from 0 to {run_s} s, lasting above 0 s; amplitude {}; direction {}",
                bounds::WIND_SPEED_M_S,
                bounds::HEADING_DEG
            ),
        )
    };
    value
        .split(',')
        .map(|item| {
            let xs: Vec<f64> = item
                .split_whitespace()
                .map(values::number)
                .collect::<Option<Vec<f64>>>()
                .ok_or_else(refuse)?;
            let (start_s, duration_s, amplitude_m_s, dir) = match xs.as_slice() {
                [s, d, a] => (*s, *d, *a, from_deg),
                [s, d, a, f] => (*s, *d, *a, *f),
                _ => return Err(refuse()),
            };
            let fits = start_s >= 0.0
                && duration_s > 0.0
                && start_s + duration_s <= run_s
                && bounds::WIND_SPEED_M_S.contains(amplitude_m_s)
                && bounds::HEADING_DEG.contains(dir);
            if !fits {
                return Err(refuse());
            }
            Ok(Gust {
                start_s,
                duration_s,
                amplitude_m_s,
                from_deg: dir,
            })
        })
        .collect()
}
