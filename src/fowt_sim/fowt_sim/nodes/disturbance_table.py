"""The disturbance node's parameter table: the scenario's (runtime.scenario_parameters) and its
own. ROS-free, so that `fowt launch` takes its ranges from it (bringup.options)."""

from __future__ import annotations

from ..core.params import DEFAULT_PARAMS
from .runtime.scenario_parameters import SCENARIO_PARAMETERS
from .runtime.spec import MODES, Spec

DISTURBANCE_PARAMETERS = {
    "params_file": Spec(DEFAULT_PARAMS, "model parameter file (operating point)", read_only=True),
    "dt": Spec(0.01, "sample period [s] (the plant's dt)", 1e-4, 1.0, read_only=True),
    "mode": Spec("realtime", "realtime | fast | lockstep", choices=MODES, read_only=True),
    **SCENARIO_PARAMETERS,
    "duration": Spec(1200.0, "span the random components repeat over [s] (>= the run)",
                     1.0, 1e6, read_only=True),
    # 0.5 s: 50 samples at dt 0.01, the first burst within the plant's keep-last 100 inputs
    "lead": Spec(0.5, "fast/lockstep: how far ahead of /clock to publish [s] (the window; the plant "
                 "files samples by stamp, any lead gives the same run)", 0.0, 10.0),
}
