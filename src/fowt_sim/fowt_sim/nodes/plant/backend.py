"""Which model the plant node steps: the paper's linear model (`core.plant.Plant`) or OpenFAST
itself (`core.openfast.plant.OpenFastPlant`, the library in a child process), behind the
same topics. The OpenFAST parameters are declared only with `backend:=openfast`."""

from __future__ import annotations

from ...core.openfast.deck import DEFAULT_DECK
from ...core.openfast.options import SEAS, WINDS, OpenFastConfig, default_run_dir, sea_and_wind
from ...core.openfast.plant import OpenFastPlant
from ...core.plant import Plant
from ...core.scenario import Scenario
from ...recordings import read_recording
from ..runtime.parameters import Spec, declare_all
from ..runtime.scenario_parameters import SCENARIO_PARAMETERS, scenario_config

OPENFAST_PARAMETERS = {
    "openfast_deck": Spec("", "OpenFAST deck: a folder holding one .fst, or a .fst ('' = the bundled "
                          "NREL 5-MW ITI barge deck of the reference run)", read_only=True),
    "openfast_library": Spec("", "libopenfastlib.so ('' = $FOWT_OPENFAST_LIB, else the `make openfast` "
                             "cache)", read_only=True),
    "openfast_run_dir": Spec("", "folder for this run's deck and OpenFAST's own output files (.out, "
                             ".sum, openfast.log; '' = openfast-<date>-<pid> in the working "
                             "directory)", read_only=True),
    "openfast_sea": Spec("series", "the sea OpenFAST gets: series (the scenario's elevation, WaveMod 5) "
                         "| jonswap (its Hs/Tp/gamma/heading/seed, SeaState's synthesis) | deck",
                         choices=SEAS, read_only=True),
    "openfast_wind": Spec("scenario", "the wind OpenFAST gets: scenario (steady, or its hub wind series) "
                          "| deck", choices=WINDS, read_only=True),
    **SCENARIO_PARAMETERS,
}


def build_plant(node, p: dict, model_params):
    """The plant the parameters `p` ask for; a bad OpenFAST deck, library or scenario raises
    InputError (one line, exit 2, before anything is published)."""
    if p["backend"] == "linear":
        return Plant(model_params, p["dt"], p["apply_limits"])
    q = declare_all(node, OPENFAST_PARAMETERS)
    scenario = Scenario(scenario_config(q, max(p["duration"], 1.0)), model_params, read_recording)
    sea, wind = sea_and_wind(scenario, p["duration"], q["openfast_sea"], q["openfast_wind"])
    config = OpenFastConfig(q["openfast_deck"] or str(DEFAULT_DECK),
                            q["openfast_run_dir"] or str(default_run_dir()), q["openfast_library"] or None,
                            sea, wind)
    plant = OpenFastPlant(model_params, config, p["dt"], p["duration"])    # (no design limits)
    node.get_logger().info(f"OpenFAST: deck {plant.fst}, {plant.glue_steps} glue steps a plant step, "
                           f"sea {q['openfast_sea']}, wind {q['openfast_wind']}; its output {plant.out_path}")
    return plant
