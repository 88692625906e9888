//! The cascade flying the world's own plant (rapier, motor lag), without processes, at every
//! control rate a mission may choose (`controlRate`: the controller runs every 1, 2, 4 or 8
//! physics ticks and its motor commands are held in between, as the world holds them).

use super::*;
use glam::DVec3;
use model::TICK_S;
use model::airframe::Airframe;
use world_proc::physics::{Geometry, Physics, PhysicsParams};

/// Physics ticks between two controller updates: 400, 200, 100 and 50 Hz.
const PERIODS: [usize; 4] = [1, 2, 4, 8];

struct Flight {
    physics: Physics,
    controller: FlightController,
    slot: usize,
    /// Physics ticks per controller update.
    period: usize,
}

impl Flight {
    /// A UAV hovering at `altitude_m` (already spun up and settled there), controlled every
    /// `period` physics ticks.
    fn hovering(airframe: Airframe, altitude_m: f64, period: usize) -> Self {
        let mut physics = Physics::new(PhysicsParams::default(), &Geometry::default());
        let slot = physics.add_uav(airframe, [0.0, 0.0, 0.0], 0.0);
        let controller = FlightController::new(ControllerParams::default(), airframe, 9.80665);
        let mut flight = Self {
            physics,
            controller,
            slot,
            period,
        };
        let hold = Setpoint::GroundSpeedAndAltitude {
            vx_m_s: 0.0,
            vy_m_s: 0.0,
            altitude_m,
        };
        flight.fly(&hold, 8.0);
        flight
    }

    fn state(&self) -> VehicleState {
        let s = self.physics.uav_state(self.slot).unwrap();
        VehicleState::new(
            s.position_m,
            s.vel_in_world_m_s,
            s.world_from_body,
            s.rate_in_body_rad_s,
        )
    }

    /// Seconds between two controller updates.
    fn dt_s(&self) -> f64 {
        self.period as f64 * TICK_S
    }

    /// Controller updates in `seconds`.
    fn steps_in(&self, seconds: f64) -> usize {
        (seconds / self.dt_s()) as usize
    }

    /// One controller update, its motor commands held for `period` physics ticks.
    fn step(&mut self, setpoint: &Setpoint) -> ControlOutput {
        let out = self.controller.update(&self.state(), setpoint, self.dt_s());
        self.physics
            .set_command(self.slot, out.motors.map(|m| m as f32));
        for _ in 0..self.period {
            self.physics.step();
        }
        out
    }

    fn fly(&mut self, setpoint: &Setpoint, seconds: f64) {
        for _ in 0..self.steps_in(seconds) {
            self.step(setpoint);
        }
    }

    /// Seconds until `done` holds, flying `setpoint`; `None` within `limit_s`.
    fn time_until(
        &mut self,
        setpoint: &Setpoint,
        limit_s: f64,
        done: impl Fn(&VehicleState) -> bool,
    ) -> Option<f64> {
        for i in 0..self.steps_in(limit_s) {
            if done(&self.state()) {
                return Some(i as f64 * self.dt_s());
            }
            self.step(setpoint);
        }
        None
    }
}

/// Both airframes at every control period.
fn every_rate() -> impl Iterator<Item = (Airframe, usize)> {
    [Airframe::crazyflie(), Airframe::iris()]
        .into_iter()
        .flat_map(|a| PERIODS.map(|p| (a, p)))
}

#[test]
fn takes_off_and_hover_holds_altitude_within_centimetres() {
    for (airframe, period) in every_rate() {
        let mut f = Flight::hovering(airframe, 1.5, period);
        let hold = Setpoint::GroundSpeedAndAltitude {
            vx_m_s: 0.0,
            vy_m_s: 0.0,
            altitude_m: 1.5,
        };
        let mut worst: f64 = 0.0;
        for _ in 0..f.steps_in(5.0) {
            f.step(&hold);
            worst = worst.max((f.state().position_m.z - 1.5).abs());
        }
        assert!(worst < 0.01, "altitude error {worst} m at period {period}");
        assert!(f.state().vel_in_world_m_s.length() < 0.01);
    }
}

#[test]
fn attitude_step_reaches_63_percent_in_a_tenth_to_three_tenths_of_a_second() {
    for (airframe, period) in every_rate() {
        let mut f = Flight::hovering(airframe, 5.0, period);
        let hover = airframe.weight_n(9.80665) / airframe.max_total_thrust_n();
        let target = 10f64.to_radians();
        let step = Setpoint::Attitude {
            roll_rad: target,
            pitch_rad: 0.0,
            yaw_rad: f.state().yaw_rad,
            thrust: hover,
        };
        let t = f
            .time_until(&step, 1.0, |s| s.roll_rad >= 0.63 * target)
            .expect("roll never reached 63 %");
        assert!(
            (0.1..=0.3).contains(&t),
            "63 % after {t} s at period {period}"
        );
        f.fly(&step, 1.0);
        assert!((f.state().roll_rad - target).abs() < 0.5f64.to_radians());
    }
}

#[test]
fn velocity_step_settles_within_a_second_and_a_half_with_tilt_limited() {
    for (airframe, period) in every_rate() {
        let mut f = Flight::hovering(airframe, 5.0, period);
        let step = Setpoint::GroundSpeedAndAltitude {
            vx_m_s: 2.0,
            vy_m_s: 0.0,
            altitude_m: 5.0,
        };
        let max_tilt = AttitudeParams::default().max_tilt_rad;
        let mut settled_at = None;
        let mut worst_tilt: f64 = 0.0;
        for i in 0..f.steps_in(4.0) {
            f.step(&step);
            let s = f.state();
            worst_tilt = worst_tilt.max(s.pitch_rad.abs()).max(s.roll_rad.abs());
            let within = (s.vel_in_yaw_frame_m_s().x - 2.0).abs() < 0.1;
            match (within, settled_at) {
                (true, None) => settled_at = Some(i as f64 * f.dt_s()),
                (false, Some(_)) => settled_at = None,
                _ => {}
            }
        }
        let t = settled_at.expect("never settled");
        assert!(
            (0.5..=1.5).contains(&t),
            "settled within 5 % after {t} s at period {period}"
        );
        assert!(
            worst_tilt <= max_tilt + 1f64.to_radians(),
            "tilt {}°",
            worst_tilt.to_degrees()
        );
        assert!((f.state().position_m.z - 5.0).abs() < 0.1);
    }
}

#[test]
fn heading_change_turns_without_drifting() {
    for period in PERIODS {
        let mut f = Flight::hovering(Airframe::crazyflie(), 2.0, period);
        let start = f.state().position_m;
        let yaw_sp = f.state().yaw_rad + 90f64.to_radians();
        let turn = Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: 0.0,
            vy_m_s: 0.0,
            altitude_m: 2.0,
            yaw_rad: yaw_sp,
        };
        f.fly(&turn, 4.0);
        let s = f.state();
        assert!(model::frames::wrap_pi(s.yaw_rad - yaw_sp).abs() < 1f64.to_radians());
        let drift = (s.position_m - start).truncate().length();
        assert!(
            drift < 0.05,
            "drifted {drift} m while turning at period {period}"
        );
        assert!((s.position_m.z - 2.0).abs() < 0.02);
    }
}

#[test]
fn body_frame_speeds_follow_the_heading() {
    for period in PERIODS {
        let mut f = Flight::hovering(Airframe::crazyflie(), 2.0, period);
        let yaw = f.state().yaw_rad;
        let forward = Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: 1.0,
            vy_m_s: 0.0,
            altitude_m: 2.0,
            yaw_rad: yaw,
        };
        f.fly(&forward, 3.0);
        let v = f.state().vel_in_world_m_s;
        let expected = DVec3::new(yaw.cos(), yaw.sin(), 0.0);
        assert!((v - expected).length() < 0.05, "{v} at period {period}");
    }
}

#[test]
fn vertical_speed_mode_climbs_at_the_asked_rate() {
    for period in PERIODS {
        let mut f = Flight::hovering(Airframe::iris(), 2.0, period);
        let climb = Setpoint::GroundSpeedAndVertSpeed {
            vx_m_s: 0.0,
            vy_m_s: 0.0,
            vz_m_s: 0.5,
        };
        f.fly(&climb, 3.0);
        assert!(
            (f.state().vel_in_world_m_s.z - 0.5).abs() < 0.02,
            "at period {period}"
        );
    }
}

#[test]
fn manual_mode_goes_straight_to_the_mixer() {
    let airframe = Airframe::crazyflie();
    let mut controller = FlightController::new(ControllerParams::default(), airframe, 9.80665);
    let state = VehicleState::at_rest(DVec3::new(0.0, 0.0, 1.0), 0.0);
    let out = controller.update(
        &state,
        &Setpoint::Manual {
            throttle: 0.5,
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
        },
        TICK_S,
    );
    assert_eq!(out.motors, [0.5; 4]);
    let out = controller.update(
        &state,
        &Setpoint::Manual {
            throttle: 0.5,
            roll: 1.0,
            pitch: 0.0,
            yaw: 0.0,
        },
        TICK_S,
    );
    // Rolling right: the left motors (1, 2) push harder.
    assert!(out.motors[1] > 0.5 && out.motors[2] > 0.5 && out.motors[0] < 0.5);
}

#[test]
fn outputs_stay_in_range_under_absurd_setpoints() {
    for period in PERIODS {
        let mut f = Flight::hovering(Airframe::crazyflie(), 3.0, period);
        let absurd = Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: 1e6,
            vy_m_s: -1e6,
            altitude_m: 1e6,
            yaw_rad: 1e3,
        };
        let max_tilt = AttitudeParams::default().max_tilt_rad;
        for _ in 0..f.steps_in(1.0) {
            let out = f.step(&absurd);
            assert!(out.motors.iter().all(|m| (0.0..=1.0).contains(m)));
            let s = f.state();
            assert!(
                s.roll_rad.abs().max(s.pitch_rad.abs()) <= max_tilt + 2f64.to_radians(),
                "at period {period}"
            );
        }
    }
}
