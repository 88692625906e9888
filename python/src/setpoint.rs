//! One setpoint class per control mode, the units in the argument names, checked when made:
//! what `step` returns.

use agent_proc::Setpoint;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// Refuses a value that is not finite or lies outside `low..=high`, naming it.
fn check(name: &str, value: f64, low: f64, high: f64) -> PyResult<f64> {
    if value.is_finite() && (low..=high).contains(&value) {
        Ok(value)
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: expected a number from {low} to {high}, found {value}"
        )))
    }
}

/// The largest speed a setpoint may ask for, m/s, and the highest altitude, m: far beyond
/// any airframe, they only keep the controller's arithmetic finite.
const MAX_SPEED_M_S: f64 = 1e3;
const MAX_ALTITUDE_M: f64 = 1e6;
/// Angles, rad: a few turns either way.
const MAX_ANGLE_RAD: f64 = 100.0;

/// Straight to the mixer: throttle 0..1 of full thrust; roll, pitch, yaw -1..1 of the
/// manual torque authority.
#[pyclass(frozen, module = "uavsim", eq)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manual {
    /// Collective, 0..1.
    #[pyo3(get)]
    throttle: f64,
    /// Roll torque, -1..1 (positive rolls right).
    #[pyo3(get)]
    roll: f64,
    /// Pitch torque, -1..1 (positive pitches nose down).
    #[pyo3(get)]
    pitch: f64,
    /// Yaw torque, -1..1 (positive yaws left).
    #[pyo3(get)]
    yaw: f64,
}

#[pymethods]
impl Manual {
    #[new]
    #[pyo3(signature = (throttle, roll=0.0, pitch=0.0, yaw=0.0))]
    fn new(throttle: f64, roll: f64, pitch: f64, yaw: f64) -> PyResult<Self> {
        Ok(Self {
            throttle: check("throttle", throttle, 0.0, 1.0)?,
            roll: check("roll", roll, -1.0, 1.0)?,
            pitch: check("pitch", pitch, -1.0, 1.0)?,
            yaw: check("yaw", yaw, -1.0, 1.0)?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Manual(throttle={}, roll={}, pitch={}, yaw={})",
            self.throttle, self.roll, self.pitch, self.yaw
        )
    }
}

/// Angles and collective (the paper's `UavAgent`).
#[pyclass(frozen, module = "uavsim", eq)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// Roll, rad (positive lowers the right side).
    #[pyo3(get)]
    roll_rad: f64,
    /// Pitch, rad (positive lowers the nose).
    #[pyo3(get)]
    pitch_rad: f64,
    /// Yaw, rad counter-clockwise from east.
    #[pyo3(get)]
    yaw_rad: f64,
    /// Collective thrust, 0..1 of full thrust.
    #[pyo3(get)]
    thrust: f64,
}

#[pymethods]
impl Attitude {
    #[new]
    fn new(roll_rad: f64, pitch_rad: f64, yaw_rad: f64, thrust: f64) -> PyResult<Self> {
        let tilt = std::f64::consts::FRAC_PI_2;
        Ok(Self {
            roll_rad: check("roll_rad", roll_rad, -tilt, tilt)?,
            pitch_rad: check("pitch_rad", pitch_rad, -tilt, tilt)?,
            yaw_rad: check("yaw_rad", yaw_rad, -MAX_ANGLE_RAD, MAX_ANGLE_RAD)?,
            thrust: check("thrust", thrust, 0.0, 1.0)?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Attitude(roll_rad={}, pitch_rad={}, yaw_rad={}, thrust={})",
            self.roll_rad, self.pitch_rad, self.yaw_rad, self.thrust
        )
    }
}

/// Horizontal speed (x forward along the heading, y left) and climb rate; the heading is
/// held where the mode began.
#[pyclass(frozen, module = "uavsim", eq)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundSpeedAndVertSpeed {
    /// Forward speed, m/s.
    #[pyo3(get)]
    vx_m_s: f64,
    /// Leftward speed, m/s.
    #[pyo3(get)]
    vy_m_s: f64,
    /// Climb rate, m/s.
    #[pyo3(get)]
    vz_m_s: f64,
}

#[pymethods]
impl GroundSpeedAndVertSpeed {
    #[new]
    #[pyo3(signature = (vx_m_s=0.0, vy_m_s=0.0, vz_m_s=0.0))]
    fn new(vx_m_s: f64, vy_m_s: f64, vz_m_s: f64) -> PyResult<Self> {
        Ok(Self {
            vx_m_s: check("vx_m_s", vx_m_s, -MAX_SPEED_M_S, MAX_SPEED_M_S)?,
            vy_m_s: check("vy_m_s", vy_m_s, -MAX_SPEED_M_S, MAX_SPEED_M_S)?,
            vz_m_s: check("vz_m_s", vz_m_s, -MAX_SPEED_M_S, MAX_SPEED_M_S)?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "GroundSpeedAndVertSpeed(vx_m_s={}, vy_m_s={}, vz_m_s={})",
            self.vx_m_s, self.vy_m_s, self.vz_m_s
        )
    }
}

/// Horizontal speed and altitude; the heading is held where the mode began.
#[pyclass(frozen, module = "uavsim", eq)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundSpeedAndAltitude {
    /// Forward speed, m/s.
    #[pyo3(get)]
    vx_m_s: f64,
    /// Leftward speed, m/s.
    #[pyo3(get)]
    vy_m_s: f64,
    /// Altitude of the centre of mass above the ground, m.
    #[pyo3(get)]
    altitude_m: f64,
}

#[pymethods]
impl GroundSpeedAndAltitude {
    #[new]
    #[pyo3(signature = (vx_m_s=0.0, vy_m_s=0.0, *, altitude_m))]
    fn new(vx_m_s: f64, vy_m_s: f64, altitude_m: f64) -> PyResult<Self> {
        Ok(Self {
            vx_m_s: check("vx_m_s", vx_m_s, -MAX_SPEED_M_S, MAX_SPEED_M_S)?,
            vy_m_s: check("vy_m_s", vy_m_s, -MAX_SPEED_M_S, MAX_SPEED_M_S)?,
            altitude_m: check("altitude_m", altitude_m, -MAX_ALTITUDE_M, MAX_ALTITUDE_M)?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "GroundSpeedAndAltitude(vx_m_s={}, vy_m_s={}, altitude_m={})",
            self.vx_m_s, self.vy_m_s, self.altitude_m
        )
    }
}

/// Horizontal speed, altitude and heading (the paper's `AutonomousUavAgent`).
#[pyclass(frozen, module = "uavsim", eq)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundSpeedAltitudeAndHeading {
    /// Forward speed, m/s.
    #[pyo3(get)]
    vx_m_s: f64,
    /// Leftward speed, m/s.
    #[pyo3(get)]
    vy_m_s: f64,
    /// Altitude, m.
    #[pyo3(get)]
    altitude_m: f64,
    /// Yaw, rad counter-clockwise from east (`uavsim.yaw_from_heading_deg` for a compass
    /// heading).
    #[pyo3(get)]
    yaw_rad: f64,
}

#[pymethods]
impl GroundSpeedAltitudeAndHeading {
    #[new]
    #[pyo3(signature = (vx_m_s=0.0, vy_m_s=0.0, *, altitude_m, yaw_rad))]
    fn new(vx_m_s: f64, vy_m_s: f64, altitude_m: f64, yaw_rad: f64) -> PyResult<Self> {
        Ok(Self {
            vx_m_s: check("vx_m_s", vx_m_s, -MAX_SPEED_M_S, MAX_SPEED_M_S)?,
            vy_m_s: check("vy_m_s", vy_m_s, -MAX_SPEED_M_S, MAX_SPEED_M_S)?,
            altitude_m: check("altitude_m", altitude_m, -MAX_ALTITUDE_M, MAX_ALTITUDE_M)?,
            yaw_rad: check("yaw_rad", yaw_rad, -MAX_ANGLE_RAD, MAX_ANGLE_RAD)?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "GroundSpeedAltitudeAndHeading(vx_m_s={}, vy_m_s={}, altitude_m={}, yaw_rad={})",
            self.vx_m_s, self.vy_m_s, self.altitude_m, self.yaw_rad
        )
    }
}

/// The setpoint a `step` returned, or why it is none.
pub fn from_python(value: &Bound<'_, PyAny>) -> PyResult<Setpoint> {
    if let Ok(s) = value.cast::<Manual>() {
        let s = s.get();
        return Ok(Setpoint::Manual {
            throttle: s.throttle,
            roll: s.roll,
            pitch: s.pitch,
            yaw: s.yaw,
        });
    }
    if let Ok(s) = value.cast::<Attitude>() {
        let s = s.get();
        return Ok(Setpoint::Attitude {
            roll_rad: s.roll_rad,
            pitch_rad: s.pitch_rad,
            yaw_rad: s.yaw_rad,
            thrust: s.thrust,
        });
    }
    if let Ok(s) = value.cast::<GroundSpeedAndVertSpeed>() {
        let s = s.get();
        return Ok(Setpoint::GroundSpeedAndVertSpeed {
            vx_m_s: s.vx_m_s,
            vy_m_s: s.vy_m_s,
            vz_m_s: s.vz_m_s,
        });
    }
    if let Ok(s) = value.cast::<GroundSpeedAndAltitude>() {
        let s = s.get();
        return Ok(Setpoint::GroundSpeedAndAltitude {
            vx_m_s: s.vx_m_s,
            vy_m_s: s.vy_m_s,
            altitude_m: s.altitude_m,
        });
    }
    if let Ok(s) = value.cast::<GroundSpeedAltitudeAndHeading>() {
        let s = s.get();
        return Ok(Setpoint::GroundSpeedAltitudeAndHeading {
            vx_m_s: s.vx_m_s,
            vy_m_s: s.vy_m_s,
            altitude_m: s.altitude_m,
            yaw_rad: s.yaw_rad,
        });
    }
    let found = value
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    Err(PyTypeError::new_err(format!(
        "step() must return a setpoint (uavsim.Manual, Attitude, GroundSpeedAndVertSpeed, \
         GroundSpeedAndAltitude or GroundSpeedAltitudeAndHeading), not {found}"
    )))
}
