"""Shared fixtures for the ROS tests (real rclpy + DDS).

Every pytest process claims its own ROS_DOMAIN_ID in 40-59 (an flock on
/tmp/fowt_ros_domain_<id>.lock, held for the session), discovery stays on localhost, and
message definitions come from the venv. `ros_env` is the environment for child processes
(also applied to os.environ, for rclpy inside the test process). `kill_and_clean_shm`
SIGKILLs a process and removes the Fast DDS shared-memory files it leaves behind.
This module imports no rclpy, so collection never needs ROS.
"""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

import pytest

from fowt_msgs_py import transport
from fowt_sim.child_process import shm_files, stop_groups

DOMAIN_IDS = range(43, 60)     # 42 is the Makefile's default for `make run`
# The test modules here also run as child scripts (publishers): find support.py without pytest.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from support import claim_domain_id, spawn  # noqa: E402

PYTHON = sys.executable


@pytest.fixture(scope="session")
def ros_domain_id():
    with claim_domain_id(DOMAIN_IDS) as did:
        yield did


@pytest.fixture(scope="session")
def ros_env(ros_domain_id):
    env = {
        "ROS_DOMAIN_ID": str(ros_domain_id),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "AMENT_PREFIX_PATH": os.environ.get("AMENT_PREFIX_PATH") or str(Path(PYTHON).parent.parent),
        "PYTHONUNBUFFERED": "1",
    }
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    yield dict(os.environ)
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _in_use(paths: set[str]) -> set[str]:
    used = set()
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            used |= {str(f) for f in shm_files(int(proc.name))} & paths
    return used


_LEFT_BY_KILLED: set[str] = set()


def clean_shm() -> None:
    """Remove the files left by killed processes that no live process maps any more."""
    files = {f for f in _LEFT_BY_KILLED if os.path.exists(f)}
    for f in files - _in_use(files):
        try:
            os.unlink(f)
        except OSError:
            pass
    _LEFT_BY_KILLED.intersection_update({f for f in files if os.path.exists(f)})


def kill_and_clean_shm(proc) -> None:
    """SIGKILL a subprocess.Popen and remove the Fast DDS shared-memory files it had mapped
    (segments, their `_el` lock files, port segments and semaphores) once no live process
    maps them; what peers still map is removed by `clean_shm` at the end of the test."""
    files = {str(f) for f in shm_files(proc.pid)}
    for f in list(files):
        base = os.path.basename(f)
        if not f.endswith("_el") and not base.startswith("sem."):
            files.add(f + "_el")
        if base.startswith("fastrtps_port") and not f.endswith("_el"):
            files.add(f"/dev/shm/sem.{base}_mutex")
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    _LEFT_BY_KILLED.update(files)
    clean_shm()


@pytest.fixture(autouse=True)
def _clean_shm_after_test():
    yield
    if _LEFT_BY_KILLED:
        clean_shm()


@pytest.fixture
def kill_shm():
    return kill_and_clean_shm


# ----------------------------------------------------------------------------- runtime nodes
# The plant / disturbance / controller tests: every test claims its own ROS_DOMAIN_ID in 60-89
# (flock, released at teardown), starts the nodes as separate process groups and kills what is
# left of them at teardown, removing the shared-memory segments of killed processes.
NODE_DOMAIN_IDS = range(60, 90)
@pytest.fixture
def node_domain():
    """(domain id, environment for child processes), one free id per test."""
    with claim_domain_id(NODE_DOMAIN_IDS) as did:
        env = dict(os.environ, ROS_DOMAIN_ID=str(did), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH") or str(Path(PYTHON).parent.parent),
                   PYTHONUNBUFFERED="1")
        env.update(transport.environment("default", env))      # the nodes as fowt launch starts them
        saved = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"   # for rclpy in this process
        try:
            yield did, env
        finally:
            if saved is None:
                os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
            else:
                os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = saved



class NodeProcesses:
    """Start FOWT nodes (`python -m module --ros-args -p k:=v ...`) and clean them up."""

    def __init__(self, env: dict, log_dir: Path):
        self.env, self.log_dir, self.procs = env, log_dir, []

    def start(self, node: str, **params):
        from fowt_control.bringup.graph import MODULES, ros_args

        return self._popen(node, [MODULES[node], *ros_args(params)])

    def start_script(self, name: str, args: list[str]):
        """A stand-in node: `python ARGS...` (a script of the test's own)."""
        return self._popen(name, args, module=False)

    def start_container(self, **nodes: dict):
        """Several nodes in one process (fowt_control.nodes.container), each with its parameters."""
        from fowt_control.bringup.graph import container_arguments

        return self._popen("+".join(nodes), ["fowt_control.nodes.container", *container_arguments(nodes)])

    def _popen(self, name: str, args: list[str], module: bool = True):
        import subprocess

        args = [PYTHON, *(["-m"] if module else []), *args]
        log = open(self.log_dir / f"{name}_{len(self.procs)}.log", "w+")
        proc = spawn(args, env=self.env, stdout=log, stderr=subprocess.STDOUT)
        proc.log = log
        self.procs.append(proc)
        return proc

    def output(self, proc) -> str:
        proc.log.flush()
        proc.log.seek(0)
        return proc.log.read()

    def kill(self, proc) -> None:
        """SIGKILL the node (its process group) and remove its shared-memory files."""
        kill_and_clean_shm(proc)
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    def stop(self, proc, timeout: float = 10.0) -> int:
        """SIGTERM; a second one halfway through `timeout` (a node still waiting for a killed
        reader's acknowledgements stops waiting), then SIGKILL; the exit code."""
        if not stop_groups([proc], (signal.SIGTERM, signal.SIGTERM), wait=timeout / 2)[0].ended:
            self.kill(proc)
        return proc.returncode

    def close(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                self.stop(proc, timeout=5.0)
            proc.log.close()


@pytest.fixture
def nodes(node_domain, tmp_path):
    procs = NodeProcesses(node_domain[1], tmp_path)
    yield procs
    procs.close()


@pytest.fixture
def probe(node_domain):
    """An rclpy node in this process on the test's domain (its own context), spun in a thread."""
    p = Probe(node_domain[0])
    yield p
    p.close()


class Probe:
    """The test's own view of the graph: records plant outputs (pitch by stamp), joint
    states and /diagnostics with receive times, publishes commands, sets parameters.
    rclpy is imported here, not at module import."""

    def __init__(self, domain_id: int):
        import threading
        import time

        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped
        from rclpy.experimental import EventsExecutor
        from rclpy.qos import HistoryPolicy, QoSProfile
        from sensor_msgs.msg import JointState

        from fowt_msgs_py import convert, topics

        self.convert, self.topics, self.time = convert, topics, time
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = rclpy.create_node("probe", context=self.context)
        self.lock = threading.Lock()
        self.pitch: dict[int, float] = {}          # stamp ns -> pitch deg
        self.received: list[tuple[int, float]] = []  # (stamp ns, time.time() at receipt)
        self.joints: list = []
        # (Subscriptions are all made here: the EventsExecutor does not pick up ones added later.)
        self.diagnostics: dict[str, list[tuple[float, dict]]] = {}
        deep = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1000)   # a test must not drop samples
        self.node.create_subscription(PoseStamped, topics.PLATFORM_POSE.name, self._on_pose, deep)
        self.node.create_subscription(JointState, topics.ROTOR_JOINTS.name, self._on_joints, deep)
        self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, self._on_diag, 100)
        self.commands: list = []                   # (stamp ns, message) of /fowt/cmd/actuators
        self.node.create_subscription(JointState, topics.ACTUATOR_CMD.name, self._on_command, deep)
        # Made by the first send_command: a live command publisher keeps a lockstep plant waiting.
        self.cmd_pub = None
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while self._running:
            self.executor.spin_once(timeout_sec=0.05)

    def _on_pose(self, msg):
        try:
            pitch = self.convert.orientation_from_msg(msg.pose.orientation)[1] * 180.0 / 3.141592653589793
        except self.convert.MalformedMessage:     # test_fuzz's: not the plant's output
            return
        stamp = self.convert.ns_from_stamp(msg.header.stamp)
        now = self.time.time()
        with self.lock:
            self.pitch[stamp] = pitch
            self.received.append((stamp, now))

    def _on_joints(self, msg):
        with self.lock:
            self.joints.append((self.convert.ns_from_stamp(msg.header.stamp), list(msg.position),
                                list(msg.velocity), list(msg.effort)))

    def _on_command(self, msg):
        with self.lock:
            self.commands.append((self.convert.ns_from_stamp(msg.header.stamp), msg))

    def _on_diag(self, msg):
        now = self.time.time()
        with self.lock:
            for status in msg.status:
                self.diagnostics.setdefault(status.name, []).append(
                    (now, {kv.key: kv.value for kv in status.values}))

    def last_diagnostics(self, name: str = "fowt plant") -> dict:
        with self.lock:
            entries = self.diagnostics.get(name, [])
            return dict(entries[-1][1]) if entries else {}

    def wait_for(self, predicate, timeout: float, poll: float = 0.05) -> bool:
        end = self.time.monotonic() + timeout
        while self.time.monotonic() < end:
            if predicate():
                return True
            self.time.sleep(poll)
        return bool(predicate())

    def pose_count(self) -> int:
        with self.lock:
            return len(self.received)

    def send_command(self, names, position, effort, stamp_ns: int | None = None):
        from sensor_msgs.msg import JointState

        if self.cmd_pub is None:
            self.cmd_pub = self.node.create_publisher(JointState, self.topics.ACTUATOR_CMD.name,
                                                      self.topics.qos_profile(self.topics.ACTUATOR_CMD))
            self.wait_for(lambda: self.cmd_pub.get_subscription_count() > 0, timeout=10)
        msg = JointState(name=list(names), position=list(position), effort=list(effort))
        msg.header.stamp = self.convert.stamp_from_ns(time_ns() if stamp_ns is None else stamp_ns)
        self.cmd_pub.publish(msg)

    def set_parameters(self, node_name: str, **values):
        """SetParametersResult list from the node's set_parameters service (via rclpy's client)."""
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient

        client = AsyncParameterClient(self.node, node_name)
        if not client.wait_for_services(timeout_sec=10.0):
            raise TimeoutError(f"{node_name}: no parameter services")
        future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        end = self.time.monotonic() + 10.0
        while not future.done() and self.time.monotonic() < end:
            self.time.sleep(0.01)
        if not future.done():
            raise TimeoutError(f"{node_name}: set_parameters did not answer")
        return future.result().results

    def close(self):
        import rclpy

        self._running = False
        self.thread.join(timeout=2.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def time_ns() -> int:
    import time

    return time.time_ns()
