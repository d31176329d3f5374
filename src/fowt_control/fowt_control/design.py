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
- where Eq. (36)'s equal weights cannot reach the target (the file identified from OpenFAST:
  0.164 at best), the weights are freed: (kp, kd) anywhere within Table 3's actuator rule
  applied to the pitch mode, |kp + j w_n kd| <= K_max (the blade pitch a pitch oscillation of
  the desired range asks for at the open-loop pitch frequency w_n stays within the margin),
  in the direction of the largest damping, and along it the smallest gain that reaches the
  target or the rule's limit. Position feedback of the damping sign raises the pitch mode
  toward the wave peak on that model (0.523 -> 0.574 rad/s at Eq. (36)'s gains), so the freed
  design is nearly rate-only there (OpenFAST agrees: bench/sweep_openfast_pd.py);
- where no gain of either sign adds damping, an InputError: no PD within the range can damp it.

The loop's margins are python-control's on the SISO loop blade pitch -> w_d pitch_rate + w_p
pitch. Units: the paper's (deg, deg/s); gains deg/deg and deg/(deg/s).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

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
    import control  # (1.7 s of imports, matplotlib's among them: a node's gains need none of it)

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
    structure: str = "eq36"    # "eq36": Eq. (36)'s equal weights; "free": the weights freed
    eq36_damping: float = 0.0  # the best Eq. (36)'s weights reach (at the paper's precision)

    def to_dict(self) -> dict:
        return {"convention": CONVENTION, "weights": list(PD_WEIGHTS), **{
            k: getattr(self, k) for k in ("sign", "gain", "kp", "kd", "max_gain", "target_damping",
                                          "target_met", "structure", "eq36_damping", "open_mode",
                                          "closed_mode", "other_sign_mode", "margins", "params_source")}}


def _mode(model) -> dict:
    m = dof_mode(model, "pitch")
    return {"damping_ratio": float(m["damping_ratio"]),
            "natural_frequency_rad_s": float(m["natural_frequency"])}


def _damping(model, output, gain: float) -> float:
    return dof_mode(model.with_feedback(feedback_for("blade_pitch", output, gain)), "pitch")["damping_ratio"]


def _free_output(angle: float, w_n: float) -> dict[str, float]:
    """Unit direction (kd, kp) = (sin a / w_n, cos a) of the freed PD: |kp + j w_n kd| = 1."""
    return {"pitch_rate": float(np.sin(angle) / w_n), "pitch": float(np.cos(angle))}


def _margins(model, output, gain: float) -> dict:
    import control  # (see siso)

    gm, pm, _, wcg, wcp, _ = control.stability_margins(gain * siso(model, "blade_pitch", output))
    finite = lambda v: float(v) if np.isfinite(v) else None    # noqa: E731  (JSON: no inf)
    # (python-control wraps the phase margin into (-180, 180]: its size is the distance from -180)
    return {"gain_margin": finite(gm), "phase_margin_deg": finite(abs(pm)),
            "gain_crossover_rad_s": finite(wcp), "phase_crossover_rad_s": finite(wcg)}


def _first_reaching(model, output, k_max: float, target: float) -> float:
    """The smallest gain in (0, k_max] whose damping reaches `target` (bisection on a bracket)."""
    gains = np.linspace(k_max / GRID, k_max, GRID)
    damping = [_damping(model, output, k) for k in gains]
    i = next(i for i, d in enumerate(damping) if d >= target)
    if i == len(gains) - 1 and damping[i - 1] < target and damping[i] - target < 1e-12:
        return k_max
    low, high = (0.0 if i == 0 else gains[i - 1]), gains[i]
    for _ in range(50):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if _damping(model, output, mid) < target else (low, mid)
    return high


def _best_direction(model, k_max: float, eq36: bool) -> tuple[dict, float]:
    """(unit loop output, its damping at k_max): Eq. (36)'s weights with the better sign, or
    (freed) the direction on the rule's circle |kp + j w_n kd| = k_max of the largest damping."""
    if eq36:
        candidates = [{n: s * w for n, w in loop_output("pitch", "pd").items()} for s in (1, -1)]
    else:
        w_n = _mode(model)["natural_frequency_rad_s"]
        candidates = [_free_output(a, w_n) for a in np.linspace(0.0, 2 * np.pi, 4 * GRID, endpoint=False)]
    damping = [_damping(model, out, k_max) for out in candidates]
    best = int(np.argmax(damping))
    return candidates[best], damping[best]


def _gain_along(model, output, k_max: float, target: float) -> float:
    """Along one direction: the smallest gain reaching `target`, else the one of most damping."""
    gains = np.linspace(k_max / GRID, k_max, GRID)
    damping = np.array([_damping(model, output, k) for k in gains])
    if damping.max() >= target:
        return _first_reaching(model, output, k_max, target)
    return float(gains[int(np.argmax(damping))])


def design_pitch_pd(params, target_damping: float = TARGET_DAMPING, margin: float | None = None,
                    desired_range: float = DESIRED_PITCH_RANGE) -> PitchPDDesign:
    """Eq. (36)'s PD designed on `params` (a parameter set or its built model); the margin is
    the parameter file's blade-pitch range unless given. InputError where no PD within the
    range adds damping to the pitch mode."""
    model = model_of(params)
    output, gain, k_max, eq36, free = _choose(model, target_damping, margin, desired_range)
    closed = _mode(model.with_feedback(feedback_for("blade_pitch", output, gain)))
    other = _mode(model.with_feedback(feedback_for("blade_pitch", output, -gain)))
    kp, kd = _gains(output, gain)
    return PitchPDDesign(
        sign=1 if kd >= 0 else -1, gain=float(gain), kp=kp, kd=kd, max_gain=k_max,
        target_damping=target_damping, open_mode=_mode(model), closed_mode=closed, other_sign_mode=other,
        margins=_margins(model, output, gain),
        target_met=closed["damping_ratio"] >= target_damping - PRECISION,
        params_source=str(model.params.source), structure="free" if free else "eq36", eq36_damping=eq36)


def _gains(output: dict[str, float], gain: float) -> tuple[float, float]:
    """(kp, kd) of a loop output scaled by `gain`."""
    return float(gain * output["pitch"]), float(gain * output["pitch_rate"])


def _choose(model, target_damping: float, margin: float | None, desired_range: float):
    """design_pitch_pd's choice: (unit loop output, gain, K_max, Eq. (36)'s best damping, freed)."""
    check_number("target_damping", target_damping, 0, 1, low_open=True)
    margin = model.params.actuators["blade_pitch_range"] if margin is None else margin
    k_max = max_gain(margin, desired_range)
    open_mode = _mode(model)
    output, eq36 = _best_direction(model, k_max, eq36=True)
    free = eq36 < target_damping - PRECISION           # the weights freed (module docstring)
    if free:
        output, best = _best_direction(model, k_max, eq36=False)
        if best <= open_mode["damping_ratio"] + 1e-9:
            p = model.params.coefficients["pitch"]
            raise InputError(f"{model.params.source}: no pitch PD within the blade-pitch range (gain up "
                             f"to {k_max:g} deg/deg, +/-{margin:g} deg over +/-{desired_range:g} deg pitch) "
                             f"adds damping to the pitch mode (open loop {open_mode['damping_ratio']:.3f}; "
                             f"Ta_dphi {p.get('Ta_dphi', 0.0):g}, Ta_kphi {p.get('Ta_kphi', 0.0):g})")
    gain = _gain_along(model, output, k_max, target_damping)
    gain = k_max if np.isclose(gain, k_max, rtol=1e-12, atol=0.0) else gain
    return output, gain, k_max, eq36, free


def designed_gains(params) -> tuple[float, float]:
    """(kp, kd) of the PD designed on `params` (what `--controller pd` runs with), designed once
    per set of numbers (a study builds a law per run; a design takes a few hundred eigensolves)."""
    model = model_of(params)
    key = json.dumps(model.params.to_dict(), sort_keys=True, default=str)
    if key not in _DESIGNED:
        if len(_DESIGNED) > 32:
            _DESIGNED.clear()
        output, gain, *_ = _choose(model, TARGET_DAMPING, None, DESIRED_PITCH_RANGE)
        _DESIGNED[key] = _gains(output, gain)
    return _DESIGNED[key]


_DESIGNED: dict[str, tuple[float, float]] = {}      # designed_gains' results by file content


def save_gains(design: PitchPDDesign | dict, path) -> Path:
    """A YAML gains file (`pd_gains` of the controller node, `--pd-gains`): a design, or a
    mapping with at least kp and kd (and what they are)."""
    import yaml  # (PyYAML: only the file's writers and readers need it)

    data = design.to_dict() if isinstance(design, PitchPDDesign) else {"convention": CONVENTION, **design}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"# Pitch PD gains ({data.get('params_source', 'given')})\n"
                    + yaml.safe_dump(data, sort_keys=False))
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
