//! `uavsim.observe(run_name)`: the live state of a running simulation, as a read-only
//! observer of its state service (`docs/protocol.md`), never part of its barrier.

use model::wire::{AgentStatus, RunPhase};
use protocol::lockstep::StateObserver;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::time::{Duration, Instant};

/// How often the observer looks for a newer state, wall clock.
const POLL: Duration = Duration::from_millis(5);
/// With no new state for this long, the observer checks that the run is still there.
const QUIET: Duration = Duration::from_millis(500);

/// An iterator over the states of a running simulation: one dict per new state seen
/// (tick, time_s, phase, and per UAV its id, status, position_m, velocity_m_s, battery).
/// It ends when the run ends or goes away.
#[pyclass(unsendable, module = "uavsim")]
pub struct Observer {
    run_name: String,
    config: iceoryx2::config::Config,
    observer: StateObserver,
    _node: iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>,
    last_tick: Option<u64>,
    every_ticks: u64,
    done: bool,
}

fn status_name(status: AgentStatus) -> &'static str {
    match status {
        AgentStatus::Alive => "alive",
        AgentStatus::Dead => "dead",
        AgentStatus::Crashed => "crashed",
        AgentStatus::Hung => "hung",
    }
}

fn phase_name(phase: Option<RunPhase>) -> &'static str {
    match phase {
        Some(RunPhase::Running) => "running",
        Some(RunPhase::Paused) => "paused",
        Some(RunPhase::Finished) => "finished",
        Some(RunPhase::Aborted) => "aborted",
        None => "unknown",
    }
}

/// Observes the running simulation `run_name` (as `uavsim run` printed it, `uavsim list`
/// shows it); `every_s` thins the states to one per that many simulated seconds (0: every
/// state seen). The iceoryx2 prefix is `UAVSIM_IPC_PREFIX`'s, as for the command line.
#[pyfunction]
#[pyo3(signature = (run_name, every_s=0.0))]
pub fn observe(run_name: &str, every_s: f64) -> PyResult<Observer> {
    if !(every_s.is_finite() && (0.0..=1e6).contains(&every_s)) {
        return Err(PyValueError::new_err(format!(
            "every_s: expected simulated seconds from 0 to 1000000, found {every_s}"
        )));
    }
    let prefix = protocol::ipc::prefix_from_env();
    let config =
        protocol::ipc::config(&prefix).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let ns = protocol::services::RunNamespace::new(run_name)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let node = protocol::ipc::create_node(
        &config,
        &format!("{}py-observer", protocol::ipc::NODE_NAME_PREFIX),
    )
    .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let observer = StateObserver::open(&node, &ns).map_err(|_| {
        let running = protocol::ipc::running_simulations(&config);
        PyValueError::new_err(if running.is_empty() {
            format!("no simulation named '{run_name}' is running (none is)")
        } else {
            format!(
                "no simulation named '{run_name}' is running; running: {}",
                running.join(", ")
            )
        })
    })?;
    Ok(Observer {
        run_name: run_name.to_string(),
        config,
        observer,
        _node: node,
        last_tick: None,
        every_ticks: model::ticks_in(every_s).max(1),
        done: false,
    })
}

#[pymethods]
impl Observer {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__(&mut self, py: Python<'_>) -> PyResult<Option<Py<PyDict>>> {
        if self.done {
            return Ok(None);
        }
        let mut quiet_since = Instant::now();
        loop {
            py.check_signals()?;
            if let Some(state) = self.newer_state(py)? {
                return Ok(Some(state));
            }
            if self.done {
                return Ok(None);
            }
            if quiet_since.elapsed() >= QUIET {
                if !protocol::ipc::running_simulations(&self.config).contains(&self.run_name) {
                    self.done = true;
                    return Ok(None);
                }
                quiet_since = Instant::now();
            }
            py.detach(|| std::thread::sleep(POLL));
        }
    }
}

impl Observer {
    /// The newest state as a dict when it is new enough; marks the end of the run.
    fn newer_state(&mut self, py: Python<'_>) -> PyResult<Option<Py<PyDict>>> {
        let sample = self
            .observer
            .latest_state()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let Some(sample) = sample else {
            return Ok(None);
        };
        let header = *sample.user_header();
        let phase = header.phase().ok();
        let ended = phase.is_some_and(RunPhase::is_over);
        let fresh = self
            .last_tick
            .is_none_or(|t| header.tick >= t + self.every_ticks);
        if !fresh && !ended {
            return Ok(None);
        }
        if ended {
            self.done = true;
            if self.last_tick == Some(header.tick) {
                return Ok(None);
            }
        }
        self.last_tick = Some(header.tick);
        let agents = PyList::empty(py);
        for body in sample.payload() {
            let a = PyDict::new(py);
            a.set_item("id", body.agent_id)?;
            a.set_item("status", status_name(body.status()))?;
            a.set_item(
                "position_m",
                (body.position_m[0], body.position_m[1], body.position_m[2]),
            )?;
            let v = body.vel_in_world_m_s;
            a.set_item("velocity_m_s", (v[0], v[1], v[2]))?;
            a.set_item("battery", f64::from(body.battery_fraction))?;
            agents.append(a)?;
        }
        let state = PyDict::new(py);
        state.set_item("tick", header.tick)?;
        state.set_item("time_s", header.sim_time_s)?;
        state.set_item("phase", phase_name(phase))?;
        state.set_item("agents", agents)?;
        Ok(Some(state.unbind()))
    }
}
