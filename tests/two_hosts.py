"""Two hosts on this machine: network namespaces joined by a veth pair (no ROS here).

    with TwoHosts(loss=0.05) as hosts:
        proc = hosts.a.popen([...])        # runs inside host A (`ip netns exec`)

Each namespace gets a unique name (the pid and a counter), loopback up, one end of a veth
pair with a private address (10.77.<n>.1 and .2 of a /30), a route for multicast (DDS
discovery) and a default route out of the veth, so that a host reaches only the other one.
`loss` drops that share of the packets each side receives (`iptables -m statistic --mode
random`, both sides: this kernel has no netem). Everything ends with the context or, if the
test process dies first, with it: processes by their death signal (fowt_sim.child_process),
namespaces at exit (atexit; a SIGKILLed test leaves them, named `fowt<pid>a`, for `ip netns del`).
"""

from __future__ import annotations

import atexit
import itertools
import os
import shutil
import signal
import subprocess
import time

import numpy as np

from fowt_sim import child_process

_COUNTER = itertools.count()
_LIVE: list[TwoHosts] = []


def _run(*argv: str) -> None:
    done = subprocess.run(argv, capture_output=True, text=True)
    if done.returncode:
        raise OSError(f"{' '.join(argv)}: {done.stderr.strip() or done.returncode}")


def unavailable() -> str:
    """Why namespaces cannot be made here ('' when they can): tried, not guessed."""
    for tool in ("ip", "iptables"):
        if shutil.which(tool) is None:
            return f"no `{tool}` on PATH (Debian: iproute2, iptables)"
    probe = f"fowtprobe{os.getpid()}"
    try:
        _run("ip", "netns", "add", probe)
    except OSError as exc:
        return f"`ip netns add` fails here: {exc}"
    try:
        _run("ip", "netns", "exec", probe, "iptables", "-A", "INPUT", "-m", "statistic",
             "--mode", "random", "--probability", "0.5", "-j", "DROP")
    except OSError as exc:
        return f"iptables' statistic match fails in a namespace: {exc}"
    finally:
        subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return ""


class Host:
    """One namespace: its name, its address, and processes started inside it."""

    def __init__(self, name: str, address: str):
        self.name, self.address = name, address
        self.procs: list[subprocess.Popen] = []

    def argv(self, argv) -> list[str]:
        return ["ip", "netns", "exec", self.name, *argv]

    def popen(self, argv, **kwargs) -> subprocess.Popen:
        """`argv` inside this host, in a process group of its own that ends with us."""
        proc = child_process.popen(self.argv(argv), **kwargs)
        self.procs.append(proc)
        return proc

    def run(self, argv, **kwargs) -> subprocess.CompletedProcess:
        return subprocess.run(self.argv(argv), **kwargs)

    def end(self, grace: float = 10.0) -> None:
        """SIGINT every process still running here, SIGKILL what is left after `grace`."""
        running = [p for p in self.procs if p.poll() is None]
        child_process.stop_groups(running, (signal.SIGINT, signal.SIGKILL), wait=grace)


class TwoHosts:
    """Hosts `a` and `b`, joined by a veth pair; `loss` in [0, 1) dropped on receive at each."""

    def __init__(self, loss: float = 0.0):
        n = next(_COUNTER)
        tag = f"fowt{os.getpid()}n{n}"
        subnet = f"10.77.{(os.getpid() * 7 + n) % 250}"
        self.a, self.b = Host(f"{tag}a", f"{subnet}.1"), Host(f"{tag}b", f"{subnet}.2")
        self.loss = loss

    def __enter__(self) -> TwoHosts:
        _LIVE.append(self)
        try:
            self._build()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _build(self) -> None:
        for host in (self.a, self.b):
            _run("ip", "netns", "add", host.name)
        veth = {self.a: "veth0", self.b: "veth1"}
        _run("ip", "link", "add", "veth0", "netns", self.a.name, "type", "veth",
             "peer", "name", "veth1", "netns", self.b.name)
        for host, dev in veth.items():
            ns = ("ip", "-n", host.name)
            _run(*ns, "link", "set", "lo", "up")
            _run(*ns, "addr", "add", f"{host.address}/30", "dev", dev)
            _run(*ns, "link", "set", dev, "up")
            _run(*ns, "route", "add", "224.0.0.0/4", "dev", dev)     # SPDP's multicast
            if self.loss:
                _run("ip", "netns", "exec", host.name, "iptables", "-A", "INPUT", "-m", "statistic",
                     "--mode", "random", "--probability", f"{self.loss:.6f}", "-j", "DROP")

    def dropped(self) -> int:
        """Packets the loss rules dropped so far, both hosts."""
        total = 0
        for host in (self.a, self.b):
            out = host.run(["iptables", "-L", "INPUT", "-v", "-n", "-x"], capture_output=True, text=True)
            total += sum(int(line.split()[0]) for line in out.stdout.splitlines()
                         if "statistic" in line)
        return total

    def close(self) -> None:
        for host in (self.a, self.b):
            host.end()
        for host in (self.a, self.b):         # deleting a namespace removes its veth end too
            subprocess.run(["ip", "netns", "del", host.name], capture_output=True)
        if self in _LIVE:
            _LIVE.remove(self)


@atexit.register
def _close_all() -> None:
    for hosts in list(_LIVE):
        hosts.close()


# ----------------------------------------------------------------------------- the graph split
PLANT_SIDE = "plant,disturbance,recorder"     # host A; the controller on host B
LAUNCHER = ["-m", "fowt_control.bringup.launcher", "--quiet"]


def rig_env(domain_id: int, base: dict | None = None) -> dict:
    """What a rig's host sets (docs/guides/hil.md, "Two computers"): the domain, discovery
    over the subnet; the transport profile comes with `fowt launch --transport udp`."""
    env = dict(os.environ if base is None else base)
    env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",
               PYTHONUNBUFFERED="1")
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


class Launch:
    """`fowt launch` (the launcher module under `python`) in the background, output to `log`;
    inside `host` when given, on this host otherwise."""

    def __init__(self, python: str, args, log, env: dict, host: Host | None = None, cwd=None):
        self.log = log
        argv = [python, *LAUNCHER, *args]
        with open(log, "wb") as fh:
            kwargs = dict(env=env, stdout=fh, stderr=subprocess.STDOUT, cwd=cwd)
            self.proc = host.popen(argv, **kwargs) if host else child_process.popen(argv, **kwargs)
        self.t0 = time.monotonic()
        self.wall = None

    def text(self) -> str:
        return open(self.log, errors="replace").read()

    def wait(self, timeout: float) -> int:
        try:
            rc = self.proc.wait(timeout=timeout)
        finally:
            self.wall = time.monotonic() - self.t0
            if self.proc.poll() is None:
                child_process.stop_groups([self.proc], (signal.SIGKILL,))
        return rc

    def interrupt(self, timeout: float = 30.0) -> int:
        """SIGINT, as a user's Ctrl-C, and its exit status."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
        return self.wait(timeout)


def split_run(hosts: TwoHosts, python: str, args, record, folder, domain_id: int,
              transport: str = "udp", timeout: float = 900.0, env: dict | None = None):
    """The graph over both hosts: plant side (recording to `record`) on A, the controller on B.
    Returns (A's Launch, B's Launch) once A has ended (B interrupted then)."""
    base = rig_env(domain_id, env)
    common = [*args, "--domain-id", str(domain_id), "--discovery-range", "SUBNET",
              "--transport", transport]
    a = Launch(python, [*common, "--nodes", PLANT_SIDE, "--record", str(record)],
               os.path.join(folder, "host_a.log"), base, hosts.a, cwd=folder)
    b = Launch(python, [*common, "--nodes", "controller"], os.path.join(folder, "host_b.log"), base,
               hosts.b, cwd=folder)
    try:
        a.wait(timeout)
    finally:
        b.interrupt()
    return a, b


def pose_samples(path) -> dict[int, bytes]:
    """Stamp [ns] -> the exact bytes of the platform pose recorded at that step (the first of a
    stamp sent again: a resend carries the same values)."""
    from fowt_sim.mcap_io.bulk import read_tables

    table = read_tables(path, ["/fowt/platform/pose"])["/fowt/platform/pose"]
    fields = [f"pose.{part}.{axis}" for part, axes in (("position", "xyz"), ("orientation", "xyzw"))
              for axis in axes]
    values = np.column_stack([table.column(f) for f in fields])
    out: dict[int, bytes] = {}
    for stamp, row in zip(table.stamp_ns().tolist(), values):
        out.setdefault(stamp, row.tobytes())
    return out


def plant_diagnostics(path) -> list[dict[str, str]]:
    """The plant's /diagnostics values recorded, in order."""
    from fowt_sim.mcap_io.reader import read_messages

    return [{kv.key: kv.value for kv in s.values} for d in read_messages(path, ["/diagnostics"])
            for s in d.msg.status if s.name == "fowt plant"]
