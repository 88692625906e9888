"""Per-tick cost of Python behaviours against Rust ones, and memory per agent process.

    UAVSIM_EXE=target/release/uavsim python python/bench/bench_python.py [--agents 1,10,50]
        [--seconds 10] [--repeat 3]

For each swarm size N it flies the same hover mission four ways — the built-in Rust `hover`
and `examples/python/hover.py`, each at behaviourRate 400 and 50 — and prints the world's
per-tick cost (the best of `--repeat` runs, from timing.json), the ratio Python / Rust at
the same rate, and the peak resident memory of the largest agent process. A benchmark, not a
test: the figures depend on the machine.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
HOVER_PY = HERE.parent.parent / "examples" / "python" / "hover.py"


def mission(n: int, behaviour: str, rate: int, seconds: float) -> str:
    lines = [
        "[Global]",
        f"behaviour={behaviour}",
        f"duration={seconds}",
        f"behaviourRate={rate}",
        "radio=false",
        "[Behaviour]",
        "altitude=1.5",
        "[UavAgents]",
        f"size={n}",
    ]
    for i in range(1, n + 1):
        lines += [f"{i}\\agentId={i}", f"{i}\\initialPos=@Point({(i - 1) % 10 * 2} {(i - 1) // 10 * 2})"]
    return "\n".join(lines) + "\n"


def run(exe: str, folder: Path, text: str) -> dict:
    path = folder / "m.ini"
    path.write_text(text)
    out = folder / "out"
    done = subprocess.run([exe, "run", str(path), "--quiet", "--out", str(out)], capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"uavsim run failed: {done.stderr}")
    timing = json.loads((out / "timing.json").read_text())
    summary = json.loads((out / "summary.json").read_text())
    alive = sum(1 for a in summary["agents"] if a["status"] == "alive")
    if alive != len(summary["agents"]):
        sys.exit(f"only {alive} of {len(summary['agents'])} UAVs alive: {summary['agents']}")
    return timing


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", default="1,10,50")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    exe = os.environ.get("UAVSIM_EXE", "uavsim")
    os.environ.setdefault("UAVSIM_PYTHON", sys.executable)
    print(f"hover, {args.seconds:g} s simulated, best of {args.repeat}; per-tick cost of the world, µs")
    print(f"{'N':>4} {'rate Hz':>8} {'Rust µs':>9} {'Python µs':>10} {'Py/Rust':>8} {'Rust agent MB':>14} {'Py agent MB':>12}")
    for n in [int(x) for x in args.agents.split(",")]:
        for rate in (400, 50):
            best = {}
            for kind, behaviour in (("rust", "hover"), ("python", "hover.py")):
                runs = []
                for _ in range(args.repeat):
                    with tempfile.TemporaryDirectory() as d:
                        if kind == "python":
                            (Path(d) / "hover.py").write_text(HOVER_PY.read_text())
                        runs.append(run(exe, Path(d), mission(n, behaviour, rate, args.seconds)))
                best[kind] = min(runs, key=lambda t: t["per_tick_us"])
            r, p = best["rust"], best["python"]
            print(
                f"{n:>4} {rate:>8} {r['per_tick_us']:>9.1f} {p['per_tick_us']:>10.1f} "
                f"{p['per_tick_us'] / r['per_tick_us']:>8.2f} {r['agent_peak_rss_bytes'] / 1e6:>14.1f} "
                f"{p['agent_peak_rss_bytes'] / 1e6:>12.1f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
