"""Issue 22 speed table: this checkout against a baseline commit, measured in the same run.

    .venv/bin/python bench/bench_speed.py [--base REV] [--repeat 3] [--duration 1200]
                                          [--only reader,lockstep,experiment] [--domain 177]

The baseline is the source tree of `--base` (default: where this branch left main, `git
merge-base HEAD main`) unpacked into a temporary folder and put first on PYTHONPATH, so the
same venv runs both; the two alternate run by run (the machine is shared: alternating keeps
a load change from favouring one side). Every row is the median of `--repeat` runs, with the
load average beside it.

- reader: a recording of the experiment (made here with `fowt launch`, or `--bag`) read into
  arrays: mcap_ros2 decoding every message of the run's topics one by one (the baseline row,
  what `read_run` did), the bulk reader (mcap_io.bulk.read_tables), and `read_run` of both trees.
- lockstep: `fowt launch --mode lockstep` real-time factor (the plant's own closing line):
  20 Hz control at dt 0.05, separate processes and --compose; 100 Hz full graph (dt 0.01,
  control every step).
- experiment: `fowt experiment` wall time per step (record, identify, validate, report).
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
RUN_TOPICS = ["/fowt/platform/pose", "/fowt/platform/twist", "/fowt/rotor/joint_states",
              "/fowt/cmd/actuators", "/fowt/wave", "/fowt/wind", "/clock"]
RTF = re.compile(r"real-time factor ([\d.]+)")
WALL = re.compile(r"wall time: record ([\d.]+) s, identify ([\d.]+) s, validate ([\d.]+) s, "
                  r"report ([\d.]+) s")


def unpack(rev: str, into: Path) -> dict:
    """The env that runs `rev`'s source tree (PYTHONPATH first)."""
    data = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "src"], check=True,
                          capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(into, filter="data")
    paths = [str(into / "src" / p) for p in ("fowt_msgs_py", "fowt_sim", "fowt_control")]
    return {"PYTHONPATH": os.pathsep.join(paths)}


def env_for(extra: dict, domain: int) -> dict:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH") or str(Path(PYTHON).parent.parent),
               MPLBACKEND="Agg")
    env.pop("PYTHONPATH", None)
    env.update(extra)
    return env


def launch(env: dict, *flags: str) -> tuple[float, float]:
    """(the plant's real-time factor, wall s) of one `fowt launch --mode lockstep`."""
    t0 = time.monotonic()
    out = subprocess.run([PYTHON, "-m", "fowt_control.bringup.launcher", "--mode", "lockstep", "--quiet",
                          *flags], env=env, capture_output=True, text=True)
    wall = time.monotonic() - t0
    found = [float(x) for x in RTF.findall(out.stdout + out.stderr)]
    if out.returncode != 0 or not found:
        raise RuntimeError(f"fowt launch {' '.join(flags)} failed:\n{out.stdout[-2000:]}{out.stderr[-2000:]}")
    return found[-1], wall


def experiment(env: dict, out: Path, duration: float) -> dict:
    t0 = time.monotonic()
    res = subprocess.run([PYTHON, "-m", "fowt_control.cli", "experiment", "--out", str(out), "--quiet",
                          "--duration", str(duration)], env=env, capture_output=True, text=True)
    whole = time.monotonic() - t0
    m = WALL.search(res.stdout)
    if res.returncode != 0 or not m:
        raise RuntimeError(f"fowt experiment failed:\n{res.stdout[-2000:]}{res.stderr[-2000:]}")
    return {"whole": whole, **dict(zip(("record", "identify", "validate", "report"), map(float, m.groups())))}


READ = {
    "mcap_ros2": "from fowt_sim.mcap_io.reader import read_messages as f\n"
                 "g = lambda p: sum(1 for _ in f(p, T))",
    "bulk": "from fowt_sim.mcap_io.bulk import read_tables as f\n"
            "g = lambda p: sum(map(len, f(p, T).values()))",
    "read_run": "from fowt_sim.mcap_io.reader import read_run as f; g = lambda p: (f(p), n)[1]",
}


def read_once(env: dict, how: str, bag: Path) -> tuple[float, int]:
    """(wall s, messages, CPU s) of one read in a fresh process (imports not counted)."""
    code = (f"import sys, time; T = {RUN_TOPICS!r}; n = 0\n"
            "from fowt_sim.mcap_io.reader import iter_raw\n"
            f"n = sum(1 for m in iter_raw(sys.argv[1]) if m.topic in T)\n{READ[how]}\n"
            "t, c = time.perf_counter(), time.process_time(); k = g(sys.argv[1])\n"
            "print(time.perf_counter() - t, time.process_time() - c, k)")
    out = subprocess.run([PYTHON, "-c", code, str(bag)], env=env, capture_output=True, text=True, check=True)
    seconds, cpu, count = out.stdout.split()
    return float(seconds), int(count), float(cpu)


def median(values) -> float:
    return statistics.median(values)


def load() -> str:
    return f"load {os.getloadavg()[0]:.1f}"


def bench_reader(sides: dict, bag: Path, repeat: int) -> list[tuple[str, str]]:
    rows, results = [], {}
    cases = [("mcap_ros2", "new"), ("bulk", "new"), ("read_run", "base"), ("read_run", "new")]
    for _ in range(repeat):
        for how, side in cases:
            results.setdefault((how, side), []).append(read_once(sides[side], how, bag))
    for (how, side), runs in results.items():
        s, n, cpu = median(r[0] for r in runs), runs[0][1], median(r[2] for r in runs)
        label = {"mcap_ros2": "mcap_ros2 decoding every message one by one (baseline)",
                 "bulk": "bulk reader (mcap_io.bulk.read_tables)"}.get(how, f"read_run, {side}")
        rows.append((f"reader: {label}", f"{s:.3f} s wall, {n / s / 1e6:.2f} M msg/s; CPU {cpu:.3f} s, "
                                          f"{n / cpu / 1e6:.2f} M msg/s ({n:,} messages; {load()})"))
    return rows


LOCKSTEP = {
    "20 Hz control, dt 0.05, separate processes": ["--dt", "0.05", "--control-period", "0.05"],
    "20 Hz control, dt 0.05, --compose": ["--dt", "0.05", "--control-period", "0.05", "--compose"],
    "20 Hz control, dt 0.01, --exchange-period 0.05": ["--control-period", "0.05",
                                                       "--exchange-period", "0.05"],
    "100 Hz full graph (dt 0.01, control every step)": ["--control-period", "0.01"],
}


def bench_lockstep(sides: dict, repeat: int, duration: float) -> list[tuple[str, str]]:
    rows = []
    for label, flags in LOCKSTEP.items():
        rtf = {side: [] for side in sides}
        for _ in range(repeat):
            for side, env in sides.items():
                rtf[side].append(launch(env, "--duration", str(duration), "--controller", "pd", *flags)[0])
        rows.append((f"lockstep {label}, {duration:g} s",
                     f"base {median(rtf['base']):.1f}x -> {median(rtf['new']):.1f}x real time "
                     f"(runs {rtf['base']} / {rtf['new']}; {load()})"))
    return rows


def bench_experiment(sides: dict, repeat: int, duration: float, tmp: Path) -> list[tuple[str, str]]:
    runs = {side: [] for side in sides}
    for i in range(repeat):
        for side, env in sides.items():
            runs[side].append(experiment(env, tmp / f"exp_{side}_{i}", duration))
    rows = []
    for part in ("whole", "record", "identify", "validate", "report"):
        b, n = (median(r[part] for r in runs[s]) for s in ("base", "new"))
        rows.append((f"fowt experiment --duration {duration:g}: {part}",
                     f"base {b:.1f} s -> {n:.1f} s ({load()})"))
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default=None, help="baseline commit (default: git merge-base HEAD main)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration", type=float, default=1200.0, help="experiment duration [s]")
    ap.add_argument("--lockstep-duration", type=float, default=120.0)
    ap.add_argument("--only", default="reader,lockstep,experiment")
    ap.add_argument("--bag", default=None, help="a recording for the reader rows (default: made here)")
    ap.add_argument("--domain", type=int, default=177)
    args = ap.parse_args()
    base = args.base or subprocess.run(["git", "-C", str(ROOT), "merge-base", "HEAD", "main"], check=True,
                                       capture_output=True, text=True).stdout.strip()
    only = set(args.only.split(","))
    uptime = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    rows = [("uptime at the start", uptime)]
    with tempfile.TemporaryDirectory(prefix="fowt_bench_speed_") as tmp:
        tmp = Path(tmp)
        sides = {"base": env_for(unpack(base, tmp / "base"), args.domain), "new": env_for({}, args.domain)}
        if "reader" in only:
            bag = Path(args.bag) if args.bag else tmp / "run.mcap"
            if not args.bag:
                launch(sides["new"], "--duration", str(args.duration), "--dt", "0.05", "--control-period",
                       "0.05", "--controller", "chirp", "--sea-state", "6", "--seed", "1",
                       "--record", str(bag))
            rows += bench_reader(sides, bag, args.repeat)
        if "lockstep" in only:
            rows += bench_lockstep(sides, args.repeat, args.lockstep_duration)
        if "experiment" in only:
            rows += bench_experiment(sides, args.repeat, args.duration, tmp)
    width = max(len(r[0]) for r in rows)
    print(f"\nissue 22 speed: {os.cpu_count()} cores, base {base[:10]}, medians of {args.repeat}")
    for name, value in rows:
        print(f"{name.ljust(width)} | {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
