"""A study that names `plants: [linear, openfast]`: each OpenFAST run a child process of its own,
its row the one OpenFAST stepped by the same law gives without a study, the same rows in-process,
on a process pool and on Dask workers (whose threads start the child without the kernel's death
signal). Needs the library `make openfast` builds."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest
import support
import yaml

from fowt_control.study import dask_cluster, load_study, local_cluster, process_pool, run_study
from fowt_control.study.spec import StudyError

STUDY = {"name": "of", "duration": 12.0, "dt": 0.05, "transient": 4.0, "sea_states": [6],
         "headings": [30], "wind": [{"mean": 14}], "seeds": [3], "plants": ["linear", "openfast"],
         "controllers": [{"name": "paper", "law": "pd"}], "channels": ["pitch", "rotor_speed"],
         "statistics": ["mean", "std"]}


@pytest.fixture(scope="module", autouse=True)
def library():
    return support.openfast_library()


def _study(tmp_path, **changes):
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump({**STUDY, **changes}))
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
