"""The two base classes a behaviour file subclasses, and how a file's classes are found."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Optional, Tuple, Type

if TYPE_CHECKING:
    from ._uavsim import Context, StationContext
    from . import Setpoint


class Behaviour:
    """A UAV's behaviour: ``init`` once, ``step`` every step, ``finish`` at the end.

    It sees only its own UAV (``ctx.state``), the tick and time, its parameters, the areas,
    its radio, camera and random stream: never the world. The class is made with no
    arguments, once per UAV process.
    """

    def init(self, ctx: "Context") -> None:
        """Called once, with the first state, before the first ``step``."""

    def step(self, ctx: "Context") -> "Setpoint":
        """The setpoint for this step: one of the five control modes' classes."""
        raise NotImplementedError("a uavsim.Behaviour must define step(self, ctx)")

    def finish(self, ctx: "Context") -> None:
        """Called once when the run reaches its end (not when it is interrupted)."""


class Station:
    """The base station's behaviour: it has no body, so ``step`` returns nothing and acts
    through ``ctx.radio``."""

    def init(self, ctx: "StationContext") -> None:
        """Called once, before the first ``step``."""

    def step(self, ctx: "StationContext") -> None:
        """One step: read the inbox, send."""

    def finish(self, ctx: "StationContext") -> None:
        """Called once when the run reaches its end (not when it is interrupted)."""


class BehaviourFileError(Exception):
    """A behaviour file that cannot run: it does not load, or defines no behaviour class."""


def load_classes(path: str) -> Tuple[Optional[Type[Behaviour]], Optional[Type[Station]]]:
    """Imports the behaviour file at ``path`` and returns its ``Behaviour`` and ``Station``
    subclasses (None where it defines none). A file with two of one kind is refused."""
    file = Path(path)
    if not file.is_file():
        raise BehaviourFileError(f"no such file: {path}")
    name = "uavsim_behaviour_" + "".join(c if c.isalnum() else "_" for c in file.stem)
    spec = importlib.util.spec_from_file_location(name, file)
    if spec is None or spec.loader is None:
        raise BehaviourFileError(f"cannot load {path} as a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    # The file's own folder first, so that it may import modules beside it.
    sys.path.insert(0, str(file.resolve().parent))
    spec.loader.exec_module(module)
    found = {Behaviour: [], Station: []}
    for value in vars(module).values():
        if not isinstance(value, type) or value.__module__ != name:
            continue
        for base in (Behaviour, Station):
            if issubclass(value, base) and value is not base:
                found[base].append(value)
    for base, classes in found.items():
        if len(classes) > 1:
            names = ", ".join(c.__name__ for c in classes)
            raise BehaviourFileError(
                f"defines {len(classes)} uavsim.{base.__name__} classes ({names}): keep one per file"
            )
    uav = found[Behaviour][0] if found[Behaviour] else None
    station = found[Station][0] if found[Station] else None
    return uav, station
