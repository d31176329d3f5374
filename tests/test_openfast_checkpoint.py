"""Branches of an OpenFAST checkpoint (fowt_sim.core.openfast.checkpoint): a run restarted from
its checkpoint with the same controller steps on as the unbranched run did, bit for bit (the
precision OpenFAST's restart keeps, measured: every output, every row of the .out); another
controller departs from it only after the branch time; a checkpoint of another deck or
build is refused before OpenFAST starts."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
import support

from fowt_control.laws import make_law
from fowt_sim.core.openfast.checkpoint import CheckpointError
from fowt_sim.core.openfast.deck import DEFAULT_DECK, Sea, Wind
from fowt_sim.core.openfast.options import OpenFastConfig
from fowt_sim.core.openfast.outfile import read_out
from fowt_sim.core.openfast.plant import OpenFastPlant
from fowt_sim.core.params import load_params
from fowt_sim.core.simulate import RunInputs, run_plant

PARAMS = load_params(None)
DT, DURATION, BRANCH = 0.05, 24.0, 16.0          # s
N, K = int(DURATION / DT), int(BRANCH / DT)
SEA = Sea("jonswap", 3.0, 9.0, 1.0, 30.0, 3)     # waves, so the platform and the PD move
INPUTS = RunInputs(DT, np.zeros(N), np.full(N, 14.0), np.full(N, 8.0), np.full(N, 43.09))


@pytest.fixture(scope="module", autouse=True)
def library():
    return support.openfast_library()


def _plant(folder, sea=SEA, restart=None):
    config = OpenFastConfig(str(DEFAULT_DECK), str(folder), None, sea, Wind("steady", speed=14.0))
    return OpenFastPlant(PARAMS, config, DT, DURATION, restart=restart)


def _pd(kp=-0.6):
    return make_law("pd", PARAMS, None, kp=kp, kd=-1.5)


@pytest.fixture(scope="module")
def trunk(tmp_path_factory):
    """The unbranched run: the PD from 0 to the end, a checkpoint at BRANCH on the way, and
    the PD's state there (a Python law's state is the caller's to carry)."""
    folder = tmp_path_factory.mktemp("trunk")
    law = _pd()
    with _plant(folder) as plant:
        head = run_plant(plant, INPUTS.head(K), law)
        checkpoint = plant.checkpoint(folder / "branch")
        law_at_branch = copy.deepcopy(law)
        tail = run_plant(plant, INPUTS, law, start=K, reset=False)
    return head, checkpoint, law_at_branch, tail, plant.out_path


def _branch(folder, checkpoint, law, reset):
    with _plant(folder, restart=checkpoint) as plant:
        result = run_plant(plant, INPUTS, law, start=K, reset=reset)
    return result, plant.out_path


def test_two_branches_with_the_same_controller_are_the_unbranched_run(trunk, tmp_path):
    head, checkpoint, law_at_branch, tail, out = trunk
    assert checkpoint.time == pytest.approx(BRANCH) and checkpoint.step == K
    assert head.outputs.shape[0] == K and tail.time[0] == pytest.approx(BRANCH)
    for name in ("one", "two"):
        branch, branch_out = _branch(tmp_path / name, checkpoint, copy.deepcopy(law_at_branch), reset=False)
        assert np.array_equal(branch.outputs, tail.outputs)
        assert np.array_equal(branch.blade_pitch, tail.blade_pitch)
        assert branch_out.read_bytes() == out.read_bytes()     # OpenFAST's own .out, every byte
    assert np.ptp(tail.blade_pitch) > 0.5              # the PD acted: the equality says something


def test_another_controller_departs_only_after_the_branch(trunk, tmp_path):
    _, checkpoint, _, tail, out = trunk
    branch, branch_out = _branch(tmp_path / "other", checkpoint, _pd(kp=-2.0), reset=True)
    assert np.array_equal(branch.outputs[0], tail.outputs[0])     # the state at the branch time
    assert not np.allclose(branch.outputs[-40:], tail.outputs[-40:])
    trunk_rows, branch_rows = read_out(out).channels, read_out(branch_out).channels
    shared = trunk_rows["Time"] <= BRANCH + 1e-9
    for name in ("PtfmPitch", "BldPitch1", "RotSpeed"):
        assert np.array_equal(branch_rows[name][shared], trunk_rows[name][shared])
    assert not np.array_equal(branch_rows["BldPitch1"][~shared], trunk_rows["BldPitch1"][~shared])


def test_a_checkpoint_of_another_deck_or_build_is_refused(trunk, tmp_path):
    checkpoint = trunk[1]
    other_sea = Sea("jonswap", 3.5, 9.0, 1.0, 30.0, 3)
    with pytest.raises(CheckpointError, match="another deck, sea, wind or duration"):
        _plant(tmp_path / "sea", sea=other_sea, restart=checkpoint)
    foreign = dataclasses.replace(checkpoint, library="0" * 64)
    with pytest.raises(CheckpointError, match="another OpenFAST library"):
        _plant(tmp_path / "build", restart=foreign)
    assert not (tmp_path / "build" / "openfast.log").exists()      # refused before OpenFAST started


@pytest.mark.long
def test_fowt_simulate_writes_a_checkpoint_and_branches_from_it(tmp_path, capsys):
    """The command line: --checkpoint-at writes one on the way, --restart starts there (open
    loop: the same commands, so the branch's series is the full run's from the branch time on,
    bit for bit); a restart with another sea, or the flags on the linear plant: one line, exit 2."""
    from fowt_control.cli import main
    from fowt_sim.core.io_tables import read_table

    common = ["simulate", "--plant", "openfast", "--duration", "24", "--dt", "0.05", "--sea-state", "4",
              "--wind", "14", "--quiet"]
    root = tmp_path / "ck"
    assert main([*common, "--openfast-run-dir", str(tmp_path / "full"), "--checkpoint-at", "16",
                 "--checkpoint-root", str(root), "--out", str(tmp_path / "full.csv")]) == 0
    assert f"checkpoint at 16 s: {root}.chkp" in capsys.readouterr().err
    assert main([*common, "--openfast-run-dir", str(tmp_path / "branch"), "--restart", f"{root}.chkp",
                 "--out", str(tmp_path / "branch.csv")]) == 0
    full, branch = read_table(tmp_path / "full.csv"), read_table(tmp_path / "branch.csv")
    assert branch["time"][0] == pytest.approx(16.0)
    for column in ("time", "pitch", "rotor_speed", "surge"):
        assert np.array_equal(branch[column], full[column][-len(branch[column]):]), column
    capsys.readouterr()
    assert main([*common[:-3], "--sea-state", "5", "--quiet", "--openfast-run-dir", str(tmp_path / "other"),
                 "--restart", str(root)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "written for another deck, sea, wind or duration" in err[0], err
    assert main(["simulate", "--duration", "5", "--checkpoint-at", "2"]) == 2
    assert "--checkpoint-at: OpenFAST's checkpoints need --plant openfast" in capsys.readouterr().err
