"""The graph split over two hosts, as a rig runs it: plant, disturbance and recorder on host A,
the controller on host B, two network namespaces on this machine joined by a veth pair
(tests/two_hosts.py), Fast DDS over UDP only (`fowt launch --transport udp`), discovery over
the subnet. Needs root and a kernel with network namespaces; skips with the reason elsewhere
(in CI, where .ci/run installs iproute2 and iptables, a missing tool fails instead)."""

from __future__ import annotations

import os
import re
import signal
import sys
import time

import pytest
import two_hosts
from support import claim_domain_id

PYTHON = sys.executable
DT = 0.01                       # the plant's default step [s]
# s simulated; the 600 s at 0, 1 and 5 % loss by hand:
#   FOWT_TWO_HOSTS_LOCKSTEP=600 FOWT_TWO_HOSTS_LOSS=0,0.01,0.05 pytest tests/test_two_hosts.py -k lockstep
LOCKSTEP = float(os.environ.get("FOWT_TWO_HOSTS_LOCKSTEP", "20"))    # 2000 steps
LOSSES = [float(x) for x in os.environ.get("FOWT_TWO_HOSTS_LOSS", "0,0.05").split(",")]
# make test keeps one loss rate (the lossy one); make test-all runs them all
LOSS_CASES = [pytest.param(loss, marks=() if loss == LOSSES[-1] else pytest.mark.long) for loss in LOSSES]
WAIT = 600 + 20 * LOCKSTEP      # s wall: room for a slow host, never the measure of a pass
LOCKSTEP_ARGS = ["--mode", "lockstep", "--duration", f"{LOCKSTEP:g}", "--seed", "5", "--timeout", f"{WAIT:g}"]


def _why_not() -> str:
    reason = two_hosts.unavailable()
    if reason and os.environ.get("CI") == "true" and reason.startswith("no `"):
        pytest.fail(f"CI installs iproute2 and iptables (.ci/run): {reason}")
    if reason and os.geteuid() != 0:
        reason += " (not root)"
    return reason


@pytest.fixture(scope="module")
def netns():
    reason = _why_not()
    if reason:
        pytest.skip(reason)


@pytest.fixture
def domain_id():
    with claim_domain_id(range(160, 180)) as did:
        yield did


def _no_shared_memory(log: str) -> None:
    """UDP only: the profile's participants open no Fast DDS shared-memory file (/dev/shm is
    one for both namespaces: with it, the two hosts would bypass the link)."""
    from fowt_sim.child_process import shm_files

    pids = [int(p) for p in re.findall(r"started \w+ \(pid (\d+)\)", log)]
    assert len(pids) == 4 and all(os.path.exists(f"/proc/{pid}") for pid in pids), log
    assert not any(shm_files(pid) for pid in pids), "a node uses shared memory"


@pytest.fixture(scope="module")
def one_host(tmp_path_factory):
    """The lockstep run on one host, the default transport: the reference."""
    folder = tmp_path_factory.mktemp("one_host")
    with claim_domain_id(range(160, 180)) as did:
        env = dict(os.environ, ROS_DOMAIN_ID=str(did), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        run = two_hosts.Launch(PYTHON, [*LOCKSTEP_ARGS, "--domain-id", str(did), "--record", "run.mcap"],
                               folder / "one_host.log", env, cwd=folder)
        assert run.wait(timeout=WAIT + 100) == 0, run.text()[-3000:]
    return two_hosts.pose_samples(folder / "run.mcap")


@pytest.mark.parametrize("loss", LOSS_CASES)
def test_lockstep_over_the_link_is_the_one_host_run(netns, one_host, domain_id, tmp_path, loss):
    """Every pose of the split run, with `loss` of the packets dropped at random on both
    sides, equals the one-host run's bit for bit; reliable delivery repairs every loss, so the
    plant never falls back (which would fail a lockstep run) and the recording misses nothing."""
    steps = round(LOCKSTEP / DT)
    assert set(range(0, steps * 10_000_000, 10_000_000)) <= set(one_host)      # the reference is whole
    with two_hosts.TwoHosts(loss=loss) as hosts:
        a, b = two_hosts.split_run(hosts, PYTHON, LOCKSTEP_ARGS, tmp_path / "run.mcap", tmp_path,
                                   domain_id, timeout=WAIT + 100)
        dropped = hosts.dropped()
    log = a.text()
    assert a.proc.returncode == 0, log[-3000:] + b.text()[-2000:]
    assert "steps on fallback" not in log and "lost: " not in log, log[-3000:]
    assert re.search(r"rejected 0 messages", log), log[-2000:]
    assert "started controller" not in log and "started controller" in b.text()   # really split
    assert (dropped > 0) == (loss > 0), dropped
    split = two_hosts.pose_samples(tmp_path / "run.mcap")
    assert split == one_host, (len(split), len(one_host),
                               next((s for s in sorted(one_host) if split.get(s) != one_host[s]), None))


def _started_pid(launch: two_hosts.Launch, name: str) -> int:
    found = re.findall(rf"started {name} \(pid (\d+)\)", launch.text())
    return int(found[-1]) if found else 0


def _wait_for(launch: two_hosts.Launch, pattern: str, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and launch.proc.poll() is None:
        if re.search(pattern, launch.text()):
            return True
        time.sleep(0.2)
    return False


@pytest.mark.long
def test_realtime_over_the_link_survives_the_controller_host_dying(netns, domain_id, tmp_path):
    """Realtime at 20 Hz across the link; the controller host dies (SIGKILL, its launcher and
    its node) mid-run and comes back: the plant holds its watchdog's safe command meanwhile
    (/diagnostics `watchdog: fallback`), counts those steps, and takes the commands again once
    the controller is back; deadline misses and fallbacks are counted, the run does not fail."""
    args = ["--mode", "realtime", "--duration", "90", "--dt", "0.05", "--control-period", "0.05",
            "--command-timeout", "0.5", "--timeout", "200", "--domain-id", str(domain_id),
            "--discovery-range", "SUBNET", "--transport", "udp"]
    env = two_hosts.rig_env(domain_id)
    with two_hosts.TwoHosts(loss=0.01) as hosts:
        a = two_hosts.Launch(PYTHON, [*args, "--nodes", two_hosts.PLANT_SIDE, "--record", "run.mcap"],
                             tmp_path / "host_a.log", env, hosts.a, cwd=tmp_path)
        b = two_hosts.Launch(PYTHON, [*args, "--nodes", "controller"], tmp_path / "host_b.log", env,
                             hosts.b, cwd=tmp_path)
        assert _wait_for(a, r"first command: closed loop", 60), a.text()    # across the link
        time.sleep(2.0)
        _no_shared_memory(a.text() + b.text())
        controller = _started_pid(b, "controller")
        os.killpg(b.proc.pid, signal.SIGKILL)               # the host's power goes
        os.killpg(controller, signal.SIGKILL)
        b.wait(10)
        time.sleep(3.0)                                     # 6x the command timeout without it
        back = two_hosts.Launch(PYTHON, [*args, "--nodes", "controller"], tmp_path / "host_b2.log", env,
                                hosts.b, cwd=tmp_path)
        rc = a.wait(timeout=240)
        back.interrupt()
    log = a.text()
    assert rc == 0, log[-3000:]
    fallback = re.search(r"; (\d+) steps on fallback", log)
    assert fallback and int(fallback[1]) >= 3.0 / 0.05 - 0.5 / 0.05, log[-2000:]   # the outage, counted
    diagnostics = two_hosts.plant_diagnostics(tmp_path / "run.mcap")
    states = [d["watchdog"] for d in diagnostics]
    outage = states.index("fallback", states.index("ok"))            # the loop closed, then lost
    assert "ok" in states[outage:], states                           # and closed again
    assert "commands resumed: closed loop" in log
    assert {"overruns", "fallback steps", "latency_p99_ms"} <= set(diagnostics[-1]), diagnostics[-1]


# ---------------------------------------------------------------------------- no root needed


def test_the_udp_transport_points_every_node_at_the_bundled_profile(capsys):
    """--transport udp: the nodes' environment names the profile, which exists and says
    UDPv4 only and a 10 ms heartbeat (Fast DDS's default: 3 s); --nodes starts only those."""
    import xml.etree.ElementTree as ET

    from fowt_control.bringup import graph, launcher
    from fowt_msgs_py import transport

    assert launcher.launch_main(["--mode", "lockstep", "--duration", "5", "--transport", "udp",
                                 "--nodes", "controller", "--print-commands"]) == 0
    out = capsys.readouterr().out
    assert f"export FASTRTPS_DEFAULT_PROFILES_FILE={transport.PROFILES['udp']}" in out, out
    assert [line.split("# ")[-1] for line in out.splitlines() if "-m fowt_" in line] == ["controller"]
    ns = {"d": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ET.parse(transport.PROFILES["udp"]).getroot()
    assert [t.text for t in root.iterfind(".//d:transport_descriptor/d:type", ns)] == ["UDPv4"]
    assert root.find(".//d:participant/d:rtps/d:useBuiltinTransports", ns).text == "false"
    period = root.find(".//d:data_writer/d:times/d:heartbeatPeriod", ns)
    assert (int(period.find("d:sec", ns).text), int(period.find("d:nanosec", ns).text)) == (0, 10_000_000)
    local = transport.PROFILES["default"]
    assert graph.child_env(42, "SUBNET", {})["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(local)
    mine = {"FASTRTPS_DEFAULT_PROFILES_FILE": "/etc/my_profile.xml"}     # a user's own is kept
    assert graph.child_env(42, "SUBNET", mine)["FASTRTPS_DEFAULT_PROFILES_FILE"] == mine[
        "FASTRTPS_DEFAULT_PROFILES_FILE"]
    udp = graph.child_env(42, "SUBNET", mine, "udp")
    assert udp["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(transport.PROFILES["udp"])


def test_one_host_runs_load_the_local_profile_fast_dds_transports_and_a_50_ms_heartbeat():
    """The default transport's profile keeps Fast DDS's own transports (no transport of its
    own) and heartbeats every 50 ms, so a node's exit drain waits at most that (Fast DDS: 3 s)."""
    import xml.etree.ElementTree as ET

    from fowt_msgs_py import transport

    ns = {"d": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ET.parse(transport.PROFILES["default"]).getroot()
    assert root.find(".//d:participant", ns) is None and root.find(".//d:transport_descriptor", ns) is None
    period = root.find(".//d:data_writer/d:times/d:heartbeatPeriod", ns)
    assert (int(period.find("d:sec", ns).text), int(period.find("d:nanosec", ns).text)) == (0, 50_000_000)


@pytest.mark.parametrize("flags, named", [
    (["--nodes", "plant,recorder"], "--record"),
    (["--nodes", "plant", "--record", "x.mcap"], "--record"),
    (["--nodes", "controller", "--controller", "none"], "--controller none"),
    (["--nodes", "plant", "--compose"], "--compose"),
    (["--nodes", "plant,rig"], "rig"),
])
def test_a_selection_the_run_cannot_have_is_refused_in_one_line(capsys, tmp_path, monkeypatch, flags, named):
    from fowt_control.bringup import launcher

    monkeypatch.chdir(tmp_path)
    assert launcher.launch_main(["--mode", "lockstep", "--duration", "5", *flags, "--print-commands"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and named in err, err
