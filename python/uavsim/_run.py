"""``uavsim.run_mission``: a whole run from Python, with its summary and trajectories back.

The run is an ordinary ``uavsim run`` (the simulator's own executable, found through
``UAVSIM_EXE`` or on ``PATH``), so its results are the same bytes as from the command line.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Union

#: Names the ``uavsim`` executable, instead of the one on ``PATH``.
EXE_ENV = "UAVSIM_EXE"


class RunError(Exception):
    """A run that could not be made: no ``uavsim`` executable, a mission or argument it
    refused (the message is uavsim's), or a run that left no results."""


@dataclass
class RunResult:
    """What a run wrote: its ``summary.json`` as a dict, ``trajectories.csv`` as rows (one
    dict per UAV per sample, numbers as floats and ints), and the results folder."""

    summary: Dict[str, Any]
    trajectories: List[Dict[str, Any]] = field(repr=False)
    out: Path
    exit_code: int


def uavsim_exe() -> str:
    """The ``uavsim`` executable: ``UAVSIM_EXE``, else ``uavsim`` on ``PATH``."""
    named = os.environ.get(EXE_ENV)
    if named:
        if not Path(named).is_file():
            raise RunError(f"{EXE_ENV}={named} names no file")
        return named
    found = shutil.which("uavsim")
    if found is None:
        raise RunError(
            "no uavsim executable: build it (cargo build --release in the uavsim checkout) "
            f"and put target/release on PATH, or set {EXE_ENV} to its path"
        )
    return found


def _typed(value: str) -> Any:
    for kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            pass
    return value


def read_trajectories(path: Union[str, Path]) -> List[Dict[str, Any]]:
    """``trajectories.csv`` as a list of dicts (a pandas DataFrame takes it as it is)."""
    with open(path, newline="", encoding="utf-8") as f:
        return [{k: _typed(v) for k, v in row.items()} for row in csv.DictReader(f)]


def run_mission(
    path: Union[str, os.PathLike],
    *,
    seed: Optional[int] = None,
    duration: Optional[float] = None,
    out: Optional[Union[str, os.PathLike]] = None,
    set: Optional[Mapping[str, Any]] = None,
    start: bool = True,
    name: Optional[str] = None,
    timeout_s: Optional[float] = None,
) -> RunResult:
    """Runs the mission file at ``path`` headless and returns its results.

    ``seed`` and ``duration`` (simulated seconds) override the mission's; ``set`` gives
    mission values as ``{"Global.longLoss": 0.4}`` (``uavsim run --set``); ``out`` is the
    results folder (default: a new temporary one); ``start`` starts a mission that says
    ``autoStart=false`` at once. A run that fails (its radio died, say) still returns, with
    ``summary["end"] == "failed"``; a mission uavsim refuses raises RunError with its words.
    """
    exe = uavsim_exe()
    folder = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix="uavsim-run-"))
    args = [exe, "run", os.fspath(path), "--quiet", "--out", os.fspath(folder)]
    if seed is not None:
        args += ["--seed", str(int(seed))]
    if duration is not None:
        args += ["--duration", repr(float(duration))]
    for key, value in (set or {}).items():
        text = json.dumps(value) if isinstance(value, bool) else str(value)
        args += ["--set", f"{key}={text}"]
    if start:
        args.append("--start")
    if name is not None:
        args += ["--name", name]
    done = subprocess.run(args, capture_output=True, text=True, timeout=timeout_s)
    if done.returncode == 2:
        raise RunError(done.stderr.strip().removeprefix("uavsim: error: "))
    summary_path = folder / "summary.json"
    if not summary_path.is_file():
        raise RunError(
            f"the run left no results (exit code {done.returncode}): {done.stderr.strip()}"
        )
    with open(summary_path, encoding="utf-8") as f:
        summary = json.load(f)
    trajectories = read_trajectories(folder / "trajectories.csv")
    return RunResult(summary, trajectories, folder, done.returncode)
