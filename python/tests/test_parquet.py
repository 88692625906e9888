"""``trajectories.parquet`` (``uavsim convert RESULTS --to parquet``) read by pyarrow: the same
columns as ``trajectories.csv``, typed (``agent_id`` an unsigned integer, ``status`` a
string, every other column a float), and every value the CSV's, bit for bit; its rows by
UAV, then time."""

import csv
import os
import subprocess
from pathlib import Path

import pytest

import uavsim

pq = pytest.importorskip("pyarrow.parquet")
import pyarrow as pa  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent.parent / "configs"


def converter(exe: str) -> Path:
    """``uavsim-convert``, built beside ``uavsim`` (``cargo test --workspace`` builds it)."""
    path = Path(exe).with_name("uavsim-convert")
    if not path.is_file():
        message = f"{path} is not built: cargo build --release -p uavsim-convert"
        if os.environ.get("UAVSIM_REQUIRE_ALL_TESTS") == "1":
            pytest.fail(message)
        pytest.skip(message)
    return path


def convert(exe: str, results: Path) -> subprocess.CompletedProcess:
    converter(exe)
    return subprocess.run(
        [exe, "convert", str(results), "--to", "parquet"], capture_output=True, text=True
    )


@pytest.mark.parametrize("config", ["flocking_wind.ini", "faults_demo.ini"])
def test_parquet_equals_the_csv(exe, prefix, tmp_path, config):
    # With sensors (estimate columns, some empty) and with deaths (tracks that stop).
    run = uavsim.run_mission(CONFIGS / config, out=tmp_path / "r", duration=8)
    done = convert(exe, run.out)
    assert done.returncode == 0, done.stderr
    table = pq.read_table(run.out / "trajectories.parquet")
    with open(run.out / "trajectories.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    assert table.column_names == header
    assert table.num_rows == len(rows)
    for name in header:
        t = table.schema.field(name).type
        if name == "agent_id":
            assert t == pa.uint32()
        elif name == "status":
            assert pa.types.is_dictionary(t) and t.value_type == pa.string()
        else:
            assert t == pa.float64(), name
    # The file's rows go by UAV, then time (one row group here): sorted the same way, the
    # CSV's rows are the file's, one for one.
    columns = {name: table.column(name).to_pylist() for name in header}
    rows.sort(key=lambda r: (int(r[1]), float(r[0])))
    for i, row in enumerate(rows):
        for name, text in zip(header, row):
            value = columns[name][i]
            if name == "agent_id":
                assert value == int(text)
            elif name == "status":
                assert value == text
            elif text == "":
                # An estimate the UAV did not send.
                assert name.startswith("est_") and value is None, (i, name)
            else:
                # Python's float() rounds correctly, as the converter's parse does.
                assert value == float(text), (i, name, text, value)
    # pandas reads it typed, and sorting by time gives the CSV's order back.
    pd = pytest.importorskip("pandas")
    frame = pd.read_parquet(run.out / "trajectories.parquet").sort_values(
        ["time_s", "agent_id"], kind="stable"
    )
    assert str(frame["x_m"].dtype) == "float64"
    by_time = sorted(rows, key=lambda r: (float(r[0]), int(r[1])))
    assert frame["agent_id"].tolist() == [int(r[1]) for r in by_time]
    if "est_x_m" in header:
        assert table.schema.field("est_x_m").nullable
        assert not table.schema.field("x_m").nullable
    # The statuses as the CSV has them (rows are of live UAVs: the dead's rows stop).
    assert set(columns["status"]) == {r[2] for r in rows}


def test_a_folder_without_trajectories_is_refused(exe, tmp_path):
    done = convert(exe, tmp_path)
    assert done.returncode == 2
    assert "is not a run's results folder" in done.stderr
