"""Two hosts on this machine (issue 20): the graph split over a veth link against one host.

Host A (plant, disturbance, recorder) and host B (controller) are network namespaces joined
by a veth pair (tests/two_hosts.py; needs root), Fast DDS over UDP only, discovery over the
subnet. Prints one markdown table:

- UDP ping-pong (one 64-byte datagram each way, Python sockets) across the link and over
  this host's loopback: the floor under any DDS round trip;
- lockstep, `--duration` s at 100 Hz, control at 20 Hz: wall time with 0, 1 and 5 % of the
  packets dropped at random on both sides (iptables statistic), with the tuned profile
  (`--transport udp`) and with Fast DDS's default times (UDPv4 only through
  FASTDDS_BUILTIN_TRANSPORTS and a profile file
  that sets no time), the ratio to the clean link of the same profile,
  and the plant's command round trip p50/p99 (its /diagnostics), against the same run on
  one host (default transport);
- realtime, `--realtime` s at 20 Hz and 100 Hz (plant step = control period), across the
  link and on one host: the plant's lateness p50/p99 (its deadline scheduler), overruns and
  fallback steps.

    .venv/bin/python bench/bench_two_hosts.py [--duration 600] [--realtime 30] [--cap 900]

A run that takes longer than `--cap` wall seconds is stopped; its row gives the simulated
time it reached and its wall time projected to the whole duration (and that ratio). Load
average before and after is printed with the table: quote ratios, not absolute times.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fowt_msgs_py.transport import PROFILE_VARIABLES

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import two_hosts  # noqa: E402
from support import domain_in_use  # noqa: E402

PYTHON = sys.executable
PINGS = 2000
ECHO = ("import socket,sys; s=socket.socket(socket.AF_INET,socket.SOCK_DGRAM)\n"
        "s.bind(('',int(sys.argv[1])))\n"
        "while True:\n d,a=s.recvfrom(64); s.sendto(d,a)")
PING = ("import socket,sys,time; s=socket.socket(socket.AF_INET,socket.SOCK_DGRAM); s.settimeout(2)\n"
        "a=(sys.argv[1],int(sys.argv[2])); out=[]\n"
        "for _ in range(int(sys.argv[3])):\n"
        " t=time.perf_counter(); s.sendto(b'x'*64,a); s.recvfrom(64)\n"
        " out.append((time.perf_counter()-t)*1e3)\n"
        "print(*out)")


def _percentiles(values) -> tuple[float, float]:
    q = statistics.quantiles(values, n=100, method="inclusive")
    return statistics.median(values), q[98]


def ping_pong(server: two_hosts.Host | None, client: two_hosts.Host | None, target: str,
              port: int = 47999) -> str:
    """p50 / p99 round trip [ms] of a datagram from `client` to an echo server on `server`
    (None: this host's own namespace), both separate processes as the nodes are."""
    argv = [PYTHON, "-c", ECHO, str(port)]
    echo = server.popen(argv) if server else two_hosts.child_process.popen(argv)
    try:
        time.sleep(1.0)
        ping = [PYTHON, "-c", PING, target, str(port), str(PINGS)]
        done = (client.run if client else subprocess.run)(ping, capture_output=True, text=True, timeout=120)
        times = [float(v) for v in done.stdout.split()]
        if len(times) < PINGS:
            return f"failed: {done.stderr.strip()[-200:]}"
        p50, p99 = _percentiles(times)
        return f"{p50:.3f} / {p99:.3f} ms"
    finally:
        echo.kill()
        echo.wait()


def _free_domain() -> int:
    return next(d for d in range(120, 160) if not domain_in_use(d))


def one_host(folder: Path, args: list[str], record: Path, timeout: float) -> two_hosts.Launch:
    """The same run on this host alone (a free domain, the default transport), waited for."""
    did = _free_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(did), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    run = two_hosts.Launch(PYTHON, [*args, "--domain-id", str(did), "--record", str(record)],
                           folder / "one_host.log", env, cwd=folder)
    run.wait(timeout)
    return run


def lockstep(folder: Path, duration: float, cap: float, loss: float | None, transport: str) -> dict:
    """One lockstep run; `loss` None: on one host. Wall time, rc, the plant's round trip."""
    args = ["--mode", "lockstep", "--duration", f"{duration:g}", "--seed", "5", "--timeout", f"{cap:g}"]
    folder.mkdir(parents=True, exist_ok=True)
    record = folder / "run.mcap"
    if loss is None:
        run = one_host(folder, args, record, cap + 60)
        rc = run.proc.returncode
    else:
        env = dict(os.environ)
        if transport == "default":
            # UDP only with Fast DDS's own times: a profile file that sets none (fowt launch
            # keeps it instead of its one-host profile, fastdds_local.xml: 50 ms heartbeat)
            empty = folder / "fastdds_defaults.xml"
            empty.write_text('<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles>'
                             '<data_writer profile_name="defaults" is_default_profile="true"/>'
                             '</profiles></dds>\n')
            env.update(dict.fromkeys(PROFILE_VARIABLES, str(empty)),
                       FASTDDS_BUILTIN_TRANSPORTS="UDPv4")
        with two_hosts.TwoHosts(loss=loss) as hosts:
            run, _ = two_hosts.split_run(hosts, PYTHON, args, record, folder, 7, transport=transport,
                                         timeout=cap + 60, env=env)
            rc = run.proc.returncode
    diag = two_hosts.plant_diagnostics(record)[-1:] if record.exists() else []
    last = diag[0] if diag else {}
    text = run.text()
    reached = re.findall(r"after \d+ steps \(([\d.]+) s simulated", text)
    simulated = float(reached[-1]) if reached else duration
    # a run stopped at --timeout: its wall time projected to the whole duration
    wall = run.wall * duration / simulated if simulated else float("inf")
    return {"rc": rc, "wall": wall, "rt": (last.get("round_trip_p50_ms"), last.get("round_trip_p99_ms")),
            "timed out": "did not finish within --timeout" in text, "simulated": simulated}


def realtime(folder: Path, seconds: float, rate: int, across: bool) -> dict:
    period = f"{1 / rate:g}"
    args = ["--mode", "realtime", "--duration", f"{seconds:g}", "--dt", period, "--control-period", period,
            "--timeout", f"{seconds + 120:g}"]
    folder.mkdir(parents=True, exist_ok=True)
    record = folder / "run.mcap"
    if across:
        with two_hosts.TwoHosts() as hosts:
            run, _ = two_hosts.split_run(hosts, PYTHON, args, record, folder, 7, timeout=seconds + 180)
    else:
        run = one_host(folder, args, record, seconds + 180)
    diag = two_hosts.plant_diagnostics(record) if record.exists() else [{}]
    return {"rc": run.proc.returncode, **diag[-1]}


def _lockstep_rows(tmp: Path, args) -> list[tuple[str, str, str]]:
    rows = []
    ref = lockstep(tmp / "ls_one", args.duration, args.cap, None, "default")
    rows.append((f"lockstep {args.duration:g} s, one host (default transport)", f"{ref['wall']:.1f} s wall",
                 f"round trip p50/p99 {ref['rt'][0]} / {ref['rt'][1]} ms"))
    for transport in ("udp", "default"):
        clean = None
        for loss in (0.0, 0.01, 0.05):
            r = lockstep(tmp / f"ls_{transport}_{loss}", args.duration, args.cap, loss, transport)
            clean = clean or r["wall"]
            name = "tuned profile" if transport == "udp" else "Fast DDS default times"
            wall = f"{r['wall']:.1f} s wall"
            if r["timed out"]:
                wall = (f"stopped at {args.cap:g} s wall, {r['simulated']:g} s simulated: "
                        f"projected {r['wall']:.0f} s wall")
            rows.append((f"lockstep {args.duration:g} s across the link, {loss:.0%} loss, {name}",
                         f"{wall}, {r['wall'] / clean:.2f}x clean, exit {r['rc']}",
                         f"round trip p50/p99 {r['rt'][0]} / {r['rt'][1]} ms"))
    return rows


def _realtime_rows(tmp: Path, args) -> list[tuple[str, str, str]]:
    rows = []
    for rate in (20, 100):
        for across in (False, True):
            r = realtime(tmp / f"rt_{rate}_{across}", args.realtime, rate, across)
            where = "across the link" if across else "one host"
            late = f"{r.get('latency_p50_ms', '?')} / {r.get('latency_p99_ms', '?')} ms"
            rows.append((f"realtime {rate} Hz, {args.realtime:g} s, {where}", f"lateness p50/p99 {late}",
                         f"overruns {r.get('overruns', '?')}, fallback steps {r.get('fallback steps', '?')}, "
                         f"exit {r['rc']}"))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=600.0, help="lockstep runs [s simulated]")
    ap.add_argument("--realtime", type=float, default=30.0, help="realtime runs [s]")
    ap.add_argument("--cap", type=float, default=900.0, help="wall limit of one lockstep run [s]")
    args = ap.parse_args(argv)
    reason = two_hosts.unavailable()
    if reason:
        print(f"bench_two_hosts: {reason}", file=sys.stderr)
        return 2
    load = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="fowt_two_hosts_") as tmp:
        with two_hosts.TwoHosts() as hosts:
            rows = [("UDP ping-pong, 64 B, p50 / p99",
                     f"across the link {ping_pong(hosts.b, hosts.a, hosts.b.address)}",
                     f"one host (loopback) {ping_pong(None, None, '127.0.0.1')}")]
        rows += _lockstep_rows(Path(tmp), args) + _realtime_rows(Path(tmp), args)
    print("| run | result | detail |\n|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    after = os.getloadavg()
    print(f"\nload average (1 min) {load[0]:.1f} before, {after[0]:.1f} after; {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
