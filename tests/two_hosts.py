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
        for sig in (signal.SIGINT, signal.SIGKILL):
            for proc in running:
                try:
                    os.killpg(proc.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and any(p.poll() is None for p in running):
                time.sleep(0.05)
            running = [p for p in running if p.poll() is None]
        for proc in self.procs:
            proc.wait()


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
