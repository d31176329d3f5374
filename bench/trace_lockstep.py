"""Where a lockstep step's wall time goes: a per-step trace with the monotonic clock of every
process of the graph (CLOCK_MONOTONIC is one clock for the whole host).

    .venv/bin/python bench/trace_lockstep.py [--duration 120] [--dt 0.05] [--record]
                                             [--compose] [--lead S] [--domain 172]

Runs `fowt launch --mode lockstep` as `fowt experiment` does (chirp law, SSN 6, control
every step at --dt) with each node process wrapped: a `sitecustomize` put on PYTHONPATH
wraps the methods named in TRACED, once their module is imported, with a recorder of
(entry, exit) monotonic nanoseconds, and each process writes its events and its CPU time
when it exits. Nothing of the nodes' code changes. Then it prints, per plant step (medians
and p90 over the steps after the first second), the parts of the step on the plant's
thread, the round trip's hops between processes, the time the plant's thread spent in
disturbance callbacks while it waited for the command, and every process's CPU time per
step (what two cores have to share).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np

# module -> methods (Class.method) whose entry and exit are recorded
TRACED = {
    "fowt_sim.nodes.plant_node": ["PlantNode._step"],
    "fowt_sim.nodes.plant.outputs": ["Outputs.measured", "Outputs.publish_clock", "Outputs.publish_markers"],
    "fowt_sim.nodes.plant.supervision": ["InputSupervisor.command", "InputSupervisor.disturbance"],
    "fowt_sim.nodes.plant.inputs": ["Inputs._on_wave", "Inputs._on_wind", "Inputs._on_command"],
    "fowt_sim.core.plant": ["Plant.step"],
    "fowt_control.nodes.controller_node": ["ControllerNode._on_pose", "ControllerNode._on_twist",
                                           "ControllerNode._on_joints", "ControllerNode._try",
                                           "ControllerNode._answer_ahead"],
    "fowt_sim.nodes.disturbance_node": ["DisturbanceNode._on_clock", "DisturbanceNode.publish_sample"],
    "fowt_sim.nodes.recorder_node": ["Recorder.take_queued"],
    "fowt_sim.nodes.runtime.outbox": ["Outbox.publish"],
}

SITECUSTOMIZE = '''
import atexit, importlib.abc, importlib.util, json, os, sys, time
TRACED = json.loads(os.environ["FOWT_TRACE_SPEC"])
OUT = os.environ["FOWT_TRACE_DIR"]
EVENTS = []          # (name index, entry ns, exit ns)
NAMES = []
now = time.monotonic_ns
cpu = time.process_time_ns

def wrap(cls, meth, label):
    fn = getattr(cls, meth)
    i = len(NAMES)
    NAMES.append(label)
    add = EVENTS.append
    def traced(*a, **k):
        t0 = now()
        try:
            return fn(*a, **k)
        finally:
            add((i, t0, now(), cpu()))
    setattr(cls, meth, traced)

def wrap_all():
    main = sys.modules["__main__"]
    main_name = getattr(getattr(main, "__spec__", None), "name", None)
    for name, items in TRACED.items():
        module = main if name == main_name else sys.modules.get(name)
        if module is None:
            continue
        for item in items:
            cls, meth = item.split(".")
            if hasattr(module, cls):
                wrap(getattr(module, cls), meth, item)

class Finder(importlib.abc.MetaPathFinder):
    """After rclpy.node loads: the first Node.__init__ wraps the traced methods (every node
    module has imported its parts by then; the node's own callbacks are bound after it)."""
    def find_spec(self, name, path, target=None):
        if name != "rclpy.node":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        exec_module = spec.loader.exec_module
        def patched(module):
            exec_module(module)
            init = module.Node.__init__
            done = []
            def first_init(self, *a, **k):
                if not done:
                    done.append(1)
                    wrap_all()
                init(self, *a, **k)
            module.Node.__init__ = first_init
        spec.loader.exec_module = patched
        return spec

sys.meta_path.insert(0, Finder())

def dump():
    if not EVENTS:
        return
    t = os.times()
    with open(os.path.join(OUT, f"{os.getpid()}.json"), "w") as fh:
        json.dump({"argv": sys.argv, "names": NAMES, "events": EVENTS,
                   "cpu_s": t.user + t.system}, fh)
atexit.register(dump)
'''


def run(args, trace_dir: Path) -> str:
    site = trace_dir / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(textwrap.dedent(SITECUSTOMIZE))
    env = dict(os.environ, FOWT_TRACE_DIR=str(trace_dir), FOWT_TRACE_SPEC=json.dumps(TRACED),
               PYTHONPATH=os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")])))
    launch = [sys.executable, "-m", "fowt_control.bringup.launcher", "--mode", "lockstep",
              "--duration", str(args.duration), "--controller", "chirp", "--dt", str(args.dt),
              "--control-period", str(args.dt), "--sea-state", "6", "--heading", "30", "--wind", "14",
              "--seed", "1", "--domain-id", str(args.domain), "--quiet"]
    if args.record:
        launch += ["--record", str(trace_dir / "run.mcap")]
    if args.compose:
        launch += ["--compose"]
    launch += args.extra
    out = subprocess.run(launch, env=env, capture_output=True, text=True)
    if out.returncode != 0:
        sys.stderr.write(out.stdout[-3000:] + out.stderr[-3000:])
        raise SystemExit(f"fowt launch failed ({out.returncode})")
    return out.stdout


def load(trace_dir: Path) -> dict:
    """process label -> {name: (n, 2) entry/exit ns}, and its CPU seconds."""
    procs = {}
    for f in trace_dir.glob("*.json"):
        d = json.loads(f.read_text())
        ev = np.array(d["events"], dtype=np.int64).reshape(-1, 4)
        per = {name: ev[ev[:, 0] == i, 1:3] for i, name in enumerate(d["names"])}
        script = Path(d["argv"][0]).stem
        label = {"recorder_node": "recorder", "disturbance_node": "disturbance", "container":
                 "plant+controller", "controller_node": "controller"}.get(script, "plant")
        procs[label] = {"events": per, "cpu_s": d["cpu_s"], "cpu": ev[:, [2, 3]]}
    return procs


def pct(x, q):
    return float(np.percentile(x, q)) / 1e3 if len(x) else float("nan")


def report(procs: dict, skip_s: float, dt: float) -> list[str]:
    plant = procs.get("plant") or procs["plant+controller"]
    ev = {k: v for p in procs.values() for k, v in p["events"].items() if len(v)}
    ev.update(plant["events"])
    steps = plant["events"]["PlantNode._step"]
    keep = int(skip_s / dt)
    steps = steps[keep:-1]
    start, end = steps[:, 0], steps[:, 1]
    period = np.diff(start)
    lines = [f"{len(steps)} steps traced; step period p50 {pct(period, 50):.0f} us, p90 "
             f"{pct(period, 90):.0f} us, mean {period.mean() / 1e3:.0f} us -> "
             f"{dt / (period.mean() / 1e9):.1f}x real time"]

    def inside(name, lo, hi):
        """Per step: the event of `name` that starts within [lo, hi) (first), or -1."""
        e = ev.get(name)
        if e is None or not len(e):
            return None
        i = np.searchsorted(e[:, 0], lo)
        i = np.minimum(i, len(e) - 1)
        ok = (e[i, 0] >= lo) & (e[i, 0] < hi)
        return e[i], ok

    def part(label, a, b):
        d = (b - a)[(b > 0) & (a > 0)]
        lines.append(f"  {label:<58} p50 {pct(d, 50):7.0f} us  p90 {pct(d, 90):7.0f} us  mean "
                     f"{d.mean() / 1e3 if len(d) else float('nan'):7.0f} us")

    nxt = np.append(start[1:], end[-1])
    meas, ok_m = inside("Outputs.measured", start, end)
    cmd, ok_c = inside("InputSupervisor.command", start, end)
    dist, _ = inside("InputSupervisor.disturbance", start, end)
    pstep, _ = inside("Plant.step", start, end)
    clock, _ = inside("Outputs.publish_clock", start, end)
    lines.append("plant thread, per step:")
    part("step start -> outputs published (pose, twist, joints)", start, meas[:, 1])
    part("waiting for the command (InputSupervisor.command)", cmd[:, 0], cmd[:, 1])
    part("publish /clock", clock[:, 0], clock[:, 1])
    part("take the disturbance (InputSupervisor.disturbance)", dist[:, 0], dist[:, 1])
    part("Plant.step", pstep[:, 0], pstep[:, 1])
    part("step end -> next step start (loop, diagnostics, progress)", end, nxt)
    lines.append("the round trip, hop by hop:")
    pose, _ = inside("ControllerNode._on_pose", meas[:, 0], cmd[:, 1]) or (None, None)
    twist, _ = inside("ControllerNode._on_twist", meas[:, 0], cmd[:, 1]) or (None, None)
    tried = ev.get("ControllerNode._try")
    on_cmd, _ = inside("Inputs._on_command", meas[:, 0], nxt)
    if pose is not None:
        part("plant publishes pose -> controller's pose callback starts", meas[:, 0], pose[:, 0])
    if twist is not None:         # (an open-loop law ahead of the plant reads the pose only)
        part("plant publishes twist -> controller's twist callback starts (approx.)", meas[:, 0], twist[:, 0])
    if tried is not None and len(tried):
        # the _try that answered: the last one ending before the command arrived
        j = np.searchsorted(tried[:, 1], on_cmd[:, 0]) - 1
        answered = tried[np.maximum(j, 0), 1]
        part("controller's answer published -> plant's command callback starts", answered, on_cmd[:, 0])
    part("outputs published -> command callback in the plant starts", meas[:, 1], on_cmd[:, 0])
    part("command callback ends -> the step loop has it", on_cmd[:, 1], cmd[:, 1])
    lines.append("the plant's thread while it waited for the command:")
    for name in ("Inputs._on_wave", "Inputs._on_wind"):
        e = ev.get(name)
        if e is None:
            continue
        idx = np.searchsorted(cmd[:, 0], e[:, 0], side="right") - 1
        valid = (idx >= 0) & (e[:, 0] < cmd[np.maximum(idx, 0), 1])
        busy = np.bincount(idx[valid], weights=(e[valid, 1] - e[valid, 0]), minlength=len(cmd))
        lines.append(f"  {name:<28} callbacks in the wait: {valid.sum() / len(cmd):.2f} a step, "
                     f"{busy.mean() / 1e3:.0f} us a step on average")
    lines.append("CPU time per step of each process (user + system, all its threads; traced steps):")
    for label, p in sorted(procs.items()):
        c = p["cpu"]          # (exit ns, process CPU ns) of each event, in order
        i, j = np.searchsorted(c[:, 0], [start[0], end[-1]])
        j = min(j, len(c) - 1)
        lines.append(f"  {label:<20} {(c[j, 1] - c[i, 1]) / len(steps) / 1e3:7.0f} us")
    lines.append(f"  {'(two cores give)':<20} {2 * period.mean() / 1e3:7.0f} us a step")
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--dt", type=float, default=0.05)
    ap.add_argument("--record", action="store_true", help="with the recorder, as fowt experiment")
    ap.add_argument("--compose", action="store_true")
    ap.add_argument("--domain", type=int, default=172)
    ap.add_argument("--keep", default=None, help="keep the trace files in this folder")
    ap.add_argument("extra", nargs="*", help="more fowt launch flags (after --)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="fowt_trace_") as tmp:
        trace_dir = Path(args.keep) if args.keep else Path(tmp)
        trace_dir.mkdir(parents=True, exist_ok=True)
        if not any(trace_dir.glob("*.json")):
            run(args, trace_dir)
        procs = load(trace_dir)
    print(f"lockstep trace: {args.duration:g} s at dt {args.dt:g}, record {args.record}, compose "
          f"{args.compose}; load average {os.getloadavg()[0]:.1f}")
    print("\n".join(report(procs, 1.0, args.dt)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
