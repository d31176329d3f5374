"""Reliability benchmark (issue 11): determinism, loss, stops and bad input, under load.

Two busy CPU loops run beside the whole benchmark (this machine has 2 cores). Prints four
markdown tables:

1. determinism: two `fowt launch --mode lockstep --controller pd --record` runs of one seed
   (100 Hz, `--duration` s), started together on two domains; their platform states (pose
   and twist, decoded with `mcap` + `mcap_ros2`, not the project's reader) compared step
   by step for bit-identity; steps recorded vs expected; fallback steps (the plant's
   `fallback steps` diagnostic when it has one, else its watchdog's `fallbacks` count and
   the "falling back" lines it logged).
2. recorder loss: `fowt launch --record` at 1 kHz (lockstep) and at 100 Hz (fast): stamps
   expected vs recorded per topic (the two runs of 1. add two lockstep rows).
3. stop cycles: `fowt launch --record` stopped with SIGINT 1-6 s (seeded) after its plant's
   first /clock; and `fowt record` alone, fed by a `fowt launch` graph without a
   recorder, stopped as `ros2 launch` does (SIGINT, SIGTERM 5 s later, SIGKILL 10 s after
   that). Counted: files the standard `mcap` reader opens (a summary, and every message
   iterated), time from SIGINT to the recorder's exit p50 / max.
4. fuzz: malformed commands to a plant, malformed poses (with a valid twist of the same
   stamp) to a controller; nodes alive after, their answers, their /diagnostics counters
   (every `rejected ...`, `dropped ...` or `fallback ...` key they publish). When
   tests/ros/test_fuzz.py exists its result is a row too.

    .venv/bin/python bench/bench_reliability.py [--quick] [--duration 120] [--cycles 20]
        [--domains 60-99] [--only determinism loss stop fuzz] [--keep DIR]

`--quick`: 20 s determinism runs, 1 kHz x 3 s and 100 Hz x 10 s loss runs, 3 + 3 stop
cycles, 50 fuzz messages (8 min here with other work at load 16). The full run (120 s,
1 kHz x 30 s, 100 Hz x 120 s, 20 + 20 cycles, 200 messages) aims at ~15 min beside the two
loops alone; a loaded machine makes every lockstep row slower, not different. Every
process the benchmark starts is in a process group of its own (and gets SIGKILL if the
benchmark dies) and is ended when it ends.
Domains: the first free ones of `--domains` (free: no flock held by a test process on
/tmp/fowt_ros_domain_<id>.lock and no UDP port of that domain bound on this host).
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import math
import os
import random
import re
import signal
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fowt_sim.child_process import stop_groups

PYTHON = sys.executable
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))          # support.py: the tests' domain claim
NS = 1_000_000_000
POSE, TWIST, JOINTS = "/fowt/platform/pose", "/fowt/platform/twist", "/fowt/rotor/joint_states"
WAVE, WIND, CMD, CLOCK = "/fowt/wave", "/fowt/wind", "/fowt/cmd/actuators", "/clock"
STEP_TOPICS = (POSE, TWIST, JOINTS, CLOCK, WAVE, WIND)      # one message per plant step
CONTROL_PERIOD = 0.05                                       # fowt launch's default
COUNTER = re.compile(r"^(rejected |dropped |fallback|commands_re|fallbacks)")


# ----------------------------------------------------------------------------- processes
def _die_with_parent():
    """In the child: SIGKILL when the benchmark dies, however it dies (Linux)."""
    with contextlib.suppress(Exception):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG


class Processes:
    """Every process the benchmark starts, each in its own process group; close() ends them all."""

    def __init__(self, env: dict, tmp: Path):
        self.env, self.tmp = env, tmp
        self.procs: list[subprocess.Popen] = []
        self.logs: list[Path] = []

    def spawn(self, argv, domain=None, log: Path | None = None) -> subprocess.Popen:
        env = dict(self.env, **({"ROS_DOMAIN_ID": str(domain)} if domain is not None else {}))
        out = open(log, "wb") if log else subprocess.DEVNULL
        proc = subprocess.Popen(argv, env=env, stdin=subprocess.DEVNULL, stdout=out,
                                stderr=subprocess.STDOUT, start_new_session=True,
                                preexec_fn=_die_with_parent)
        if log:
            out.close()
            self.logs.append(log)
        self.procs.append(proc)
        return proc

    def close(self) -> None:
        """Launchers first get SIGTERM (they stop their nodes), then every group SIGKILL."""
        alive = [p for p in self.procs if p.poll() is None]
        stop_groups(alive, (signal.SIGTERM, signal.SIGKILL), wait=(25.0, 5.0))
        nodes = [int(pid) for log in self.logs           # a launcher's, in groups of their own
                 for pid in re.findall(r"started \S+ \(pid (\d+)\)", _read(log))
                 if "fowt" in _read(Path(f"/proc/{pid}/cmdline"))]
        stop_groups(nodes, (signal.SIGKILL,))


def _read(path: Path) -> str:
    try:
        return path.read_bytes().decode(errors="replace").replace("\0", " ")
    except OSError:
        return ""


def exited(pid: int) -> bool:
    """The process is gone or a zombie (its files are closed either way)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] in "ZX"
    except (OSError, IndexError):
        return True


def wait_for(predicate, timeout: float, poll: float = 0.01) -> float | None:
    """Seconds until predicate() held, or None after timeout."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if predicate():
            return time.monotonic() - t0
        time.sleep(poll)
    return None


def busy_loops(procs: Processes, n: int = 2) -> None:
    for _ in range(n):
        procs.spawn([PYTHON, "-c", "while True: pass"])


def free_domains(spec: str, count: int, stack: contextlib.ExitStack) -> list[int]:
    """`count` domain ids of "A-B" that no test holds (tests/support.py's claim, held until
    `stack` closes) and no participant uses (no UDP port 7400 + 250 * id ... + 249 bound)."""
    import pytest
    from support import claim_domain_id

    low, _, high = spec.partition("-")
    bound = set()
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        for line in _read(Path(table)).splitlines()[1:]:
            bound.add(int(line.split()[1].rsplit(":", 1)[1], 16))
    ids = []
    for did in range(int(low), int(high or low) + 1):
        if any(7400 + 250 * did + k in bound for k in range(250)):
            continue
        try:
            ids.append(stack.enter_context(claim_domain_id(range(did, did + 1))))
        except pytest.skip.Exception:       # another process holds it
            continue
        if len(ids) == count:
            return ids
    raise SystemExit(f"bench_reliability: fewer than {count} free ROS domains in {spec}")


class Launch:
    """One `fowt launch` run, its output in a log file."""

    def __init__(self, procs: Processes, name: str, domain: int, mode: str, duration: float,
                 record: Path | None = None, dt: float = 0.01, seed: int = 1, timeout: float = 0.0):
        self.log = procs.tmp / f"{name}.log"
        self.record = record
        argv = [PYTHON, "-m", "fowt_control.cli", "launch", "--mode", mode, "--controller", "pd",
                "--duration", f"{duration:g}", "--dt", f"{dt:g}", "--seed", str(seed),
                "--domain-id", str(domain)]
        argv += ["--record", str(record), "--overwrite"] if record else []
        argv += ["--timeout", f"{timeout:g}"] if timeout else []
        self.command = "fowt launch " + " ".join(argv[5:])
        self.t0 = time.monotonic()
        self.proc = procs.spawn(argv, log=self.log)
        self.wall = None

    def text(self) -> str:
        return _read(self.log)

    def pid_of(self, node: str) -> int | None:
        m = re.search(rf"started {re.escape(node)} \(pid (\d+)\)", self.text())
        return int(m.group(1)) if m else None

    def wait(self, timeout: float) -> int:
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            rc = stop_groups([self.proc], (signal.SIGTERM,), wait=30)[0].returncode
        self.wall = time.monotonic() - self.t0
        return rc


class Peer:
    """A node of this process on `domain`: its publishers, the commands and /diagnostics it hears."""

    def __init__(self, domain: int):
        import threading

        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("bench_reliability", context=self.ctx)
        self.diag: dict[str, tuple[float, dict]] = {}      # status name -> (received at, values)
        self.answers: set[int] = set()
        self.clocks = 0
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100)
        self.node.create_subscription(JointState, CMD, lambda m: self.answers.add(_stamp_ns(CMD, m)), 1000)
        self.node.create_subscription(Clock, CLOCK, self._on_clock, 10)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while self.running:
            self.executor.spin_once(timeout_sec=0.05)

    def _on_clock(self, msg):
        self.clocks += 1

    def _on_diag(self, msg):
        for s in msg.status:
            self.diag[s.name] = (time.monotonic(), {kv.key: kv.value for kv in s.values})

    def publisher(self, msg_type, topic: str):
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        return self.node.create_publisher(msg_type, topic, QoSProfile(
            depth=1000, reliability=ReliabilityPolicy.RELIABLE))

    def close(self):
        import rclpy

        self.running = False
        self.thread.join(2)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


# ----------------------------------------------------------------------------- recordings
def _stamp_ns(topic: str, msg) -> int:
    t = msg.clock if topic == CLOCK else msg.header.stamp
    return t.sec * NS + t.nanosec


def _state(topic: str, msg) -> tuple:
    if topic == POSE:
        p, o = msg.pose.position, msg.pose.orientation
        return p.x, p.y, p.z, o.x, o.y, o.z, o.w
    v, w = msg.twist.linear, msg.twist.angular
    return v.x, v.y, v.z, w.x, w.y, w.z


def _read_with(reader_class, path: Path) -> tuple[dict, str]:
    from mcap_ros2.decoder import DecoderFactory

    rec = {"stamps": {}, "messages": {}, "diagnostics": {}}
    with open(path, "rb") as f:
        try:
            reader = reader_class(f, decoder_factories=[DecoderFactory()])
            # file order: in log-time order a non-seeking reader yields nothing before the end
            for _, channel, _, msg in reader.iter_decoded_messages(log_time_order=False):
                _add(rec, channel.topic, msg)
        except Exception as exc:  # noqa: BLE001 - what the standard reader refuses is the result
            return rec, type(exc).__name__
    return rec, ""


def read_recording(path: Path) -> dict:
    """With the standard reader: per topic the stamps recorded (first message of each kept, with
    the state for pose and twist), messages per topic, the last /diagnostics of each node.
    A file the seeking reader refuses (no footer) is read again record by record up to its
    first bad one; `reader` says which way it was read."""
    from mcap.reader import NonSeekingReader, SeekingReader

    if not path.exists():
        return {"stamps": {}, "messages": {}, "diagnostics": {}, "reader": "no file"}
    rec, refused = _read_with(SeekingReader, path)
    rec["reader"] = "opens"
    if refused:
        rec, error = _read_with(NonSeekingReader, path)
        rec["reader"] = (f"refused ({refused}); read record by record "
                         + (f"up to {error}" if error else "to the end"))
    return rec


def _add(rec: dict, topic: str, msg) -> None:
    rec["messages"][topic] = rec["messages"].get(topic, 0) + 1
    if topic == "/diagnostics":
        for s in msg.status:
            rec["diagnostics"][s.name] = {kv.key: kv.value for kv in s.values}
    if topic not in (*STEP_TOPICS, CMD):        # /rosout, /diagnostics: counted only
        return
    seen = rec["stamps"].setdefault(topic, {})
    stamp = _stamp_ns(topic, msg)
    if stamp not in seen:
        seen[stamp] = _state(topic, msg) if topic in (POSE, TWIST) else None


def expected_stamps(steps: int, dt: float, lockstep: bool) -> dict[str, set[int]]:
    """The stamps a complete recording holds: every step's; the commands at each control tick
    (lockstep only: in fast mode the plant does not wait for them)."""
    dt_ns = round(dt * NS)
    every = round(CONTROL_PERIOD / dt)
    out = {t: {k * dt_ns for k in range(steps)} for t in STEP_TOPICS}
    if lockstep:
        out[CMD] = {k * dt_ns for k in range(0, steps, every)}
    return out


def standard_open(path: Path) -> tuple[bool, int, str]:
    """(summary present and every message iterated, messages, error) with `mcap`'s reader."""
    from mcap.reader import make_reader

    if not path.exists():
        return False, 0, "no file"
    n = 0
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            if reader.get_summary() is None:
                return False, 0, "no summary"
            for _ in reader.iter_messages():
                n += 1
        return True, n, ""
    except Exception as exc:  # noqa: BLE001 - any refusal of the standard reader is the result
        return False, n, type(exc).__name__


def plant_counters(rec: dict, log: str) -> dict[str, str]:
    """The plant's loss and fallback counters: its /diagnostics keys of the shared convention
    when it publishes them, else what today's plant says (its fallback count and log lines)."""
    diag = rec["diagnostics"].get("fowt plant", {})
    out = {k: v for k, v in diag.items() if k.startswith(("dropped ", "fallback steps"))}
    if "fallback steps" not in out:
        out["fallbacks (events)"] = diag.get("fallbacks", "?")
        out["'falling back' lines"] = str(log.count("falling back"))
    return out


# ----------------------------------------------------------------------------- 1. determinism
def _states(rec: dict) -> dict[int, bytes]:
    """Stamp -> the exact bytes of the platform state (pose then twist) at that step."""
    pose, twist = rec["stamps"].get(POSE, {}), rec["stamps"].get(TWIST, {})
    return {s: struct.pack("13d", *pose[s], *twist[s]) for s in pose.keys() & twist.keys()}


def compare_states(a: dict[int, bytes], b: dict[int, bytes]) -> str:
    common = sorted(a.keys() & b.keys())
    differ = [s for s in common if a[s] != b[s]]
    only = len(a.keys() ^ b.keys())
    if not differ and not only and common:
        return f"yes: {len(common)} of {len(common)} steps bit-identical"
    if not differ and common:
        return (f"NO: the {len(common)} common steps are bit-identical, but {only} steps are "
                "recorded in one run only")
    first = f", first difference at t = {differ[0] / NS:.2f} s" if differ else ""
    worst = max((max(abs(x - y) for x, y in zip(struct.unpack("13d", a[s]), struct.unpack("13d", b[s])))
                 for s in differ), default=0.0)
    return (f"NO: {len(differ)} of {len(common)} common steps differ{first} (largest |difference| "
            f"{worst:.3g}); {only} steps in one run only")


def determinism(procs: Processes, domains: list[int], duration: float, seed: int) -> tuple[list, dict]:
    """Two lockstep runs of one seed at once; returns the table rows and the recordings."""
    dt = 0.01
    runs = [Launch(procs, f"determinism_{i}", d, "lockstep", duration, procs.tmp / f"det{i}.mcap",
                   dt=dt, seed=seed, timeout=300 + 5 * duration) for i, d in enumerate(domains[:2])]
    codes = [r.wait(timeout=360 + 5 * duration) for r in runs]
    recs = [read_recording(r.record) for r in runs]
    steps = round(duration / dt)
    rows = [("command", *(r.command for r in runs)),
            ("`fowt launch` exit status, wall time", *(f"{c}, {r.wall:.0f} s" for c, r in zip(codes, runs))),
            ("standard `mcap` reader", *(rec["reader"] for rec in recs)),
            ("steps recorded (pose and twist) / expected",
             *(f"{len(_states(rec))} / {steps}" for rec in recs))]
    counters = [plant_counters(rec, r.text()) for rec, r in zip(recs, runs)]
    for key in counters[0]:
        rows.append((key, *(c.get(key, "") for c in counters)))
    rows.append(("states bit-identical, run 1 vs run 2", compare_states(*map(_states, recs)), ""))
    return rows, {f"lockstep 100 Hz x {duration:g} s (determinism run {i + 1})": (rec, r, steps, dt, True)
                  for i, (rec, r) in enumerate(zip(recs, runs))}


# ----------------------------------------------------------------------------- 2. loss
def loss_row(name: str, rec: dict, run: Launch, steps: int, dt: float, lockstep: bool) -> tuple:
    expected = expected_stamps(steps, dt, lockstep)
    lost = {t: len(want - rec["stamps"].get(t, {}).keys()) for t, want in expected.items()}
    n_exp = sum(len(v) for v in expected.values())
    summary = re.findall(r"\[recorder\] (recorded .*)", run.text())
    counters = plant_counters(rec, run.text())
    return (name, f"{n_exp}", f"{n_exp - sum(lost.values())}", f"**{sum(lost.values())}**",
            ", ".join(f"{t} {n}" for t, n in lost.items() if n) or "-",
            ", ".join(f"{k} {v}" for k, v in counters.items()), rec["reader"],
            summary[-1] if summary else "(no summary line)")


def loss(procs: Processes, domain: int, runs: list[tuple[str, float, float]], seed: int) -> dict:
    """Each (mode, dt, duration) recorded alone on `domain`; the recordings for loss_row."""
    out = {}
    for mode, dt, duration in runs:
        name = f"{mode} {1 / dt:g} Hz x {duration:g} s"
        path = procs.tmp / f"loss_{mode}_{round(1 / dt)}.mcap"
        run = Launch(procs, f"loss_{mode}_{round(1 / dt)}", domain, mode, duration, path, dt=dt,
                     seed=seed, timeout=300 + 10 * duration)
        code = run.wait(timeout=360 + 10 * duration)
        out[f"{name} (exit {code}, {run.wall:.0f} s wall)"] = (read_recording(path), run,
                                                              round(duration / dt), dt, mode == "lockstep")
    return out


# ----------------------------------------------------------------------------- 3. stop cycles
def launch_stop_cycles(procs: Processes, domain: int, n: int, rng: random.Random) -> list[dict]:
    """`fowt launch --record` SIGINTed 1-6 s after its plant's first /clock (under load the
    graph takes seconds to start, and a stop before the run tests no backlog)."""
    results = []
    peer = Peer(domain)
    try:
        for i in range(n):
            results.append(_launch_stop(procs, peer, domain, i, rng))
    finally:
        peer.close()
    return results


def _launch_stop(procs: Processes, peer: Peer, domain: int, i: int, rng: random.Random) -> dict:
    path = procs.tmp / f"stop_launch_{i}.mcap"
    clocks = peer.clocks
    run = Launch(procs, f"stop_launch_{i}", domain, "lockstep", 3600, path, seed=i)
    ready = wait_for(lambda: peer.clocks > clocks, 120, 0.05)
    pid = run.pid_of("recorder")
    if ready is None or pid is None:
        run.wait(0)
        return {"ok": False, "error": "the run did not start", "rc": None}
    time.sleep(rng.uniform(1.0, 6.0))
    t0 = time.monotonic()
    run.proc.send_signal(signal.SIGINT)          # the launcher alone, as a Ctrl-C would
    rec_exit = wait_for(lambda: exited(pid), 60)
    rc = run.wait(60)
    ok, messages, error = standard_open(path)
    return {"ok": ok, "messages": messages, "error": error, "rc": rc, "close_s": rec_exit, "path": path,
            "launcher_s": time.monotonic() - t0, "failed": "FAILED" in run.text()}


def escalate(proc: subprocess.Popen) -> tuple[str, float]:
    """ros2 launch's stop of one process: SIGINT, SIGTERM 5 s later, SIGKILL 10 s after that.
    Returns the signal that ended it ("" if none was needed) and the time from SIGINT to its exit."""
    t0 = time.monotonic()
    end = stop_groups([proc], wait=(5.0, 10.0, 10.0))[0]
    return (signal.Signals(end.signal).name if end.signal else ""), time.monotonic() - t0


def escalation_cycles(procs: Processes, domain: int, n: int, rng: random.Random) -> list[dict]:
    """`fowt record` alone, fed by a lockstep graph without a recorder, stopped as ros2 launch does."""
    feeder = Launch(procs, "feeder", domain, "lockstep", 1e5, seed=7)
    results = []
    try:
        peer = Peer(domain)
        wait_for(lambda: peer.clocks > 0, 120, 0.05)        # the feeder steps
        peer.close()
        for i in range(n):
            path, log = procs.tmp / f"stop_record_{i}.mcap", procs.tmp / f"stop_record_{i}.log"
            rec = procs.spawn([PYTHON, "-m", "fowt_control.cli", "record", "-o", str(path), "--overwrite"],
                              domain, log)
            wait_for(lambda f=log, p=rec: "recording to" in _read(f) or p.poll() is not None, 90, 0.05)
            if "recording to" not in _read(log):
                escalate(rec)
                results.append({"ok": False, "error": "recorder did not start", "rc": rec.returncode})
                continue
            time.sleep(rng.uniform(1.0, 6.0))
            ended_by, close_s = escalate(rec)
            ok, messages, error = standard_open(path)
            results.append({"ok": ok, "messages": messages, "error": error, "rc": rec.returncode,
                            "path": path, "close_s": close_s, "ended_by": ended_by})
    finally:
        feeder.proc.send_signal(signal.SIGINT)
        feeder.wait(60)
    return results


def repaired(env: dict, results: list[dict]) -> str:
    """How many of the files the standard reader refused it opens after `fowt record --repair`
    (where the recorder has that flag; the repaired file: FILE itself or a new FILE*.mcap)."""
    refused = [r["path"] for r in results if not r["ok"] and r.get("path") and r["path"].exists()]
    if not refused:
        return "-"
    cli = [PYTHON, "-m", "fowt_control.cli", "record"]
    if "--repair" not in subprocess.run([*cli, "--help"], env=env, capture_output=True, text=True).stdout:
        return "(no `fowt record --repair` yet)"
    opened = 0
    for path in refused:
        before = {p: p.stat().st_mtime for p in path.parent.glob(f"{path.stem}*.mcap")}
        subprocess.run([*cli, "--repair", str(path)], env=env, capture_output=True, timeout=300)
        after = [p for p in path.parent.glob(f"{path.stem}*.mcap") if before.get(p) != p.stat().st_mtime]
        opened += any(standard_open(p)[0] for p in after or [path])
    return f"{opened} / {len(refused)}"


def stop_row(name: str, results: list[dict], env: dict) -> tuple:
    from collections import Counter

    times = [r["close_s"] for r in results if r.get("close_s") is not None]
    errors = sorted({r["error"] for r in results if r["error"]})
    ends = Counter(r.get("ended_by") or f"exit {r['rc']}" for r in results)
    failed = sum(r.get("failed", False) for r in results)
    return (name, f"**{sum(r['ok'] for r in results)} / {len(results)}**",
            f"{statistics.median(times):.2f} / {max(times):.2f} s" if times else "-",
            ", ".join(f"{k}: {v}" for k, v in sorted(ends.items()))
            + (f"; 'FAILED' said {failed}x" if failed else ""),
            f"{statistics.median(r.get('messages', 0) for r in results):.0f}",
            ", ".join(errors) or "-", repaired(env, results))


# ----------------------------------------------------------------------------- 4. fuzz
# s between two malformed messages: the subscriptions keep the last 100, and a busy node must
# not lose them to its queue (that would be a QoS loss, not a rejection)
PACE = 0.01


def _stamp(ns: int):
    from builtin_interfaces.msg import Time

    return Time(sec=ns // NS, nanosec=ns % NS)


def bad_commands():
    """(kind, JointState) for the plant's /fowt/cmd/actuators; stamps filled in by the caller."""
    from sensor_msgs.msg import JointState

    def cmd(name=("blade_pitch", "generator"), position=(0.1, 0.0), effort=(0.0, 43090.0), frame=""):
        m = JointState(name=list(name), position=list(position), effort=list(effort))
        m.header.frame_id = frame
        return m

    nan, inf = math.nan, math.inf
    return [("NaN blade pitch", cmd(position=(nan, 0.0))), ("inf torque", cmd(effort=(0.0, inf))),
            ("-inf pitch and NaN torque", cmd(position=(-inf, 0.0), effort=(0.0, nan))),
            ("wrong joint names", cmd(name=("pitch", "torque"))), ("no joint names", cmd(name=())),
            ("extra joint name", cmd(name=("blade_pitch", "generator", "yaw"), position=(0.1, 0, 0),
                                     effort=(0, 43090.0, 0))),
            ("position too short", cmd(position=())), ("effort too short", cmd(effort=(0.0,))),
            ("position longer than names", cmd(position=(0.1, 0, 0, 0, 0))),
            ("wrong frame", cmd(frame="bogus"))]


def bad_poses():
    """(kind, PoseStamped) for the controller's /fowt/platform/pose."""
    from geometry_msgs.msg import PoseStamped

    def pose(q=(0.0, 0.0, 0.0, 1.0), p=(0.0, 0.0, 0.0), frame="world"):
        m = PoseStamped()
        m.header.frame_id = frame
        m.pose.position.x, m.pose.position.y, m.pose.position.z = p
        o = m.pose.orientation
        o.x, o.y, o.z, o.w = q
        return m

    nan, inf = math.nan, math.inf
    return [("zero quaternion", pose(q=(0.0, 0.0, 0.0, 0.0))), ("NaN quaternion", pose(q=(0, 0, 0, nan))),
            ("inf quaternion", pose(q=(inf, 0, 0, 1))),
            ("quaternion norm overflows", pose(q=(1e200, 0, 0, 1e200))),
            ("non-unit quaternion (norm 2)", pose(q=(0, 0, 0, 2.0))), ("NaN surge", pose(p=(nan, 0, 0))),
            ("inf heave", pose(p=(0, 0, inf))), ("NaN everywhere", pose(q=(nan,) * 4, p=(nan,) * 3)),
            ("wrong frame", pose(frame="bogus")), ("stamp 1e6 s ahead", pose())]


def _node_state(peer: Peer, proc: subprocess.Popen, status: str, since: float) -> tuple[str, dict]:
    fresh = wait_for(lambda: peer.diag.get(status, (0.0, {}))[0] > since, 10, 0.05) is not None
    values = peer.diag.get(status, (0.0, {}))[1]
    alive = "yes" if proc.poll() is None else f"NO (exit {proc.returncode})"
    return alive + ("" if fresh else ", no /diagnostics after the fuzz"), values


def fuzz_plant(procs: Processes, peer: Peer, domain: int, n: int) -> tuple:
    from sensor_msgs.msg import JointState

    from fowt_control.bringup.graph import MODULES, ros_args

    plant = procs.spawn([PYTHON, "-m", MODULES["plant"], *ros_args(
        {"mode": "realtime", "diagnostics_period": 0.5})], domain, procs.tmp / "fuzz_plant.log")
    pub = peer.publisher(JointState, CMD)
    wait_for(lambda: pub.get_subscription_count() > 0 and "fowt plant" in peer.diag, 60, 0.05)
    kinds, now = bad_commands(), time.time_ns()
    for i in range(n):
        msg = kinds[i % len(kinds)][1]
        msg.header.stamp = _stamp(now + i * 10_000_000)
        pub.publish(msg)
        time.sleep(PACE)
    pub.wait_for_all_acked(_duration(10))
    alive, values = _node_state(peer, plant, "fowt plant", time.monotonic() + 1.0)
    counters = {k: v for k, v in values.items() if COUNTER.match(k) or k == "commands_received"}
    stop_groups([plant], (signal.SIGINT,), wait=10)
    return ("plant", CMD, f"{n} ({len(kinds)} kinds)", alive, "-",
            ", ".join(f"{k} {v}" for k, v in counters.items()))


def _duration(seconds: float):
    from rclpy.duration import Duration

    return Duration(seconds=seconds)


def fuzz_controller(procs: Processes, peer: Peer, domain: int, n: int) -> tuple:
    """Each malformed pose goes with a valid twist of its stamp (the controller acts on pairs);
    then one valid pair: does it still answer?"""
    from geometry_msgs.msg import PoseStamped, TwistStamped

    from fowt_control.bringup.graph import MODULES, ros_args

    params = {"law": "pd", "period": CONTROL_PERIOD}
    ctrl = procs.spawn([PYTHON, "-m", MODULES["controller"], *ros_args(params)], domain,
                       procs.tmp / "fuzz_controller.log")
    pose_pub, twist_pub = peer.publisher(PoseStamped, POSE), peer.publisher(TwistStamped, TWIST)
    wait_for(lambda: pose_pub.get_subscription_count() and twist_pub.get_subscription_count()
             and "fowt controller" in peer.diag, 60, 0.05)
    kinds, period = bad_poses(), round(CONTROL_PERIOD * NS)
    twist = TwistStamped()
    twist.header.frame_id = "world"
    for i in range(n):
        kind, msg = kinds[i % len(kinds)]
        stamp = (i + 1) * period + (10**6 * NS if kind.startswith("stamp") else 0)
        msg.header.stamp = twist.header.stamp = _stamp(stamp)
        pose_pub.publish(msg)
        twist_pub.publish(twist)
        time.sleep(PACE)
    last = (n + 1) * period + 10**6 * NS + period          # beyond every stamp sent
    good = bad_poses()[-1][1]
    good.header.stamp = twist.header.stamp = _stamp(last)
    pose_pub.publish(good)
    twist_pub.publish(twist)
    answered = wait_for(lambda: last in peer.answers, 10, 0.05) is not None
    alive, values = _node_state(peer, ctrl, "fowt controller", time.monotonic() + 1.0)
    counters = {k: v for k, v in values.items() if COUNTER.match(k) or k in ("ticks", "repeated_stamps")}
    stop_groups([ctrl], (signal.SIGINT,), wait=10)
    return ("controller", f"{POSE} (+ valid {TWIST})", f"{n} ({len(kinds)} kinds)", alive,
            "yes" if answered else "no", ", ".join(f"{k} {v}" for k, v in counters.items()) or "(none)")


def fuzz_test_row(env: dict) -> tuple | None:
    """tests/ros/test_fuzz.py, when the merged tree has one: its pytest result."""
    test = ROOT / "tests" / "ros" / "test_fuzz.py"
    if not test.exists():
        return None
    t0 = time.monotonic()
    res = subprocess.run([PYTHON, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(test)], env=env,
                         capture_output=True, text=True, timeout=900, cwd=ROOT)
    tail = (res.stdout.strip().splitlines() or ["(no output)"])[-1]
    return ("tests/ros/test_fuzz.py", "(its own)", "(its own)", f"pytest exit {res.returncode}", "-",
            f"{tail} ({time.monotonic() - t0:.0f} s)")


def fuzz(procs: Processes, domain: int, n: int) -> list[tuple]:
    peer = Peer(domain)
    try:
        rows = [fuzz_plant(procs, peer, domain, n), fuzz_controller(procs, peer, domain, n)]
    finally:
        peer.close()
    row = fuzz_test_row(procs.env)
    return rows + ([row] if row else [])


# ----------------------------------------------------------------------------- output
def table(title: str, header: tuple, rows: list[tuple]) -> str:
    lines = [f"\n### {title}\n", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smoke version: 20 s runs, 3 + 3 stop cycles")
    ap.add_argument("--duration", type=float, default=None, metavar="S",
                    help="determinism runs [simulated s], 20..600 (default 120, --quick 20)")
    ap.add_argument("--cycles", type=int, default=None,
                    help="stop cycles of each kind (default 20, --quick 3)")
    ap.add_argument("--fuzz", type=int, default=None, metavar="N",
                    help="malformed messages per node (default 200, --quick 50)")
    ap.add_argument("--seed", type=int, default=1, help="the determinism runs' seed; the stop moments' seed")
    ap.add_argument("--domains", default="60-99", metavar="A-B", help="ROS domains to pick 4 free ones from")
    ap.add_argument("--only", nargs="+", choices=("determinism", "loss", "stop", "fuzz"),
                    default=("determinism", "loss", "stop", "fuzz"))
    ap.add_argument("--keep", default=None, metavar="DIR", help="keep recordings and logs in DIR")
    a = ap.parse_args(argv)
    a.duration = a.duration or (20.0 if a.quick else 120.0)
    if not 20.0 <= a.duration <= 600.0:
        ap.error(f"--duration: {a.duration:g} outside 20..600 s")
    a.cycles = a.cycles if a.cycles is not None else (3 if a.quick else 20)
    a.fuzz = a.fuzz or (50 if a.quick else 200)
    return a


def run_sections(a, procs: Processes, domains: list[int]):
    """Yields each table as soon as it is measured."""
    rng = random.Random(a.seed)
    recordings = {}
    if "determinism" in a.only:
        rows, recordings = determinism(procs, domains, a.duration, a.seed)
        yield table(f"Determinism: two lockstep runs of seed {a.seed} at once (domains {domains[0]}, "
                    f"{domains[1]})", ("measure", "run 1", "run 2"), rows)
    if "loss" in a.only:
        short = (3.0, 10.0) if a.quick else (30.0, 120.0)
        recordings.update(loss(procs, domains[0], [("lockstep", 0.001, short[0]), ("fast", 0.01, short[1])],
                               a.seed))
    if recordings:
        yield table("Recorder loss: stamps expected vs recorded (pose, twist, joints, /clock, wave, "
                    "wind; commands in lockstep)",
                    ("run", "expected", "recorded", "lost", "lost per topic", "plant counters",
                     "standard `mcap` reader", "recorder's summary"),
                    [loss_row(name, *rec) for name, rec in recordings.items()])
    if "stop" in a.only:
        rows = [stop_row(f"`fowt launch --mode lockstep --record`, SIGINT 1-6 s after the first /clock "
                         f"(x{a.cycles})", launch_stop_cycles(procs, domains[2], a.cycles, rng), procs.env),
                stop_row(f"`fowt record` fed by a lockstep graph, ros2-launch escalation SIGINT / 5 s "
                         f"SIGTERM / 10 s SIGKILL (x{a.cycles})",
                         escalation_cycles(procs, domains[3], a.cycles, rng), procs.env)]
        yield table("Stop cycles: files the standard `mcap` reader opens",
                    ("cycles", "files opened", "SIGINT -> recorder exit p50 / max", "ended by",
                     "messages per file (median)", "reader errors", "refused, opened after repair"),
                    rows)
    if "fuzz" in a.only:
        yield table(f"Fuzz: malformed messages ({a.fuzz} per node)",
                    ("node", "topic", "sent", "alive after", "answers a valid pose after", "counters"),
                    fuzz(procs, domains[1], a.fuzz))


def main(argv=None) -> int:
    a = parse_args(argv)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1",
               AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH") or sys.prefix)
    env.pop("ROS_LOCALHOST_ONLY", None)
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", AMENT_PREFIX_PATH=env["AMENT_PREFIX_PATH"])
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))     # run the finally below
    claims = contextlib.ExitStack()
    domains = free_domains(a.domains, 4, claims)
    tmp = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="bench_reliability_"))
    tmp.mkdir(parents=True, exist_ok=True)
    procs = Processes(env, tmp)
    t0 = time.monotonic()
    commit = subprocess.run(["git", "-C", str(ROOT), "log", "-1", "--format=%h %cs"], capture_output=True,
                            text=True).stdout.strip()
    print(f"FOWT reliability benchmark ({commit}; {os.cpu_count()} cores, two busy CPU loops beside it; "
          f"load avg {os.getloadavg()[0]:.1f} at start)", flush=True)
    try:
        busy_loops(procs)
        for text in run_sections(a, procs, domains):
            print(text, flush=True)
    finally:
        procs.close()
        claims.close()
        if not a.keep:
            import shutil

            shutil.rmtree(tmp, ignore_errors=True)
    print(f"\n(load avg {os.getloadavg()[0]:.1f} at the end; {time.monotonic() - t0:.0f} s in all)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
