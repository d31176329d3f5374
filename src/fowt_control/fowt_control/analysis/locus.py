"""Figs. 10 and 11: root loci of the roll and pitch loops, Table 3's maximum gains and the
closed-loop poles at those gains.

Loop: u - u_nom = -K y with y = dof (law "p") or y = w_d dof_rate + w_p dof (law "pd",
Eq. 36: w_d = w_p = 0.7), u the blade pitch [deg] or generator torque [kN*m], K in actuator
units per deg. This negative-feedback form is python-control's root-locus convention
(roots of 1 + K G(s)) and, in the model's sign convention, the stabilizing one for pitch.

The locus comes from python-control's `root_locus_map` on the SISO transfer function
actuator -> y (pole-zero cancellations removed with `minreal`, so modes the loop cannot see
stay where they are). The poles at the maximum gain are those of the full 14-state model
closed exactly (derivative feedthrough included) with `LinearModel.with_feedback`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from fowt_msgs_py.checks import InputError
from fowt_sim.core.model import build_model
from fowt_sim.core.params import ModelParams

from ..design import PD_WEIGHTS, feedback_for, loop_output, max_gain, siso
from ..frequency import dof_mode

ACTUATORS = {"blade-pitch": "blade_pitch", "generator-torque": "generator_torque"}
ACTUATOR_UNITS = {"blade_pitch": "deg", "generator_torque": "kN*m"}
# Table 3's actuator margin is the +/- range of the parameter file's `actuators` block.
MARGIN_KEY = {"blade_pitch": "blade_pitch_range", "generator_torque": "generator_torque_range"}
DESIRED_RANGE = {"roll": 10.0, "pitch": 5.0}  # deg, the paper's Table 3 (+/- range wanted)
TABLE3_LOOPS = (("roll", "blade_pitch"), ("roll", "generator_torque"), ("pitch", "blade_pitch"))


def table3_gain(params: ModelParams, dof: str, actuator: str, margin: float | None = None,
                desired_range: float | None = None) -> tuple[float, float, float]:
    """(margin, desired range, max gain) of one Table 3 loop: margin from the `actuators`
    block unless given, desired range the paper's unless given."""
    margin = params.actuators[MARGIN_KEY[actuator]] if margin is None else margin
    desired_range = DESIRED_RANGE[dof] if desired_range is None else desired_range
    return margin, desired_range, max_gain(margin, desired_range)


def table3(params: ModelParams, roll_range: float | None = None,
           pitch_range: float | None = None) -> list[dict]:
    """Table 3 of the paper computed from the model's actuators and the desired ranges."""
    ranges = {"roll": roll_range, "pitch": pitch_range}
    rows = []
    for dof, act in TABLE3_LOOPS:
        margin, rng, gain = table3_gain(params, dof, act, desired_range=ranges[dof])
        rows.append({"loop": f"{dof} to {act.replace('_', ' ')}", "dof": dof, "actuator": act,
                     "actuator_margin": margin, "margin_unit": ACTUATOR_UNITS[act],
                     "desired_range_deg": rng, "max_gain": gain,
                     "gain_unit": f"{ACTUATOR_UNITS[act]}/deg"})
    return rows


def _mode(model, dof):
    m = dof_mode(model, dof)
    return {"natural_frequency_rad_s": m["natural_frequency"], "damping_ratio": m["damping_ratio"],
            "pole": [m["pole"].real, m["pole"].imag]}


@dataclass
class RootLocusResult:
    dof: str
    actuator: str
    law: str
    weights: tuple
    max_gain: float                 # actuator unit per deg (Table 3)
    margin: float                   # actuator unit
    desired_range: float            # deg
    open_mode: dict
    closed_mode: dict
    pole_shift_relative: float      # |p_closed - p_open| / |p_open| of the dof's mode
    loop: object = field(repr=False)            # control.TransferFunction
    gains: np.ndarray = field(repr=False)
    loci: np.ndarray = field(repr=False)        # (gains, branches) complex
    open_poles: np.ndarray = field(repr=False)  # of the loop
    zeros: np.ndarray = field(repr=False)
    closed_poles: np.ndarray = field(repr=False)  # full model at max_gain
    compare_p: np.ndarray | None = field(default=None, repr=False)  # P-law poles (Fig. 11)

    @property
    def unit(self) -> str:
        return f"{ACTUATOR_UNITS[self.actuator]}/deg"

    def locus_at(self, gain: float) -> np.ndarray:
        return control.root_locus_map(self.loop, [gain]).loci[0]

    def to_dict(self) -> dict:
        def cplx(a):
            return [[float(z.real), float(z.imag)] for z in a]

        loop_cl = self.locus_at(self.max_gain)
        # Every loop pole at the maximum gain must be a pole of the exactly closed full model.
        match = max(float(np.min(abs(self.closed_poles - p))) for p in loop_cl) if len(loop_cl) else 0.0
        return {
            "dof": self.dof, "actuator": self.actuator, "law": self.law,
            "loop": "u - u_nom = -K * y, y = " + " + ".join(
                f"{w:g}*{n}" for n, w in loop_output(self.dof, self.law, self.weights).items()),
            "max_gain": self.max_gain, "gain_unit": self.unit,
            "actuator_margin": self.margin, "desired_range_deg": self.desired_range,
            "kp": self.max_gain * (self.weights[1] if self.law == "pd" else 1.0),
            "kd": self.max_gain * self.weights[0] if self.law == "pd" else 0.0,
            "open_loop": self.open_mode, "closed_loop": self.closed_mode,
            "pole_shift_relative": self.pole_shift_relative,
            "loop_poles": cplx(self.open_poles), "loop_zeros": cplx(self.zeros),
            "loop_poles_at_max_gain": cplx(loop_cl),
            "closed_poles_full_model": cplx(self.closed_poles[self.closed_poles.imag >= 0]),
            "locus_vs_state_space_max_error": match,
            "p_law_poles_at_max_gain": None if self.compare_p is None else cplx(self.compare_p),
        }

    def plot(self, path=None):
        from .locus_plot import plot_root_locus

        return plot_root_locus(self, path)


def root_locus(params: ModelParams, dof: str = "pitch", actuator: str = "blade-pitch",
               law: str = "pd", margin: float | None = None, desired_range: float | None = None,
               weights=PD_WEIGHTS, gain_span: float = 3.0, n_gains: int = 600) -> RootLocusResult:
    """Locus of the dof loop through the actuator; max gain = margin / desired_range (Table 3).

    Defaults: the margin is the parameter file's actuator range (+/-8 deg blade pitch, +/-15
    kN*m generator torque in the paper's file), the desired range the paper's (+/-10 deg roll,
    +/-5 deg pitch).
    """
    if dof not in ("roll", "pitch"):
        raise InputError(f"dof: {dof!r} is not roll or pitch")
    act = ACTUATORS.get(actuator, actuator)
    if act not in ACTUATOR_UNITS:
        raise InputError(f"actuator: {actuator!r} is not blade-pitch or generator-torque")
    margin, desired_range, k_max = table3_gain(params, dof, act, margin, desired_range)
    model = build_model(params)
    output = loop_output(dof, law, weights)
    loop = siso(model, act, output)
    gains = np.unique(np.concatenate([np.linspace(0.0, gain_span * k_max, n_gains), [k_max]]))
    data = control.root_locus_map(loop, gains)
    closed = model.with_feedback(feedback_for(act, output, k_max))
    om, cm = _mode(model, dof), _mode(closed, dof)
    p_open, p_closed = complex(*om["pole"]), complex(*cm["pole"])
    compare_p = None
    if law == "pd":
        cl_p = model.with_feedback(feedback_for(act, loop_output(dof, "p"), k_max))
        compare_p = np.array([complex(*_mode(cl_p, dof)["pole"])])
    return RootLocusResult(
        dof=dof, actuator=act, law=law, weights=tuple(weights), max_gain=k_max, margin=margin,
        desired_range=desired_range, open_mode=om, closed_mode=cm,
        pole_shift_relative=abs(p_closed - p_open) / abs(p_open), loop=loop, gains=data.gains,
        loci=data.loci, open_poles=loop.poles(), zeros=loop.zeros(), closed_poles=closed.poles(),
        compare_p=compare_p)
