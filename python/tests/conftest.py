"""Fixtures for the tests that run real missions: the ``uavsim`` executable (``UAVSIM_EXE``,
else on ``PATH``), a private iceoryx2 prefix per test and the check that it left nothing in
``/dev/shm``, and mission files written on the fly."""

import itertools
import os
import shutil
import sys
from pathlib import Path

import pytest

import uavsim

_counter = itertools.count()
HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent.parent / "examples" / "python"


@pytest.fixture
def exe() -> str:
    try:
        return uavsim._run.uavsim_exe()
    except uavsim.RunError as e:
        pytest.fail(f"these tests run the simulator: {e}")


@pytest.fixture
def prefix(monkeypatch):
    """A private iceoryx2 prefix; nothing of it may be left in /dev/shm afterwards."""
    name = f"pt{os.getpid()}x{next(_counter)}_"
    monkeypatch.setenv("UAVSIM_IPC_PREFIX", name)
    # The agents run the interpreter that runs the tests (its venv has the package).
    monkeypatch.setenv("UAVSIM_PYTHON", sys.executable)
    yield name
    left = [
        f
        for f in os.listdir("/dev/shm")
        if f.startswith(name) and not f.endswith("global_mgmt")
    ]
    for f in os.listdir("/dev/shm"):
        if f.startswith(name) and f.endswith("global_mgmt"):
            os.remove(os.path.join("/dev/shm", f))
    assert not left, f"left in /dev/shm: {left}"


@pytest.fixture
def mission(tmp_path):
    """Writes a mission file (and behaviour files beside it) into the test's folder."""

    def write(text: str, **files: str) -> Path:
        for name, source in files.items():
            (tmp_path / name).write_text(source)
        path = tmp_path / "m.ini"
        path.write_text(text)
        return path

    return write


def uavs(n: int, spacing_m: float = 3.0, extra=None) -> str:
    """An ``[UavAgents]`` section of ``n`` UAVs in a row; ``extra`` maps an index to lines."""
    lines = ["[UavAgents]", f"size={n}"]
    for i in range(1, n + 1):
        lines += [f"{i}\\agentId={i}", f"{i}\\initialPos=@Point({(i - 1) * spacing_m} 0)"]
        lines += (extra or {}).get(i, [])
    return "\n".join(lines) + "\n"


def copy_example(name: str, to: Path) -> Path:
    for f in EXAMPLES.iterdir():
        shutil.copy(f, to / f.name)
    return to / name
