"""Behaviour files: found classes, and the refusals ``uavsim check`` reports."""

import pytest

from uavsim import _check
from uavsim._behaviour import BehaviourFileError, load_classes

GOOD = """
import uavsim
class Up(uavsim.Behaviour):
    def step(self, ctx):
        return uavsim.GroundSpeedAndVertSpeed(vz_m_s=0.5)
class Base(uavsim.Station):
    pass
"""


def test_the_classes_of_a_file(tmp_path):
    f = tmp_path / "b.py"
    f.write_text(GOOD)
    uav, station = load_classes(str(f))
    assert (uav.__name__, station.__name__) == ("Up", "Base")
    assert _check.problem(str(f), "uav") == ""
    assert _check.problem(str(f), "station") == ""


@pytest.mark.parametrize(
    "source, role, expected",
    [
        ("def f(:\n", "uav", "line 1: SyntaxError"),
        ("import uavsim\n", "uav", "defines no behaviour class"),
        (GOOD.replace("class Base(uavsim.Station):\n    pass\n", ""), "station", "no base station class"),
        ("raise RuntimeError('no import for you')\n", "uav", "raises when imported: RuntimeError: no import for you"),
        (GOOD + "class Down(uavsim.Behaviour):\n    pass\n", "uav", "defines 2 uavsim.Behaviour classes (Up, Down)"),
    ],
)
def test_files_that_cannot_run_are_refused(tmp_path, source, role, expected):
    f = tmp_path / "b.py"
    f.write_text(source)
    assert expected in _check.problem(str(f), role)


def test_a_missing_file(tmp_path):
    with pytest.raises(BehaviourFileError, match="no such file"):
        load_classes(str(tmp_path / "none.py"))
    assert "cannot be read" in _check.problem(str(tmp_path / "none.py"), "uav")
