"""``run.mcap`` read by the official MCAP reader (``mcap`` from PyPI): every message of every
channel decodes, and says what ``trajectories.csv`` and ``summary.json`` say; two runs give
the same bytes; a world killed mid-run leaves a log readable up to its last flush."""

import base64
import csv
import io
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

import uavsim

mcap_reader = pytest.importorskip("mcap.reader")
from mcap.stream_reader import StreamReader  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent.parent / "configs"
NS = 1_000_000_000


def read_csv(path: Path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def messages(path: Path):
    """(topic, schema name, log time, decoded JSON) of every message, in log time order;
    the reader checks every CRC."""
    with open(path, "rb") as f:
        reader = mcap_reader.make_reader(f, validate_crcs=True)
        out = [
            (c.topic, s.name if s else None, m.log_time, json.loads(m.data))
            for s, c, m in reader.iter_messages(log_time_order=True)
        ]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        summary = reader.get_summary()
    return out, metadata, summary


def test_every_channel_decodes_and_agrees_with_the_csv_and_the_summary(exe, prefix, tmp_path):
    # Collisions, terrain, obstacles, a battery fault, a radio: most channels have something.
    run = uavsim.run_mission(
        CONFIGS / "faults_demo.ini", out=tmp_path / "r", duration=12, set={"Global.mcap": True}
    )
    log = run.out / "run.mcap"
    msgs, metadata, summary = messages(log)
    topics = {t for t, *_ in msgs}
    assert {"/tf", "/scene/world", "/scene/uavs", "/events", "/radio"} <= topics
    ids = [a["id"] for a in run.summary["agents"]]
    assert {f"/uav/{i}/state" for i in ids} <= topics
    # Channels in their fixed order, each with its schema.
    assert [c.topic for c in summary.channels.values()][:5] == [
        "/tf",
        "/scene/world",
        "/scene/uavs",
        "/events",
        "/radio",
    ]
    schemas = {t: s for t, s, *_ in msgs}
    assert schemas["/tf"] == "foxglove.FrameTransforms"
    assert schemas["/scene/world"] == schemas["/scene/uavs"] == "foxglove.SceneUpdate"
    assert schemas["/events"] == "foxglove.Log"
    assert schemas["/uav/1/state"] == "uavsim.UavState"
    assert summary.statistics.message_count == len(msgs)

    # Every trajectory row is a state message with the same numbers, at its time.
    rows = read_csv(run.out / "trajectories.csv")
    states = [(t, d) for topic, _, t, d in msgs if topic.endswith("/state")]
    assert len(states) == len(rows)
    by_key = {(d["agent_id"], t): d for t, d in states}
    for row in rows:
        t = round(float(row["time_s"]) * NS)
        d = by_key[(int(row["agent_id"]), t)]
        assert d["time_s"] == float(row["time_s"])
        assert d["status"] == row["status"]
        assert [d["position_m"][k] for k in "xyz"] == [float(row[f"{k}_m"]) for k in "xyz"]
        assert [d["velocity_m_s"][k] for k in "xyz"] == [
            float(row[f"v{k}_m_s"]) for k in "xyz"
        ]
        for key in ["roll_deg", "pitch_deg", "heading_deg", "battery"]:
            assert d[key] == float(row[key]), key
        assert d["altitude_m"] == float(row["z_m"])

    # Every transform is a row's position, exact where the CSV rounds to 0.1 mm.
    tfs = [(t, d) for topic, _, t, d in msgs if topic == "/tf"]
    times = sorted({round(float(r["time_s"]) * NS) for r in rows})
    assert [t for t, _ in tfs] == times
    pos = {(int(r["agent_id"]), round(float(r["time_s"]) * NS)): r for r in rows}
    n = 0
    for t, d in tfs:
        for tf in d["transforms"]:
            assert tf["parent_frame_id"] == "world"
            assert tf["timestamp"] == {"sec": t // NS, "nsec": t % NS}
            r = pos[(int(tf["child_frame_id"].removeprefix("uav_")), t)]
            for k in "xyz":
                assert abs(tf["translation"][k] - float(r[f"{k}_m"])) <= 5.1e-5
            q = tf["rotation"]
            assert abs(sum(q[k] ** 2 for k in "xyzw") - 1) < 1e-9
            n += 1
    assert n == len(rows)

    # Every death and every fault of the summary is a log message at its tick.
    events = [(t, d) for topic, _, t, d in msgs if topic == "/events"]
    dead = [a for a in run.summary["agents"] if a["status"] != "alive"]
    assert dead, "faults_demo loses UAVs within 12 s"
    for a in dead:
        t = a["death_tick"] * 2_500_000
        said = [d for tt, d in events if tt == t and d["message"].startswith(f"agent {a['id']} ")]
        assert len(said) == 1, (a["id"], events)
        assert a["status"] in said[0]["message"] and a["cause"] in said[0]["message"]
        assert said[0]["level"] == 4
    faults = [(a["id"], f) for a in run.summary["agents"] for f in a["faults"]]
    assert faults
    for agent, f in faults:
        said = [
            d
            for tt, d in events
            if tt == f["tick"] * 2_500_000
            and d["message"].startswith(f"fault {f['kind']}")
            and f"UAV {agent} " in d["message"]
        ]
        assert len(said) == 1, (agent, f)
    # The dead are drawn grey with their cause, after their death.
    last_scene = [d for topic, _, _, d in msgs if topic == "/scene/uavs"][-1]
    drawn = {e["id"]: e for e in last_scene["entities"]}
    for a in dead:
        e = drawn[f"uav_{a['id']}"]
        assert e["frame_locked"] and e["frame_id"] == f"uav_{a['id']}"
        assert e["texts"][0]["text"].startswith(f"{a['id']} {a['status']}: {a['cause']}")
    # The world: terrain and obstacles as triangles (three indices each).
    world = [d for topic, _, _, d in msgs if topic == "/scene/world"]
    assert len(world) == 1
    entities = {e["id"]: e for e in world[0]["entities"]}
    assert "terrain" in entities and any(k.startswith("obstacle_") for k in entities)
    for e in entities.values():
        for tri in e["triangles"]:
            assert len(tri["indices"]) % 3 == 0
            assert max(tri["indices"]) < len(tri["points"])
    # The radio's counters of the last sample, at the run's last tick, are the summary's.
    radio = [(t, d) for topic, _, t, d in msgs if topic == "/radio"]
    t, last = radio[-1]
    assert t == run.summary["ticks"] * 2_500_000
    totals = run.summary["radio_totals"]
    assert [a["agent_id"] for a in last["agents"]] == ids
    for a, record in zip(last["agents"], run.summary["agents"]):
        for key in ["sent", "delivered", "received"]:
            assert a[key] == record["radio"][key], (a, key)
    assert last["sent"] == totals["sent"]

    # The summary and the mission as metadata: the files' contents.
    assert metadata["summary"]["summary.json"] == (run.out / "summary.json").read_text()
    assert json.loads(metadata["mission"]["mission.json"]) == json.loads(
        (run.out / "mission.json").read_text()
    )


def test_coverage_grids_estimates_and_wind(exe, prefix, tmp_path):
    run = uavsim.run_mission(
        CONFIGS / "flocking_wind.ini", out=tmp_path / "w", duration=6, set={"Global.mcap": True}
    )
    msgs, _, _ = messages(run.out / "run.mcap")
    grids = [(t, d) for topic, _, t, d in msgs if topic.startswith("/coverage/area_")]
    # One grid a second, from 0.
    assert [t for t, _ in grids] == [k * NS for k in range(len(grids))] and len(grids) >= 6
    g = grids[-1][1]
    cells = base64.b64decode(g["data"])
    assert len(cells) % g["column_count"] == 0 and g["row_stride"] == g["column_count"]
    assert set(cells) <= {0, 1, 2, 3}
    assert g["fields"] == [{"name": "coverage", "offset": 0, "type": 1}]
    # With sensors: estimates beside the truth, one pose per UAV that sent one.
    estimates = [d for topic, _, _, d in msgs if topic == "/estimates"]
    assert estimates and all(d["frame_id"] == "world" for d in estimates)
    assert max(len(d["poses"]) for d in estimates) == len(run.summary["agents"])
    states = [d for topic, _, _, d in msgs if topic == "/uav/1/state"]
    assert any("estimation_error_m" in d for d in states)
    # With wind: arrows at the UAVs.
    wind = [d for topic, _, _, d in msgs if topic == "/scene/wind"]
    assert wind and any(d["entities"][0]["arrows"] for d in wind)
    # The shipped Foxglove layout names only topics and fields this log has.
    layout = json.loads((CONFIGS.parent / "docs" / "foxglove" / "uavsim-layout.json").read_text())
    topics = {t for t, *_ in msgs}
    for panel in layout["configById"].values():
        for topic in panel.get("topics", {}):
            assert topic in topics, topic
        for path in panel.get("paths", []):
            topic, field = path["value"].split(".", 1)
            assert topic in topics and field in states[0], path
        if "topicPath" in panel:
            assert panel["topicPath"] in topics
    assert layout["configById"]["3D!uavsim"]["followTf"] == "uav_1"


def test_radio_links_are_lines_between_the_agents_that_heard_each_other(exe, prefix, tmp_path):
    # The flock talks on the short range, and uploads to the base station on the long one.
    run = uavsim.run_mission(
        CONFIGS / "flocking.ini", out=tmp_path / "l", duration=8, set={"Global.mcap": True}
    )
    msgs, _, _ = messages(run.out / "run.mcap")
    links = [(t, d["entities"][0]) for topic, _, t, d in msgs if topic == "/radio/links"]
    rows = read_csv(run.out / "trajectories.csv")
    # One scene a sample, as the transforms.
    assert len(links) == len([m for m in msgs if m[0] == "/tf"])
    at = {}
    for r in rows:
        at.setdefault(round(float(r["time_s"]) * 10), []).append(
            (float(r["x_m"]), float(r["y_m"]), float(r["z_m"]))
        )
    mission = json.loads((run.out / "mission.json").read_text())
    mast = tuple(mission["base_station"]["position_m"])
    drawn_any = False
    to_base = False
    for t, e in links:
        meta = {kv["key"]: int(kv["value"]) for kv in e["metadata"]}
        points = e["lines"][0]["points"]
        assert e["lines"][0]["type"] == 2  # a line list: a pair of points a line
        assert len(points) == 2 * meta["drawn"] and meta["drawn"] <= meta["links"]
        drawn_any |= meta["drawn"] > 0
        ends = at[round(t / NS * 10)] + [mast]
        for p in points:
            q = (p["x"], p["y"], p["z"])
            # Ends to the millimetre, against the CSV's tenth of a millimetre.
            assert any(max(abs(a - b) for a, b in zip(q, end)) <= 6e-4 for end in ends), (t, q)
            to_base |= max(abs(a - b) for a, b in zip(q, mast)) <= 5e-4
    assert drawn_any and to_base


def test_two_runs_give_the_same_log_and_the_log_changes_no_other_file(exe, prefix, tmp_path):
    # Ten UAVs take their first pictures at the same tick: the events of one tick come in
    # whatever order the commands arrived, and must still be written in one order.
    path = CONFIGS / "flocking.ini"
    on = {"Global.mcap": True}
    a = uavsim.run_mission(path, out=tmp_path / "a", duration=6, set=on)
    b = uavsim.run_mission(path, out=tmp_path / "b", duration=6, set=on)
    off = uavsim.run_mission(path, out=tmp_path / "off", duration=6)
    assert (a.out / "run.mcap").read_bytes() == (b.out / "run.mcap").read_bytes()
    assert not (off.out / "run.mcap").exists()
    for name in sorted(os.listdir(off.out)):
        if name not in ("timing.json", "mission.json"):
            assert (a.out / name).read_bytes() == (off.out / name).read_bytes(), name
    mission_on = json.loads((a.out / "mission.json").read_text())
    assert mission_on.pop("mcap") is True
    assert mission_on == json.loads((off.out / "mission.json").read_text())


def stream_until_cut(path: Path):
    """The messages a lenient reader gets from a file cut short: records are read in order
    until the first one that is not whole."""
    out = []
    with open(path, "rb") as f:
        data = f.read()
    try:
        for record in StreamReader(io.BytesIO(data), skip_magic=False).records:
            if type(record).__name__ == "Message":
                out.append((record.channel_id, record.log_time, json.loads(record.data)))
    except Exception as e:  # the cut: an incomplete record
        return out, e
    return out, None


def test_a_killed_world_leaves_a_log_read_up_to_its_last_flush(exe, prefix, tmp_path, mission):
    path = mission(
        "[Global]\nmissionType=uav/hover\nduration=30\nmcap=true\n"
        "[UavAgents]\nsize=2\n1\\agentId=1\n1\\initialPos=@Point(0 0)\n"
        "2\\agentId=2\n2\\initialPos=@Point(3 0)\n"
    )
    out = tmp_path / "k"
    run = subprocess.Popen(
        [exe, "run", str(path), "--quiet", "--out", str(out), "--pace", "2", "--name", "mk"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    csv_path = out / "trajectories.csv"
    deadline = time.monotonic() + 60

    def last_row_time():
        try:
            text = csv_path.read_text()
        except FileNotFoundError:
            return None
        lines = text.strip().splitlines()
        return float(lines[-1].split(",")[0]) if len(lines) > 1 and text.endswith("\n") else None

    # Past the first flush (5 s simulated), before the end.
    while (last_row_time() or 0) < 6:
        assert time.monotonic() < deadline, "no flush within 60 s"
        assert run.poll() is None, "the run ended early"
        time.sleep(0.05)
    os.kill(run.pid, signal.SIGKILL)
    run.wait()

    got, cut = stream_until_cut(out / "run.mcap")
    assert cut is not None, "a killed world's log has no end"
    times = [t for _, t, _ in got]
    assert 5 * NS <= max(times) < 30 * NS
    # What was read is what the CSV, flushed at the same ticks, holds.
    rows = read_csv(csv_path)
    states = [d for _, _, d in got if "agent_id" in d and "position_m" in d]
    flushed = {(int(r["agent_id"]), r["time_s"]) for r in rows}
    assert states and all((d["agent_id"], f"{d['time_s']:.4f}") in flushed for d in states)
    # The orphaned agents clean up after the dead world.
    until = time.monotonic() + 10
    while any(f.startswith(prefix) and not f.endswith("global_mgmt") for f in os.listdir("/dev/shm")):
        assert time.monotonic() < until, "shared memory outlived the world by 10 s"
        time.sleep(0.05)
