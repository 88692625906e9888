"""A soak of the whole run: faults and observers for a long wall time, and whether what the
machine lends stays flat.

    python3 bench/soak.py [--minutes 30] [--uavs 50] [--exe target/release/uavsim]
        [--every 3] [--viewer] [--out soak-results] [--seed 1]

It flies one hover mission of N UAVs after another at pace 0 (each about ten seconds of
wall time) until the minutes are up. During each run it, every `--every` seconds, SIGKILLs
or SIGSTOPs an agent picked by a seeded stream (a stopped agent is then the watchdog's to
kill; the next run respawns them all); a control client asks the run's `status` ten times a
second; with `--viewer`, a viewer attaches, takes a screenshot and detaches every few
seconds (it needs `uavsim-viewer` and a graphics adapter or lavapipe).

Once a second it samples the world's open file descriptors, the files of the soak's prefix
in /dev/shm and the world's resident memory, and writes them to `OUT/samples.csv`. At the end
it prints the first and last minute's figures side by side and whether every run's results
were complete (a `summary.json` that says how the run ended). A benchmark, not a test: it
prints figures and exits 0 unless a run's results are missing or something leaked.
"""

import argparse
import csv
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path


def mission(uavs: int, seconds: float) -> str:
    """A hover mission of `uavs` Crazyflies 2 m apart, `seconds` simulated."""
    lines = [
        "[Global]",
        "missionType=uav/hover",
        f"duration={seconds}",
        "watchdog=0.5",
        "[Behaviour]",
        "altitude=1.0",
        "[UavAgents]",
        f"size={uavs}",
    ]
    for i in range(1, uavs + 1):
        lines += [f"{i}\\agentId={i}", f"{i}\\initialPos=@Point({2 * (i - 1)} 0)"]
    return "\n".join(lines) + "\n"


def pids_of(needle: str) -> list:
    """Live processes whose command line contains `needle`."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmdline = f.read().replace(b"\0", b" ").decode(errors="replace")
            with open(f"/proc/{entry}/stat") as f:
                state = f.read().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if needle in cmdline and state != "Z":
            found.append(int(entry))
    return found


def open_fds(pid: int) -> int:
    try:
        return len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return -1


def rss_kb(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return -1


def shm_files(prefix: str) -> int:
    return sum(
        1
        for name in os.listdir("/dev/shm")
        if name.startswith(prefix) and not name.endswith("global_mgmt")
    )


class Soak:
    def __init__(self, args):
        self.args = args
        self.exe = str(Path(args.exe).resolve())
        self.out = Path(args.out).resolve()
        self.out.mkdir(parents=True, exist_ok=True)
        self.prefix = f"soak{os.getpid()}_"
        self.env = dict(os.environ, UAVSIM_IPC_PREFIX=self.prefix)
        self.rng = random.Random(args.seed)
        self.stop = threading.Event()
        self.world_pid = None
        self.run_name = None
        self.samples = []
        self.faults = {"SIGKILL": 0, "SIGSTOP": 0}
        self.status_asked = 0
        self.viewers = 0

    def mission_file(self) -> Path:
        path = self.out / "soak.ini"
        path.write_text(mission(self.args.uavs, self.args.run_seconds))
        return path

    def sample_forever(self, started: float):
        while not self.stop.wait(1.0):
            pid = self.world_pid
            self.samples.append(
                (
                    round(time.monotonic() - started, 1),
                    open_fds(pid) if pid else -1,
                    shm_files(self.prefix),
                    rss_kb(pid) if pid else -1,
                )
            )

    def ask_status_forever(self):
        while not self.stop.wait(0.1):
            name = self.run_name
            if name is None:
                continue
            subprocess.run(
                [self.exe, "ctl", name, "status"],
                env=self.env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            self.status_asked += 1

    def view_forever(self):
        while not self.stop.wait(3.0):
            name = self.run_name
            if name is None:
                continue
            shot = self.out / "view.png"
            subprocess.run(
                [self.exe, "view", name, "--screenshot", str(shot), "--size", "320x240"],
                env=self.env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                timeout=60,
            )
            self.viewers += 1

    def fault_during(self, world: subprocess.Popen, name: str):
        """SIGKILLs or SIGSTOPs an agent every `--every` seconds while `world` runs."""
        while world.poll() is None:
            time.sleep(self.args.every)
            agents = pids_of(f"--run {name} --id ")
            if not agents or world.poll() is not None:
                continue
            victim = self.rng.choice(sorted(agents))
            sig = self.rng.choice([signal.SIGKILL, signal.SIGSTOP])
            try:
                os.kill(victim, sig)
                self.faults[sig.name] += 1
            except ProcessLookupError:
                pass

    def run(self) -> int:
        path = self.mission_file()
        started = time.monotonic()
        deadline = started + 60 * self.args.minutes
        threads = [
            threading.Thread(target=self.sample_forever, args=(started,), daemon=True),
            threading.Thread(target=self.ask_status_forever, daemon=True),
        ]
        if self.args.viewer:
            threads.append(threading.Thread(target=self.view_forever, daemon=True))
        for t in threads:
            t.start()
        runs, incomplete = 0, []
        while time.monotonic() < deadline:
            runs += 1
            name = f"soak-{runs}"
            results = self.out / "runs" / name
            world = subprocess.Popen(
                [self.exe, "run", str(path), "--out", str(results), "--name", name, "--quiet"],
                env=self.env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            self.world_pid, self.run_name = world.pid, name
            self.fault_during(world, name)
            self.world_pid, self.run_name = None, None
            summary = results / "summary.json"
            try:
                end = json.loads(summary.read_text())["end"]
            except (OSError, ValueError, KeyError):
                end = None
            if end is None:
                incomplete.append(name)
        self.stop.set()
        for t in threads:
            t.join(timeout=70)
        return self.report(runs, incomplete)

    def report(self, runs: int, incomplete: list) -> int:
        with open(self.out / "samples.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["wall_s", "world_open_fds", "shm_files", "world_rss_kb"])
            w.writerows(self.samples)
        # While a world runs (its process answered), and between two runs.
        live = [s for s in self.samples if s[1] > 0 and s[3] > 0]
        idle = [s for s in self.samples if s[1] < 0]
        first = [s for s in live if s[0] <= 60]
        last = [s for s in live if s[0] >= live[-1][0] - 60] if live else []

        def stats(rows, i):
            values = [r[i] for r in rows]
            return f"{min(values)}..{max(values)}" if values else "-"

        print(f"soak: {runs} runs of {self.args.uavs} UAVs in {self.args.minutes} min; "
              f"faults {self.faults}, status asked {self.status_asked} times, "
              f"viewers {self.viewers}")
        print(f"{'':>22} {'first minute':>14} {'last minute':>14}")
        for label, i in [("world open fds", 1), ("/dev/shm files", 2), ("world RSS, kB", 3)]:
            print(f"{label:>22} {stats(first, i):>14} {stats(last, i):>14}")
        between = max((s[2] for s in idle), default=0)
        print(f"{'/dev/shm files between runs':>22}: at most {between}")
        left = shm_files(self.prefix)
        # iceoryx2 keeps one file per prefix for good (docs/design.md, "Namespaces"); the
        # soak's prefix is its own, so its file goes with it, as the tests' do.
        for path in Path("/dev/shm").glob(f"{self.prefix}*global_mgmt"):
            path.unlink(missing_ok=True)
        print(f"runs with incomplete results: {len(incomplete)} {incomplete[:5]}; "
              f"files of the soak left in /dev/shm: {left}")
        return 0 if not incomplete and left == 0 else 1


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=30.0)
    p.add_argument("--uavs", type=int, default=50)
    p.add_argument("--run-seconds", type=float, default=60.0,
                   help="simulated seconds of each run")
    p.add_argument("--every", type=float, default=3.0,
                   help="wall seconds between two faults")
    p.add_argument("--exe", default="target/release/uavsim")
    p.add_argument("--viewer", action="store_true")
    p.add_argument("--out", default="soak-results")
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    if args.minutes <= 0 or args.uavs < 1 or args.every <= 0 or args.run_seconds <= 0:
        p.error("--minutes, --uavs, --every and --run-seconds must be positive")
    if not Path(args.exe).is_file():
        p.error(f"{args.exe} is not built: cargo build --release")
    return Soak(args).run()


if __name__ == "__main__":
    sys.exit(main())
