//! What a Python behaviour sees each step, as plain floats and tuples: the tick, the time,
//! its UAV's state, its parameters, the areas, and its radio, camera and random stream.
//!
//! The radio, the camera and the random stream act on the agent runtime's own, which live
//! in the Rust frame that calls the behaviour: [`Scope`] lends them to Python for the one
//! call, and a use outside it (a context kept past its step) is refused.

use crate::{CameraError, RadioError};
use agent_proc::VehicleState;
use model::mission::{AgentSpec, ParamValue};
use model::radio::Channel;
use model::rng::Rng;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::cell::Cell;

/// What a behaviour's call may use, lent by the runtime for that call.
#[derive(Clone, Copy)]
struct Lent {
    radio: *mut agent_proc::Radio,
    /// Null for the base station, which has no camera.
    camera: *mut agent_proc::Camera,
    rng: *mut Rng,
}

thread_local! {
    static LENT: Cell<Option<Lent>> = const { Cell::new(None) };
}

/// While alive, Python may use the radio, camera and random stream it was made with.
pub struct Scope(());

impl Scope {
    /// Lends `radio`, `camera` and `rng` until the scope ends. They outlive it: the runtime
    /// holds them across the call.
    pub fn lend(
        radio: &mut agent_proc::Radio,
        camera: Option<&mut agent_proc::Camera>,
        rng: &mut Rng,
    ) -> Self {
        LENT.with(|l| {
            l.set(Some(Lent {
                radio,
                camera: camera.map_or(std::ptr::null_mut(), |c| c),
                rng,
            }))
        });
        Self(())
    }
}

impl Drop for Scope {
    fn drop(&mut self) {
        LENT.with(|l| l.set(None));
    }
}

fn lent() -> PyResult<Lent> {
    LENT.with(Cell::get).ok_or_else(|| {
        PyRuntimeError::new_err(
            "the radio, camera and random stream work only during init, step and finish",
        )
    })
}

fn with_radio<R>(f: impl FnOnce(&mut agent_proc::Radio) -> R) -> PyResult<R> {
    let lent = lent()?;
    // SAFETY: the pointer was made from a live `&mut Radio` that the runtime does not use
    // while the scope lasts (it is blocked in the Python call), and this thread is the only
    // one that sees it; the borrow ends before the closure returns.
    Ok(f(unsafe { &mut *lent.radio }))
}

fn with_camera<R>(f: impl FnOnce(&mut agent_proc::Camera) -> R) -> PyResult<R> {
    let lent = lent()?;
    if lent.camera.is_null() {
        return Err(PyRuntimeError::new_err("the base station has no camera"));
    }
    // SAFETY: as for the radio.
    Ok(f(unsafe { &mut *lent.camera }))
}

fn with_rng<R>(f: impl FnOnce(&mut Rng) -> R) -> PyResult<R> {
    let lent = lent()?;
    // SAFETY: as for the radio.
    Ok(f(unsafe { &mut *lent.rng }))
}

/// The UAV's own state, world frame (x east, y north, z up), SI units.
#[pyclass(frozen, module = "uavsim")]
#[derive(Debug, Clone)]
pub struct State {
    /// Position, m.
    #[pyo3(get)]
    position_m: (f64, f64, f64),
    /// Velocity in the world frame, m/s.
    #[pyo3(get)]
    velocity_m_s: (f64, f64, f64),
    /// Velocity in the yaw frame (x forward along the heading, y left, z up), m/s: the
    /// frame of the speed setpoints.
    #[pyo3(get)]
    velocity_in_yaw_frame_m_s: (f64, f64, f64),
    /// Roll, rad.
    #[pyo3(get)]
    roll_rad: f64,
    /// Pitch, rad.
    #[pyo3(get)]
    pitch_rad: f64,
    /// Yaw, rad counter-clockwise from east.
    #[pyo3(get)]
    yaw_rad: f64,
    /// Compass heading, degrees clockwise from north.
    #[pyo3(get)]
    heading_deg: f64,
    /// Body rates (roll, pitch, yaw; body frame x forward, y left, z up), rad/s.
    #[pyo3(get)]
    body_rates_rad_s: (f64, f64, f64),
    /// Battery charge left, 0..1.
    #[pyo3(get)]
    battery: f64,
}

fn tuple3(v: glam::DVec3) -> (f64, f64, f64) {
    (v.x, v.y, v.z)
}

impl State {
    pub fn of(s: &VehicleState) -> Self {
        Self {
            position_m: tuple3(s.position_m),
            velocity_m_s: tuple3(s.vel_in_world_m_s),
            velocity_in_yaw_frame_m_s: tuple3(s.vel_in_yaw_frame_m_s()),
            roll_rad: s.roll_rad,
            pitch_rad: s.pitch_rad,
            yaw_rad: s.yaw_rad,
            heading_deg: model::frames::heading_deg_from_yaw(s.yaw_rad),
            body_rates_rad_s: tuple3(s.rate_in_body_rad_s),
            battery: s.battery_fraction,
        }
    }
}

#[pymethods]
impl State {
    /// Height of the centre of mass above z = 0, m.
    #[getter]
    fn altitude_m(&self) -> f64 {
        self.position_m.2
    }

    fn __repr__(&self) -> String {
        let (x, y, z) = self.position_m;
        format!(
            "State(position_m=({x:.3}, {y:.3}, {z:.3}), heading_deg={:.1}, battery={:.3})",
            self.heading_deg, self.battery
        )
    }
}

/// An area to explore: a rectangle on the ground.
#[pyclass(frozen, module = "uavsim")]
#[derive(Debug, Clone)]
pub struct Area {
    /// `areaId`.
    #[pyo3(get)]
    id: u32,
    /// Centre (x east, y north), m.
    #[pyo3(get)]
    center_m: (f64, f64),
    /// Width (across the heading) and height (along it), m.
    #[pyo3(get)]
    size_m: (f64, f64),
    /// Direction of the long sweep lanes, degrees clockwise from north.
    #[pyo3(get)]
    heading_deg: f64,
}

#[pymethods]
impl Area {
    fn __repr__(&self) -> String {
        format!(
            "Area(id={}, center_m={:?}, size_m={:?}, heading_deg={})",
            self.id, self.center_m, self.size_m, self.heading_deg
        )
    }
}

/// The areas of a mission, as Python sees them.
pub fn areas(py: Python<'_>, areas: &[model::coverage::Area]) -> PyResult<Py<PyList>> {
    let list = PyList::empty(py);
    for a in areas {
        list.append(Area {
            id: a.id,
            center_m: (a.center_m[0], a.center_m[1]),
            size_m: (a.size_m[0], a.size_m[1]),
            heading_deg: a.heading_deg,
        })?;
    }
    Ok(list.unbind())
}

/// An agent's parameters as a dict: numbers as float, booleans as bool, point lists as
/// lists of (x, y, z), anything else as the text written.
pub fn params(py: Python<'_>, agent: &AgentSpec) -> PyResult<Py<PyDict>> {
    let dict = PyDict::new(py);
    for (name, value) in &agent.params {
        match value {
            ParamValue::Bool(b) => dict.set_item(name, *b)?,
            ParamValue::Number(x) => dict.set_item(name, *x)?,
            ParamValue::Points(points) => {
                let list = PyList::empty(py);
                for p in points {
                    list.append((p[0], p[1], p[2]))?;
                }
                dict.set_item(name, list)?;
            }
            ParamValue::Text(t) => dict.set_item(name, t)?,
        }
    }
    Ok(dict.unbind())
}

/// A picture's id: the UAV that took it and its running number there.
#[pyclass(frozen, from_py_object, module = "uavsim", eq, hash)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PictureId {
    /// Agent id of the UAV that took it.
    #[pyo3(get)]
    agent: u32,
    /// Its running number on that UAV, from 1.
    #[pyo3(get)]
    seq: u32,
}

#[pymethods]
impl PictureId {
    #[new]
    fn new(agent: u32, seq: u32) -> Self {
        Self { agent, seq }
    }

    fn __repr__(&self) -> String {
        format!("PictureId(agent={}, seq={})", self.agent, self.seq)
    }
}

impl From<PictureId> for model::camera::PictureId {
    fn from(p: PictureId) -> Self {
        Self {
            agent: p.agent,
            seq: p.seq,
        }
    }
}

/// The UAV's downward camera: the world takes the picture from the true pose and scores it
/// once a report of its id reaches the base station.
#[pyclass(frozen, module = "uavsim")]
pub struct Camera {
    /// Full field of view, degrees.
    #[pyo3(get)]
    fov_deg: f64,
    /// Side of a coverage cell, m.
    #[pyo3(get)]
    cell_size_m: f64,
    /// Shortest time between two pictures, s.
    #[pyo3(get)]
    interval_s: f64,
    /// No pictures below this altitude, m.
    #[pyo3(get)]
    min_altitude_m: f64,
}

impl Camera {
    pub fn of(spec: &model::coverage::CameraSpec) -> Self {
        Self {
            fov_deg: spec.fov_deg,
            cell_size_m: spec.cell_size_m,
            interval_s: spec.interval_s,
            min_altitude_m: spec.min_altitude_m,
        }
    }
}

#[pymethods]
impl Camera {
    /// Takes a picture of the ground under the UAV at this tick; raises CameraError below
    /// the minimum altitude, within the interval of the last one, or once the run is over.
    fn take_picture(&self) -> PyResult<PictureId> {
        let taken = with_camera(|c| c.take_picture())?;
        taken
            .map(|id| PictureId {
                agent: id.agent,
                seq: id.seq,
            })
            .map_err(|e| CameraError::new_err(e.to_string()))
    }

    /// Half the side of the square of ground a picture from `altitude_m` shows, m.
    fn half_footprint_m(&self, altitude_m: f64) -> f64 {
        model::coverage::CameraSpec {
            fov_deg: self.fov_deg,
            cell_size_m: self.cell_size_m,
            interval_s: self.interval_s,
            min_altitude_m: self.min_altitude_m,
        }
        .half_footprint_m(altitude_m)
    }
}

/// The agent's random stream, seeded from (mission seed, agent id): the same numbers every
/// run of the mission.
#[pyclass(frozen, module = "uavsim")]
pub struct Random;

#[pymethods]
impl Random {
    /// A float uniform in [0, 1).
    fn random(&self) -> PyResult<f64> {
        with_rng(|r| r.uniform())
    }

    /// A float uniform in [low, high).
    fn uniform(&self, low: f64, high: f64) -> PyResult<f64> {
        if !(low.is_finite() && high.is_finite() && low <= high) {
            return Err(PyValueError::new_err(format!(
                "uniform({low}, {high}): expected finite low <= high"
            )));
        }
        with_rng(|r| r.uniform_in(low, high))
    }

    /// A normal draw with mean `mu` and standard deviation `sigma`.
    #[pyo3(signature = (mu=0.0, sigma=1.0))]
    fn gauss(&self, mu: f64, sigma: f64) -> PyResult<f64> {
        if !(mu.is_finite() && sigma.is_finite() && sigma >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "gauss({mu}, {sigma}): expected a finite mean and a standard deviation >= 0"
            )));
        }
        with_rng(|r| mu + sigma * r.normal_box_muller())
    }

    /// True with probability `p` (0..1).
    fn chance(&self, p: f64) -> PyResult<bool> {
        if !(0.0..=1.0).contains(&p) {
            return Err(PyValueError::new_err(format!(
                "chance({p}): expected a probability from 0 to 1"
            )));
        }
        with_rng(|r| r.chance(p))
    }
}

/// A message delivered this tick.
#[pyclass(frozen, module = "uavsim")]
pub struct Message {
    /// The sender's agent id.
    #[pyo3(get)]
    sender: u32,
    /// `"short"` (UAV to UAV) or `"long"` (to or from the base station).
    #[pyo3(get)]
    channel: &'static str,
    /// True when it was a broadcast.
    #[pyo3(get)]
    broadcast: bool,
    /// The tick it was sent at.
    #[pyo3(get)]
    sent_tick: u64,
    /// The frame's bytes.
    #[pyo3(get)]
    data: Py<PyBytes>,
}

#[pymethods]
impl Message {
    /// The message decoded from JSON (what `broadcast` and Rust's `broadcast_json` send);
    /// raises ValueError for a frame that is not JSON.
    fn json(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_loads(py, self.data.bind(py).as_bytes())
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Message(sender={}, channel={:?}, sent_tick={}, {} bytes)",
            self.sender,
            self.channel,
            self.sent_tick,
            self.data.bind(py).as_bytes().len()
        )
    }
}

/// A picture report delivered this tick: the ids, and the sender's note.
#[pyclass(frozen, module = "uavsim")]
pub struct Report {
    /// The sender's agent id.
    #[pyo3(get)]
    sender: u32,
    /// The tick it was sent at.
    #[pyo3(get)]
    sent_tick: u64,
    /// The pictures' ids.
    #[pyo3(get)]
    ids: Py<PyList>,
    /// The note decoded from JSON (None for a note that is not JSON, as Rust agents'
    /// postcard notes are).
    #[pyo3(get)]
    note: Py<PyAny>,
}

fn channel_name(c: Channel) -> &'static str {
    match c {
        Channel::ShortRange => "short",
        Channel::LongRange => "long",
    }
}

fn json_dumps(py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<Vec<u8>> {
    let json = py.import("json")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("separators", (",", ":"))?;
    kwargs.set_item("allow_nan", false)?;
    let text: String = json
        .call_method("dumps", (value,), Some(&kwargs))?
        .extract()?;
    Ok(text.into_bytes())
}

fn json_loads(py: Python<'_>, bytes: &[u8]) -> PyResult<Py<PyAny>> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| PyValueError::new_err(format!("the frame is not UTF-8 JSON: {e}")))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// A message as a frame: bytes as they are, anything else as its JSON text.
fn frame_of(py: Python<'_>, message: &Bound<'_, PyAny>) -> PyResult<Vec<u8>> {
    if let Ok(bytes) = message.cast::<PyBytes>() {
        return Ok(bytes.as_bytes().to_vec());
    }
    if let Ok(bytes) = message.extract::<Vec<u8>>()
        && message.cast::<PyList>().is_err()
    {
        return Ok(bytes);
    }
    json_dumps(py, message).map_err(|e| {
        PyTypeError::new_err(format!(
            "a message is bytes or a JSON-serialisable value: {e}"
        ))
    })
}

fn sent(result: Result<(), agent_proc::SendError>) -> PyResult<()> {
    result.map_err(|e| RadioError::new_err(e.to_string()))
}

/// The agent's radio: send messages (bytes, or any JSON-serialisable value), read this
/// tick's inbox, send and read picture reports.
#[pyclass(frozen, module = "uavsim")]
pub struct Radio;

#[pymethods]
impl Radio {
    /// Sends `message` to every live UAV within range (from the base station: to every live
    /// UAV, long range).
    fn broadcast(&self, py: Python<'_>, message: &Bound<'_, PyAny>) -> PyResult<()> {
        let frame = frame_of(py, message)?;
        sent(with_radio(|r| {
            let destination = r.broadcast_destination();
            r.send_bytes(destination, frame)
        })?)
    }

    /// Sends `message` to agent `agent_id`: a UAV over short range, the base station over
    /// long range; from the base station, a UAV over long range.
    fn send_to(&self, py: Python<'_>, agent_id: u32, message: &Bound<'_, PyAny>) -> PyResult<()> {
        let frame = frame_of(py, message)?;
        sent(with_radio(|r| {
            let destination = r.destination_of(agent_id);
            r.send_bytes(destination, frame)
        })?)
    }

    /// Sends `message` to the base station over the long-range link.
    fn send_to_base(&self, py: Python<'_>, message: &Bound<'_, PyAny>) -> PyResult<()> {
        let frame = frame_of(py, message)?;
        sent(with_radio(|r| {
            r.base_destination()
                .and_then(|destination| r.send_bytes(destination, frame))
        })?)
    }

    /// Sends a picture report (the ids the world scores once they reach the base station)
    /// to the base station; `note` is any JSON-serialisable value the world never reads.
    #[pyo3(signature = (ids, note=None))]
    fn report_to_base(
        &self,
        py: Python<'_>,
        ids: Vec<PictureId>,
        note: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let note = match note {
            Some(n) => json_dumps(py, n)?,
            None => Vec::new(),
        };
        let report = model::camera::PictureReport {
            ids: ids.into_iter().map(Into::into).collect(),
        };
        let frame = model::camera::encode_report_with_note_bytes(&report, &note)
            .map_err(|e| RadioError::new_err(e.to_string()))?;
        sent(with_radio(|r| {
            r.base_destination()
                .and_then(|destination| r.send_bytes(destination, frame))
        })?)
    }

    /// The messages delivered this tick (picture reports aside), in delivery order.
    #[getter]
    fn inbox(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        let list = PyList::empty(py);
        let frames: Vec<_> = with_radio(|r| {
            r.frames()
                .iter()
                .filter(|f| !model::camera::is_report(&f.bytes))
                .map(|f| (f.from, f.channel, f.broadcast, f.sent_tick, f.bytes.clone()))
                .collect()
        })?;
        for (sender, channel, broadcast, sent_tick, bytes) in frames {
            list.append(Message {
                sender,
                channel: channel_name(channel),
                broadcast,
                sent_tick,
                data: PyBytes::new(py, &bytes).unbind(),
            })?;
        }
        Ok(list.unbind())
    }

    /// The picture reports delivered this tick, in delivery order; a report that does not
    /// decode is left out and counted as malformed.
    fn reports(&self, py: Python<'_>) -> PyResult<Py<PyList>> {
        let list = PyList::empty(py);
        let frames: Vec<_> = with_radio(|r| {
            r.frames()
                .iter()
                .filter(|f| model::camera::is_report(&f.bytes))
                .map(|f| (f.from, f.sent_tick, f.bytes.clone()))
                .collect()
        })?;
        for (sender, sent_tick, bytes) in frames {
            let Ok((report, note)) = model::camera::decode_report(&bytes) else {
                with_radio(|r| r.count_malformed())?;
                continue;
            };
            let ids = PyList::empty(py);
            for id in report.ids {
                ids.append(PictureId {
                    agent: id.agent,
                    seq: id.seq,
                })?;
            }
            let note = if note.is_empty() {
                py.None()
            } else {
                json_loads(py, note).unwrap_or_else(|_| py.None())
            };
            list.append(Report {
                sender,
                sent_tick,
                ids: ids.unbind(),
                note,
            })?;
        }
        Ok(list.unbind())
    }

    /// Frames this tick may still carry.
    #[getter]
    fn frames_left(&self) -> PyResult<usize> {
        with_radio(|r| r.frames_left())
    }

    /// True when the mission has a base station.
    #[getter]
    fn has_base_station(&self) -> PyResult<bool> {
        with_radio(|r| r.has_base_station())
    }
}

/// What every behaviour's context holds, a UAV's ([`Context`]) and the base station's
/// ([`StationContext`]) alike: their common base class, so that each accessor is written once.
#[pyclass(subclass, frozen, module = "uavsim")]
pub struct AgentContext {
    /// The tick being computed.
    #[pyo3(get)]
    tick: u64,
    /// Simulated time of the tick, s.
    #[pyo3(get)]
    time_s: f64,
    /// This agent's id.
    #[pyo3(get)]
    agent_id: u32,
    /// Its mission parameters (`[Behaviour]` and its own keys).
    #[pyo3(get)]
    params: Py<PyDict>,
    /// The mission's areas to explore.
    #[pyo3(get)]
    areas: Py<PyList>,
    /// The UAVs' downward camera (for the base station: for its footprint).
    #[pyo3(get)]
    camera: Py<Camera>,
    /// The radio (the base station's: long range).
    #[pyo3(get)]
    radio: Py<Radio>,
    /// The random stream, seeded from (mission seed, agent id).
    #[pyo3(get)]
    rng: Py<Random>,
}

impl AgentContext {
    /// The common part of a step's context at `tick`.
    fn new(py: Python<'_>, fixed: &Fixed, areas: Py<PyList>, tick: u64, time_s: f64) -> Self {
        Self {
            tick,
            time_s,
            agent_id: fixed.agent_id,
            params: fixed.params.clone_ref(py),
            areas,
            camera: fixed.camera.clone_ref(py),
            radio: fixed.radio.clone_ref(py),
            rng: fixed.rng.clone_ref(py),
        }
    }
}

#[pymethods]
impl AgentContext {
    fn __repr__(slf: &Bound<'_, Self>) -> PyResult<String> {
        let c = slf.get();
        Ok(format!(
            "{}(tick={}, time_s={}, agent_id={})",
            slf.get_type().name()?,
            c.tick,
            c.time_s,
            c.agent_id
        ))
    }
}

/// Everything a UAV's behaviour may look at during one step: [`AgentContext`]'s, its state
/// and its sensors.
#[pyclass(extends = AgentContext, frozen, module = "uavsim")]
pub struct Context {
    /// The UAV's own state.
    #[pyo3(get)]
    state: Py<State>,
    /// This tick's raw sensor readings; `None` with `ideal` sensors (then `state` is exact).
    #[pyo3(get)]
    sensors: Option<Py<Sensors>>,
}

/// The raw readings of a UAV's sensors at one tick (`ctx.sensors`), as plain floats and
/// tuples: the IMU every tick, a position fix, the barometer and the heading only at the
/// ticks their readings arrive (`None` otherwise).
#[pyclass(frozen, module = "uavsim")]
#[derive(Debug, Clone)]
pub struct Sensors {
    /// Angular rate, body frame (x forward, y left, z up), rad/s: noise, bias, saturation.
    #[pyo3(get)]
    gyro_rad_s: (f64, f64, f64),
    /// Specific force (acceleration less gravity), body frame, m/s²: +g up at rest.
    #[pyo3(get)]
    accel_m_s2: (f64, f64, f64),
    /// A position fix delivered this tick: position, world frame, m.
    #[pyo3(get)]
    fix_position_m: Option<(f64, f64, f64)>,
    /// The fix's velocity, world frame, m/s, when the sensor gives one.
    #[pyo3(get)]
    fix_velocity_m_s: Option<(f64, f64, f64)>,
    /// How long before this tick the fix describes (its latency), s.
    #[pyo3(get)]
    fix_age_s: Option<f64>,
    /// Barometric altitude above z = 0, m.
    #[pyo3(get)]
    baro_altitude_m: Option<f64>,
    /// The heading sensor's yaw, rad counter-clockwise from east.
    #[pyo3(get)]
    yaw_rad: Option<f64>,
}

impl Sensors {
    pub fn of(r: &agent_proc::sensors::SensorReadings) -> Self {
        Self {
            gyro_rad_s: tuple3(r.gyro_rad_s),
            accel_m_s2: tuple3(r.accel_m_s2),
            fix_position_m: r.fix.map(|f| tuple3(f.position_m)),
            fix_velocity_m_s: r.fix.and_then(|f| f.vel_m_s).map(tuple3),
            fix_age_s: r.fix.map(|f| f.age_ticks as f64 * model::TICK_S),
            baro_altitude_m: r.baro_altitude_m,
            yaw_rad: r.yaw_rad,
        }
    }
}

#[pymethods]
impl Sensors {
    /// The heading sensor's reading as a compass heading, degrees clockwise from north.
    #[getter]
    fn heading_deg(&self) -> Option<f64> {
        self.yaw_rad.map(model::frames::heading_deg_from_yaw)
    }

    fn __repr__(&self) -> String {
        format!(
            "Sensors(gyro_rad_s={:?}, accel_m_s2={:?}, fix_position_m={:?}, baro_altitude_m={:?}, yaw_rad={:?})",
            self.gyro_rad_s,
            self.accel_m_s2,
            self.fix_position_m,
            self.baro_altitude_m,
            self.yaw_rad
        )
    }
}

/// The parts of a context that stay from step to step.
pub struct Fixed {
    pub agent_id: u32,
    pub params: Py<PyDict>,
    pub areas: Option<Py<PyList>>,
    pub camera: Py<Camera>,
    pub radio: Py<Radio>,
    pub rng: Py<Random>,
}

impl Fixed {
    pub fn new(py: Python<'_>, agent: &AgentSpec) -> PyResult<Self> {
        Ok(Self {
            agent_id: agent.id,
            params: params(py, agent)?,
            areas: None,
            camera: Py::new(py, Camera::of(&model::coverage::CameraSpec::default()))?,
            radio: Py::new(py, Radio)?,
            rng: Py::new(py, Random)?,
        })
    }

    /// The areas and the camera, which the runtime knows from the first step on.
    pub fn settle(
        &mut self,
        py: Python<'_>,
        areas_of_mission: &[model::coverage::Area],
        camera: &model::coverage::CameraSpec,
    ) -> PyResult<Py<PyList>> {
        if let Some(a) = &self.areas {
            return Ok(a.clone_ref(py));
        }
        let a = areas(py, areas_of_mission)?;
        self.areas = Some(a.clone_ref(py));
        self.camera = Py::new(py, Camera::of(camera))?;
        Ok(a)
    }
}

impl Context {
    pub fn new(
        py: Python<'_>,
        fixed: &mut Fixed,
        ctx: &agent_proc::Context<'_>,
    ) -> PyResult<Py<Self>> {
        let areas = fixed.settle(py, ctx.areas, ctx.camera.spec())?;
        let common = AgentContext::new(py, fixed, areas, ctx.tick, ctx.sim_time_s);
        let own = Self {
            state: Py::new(py, State::of(ctx.state))?,
            sensors: ctx
                .sensors
                .map(|r| Py::new(py, Sensors::of(r)))
                .transpose()?,
        };
        Py::new(py, PyClassInitializer::from(common).add_subclass(own))
    }
}

/// Everything the base station's behaviour may look at during one step: [`AgentContext`]'s
/// and where it stands.
#[pyclass(extends = AgentContext, frozen, module = "uavsim")]
pub struct StationContext {
    /// Where it stands, m.
    #[pyo3(get)]
    position_m: (f64, f64, f64),
}

impl StationContext {
    pub fn new(
        py: Python<'_>,
        fixed: &mut Fixed,
        ctx: &agent_proc::StationContext<'_>,
    ) -> PyResult<Py<Self>> {
        let areas = fixed.settle(py, ctx.areas, &ctx.camera)?;
        let common = AgentContext::new(py, fixed, areas, ctx.tick, ctx.sim_time_s);
        let own = Self {
            position_m: tuple3(ctx.position_m),
        };
        Py::new(py, PyClassInitializer::from(common).add_subclass(own))
    }
}
