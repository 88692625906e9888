"""End to end with real processes: Python UAVs in the lockstep, an exception that ends one
UAV only, a mixed Rust/Python radio, the behaviour rate, repeatable results, the check that
refuses bad behaviour files, and the live state of a run."""

import filecmp
import json
import os
import subprocess
import sys
import time

import pytest

import uavsim
from conftest import copy_example, uavs

HOVER = """
import uavsim
class Hover(uavsim.Behaviour):
    def init(self, ctx):
        self.altitude_m = ctx.params["altitude"]
    def step(self, ctx):
        return uavsim.GroundSpeedAndAltitude(altitude_m=self.altitude_m)
"""

BOOM = """
import uavsim
class Boom(uavsim.Behaviour):
    def step(self, ctx):
        if ctx.time_s >= 1.0:
            raise ZeroDivisionError("the behaviour divided by zero at %.1f s" % ctx.time_s)
        return uavsim.GroundSpeedAndAltitude(altitude_m=1.0)
"""


def hover_mission(n, duration_s, extra_global="", extra=None):
    return (
        f"[Global]\nbehaviour=hover.py\nduration={duration_s}\n{extra_global}\n"
        "[Behaviour]\naltitude=1.5\n\n" + uavs(n, extra=extra)
    )


def test_three_python_uavs_hover_within_5_cm(exe, prefix, mission):
    path = mission(hover_mission(3, 10), **{"hover.py": HOVER})
    run = uavsim.run_mission(path, out=path.parent / "r")
    assert run.summary["end"] == "completed"
    assert [a["status"] for a in run.summary["agents"]] == ["alive"] * 3
    late = [r for r in run.trajectories if r["time_s"] >= 5.0]
    assert {r["agent_id"] for r in late} == {1, 2, 3}
    assert max(abs(r["z_m"] - 1.5) for r in late) < 0.05


def fly_with_uav_2_on(mission, n, duration_s, file, source, extra_global=""):
    """Hovering UAVs, UAV 2 flown by the behaviour file ``file`` (``source``): the agents of
    the completed run, by id."""
    path = mission(
        hover_mission(n, duration_s, extra_global, extra={2: [f"2\\behaviour={file}"]}),
        **{"hover.py": HOVER, file: source},
    )
    run = uavsim.run_mission(path, out=path.parent / "r")
    assert run.summary["end"] == "completed"
    return {a["id"]: a for a in run.summary["agents"]}


def test_an_exception_ends_that_uav_alone(exe, prefix, mission):
    agents = fly_with_uav_2_on(mission, 3, 4, "boom.py", BOOM)
    assert (agents[1]["status"], agents[3]["status"]) == ("alive", "alive")
    boom = agents[2]
    assert (boom["status"], boom["cause"]) == ("crashed", "software")
    assert "ZeroDivisionError: the behaviour divided by zero at 1.0 s" in boom["cause_detail"]
    assert boom["death_time_s"] == pytest.approx(1.0)


SENSING = """
import uavsim
class Sensing(uavsim.Behaviour):
    def init(self, ctx):
        self.fixes = 0
        self.baro = 0
    def step(self, ctx):
        s = ctx.sensors
        if ctx.params["expect"] == "none":
            if s is not None:
                raise AssertionError("ideal sensors gave readings: %r" % (s,))
            return uavsim.GroundSpeedAndAltitude(altitude_m=1.0)
        if s is None:
            raise AssertionError("gps sensors gave no readings")
        if len(s.gyro_rad_s) != 3 or not all(isinstance(v, float) for v in s.accel_m_s2):
            raise AssertionError("IMU readings: %r" % (s,))
        if s.fix_position_m is not None:
            self.fixes += 1
            off = max(abs(a - b) for a, b in zip(s.fix_position_m, ctx.state.position_m))
            # The receiver's error is 2.1 m an axis (3.2 m vertically): 20 m is beyond 6 sigma.
            if off > 20.0 or s.fix_age_s < 0.0 or s.fix_velocity_m_s is None:
                raise AssertionError("fix %r against %r" % (s, ctx.state.position_m))
        if s.baro_altitude_m is not None:
            self.baro += 1
        if s.yaw_rad is not None and not 0.0 <= s.heading_deg < 360.0:
            raise AssertionError("heading %r" % (s.heading_deg,))
        if 2.0 <= ctx.time_s < 2.002:
            # gps: 5 fixes and 50 barometer readings a second, the first after its latency.
            if not (7 <= self.fixes <= 11 and 80 <= self.baro <= 101):
                raise AssertionError("%d fixes, %d barometer readings in 2 s" % (self.fixes, self.baro))
        return uavsim.GroundSpeedAndAltitude(altitude_m=1.0)
"""


def test_ctx_sensors_is_none_with_ideal_sensors_and_the_readings_with_gps(exe, prefix, mission):
    text = (
        "[Global]\nbehaviour=sensing.py\nduration=3\n\n"
        + uavs(
            2,
            spacing_m=25.0,
            extra={1: ["1\\expect=none"], 2: ["2\\expect=gps", "2\\sensors=gps"]},
        )
    )
    path = mission(text, **{"sensing.py": SENSING})
    run = uavsim.run_mission(path, out=path.parent / "r")
    for agent in run.summary["agents"]:
        assert agent["status"] == "alive", agent
    assert "est_x_m" in run.trajectories[0]
    errors = {a["id"]: a["estimation_error"] for a in run.summary["agents"]}
    assert errors[1]["max_m"] == 0.0  # ideal: the estimate is the truth
    assert errors[2]["max_m"] > 0.0


def test_python_and_rust_agents_talk_both_ways(exe, prefix, tmp_path):
    path = copy_example("chatter.ini", tmp_path)
    run = uavsim.run_mission(path, out=tmp_path / "r", duration=5)
    base = run.summary["base_station"]["radio"]
    assert base["received"] > 0 and base["received_malformed"] == 0
    assert base["sent"] > 0
    for uav in run.summary["agents"]:
        assert uav["status"] == "alive"
        # Positions from the other two, and the Rust base station's answers.
        assert uav["radio"]["received"] > uav["radio"]["sent"]
        assert uav["radio"]["received_malformed"] == 0


def test_the_behaviour_steps_at_its_rate(exe, prefix, mission):
    checker = HOVER.replace(
        "    def step(self, ctx):\n",
        "    def step(self, ctx):\n"
        "        if hasattr(self, 'last') and ctx.tick - self.last != 8:\n"
        "            raise AssertionError(f'stepped at tick {ctx.tick} after {self.last}')\n"
        "        self.last = ctx.tick\n",
    )
    path = mission(hover_mission(2, 3, "behaviourRate=50"), **{"hover.py": checker})
    run = uavsim.run_mission(path, out=path.parent / "r")
    assert [a["status"] for a in run.summary["agents"]] == ["alive", "alive"]
    assert abs(run.trajectories[-1]["z_m"] - 1.5) < 0.05


def test_two_runs_give_the_same_bytes(exe, prefix, tmp_path):
    path = copy_example("chatter.ini", tmp_path)
    a = uavsim.run_mission(path, out=tmp_path / "a", duration=3)
    b = uavsim.run_mission(path, out=tmp_path / "b", duration=3)
    files = sorted(f for f in os.listdir(a.out) if f != "timing.json")
    assert "trajectories.csv" in files
    match, mismatch, errors = filecmp.cmpfiles(a.out, b.out, files, shallow=False)
    assert (mismatch, errors) == ([], [])


def check(exe, path, **env):
    return subprocess.run(
        [exe, "check", str(path)], capture_output=True, text=True, env={**os.environ, **env}
    )


def test_uavsim_check_refuses_behaviour_files_that_cannot_run(exe, prefix, mission, tmp_path):
    cases = {
        "syntax.py": ("def step(:\n", "line 1: SyntaxError"),
        "empty.py": ("import uavsim\n", "defines no behaviour class"),
    }
    for name, (source, expected) in cases.items():
        path = mission(hover_mission(1, 1).replace("hover.py", name), **{name: source})
        done = check(exe, path)
        assert done.returncode == 2, done.stderr
        assert name in done.stderr and expected in done.stderr, done.stderr
    path = mission(hover_mission(1, 1).replace("hover.py", "missing.py"))
    done = check(exe, path)
    assert done.returncode == 2
    assert "Python behaviour" in done.stderr and "missing.py' cannot be read" in done.stderr
    # An interpreter that cannot import uavsim (no site-packages).
    bare = tmp_path / "bare-python"
    bare.write_text(f"#!/bin/sh\nexec {sys.executable} -S \"$@\"\n")
    bare.chmod(0o755)
    path = mission(hover_mission(1, 1), **{"hover.py": HOVER})
    done = check(exe, path, UAVSIM_PYTHON=str(bare))
    assert done.returncode == 2
    assert "has no uavsim package" in done.stderr and "pip install ./python" in done.stderr
    # And a refused run starts nothing.
    done = subprocess.run(
        [exe, "run", str(path), "--out", str(tmp_path / "never")],
        capture_output=True,
        text=True,
        env={**os.environ, "UAVSIM_PYTHON": str(bare)},
    )
    assert done.returncode == 2 and not (tmp_path / "never").exists()


def test_run_mission_raises_uavsims_refusal(exe, prefix, mission):
    path = mission(hover_mission(1, 1), **{"hover.py": HOVER})
    with pytest.raises(uavsim.RunError, match=r"longLoss: expected a probability"):
        uavsim.run_mission(path, set={"Global.longLoss": 2})


def test_observe_follows_a_running_simulation(exe, prefix, mission):
    path = mission(hover_mission(2, 2), **{"hover.py": HOVER})
    run = subprocess.Popen(
        [exe, "run", str(path), "--quiet", "--pace", "2", "--name", "obs", "--out", str(path.parent / "r")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 20
        while True:
            try:
                states = uavsim.observe("obs", every_s=0.1)
                break
            except ValueError:
                assert time.monotonic() < deadline, "the run never came up"
                time.sleep(0.05)
        seen = list(states)
    finally:
        run.wait(timeout=30)
    ticks = [s["tick"] for s in seen]
    assert ticks == sorted(ticks) and len(ticks) > 5
    assert seen[-1]["phase"] == "finished"
    assert [a["id"] for a in seen[-1]["agents"]] == [1, 2]
    assert seen[-1]["agents"][0]["position_m"][2] > 1.0
    with pytest.raises(ValueError, match="no simulation named 'nope'"):
        uavsim.observe("nope")


TALK = """
import uavsim
EXPECTED_JSON = {"a": [1, 2.5], "b": None, "c": "é"}
class Talk(uavsim.Behaviour):
    def init(self, ctx):
        self.got = 0
        self.p = ctx.params
        assert self.p["gain"] == 2.5 and self.p["loud"] is True, self.p
        assert self.p["route"] == [(0.0, 0.0, 1.0), (2.0, 0.0, 1.0)], self.p["route"]
        assert self.p["label"] == "north side", self.p
    def step(self, ctx):
        if ctx.agent_id == 1:
            ctx.radio.broadcast(b"\\x00\\xffraw")
            ctx.radio.send_to(2, EXPECTED_JSON)
        else:
            for m in ctx.radio.inbox:
                assert m.sender == 1 and m.channel == "short" and m.sent_tick < ctx.tick
                if m.broadcast:
                    assert m.data == b"\\x00\\xffraw", m.data
                else:
                    assert m.json() == EXPECTED_JSON, m.json()
                self.got += 1
            # A finish() that raises only prints: the count is checked while stepping.
            if ctx.tick == 300:
                assert self.got > 500, self.got
        return uavsim.GroundSpeedAndAltitude(altitude_m=1.0)
"""


def test_parameters_and_messages_reach_python_as_written(exe, prefix, mission):
    text = (
        "[Global]\nbehaviour=talk.py\nduration=1\n[Behaviour]\ngain=2.5\nloud=true\n"
        "route=0 0 1, 2 0 1\nlabel=north side\n\n" + uavs(2)
    )
    path = mission(text, **{"talk.py": TALK})
    run = uavsim.run_mission(path, out=path.parent / "r")
    agents = run.summary["agents"]
    assert [a["status"] for a in agents] == ["alive", "alive"], agents
    assert agents[1]["radio"]["received"] > 100


def test_a_behaviour_that_blocks_is_hung_after_the_watchdog(exe, prefix, mission):
    stuck = HOVER.replace(
        "    def step(self, ctx):\n",
        "    def step(self, ctx):\n        if ctx.time_s >= 0.5:\n            import time\n            time.sleep(3600)\n",
    )
    path = mission(
        hover_mission(2, 2, "watchdog=0.5", extra={2: ["2\\behaviour=stuck.py"]}),
        **{"hover.py": HOVER, "stuck.py": stuck},
    )
    run = uavsim.run_mission(path, out=path.parent / "r", timeout_s=60)
    a = {x["id"]: x for x in run.summary["agents"]}
    assert run.summary["end"] == "completed"
    assert (a[1]["status"], a[2]["status"], a[2]["cause"]) == ("alive", "hung", "hung")
    assert a[2]["death_time_s"] == pytest.approx(0.5)


def test_python_behaviours_fly_on_another_host_with_the_same_bytes(exe, prefix, tmp_path):
    """Half the UAVs of the chatter example on a relay ("host" b: another iceoryx2 prefix,
    linked to the world by Zenoh on 127.0.0.1): the results of one host, byte for byte."""
    import socket

    path = copy_example("chatter.ini", tmp_path)
    one = uavsim.run_mission(path, out=tmp_path / "one", duration=3)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        endpoint = f"tcp/127.0.0.1:{s.getsockname()[1]}"
    two = tmp_path / "two"
    world = subprocess.Popen(
        [exe, "run", str(path), "--set", "Global.hosts=world,b", "--listen", endpoint,
         "--out", str(two), "--duration", "3", "--quiet"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )
    relay = subprocess.run(
        [exe, "host", "--connect", endpoint, "--name", "b"],
        capture_output=True, text=True, timeout=60,
        env={**os.environ, "UAVSIM_IPC_PREFIX": prefix + "b_"},
    )
    _, world_err = world.communicate(timeout=60)
    assert world.returncode == 0, world_err
    assert relay.returncode == 0, relay.stderr
    assert "host b joined" in world_err
    files = sorted(f for f in os.listdir(one.out) if f != "timing.json")
    assert "trajectories.csv" in files
    match, mismatch, errors = filecmp.cmpfiles(one.out, two, files, shallow=False)
    assert (mismatch, errors) == ([], [])


STATION = """
import uavsim
class Watch(uavsim.Station):
    def init(self, ctx):
        assert isinstance(ctx, uavsim.AgentContext) and type(ctx) is uavsim.StationContext
        assert ctx.agent_id == 100 and ctx.position_m[:2] == (0.0, -30.0), ctx.position_m
        assert repr(ctx).startswith("StationContext(tick="), repr(ctx)
        self.last = -1
    def step(self, ctx):
        assert ctx.tick > self.last and abs(ctx.time_s - ctx.tick / 400) < 1e-12, ctx.time_s
        self.last = ctx.tick
"""

SEEN = HOVER.replace(
    "    def step(self, ctx):\n",
    "    def step(self, ctx):\n"
    "        assert isinstance(ctx, uavsim.AgentContext) and type(ctx) is uavsim.Context\n"
    "        assert ctx.agent_id == 1 and ctx.state is not None and repr(ctx).startswith('Context(')\n",
)


def test_a_uav_and_a_station_see_their_own_contexts_over_one_base(exe, prefix, mission):
    text = (
        "[Global]\nbehaviour=seen.py\nduration=1\n[Behaviour]\naltitude=1.0\n\n"
        + uavs(1)
        + "\n[BaseStation]\nagentId=100\nposition=@Point(0 -30)\nbehaviour=station.py\n"
    )
    path = mission(text, **{"seen.py": SEEN, "station.py": STATION})
    run = uavsim.run_mission(path, out=path.parent / "r")
    uav, station = run.summary["agents"][0], run.summary["base_station"]
    assert (uav["id"], uav["status"]) == (1, "alive"), uav
    assert (station["id"], station["status"]) == (100, "alive"), station


HOG = HOVER.replace(
    "    def step(self, ctx):\n",
    "    def step(self, ctx):\n"
    "        if ctx.time_s >= 0.5 and not hasattr(self, 'hoard'):\n"
    "            self.hoard = bytearray(512 * 2**20)\n",
)


# Loads in the mission check, fails in its agent: a module that is missing where agents run.
FAILS_IN_ITS_AGENT = HOVER + """
import os
if "UAVSIM_LAST_WORDS_FD" in os.environ:
    raise ImportError("no camera driver in this process")
"""


def test_a_python_agent_that_fails_as_it_loads_is_named_with_its_error(exe, prefix, mission):
    agents = fly_with_uav_2_on(mission, 2, 1, "late.py", FAILS_IN_ITS_AGENT)
    late = agents[2]
    assert (late["status"], late["cause"]) == ("crashed", "crashed"), late
    detail = late["cause_detail"]
    assert detail.startswith("during start-up: process exited with code 1: "), detail
    assert detail.endswith("late.py: raises when imported: ImportError: no camera driver in this process"), detail
    assert agents[1]["status"] == "alive"


def test_a_python_agent_over_its_memory_limit_is_crashed_of_memory(exe, prefix, mission):
    agents = fly_with_uav_2_on(mission, 2, 2, "hog.py", HOG, "agentMemoryLimit=128")
    assert (agents[2]["status"], agents[2]["cause"]) == ("crashed", "memory"), agents[2]
    assert "memory limit of 128 MiB" in agents[2]["cause_detail"], agents[2]
    assert 0.5 <= agents[2]["death_time_s"] < 0.6, agents[2]
    assert agents[1]["status"] == "alive"
