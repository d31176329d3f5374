"""OpenFAST in the loop (issue 19): its speed alone and behind the ROS 2 graph, realtime at its
0.0125 s step, the reference run reproduced through ROS, and ROSCO loaded by ServoDyn against
ROSCO through the controller node. Prints tables; skips (exit 0) where `make openfast` has not
built the library.

    bench/bench_openfast.py [--only build,speed,realtime,reference,rosco] [--duration S]

Every run of a table is made in the same invocation (the same load); `uptime` is printed
first. The graph runs use `fowt launch` on their own domain (FOWT_BENCH_DOMAIN, default 38).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fowt_sim.core.openfast import read_out
from fowt_sim.core.openfast.deck import DEFAULT_DECK, Control, Sea, Wind
from fowt_sim.core.openfast.library import LibraryMissing, cache_dir, find_library
from fowt_sim.core.openfast.options import OpenFastConfig, sea_and_wind
from fowt_sim.core.openfast.plant import OpenFastPlant
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig

REFERENCE = Path(os.environ.get("FOWT_REFERENCE", Path(__file__).resolve().parents[1].parent / "shared"
                                / "reference" / "openfast_itibarge")) / "ITIBarge_chirp.out"
DOMAIN = os.environ.get("FOWT_BENCH_DOMAIN", "38")
PARAMS = load_params(None)


def launch(*args: str) -> tuple[float, str]:
    """`fowt launch ARGS` (lockstep unless given): wall seconds and its output."""
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "fowt_control.cli", "launch", "--plant", "openfast",
                           "--domain-id", DOMAIN, "--quiet", *args], capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"fowt launch {' '.join(args)} failed:\n{done.stdout[-2000:]}"
                         f"{done.stderr[-2000:]}")
    return wall, done.stdout + done.stderr


def alone(duration: float, dt: float, folder: Path, sea=None, wind=None, control=None,
          commands=None) -> float:
    """OpenFAST through the core, no ROS: wall seconds of the stepping (its start excluded)."""
    config = OpenFastConfig(str(DEFAULT_DECK), str(folder), None, sea or Sea("deck"), wind or Wind("deck"),
                            control or Control())
    with OpenFastPlant(PARAMS, config, dt, duration) as plant:
        start = time.perf_counter()
        for k in range(int(round(duration / dt))):
            plant.step(0, 0, 0, *(commands(k * dt) if commands else (8.0, 43.09355)))
        return time.perf_counter() - start


def plant_rtf(output: str) -> float:
    """The plant's own real-time factor (its closing line: after its start, like `alone`)."""
    return float(re.findall(r"real-time factor ([\d.]+)\)", output)[-1])


def table(title: str, header: list[str], rows: list[list]) -> None:
    print(f"\n{title}\n| " + " | ".join(header) + " |\n|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in row) + " |")


def build_rows() -> None:
    built = (cache_dir() / "BUILT").read_text().strip()
    size = subprocess.run(["du", "-sh", str(cache_dir())], capture_output=True, text=True).stdout.split()[0]
    table("OpenFAST's build (make openfast)", ["cache", "built", "size"], [[str(cache_dir()), built, size]])


def speed_rows(duration: float, tmp: Path) -> None:
    rows = []
    for dt in (0.0125, 0.05):
        wall = alone(duration, dt, tmp / f"alone{dt}")
        rows.append([f"OpenFAST alone (core, no ROS), plant step {dt} s", duration / wall, 1.0])
        base = duration / wall
        for mode in ("lockstep", "fast"):
            _, out = launch("--mode", mode, "--duration", str(duration), "--dt", str(dt), "--control-period",
                            "0.05", "--controller", "pd", "--openfast-run-dir", str(tmp / f"{mode}{dt}"))
            rtf = plant_rtf(out)
            rows.append([f"through the graph, {mode}, plant step {dt} s, PD at 0.05 s", rtf, rtf / base])
    table(f"speed, {duration:g} s simulated (real-time factor; ratio to OpenFAST alone at the same step)",
          ["case", "x real time", "ratio"], rows)


def realtime_rows(duration: float, tmp: Path) -> None:
    from fowt_sim.mcap_io.reader import read_messages

    bag = tmp / "rt.mcap"
    launch("--mode", "realtime", "--duration", str(duration), "--dt", "0.0125", "--control-period", "0.05",
           "--controller", "pd", "--record", str(bag), "--openfast-run-dir", str(tmp / "rt"))
    plant = [d.msg.status[0] for d in read_messages(bag, ["/diagnostics"])
             if d.msg.status and d.msg.status[0].name == "fowt plant"]
    values = {kv.key: kv.value for kv in plant[-1].values}
    keys = ("step_count", "overruns", "latency_p50_ms", "latency_p99_ms", "latency_max_ms",
            "late_2ms_share", "fallback steps", "openfast_step_p50_ms", "openfast_step_p99_ms")
    table(f"realtime at the deck's 0.0125 s step, {duration:g} s (the plant's last /diagnostics)",
          list(keys), [[values.get(k, "-") for k in keys]])


def reference_rows(duration: float, tmp: Path) -> None:
    """The reference run's chirps through ROS (held at 0.05 s) and without ROS at every glue step."""
    from fowt_sim.core.disturbances.excitation import blade_pitch_chirp, generator_torque_chirp

    ref = read_out(REFERENCE)
    pitch, torque = blade_pitch_chirp(), generator_torque_chirp()
    alone(duration, 0.0125, tmp / "ref_alone",
          commands=lambda t: (float(pitch.value(t)), float(torque.value(t))))
    launch("--mode", "lockstep", "--duration", str(duration), "--dt", "0.05", "--control-period", "0.05",
           "--openfast-sea", "deck", "--openfast-wind", "deck", "--controller", "chirp", "--excitation",
           "reference", "--openfast-run-dir", str(tmp / "ref_ros"))
    runs = {"every glue step, no ROS": read_out(next((tmp / "ref_alone").rglob("*.out"))),
            "through ROS, held 0.05 s": read_out(next((tmp / "ref_ros").rglob("*.out")))}
    rows = []
    for channel in [c for c in ref.channels if c != "Time"]:
        row = [channel, ref.units[channel]]
        for out in runs.values():
            step = round(0.05 / out.dt)
            ours = out[channel][::step]
            n = min(len(ours), len(ref.time))
            diff = np.abs(ours[:n] - ref[channel][:n])
            row += [float(diff.max()), float(diff[ref.time[:n] >= 200.0].max()) if duration > 200 else "-"]
        rows.append(row + [float(np.std(ref[channel][ref.time > 200.0]))])
    header = ["channel", "unit"] + [f"{name}: max diff{suffix}" for name in runs
                                    for suffix in ("", ", t >= 200 s")]
    table(f"ITIBarge_chirp.out reproduced, 0-{duration:g} s (largest |difference| per channel)",
          header + ["reference std (t > 200 s)"], rows)


def rosco_rows(duration: float, tmp: Path) -> None:
    """ROSCO loaded by ServoDyn (the reference way) against ROSCO through the controller node."""
    from fowt_control.discon import DEFAULT_INFILE, default_library

    scenario = Scenario(ScenarioConfig(seed=7, turbulence="B", duration=duration), PARAMS)
    sea, wind = sea_and_wind(scenario, duration)
    outs = {}
    for dll_dt in (0.0125, 0.05):
        folder = tmp / f"dll{dll_dt}"
        control = Control("discon", str(default_library()), str(DEFAULT_INFILE), dll_dt)
        alone(duration, 0.05, folder, sea, wind, control)
        outs[f"ServoDyn DLL, DLL_DT {dll_dt}"] = read_out(next(folder.rglob("*.out")))
    launch("--mode", "lockstep", "--duration", str(duration), "--dt", "0.05", "--control-period", "0.05",
           "--controller", "rosco", "--turbulence", "B", "--seed", "7",
           "--openfast-run-dir", str(tmp / "ros"))
    outs["controller node through ROS, 0.05 s"] = read_out(next((tmp / "ros").rglob("*.out")))
    names = list(outs)
    rows = []
    for channel in ("RotSpeed", "BldPitch1", "GenTq", "GenPwr", "PtfmPitch"):
        keep = outs[names[0]].time >= 100.0
        series = [o[channel][:len(keep)][keep] for o in outs.values()]
        stats = [f"{s.mean():.4g} / {s.std():.4g}" for s in series]
        rms = [float(np.sqrt(np.mean((series[i] - series[j]) ** 2))) for i, j in ((0, 1), (1, 2), (0, 2))]
        rows.append([channel, outs[names[0]].units[channel], *stats, *rms])
    table(f"ROSCO, SSN 6, class-B 14 m/s, seed 7, {duration:g} s (statistics from 100 s: mean / std; "
          "rms of the difference between runs)",
          ["channel", "unit", *names, "rms DLL 0.0125 vs DLL 0.05", "rms DLL 0.05 vs ROS",
           "rms DLL 0.0125 vs ROS"], rows)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", default="build,speed,realtime,reference,rosco")
    p.add_argument("--duration", type=float, default=120.0, help="simulated s of each run (reference: "
                   "1200 for the whole reference run)")
    args = p.parse_args()
    try:
        find_library()
    except LibraryMissing as exc:
        print(f"skipped: {exc}")
        return 0
    print(subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    sections = {"build": lambda d, t: build_rows(), "speed": speed_rows, "realtime": realtime_rows,
                "reference": reference_rows, "rosco": rosco_rows}
    with tempfile.TemporaryDirectory(prefix="bench-openfast-") as tmp:
        for name in args.only.split(","):
            start = time.perf_counter()
            sections[name](args.duration, Path(tmp))
            print(f"({name}: {time.perf_counter() - start:.0f} s wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
