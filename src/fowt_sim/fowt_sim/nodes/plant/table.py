"""The plant node's parameter table, ROS-free: the node declares it (`runtime.parameters.
declare_all`), `fowt launch` takes its flags' ranges and defaults from it, the docs list it."""

from __future__ import annotations

from ...core.params import DEFAULT_PARAMS
from ..runtime.spec import MODES, Spec

BACKENDS = ("linear", "openfast")

PLANT_PARAMETERS = {
    "backend": Spec("linear", "linear (the paper's model) | openfast (OpenFAST itself, its library in a "
                    "child process: `make openfast`; the sea and wind are OpenFAST's, published on "
                    "/fowt/wave and /fowt/wind by the plant)", choices=BACKENDS, read_only=True),
    "params_file": Spec(DEFAULT_PARAMS, "model parameter file: a path or a bundled name (with openfast: "
                        "the operating point and actuator limits)", read_only=True),
    "dt": Spec(0.01, "plant step [s]", 1e-4, 1.0, read_only=True),
    "mode": Spec("realtime", "realtime | fast | lockstep", choices=MODES, read_only=True),
    "real_time_factor": Spec(0.0, "fast mode: simulated s per wall s (0 = as fast as possible)",
                             0.0, 10000.0),
    "duration": Spec(0.0, "simulated time to run [s] (0 = until stopped); the node exits 0 when done",
                     0.0, 1e7),
    "control_period": Spec(0.05, "control period [s], a multiple of dt (0 = every step); lockstep "
                           "waits for a command stamped t_k at each multiple", 0.0, 100.0),
    "publish_period": Spec(0.0, "period of the outputs and /clock [s], a multiple of dt that divides "
                           "control_period (0 = every step); control ticks are always published",
                           0.0, 100.0, read_only=True),
    "disturbance_period": Spec(0.0, "period of the wave and wind samples [s], a multiple of dt "
                               "(the disturbance node's dt; 0 = every step); each sample is held "
                               "until the next", 0.0, 100.0, read_only=True),
    "markers_period": Spec(0.2, "period of the turbine markers on /fowt/markers [s simulated], a "
                           "multiple of dt (0 = none)", 0.0, 100.0, read_only=True),
    "command_timeout": Spec(0.5, "watchdog [s]: wall seconds without a command in realtime, "
                            "simulated seconds in fast mode; in lockstep, wall seconds the command "
                            "or disturbance sender has been absent", 0.001, 3600.0),
    "allow_fallback": Spec(False, "lockstep: exit 0 even when steps ran on a fallback (the run is "
                           "then not deterministic)"),
    "apply_limits": Spec(True, "apply the actuator range and rate limits of the parameter file (the "
                         "paper's design ranges; backend openfast starts without them, as OpenFAST "
                         "runs a turbine's controller)"),
    "diagnostics_period": Spec(1.0, "period of /diagnostics [wall s]", 0.01, 3600.0),
    "progress_period": Spec(0.0, "log `progress: T s simulated of D s, real-time factor X` every "
                            "that many wall seconds (fowt launch draws its progress bar from it; "
                            "0 = never)", 0.0, 3600.0),
    "wait_for_subscribers": Spec(0, "wait (up to 30 s) until the pose topic has this many "
                                 "subscribers before step 0 (in realtime the clock starts then)", 0, 100,
                                 read_only=True),
    "wait_for_recorder": Spec("", "node name of a recorder that must subscribe to every published "
                              "topic of the graph before step 0 (up to 30 s); empty: none",
                              read_only=True),
    "wait_for_topics": Spec("", "comma-separated topics the recorder must have subscribed to "
                            "(default: every topic that has a publisher at the start)", read_only=True),
}
