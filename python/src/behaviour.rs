//! A Python class as the agent runtime's behaviour: `init`, `step` and `finish` are called
//! with the GIL held and the radio, camera and random stream lent for the call; an exception
//! ends the agent with its last lines as the failure the world records.

use crate::context::{Context, Fixed, Scope, StationContext};
use crate::setpoint;
use agent_proc::{BehaviourError, Setpoint};
use model::mission::AgentSpec;
use pyo3::prelude::*;

/// How many lines of a traceback reach `cause_detail` (the whole one goes to stderr).
const TRACEBACK_LINES: usize = 6;

/// The exception `e` as the agent's failure: printed whole to stderr, its last lines kept.
fn failure(py: Python<'_>, during: &str, e: PyErr) -> BehaviourError {
    let lines: Vec<String> = py
        .import("traceback")
        .and_then(|tb| {
            tb.call_method1(
                "format_exception",
                (e.get_type(py), e.value(py), e.traceback(py)),
            )?
            .extract::<Vec<String>>()
        })
        .unwrap_or_else(|_| vec![e.to_string()]);
    let text = lines.concat();
    agent_proc::behaviour::log_line(text.trim_end());
    let all: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let last = all[all.len().saturating_sub(TRACEBACK_LINES)..].join("\n");
    let text = format!("Python exception in {during}:\n{last}");
    if e.is_instance_of::<pyo3::exceptions::PyMemoryError>(py) {
        BehaviourError::OutOfMemory(text)
    } else {
        BehaviourError::Failed(text)
    }
}

/// An instance of the class, or the failure to make one.
fn instantiate(class: Option<Py<PyAny>>, role: &str) -> Result<Py<PyAny>, BehaviourError> {
    let class = class.ok_or_else(|| {
        BehaviourError::Failed(format!(
            "the behaviour file defines no {role} class, but the mission names it for {}",
            if role == "uavsim.Behaviour" {
                "a UAV"
            } else {
                "the base station"
            }
        ))
    })?;
    Python::attach(|py| {
        class
            .bind(py)
            .call0()
            .map(Bound::unbind)
            .map_err(|e| failure(py, "the behaviour's constructor", e))
    })
}

/// Calls `instance.name(ctx)`, returning what it returned.
fn call<'py>(
    py: Python<'py>,
    instance: &Py<PyAny>,
    name: &str,
    ctx: impl IntoPyObject<'py>,
) -> Result<Bound<'py, PyAny>, BehaviourError> {
    instance
        .bind(py)
        .call_method1(name, (ctx,))
        .map_err(|e| failure(py, &format!("{name}()"), e))
}

/// A UAV's behaviour written in Python (`uavsim.Behaviour`).
pub struct PyBehaviour {
    instance: Py<PyAny>,
    fixed: Fixed,
}

impl PyBehaviour {
    /// An instance of `class` for the UAV `agent`.
    pub fn create(class: Option<Py<PyAny>>, agent: &AgentSpec) -> Result<Self, BehaviourError> {
        let instance = instantiate(class, "uavsim.Behaviour")?;
        let fixed = Python::attach(|py| Fixed::new(py, agent))
            .map_err(|e| BehaviourError::Failed(e.to_string()))?;
        Ok(Self { instance, fixed })
    }

    /// Calls `name` with this step's context; the radio, camera and random stream are lent
    /// for the call.
    fn with_context<R>(
        &mut self,
        ctx: &mut agent_proc::Context<'_>,
        name: &str,
        then: impl FnOnce(Python<'_>, Bound<'_, PyAny>) -> Result<R, BehaviourError>,
    ) -> Result<R, BehaviourError> {
        Python::attach(|py| {
            let context = Context::new(py, &mut self.fixed, ctx)
                .map_err(|e| failure(py, "making the context", e))?;
            let _scope = Scope::lend(ctx.radio, Some(ctx.camera), ctx.rng);
            let returned = call(py, &self.instance, name, context)?;
            then(py, returned)
        })
    }
}

impl agent_proc::Behaviour for PyBehaviour {
    fn init(&mut self, ctx: &mut agent_proc::Context<'_>) -> Result<(), BehaviourError> {
        self.with_context(ctx, "init", |_, _| Ok(()))
    }

    fn step(&mut self, ctx: &mut agent_proc::Context<'_>) -> Setpoint {
        // The runtime calls `try_step`; a failure here only stops the motors.
        self.try_step(ctx).unwrap_or(Setpoint::Manual {
            throttle: 0.0,
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
        })
    }

    fn try_step(&mut self, ctx: &mut agent_proc::Context<'_>) -> Result<Setpoint, BehaviourError> {
        self.with_context(ctx, "step", |py, returned| {
            setpoint::from_python(&returned).map_err(|e| failure(py, "step()", e))
        })
    }

    fn finish(&mut self, ctx: &mut agent_proc::Context<'_>) {
        // The run is over: an exception is printed, and nothing else happens.
        let _ = self.with_context(ctx, "finish", |_, _| Ok(()));
    }
}

/// The base station's behaviour written in Python (`uavsim.Station`).
pub struct PyStation {
    instance: Py<PyAny>,
    fixed: Fixed,
}

impl PyStation {
    /// An instance of `class` for the base station `agent`.
    pub fn create(class: Option<Py<PyAny>>, agent: &AgentSpec) -> Result<Self, BehaviourError> {
        let instance = instantiate(class, "uavsim.Station")?;
        let fixed = Python::attach(|py| Fixed::new(py, agent))
            .map_err(|e| BehaviourError::Failed(e.to_string()))?;
        Ok(Self { instance, fixed })
    }

    fn with_context(
        &mut self,
        ctx: &mut agent_proc::StationContext<'_>,
        name: &str,
    ) -> Result<(), BehaviourError> {
        Python::attach(|py| {
            let context = StationContext::new(py, &mut self.fixed, ctx)
                .map_err(|e| failure(py, "making the context", e))?;
            let _scope = Scope::lend(ctx.radio, None, ctx.rng);
            call(py, &self.instance, name, context).map(|_| ())
        })
    }
}

impl agent_proc::Station for PyStation {
    fn init(&mut self, ctx: &mut agent_proc::StationContext<'_>) -> Result<(), BehaviourError> {
        self.with_context(ctx, "init")
    }

    fn step(&mut self, ctx: &mut agent_proc::StationContext<'_>) {
        let _ = self.try_step(ctx);
    }

    fn try_step(&mut self, ctx: &mut agent_proc::StationContext<'_>) -> Result<(), BehaviourError> {
        self.with_context(ctx, "step")
    }

    fn finish(&mut self, ctx: &mut agent_proc::StationContext<'_>) {
        let _ = self.with_context(ctx, "finish");
    }
}
