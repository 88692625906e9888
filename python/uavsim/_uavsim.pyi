"""Type stubs of uavsim's extension module (Rust): contexts, setpoints, radio, camera."""

from typing import Any, Iterator, List, Optional, Tuple, Type

Vec3 = Tuple[float, float, float]

class RadioError(Exception):
    """A message was not sent: the radio's refusal, as the Rust radio words it."""

class CameraError(Exception):
    """The camera refused a picture (too low, too soon, or the run is over)."""

class Manual:
    """Straight to the mixer: throttle 0..1 of full thrust; roll, pitch, yaw -1..1."""
    throttle: float
    roll: float
    pitch: float
    yaw: float
    def __init__(self, throttle: float, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> None: ...

class Attitude:
    """Angles (rad) and collective thrust 0..1 (the paper's UavAgent)."""
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    thrust: float
    def __init__(self, roll_rad: float, pitch_rad: float, yaw_rad: float, thrust: float) -> None: ...

class GroundSpeedAndVertSpeed:
    """Speed in the yaw frame (x forward, y left) and climb rate, m/s; heading held."""
    vx_m_s: float
    vy_m_s: float
    vz_m_s: float
    def __init__(self, vx_m_s: float = 0.0, vy_m_s: float = 0.0, vz_m_s: float = 0.0) -> None: ...

class GroundSpeedAndAltitude:
    """Speed in the yaw frame, m/s, and altitude, m; heading held."""
    vx_m_s: float
    vy_m_s: float
    altitude_m: float
    def __init__(self, vx_m_s: float = 0.0, vy_m_s: float = 0.0, *, altitude_m: float) -> None: ...

class GroundSpeedAltitudeAndHeading:
    """Speed in the yaw frame, m/s, altitude, m, and yaw, rad counter-clockwise from east."""
    vx_m_s: float
    vy_m_s: float
    altitude_m: float
    yaw_rad: float
    def __init__(self, vx_m_s: float = 0.0, vy_m_s: float = 0.0, *, altitude_m: float, yaw_rad: float) -> None: ...

class State:
    """The UAV's own state; world frame x east, y north, z up; SI units."""
    position_m: Vec3
    velocity_m_s: Vec3
    velocity_in_yaw_frame_m_s: Vec3
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    heading_deg: float
    body_rates_rad_s: Vec3
    battery: float
    @property
    def altitude_m(self) -> float: ...

class Area:
    """An area to explore: a rectangle on the ground."""
    id: int
    center_m: Tuple[float, float]
    size_m: Tuple[float, float]
    heading_deg: float

class PictureId:
    """A picture's id: the UAV that took it and its running number there."""
    agent: int
    seq: int
    def __init__(self, agent: int, seq: int) -> None: ...

class Camera:
    """The UAV's downward camera."""
    fov_deg: float
    cell_size_m: float
    interval_s: float
    min_altitude_m: float
    def take_picture(self) -> PictureId: ...
    def half_footprint_m(self, altitude_m: float) -> float: ...

class Random:
    """The agent's random stream, seeded from (mission seed, agent id)."""
    def random(self) -> float: ...
    def uniform(self, low: float, high: float) -> float: ...
    def gauss(self, mu: float = 0.0, sigma: float = 1.0) -> float: ...
    def chance(self, p: float) -> bool: ...

class Message:
    """A message delivered this tick."""
    sender: int
    channel: str
    broadcast: bool
    sent_tick: int
    data: bytes
    def json(self) -> Any: ...

class Report:
    """A picture report delivered this tick."""
    sender: int
    sent_tick: int
    ids: List[PictureId]
    note: Any

class Radio:
    """The agent's radio: messages are bytes or any JSON-serialisable value."""
    inbox: List[Message]
    frames_left: int
    has_base_station: bool
    def broadcast(self, message: Any) -> None: ...
    def send_to(self, agent_id: int, message: Any) -> None: ...
    def send_to_base(self, message: Any) -> None: ...
    def report_to_base(self, ids: List[PictureId], note: Any = None) -> None: ...
    def reports(self) -> List[Report]: ...

class AgentContext:
    """What every behaviour's context holds, a UAV's and the base station's alike."""
    tick: int
    time_s: float
    agent_id: int
    params: dict
    areas: List[Area]
    camera: Camera
    radio: Radio
    rng: Random

class Context(AgentContext):
    """Everything a UAV's behaviour may look at during one step."""
    state: State
    sensors: Optional["Sensors"]
    """This tick's raw sensor readings; None with ideal sensors (``state`` is then exact)."""

class Sensors:
    """The raw readings of a UAV's sensors at one tick: the IMU every tick, the others only
    at the ticks their readings arrive (None otherwise)."""
    gyro_rad_s: Vec3
    """Angular rate, body frame (x forward, y left, z up), rad/s."""
    accel_m_s2: Vec3
    """Specific force (acceleration less gravity), body frame, m/s²; +g up at rest."""
    fix_position_m: Optional[Vec3]
    """A position fix delivered this tick, world frame, m."""
    fix_velocity_m_s: Optional[Vec3]
    """The fix's velocity, world frame, m/s, when the sensor gives one."""
    fix_age_s: Optional[float]
    """How long before this tick the fix describes (its latency), s."""
    baro_altitude_m: Optional[float]
    """Barometric altitude above z = 0, m."""
    yaw_rad: Optional[float]
    """The heading sensor's yaw, rad counter-clockwise from east."""
    @property
    def heading_deg(self) -> Optional[float]:
        """The heading reading as degrees clockwise from north."""
        ...

class StationContext(AgentContext):
    """Everything the base station's behaviour may look at during one step."""
    position_m: Vec3

class Observer(Iterator[dict]):
    """The states of a running simulation, one dict per new state seen."""
    def __iter__(self) -> "Observer": ...
    def __next__(self) -> dict: ...

def observe(run_name: str, every_s: float = 0.0) -> Observer: ...
def run_agent(uav_class: Optional[Type[Any]], station_class: Optional[Type[Any]]) -> int: ...
def _say_last_words(text: str) -> None: ...
def yaw_from_heading_deg(heading_deg: float) -> float: ...
def heading_deg_from_yaw(yaw_rad: float) -> float: ...
