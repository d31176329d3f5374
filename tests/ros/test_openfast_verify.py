"""Section 6.2 closed on OpenFAST (`fowt verify`, issue 26), shortened: the PD designed on the
OpenFAST-identified parameter file, run on OpenFAST through the ROS graph in lockstep beside
open loop and the opposite sign, on a sea the file was not identified from. OpenFAST must order
them as the design says: designed PD < open loop < opposite sign (platform pitch std). The
full-length run and its numbers: docs/guides/openfast-in-the-loop.md. Minutes of OpenFAST: the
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


def test_the_designed_pd_beats_open_loop_and_the_opposite_sign_on_openfast(tmp_path, node_domain):
    out = tmp_path / "verify"
    done = subprocess.run([sys.executable, "-m", "fowt_control.cli", "verify",
                           "nrel5mw_itibarge_openfast.yaml", "--duration", "400", "--from", "150",
                           "--no-step-test", "--out", str(out),
                           "--domain-id", str(node_domain[0]), "--quiet"],
                          env=node_domain[1], capture_output=True, text=True, timeout=3600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    data = json.loads((out / "verification.json").read_text())
    std = {name: m["pitch_std"] for name, m in data["measured"].items()}
    assert std["designed PD"] < std["open loop"] < std["opposite-sign PD"], std
    assert data["design"]["sign"] == -1           # the file's Ta_dphi, Ta_kphi < 0 (OpenFAST's)
    assert (out / "plots" / "fig14.png").stat().st_size > 0
    for model in data["predicted"].values():      # every model predicted every closed run
        assert set(model) == set(std)
