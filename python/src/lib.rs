//! `uavsim._uavsim`: the Rust side of the `uavsim` Python package.
//!
//! A Python behaviour runs in an agent process like any other: the agent runtime of
//! `agent_proc` (lockstep, flight controller, radio, camera, watchdog) runs here, in Rust,
//! and calls the behaviour's `init`, `step` and `finish` with a [`context::Context`]. The
//! Python layer (`uavsim/__init__.py`) adds the base classes, the loading of a behaviour file
//! and `run_mission`; this module is everything that touches the simulator.

mod behaviour;
mod context;
mod observe;
mod setpoint;

use pyo3::prelude::*;

pyo3::create_exception!(
    _uavsim,
    RadioError,
    pyo3::exceptions::PyException,
    "A message was not sent: the radio's refusal, as the Rust radio words it."
);
pyo3::create_exception!(
    _uavsim,
    CameraError,
    pyo3::exceptions::PyException,
    "The camera refused a picture (too low, too soon, or the run is over)."
);

/// Runs this process as the agent the world launched (its launch description is on
/// standard input): `uav_class` or `station_class` (a `uavsim.Behaviour` or `uavsim.Station`
/// subclass, either may be None) is instantiated for the role the launch gives, and stepped
/// until the run ends. Returns the process's exit code.
#[pyfunction]
#[pyo3(signature = (uav_class, station_class))]
fn run_agent(py: Python<'_>, uav_class: Option<Py<PyAny>>, station_class: Option<Py<PyAny>>) -> u8 {
    py.detach(move || {
        agent_proc::runtime::run_agent(
            move |agent| behaviour::PyBehaviour::create(uav_class, agent),
            move |agent| behaviour::PyStation::create(station_class, agent),
        )
    })
}

/// Leaves `text` as this agent's last words, the error the world names when it exits
/// ([`protocol::last_words`]): for the errors Python meets before the Rust runtime runs.
#[pyfunction]
fn _say_last_words(text: &str) {
    protocol::last_words::say(text);
}

/// The yaw (radians counter-clockwise from east) of a compass heading (degrees clockwise
/// from north), as setpoints take it.
#[pyfunction]
fn yaw_from_heading_deg(heading_deg: f64) -> f64 {
    model::frames::yaw_from_heading_deg(heading_deg)
}

/// The compass heading (degrees clockwise from north, 0..360) of a yaw.
#[pyfunction]
fn heading_deg_from_yaw(yaw_rad: f64) -> f64 {
    model::frames::heading_deg_from_yaw(yaw_rad)
}

#[pymodule]
fn _uavsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The one logger of every uavsim process, for this one too: iceoryx2's records (an
    // observer's, an agent's) come through it as one line each, not as its own dumps.
    // Warnings and errors only in a notebook; `RUST_LOG` (which the world hands its agents)
    // decides where it is set.
    protocol::logging::init("uavsim", -1);
    m.add_function(wrap_pyfunction!(run_agent, m)?)?;
    m.add_function(wrap_pyfunction!(_say_last_words, m)?)?;
    m.add_function(wrap_pyfunction!(yaw_from_heading_deg, m)?)?;
    m.add_function(wrap_pyfunction!(heading_deg_from_yaw, m)?)?;
    m.add_function(wrap_pyfunction!(observe::observe, m)?)?;
    m.add("RadioError", m.py().get_type::<RadioError>())?;
    m.add("CameraError", m.py().get_type::<CameraError>())?;
    setpoint::add_classes(m)?;
    m.add_class::<context::AgentContext>()?;
    m.add_class::<context::Context>()?;
    m.add_class::<context::StationContext>()?;
    m.add_class::<context::State>()?;
    m.add_class::<context::Sensors>()?;
    m.add_class::<context::Radio>()?;
    m.add_class::<context::Message>()?;
    m.add_class::<context::Report>()?;
    m.add_class::<context::Camera>()?;
    m.add_class::<context::PictureId>()?;
    m.add_class::<context::Random>()?;
    m.add_class::<context::Area>()?;
    m.add_class::<observe::Observer>()?;
    Ok(())
}
