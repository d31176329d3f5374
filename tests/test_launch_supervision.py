"""`fowt launch`'s supervision (fowt_control.bringup.supervision, launcher.launch_main): the real
nodes over real DDS, each run in a ROS domain of its own (90-101, claimed with an flock),
checked by pid and process group for nothing left behind."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from support import assert_bulk_decodes_as_mcap_ros2, claim_domain_id, spawn

from fowt_control.bringup import graph, options, supervision
from fowt_sim import child_process

REPO = Path(__file__).resolve().parent.parent
PYTHON = sys.executable
MCAP_MAGIC = b"\x89MCAP0\r\n"
STARTED = re.compile(r"\[launch\] started ([\w+]+) \(pid (\d+)\)")


# ---------------------------------------------------------------------------- helpers


@pytest.fixture
def domain_id():
    with claim_domain_id(range(90, 102)) as did:
        yield did


def _env(did: int) -> dict:
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(did), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               AMENT_PREFIX_PATH=str(Path(PYTHON).parent.parent), PYTHONUNBUFFERED="1")
    return env


def _gone(pid: int) -> bool:
    """Neither the process nor any member of its process group exists."""
    for probe in (os.kill, os.killpg):
        try:
            probe(pid, 0)
            return False
        except ProcessLookupError:
            pass
    return True


class Run:
    """`python -m fowt_control.bringup.launcher ...` in the background, output to files."""

    def __init__(self, tmp_path: Path, did: int, *args: str):
        self.out, self.err = tmp_path / "stdout.txt", tmp_path / "stderr.txt"
        with open(self.out, "wb") as out, open(self.err, "wb") as err:
            self.proc = spawn(
                [PYTHON, "-m", "fowt_control.bringup.launcher", "--domain-id", str(did), *args],
                env=_env(did), stdout=out, stderr=err, cwd=tmp_path)

    def stdout(self) -> str:
        return self.out.read_text(errors="replace")

    def stderr(self) -> str:
        return self.err.read_text(errors="replace")

    def children(self) -> dict[str, int]:
        return {name: int(pid) for name, pid in STARTED.findall(self.stdout())}

    def wait_for(self, pattern: str, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and self.proc.poll() is None:
            if re.search(pattern, self.stdout() + self.stderr()):
                return True
            time.sleep(0.1)
        return bool(re.search(pattern, self.stdout() + self.stderr()))

    def finish(self, timeout: float) -> int:
        try:
            return self.proc.wait(timeout=timeout)
        finally:
            # a launcher that failed its job must not leave the graph running for the next test
            child_process.stop_groups([self.proc, *self.children().values()], (signal.SIGKILL,))


def _assert_all_gone(run: Run, expected: set[str]) -> None:
    children = run.children()
    assert set(children) == expected, run.stdout()
    left = {name: pid for name, pid in children.items() if not _gone(pid)}
    assert not left, f"left behind: {left}"


BROKEN_PLANT = """
import sys
print("[INFO] [1.0] [plant]: lockstep mode", flush=True)
print("[ERROR] [2.0] [plant]: done after 500 steps (5 s simulated, real-time factor 3.0); "
      "not deterministic: 12 steps on fallback; lost: 3 dropped on /fowt/wave", file=sys.stderr)
sys.exit(1)
"""


def test_the_reason_a_plant_gives_for_failing_is_named(capsys):
    """The plant's closing line says why it exits 1; fowt launch repeats it (no ROS needed)."""
    child = supervision.Child("plant", [PYTHON, "-c", BROKEN_PLANT])
    assert supervision.supervise([child], dict(os.environ)) == 1
    err = capsys.readouterr().err
    assert ("FAILED plant: exited with status 1: not deterministic: 12 steps on fallback; "
            "lost: 3 dropped on /fowt/wave") in err, err


PROGRESSING_PLANT = """
for t in (1.0, 2.0):
    print(f"[INFO] [1.0] [plant]: progress: {t:.3f} s simulated of 4 s, real-time factor 3.50", flush=True)
print("[INFO] [2.0] [plant]: done after 400 steps", flush=True)
"""


def test_the_plants_progress_lines_become_the_progress_report(capsys):
    import io

    from fowt_sim.progress import Progress

    shown = io.StringIO()      # not a terminal: a plain line (every 0 s here) instead of a bar
    child = supervision.Child("plant", [PYTHON, "-c", PROGRESSING_PLANT])
    progress = Progress("fowt launch", 4.0, "s simulated", stream=shown, every=0.0, clock=lambda: 0.0)
    assert supervision.supervise([child], dict(os.environ), progress=progress) == 0
    out = capsys.readouterr().out
    assert "progress:" not in out and "[plant] [INFO] [2.0] [plant]: done after 400 steps" in out, out
    lines = shown.getvalue().splitlines()
    assert lines[:2] == ["fowt launch: 1/4 s simulated (25%), real-time factor 3.50",
                         "fowt launch: 2/4 s simulated (50%), real-time factor 3.50, 0 s left"], lines


# ---------------------------------------------------------------------------- real processes


def test_lockstep_run_finishes_and_leaves_nothing(tmp_path, domain_id):
    run = Run(tmp_path, domain_id, "--mode", "lockstep", "--duration", "5", "--record", "run.mcap",
              "--timeout", "60")
    rc = run.finish(timeout=90)
    out = run.stdout()
    assert rc == 0, out[-3000:] + run.stderr()[-3000:]
    assert "plant finished the duration" in out
    for name in ("plant", "controller", "disturbance", "recorder"):
        assert re.search(rf"^\[{name}\] ", out + run.stderr(), re.M), f"no output from {name}"
    _assert_all_gone(run, {"recorder", "disturbance", "controller", "plant"})
    data = (tmp_path / "run.mcap").read_bytes()
    assert data.startswith(MCAP_MAGIC) and data.endswith(MCAP_MAGIC)   # closed complete
    _assert_markers_follow_the_pose(tmp_path / "run.mcap", duration=5.0)
    # what the graph recorded (Fast DDS's CDR) decodes in bulk as mcap_ros2 decodes it
    assert assert_bulk_decodes_as_mcap_ros2(tmp_path / "run.mcap") > 500 * 5


RUN_TOPICS = ("/fowt/platform/pose", "/fowt/platform/twist", "/fowt/rotor/joint_states",
              "/fowt/cmd/actuators", "/fowt/wave", "/fowt/wind", "/clock")


def _stamped_samples(path: Path) -> dict:
    """topic -> {stamp ns: every field of the sample}; a stamp sent again (a waiting plant's
    resend, the disturbance's) must carry the same values."""
    from fowt_sim.mcap_io.bulk import read_tables

    out = {}
    for topic, table in read_tables(path, RUN_TOPICS).items():
        samples, stamps = {}, table.stamp_ns()
        for g in table.groups:
            for j, row in enumerate(g.rows):
                values = (tuple(sorted(g.strings.items())),
                          tuple((k, np.atleast_1d(v[j]).tobytes()) for k, v in sorted(g.fields.items())))
                assert samples.setdefault(int(stamps[row]), values) == values, (topic, int(stamps[row]))
        out[topic] = samples
    return out


@pytest.mark.long
def test_inputs_ahead_of_the_clock_change_no_sample(tmp_path, domain_id):
    """Lockstep with the disturbance and the open-loop controller (the experiment's chirp)
    publishing up to their default leads ahead of the plant, and with both leads 0 (each
    sample and command only once the plant is at its step): every stamped sample of the
    run's own topics is the same, bit for bit."""
    runs = {}
    for lead in ("0", None):
        folder = tmp_path / f"lead_{lead}"
        folder.mkdir()
        run = Run(folder, domain_id, "--mode", "lockstep", "--duration", "10", "--dt", "0.05",
                  "--control-period", "0.05", "--seed", "3", "--excitation", "chirp", "--record", "run.mcap",
                  "--timeout", "90",
                  *(["--disturbance-lead", lead, "--controller-lead", lead] if lead is not None else []))
        assert run.finish(timeout=120) == 0, run.stdout()[-3000:] + run.stderr()[-3000:]
        runs[lead] = _stamped_samples(folder / "run.mcap")
    zero, default = runs["0"], runs[None]
    steps = set(range(0, 200 * 50_000_000, 50_000_000))         # 10 s at 0.05 s
    for topic in RUN_TOPICS:
        common = set(zero[topic]) & set(default[topic])
        assert steps <= common, (topic, sorted(steps - common)[:5])
        assert all(zero[topic][s] == default[topic][s] for s in common), topic
    for topic in ("/fowt/wave", "/fowt/cmd/actuators"):             # they did run ahead
        assert len(default[topic]) > len(zero[topic]), topic
    pitch = {dict(zero["/fowt/cmd/actuators"][s][1])["position"] for s in steps}
    assert len(pitch) > len(steps) / 3                 # the chirps (from 5 s of 10): a new pitch each tick


def _pose_values(pose) -> tuple:
    p, q = pose.position, pose.orientation
    return p.x, p.y, p.z, q.x, q.y, q.z, q.w


def _assert_markers_follow_the_pose(path: Path, duration: float) -> None:
    """The turbine markers, decoded by the independent reader (mcap_ros2), one set every
    0.2 s of simulated time, the barge at the platform pose of the same stamp, the rotor turning."""
    from mcap_ros2.reader import read_ros2_messages

    poses, marker_sets = {}, {}
    for m in read_ros2_messages(str(path), topics=["/fowt/platform/pose", "/fowt/markers"]):
        if m.channel.topic == "/fowt/platform/pose":
            stamp = m.ros_msg.header.stamp
            poses[(stamp.sec, stamp.nanosec)] = m.ros_msg.pose
        else:
            stamp = m.ros_msg.markers[0].header.stamp
            marker_sets[(stamp.sec, stamp.nanosec)] = m.ros_msg.markers
    assert len(marker_sets) == round(duration / 0.2), sorted(marker_sets)
    barges = set()
    for stamp, markers in marker_sets.items():
        assert [mk.id for mk in markers] == list(range(7))
        assert {mk.header.frame_id for mk in markers} == {"world"}
        barge, pose = _pose_values(markers[0].pose), _pose_values(poses[stamp])
        assert barge == pose, stamp
        barges.add(barge)
    assert len(barges) > len(marker_sets) / 2       # the platform moves in the waves
    blades = {(mk.pose.orientation.x, mk.pose.orientation.w)
              for markers in marker_sets.values() for mk in markers if mk.id == 4}
    assert len(blades) == len(marker_sets)          # the blade is somewhere else every time


@pytest.mark.long
def test_composed_lockstep_run_records_the_closed_loop(tmp_path, domain_id):
    from fowt_sim.mcap_io.reader import read_messages

    run = Run(tmp_path, domain_id, "--mode", "lockstep", "--duration", "5", "--compose",
              "--record", "run.mcap", "--timeout", "60")
    rc = run.finish(timeout=90)
    out = run.stdout() + run.stderr()
    assert rc == 0, out[-3000:]
    assert re.search(r"^\[plant\+controller\] .*\[controller\]: law pd", out, re.M), out[-3000:]
    _assert_all_gone(run, {"recorder", "disturbance", "plant+controller"})
    stamps = {"/fowt/platform/pose": set(), "/fowt/cmd/actuators": set()}
    for m in read_messages(tmp_path / "run.mcap", stamps):
        stamps[m.topic].add((m.msg.header.stamp.sec, m.msg.header.stamp.nanosec))
    # 5 s: 500 plant steps, a command every 0.05 s, all recorded from the other process (a
    # lockstep plant that waits re-announces its step: a stamp may come twice)
    counts = {topic: len(s) for topic, s in stamps.items()}
    assert counts == {"/fowt/platform/pose": 500, "/fowt/cmd/actuators": 100}, counts


def test_sigint_stops_every_child(tmp_path, domain_id):
    run = Run(tmp_path, domain_id, "--mode", "realtime", "--duration", "120", "--record", "rt.mcap")
    assert run.wait_for(r"\[launch\] started plant", 40), run.stdout() + run.stderr()
    assert run.wait_for(r"\[plant\] ", 20), run.stdout() + run.stderr()
    time.sleep(1.0)
    children = run.children()
    assert all(not _gone(pid) for pid in children.values()), children
    run.proc.send_signal(signal.SIGINT)
    rc = run.finish(timeout=30)
    assert rc == 128 + signal.SIGINT, run.stdout()[-3000:] + run.stderr()[-3000:]
    assert "FAILED" not in run.stderr(), run.stderr()
    _assert_all_gone(run, {"recorder", "disturbance", "controller", "plant"})
    data = (tmp_path / "rt.mcap").read_bytes()
    assert data.endswith(MCAP_MAGIC)


class _Seen:
    """A stream for one child's output pumps: keeps the text, notes when `pattern` is written."""

    def __init__(self, pattern: str):
        self.pattern, self.event, self.parts = re.compile(pattern), threading.Event(), []

    def write(self, text: str) -> None:
        self.parts.append(text)
        if self.pattern.search(text):
            self.event.set()

    def flush(self) -> None:
        pass

    def text(self) -> str:
        return "".join(self.parts)


# `python -X importtime` writes a line as each module is imported: this one comes when a node
# package has installed its early stop handler, before the node module imports rclpy and numpy
NODE_PACKAGE_IMPORTED = r"\|\s+fowt_(sim|control)\.nodes\n"


def test_a_node_stopped_while_importing_stops_cleanly(tmp_path, domain_id, monkeypatch):
    """The launcher stops the whole graph as soon as each node's package is imported (its early
    stop handler installed, the node module's imports maybe not yet done): each ends as on any
    stop (exit 0, no traceback), and none is called failed."""
    for key, value in _env(domain_id).items():
        monkeypatch.setenv(key, value)
    args = options.build_parser().parse_args(
        ["--mode", "lockstep", "--duration", "5", "--record", str(tmp_path / "r.mcap"), "--quiet"])
    children = graph.build_children(args, options.validate(args)[0])
    seen = {}
    try:
        for child in children:
            child.argv[1:1] = ["-X", "importtime"]
            seen[child.name] = _Seen(NODE_PACKAGE_IMPORTED)
            with monkeypatch.context() as streams:       # the pumps write where sys.std* point now
                streams.setattr(sys, "stdout", seen[child.name])
                streams.setattr(sys, "stderr", seen[child.name])
                supervision.start(child, dict(os.environ))
        for child in children:
            assert seen[child.name].event.wait(120), seen[child.name].text()[-3000:]
        supervision.stop(children, sigint_grace=60, sigterm_grace=30, recorder_grace=60)
    finally:
        child_process.stop_groups([c.proc for c in children if c.proc is not None], (signal.SIGKILL,))
    for child in children:
        text = seen[child.name].text()
        assert child.proc.returncode == 0 and "Traceback" not in text, text[-3000:]
        assert not child.failure and not child.killed, (child.name, child.failure)
    assert {c.name for c in children} == {"recorder", "disturbance", "controller", "plant"}


# The controller's script: its package imported, a SIGTERM, then the node module imported and run.
SIGTERM_WHILE_IMPORTING = (
    "import sys; sys.argv[0] = 'controller'; import fowt_control.nodes, os, signal; "
    "os.kill(os.getpid(), signal.SIGTERM); import runpy; "
    "runpy.run_module('fowt_control.nodes.controller_node', run_name='__main__')")


def test_sigterm_while_importing_is_a_clean_stop(domain_id):
    """A SIGTERM before the node module (rclpy, numpy) is imported: the node starts, sees the
    stop and ends as on any stop."""
    proc = subprocess.run([PYTHON, "-c", SIGTERM_WHILE_IMPORTING], env=_env(domain_id),
                          capture_output=True, text=True, timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    assert "Traceback" not in out and "[controller]: law pd" in out, out[-3000:]


def test_the_early_stop_handler_knows_every_node_script():
    """A console script runs a node when early_stop.NODE_SCRIPTS names it (ros2 run, the launch file)."""
    from fowt_sim.nodes.runtime import early_stop

    scripts = set()
    for package in ("fowt_sim", "fowt_control"):
        setup = (REPO / "src" / package / "setup.py").read_text()
        scripts |= set(re.findall(r'"(\w+) = fowt_\w+\.nodes\.\w+:main"', setup))
    assert "plant" in scripts and scripts == early_stop.NODE_SCRIPTS


def test_a_failing_node_is_named_and_the_rest_stopped(tmp_path, domain_id):
    run = Run(tmp_path, domain_id, "--mode", "realtime", "--duration", "120")
    # Every node up before the kill: the failure is one of a running graph (the controller's
    # shared-memory segments exist to be removed, the others are stopped running, not starting).
    for node in ("controller", "disturbance", "plant"):
        assert run.wait_for(rf"\[{node}\] .*(law |realtime mode)", 60), run.stdout() + run.stderr()
    pid = run.children()["controller"]
    segments = child_process.owned_shm_segments([pid])
    os.kill(pid, signal.SIGKILL)
    try:
        rc = run.finish(timeout=30)
    finally:
        for path in segments:          # what the killed controller cannot remove itself
            path.unlink(missing_ok=True)
    assert rc == 1
    err = run.stderr()
    assert re.search(r"FAILED controller: exited with status -9", err), err
    assert "failed: controller" in err and "FAILED plant" not in err
    _assert_all_gone(run, {"disturbance", "controller", "plant"})


STUBBORN_NODE = """
import signal, sys, time
import rclpy
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGTERM, signal.SIG_IGN)
rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
node = rclpy.create_node("stubborn")
print("up", flush=True)
time.sleep(120)
"""


def test_a_node_that_ignores_signals_is_killed_and_its_shm_removed(tmp_path, domain_id, monkeypatch):
    script = tmp_path / "stubborn.py"
    script.write_text(STUBBORN_NODE)
    for key, value in _env(domain_id).items():
        monkeypatch.setenv(key, value)
    child = supervision.Child("stubborn", [PYTHON, str(script)])
    supervision.start(child, dict(os.environ))
    assert child.first_line.wait(30), "stand-in node did not start"
    segments = child_process.owned_shm_segments([child.proc.pid])
    assert segments and all(p.exists() for p in segments if not p.name.startswith("sem."))
    assert any(p.name.startswith("fastrtps_port") for p in segments)     # the ports it listens on
    t0 = time.monotonic()
    supervision.stop([child], sigint_grace=0.5, sigterm_grace=0.5)
    assert time.monotonic() - t0 < 30      # a hang check (graces 0.5 + 0.5 s), not a speed check
    assert child.killed and "killed" in child.failure
    assert _gone(child.proc.pid)
    assert not [p for p in segments if p.exists()], segments


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_node_script_path_that_runs_no_node_gets_its_stop_back(sig):
    """`recorder --repair` runs no node: a stop recorded during the imports ends it at
    release(), by that signal, without a traceback."""
    code = ("import os, signal\nfrom fowt_sim.nodes.runtime import early_stop\nearly_stop.install()\n"
            f"os.kill(os.getpid(), {int(sig)})\nprint('recorded', flush=True)\n"
            "early_stop.release()\nprint('not reached')\n")
    proc = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == -sig, proc
    assert proc.stdout.split() == ["recorded"] and "Traceback" not in proc.stderr, proc


def test_the_handlers_a_node_restores_after_its_stop_handler_are_python_s_own():
    """What hand_over returns (what `fowt record` restores) is what was there before install():
    a later SIGTERM ends the process instead of being recorded for no one. (Compared with what
    the process had at its start: SIGINT is inherited as ignored under nohup.)"""
    code = ("import os, signal\nfrom fowt_sim.nodes.runtime import early_stop\n"
            "inherited = signal.getsignal(signal.SIGINT)\nearly_stop.install()\n"
            "old = early_stop.hand_over(lambda *_: print('stop', flush=True))\n"
            "[signal.signal(s, h) for s, h in old.items()]\n"
            "print(old[signal.SIGINT] is inherited is signal.getsignal(signal.SIGINT), flush=True)\n"
            "os.kill(os.getpid(), signal.SIGTERM)\nprint('not reached')\n")
    proc = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == -signal.SIGTERM, proc
    assert proc.stdout.split() == ["True"], proc


STARTING_NODE = """
import signal, sys, time
from fowt_sim.nodes.runtime import early_stop
early_stop.install()                        # as a node package does before its heavy imports
open(sys.argv[1], "w").close()
time.sleep(3.0)                             # still importing: nothing printed yet
print("up", flush=True)
sys.exit(0 if early_stop._pending else 3)   # started, saw the stop: a clean exit
"""


def test_a_node_still_starting_gets_the_time_to_come_up_and_stop(tmp_path):
    """A stop while a node imports is kept, not escalated to SIGKILL after the usual graces."""
    script = tmp_path / "starting.py"
    script.write_text(STARTING_NODE)
    installed = tmp_path / "installed"
    child = supervision.Child("disturbance", [PYTHON, str(script), str(installed)])
    supervision.start(child, dict(os.environ))
    t0 = time.monotonic()
    while not installed.exists():
        assert child.proc.poll() is None and time.monotonic() - t0 < 60, "stand-in did not start"
        time.sleep(0.05)
    supervision.stop([child], sigint_grace=0.2, sigterm_grace=0.2)
    assert child.proc.returncode == 0 and not child.killed and not child.failure, child
