"""The controller node's parameter table (`Spec`s) and which of them a parameter file sets.
ROS-free, so that `fowt launch` and the launch file take their ranges from it
(bringup.options) without importing rclpy."""

from __future__ import annotations

from fowt_control.laws import NODE_LAWS, PAPER_GAIN, describe
from fowt_msgs_py import topics
from fowt_sim.core.params import DEFAULT_PARAMS
from fowt_sim.core.scenario import RANGES
from fowt_sim.nodes.runtime.presence import STARTUP_ABSENCE
from fowt_sim.nodes.runtime.spec import Spec

CONTROLLER_PARAMETERS = {
    "law": Spec("pd", describe(NODE_LAWS), choices=NODE_LAWS),
    "period": Spec(0.05, "control period [s]; a tick is a plant stamp that is a multiple of it "
                   "(0 = every stamp)", 0.0, 100.0),
    "pitch_kp": Spec(PAPER_GAIN, "pd: deg blade pitch per deg platform pitch", -100.0, 100.0),
    "pitch_kd": Spec(PAPER_GAIN, "pd: deg blade pitch per deg/s pitch rate", -100.0, 100.0),
    "pitch_ref": Spec(0.0, "pd: platform pitch set point [deg]", -30.0, 30.0),
    "beta_nom": Spec(8.0, "nominal blade pitch [deg]", -10.0, 90.0),
    "beta_range": Spec(8.0, "blade pitch range around nominal [deg]", 0.0, 90.0),
    "beta_rate": Spec(8.0, "blade pitch rate limit [deg/s]", 0.0, 1000.0),
    "tau_nom": Spec(43.09, "nominal generator torque [kN*m]", 0.0, 1000.0),
    "actuator": Spec("blade_pitch", "roll: blade_pitch | generator_torque",
                     choices=("blade_pitch", "generator_torque")),
    "roll_kp": Spec(0.8, "roll: actuator unit per deg roll (Table 3 maximum for blade pitch)",
                    -100.0, 100.0),
    "roll_kd": Spec(0.0, "roll: actuator unit per deg/s roll rate", -100.0, 100.0),
    "roll_margin": Spec(8.0, "roll: actuator range around nominal (deg or kN*m)", 0.0, 1000.0),
    "roll_rate": Spec(8.0, "roll: actuator rate limit per s", 0.0, 10000.0),
    # At most the plant's command window (topics.COMMAND_AHEAD_S). A fast plant holds the
    # newest command it has, so only a lockstep plant (which takes each by its stamp) may get
    # them ahead: fowt launch --mode lockstep sets 0.5 s (LOCKSTEP_LEAD).
    "lead": Spec(0.0, "lockstep only, open-loop laws (chirp, nominal, off): how far ahead of the "
                 "plant's stamp to publish the commands [s] (any lead gives the same run; 0: each "
                 "tick on its pose)", 0.0, topics.COMMAND_AHEAD_S),
    "seed": Spec(0, "chirp: random seed (the scenario's seed)", 0, 2**31 - 1),
    "excitation": Spec("chirp", "chirp: the Fig. 4 segments (seeded) | reference: the chirps of the "
                       "OpenFAST reference run", choices=("chirp", "reference")),
    "duration": Spec(1200.0, "chirp: span of the excitation [s] (the scenario's duration)", 1.0, 1e6),
    "chirp_pitch_amplitude": Spec(1.0, "chirp: the blade-pitch segments' largest amplitude [deg]",
                                  *RANGES["chirp_pitch_amplitude"][:2]),
    "discon_library": Spec("", "rosco: Bladed-style controller library (empty: the rosco wheel's "
                           "libdiscon.so)", read_only=True),
    "discon_infile": Spec("", "rosco: the library's input file (empty: the bundled NREL-5MW DISCON.IN)",
                          read_only=True),
    "wind_startup_wait": Spec(STARTUP_ABSENCE, "rosco: wall seconds the first tick waits for a publisher "
                              "of /fowt/wind to be discovered before the library gets the constant hub "
                              "wind (as long as a lockstep plant waits for its first sample)", 0.0, 300.0,
                              read_only=True),
    "params_file": Spec(DEFAULT_PARAMS, "chirp, rosco: parameter file (its nominal actuators and "
                        "limits)", read_only=True),
    "pd_gains": Spec("", "pd, rosco+pd: a gains file (fowt design) whose kp, kd are pitch_kp, pitch_kd's "
                     "defaults (empty: the PD designed on params_file)", read_only=True),
}


FROM_FILE = {"beta_nom": "beta_nom", "tau_nom": "tau_nom", "pitch_ref": "pitch_ref",
             "beta_range": "beta_range", "beta_rate": "beta_rate", "pitch_kp": "pitch_kp",
             "pitch_kd": "pitch_kd"}
