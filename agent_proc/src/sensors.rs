//! The UAV's sensors, simulated every tick from the true state the world publishes, with
//! noise from the agent's sensor stream of the seed ([`model::rng::stream::sensors`]):
//! an IMU, position fixes (GPS or motion capture), a barometer and a heading sensor. Their
//! figures are a [`SensorSpec`]; the estimator ([`crate::estimator`]) fuses the readings.
//!
//! Body frame FLU, world ENU. Each sensor is a small struct with `update` (one tick) and
//! `reset`; the suite draws in a fixed order, so a run repeats.

use crate::control::Truth;
use glam::{DQuat, DVec3};
use model::TICK_S;
use model::rng::Rng;
use model::sensors::{BaroSpec, HeadingSpec, ImuSpec, PositionSpec, SensorSpec};
use std::collections::VecDeque;

/// What the sensors read at one tick: the IMU every tick, the others when a reading arrived
/// this tick (`None` otherwise). A behaviour sees this as `ctx.sensors`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SensorReadings {
    /// Angular rate, body frame, rad/s (noise, bias, saturation).
    pub gyro_rad_s: DVec3,
    /// Specific force (what an accelerometer measures: acceleration less gravity), body
    /// frame, m/s²; +g up at rest.
    pub accel_m_s2: DVec3,
    /// A position fix delivered this tick.
    pub fix: Option<PositionFix>,
    /// Barometric altitude above z = 0, m, when read this tick.
    pub baro_altitude_m: Option<f64>,
    /// Heading as a yaw (counter-clockwise from east), rad, when read this tick.
    pub yaw_rad: Option<f64>,
}

/// A position fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionFix {
    /// Position, world frame, m.
    pub position_m: DVec3,
    /// Velocity, world frame, m/s, when the sensor gives it.
    pub vel_m_s: Option<DVec3>,
    /// How many ticks before this one the fix describes (its latency).
    pub age_ticks: u64,
}

/// Ticks between two readings at `rate_hz` (at least one); `None` for a rate of 0.
fn period_ticks(rate_hz: f64) -> Option<u64> {
    (rate_hz > 0.0).then(|| ((1.0 / (rate_hz * TICK_S)).round() as u64).max(1))
}

/// When a sensor of one period samples: at every multiple of its period, or, for an agent
/// that looks only every few ticks (a control rate below 400 Hz), at the first look after
/// one passed. Called every tick, it samples at the multiples exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Schedule {
    period: u64,
    /// The last tick looked at.
    looked: Option<u64>,
    /// The last tick a sample was taken.
    sampled: Option<u64>,
}

impl Schedule {
    fn new(period: u64) -> Self {
        Self {
            period,
            looked: None,
            sampled: None,
        }
    }

    /// `Some(ticks since the sample before, or one period for the first)` when a sample is
    /// due at `tick`.
    fn due(&mut self, tick: u64) -> Option<u64> {
        let due = match self.looked {
            None => tick.is_multiple_of(self.period),
            Some(last) => tick / self.period > last / self.period,
        };
        self.looked = Some(tick);
        if !due {
            return None;
        }
        let elapsed = self.sampled.map_or(self.period, |s| tick - s);
        self.sampled = Some(tick);
        Some(elapsed)
    }

    /// The first tick at which a sample can be due: [`Self::due`] returns `None` before
    /// it, and a tick skipped before it changes nothing (it lies in the period of the last
    /// one looked at).
    fn next_due(&self) -> u64 {
        match self.looked {
            None => 0,
            Some(last) => (last / self.period)
                .saturating_add(1)
                .saturating_mul(self.period),
        }
    }

    /// [`Self::next_due`] of a sensor that may have no schedule (a rate of 0: never).
    fn next_due_of(schedule: Option<&Self>) -> u64 {
        schedule.map_or(u64::MAX, Self::next_due)
    }

    fn reset(&mut self) {
        self.looked = None;
        self.sampled = None;
    }
}

/// A draw of three standard normals.
fn normal3(rng: &mut Rng) -> DVec3 {
    DVec3::new(rng.normal(), rng.normal(), rng.normal())
}

/// The IMU's biases take a step of their random walk every this long, s (50 Hz), and hold
/// between: a walk sampled at its own steps has the statistics of one that moves every
/// tick (σ grows as √t either way), and a bias that drifts over minutes gains nothing from
/// 400 Hz but six of the twelve normal draws of a tick.
pub const BIAS_WALK_PERIOD_S: f64 = 0.02;

/// Gyroscope and accelerometer, every tick: truth + bias + white noise, clipped to range.
#[derive(Debug, Clone, PartialEq)]
pub struct Imu {
    /// Figures.
    pub spec: ImuSpec,
    /// Gyro bias now, rad/s.
    pub gyro_bias_rad_s: DVec3,
    /// Accelerometer bias now, m/s².
    pub accel_bias_m_s2: DVec3,
    /// Time since the biases last walked, s.
    since_walk_s: f64,
}

impl Imu {
    /// Powered on: biases drawn with the turn-on σ.
    pub fn new(spec: ImuSpec, rng: &mut Rng) -> Self {
        let mut imu = Self {
            spec,
            gyro_bias_rad_s: DVec3::ZERO,
            accel_bias_m_s2: DVec3::ZERO,
            since_walk_s: 0.0,
        };
        imu.reset(rng);
        imu
    }

    /// New turn-on biases.
    pub fn reset(&mut self, rng: &mut Rng) {
        self.gyro_bias_rad_s = normal3(rng) * self.spec.gyro_turn_on_bias_rad_s;
        self.accel_bias_m_s2 = normal3(rng) * self.spec.accel_turn_on_bias_m_s2;
        self.since_walk_s = 0.0;
    }

    /// One sample of `dt_s` for the true body rate and specific force (body frame): the
    /// biases walk when [`BIAS_WALK_PERIOD_S`] has passed (by the σ of the time since
    /// their last step), white noise of σ = density / √dt is added, the result clipped.
    #[inline]
    pub fn update(
        &mut self,
        rate_rad_s: DVec3,
        specific_force_m_s2: DVec3,
        dt_s: f64,
        rng: &mut Rng,
    ) -> (DVec3, DVec3) {
        let s = &self.spec;
        self.since_walk_s += dt_s;
        // Half a tick of slack: the time is a sum of steps, not exact.
        if self.since_walk_s + 0.5 * TICK_S >= BIAS_WALK_PERIOD_S {
            let sqrt_walk = self.since_walk_s.sqrt();
            self.gyro_bias_rad_s +=
                normal3(rng) * (s.gyro_bias_random_walk_rad_s_sqrt_s * sqrt_walk);
            self.accel_bias_m_s2 +=
                normal3(rng) * (s.accel_bias_random_walk_m_s2_sqrt_s * sqrt_walk);
            self.since_walk_s = 0.0;
        }
        let sqrt_dt = dt_s.sqrt();
        let gyro = rate_rad_s
            + self.gyro_bias_rad_s
            + normal3(rng) * (s.gyro_noise_density_rad_s_sqrt_hz / sqrt_dt);
        let accel = specific_force_m_s2
            + self.accel_bias_m_s2
            + normal3(rng) * (s.accel_noise_density_m_s2_sqrt_hz / sqrt_dt);
        let g = DVec3::splat(s.gyro_range_rad_s);
        let a = DVec3::splat(s.accel_range_m_s2);
        (gyro.clamp(-g, g), accel.clamp(-a, a))
    }
}

/// Position fixes: sampled every period, delivered after the latency, with an error that
/// is a first-order Gauss-Markov process per axis (white when the correlation time is 0).
#[derive(Debug, Clone, PartialEq)]
pub struct PositionSensor {
    /// Figures.
    pub spec: PositionSpec,
    /// The error of the last fix, m.
    pub error_m: DVec3,
    /// Fixes taken, not yet delivered: (tick taken, fix).
    queue: VecDeque<(u64, PositionFix)>,
    schedule: Schedule,
    latency: u64,
}

impl PositionSensor {
    /// A sensor with a stationary error from the start.
    pub fn new(spec: PositionSpec, rng: &mut Rng) -> Self {
        let mut s = Self {
            spec,
            error_m: DVec3::ZERO,
            queue: VecDeque::new(),
            schedule: Schedule::new(period_ticks(spec.rate_hz).unwrap_or(u64::MAX)),
            latency: model::ticks_in(spec.latency_s),
        };
        s.reset(rng);
        s
    }

    /// Nothing in flight; a new error drawn from its stationary distribution.
    pub fn reset(&mut self, rng: &mut Rng) {
        self.queue.clear();
        self.schedule.reset();
        self.error_m = normal3(rng) * self.sigma();
    }

    /// The first tick at which a fix can be taken or delivered.
    fn next_event(&self) -> u64 {
        let delivery = self
            .queue
            .front()
            .map_or(u64::MAX, |(taken, _)| taken.saturating_add(self.latency));
        self.schedule.next_due().min(delivery)
    }

    fn sigma(&self) -> DVec3 {
        DVec3::new(
            self.spec.noise_m,
            self.spec.noise_m,
            self.spec.vertical_noise_m,
        )
    }

    /// At `tick`, with the true position and velocity: takes a fix when one is due, and
    /// returns the fix whose latency ends now.
    pub fn update(
        &mut self,
        tick: u64,
        position_m: DVec3,
        vel_m_s: DVec3,
        rng: &mut Rng,
    ) -> Option<PositionFix> {
        if let Some(elapsed) = self.schedule.due(tick) {
            let dt = elapsed as f64 * TICK_S;
            let tau = self.spec.correlation_time_s;
            // Exact for a Gauss-Markov process sampled every `dt`; a = 0 is white noise.
            let a = if tau > 0.0 { (-dt / tau).exp() } else { 0.0 };
            self.error_m = self.error_m * a + normal3(rng) * self.sigma() * (1.0 - a * a).sqrt();
            let vel = (self.spec.velocity_noise_m_s > 0.0)
                .then(|| vel_m_s + normal3(rng) * self.spec.velocity_noise_m_s);
            self.queue.push_back((
                tick,
                PositionFix {
                    position_m: position_m + self.error_m,
                    vel_m_s: vel,
                    age_ticks: self.latency,
                },
            ));
        }
        // Below 400 Hz the agent looks only every few ticks: a fix due between two looks
        // is older than its latency when it comes, and says so.
        match self.queue.front() {
            Some((taken, _)) if taken + self.latency <= tick => {
                let (taken, mut fix) = self.queue.pop_front()?;
                fix.age_ticks = tick - taken;
                Some(fix)
            }
            _ => None,
        }
    }
}

/// A barometric altimeter: altitude + an offset that walks + white noise.
#[derive(Debug, Clone, PartialEq)]
pub struct Barometer {
    /// Figures.
    pub spec: BaroSpec,
    /// Its offset now, m.
    pub offset_m: f64,
    schedule: Option<Schedule>,
}

impl Barometer {
    /// A barometer with no offset yet (it is zeroed on the ground at power-on).
    pub fn new(spec: BaroSpec) -> Self {
        Self {
            spec,
            offset_m: 0.0,
            schedule: period_ticks(spec.rate_hz).map(Schedule::new),
        }
    }

    /// Offset back to zero.
    pub fn reset(&mut self) {
        self.offset_m = 0.0;
        if let Some(s) = &mut self.schedule {
            s.reset();
        }
    }

    /// At `tick` with the true altitude: a reading when one is due.
    pub fn update(&mut self, tick: u64, altitude_m: f64, rng: &mut Rng) -> Option<f64> {
        let elapsed = self.schedule.as_mut()?.due(tick)?;
        let dt = elapsed as f64 * TICK_S;
        self.offset_m += rng.normal() * self.spec.drift_m_sqrt_s * dt.sqrt();
        Some(altitude_m + self.offset_m + rng.normal() * self.spec.noise_m)
    }
}

/// A heading sensor: the true yaw + white noise, wrapped to (−π, π].
#[derive(Debug, Clone, PartialEq)]
pub struct HeadingSensor {
    /// Figures.
    pub spec: HeadingSpec,
    schedule: Option<Schedule>,
}

impl HeadingSensor {
    /// A heading sensor of `spec`.
    pub fn new(spec: HeadingSpec) -> Self {
        Self {
            spec,
            schedule: period_ticks(spec.rate_hz).map(Schedule::new),
        }
    }

    /// When it last read, forgotten.
    pub fn reset(&mut self) {
        if let Some(s) = &mut self.schedule {
            s.reset();
        }
    }

    /// At `tick` in the true attitude `world_from_body`: a reading when one is due (the
    /// yaw is derived only then).
    pub fn update(&mut self, tick: u64, world_from_body: DQuat, rng: &mut Rng) -> Option<f64> {
        self.schedule.as_mut()?.due(tick)?;
        let (yaw_rad, _, _) = world_from_body.to_euler(glam::EulerRot::ZYX);
        Some(model::frames::wrap_pi(
            yaw_rad + rng.normal() * self.spec.noise_rad,
        ))
    }
}

/// Every sensor of one UAV, with its stream, and what it needs from the tick before (the
/// velocity, to know the acceleration).
#[derive(Debug, Clone)]
pub struct SensorSuite {
    imu: Imu,
    position: PositionSensor,
    baro: Barometer,
    heading: HeadingSensor,
    rng: Rng,
    gravity_m_s2: f64,
    last: Option<(u64, DVec3)>,
    /// Before this tick only the IMU reads: no position fix, barometer or heading reading
    /// is due, so the three are not looked at (their state stays out of the caches on
    /// most ticks of a swarm's agent).
    quiet_until: u64,
}

impl SensorSuite {
    /// The sensors of `spec`, drawing from `rng` (the agent's sensor stream).
    pub fn new(spec: &SensorSpec, gravity_m_s2: f64, mut rng: Rng) -> Self {
        Self {
            imu: Imu::new(spec.imu, &mut rng),
            position: PositionSensor::new(spec.position, &mut rng),
            baro: Barometer::new(spec.baro),
            heading: HeadingSensor::new(spec.heading),
            rng,
            gravity_m_s2,
            last: None,
            quiet_until: 0,
        }
    }

    /// The IMU.
    pub fn imu(&self) -> &Imu {
        &self.imu
    }

    /// The position sensor.
    pub fn position(&self) -> &PositionSensor {
        &self.position
    }

    /// The barometer.
    pub fn baro(&self) -> &Barometer {
        &self.baro
    }

    /// The heading sensor.
    pub fn heading(&self) -> &HeadingSensor {
        &self.heading
    }

    /// The readings of `tick` from the true state. The acceleration is the velocity's
    /// change since the last tick read (physics integrates velocity that way, so this is
    /// the acceleration of the step, contacts included); the first tick reads none.
    #[inline]
    pub fn update(&mut self, tick: u64, truth: &Truth) -> SensorReadings {
        let dt = match self.last {
            Some((t, _)) if tick > t => (tick - t) as f64 * TICK_S,
            _ => TICK_S,
        };
        let accel_world = match self.last {
            Some((t, v)) if tick > t => (truth.vel_in_world_m_s - v) / dt,
            _ => DVec3::ZERO,
        };
        self.last = Some((tick, truth.vel_in_world_m_s));
        let specific_world = accel_world + DVec3::new(0.0, 0.0, self.gravity_m_s2);
        let specific_body = truth.world_from_body.inverse() * specific_world;
        let (gyro, accel) =
            self.imu
                .update(truth.rate_in_body_rad_s, specific_body, dt, &mut self.rng);
        let (fix, baro_altitude_m, yaw_rad) = if tick < self.quiet_until {
            (None, None, None)
        } else {
            self.read_the_slower_sensors(tick, truth)
        };
        SensorReadings {
            gyro_rad_s: gyro,
            accel_m_s2: accel,
            fix,
            baro_altitude_m,
            yaw_rad,
        }
    }

    /// The position fix, barometer and heading readings of `tick`, in that order of draws,
    /// and the first tick at which one of them can read again.
    #[inline(never)]
    fn read_the_slower_sensors(
        &mut self,
        tick: u64,
        truth: &Truth,
    ) -> (Option<PositionFix>, Option<f64>, Option<f64>) {
        let rng = &mut self.rng;
        let fix = self
            .position
            .update(tick, truth.position_m, truth.vel_in_world_m_s, rng);
        let baro = self.baro.update(tick, truth.position_m.z, rng);
        let yaw = self.heading.update(tick, truth.world_from_body, rng);
        self.quiet_until = self
            .position
            .next_event()
            .min(Schedule::next_due_of(self.baro.schedule.as_ref()))
            .min(Schedule::next_due_of(self.heading.schedule.as_ref()));
        (fix, baro, yaw)
    }

    /// The mean gyro reading over `samples` IMU samples a tick apart at rest in attitude
    /// `world_from_body`, rad/s: power-on before tick 0, where the IMU's biases walk as in
    /// flight. Only the IMU draws (the other sensors have not started).
    pub fn gyro_mean_at_rest(&mut self, world_from_body: DQuat, samples: u64) -> DVec3 {
        let specific_body = world_from_body.inverse() * DVec3::new(0.0, 0.0, self.gravity_m_s2);
        let mut sum = DVec3::ZERO;
        for _ in 0..samples {
            let (gyro, _) = self
                .imu
                .update(DVec3::ZERO, specific_body, TICK_S, &mut self.rng);
            sum += gyro;
        }
        sum / samples.max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_schedule_samples_at_its_multiples_or_at_the_first_look_after_one() {
        let looks = |period: u64, every: u64| {
            let mut s = Schedule::new(period);
            (0..200)
                .step_by(every as usize)
                .filter_map(|t| s.due(t).map(|e| (t, e)))
                .collect::<Vec<_>>()
        };
        // Every tick: the multiples, each a period after the one before.
        assert_eq!(&looks(4, 1)[..3], &[(0, 4), (4, 4), (8, 4)]);
        // Every 8 ticks: a 4-tick sensor samples at each look, 8 ticks apart.
        assert_eq!(&looks(4, 8)[..3], &[(0, 4), (8, 8), (16, 8)]);
        // An 80-tick sensor at the looks that land on its multiples.
        assert_eq!(looks(80, 8), vec![(0, 80), (80, 80), (160, 80)]);
        // A 12-tick sensor looked at every 8: 16, 8, 16, 8 ticks apart, 12 on average.
        assert_eq!(
            &looks(12, 8)[..5],
            &[(0, 12), (16, 16), (24, 8), (40, 16), (48, 8)]
        );
    }
    use model::sensors::SensorSpec;

    fn mean_and_var(xs: &[f64]) -> (f64, f64) {
        let n = xs.len() as f64;
        let m = xs.iter().sum::<f64>() / n;
        (m, xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n)
    }

    #[test]
    fn imu_white_noise_has_the_density_times_root_rate_and_the_turn_on_bias_is_constant() {
        let spec = ImuSpec {
            gyro_bias_random_walk_rad_s_sqrt_s: 0.0,
            accel_bias_random_walk_m_s2_sqrt_s: 0.0,
            ..ImuSpec::bmi088()
        };
        let mut rng = Rng::for_stream(5, 1);
        let mut imu = Imu::new(spec, &mut rng);
        let bias = imu.gyro_bias_rad_s;
        let f = DVec3::new(0.0, 0.0, 9.81);
        let samples: Vec<(DVec3, DVec3)> = (0..40_000)
            .map(|_| imu.update(DVec3::ZERO, f, TICK_S, &mut rng))
            .collect();
        let gx: Vec<f64> = samples.iter().map(|s| s.0.x).collect();
        let az: Vec<f64> = samples.iter().map(|s| s.1.z).collect();
        let (m, v) = mean_and_var(&gx);
        let sigma = spec.gyro_noise_density_rad_s_sqrt_hz / TICK_S.sqrt();
        assert!(
            (m - bias.x).abs() < 4.0 * sigma / 200.0,
            "mean {m} bias {}",
            bias.x
        );
        assert!(
            (v.sqrt() / sigma - 1.0).abs() < 0.02,
            "σ {} expected {sigma}",
            v.sqrt()
        );
        let (m, v) = mean_and_var(&az);
        let sigma = spec.accel_noise_density_m_s2_sqrt_hz / TICK_S.sqrt();
        assert!((m - 9.81 - imu.accel_bias_m_s2.z).abs() < 4.0 * sigma / 200.0);
        assert!((v.sqrt() / sigma - 1.0).abs() < 0.02);
    }

    #[test]
    fn a_second_at_rest_finds_the_turn_on_gyro_bias_within_its_noise() {
        // Over 400 samples the mean's noise is 0.014 °/s/√Hz over √1 s = 2.4e-4 rad/s an
        // axis; the walk adds 3.9e-5. Against a turn-on bias of 1 °/s (0.017 rad/s).
        let spec = SensorSpec::mocap();
        let tilted = DQuat::from_rotation_y(0.3);
        let errors: Vec<DVec3> = (0..500)
            .map(|k| {
                let mut suite = SensorSuite::new(&spec, 9.80665, Rng::for_stream(k, 7));
                let found = suite.gyro_mean_at_rest(tilted, 400);
                found - suite.imu().gyro_bias_rad_s
            })
            .collect();
        for axis in 0..3 {
            let (m, v) = mean_and_var(&errors.iter().map(|e| e[axis]).collect::<Vec<_>>());
            assert!(
                m.abs() < 3e-5 && v.sqrt() < 3e-4 && v.sqrt() > 2e-4,
                "axis {axis}: {m} {}",
                v.sqrt()
            );
        }
    }

    #[test]
    fn imu_biases_walk_with_their_figure_and_readings_saturate() {
        let spec = ImuSpec {
            gyro_turn_on_bias_rad_s: 0.0,
            gyro_bias_random_walk_rad_s_sqrt_s: 0.01,
            ..ImuSpec::bmi088()
        };
        // Over 1 s of 400 ticks (50 steps of the walk) its σ is 0.01 rad/s: the spread over
        // many IMUs.
        let ends: Vec<f64> = (0..2000)
            .map(|k| {
                let mut rng = Rng::for_stream(k, 3);
                let mut imu = Imu::new(spec, &mut rng);
                for _ in 0..400 {
                    imu.update(DVec3::ZERO, DVec3::ZERO, TICK_S, &mut rng);
                }
                imu.gyro_bias_rad_s.y
            })
            .collect();
        let (m, v) = mean_and_var(&ends);
        assert!(
            m.abs() < 0.001 && (v.sqrt() / 0.01 - 1.0).abs() < 0.06,
            "{m} {}",
            v.sqrt()
        );
        // The walk steps every 8 ticks at 400 Hz, every look at 50 Hz, and holds between.
        let mut rng = Rng::for_stream(1, 2);
        let mut imu = Imu::new(spec, &mut rng);
        let steps_at = |imu: &mut Imu, rng: &mut Rng, dt_s: f64, looks: usize| {
            (1..=looks)
                .filter(|_| {
                    let before = imu.gyro_bias_rad_s;
                    imu.update(DVec3::ZERO, DVec3::ZERO, dt_s, rng);
                    imu.gyro_bias_rad_s != before
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(steps_at(&mut imu, &mut rng, TICK_S, 24), [8, 16, 24]);
        assert_eq!(steps_at(&mut imu, &mut rng, 8.0 * TICK_S, 3), [1, 2, 3]);
        assert_eq!(steps_at(&mut imu, &mut rng, 4.0 * TICK_S, 4), [2, 4]);
        let mut rng = Rng::for_stream(1, 1);
        let mut imu = Imu::new(ImuSpec::bmi088(), &mut rng);
        let (g, a) = imu.update(DVec3::splat(100.0), DVec3::splat(-1000.0), TICK_S, &mut rng);
        assert_eq!(g, DVec3::splat(2000f64.to_radians()));
        assert_eq!(a, DVec3::splat(-24.0 * 9.80665));
    }

    #[test]
    fn fixes_come_at_their_rate_after_their_latency_with_their_error() {
        let spec = SensorSpec::gps().position;
        let mut rng = Rng::for_stream(2, 2);
        let mut s = PositionSensor::new(spec, &mut rng);
        let mut fixes = Vec::new();
        for tick in 0..400 * 600 {
            if let Some(f) = s.update(tick, DVec3::ZERO, DVec3::ZERO, &mut rng) {
                fixes.push((tick, f));
            }
        }
        // 5 Hz: one every 80 ticks, each 40 ticks (0.1 s) after it was taken.
        assert_eq!(fixes[0].0, 40);
        assert!(fixes.windows(2).all(|w| w[1].0 - w[0].0 == 80));
        assert_eq!(fixes[0].1.age_ticks, 40);
        let xs: Vec<f64> = fixes.iter().map(|f| f.1.position_m.x).collect();
        let (_, v) = mean_and_var(&xs);
        // 600 s is ten correlation times: the spread within a third of σ = 2.1 m.
        assert!((v.sqrt() / spec.noise_m - 1.0).abs() < 0.35, "{}", v.sqrt());
        // Correlated: neighbouring fixes 0.2 s apart differ by far less than σ.
        let steps: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
        let (_, dv) = mean_and_var(&steps);
        let expected = spec.noise_m * (2.0 * (1.0 - (-0.2f64 / 60.0).exp())).sqrt();
        assert!(
            (dv.sqrt() / expected - 1.0).abs() < 0.1,
            "{} {expected}",
            dv.sqrt()
        );
        let vs: Vec<f64> = fixes.iter().map(|f| f.1.vel_m_s.unwrap().y).collect();
        let (m, v) = mean_and_var(&vs);
        assert!(m.abs() < 0.005 && (v.sqrt() / 0.05 - 1.0).abs() < 0.05);
    }

    #[test]
    fn mocap_fixes_are_white_millimetres_without_velocity() {
        let spec = SensorSpec::mocap().position;
        let mut rng = Rng::for_stream(3, 2);
        let mut s = PositionSensor::new(spec, &mut rng);
        let zs: Vec<f64> = (0..40_000)
            .filter_map(|t| s.update(t, DVec3::new(1.0, 2.0, 3.0), DVec3::ZERO, &mut rng))
            .map(|f| {
                assert!(f.vel_m_s.is_none());
                f.position_m.z
            })
            .collect();
        assert_eq!(zs.len(), 10_000 - 1);
        let (m, v) = mean_and_var(&zs);
        assert!((m - 3.0).abs() < 5e-5 && (v.sqrt() / 0.001 - 1.0).abs() < 0.03);
    }

    #[test]
    fn baro_and_heading_read_at_their_rates_with_their_noise() {
        let mut rng = Rng::for_stream(4, 2);
        let mut b = Barometer::new(BaroSpec {
            drift_m_sqrt_s: 0.0,
            ..SensorSpec::gps().baro
        });
        let hs: Vec<f64> = (0..400 * 100)
            .filter_map(|t| b.update(t, 5.0, &mut rng))
            .collect();
        assert_eq!(hs.len(), 50 * 100);
        let (m, v) = mean_and_var(&hs);
        assert!((m - 5.0).abs() < 0.005 && (v.sqrt() / 0.1 - 1.0).abs() < 0.04);
        let mut h = HeadingSensor::new(SensorSpec::gps().heading);
        let ys: Vec<f64> = (0..400 * 100)
            .filter_map(|t| h.update(t, DQuat::from_rotation_z(3.1), &mut rng))
            .collect();
        assert_eq!(ys.len(), 1000);
        // Near ±π readings wrap; unwrapped about 3.1 they have σ = 2°.
        let unwrapped: Vec<f64> = ys
            .iter()
            .map(|y| {
                if *y < 0.0 {
                    y + 2.0 * core::f64::consts::PI
                } else {
                    *y
                }
            })
            .collect();
        let (m, v) = mean_and_var(&unwrapped);
        assert!((m - 3.1).abs() < 0.005 && (v.sqrt() / 2f64.to_radians() - 1.0).abs() < 0.08);
        assert!(
            Barometer::new(SensorSpec::mocap().baro)
                .update(0, 1.0, &mut rng)
                .is_none()
        );
    }

    #[test]
    fn the_slower_sensors_skipped_while_quiet_read_as_if_looked_at_every_tick() {
        // A UAV moving and turning, read every tick and every 2, 4 and 8 ticks (the control
        // rates below 400 Hz), by a suite that skips its slower sensors while none can be
        // due and by one that looks at them every time.
        for spec in [SensorSpec::gps(), SensorSpec::mocap()] {
            for every in [1, 2, 4, 8] {
                let mut gated = SensorSuite::new(&spec, 9.81, Rng::for_stream(5, 5));
                let mut always = gated.clone();
                let (mut fixes, mut baros, mut yaws) = (0, 0, 0);
                for tick in (3..4000).step_by(every) {
                    let t = tick as f64 * TICK_S;
                    let truth = Truth {
                        position_m: DVec3::new(t.sin(), 0.5 * t, 5.0 + 0.1 * t.cos()),
                        vel_in_world_m_s: DVec3::new(t.cos(), 0.5, -0.1 * t.sin()),
                        world_from_body: DQuat::from_rotation_z(0.3 * t),
                        rate_in_body_rad_s: DVec3::new(0.0, 0.0, 0.3),
                        battery_fraction: 1.0,
                        faults: 0,
                    };
                    always.quiet_until = 0;
                    let r = gated.update(tick, &truth);
                    assert_eq!(r, always.update(tick, &truth), "tick {tick} every {every}");
                    fixes += usize::from(r.fix.is_some());
                    baros += usize::from(r.baro_altitude_m.is_some());
                    yaws += usize::from(r.yaw_rad.is_some());
                }
                // Ten seconds at each sensor's rate, or at most one a look (less the first
                // look's and the fixes still within their latency at the end).
                let looks_hz = 1.0 / (every as f64 * TICK_S);
                let expect = |hz: f64| (hz.min(looks_hz) * 4000.0 * TICK_S).round() as i64;
                for (count, hz) in [
                    (fixes, spec.position.rate_hz),
                    (baros, spec.baro.rate_hz),
                    (yaws, spec.heading.rate_hz),
                ] {
                    assert!((count as i64 - expect(hz)).abs() <= 3, "{count} at {hz} Hz");
                }
            }
        }
    }

    #[test]
    fn the_suite_reads_specific_force_from_the_velocity_change() {
        let spec = SensorSpec {
            imu: ImuSpec {
                gyro_noise_density_rad_s_sqrt_hz: 0.0,
                gyro_bias_random_walk_rad_s_sqrt_s: 0.0,
                gyro_turn_on_bias_rad_s: 0.0,
                accel_noise_density_m_s2_sqrt_hz: 0.0,
                accel_bias_random_walk_m_s2_sqrt_s: 0.0,
                accel_turn_on_bias_m_s2: 0.0,
                ..ImuSpec::bmi088()
            },
            ..SensorSpec::mocap()
        };
        let mut suite = SensorSuite::new(&spec, 9.8, Rng::for_stream(1, 9));
        let at_rest = Truth::from(&crate::VehicleState::at_rest(DVec3::ZERO, 0.0));
        let r = suite.update(0, &at_rest);
        assert_eq!(r.accel_m_s2, DVec3::new(0.0, 0.0, 9.8));
        // Accelerating east at 2 m/s² (0.005 m/s more in one tick).
        let mut moving = at_rest;
        moving.vel_in_world_m_s = DVec3::new(0.005, 0.0, 0.0);
        let r = suite.update(1, &moving);
        assert!(
            (r.accel_m_s2 - DVec3::new(2.0, 0.0, 9.8)).length() < 1e-9,
            "{}",
            r.accel_m_s2
        );
    }
}
