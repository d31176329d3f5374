"""`colcon build` of ros2_ws installs what `ros2 run` and `ros2 launch` look for.

The workspace is built with colcon from PyPI into tmp_path (build, install and log bases
outside the tree), then the layout is checked file by file and installed executables are
run from the install tree, not from the editable copy the dev venv also has.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from support import claim_domain_id

REPO = Path(__file__).resolve().parent.parent
WS_SRC = REPO / "ros2_ws" / "src"
PACKAGES = ("fowt_msgs_py", "fowt_sim", "fowt_control")
EXECUTABLES = {
    "fowt_sim": ("plant", "disturbance", "recorder", "replayer"),
    "fowt_control": ("container", "controller", "fowt"),
}


def _colcon() -> str | None:
    beside = Path(sys.executable).parent / "colcon"
    return str(beside) if beside.exists() else shutil.which("colcon")


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    colcon = _colcon()
    if colcon is None:
        pytest.skip("colcon is not installed (pip install colcon-common-extensions)")
    tmp = tmp_path_factory.mktemp("colcon")
    cmd = [colcon, "--log-base", str(tmp / "log"), "build", "--base-paths", str(WS_SRC),
           "--build-base", str(tmp / "build"), "--install-base", str(tmp / "install")]
    # cwd outside the tree: colcon writes nothing next to the sources
    done = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    for pkg in PACKAGES:
        assert f"Finished <<< {pkg}" in done.stdout, done.stdout
    return tmp / "install"


def _env(install: Path, domain_id: int) -> dict:
    """What `source install/setup.sh` gives a Python package: its site-packages and prefixes."""
    env = dict(os.environ)
    site = [str(p) for p in sorted(install.glob("*/lib/python3*/site-packages"))]
    env["PYTHONPATH"] = os.pathsep.join(site + [env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    prefixes = [str(install / pkg) for pkg in PACKAGES] + [sys.prefix]
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(prefixes)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(domain_id)
    return env


def test_workspace_reaches_the_packages_once():
    for pkg in PACKAGES:
        link = WS_SRC / pkg
        assert link.is_dir(), f"ros2_ws/src/{pkg} missing"
        # one copy of the sources: the workspace entry resolves to src/<pkg>
        assert link.resolve() == (REPO / "src" / pkg).resolve()
        assert (link / "package.xml").is_file() and (link / "resource" / pkg).is_file()


def test_executables_launch_file_params_and_index(install):
    for pkg, exes in EXECUTABLES.items():
        for exe in exes:
            path = install / pkg / "lib" / pkg / exe
            assert path.is_file() and os.access(path, os.X_OK), f"{path} missing or not executable"
    for pkg in PACKAGES:
        assert (install / pkg / "share" / "ament_index" / "resource_index" / "packages" / pkg).is_file()
        assert (install / pkg / "share" / pkg / "package.xml").is_file()
    share = install / "fowt_sim" / "share" / "fowt_sim"
    assert (install / "fowt_control" / "share" / "fowt_control" / "launch" / "fowt.launch.py").is_file()
    assert (share / "launch" / "fowt_sim.launch.py").is_file()     # the deprecated forwarder
    assert (share / "params" / "nrel5mw_itibarge.yaml").is_file()
    assert (install / "fowt_control" / "share" / "fowt_control" / "studies" / "example.yaml").is_file()
    layout = share / "foxglove" / "fowt_run.json"     # the Foxglove / Lichtblick layout
    assert layout.is_file() and layout.read_bytes() == (REPO / "src" / "fowt_sim" / "foxglove"
                                                        / "fowt_run.json").read_bytes()
    for build_dir in ("build", "install", "log"):
        assert not (REPO / "ros2_ws" / build_dir).exists()
        for pkg in PACKAGES:
            assert not (REPO / "src" / pkg / build_dir).exists()


@pytest.fixture
def domain_id():
    with claim_domain_id(range(102, 110)) as did:
        yield did


def test_installed_code_is_the_one_imported(install, domain_id):
    code = ("import fowt_sim, fowt_control, fowt_msgs_py; "
            "from ament_index_python.packages import get_package_share_directory as d; "
            "print(fowt_sim.__file__); print(fowt_control.__file__); print(d('fowt_sim'))")
    out = subprocess.run([sys.executable, "-c", code], env=_env(install, domain_id), capture_output=True,
                         text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split()
    assert all(line.startswith(str(install)) for line in lines), lines
    assert lines[2] == str(install / "fowt_sim" / "share" / "fowt_sim")


def test_installed_executables_start(install, tmp_path, domain_id):
    bad = tmp_path / "bad.yaml"
    bad.write_text("coefficients: {}\n")
    env = _env(install, domain_id)
    fowt = install / "fowt_control" / "lib" / "fowt_control" / "fowt"
    run = subprocess.run([str(fowt), "launch", "--mode", "fast", "--duration", "1", "--params",
                          str(bad)], env=env, capture_output=True, text=True, timeout=30)
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and str(bad) in run.stderr, run.stderr
    assert run.stdout == ""
    plant = install / "fowt_sim" / "lib" / "fowt_sim" / "plant"
    run = subprocess.run([str(plant), "--ros-args", "-p", f"params_file:={bad}"], env=env,
                         capture_output=True, text=True, timeout=30)
    assert run.returncode != 0
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and str(bad) in lines[0], run.stderr
