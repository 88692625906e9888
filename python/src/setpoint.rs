//! One setpoint class per control mode, the units in the argument names, checked when made:
//! what `step` returns. The classes are written once, in the table at the end of this file:
//! each field's range, the constructor's signature, and the [`Setpoint`] it stands for (the
//! variant of the same name, with fields of the same names).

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
/// Roll and pitch, rad: up to a quarter turn.
const MAX_TILT_RAD: f64 = std::f64::consts::FRAC_PI_2;

/// Declares the setpoint classes: for each, a frozen pyclass of `f64` fields read-only from
/// Python, its checked constructor with the given signature, its `__repr__`, and its
/// [`Setpoint`]; then [`from_python`] over all of them and [`add_classes`].
macro_rules! setpoint_classes {
    ($(
        $(#[doc = $doc:literal])*
        $name:ident ($($signature:tt)*) {
            $($(#[doc = $field_doc:literal])* $field:ident in $low:expr, $high:expr;)+
        }
    )+) => {
        $(
            $(#[doc = $doc])*
            #[pyclass(frozen, module = "uavsim", eq)]
            #[derive(Debug, Clone, Copy, PartialEq)]
            pub struct $name {
                $($(#[doc = $field_doc])* #[pyo3(get)] $field: f64,)+
            }

            #[pymethods]
            impl $name {
                #[new]
                #[pyo3(signature = ($($signature)*))]
                fn new($($field: f64),+) -> PyResult<Self> {
                    Ok(Self {
                        $($field: check(stringify!($field), $field, $low, $high)?,)+
                    })
                }

                fn __repr__(&self) -> String {
                    let fields = [$(format!("{}={}", stringify!($field), self.$field)),+];
                    format!("{}({})", stringify!($name), fields.join(", "))
                }
            }

            impl $name {
                /// The setpoint the controller flies.
                fn setpoint(&self) -> Setpoint {
                    Setpoint::$name { $($field: self.$field),+ }
                }
            }
        )+

        /// The setpoint a `step` returned, or why it is none.
        pub fn from_python(value: &Bound<'_, PyAny>) -> PyResult<Setpoint> {
            $(
                if let Ok(s) = value.cast::<$name>() {
                    return Ok(s.get().setpoint());
                }
            )+
            let found = value
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "?".into());
            let classes = [$(concat!("uavsim.", stringify!($name))),+];
            Err(PyTypeError::new_err(format!(
                "step() must return a setpoint ({}), not {found}",
                classes.join(", ")
            )))
        }

        /// Adds every setpoint class to the module.
        pub fn add_classes(module: &Bound<'_, PyModule>) -> PyResult<()> {
            $(module.add_class::<$name>()?;)+
            Ok(())
        }
    };
}

setpoint_classes! {
    /// Straight to the mixer: throttle 0..1 of full thrust; roll, pitch, yaw -1..1 of the
    /// manual torque authority.
    Manual(throttle, roll=0.0, pitch=0.0, yaw=0.0) {
        /// Collective, 0..1.
        throttle in 0.0, 1.0;
        /// Roll torque, -1..1 (positive rolls right).
        roll in -1.0, 1.0;
        /// Pitch torque, -1..1 (positive pitches nose down).
        pitch in -1.0, 1.0;
        /// Yaw torque, -1..1 (positive yaws left).
        yaw in -1.0, 1.0;
    }

    /// Angles and collective (the paper's `UavAgent`).
    Attitude(roll_rad, pitch_rad, yaw_rad, thrust) {
        /// Roll, rad (positive lowers the right side).
        roll_rad in -MAX_TILT_RAD, MAX_TILT_RAD;
        /// Pitch, rad (positive lowers the nose).
        pitch_rad in -MAX_TILT_RAD, MAX_TILT_RAD;
        /// Yaw, rad counter-clockwise from east.
        yaw_rad in -MAX_ANGLE_RAD, MAX_ANGLE_RAD;
        /// Collective thrust, 0..1 of full thrust.
        thrust in 0.0, 1.0;
    }

    /// Horizontal speed (x forward along the heading, y left) and climb rate; the heading is
    /// held where the mode began.
    GroundSpeedAndVertSpeed(vx_m_s=0.0, vy_m_s=0.0, vz_m_s=0.0) {
        /// Forward speed, m/s.
        vx_m_s in -MAX_SPEED_M_S, MAX_SPEED_M_S;
        /// Leftward speed, m/s.
        vy_m_s in -MAX_SPEED_M_S, MAX_SPEED_M_S;
        /// Climb rate, m/s.
        vz_m_s in -MAX_SPEED_M_S, MAX_SPEED_M_S;
    }

    /// Horizontal speed and altitude; the heading is held where the mode began.
    GroundSpeedAndAltitude(vx_m_s=0.0, vy_m_s=0.0, *, altitude_m) {
        /// Forward speed, m/s.
        vx_m_s in -MAX_SPEED_M_S, MAX_SPEED_M_S;
        /// Leftward speed, m/s.
        vy_m_s in -MAX_SPEED_M_S, MAX_SPEED_M_S;
        /// Altitude of the centre of mass above the ground, m.
        altitude_m in -MAX_ALTITUDE_M, MAX_ALTITUDE_M;
    }

    /// Horizontal speed, altitude and heading (the paper's `AutonomousUavAgent`).
    GroundSpeedAltitudeAndHeading(vx_m_s=0.0, vy_m_s=0.0, *, altitude_m, yaw_rad) {
        /// Forward speed, m/s.
        vx_m_s in -MAX_SPEED_M_S, MAX_SPEED_M_S;
        /// Leftward speed, m/s.
        vy_m_s in -MAX_SPEED_M_S, MAX_SPEED_M_S;
        /// Altitude, m.
        altitude_m in -MAX_ALTITUDE_M, MAX_ALTITUDE_M;
        /// Yaw, rad counter-clockwise from east (`uavsim.yaw_from_heading_deg` for a compass
        /// heading).
        yaw_rad in -MAX_ANGLE_RAD, MAX_ANGLE_RAD;
    }
}
