"""uavsim in Python: behaviours for UAVs and base stations, and runs from a notebook.

A behaviour is a class in a file that a mission names by path
(``1\\behaviour=behaviours/circle.py``). Every UAV is still its own OS process: the world
starts ``python -m uavsim._agent FILE``, and the Rust agent runtime in this package's
extension module (lockstep, flight controller, radio, camera, watchdog) calls the class's
``init``, ``step`` and ``finish`` each tick. A Python exception ends that UAV alone
(``crashed``, cause ``software``) and the run goes on.

    import uavsim

    class Hover(uavsim.Behaviour):
        def init(self, ctx):
            self.altitude_m = ctx.params.get("altitude", 1.0)

        def step(self, ctx):
            return uavsim.GroundSpeedAndAltitude(altitude_m=self.altitude_m)
"""

from ._uavsim import (
    AgentContext,
    Area,
    Attitude,
    Camera,
    CameraError,
    Context,
    GroundSpeedAltitudeAndHeading,
    GroundSpeedAndAltitude,
    GroundSpeedAndVertSpeed,
    Manual,
    Message,
    Observer,
    PictureId,
    Radio,
    RadioError,
    Random,
    Report,
    Sensors,
    State,
    StationContext,
    heading_deg_from_yaw,
    observe,
    yaw_from_heading_deg,
)
from typing import Union

#: What ``Behaviour.step`` returns: one of the five control modes.
Setpoint = Union[
    Manual, Attitude, GroundSpeedAndVertSpeed, GroundSpeedAndAltitude, GroundSpeedAltitudeAndHeading
]

from ._behaviour import Behaviour, Station  # noqa: E402
from ._run import RunError, RunResult, run_mission  # noqa: E402

__all__ = [
    "AgentContext",
    "Area",
    "Attitude",
    "Behaviour",
    "Camera",
    "CameraError",
    "Context",
    "GroundSpeedAltitudeAndHeading",
    "GroundSpeedAndAltitude",
    "GroundSpeedAndVertSpeed",
    "Manual",
    "Message",
    "Observer",
    "PictureId",
    "Radio",
    "RadioError",
    "Random",
    "Report",
    "RunError",
    "RunResult",
    "Setpoint",
    "Sensors",
    "State",
    "Station",
    "StationContext",
    "heading_deg_from_yaw",
    "observe",
    "run_mission",
    "yaw_from_heading_deg",
]
