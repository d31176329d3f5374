"""Helpers shared by the tests (imported as `support`; tests/conftest.py puts this folder on
sys.path). No rclpy here, so collection never needs ROS."""

from __future__ import annotations

import atexit
import contextlib
import fcntl
import html
import importlib
import io
import json
import os
import platform
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from fowt_msgs_py.transport import domain_in_use

ROOT = Path(__file__).resolve().parents[1]
# The OpenFAST reference run lives in shared/ beside the repository (CI lays a copy there);
# FOWT_REFERENCE points elsewhere. A user's own clone has none: those tests skip.
REFERENCE_DIR = Path(os.environ.get("FOWT_REFERENCE",
                                    ROOT.parent / "shared" / "reference" / "openfast_itibarge"))
REFERENCE_OUT = REFERENCE_DIR / "ITIBarge_chirp.out"
HAVE_REFERENCE = REFERENCE_OUT.exists()
needs_reference = pytest.mark.skipif(
    not HAVE_REFERENCE, reason=f"OpenFAST reference run not found at {REFERENCE_OUT} "
    "(../shared/reference beside the repository, or set FOWT_REFERENCE)")


def _open_lock(did: int) -> int | None:
    """The domain's lock file in the temporary folder, opened (created shared by every user),
    or None where it cannot be: one of another user's we may not even read."""
    path = Path(tempfile.gettempdir()) / f"fowt_ros_domain_{did}.lock"
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError:
        try:
            return os.open(path, os.O_RDONLY)   # flock needs no write access
        except OSError:
            return None
    with contextlib.suppress(OSError):        # ours: let other users' suites take it too
        os.fchmod(fd, 0o666)
    return fd


@contextlib.contextmanager
def claim_domain_id(ids):
    """A ROS_DOMAIN_ID of `ids` that no other test process holds (an flock per id; a lock
    file we cannot open counts as held) and no participant is on (domain_in_use), or skip."""
    held = busy = 0
    for did in ids:
        fd = _open_lock(did)
        try:
            if fd is None:
                raise OSError
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            if fd is not None:
                os.close(fd)
            held += 1
            continue
        if domain_in_use(did):
            os.close(fd)            # closing the last descriptor releases the flock
            busy += 1
            continue
        try:
            yield did
        finally:
            os.close(fd)
        return
    pytest.skip(f"no free ROS_DOMAIN_ID in {ids.start}-{ids.stop - 1} ({held} held by other test "
                f"processes or not ours to open, {busy} with a DDS participant on them)")



IN_CI = os.environ.get("CI", "").lower() in ("true", "1")


def import_ros(module: str):
    """A module that needs the ROS wheels: skipped where they are missing, but in CI (`CI`
    true) a broken or missing ROS install fails, as it would break the nodes."""
    if IN_CI:
        return importlib.import_module(module)
    return pytest.importorskip(module)


# What sourcing a ROS 2 install (/opt/ros/<distro>/setup.bash) or a workspace adds that would
# put its Python packages and libraries before the venv's (the Makefile unexports the same),
# and the user's domain: every ROS test claims its own (claim_domain_id), whatever was set.
SOURCED_ROS = ("PYTHONPATH", "PYTHONHOME", "COLCON_PREFIX_PATH", "CMAKE_PREFIX_PATH", "ROS_LOCALHOST_ONLY",
               "ROS_DOMAIN_ID")


def leave_the_shell_behind() -> None:
    """Every child of this test process as from a plain shell, and this process's imports:
    PYTHONPATH's entries off sys.path, SOURCED_ROS out of the environment, LD_LIBRARY_PATH
    only the venv's (what the ROS wheels' bootstrap put there), the venv the ament prefix
    (its message types). Called by conftest before any test module imports numpy or rclpy;
    `make test` starts pytest clean already (Makefile)."""
    for entry in os.environ.get("PYTHONPATH", "").split(os.pathsep):
        while entry and entry in sys.path:
            sys.path.remove(entry)
    for key in SOURCED_ROS:
        os.environ.pop(key, None)
    libraries = [p for p in os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep)
                 if p and Path(p).resolve().is_relative_to(Path(sys.prefix).resolve())]
    os.environ["LD_LIBRARY_PATH"] = os.pathsep.join(libraries)
    if (Path(sys.prefix) / "share" / "ament_index").is_dir():
        os.environ["AMENT_PREFIX_PATH"] = sys.prefix

# The rosco wheel (law rosco) exists for Linux x86_64 and Python >= 3.11, where the Makefile
# installs it; there a missing wheel fails the tests instead of skipping them.
ROSCO_WHEEL_HERE = (sys.platform == "linux" and platform.machine() == "x86_64"
                    and sys.version_info >= (3, 11))
needs_rosco_wheel = pytest.mark.skipif(not ROSCO_WHEEL_HERE,
                                       reason="the rosco wheel is for Linux x86_64, Python >= 3.11")


# ----------------------------------------------------------------------------- child processes
_SPAWNED: list[subprocess.Popen] = []


def spawn(argv, **kwargs) -> subprocess.Popen:
    """A child in a process group of its own that ends with this test process however it
    ends: the kernel sends it SIGTERM if pytest is killed (fowt_sim.child_process), and
    end_spawned ends its whole group when pytest exits or is terminated."""
    from fowt_sim import child_process

    _SPAWNED[:] = [p for p in _SPAWNED if p.poll() is None]
    proc = child_process.popen(argv, **kwargs)
    _SPAWNED.append(proc)
    return proc


def end_spawned(grace: float = 3.0) -> None:
    """SIGTERM the process group of every spawned child still running, SIGKILL what is left
    after `grace` (stop_groups removes the Fast DDS shared-memory segments the killed ones
    could not). (Only children not reaped yet: a reaped one's pid may already belong to
    someone else.)"""
    from fowt_sim.child_process import stop_groups

    running = [p for p in _SPAWNED if p.poll() is None]
    _SPAWNED.clear()
    stop_groups(running, (signal.SIGTERM, signal.SIGKILL), wait=grace)


def end_spawned_at_exit() -> None:
    """Run end_spawned when this process exits normally or on SIGTERM / SIGHUP (which then
    ends it as before): a killed or interrupted test run leaves no node behind."""
    atexit.register(end_spawned)

    def on_signal(signum, frame):
        end_spawned()
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, on_signal)


class Terminal(io.StringIO):
    """A stream that says it is a terminal: progress draws its bar there."""

    def isatty(self):
        return True


# ----------------------------------------------------------------------------- the browser
def tool(name: str, hint: str) -> str:
    """The executable `name` on PATH: skipped without it, failed in CI; `hint` says where from."""
    exe = shutil.which(name)
    if exe is None:
        (pytest.fail if IN_CI else pytest.skip)(f"{name} is not installed ({hint})")
    return exe


def chromium() -> str:
    """Debian's chromium (`.ci/run` installs it)."""
    return tool("chromium", "Debian: apt-get install chromium; CI installs it in .ci/run")


def browse(page: Path, profile: Path, *args: str) -> str:
    """Headless Chromium on a page from disk (1280 x 900); its stdout (e.g. with --dump-dom)."""
    cmd = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
           "--window-size=1280,900", "--virtual-time-budget=10000", *args, page.as_uri()]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


# Written into a copy of a page: once it has loaded and `when` (a JS promise) resolved, the
# value of `collect` (a JS expression) goes into the DOM as JSON, for --dump-dom to bring back.
_PROBE = """<script>window.addEventListener("load", () => {{ ({when}).then(() => {{
  const pre = document.createElement("pre");
  pre.id = "fowt-probe";
  pre.textContent = JSON.stringify({collect});
  document.body.appendChild(pre);
}}); }});</script>"""


def probed(page: Path, profile: Path, collect: str, when: str = "Promise.resolve()") -> dict:
    """What `collect` saw of `page` in the browser: run on a copy `probe-<name>` beside the page
    (so its relative links and images resolve as the page's), removed after."""
    probe = page.with_name("probe-" + page.name)
    probe.write_text(page.read_text().replace("</body>", _PROBE.format(when=when, collect=collect)
                                              + "</body>"))
    try:
        dom = browse(probe, profile, "--dump-dom")
    finally:
        probe.unlink()
    found = re.search(r'<pre id="fowt-probe">(.*?)</pre>', dom, re.S)
    assert found, dom[-2000:]
    return json.loads(html.unescape(found.group(1)))


def openfast_library():
    """The OpenFAST library `make openfast` builds (fowt_sim.core.openfast.library.find_library),
    or skip saying so; in CI (`CI` set) a missing library fails: .ci/run builds it."""
    from fowt_sim.core.openfast.library import LibraryMissing, find_library

    try:
        return find_library()
    except LibraryMissing as exc:
        if IN_CI:
            pytest.fail(f"{exc} (.ci/run runs `make openfast` before the tests)")
        pytest.skip(str(exc))


def assert_bulk_decodes_as_mcap_ros2(path) -> int:
    """Every message of every topic `mcap_io.cdr` decodes in a recording, decoded one by one by
    mcap_ros2 (the independent decoder): the same messages in the same order, every numeric
    field bit for bit, every string; returns how many messages were compared."""
    import numpy as np
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from fowt_sim.mcap_io import bulk, cdr

    expected: dict[str, list] = {}
    with open(path, "rb") as fh:
        for schema, channel, message, msg in make_reader(fh, decoder_factories=[DecoderFactory()]) \
                .iter_decoded_messages(log_time_order=True):
            if schema.name in cdr.LAYOUTS:
                expected.setdefault(channel.topic, []).append((message.log_time, msg))
    tables = bulk.read_tables(path, expected)
    compared = 0
    for topic, messages in expected.items():
        table = tables[topic]
        assert table.log_time_ns.tolist() == [t for t, _ in messages], topic
        for group in table.groups:
            for j, row in enumerate(group.rows):
                want = bulk.message_group(messages[row][1], table.type, np.array([0]))
                assert group.strings == want.strings, (topic, row)
                for name, values in group.fields.items():
                    got, ref = np.atleast_1d(values[j]), np.atleast_1d(want.fields[name][0])
                    assert got.dtype == ref.dtype and got.tobytes() == ref.tobytes(), (topic, row, name)
                compared += 1
    return compared


def bad_params_file(tmp_path: Path) -> str:
    """The bundled parameter file with a key it does not know: refused, naming `not_a_key`."""
    from fowt_sim.core.params import params_path

    path = tmp_path / "bad.yaml"
    path.write_text(params_path(None).read_text() + "\nnot_a_key: 1\n")
    return str(path)
