"""Section 6.2 closed on OpenFAST (`fowt verify`, issue 26), shortened: the PD designed on the
OpenFAST-identified parameter file, run on OpenFAST through the ROS graph in lockstep beside
open loop and the paper's PD in the paper's model's sign, on a sea the file was not identified
from. OpenFAST must order them as the design says: designed PD < open loop < the paper's sign
(platform pitch std). The
full-length run and its numbers: docs/guides/openfast-in-the-loop.md. 15 min of OpenFAST: the
`long` tier (make test-all)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import support

pytestmark = pytest.mark.long


@pytest.fixture(scope="module", autouse=True)
def library():
    return support.openfast_library()


def test_the_designed_pd_beats_open_loop_and_the_paper_sign_on_openfast(tmp_path, node_domain):
    """`fowt experiment --plant openfast --verify-only FILE`: the verification step of the
    experiment and its report, on 300 s runs (measured 150-300 s) of open loop, the designed PD
    and the paper's PD in the paper's model's sign."""
    out = tmp_path / "exp"
    done = subprocess.run([sys.executable, "-m", "fowt_control.cli", "experiment", "--plant", "openfast",
                           "--verify-only", "nrel5mw_itibarge_openfast.yaml", "--verify-duration", "300",
                           "--verify-runs", "open,designed,paper", "--no-step-test", "--out", str(out),
                           "--domain-id", str(node_domain[0]), "--quiet"],
                          env=node_domain[1], capture_output=True, text=True, timeout=3600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    data = json.loads((out / "verify" / "verification.json").read_text())
    std = {name: m["pitch_std"] for name, m in data["measured"].items()}
    paper = "paper's PD (the paper's model's sign)"
    assert std["designed PD"] < std["open loop"] < std[paper], std
    assert data["design"]["kd"] < 0 and data["gains"][paper]["kp"] > 0   # OpenFAST's sign, the paper's
    assert (out / "verify" / "plots" / "fig14.png").stat().st_size > 0
    for model in data["predicted"].values():      # every model predicted every run
        assert set(model) == set(std)
    assert "This run: " in (out / "report.html").read_text()
