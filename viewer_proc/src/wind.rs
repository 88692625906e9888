//! The wind as the viewer shows it: the mission's mean wind at its reference height with
//! the gusts that blow at the state's time (the turbulence, drawn per UAV by the world,
//! is not published), as an arrow in a corner of the scene and a line of text.

use glam::{DVec2, DVec3};
use model::wind::{Shear, Turbulence, WindSpec, downwind};

/// Metres of arrow per m/s of wind, at least; a large scene gets a fiftieth of its side.
const ARROW_M_PER_M_S: f64 = 2.0;
/// The shortest arrow, m: a light breeze still shows.
const MIN_ARROW_M: f64 = 2.0;

/// The horizontal wind at the reference height at simulated time `t_s`: the mean and every
/// gust then blowing, east and north, m/s.
pub fn wind_at(spec: &WindSpec, t_s: f64) -> DVec2 {
    let along = |from_deg: f64, speed_m_s: f64| DVec2::from_array(downwind(from_deg)) * speed_m_s;
    spec.gusts
        .iter()
        .fold(along(spec.from_deg, spec.speed_m_s), |v, g| {
            v + along(g.from_deg, g.speed_m_s(t_s))
        })
}

/// The arrow of the wind at `t_s`, tail and head, m: downwind, 2 m per m/s or a fiftieth
/// of the scene's side per m/s in a larger scene (at least 2 m, at most a quarter of the
/// scene), its middle at `origin_m`; `None` in still air.
pub fn arrow(
    spec: &WindSpec,
    t_s: f64,
    origin_m: DVec3,
    scene_side_m: f64,
) -> Option<(DVec3, DVec3)> {
    let v = wind_at(spec, t_s);
    let speed = v.length();
    if speed < 1e-6 {
        return None;
    }
    let per_m_s = ARROW_M_PER_M_S.max(scene_side_m / 50.0);
    let length = (speed * per_m_s).clamp(MIN_ARROW_M, (scene_side_m / 4.0).max(MIN_ARROW_M));
    let half = (v / speed * length / 2.0).extend(0.0);
    Some((origin_m - half, origin_m + half))
}

/// The wind in words: `wind 6.0 m/s from 270° at 10 m, turbulence moderate, a gust of
/// 2.1 m/s from 300°`.
pub fn describe(spec: &WindSpec, t_s: f64) -> String {
    let mut text = format!(
        "wind {:.1} m/s from {:.0}° at {:.0} m",
        spec.speed_m_s, spec.from_deg, spec.reference_height_m
    );
    match spec.shear {
        Shear::None => {}
        Shear::PowerLaw { exponent } => text += &format!(" (power law, exponent {exponent:.2})"),
        Shear::Linear { gradient_per_s } => {
            text += &format!(" ({gradient_per_s:+.2} m/s per m of height)")
        }
    }
    text += match spec.turbulence {
        Turbulence::None => "",
        Turbulence::Light => ", turbulence light",
        Turbulence::Moderate => ", turbulence moderate",
        Turbulence::Severe => ", turbulence severe",
        Turbulence::Sigma { .. } => ", turbulence",
    };
    if let Turbulence::Sigma { sigma_m_s } = spec.turbulence {
        text += &format!(" σ {sigma_m_s:.1} m/s");
    }
    for g in &spec.gusts {
        let now = g.speed_m_s(t_s);
        if now > 0.0 {
            text += &format!(", a gust of {now:.1} m/s from {:.0}°", g.from_deg);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::wind::Gust;

    fn west(speed_m_s: f64) -> WindSpec {
        WindSpec {
            speed_m_s,
            from_deg: 270.0,
            ..WindSpec::default()
        }
    }

    #[test]
    fn a_west_wind_points_east_and_a_gust_adds_while_it_blows() {
        let mut spec = west(3.0);
        assert!((wind_at(&spec, 0.0) - DVec2::new(3.0, 0.0)).length() < 1e-12);
        spec.gusts.push(Gust {
            start_s: 10.0,
            duration_s: 2.0,
            amplitude_m_s: 4.0,
            from_deg: 180.0,
        });
        // At its peak a south gust adds 4 m/s northward; before and after, nothing.
        assert!((wind_at(&spec, 11.0) - DVec2::new(3.0, 4.0)).length() < 1e-9);
        assert!((wind_at(&spec, 9.0) - DVec2::new(3.0, 0.0)).length() < 1e-12);
        assert!(describe(&spec, 11.0).contains("a gust of 4.0 m/s from 180°"));
        assert!(!describe(&spec, 13.0).contains("gust"));
    }

    #[test]
    fn the_arrow_runs_downwind_with_its_length_bounded() {
        let origin = DVec3::new(5.0, 5.0, 2.0);
        let (tail, head) = arrow(&west(3.0), 0.0, origin, 100.0).unwrap();
        assert!((head - tail - DVec3::new(6.0, 0.0, 0.0)).length() < 1e-12);
        assert!(((head + tail) / 2.0 - origin).length() < 1e-12);
        let (tail, head) = arrow(&west(0.1), 0.0, origin, 100.0).unwrap();
        assert!(((head - tail).length() - MIN_ARROW_M).abs() < 1e-12);
        let (tail, head) = arrow(&west(50.0), 0.0, origin, 100.0).unwrap();
        assert!(((head - tail).length() - 25.0).abs() < 1e-12);
        assert!(arrow(&west(0.0), 0.0, origin, 100.0).is_none());
        // A 500 m scene: 10 m of arrow per m/s.
        let (tail, head) = arrow(&west(3.0), 0.0, origin, 500.0).unwrap();
        assert!(((head - tail).length() - 30.0).abs() < 1e-12);
        assert_eq!(describe(&west(3.0), 0.0), "wind 3.0 m/s from 270° at 10 m");
    }
}
