"""A study that names `plants: [linear, openfast]`: each OpenFAST run a child process of its own,
its row the one OpenFAST stepped by the same law gives without a study, the same rows in-process,
on a process pool and on Dask workers (whose threads start the child without the kernel's death
signal). Needs the library `make openfast` builds."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest
import support
import yaml

from fowt_control.identification.data import load_series
from fowt_control.study import dask_cluster, load_study, local_cluster, process_pool, run_study
from fowt_control.study.spec import StudyError
from fowt_sim.core.openfast.outfile import read_out

STUDY = {"name": "of", "duration": 12.0, "dt": 0.05, "transient": 4.0, "sea_states": [6],
         "headings": [30], "wind": [{"mean": 14}], "seeds": [3], "plants": ["linear", "openfast"],
         "controllers": [{"name": "paper", "law": "pd"}], "channels": ["pitch", "rotor_speed"],
         "statistics": ["mean", "std"]}


@pytest.fixture(scope="module", autouse=True)
def library():
    return support.openfast_library()


def _study(tmp_path, **changes):
    path = tmp_path / "study.yaml"
    data = {k: v for k, v in {**STUDY, **changes}.items() if v is not None}      # None: key left out
    path.write_text(yaml.safe_dump(data))
    return load_study(path)


def _rows(out):
    rows = pq.read_table(out / "runs.parquet").to_pylist()
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


@pytest.mark.long
def test_openfast_rows_are_openfasts_everywhere(tmp_path):
    from fowt_control.analysis.loads import LOAD_CHANNELS
    from fowt_control.laws import PitchPD
    from fowt_sim.core.openfast.deck import DEFAULT_DECK
    from fowt_sim.core.openfast.options import OpenFastConfig, sea_and_wind
    from fowt_sim.core.openfast.plant import OpenFastPlant
    from fowt_sim.core.params import load_params
    from fowt_sim.core.scenario import Scenario, ScenarioConfig
    from fowt_sim.core.simulate import run_plant

    study = _study(tmp_path)
    assert run_study(study, tmp_path / "inproc").complete
    rows = _rows(tmp_path / "inproc")
    assert [(r["plant"], r["error"]) for r in rows] == [("linear", None), ("openfast", None)]
    params = load_params(None)
    scenario = Scenario(ScenarioConfig(sea_state=6, heading=30.0, wind=14.0, seed=3, duration=12.0), params)
    with OpenFastPlant(params, OpenFastConfig(str(DEFAULT_DECK), str(tmp_path / "direct"), None,
                                              *sea_and_wind(scenario, 12.0)), 0.05, 12.0) as plant:
        direct = run_plant(plant, scenario.inputs(240, 0.05), PitchPD())
    keep = direct.time >= 4.0
    assert rows[1]["pitch_std"] == float(direct["pitch"][keep].std())
    assert rows[1]["pitch_std"] != rows[0]["pitch_std"]            # another model, not a copy
    dels = [f"{name}_DEL" for name, _ in LOAD_CHANNELS.values()]     # OpenFAST's loads, the model has none
    assert all(rows[1][c] > 0 for c in dels) and all(rows[0][c] is None for c in dels), rows
    run_study(study, tmp_path / "pool", process_pool(2))
    with local_cluster(1) as address:
        assert run_study(study, tmp_path / "dask", dask_cluster(address)).complete
    assert _rows(tmp_path / "pool")[1] == rows[1] and _rows(tmp_path / "dask")[1] == rows[1]


def test_openfast_settings_are_checked(tmp_path):
    with pytest.raises(StudyError, match="openfast.deck: dt: 0.01 s is not a multiple of the deck's DT"):
        _study(tmp_path, dt=0.01)
    with pytest.raises(StudyError, match=r"openfast.sea: 'waves' is not one of series, jonswap, deck"):
        _study(tmp_path, openfast={"sea": "waves"})
    with pytest.raises(StudyError, match=r"plants\[1\]: 'fast' is not one of linear, openfast"):
        _study(tmp_path, plants=["linear", "fast"])


@pytest.mark.long
def test_a_tiny_design_load_case_grid_through_dask(tmp_path):
    """Issue 28's grid in small: 2 winds, each with its sea (sea_by_wind), 1 seed, ROSCO and
    ROSCO with the PD designed on the OpenFAST-identified file, 120 s on OpenFAST, on a
    two-worker Dask LocalCluster: four rows without error, more power at 14 m/s than at 6
    (below rated ROSCO tracks the optimum, the power grows with the wind's cube), OpenFAST's
    DELs and power in every row, and the study page with its site table."""
    from fowt_control.commands.report import report_main

    study = _study(tmp_path, duration=120.0, transient=60.0, plants=["openfast"], sea_states=None,
                   wind=[6, 14], sea_by_wind={6: {"hs": 1.5, "tp": 7.0}, 14: 5},
                   models=["nrel5mw_itibarge_openfast.yaml"],
                   controllers=[{"name": "rosco", "law": "rosco"}, {"name": "rosco+pd", "law": "rosco+pd"}])
    with local_cluster(2) as address:
        assert run_study(study, tmp_path / "dlc", dask_cluster(address)).complete
    rows = {(r["wind"], r["controller"]): r for r in _rows(tmp_path / "dlc")}
    assert sorted(rows) == [(6.0, "rosco"), (6.0, "rosco+pd"), (14.0, "rosco"), (14.0, "rosco+pd")]
    assert all(r["error"] is None and r["TwrBsMyt_DEL"] > 0 for r in rows.values()), rows
    for ctrl in ("rosco", "rosco+pd"):
        assert rows[14.0, ctrl]["GenPwr_mean"] > 2.0 * rows[6.0, ctrl]["GenPwr_mean"] > 0
    assert report_main([str(tmp_path / "dlc")]) == 0
    page = (tmp_path / "dlc" / "report.html").read_text()
    assert "over a site: Weibull k 2, mean wind 10 m/s over 6-14 m/s" in page


@pytest.mark.long
def test_a_case_branches_its_controllers_from_one_checkpoint(tmp_path):
    """checkpoints: true: the case's first controller runs as without it (its row bit for bit
    the unbranched study's), the second restarts from the checkpoint at the transient's end
    and says so (branched_at); a study whose runs cannot branch is refused."""
    plain = dict(duration=12.0, transient=8.0, plants=["openfast"],
                 controllers=[{"name": "paper", "law": "pd"}, {"name": "soft", "law": "pd", "kp": -0.3}])
    assert run_study(_study(tmp_path, **plain), tmp_path / "plain").complete
    assert run_study(_study(tmp_path, **plain, checkpoints=True, keep="recordings"),
                     tmp_path / "branched").complete
    unbranched = {r["controller"]: r for r in _rows(tmp_path / "plain")}
    branched = {r["controller"]: r for r in _rows(tmp_path / "branched")}
    assert branched["paper"]["branched_at"] is None and branched["soft"]["branched_at"] == 8.0
    assert branched["paper"] == unbranched["paper"]
    assert branched["soft"]["error"] is None and branched["soft"]["TwrBsMyt_DEL"] > 0
    assert branched["soft"]["pitch_std"] != branched["paper"]["pitch_std"]
    # keep: recordings: each run's recording and OpenFAST's .out; the branch's .out holds the
    # trunk's rows up to the branch time, then its own
    kept = tmp_path / "branched" / "recordings"
    assert sorted(p.name for p in kept.iterdir()) == ["run-00000.mcap", "run-00000.out",
                                                       "run-00001.mcap", "run-00001.out"]
    trunk, branch = (read_out(kept / f"run-0000{i}.out") for i in (0, 1))
    before = trunk.time < 8.0
    assert np.array_equal(branch.channels["PtfmPitch"][before], trunk.channels["PtfmPitch"][before])
    for row in branched.values():
        series = load_series(kept / f"run-{row['run_id']:05d}.mcap")
        assert series["pitch"][series.index(8.0):].std() == pytest.approx(row["pitch_std"], rel=1e-12)
    with pytest.raises(StudyError, match="checkpoints: only OpenFAST runs branch"):
        _study(tmp_path, checkpoints=True, plants=["linear"])
    with pytest.raises(StudyError, match=r"checkpoints: the branch time 0 s must be after 0 and at most the "
                                         r"transient \(0 s\)"):
        _study(tmp_path, **{**plain, "transient": 0.0}, checkpoints=True)
    with pytest.raises(StudyError, match=r"the branch time 9 s .* at most the transient \(8 s\)"):
        _study(tmp_path, **plain, checkpoints=9)
    assert _study(tmp_path, **plain, checkpoints=6)["checkpoints"] == 6.0


def test_a_resumed_case_is_still_led_by_its_first_controller(tmp_path):
    """The branches' start must not depend on what a resume finds done: a case's task is led
    by the case's first controller, run only to the branch time (trunk_only) when its row
    is done already; a case with nothing left is no task."""
    from fowt_control.study import expand
    from fowt_control.study.run import tasks

    controllers = [{"name": n, "law": "pd", "kp": k} for n, k in (("a", -0.5), ("b", -1.0), ("c", -2.0))]
    study = _study(tmp_path, plants=["openfast"], seeds=[3, 4], controllers=controllers, checkpoints=True)
    runs = expand(study)

    def shape(todo):
        return [[(r["controller"], r["seed"], bool(r.get("trunk_only"))) for r in chunk]
                for chunk in tasks(study, runs, todo)]

    assert shape(runs) == [[("a", s, False), ("b", s, False), ("c", s, False)] for s in (3, 4)]
    assert shape([r for r in runs if r["controller"] != "a"]) == [
        [("a", s, True), ("b", s, False), ("c", s, False)] for s in (3, 4)]
    last = [r for r in runs if (r["controller"], r["seed"]) == ("c", 4)]
    assert shape(last) == [[("a", 4, True), ("c", 4, False)]]
