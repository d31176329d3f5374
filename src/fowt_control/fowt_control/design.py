"""Section 6.2's design step on the model at hand: the sign and gain of Eq. (36)'s pitch PD.

Eq. (36)'s structure, in the model's convention (`laws.PitchPD`):

    beta - beta_nom = -s K (w_d pitch_rate + w_p (pitch - pitch_ref)),   w_d = w_p = 0.7,

so kd = s K w_d and kp = s K w_p (deg blade pitch per deg/s and per deg platform pitch).
The paper takes K as Table 3's largest gain (actuator margin / desired pitch range, 8/5 = 1.6)
and reaches a pitch damping ratio of 0.27 with it. The design here does the same on any
parameter file and says which sign damps, since that depends on the model's blade-pitch
coefficients (Ta_dphi, Ta_kphi), not on a printed "+":

- the sign s: the one whose loop damps the pitch mode more at Table 3's gain;
- the gain K: the smallest in (0, K_max] that reaches the target damping ratio (0.27); where
  none does, the gain of the largest damping on a grid over (0, K_max] (K_max itself when the
  damping grows with K, as on the paper's model: kp = kd = 1.12);
- where no gain of either sign adds damping, an InputError: no PD within the range can damp it.

The loop's margins are python-control's on the SISO loop blade pitch -> w_d pitch_rate + w_p
pitch. Units: the paper's (deg, deg/s); gains deg/deg and deg/(deg/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np

from fowt_msgs_py.checks import InputError, check_number
from fowt_sim.core.model import N_STATES, input_index, model_of, output_index

from .frequency import COMMANDS, dof_mode, feedback_matrix

PD_WEIGHTS = (0.7, 0.7)     # Eq. (36): (rate, position) weights of the PD loop
TARGET_DAMPING = 0.27       # section 6.2: the pitch mode's damping ratio with Eq. (36)
DESIRED_PITCH_RANGE = 5.0   # deg, Table 3's +/- pitch range wanted
GRID = 40                   # gains tried over (0, K_max] for the largest damping
PRECISION = 0.005           # the paper's damping has two digits: 0.2693 meets its 0.27
CONVENTION = "beta - beta_nom = -kd * pitch_rate - kp * (pitch - pitch_ref)  [deg, deg/s]"


def max_gain(actuator_margin: float, desired_range: float) -> float:
    """Table 3: the largest gain that keeps the actuator within its margin over the range."""
    return (check_number("actuator_margin", actuator_margin, 0, low_open=True)
            / check_number("desired_range", desired_range, 0, low_open=True))


def loop_output(dof: str, law: str, weights=PD_WEIGHTS) -> dict[str, float]:
    """The measured combination a loop feeds back: the dof (law "p") or Eq. (36)'s sum ("pd")."""
    if law == "p":
        return {dof: 1.0}
    if law == "pd":
        w_rate, w_pos = weights
        return {f"{dof}_rate": w_rate, dof: w_pos}
    raise InputError(f"law: {law!r} is not p or pd")


def feedback_for(actuator: str, output: dict[str, float], gain: float) -> np.ndarray:
    """F (inputs x outputs) of u = -gain * sum(w * y)."""
    K = np.zeros((len(COMMANDS), len(output)))
    K[COMMANDS.index(actuator)] = [-gain * w for w in output.values()]
    return feedback_matrix(K, tuple(output))


def siso(model, actuator: str, output: dict[str, float]):
    """python-control transfer function actuator -> loop output, minimal."""
    i = input_index(actuator)
    C = np.zeros((1, N_STATES))
    D = np.zeros((1, 1))
    for name, w in output.items():
        C += w * model.C[output_index(name)]
        D += w * model.D[output_index(name), i]
    tf = control.tf(control.ss(model.A, model.B[:, [i]], C, D))
    return control.minreal(tf, tol=1e-7, verbose=False)


@dataclass
class PitchPDDesign:
    """The designed PD of one model: gains, what the model says of its loop, how it was chosen."""

    sign: int                  # s: +1 the paper's model's sense, -1 the opposite
    gain: float                # K [deg/deg]
    kp: float                  # deg blade pitch per deg platform pitch
    kd: float                  # deg blade pitch per deg/s pitch rate
    max_gain: float            # Table 3's K_max [deg/deg]
    target_damping: float
    open_mode: dict            # damping_ratio, natural_frequency_rad_s
    closed_mode: dict
    other_sign_mode: dict      # the loop with the opposite sign at K_max
    margins: dict              # gain_margin, phase_margin_deg and their frequencies
    target_met: bool
    params_source: str

    def to_dict(self) -> dict:
        return {"convention": CONVENTION, "weights": list(PD_WEIGHTS), **{
            k: getattr(self, k) for k in ("sign", "gain", "kp", "kd", "max_gain", "target_damping",
                                          "target_met", "open_mode", "closed_mode", "other_sign_mode",
                                          "margins", "params_source")}}


def _mode(model) -> dict:
    m = dof_mode(model, "pitch")
    return {"damping_ratio": float(m["damping_ratio"]),
            "natural_frequency_rad_s": float(m["natural_frequency"])}


def _damping(model, output, gain: float) -> float:
    return dof_mode(model.with_feedback(feedback_for("blade_pitch", output, gain)), "pitch")["damping_ratio"]


def _margins(model, output, gain: float) -> dict:
    gm, pm, _, wcg, wcp, _ = control.stability_margins(gain * siso(model, "blade_pitch", output))
    finite = lambda v: float(v) if np.isfinite(v) else None    # noqa: E731  (JSON: no inf)
    # (python-control wraps the phase margin into (-180, 180]: its size is the distance from -180)
    return {"gain_margin": finite(gm), "phase_margin_deg": finite(abs(pm)),
            "gain_crossover_rad_s": finite(wcp), "phase_crossover_rad_s": finite(wcg)}


def _first_reaching(model, output, sign: int, k_max: float, target: float) -> float:
    """The smallest gain in (0, k_max] whose damping reaches `target` (bisection on a bracket)."""
    gains = np.linspace(k_max / GRID, k_max, GRID)
    damping = [_damping(model, output, sign * k) for k in gains]
    i = next(i for i, d in enumerate(damping) if d >= target)
    if i == len(gains) - 1 and damping[i - 1] < target and damping[i] - target < 1e-12:
        return k_max
    low, high = (0.0 if i == 0 else gains[i - 1]), gains[i]
    for _ in range(50):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if _damping(model, output, sign * mid) < target else (low, mid)
    return high


def design_pitch_pd(params, target_damping: float = TARGET_DAMPING, margin: float | None = None,
                    desired_range: float = DESIRED_PITCH_RANGE) -> PitchPDDesign:
    """Eq. (36)'s PD designed on `params` (a parameter set or its built model); the margin is
    the parameter file's blade-pitch range unless given. InputError where no PD within the
    range adds damping to the pitch mode."""
    model = model_of(params)
    check_number("target_damping", target_damping, 0, 1, low_open=True)
    margin = model.params.actuators["blade_pitch_range"] if margin is None else margin
    k_max = max_gain(margin, desired_range)
    output = loop_output("pitch", "pd")
    open_damping = _mode(model)["damping_ratio"]
    at_max = {s: _damping(model, output, s * k_max) for s in (1, -1)}
    sign = max(at_max, key=at_max.get)
    gains = np.linspace(k_max / GRID, k_max, GRID)
    damping = np.array([_damping(model, output, sign * k) for k in gains])
    if damping.max() <= open_damping + 1e-9:
        p = model.params.coefficients["pitch"]
        raise InputError(f"{model.params.source}: no pitch PD within the blade-pitch range (gain up to "
                         f"{k_max:g} deg/deg, +/-{margin:g} deg over +/-{desired_range:g} deg pitch) adds "
                         f"damping to the pitch mode (open loop {open_damping:.3f}; Ta_dphi "
                         f"{p.get('Ta_dphi', 0.0):g}, Ta_kphi {p.get('Ta_kphi', 0.0):g})")
    reached = bool(damping.max() >= target_damping)
    gain = (_first_reaching(model, output, sign, k_max, target_damping) if reached
            else float(gains[int(np.argmax(damping))]))
    met = bool(damping.max() >= target_damping - PRECISION)
    gain = k_max if np.isclose(gain, k_max, rtol=1e-12, atol=0.0) else gain
    w_rate, w_pos = PD_WEIGHTS
    closed = model.with_feedback(feedback_for("blade_pitch", output, sign * gain))
    other = model.with_feedback(feedback_for("blade_pitch", output, -sign * k_max))
    return PitchPDDesign(
        sign=sign, gain=float(gain), kp=float(sign * gain * w_pos), kd=float(sign * gain * w_rate),
        max_gain=k_max, target_damping=target_damping, open_mode=_mode(model), closed_mode=_mode(closed),
        other_sign_mode=_mode(other), margins=_margins(model, output, sign * gain), target_met=met,
        params_source=str(model.params.source))


def designed_gains(params) -> tuple[float, float]:
    """(kp, kd) of the PD designed on `params` (what `--controller pd` runs with)."""
    d = design_pitch_pd(params)
    return d.kp, d.kd


def save_gains(design: PitchPDDesign, path) -> Path:
    """The design as a YAML gains file (`pd_gains` of the controller node, `--pd-gains`)."""
    import yaml  # (PyYAML: only the file's writers and readers need it)

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"# Pitch PD of Eq. (36) designed by fowt design on {design.params_source}\n"
                    + yaml.safe_dump(design.to_dict(), sort_keys=False))
    return path


def load_gains(path) -> tuple[float, float]:
    """(kp, kd) of a gains file; InputError naming the file and the field."""
    from fowt_sim.core.yaml_file import read_yaml

    data = read_yaml(path, "pitch PD gains file")
    if not isinstance(data, dict):
        raise InputError(f"{path}: not a gains file (a mapping with kp and kd)")
    try:
        return tuple(check_number(f"{path}: {key}", data[key], -100.0, 100.0) for key in ("kp", "kd"))
    except KeyError as exc:
        raise InputError(f"{path}: no field {exc.args[0]} (a gains file has kp and kd, deg/deg "
                         f"and deg/(deg/s))") from None
