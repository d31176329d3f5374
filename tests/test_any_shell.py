"""The suite holds in any shell: started in the background (`nohup make test &`: SIGINT
inherited as ignored), with a ROS 2 install sourced, with a lock file of the suite's owned by
another user in the temporary folder, with any ROS_DOMAIN_ID. Each is set up here for real
and a representative part of the suite (or the piece that broke) run under it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from support import tool

PYTHON = sys.executable
HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def _pytest(*args: str, env: dict | None = None, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([PYTHON, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=900, **kwargs)


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)      # what nohup and `&` in a script leave


@pytest.mark.long
def test_the_signal_tests_pass_with_sigint_inherited_as_ignored():
    done = _pytest("tests/test_launch_supervision.py", "tests/test_cli.py", "tests/test_orphans.py", "-k",
                   "handlers_a_node_restores or node_script_path or still_starting or ctrl_c_before "
                   "or (burst and disturbance)", preexec_fn=_ignore_sigint)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert " passed" in done.stdout and " failed" not in done.stdout, done.stdout[-3000:]


def _sourced_ros(tmp_path: Path, broken_library: bool = True) -> dict:
    """The environment of a shell that sourced a ROS 2 install whose packages are broken: its
    numpy and rclpy fail to import, its librcl.so (`broken_library`) is no library."""
    site = tmp_path / "opt" / "ros" / "jazzy" / "lib" / f"python3.{sys.version_info.minor}" / "site-packages"
    for package in ("numpy", "rclpy"):
        (site / package).mkdir(parents=True)
        (site / package / "__init__.py").write_text(
            f"raise ImportError('{package} of the sourced ROS install, not the venv')\n")
    lib = tmp_path / "opt" / "ros" / "jazzy" / "lib"
    if broken_library:
        (lib / "librcl.so").write_text("not a library\n")
    prefix = str(tmp_path / "opt" / "ros" / "jazzy")
    env = dict(os.environ, PYTHONPATH=str(site), LD_LIBRARY_PATH=str(lib), AMENT_PREFIX_PATH=prefix,
               CMAKE_PREFIX_PATH=prefix, ROS_DISTRO="jazzy", ROS_VERSION="2")
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)      # a shell's: no venv python ran in it yet
    return env


@pytest.mark.long
def test_make_test_runs_on_the_venv_from_a_shell_with_ros_sourced(tmp_path):
    env = _sourced_ros(tmp_path)
    probe = ("ros-env-probe: ; @echo PYTHONPATH=$$PYTHONPATH; echo LD_LIBRARY_PATH=$$LD_LIBRARY_PATH; "
             "echo AMENT_PREFIX_PATH=$$AMENT_PREFIX_PATH")
    make = tool("make", "Debian: apt-get install make")
    seen = subprocess.run([make, "-s", f"VENV={sys.prefix}", f"--eval={probe}", "ros-env-probe"], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=60)
    assert seen.stdout.split() == ["PYTHONPATH=", "LD_LIBRARY_PATH=", f"AMENT_PREFIX_PATH={sys.prefix}"], seen
    stamp = Path(sys.prefix) / ".installed"         # not rebuilt here, whatever changed since
    done = subprocess.run([make, f"VENV={sys.prefix}", "-o", str(stamp), "test",
                           "PYTEST_ARGS=-p no:cacheprovider", "TESTS=tests/test_convert.py"], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and " passed" in done.stdout, done.stdout[-3000:] + done.stderr[-3000:]


def test_pytest_itself_leaves_a_sourced_ros_install_behind(tmp_path):
    """Without make (pytest started by hand in that shell): conftest takes the install's
    entries off sys.path and out of the environment of the nodes the tests start. (Its
    libraries this process loaded already: make clears them before it starts.)"""
    done = _pytest("tests/test_convert.py", "tests/test_orphans.py", "-k",
                   "convert or (burst and running and disturbance)", env=_sourced_ros(tmp_path, False))
    assert done.returncode == 0 and " passed" in done.stdout, done.stdout[-3000:] + done.stderr[-3000:]


@pytest.mark.parametrize("value", ["not-a-number", "999", "0"])
def test_any_ros_domain_id_in_the_shell(value):
    """The launcher's in-process tests read no domain the user set (the ROS tests claim theirs)."""
    done = _pytest("tests/test_launch_options.py", "-k",
                   "print_commands or rig or compose_puts or exchange_period",
                   env=dict(os.environ, ROS_DOMAIN_ID=value))
    assert done.returncode == 0 and " passed" in done.stdout, done.stdout[-3000:] + done.stderr[-3000:]


CLAIM = """
import sys
sys.path.insert(0, sys.argv[1])
import support
with support.claim_domain_id(range(int(sys.argv[2]), int(sys.argv[2]) + 2)) as did:
    print(did)
"""


@pytest.mark.parametrize("mode, claimed", [(0o600, False), (0o644, True)], ids=["unreadable", "readable"])
def test_a_lock_file_of_another_user_is_passed_over_or_shared(tmp_path, mode, claimed):
    """Another user's lock file in the temporary folder: one we may not open is a domain held
    (the next one is claimed), one we may read is locked through a read-only descriptor.
    As root, the claim runs without the capabilities that let root open anyone's file."""
    did = 224
    lock = tmp_path / f"fowt_ros_domain_{did}.lock"
    lock.touch()
    prefix = []
    if os.geteuid() == 0:
        os.chown(lock, 65534, 65534)            # nobody's
        lock.chmod(mode)
        caps = "-dac_override,-dac_read_search"
        prefix = [tool("setpriv", "Debian: util-linux"),
                  f"--bounding-set={caps}", f"--inh-caps={caps}", "--"]
    else:
        lock.chmod(0 if mode == 0o600 else 0o444)   # ours, but as closed to us as another user's
    done = subprocess.run([*prefix, PYTHON, "-c", CLAIM, str(HERE), str(did)], capture_output=True, text=True,
                          env=dict(os.environ, TMPDIR=str(tmp_path)), timeout=60)
    assert done.returncode == 0 and done.stdout.split() == [str(did if claimed else did + 1)], done
