//! The air each UAV flies in: the mission's mean wind at its height, Dryden turbulence
//! after MIL-F-8785C (its own seeded stream per UAV) and the discrete gusts. Physics turns
//! the velocity relative to this air into drag.
//!
//! The turbulence filters run at unit variance and the output is scaled by σ at the UAV's
//! height, so that σ, the scale lengths and the airspeed may change from one step to the
//! next (a climbing or accelerating UAV) without a jump in the state.

use glam::DVec3;
use model::rng::{Rng, stream};
use model::wind::{Shear, Turbulence, WindSpec, downwind};

/// One foot, m.
const FOOT_M: f64 = 0.3048;
/// The low-altitude model holds from 10 to 1000 ft (MIL-F-8785C, 3.7.2.3); outside, the
/// nearest end's figures are used.
const LOW_ALTITUDE_FT: (f64, f64) = (10.0, 1000.0);
/// The frozen-turbulence airspeed never drops below this, m/s: a UAV hovering in calm mean
/// air would otherwise see a field that never changes.
pub const MIN_AIRSPEED_M_S: f64 = 1.0;
/// The turbulence is sampled every this many steps (100 Hz at the 2.5 ms tick) and held
/// between samples. Its spectrum lies far below: the Dryden filters' break frequency V / 2πL
/// is under 1 Hz for a UAV at 3 to 15 m/s through the low-altitude scale lengths (L ≥ 3 m),
/// and the filters are discretised exactly at whatever step they take, so a sample every
/// 10 ms has the statistics of one every tick at a quarter of the cost (two `powf`, three
/// `exp` and three draws a UAV and sample).
pub const TURBULENCE_PERIOD_STEPS: u64 = 4;

/// First-order Dryden filter (the longitudinal component, u), at unit variance: the exact
/// discretisation of a Gauss-Markov process whose autocorrelation is e^(−ξ/L) over the
/// distance ξ = V t flown through the frozen field.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LongitudinalFilter {
    /// The state, dimensionless (unit variance).
    pub x: f64,
}

impl LongitudinalFilter {
    /// Stationary from the first step: a draw of unit variance.
    pub fn start(white: f64) -> Self {
        Self { x: white }
    }

    /// One step of `dt_s` at `airspeed_m_s` through a field of scale length `length_m`,
    /// driven by the standard normal draw `white`; the new value (unit variance).
    pub fn update(&mut self, length_m: f64, airspeed_m_s: f64, dt_s: f64, white: f64) -> f64 {
        let a = (-airspeed_m_s * dt_s / length_m).exp();
        self.x = a * self.x + (1.0 - a * a).sqrt() * white;
        self.x
    }

    /// Back to rest (zero).
    pub fn reset(&mut self) {
        self.x = 0.0;
    }
}

/// Second-order Dryden filter (the lateral and vertical components, v and w), at unit
/// variance: white noise through (1 + √3 τ s) / (1 + τ s)² with τ = L / V, whose output
/// has the autocorrelation e^(−ξ/L) (1 − ξ / 2L). Realised as two first-order lags in
/// cascade (x1 = n / (1 + τs), x2 = x1 / (1 + τs), y = √3 x1 + (1 − √3) x2), each with its
/// exact exponential; the input's variance is σ² τ / dt, which gives y unit variance.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TransverseFilter {
    /// The first lag's state.
    pub x1: f64,
    /// The second lag's state.
    pub x2: f64,
}

impl TransverseFilter {
    /// Stationary from the first step, from two standard normal draws: var x1 = 1/2,
    /// var x2 = 1/4, cov = 1/4 (the continuous filter's stationary covariance).
    pub fn start(white_a: f64, white_b: f64) -> Self {
        let x2 = 0.5 * white_a;
        Self {
            x1: x2 + 0.5 * white_b,
            x2,
        }
    }

    /// One step; see [`LongitudinalFilter::update`].
    pub fn update(&mut self, length_m: f64, airspeed_m_s: f64, dt_s: f64, white: f64) -> f64 {
        let tau_s = length_m / airspeed_m_s;
        let a = (-dt_s / tau_s).exp();
        self.x2 = a * self.x2 + (1.0 - a) * self.x1;
        self.x1 = a * self.x1 + (1.0 - a) * (tau_s / dt_s).sqrt() * white;
        3f64.sqrt() * self.x1 + (1.0 - 3f64.sqrt()) * self.x2
    }

    /// Back to rest (zero).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// The MIL-F-8785C low-altitude scale lengths and intensities at a height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenScales {
    /// L_u = L_v, m.
    pub length_uv_m: f64,
    /// L_w, m.
    pub length_w_m: f64,
    /// σ_u = σ_v, m/s.
    pub sigma_uv_m_s: f64,
    /// σ_w, m/s.
    pub sigma_w_m_s: f64,
}

impl DrydenScales {
    /// At `height_m` above z = 0 for `turbulence`: L_w = h, L_u = L_v = h / (0.177 +
    /// 0.000823 h)^1.2, σ_w = 0.1 W20, σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4 (h in ft,
    /// 10 to 1000); a σ given in m/s holds on all three axes. `None` without turbulence.
    pub fn at(turbulence: Turbulence, height_m: f64) -> Option<Self> {
        let h_ft = (height_m / FOOT_M).clamp(LOW_ALTITUDE_FT.0, LOW_ALTITUDE_FT.1);
        let k = 0.177 + 0.000823 * h_ft;
        let length_uv_m = h_ft / k.powf(1.2) * FOOT_M;
        let length_w_m = h_ft * FOOT_M;
        let (sigma_uv_m_s, sigma_w_m_s) = match turbulence {
            Turbulence::None => return None,
            Turbulence::Sigma { sigma_m_s } => (sigma_m_s, sigma_m_s),
            named => {
                let sigma_w = 0.1 * named.w20_m_s().unwrap_or(0.0);
                (sigma_w / k.powf(0.4), sigma_w)
            }
        };
        Some(Self {
            length_uv_m,
            length_w_m,
            sigma_uv_m_s,
            sigma_w_m_s,
        })
    }
}

/// The turbulence one UAV meets: its three filters, its own stream, and the sample held
/// until the next.
#[derive(Debug, Clone)]
struct Eddies {
    u: LongitudinalFilter,
    v: TransverseFilter,
    w: TransverseFilter,
    rng: Rng,
    /// The last sample, world frame, m/s.
    held_m_s: DVec3,
}

/// The air of the mission at every UAV.
#[derive(Debug, Clone)]
pub struct Wind {
    spec: WindSpec,
    /// Towards where the mean wind blows (east, north), and its left (across).
    along: DVec3,
    across: DVec3,
    /// Each gust's downwind unit vector.
    gust_dirs: Vec<DVec3>,
    /// By slot.
    eddies: Vec<Eddies>,
    /// The air velocity each slot met in its last step, m/s.
    last_m_s: Vec<DVec3>,
    /// Each slot's speed relative to that air, m/s (for the summary's wind figures).
    last_airspeed_m_s: Vec<f64>,
    /// Steps taken: the time of the next one is `steps · dt`.
    steps: u64,
}

impl Wind {
    /// The wind of `spec` for UAVs with `agent_ids` (by slot), each with its turbulence
    /// stream of the mission `seed`.
    pub fn new(spec: &WindSpec, seed: u64, agent_ids: &[u32]) -> Self {
        let [e, n] = downwind(spec.from_deg);
        let eddies = agent_ids
            .iter()
            .map(|&id| {
                let mut rng = Rng::for_stream(seed, stream::wind(id));
                let u = LongitudinalFilter::start(rng.normal());
                let v = TransverseFilter::start(rng.normal(), rng.normal());
                let w = TransverseFilter::start(rng.normal(), rng.normal());
                Eddies {
                    u,
                    v,
                    w,
                    rng,
                    held_m_s: DVec3::ZERO,
                }
            })
            .collect();
        Self {
            along: DVec3::new(e, n, 0.0),
            across: DVec3::new(-n, e, 0.0),
            gust_dirs: spec
                .gusts
                .iter()
                .map(|g| {
                    let [e, n] = downwind(g.from_deg);
                    DVec3::new(e, n, 0.0)
                })
                .collect(),
            eddies,
            last_m_s: vec![DVec3::ZERO; agent_ids.len()],
            last_airspeed_m_s: vec![0.0; agent_ids.len()],
            spec: spec.clone(),
            steps: 0,
        }
    }

    /// The mean wind speed at `height_m` above z = 0, m/s.
    pub fn mean_speed_m_s(&self, height_m: f64) -> f64 {
        let s = &self.spec;
        let h = height_m.max(0.0);
        match s.shear {
            Shear::None => s.speed_m_s,
            Shear::PowerLaw { exponent } => s.speed_m_s * (h / s.reference_height_m).powf(exponent),
            Shear::Linear { gradient_per_s } => {
                (s.speed_m_s + gradient_per_s * (h - s.reference_height_m)).max(0.0)
            }
        }
    }

    /// The air velocity at the UAV in `slot`, at `position_m` moving at `vel_m_s`, for the
    /// step of `dt_s` now beginning (world frame, m/s). With turbulence, every
    /// [`TURBULENCE_PERIOD_STEPS`] steps the UAV's filters take one step of that many `dt_s`
    /// (three draws from its stream) and the sample holds until the next.
    pub fn air_velocity(
        &mut self,
        slot: usize,
        position_m: DVec3,
        vel_m_s: DVec3,
        dt_s: f64,
    ) -> DVec3 {
        let t_s = self.steps as f64 * dt_s;
        let height_m = position_m.z.max(0.0);
        let mean = self.along * self.mean_speed_m_s(height_m);
        let mut air = mean;
        let sampling = self.steps.is_multiple_of(TURBULENCE_PERIOD_STEPS);
        if let Some(e) = self.eddies.get_mut(slot) {
            if sampling && let Some(scales) = DrydenScales::at(self.spec.turbulence, height_m) {
                let step_s = dt_s * TURBULENCE_PERIOD_STEPS as f64;
                let airspeed = (vel_m_s - mean).length().max(MIN_AIRSPEED_M_S);
                let (n1, n2, n3) = (e.rng.normal(), e.rng.normal(), e.rng.normal());
                let u = scales.sigma_uv_m_s * e.u.update(scales.length_uv_m, airspeed, step_s, n1);
                let v = scales.sigma_uv_m_s * e.v.update(scales.length_uv_m, airspeed, step_s, n2);
                let w = scales.sigma_w_m_s * e.w.update(scales.length_w_m, airspeed, step_s, n3);
                e.held_m_s = self.along * u + self.across * v + DVec3::Z * w;
            }
            air += e.held_m_s;
        }
        for (g, dir) in self.spec.gusts.iter().zip(&self.gust_dirs) {
            air += *dir * g.speed_m_s(t_s);
        }
        if let Some(last) = self.last_m_s.get_mut(slot) {
            *last = air;
        }
        if let Some(last) = self.last_airspeed_m_s.get_mut(slot) {
            *last = (vel_m_s - air).length();
        }
        air
    }

    /// After every UAV's air of a step was asked for: the next step's time.
    pub fn end_step(&mut self) {
        self.steps += 1;
    }

    /// The air velocity `slot` met in the last step, m/s.
    pub fn last_m_s(&self, slot: usize) -> DVec3 {
        self.last_m_s.get(slot).copied().unwrap_or(DVec3::ZERO)
    }

    /// The speed of `slot` relative to the air in the last step (what drag acts on), m/s.
    pub fn last_airspeed_m_s(&self, slot: usize) -> f64 {
        self.last_airspeed_m_s.get(slot).copied().unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::wind::Gust;

    /// Variance and the normalised autocorrelation at `lags` of a long unit-variance run of
    /// `step`, sampled every step.
    fn statistics(mut step: impl FnMut(f64) -> f64, n: usize, lags: &[usize]) -> (f64, Vec<f64>) {
        let mut rng = Rng::for_stream(99, 1);
        let xs: Vec<f64> = (0..n).map(|_| step(rng.normal())).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let rho = lags
            .iter()
            .map(|&k| {
                let c: f64 = (0..n - k)
                    .map(|i| (xs[i] - mean) * (xs[i + k] - mean))
                    .sum();
                c / (n - k) as f64 / var
            })
            .collect();
        (var, rho)
    }

    // 5 m/s through L = 25 m: a correlation time of 5 s, sampled every 0.05 s (the filter's
    // exactness does not depend on the step) over 20 000 s, 4000 correlation times.
    const V: f64 = 5.0;
    const L: f64 = 25.0;
    const DT: f64 = 0.05;
    const N: usize = 400_000;

    #[test]
    fn the_longitudinal_filter_has_unit_variance_and_its_correlation_length() {
        let mut f = LongitudinalFilter::start(0.3);
        // Lag L / V = 5 s: correlation 1/e; 2 L: 1/e².
        let lags = [(L / V / DT) as usize, (2.0 * L / V / DT) as usize];
        let (var, rho) = statistics(|n| f.update(L, V, DT, n), N, &lags);
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
        assert!((rho[0] - (-1f64).exp()).abs() < 0.04, "ρ(L) = {}", rho[0]);
        assert!((rho[1] - (-2f64).exp()).abs() < 0.04, "ρ(2L) = {}", rho[1]);
        f.reset();
        assert_eq!(f.x, 0.0);
    }

    #[test]
    fn the_transverse_filter_has_unit_variance_and_the_dryden_correlation() {
        // At the tick's own step, through a field of τ = 0.5 s (2000 correlation times).
        let mut f = TransverseFilter::start(0.1, -0.2);
        let (var, _) = statistics(|n| f.update(2.5, V, 0.0025, n), N, &[]);
        assert!((var - 1.0).abs() < 0.08, "variance at 2.5 ms {var}");
        // ρ(ξ) = e^(−ξ/L) (1 − ξ/2L): 0.184 at L, zero at 2L, −0.025 at 3L.
        let at = |xi: f64| (xi / V / DT) as usize;
        let mut f = TransverseFilter::start(0.1, -0.2);
        let (var, rho) = statistics(
            |n| f.update(L, V, DT, n),
            N,
            &[at(L), at(2.0 * L), at(3.0 * L)],
        );
        // At 50 ms, dt/τ = 1 %: the variance within 5 %.
        assert!((var - 1.0).abs() < 0.06, "variance {var}");
        let expected = |k: f64| (-k).exp() * (1.0 - k / 2.0);
        for (i, k) in [1.0, 2.0, 3.0].iter().enumerate() {
            assert!(
                (rho[i] - expected(*k)).abs() < 0.05,
                "ρ({k} L) = {}, expected {}",
                rho[i],
                expected(*k)
            );
        }
        f.reset();
        assert_eq!(f, TransverseFilter::default());
    }

    #[test]
    fn the_scales_follow_mil_f_8785c_at_low_altitude() {
        // At 100 ft: L_w = 100 ft, L_u = 100 / (0.177 + 0.0823)^1.2 = 505 ft; moderate
        // turbulence σ_w = 3 kt... = 0.1 · 30 kt, σ_u = σ_w / 0.2593^0.4 = 1.716 σ_w.
        let s = DrydenScales::at(Turbulence::Moderate, 100.0 * FOOT_M).unwrap();
        assert!((s.length_w_m / FOOT_M - 100.0).abs() < 1e-9);
        assert!(
            (s.length_uv_m / FOOT_M - 505.2).abs() < 0.5,
            "{}",
            s.length_uv_m / FOOT_M
        );
        let sigma_w = 0.1 * 30.0 * model::wind::KNOT_M_S;
        assert!((s.sigma_w_m_s - sigma_w).abs() < 1e-9);
        assert!((s.sigma_uv_m_s / s.sigma_w_m_s - 1.716).abs() < 0.002);
        // Below 10 ft the 10 ft figures; a σ in m/s on all three axes.
        assert_eq!(
            DrydenScales::at(Turbulence::Light, 0.0),
            DrydenScales::at(Turbulence::Light, 10.0 * FOOT_M)
        );
        let s = DrydenScales::at(Turbulence::Sigma { sigma_m_s: 0.7 }, 5.0).unwrap();
        assert_eq!((s.sigma_uv_m_s, s.sigma_w_m_s), (0.7, 0.7));
        assert!(DrydenScales::at(Turbulence::None, 5.0).is_none());
    }

    fn spec(shear: Shear) -> WindSpec {
        WindSpec {
            speed_m_s: 4.0,
            from_deg: 270.0,
            shear,
            ..WindSpec::default()
        }
    }

    #[test]
    fn the_mean_wind_blows_from_its_direction_and_changes_with_height() {
        let mut w = Wind::new(&spec(Shear::None), 1, &[1]);
        let air = w.air_velocity(0, DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, 0.0025);
        assert!((air - DVec3::new(4.0, 0.0, 0.0)).length() < 1e-12, "{air}");
        let w = Wind::new(
            &spec(Shear::PowerLaw {
                exponent: 1.0 / 7.0,
            }),
            1,
            &[1],
        );
        assert!((w.mean_speed_m_s(10.0) - 4.0).abs() < 1e-12);
        assert!((w.mean_speed_m_s(2.5) - 4.0 * 0.25f64.powf(1.0 / 7.0)).abs() < 1e-12);
        assert_eq!(w.mean_speed_m_s(-1.0), 0.0);
        let w = Wind::new(
            &spec(Shear::Linear {
                gradient_per_s: 0.5,
            }),
            1,
            &[1],
        );
        assert!((w.mean_speed_m_s(12.0) - 5.0).abs() < 1e-12);
        assert_eq!(w.mean_speed_m_s(0.0), 0.0, "never below zero");
    }

    #[test]
    fn gusts_add_along_their_own_direction_at_their_time() {
        let mut s = WindSpec::default();
        s.gusts.push(Gust {
            start_s: 0.0,
            duration_s: 1.0,
            amplitude_m_s: 2.0,
            from_deg: 0.0,
        });
        let mut w = Wind::new(&s, 1, &[1]);
        for _ in 0..200 {
            w.end_step();
        }
        // Halfway: the peak, blowing south.
        let air = w.air_velocity(0, DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, 0.0025);
        assert!((air - DVec3::new(0.0, -2.0, 0.0)).length() < 1e-9, "{air}");
        assert_eq!(w.last_m_s(0), air);
        assert!((w.last_airspeed_m_s(0) - air.length()).abs() < 1e-12);
    }

    #[test]
    fn turbulence_is_seeded_per_uav_and_repeats() {
        let mut s = spec(Shear::None);
        s.turbulence = Turbulence::Light;
        let run = |ids: &[u32], slot: usize| {
            let mut w = Wind::new(&s, 7, ids);
            (0..100)
                .map(|_| {
                    let a = w.air_velocity(slot, DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, 0.0025);
                    w.end_step();
                    a
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(&[1, 2], 0), run(&[1, 2], 0));
        // A UAV's turbulence is its own, whoever else flies.
        assert_eq!(run(&[1, 2], 1), run(&[2], 0));
        assert_ne!(run(&[1, 2], 0), run(&[1, 2], 1));
    }

    #[test]
    fn turbulence_is_sampled_every_period_and_held_between_with_its_intensity() {
        let mut s = spec(Shear::None);
        s.speed_m_s = 0.0;
        s.turbulence = Turbulence::Sigma { sigma_m_s: 1.5 };
        let mut w = Wind::new(&s, 3, &[1]);
        let period = TURBULENCE_PERIOD_STEPS as usize;
        // Hovering at 5 m: airspeed is the 1 m/s floor, L_w = 5 m, τ_w = 5 s; 4000 s.
        let airs: Vec<DVec3> = (0..400 * 4000)
            .map(|_| {
                let a = w.air_velocity(0, DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, 0.0025);
                w.end_step();
                a
            })
            .collect();
        for block in airs.chunks(period) {
            assert!(block.iter().all(|a| *a == block[0]), "{block:?}");
        }
        assert!(
            airs.chunks(period)
                .zip(airs.chunks(period).skip(1))
                .all(|(a, b)| a[0] != b[0])
        );
        let n = airs.len() as f64;
        for axis in 0..3 {
            let mean = airs.iter().map(|a| a[axis]).sum::<f64>() / n;
            let var = airs.iter().map(|a| (a[axis] - mean).powi(2)).sum::<f64>() / n;
            // 800 correlation times of the slowest axis (L_u = 36 m at 5 m, τ 36 s: 110).
            assert!(
                (var.sqrt() - 1.5).abs() < 0.25,
                "axis {axis}: σ {}",
                var.sqrt()
            );
        }
    }
}
