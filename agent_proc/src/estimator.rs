//! The state estimator of the agent runtime: what the flight controller and the behaviour
//! see when the UAV's sensors are not `ideal`. Two small filters:
//!
//! - [`AttitudeFilter`]: a Mahony complementary filter (the Crazyflie's default) on the
//!   quaternion: the gyro integrated, corrected towards the accelerometer's "up" while the
//!   specific force is close to g, and towards the heading sensor's yaw; the same errors,
//!   integrated, estimate the gyro bias.
//! - [`AxisFilter`]: per world axis, a Kalman filter of position, velocity and accelerometer
//!   bias, predicted with the accelerometer rotated into the world, corrected by position
//!   fixes (against the estimate of the instant the fix describes: latency), their velocity,
//!   and on z the barometer.
//!
//! Body frame FLU, world ENU.

use crate::control::{Truth, VehicleState, euler_zyx};
use crate::sensors::{PositionFix, SensorReadings};
use glam::{DMat3, DQuat, DVec3};
use model::frames::wrap_pi;
use model::sensors::SensorSpec;
use std::collections::VecDeque;

/// The estimator's gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorParams {
    /// Attitude correction towards the accelerometer's up, 1/s.
    pub attitude_kp_per_s: f64,
    /// Gyro bias integration of the accelerometer's error, 1/s².
    pub gyro_bias_ki_per_s2: f64,
    /// Attitude correction towards the heading sensor's yaw, 1/s.
    pub heading_kp_per_s: f64,
    /// Gyro bias integration of the heading error, 1/s².
    pub heading_ki_per_s2: f64,
    /// The accelerometer corrects the attitude only while |specific force| is within this
    /// fraction of g: otherwise the UAV accelerates and "up" is not where it points.
    pub accel_gate: f64,
    /// Kalman process noise of the acceleration, m/s²/√Hz: the IMU's noise and, far larger,
    /// what an attitude error of a degree or two puts into the rotated specific force.
    pub accel_process_noise_m_s2_sqrt_hz: f64,
    /// Kalman process noise of the accelerometer bias, m/s²/√s.
    pub accel_bias_process_noise_m_s2_sqrt_s: f64,
    /// σ of the accelerometer bias at the start, m/s².
    pub initial_accel_bias_m_s2: f64,
    /// Power-on at rest before tick 0: the gyro bias starts as the mean reading over this
    /// long, s (the Crazyflie's sensor task does the same before it lets the UAV fly); 0
    /// starts it at zero. Against the BMI088's 1 °/s turn-on bias, a second leaves
    /// 0.014 °/s (its noise density over √1 s).
    pub rest_calibration_s: f64,
}

impl Default for EstimatorParams {
    /// Gains for the BMI088 presets: kp = 1/s and ki = 0.2/s² put the error's poles at 0.28
    /// and 0.72 /s (a slow pole near ki/kp is what a small ki costs: the Crazyflie's Mahony,
    /// kp 0.4, ki 0.001, leaves its bias to a calibration at rest instead), for the
    /// accelerometer's tilt and the heading's yaw alike: errors and biases are found within
    /// about 15 s.
    fn default() -> Self {
        Self {
            attitude_kp_per_s: 1.0,
            gyro_bias_ki_per_s2: 0.2,
            heading_kp_per_s: 1.0,
            heading_ki_per_s2: 0.2,
            accel_gate: 0.15,
            accel_process_noise_m_s2_sqrt_hz: 0.3,
            accel_bias_process_noise_m_s2_sqrt_s: 0.01,
            initial_accel_bias_m_s2: 0.3,
            rest_calibration_s: 1.0,
        }
    }
}

/// Mahony complementary filter of the attitude and the gyro bias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeFilter {
    /// The estimate, `world_from_body`.
    pub world_from_body: DQuat,
    /// The gyro bias estimate, rad/s.
    pub gyro_bias_rad_s: DVec3,
    /// Ticks since the last heading reading (the reading's weight).
    since_heading_s: f64,
}

impl AttitudeFilter {
    /// Starting at `world_from_body`, no bias.
    pub fn new(world_from_body: DQuat) -> Self {
        Self {
            world_from_body,
            gyro_bias_rad_s: DVec3::ZERO,
            since_heading_s: 0.0,
        }
    }

    /// Back to `world_from_body`, no bias.
    pub fn reset(&mut self, world_from_body: DQuat) {
        *self = Self::new(world_from_body);
    }

    /// One step of `dt_s`: the body rate estimate (gyro less bias).
    #[inline]
    pub fn update(
        &mut self,
        p: &EstimatorParams,
        gyro_rad_s: DVec3,
        accel_m_s2: DVec3,
        yaw_rad: Option<f64>,
        gravity_m_s2: f64,
        dt_s: f64,
    ) -> DVec3 {
        let body_from_world = self.world_from_body.inverse();
        let up_est = body_from_world * DVec3::Z;
        // e = measured × estimated: the body rate that turns the estimate towards the
        // measurement.
        let mut correction = DVec3::ZERO;
        let mut bias_rate = DVec3::ZERO;
        let f = accel_m_s2.length();
        if gravity_m_s2 > 0.0 && (f / gravity_m_s2 - 1.0).abs() < p.accel_gate {
            let e = (accel_m_s2 / f).cross(up_est);
            correction += e * p.attitude_kp_per_s;
            bias_rate -= e * p.gyro_bias_ki_per_s2;
        }
        self.since_heading_s += dt_s;
        if let Some(yaw) = yaw_rad {
            let e = self.heading_error(yaw, up_est, dt_s);
            correction += e * p.heading_kp_per_s;
            bias_rate -= e * p.heading_ki_per_s2;
        }
        self.gyro_bias_rad_s += bias_rate * dt_s;
        let rate = gyro_rad_s - self.gyro_bias_rad_s;
        let turn = (rate + correction) * dt_s;
        if turn.length_squared() > 0.0 {
            self.world_from_body = (self.world_from_body * rotation_by(turn)).normalize();
        }
        rate
    }

    /// The body rate that turns the estimate's yaw towards a heading reading `yaw_rad`,
    /// about the estimated up `up_est`, weighted by the time the reading stands for. Out of
    /// line: a reading comes every few ticks.
    #[inline(never)]
    fn heading_error(&mut self, yaw_rad: f64, up_est: DVec3, dt_s: f64) -> DVec3 {
        let (yaw_est, _, _) = self.world_from_body.to_euler(glam::EulerRot::ZYX);
        // A reading stands for the time since the one before: its weight.
        let weight = self.since_heading_s / dt_s;
        self.since_heading_s = 0.0;
        up_est * wrap_pi(yaw_rad - yaw_est) * weight
    }
}

/// Below this square of a step's turn, rad², [`rotation_by`] takes its half angle's sine
/// and cosine from their series (0.25 rad: 100 rad/s at 400 Hz; the first term left out is
/// below 1e-19 of the result).
const SERIES_TURN_RAD2: f64 = 0.0625;

/// The rotation by `turn` (its axis, by its length in rad). A tick's turn is small: the
/// series of its half angle's sine and cosine need no square root, no division and no call
/// into libm, whose code an agent woken after a hundred others meets cold (counted by the
/// time-stamp counter in such a swarm: about 540 cycles a tick for `from_axis_angle` and
/// the normalisation).
#[inline]
fn rotation_by(turn: DVec3) -> DQuat {
    let angle2 = turn.length_squared();
    if angle2 >= SERIES_TURN_RAD2 {
        let angle = angle2.sqrt();
        return DQuat::from_axis_angle(turn / angle, angle);
    }
    // h² = (θ/2)²: sin(θ/2) / θ = (1 − h²/3! + h⁴/5! − … − h¹⁰/11!) / 2 and
    // cos(θ/2) = 1 − h²/2! + h⁴/4! − … − h¹⁰/10!, by Horner.
    let h2 = 0.25 * angle2;
    let sin_over_angle = 0.5
        * (1.0
            - h2 / 6.0
                * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0 * (1.0 - h2 / 72.0 * (1.0 - h2 / 110.0)))));
    let cos = 1.0
        - h2 / 2.0 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0 * (1.0 - h2 / 56.0 * (1.0 - h2 / 90.0))));
    let axis = turn * sin_over_angle;
    DQuat::from_xyzw(axis.x, axis.y, axis.z, cos)
}

/// A Kalman filter of one world axis: position (m), velocity (m/s) and accelerometer bias
/// (m/s²).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisFilter {
    /// State: position, velocity, bias.
    pub x: DVec3,
    /// Covariance.
    pub p: DMat3,
}

impl AxisFilter {
    /// At `position_m` at rest, with the σ of each state.
    pub fn new(position_m: f64, sigma: DVec3) -> Self {
        Self {
            x: DVec3::new(position_m, 0.0, 0.0),
            p: DMat3::from_diagonal(sigma * sigma),
        }
    }

    /// Back to `position_m` at rest.
    pub fn reset(&mut self, position_m: f64, sigma: DVec3) {
        *self = Self::new(position_m, sigma);
    }

    /// Predicts `dt_s` ahead with the measured acceleration `accel_m_s2` (bias included),
    /// process noise densities `q_accel` (m/s²/√Hz) and `q_bias` (m/s²/√s).
    #[inline]
    pub fn predict(&mut self, accel_m_s2: f64, dt_s: f64, q_accel: f64, q_bias: f64) {
        let a = accel_m_s2 - self.x.z;
        self.x.x += self.x.y * dt_s + 0.5 * a * dt_s * dt_s;
        self.x.y += a * dt_s;
        // Columns: d/dp, d/dv, d/db.
        let f = DMat3::from_cols(
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(dt_s, 1.0, 0.0),
            DVec3::new(-0.5 * dt_s * dt_s, -dt_s, 1.0),
        );
        let qa = q_accel * q_accel;
        let (dt2, dt3) = (dt_s * dt_s, dt_s * dt_s * dt_s);
        let q = DMat3::from_cols(
            DVec3::new(qa * dt3 / 3.0, qa * dt2 / 2.0, 0.0),
            DVec3::new(qa * dt2 / 2.0, qa * dt_s, 0.0),
            DVec3::new(0.0, 0.0, q_bias * q_bias * dt_s),
        );
        self.p = f * self.p * f.transpose() + q;
    }

    /// Corrects state `i` (0 position, 1 velocity) with a measurement `z` of variance `r`
    /// that describes the instant `then` (the estimate of then, position and velocity, for a
    /// measurement that arrives late; `None` for one of now): the innovation is taken
    /// against that estimate, the correction applied now.
    pub fn correct(&mut self, i: usize, z: f64, r: f64, then: Option<(f64, f64)>) {
        let then = match then {
            Some((p, v)) => [p, v][i.min(1)],
            None => self.x[i],
        };
        let innovation = z - then;
        let col = self.p.col(i);
        let s = col[i] + r;
        if s <= 0.0 {
            return;
        }
        let k = col / s;
        self.x += k * innovation;
        self.p -= DMat3::from_cols(k * col.x, k * col.y, k * col.z);
    }
}

/// One past estimate of the three axes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Past {
    /// When, s since the start.
    t_s: f64,
    position_m: DVec3,
    vel_m_s: DVec3,
}

/// The estimates of the last ticks, for fixes that arrive late: one ring for the three axes
/// (a line of memory a step, where a ring per axis touched three).
#[derive(Debug, Clone, PartialEq)]
struct History {
    /// Time since the start, s: the sum of every step predicted.
    t_s: f64,
    /// Newest first: one entry a step, whatever the step's length (one tick at 400 Hz,
    /// several below).
    past: VecDeque<Past>,
    depth: usize,
}

impl History {
    /// Keeps `depth` ticks.
    fn new(depth: usize) -> Self {
        Self {
            t_s: 0.0,
            past: VecDeque::with_capacity(depth.max(1) + 1),
            depth,
        }
    }

    /// Before a step of `dt_s` from the estimate `position_m`, `vel_m_s`: that estimate
    /// joins the past.
    #[inline]
    fn push(&mut self, position_m: DVec3, vel_m_s: DVec3, dt_s: f64) {
        self.past.push_front(Past {
            t_s: self.t_s,
            position_m,
            vel_m_s,
        });
        self.past.truncate(self.depth.max(1));
        self.t_s += dt_s;
    }

    /// The estimate of the instant `age_ticks` ago: the newest at or before it, else the
    /// oldest kept; `None` for now.
    fn at(&self, age_ticks: u64) -> Option<&Past> {
        if age_ticks == 0 {
            return None;
        }
        let then_s = self.t_s - age_ticks as f64 * model::TICK_S;
        // Half a tick of slack: the times are sums of steps, not exact.
        self.past
            .iter()
            .find(|past| past.t_s <= then_s + 0.5 * model::TICK_S)
            .or(self.past.back())
    }
}

/// The estimator: attitude, then the three axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimator {
    /// Gains.
    pub params: EstimatorParams,
    /// The attitude and gyro bias.
    pub attitude: AttitudeFilter,
    /// x, y, z.
    pub axes: [AxisFilter; 3],
    history: History,
    /// Variances of a fix's position (x, y, z) and velocity components, and of a baro reading.
    r_position: DVec3,
    r_velocity: f64,
    r_baro: f64,
    gravity_m_s2: f64,
    /// The estimate's σ of position at the start, m.
    start_sigma: DVec3,
}

impl Estimator {
    /// An estimator for `spec`'s sensors that starts at `start` (where the UAV was put).
    pub fn new(
        spec: &SensorSpec,
        params: EstimatorParams,
        gravity_m_s2: f64,
        start: &VehicleState,
    ) -> Self {
        let pos = &spec.position;
        // The fix's error is taken as white with its σ (its correlation is not modelled: the
        // filter then trusts a fix a little more than it should); a floor keeps a perfect
        // sensor from making the filter singular.
        let floor = 1e-4;
        let depth = model::ticks_in(pos.latency_s) as usize;
        // A barometer's offset walks: its variance over a minute joins its noise.
        let baro_var = spec.baro.noise_m.powi(2) + spec.baro.drift_m_sqrt_s.powi(2) * 60.0;
        let start_sigma = DVec3::new(1.0, 1.0, 1.0);
        let axes = [0, 1, 2].map(|i| {
            AxisFilter::new(
                start.position_m[i],
                DVec3::new(start_sigma[i], 0.5, params.initial_accel_bias_m_s2),
            )
        });
        Self {
            params,
            attitude: AttitudeFilter::new(start.world_from_body),
            axes,
            history: History::new(depth),
            r_position: DVec3::new(
                pos.noise_m.max(floor).powi(2),
                pos.noise_m.max(floor).powi(2),
                pos.vertical_noise_m.max(floor).powi(2),
            ),
            r_velocity: pos.velocity_noise_m_s.max(floor).powi(2),
            r_baro: baro_var.max(floor * floor),
            gravity_m_s2,
            start_sigma,
        }
    }

    /// The three axes' position and velocity estimates.
    #[inline]
    fn position_and_velocity(&self) -> (DVec3, DVec3) {
        let [x, y, z] = &self.axes;
        (
            DVec3::new(x.x.x, y.x.x, z.x.x),
            DVec3::new(x.x.y, y.x.y, z.x.y),
        )
    }

    /// Corrects the three axes with a position fix (and its velocity), against the estimate
    /// of the instant it describes. Out of line, as a fix comes every few ticks.
    #[inline(never)]
    fn correct_with_fix(&mut self, fix: &PositionFix) {
        let then = self.history.at(fix.age_ticks);
        for (i, axis) in self.axes.iter_mut().enumerate() {
            let then = then.map(|past| (past.position_m[i], past.vel_m_s[i]));
            axis.correct(0, fix.position_m[i], self.r_position[i], then);
            if let Some(v) = fix.vel_m_s {
                axis.correct(1, v[i], self.r_velocity, then);
            }
        }
    }

    /// Corrects the height with a barometer reading, m. Out of line, as the fix.
    #[inline(never)]
    fn correct_with_baro(&mut self, altitude_m: f64) {
        self.axes[2].correct(0, altitude_m, self.r_baro, None);
    }

    /// Takes `bias_rad_s`, found at rest before the flight, as the gyro bias.
    pub fn calibrate_gyro(&mut self, bias_rad_s: DVec3) {
        self.attitude.gyro_bias_rad_s = bias_rad_s;
    }

    /// Back to `start`, biases forgotten.
    pub fn reset(&mut self, start: &VehicleState) {
        self.attitude.reset(start.world_from_body);
        let b = self.params.initial_accel_bias_m_s2;
        for (i, axis) in self.axes.iter_mut().enumerate() {
            axis.reset(start.position_m[i], DVec3::new(self.start_sigma[i], 0.5, b));
        }
        self.history = History::new(self.history.depth);
    }

    /// One tick of `dt_s` with `readings`: the estimated state (battery and faults come from
    /// `monitors`, which a UAV's power board measures directly).
    #[inline]
    pub fn update(
        &mut self,
        readings: &SensorReadings,
        dt_s: f64,
        monitors: &Truth,
    ) -> VehicleState {
        let p = self.params;
        let rate = self.attitude.update(
            &p,
            readings.gyro_rad_s,
            readings.accel_m_s2,
            readings.yaw_rad,
            self.gravity_m_s2,
            dt_s,
        );
        let accel_world = self.attitude.world_from_body * readings.accel_m_s2
            - DVec3::new(0.0, 0.0, self.gravity_m_s2);
        let (position, velocity) = self.position_and_velocity();
        self.history.push(position, velocity, dt_s);
        for (i, axis) in self.axes.iter_mut().enumerate() {
            axis.predict(
                accel_world[i],
                dt_s,
                p.accel_process_noise_m_s2_sqrt_hz,
                p.accel_bias_process_noise_m_s2_sqrt_s,
            );
        }
        if let Some(fix) = &readings.fix {
            self.correct_with_fix(fix);
        }
        if let Some(h) = readings.baro_altitude_m {
            self.correct_with_baro(h);
        }
        let (position, velocity) = self.position_and_velocity();
        let world_from_body = self.attitude.world_from_body;
        let (yaw_rad, pitch_rad, roll_rad) = euler_zyx(world_from_body);
        VehicleState {
            position_m: position,
            vel_in_world_m_s: velocity,
            world_from_body,
            rate_in_body_rad_s: rate,
            roll_rad,
            pitch_rad,
            yaw_rad,
            battery_fraction: monitors.battery_fraction,
            faults: monitors.faults,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = model::TICK_S;
    const G: f64 = 9.80665;

    /// Exact readings of a UAV at rest at `position_m`, level, facing `yaw`, plus `gyro_bias`.
    fn at_rest(tick: u64, position_m: DVec3, yaw: f64, gyro_bias: DVec3) -> SensorReadings {
        SensorReadings {
            gyro_rad_s: gyro_bias,
            accel_m_s2: DVec3::new(0.0, 0.0, G),
            fix: tick.is_multiple_of(4).then_some(PositionFix {
                position_m,
                vel_m_s: None,
                age_ticks: 0,
            }),
            baro_altitude_m: None,
            yaw_rad: tick.is_multiple_of(4).then_some(yaw),
        }
    }

    fn estimator(start: &VehicleState) -> Estimator {
        Estimator::new(&SensorSpec::mocap(), EstimatorParams::default(), G, start)
    }

    #[test]
    fn a_turn_is_the_rotation_by_its_axis_and_angle() {
        let mut rng = model::rng::Rng::for_stream(3, 3);
        // Every magnitude from a gyro's noise to beyond the series' limit, every direction.
        for i in 0..20_000 {
            let angle = 10f64.powf(-9.0 + 9.5 * (i as f64 / 20_000.0));
            let axis = DVec3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
            let turn = axis * angle;
            let exact = DQuat::from_axis_angle(axis, angle);
            let q = rotation_by(turn);
            let error = (q - exact).length();
            // Within the series a rounding of the result; beyond it, of the axis' division.
            let bound = if angle < 0.25 { 3e-16 } else { 1e-15 };
            assert!(error < bound, "{turn}: {q} against {exact}: {error}");
            assert!((q.length() - 1.0).abs() < 1e-15);
        }
        assert_eq!(rotation_by(DVec3::new(1e-300, 0.0, 0.0)).w, 1.0);
    }

    #[test]
    fn it_converges_from_a_wrong_start() {
        let truth = DVec3::new(1.0, 2.0, 0.5);
        // Half a metre off, tilted 10°, facing 20° off.
        let wrong = VehicleState::new(
            truth + DVec3::new(0.5, -0.3, 0.2),
            DVec3::ZERO,
            DQuat::from_rotation_z(0.35) * DQuat::from_rotation_x(10f64.to_radians()),
            DVec3::ZERO,
        );
        let mut e = estimator(&wrong);
        let mut s = wrong;
        for tick in 0..400 * 20 {
            s = e.update(
                &at_rest(tick, truth, 0.0, DVec3::ZERO),
                DT,
                &(&wrong).into(),
            );
        }
        assert!((s.position_m - truth).length() < 0.005, "{}", s.position_m);
        assert!(
            s.vel_in_world_m_s.length() < 0.005,
            "{}",
            s.vel_in_world_m_s
        );
        assert!(
            s.roll_rad.abs() < 0.2f64.to_radians(),
            "roll {}",
            s.roll_rad.to_degrees()
        );
        assert!(s.pitch_rad.abs() < 0.2f64.to_radians());
        assert!(
            s.yaw_rad.abs() < 0.2f64.to_radians(),
            "yaw {}",
            s.yaw_rad.to_degrees()
        );
    }

    #[test]
    fn it_tracks_a_step_in_position() {
        let start = VehicleState::at_rest(DVec3::ZERO, 0.0);
        let mut e = estimator(&start);
        for tick in 0..400 * 5 {
            e.update(
                &at_rest(tick, DVec3::ZERO, 0.0, DVec3::ZERO),
                DT,
                &(&start).into(),
            );
        }
        // The fixes jump 1 m east (as a mocap does when a marker is swapped): the estimate
        // follows within a second, without overshooting far.
        let step = DVec3::new(1.0, 0.0, 0.0);
        let mut at_1s = DVec3::ZERO;
        let mut max_x: f64 = 0.0;
        for tick in 0..400 * 3 {
            let s = e.update(&at_rest(tick, step, 0.0, DVec3::ZERO), DT, &(&start).into());
            max_x = max_x.max(s.position_m.x);
            if tick == 399 {
                at_1s = s.position_m;
            }
        }
        assert!((at_1s.x - 1.0).abs() < 0.05, "{at_1s}");
        assert!(max_x < 1.3, "overshoot to {max_x}");
    }

    #[test]
    fn it_estimates_the_gyro_bias() {
        let start = VehicleState::at_rest(DVec3::ZERO, 0.0);
        let mut e = estimator(&start);
        let bias = DVec3::new(0.02, -0.015, 0.01);
        let mut s = start;
        for tick in 0..400 * 60 {
            s = e.update(&at_rest(tick, DVec3::ZERO, 0.0, bias), DT, &(&start).into());
        }
        let found = e.attitude.gyro_bias_rad_s;
        assert!(
            (found - bias).length() < 0.1 * bias.length(),
            "{found} vs {bias}"
        );
        // And the attitude did not drift away with it.
        assert!(s.roll_rad.abs() < 0.5f64.to_radians() && s.yaw_rad.abs() < 0.5f64.to_radians());
        assert!(s.rate_in_body_rad_s.length() < 0.1 * bias.length());
    }

    #[test]
    fn it_estimates_an_accelerometer_bias_from_the_fixes() {
        let start = VehicleState::at_rest(DVec3::ZERO, 0.0);
        let mut e = estimator(&start);
        let readings = |tick| {
            let mut r = at_rest(tick, DVec3::ZERO, 0.0, DVec3::ZERO);
            r.accel_m_s2.z += 0.2;
            r
        };
        let mut s = start;
        for tick in 0..400 * 30 {
            s = e.update(&readings(tick), DT, &(&start).into());
        }
        assert!((e.axes[2].x.z - 0.2).abs() < 0.02, "{}", e.axes[2].x.z);
        assert!(s.position_m.z.abs() < 0.002 && s.vel_in_world_m_s.z.abs() < 0.005);
    }

    #[test]
    fn a_late_fix_is_compared_with_the_estimate_of_its_instant() {
        let mut f = AxisFilter::new(0.0, DVec3::new(1.0, 1.0, 0.1));
        let mut history = History::new(40);
        // Moving at 1 m/s for 0.1 s: the estimate is at 0.1 m.
        f.x.y = 1.0;
        f.p = DMat3::from_diagonal(DVec3::new(1e-4, 1e-6, 1e-8));
        for _ in 0..40 {
            history.push(DVec3::new(f.x.x, 0.0, 0.0), DVec3::new(f.x.y, 0.0, 0.0), DT);
            f.predict(0.0, DT, 0.0, 0.0);
        }
        assert!((f.x.x - 0.1).abs() < 1e-9);
        // The ring holds 40 ticks: 40 ticks ago is its oldest, the start; 10 ticks ago,
        // 0.075 m; older than it keeps, its oldest; now, nothing.
        let then = |age| history.at(age).map(|p| (p.position_m.x, p.vel_m_s.x));
        assert_eq!(then(40).map(|(p, _)| p), Some(0.0));
        assert!((then(10).map_or(0.0, |(p, _)| p) - 0.075).abs() < 1e-9);
        assert_eq!(then(400), then(40));
        assert_eq!(then(0), None);
        // A fix of 0 m, 40 ticks old, agrees with the estimate of then: nothing changes.
        let before = f.x;
        f.correct(0, 0.0, 1e-4, then(40));
        assert!((f.x - before).length() < 1e-9, "{}", f.x);
        // Taken as fresh, it would have pulled the estimate back.
        f.correct(0, 0.0, 1e-4, None);
        assert!(f.x.x < 0.09);
    }
}
