"""Section 6.2's last step, on OpenFAST (Fig. 14): runs of one sea and wind, open loop and with
pitch PDs, measured after the start-up, beside what linear models predict for the same runs.

A run is a `Series` (a recording of the ROS graph or an OpenFAST `.out`). Per run, after
`t_from`: platform pitch std and max |pitch| (deg), rotor speed mean and std (rpm), generator
power mean (MW: torque times generator speed, no losses), blade pitch mean, range and travel
(deg), and Fig. 12's measure per band: the propagated energy density S_wave |H| integrated over
the band, with |H| = sqrt(S_pitch / S_wave) estimated from the run (Welch), so the band's
figure is the integral of sqrt(S_pitch S_wave) [m deg].

A prediction re-simulates a linear model with the run's own wave elevation and wind (the
OpenFAST sea and wind, sample for sample), open loop and with each PD, from rest, measured
over the same window: what that model says the same experiment gives. A second prediction per
model ("... on OpenFAST's open loop") takes OpenFAST's measured open-loop pitch as the
disturbance and only the model's blade-pitch path (predict_on_open_loop): the two differ by what
the model's wave path contributes to the gap.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import trapezoid
from scipy.signal import welch

from fowt_msgs_py.checks import InputError
from fowt_msgs_py.units import RPM_TO_RAD_S
from fowt_sim.core.model import model_of
from fowt_sim.core.simulate import RESULT_NAMES, RunInputs, simulate

from ..laws import PitchPD, make_law

# rad/s: the measure is weighted by the wave spectrum, so bands outside it (an SSN 6 sea has
# nothing below 0.3 rad/s) hold nothing; the pitch mode is at 0.52, SSN 6's peak at 0.63
BANDS = {"pitch mode (0.3-0.58 rad/s)": (0.3, 0.58),
         "wave peak (0.58-0.9 rad/s)": (0.58, 0.9),
         "above (0.9-2 rad/s)": (0.9, 2.0),
         "all (0.3-2 rad/s)": (0.3, 2.0)}
SEGMENT = 200.0     # s, Welch segments: 0.031 rad/s resolution, 4+ averages on 400 s
METRICS = {  # name -> (unit, label)
    "pitch_std": ("deg", "platform pitch std"),
    "pitch_max_abs": ("deg", "max |platform pitch|"),
    "rotor_speed_mean": ("rpm", "rotor speed mean"),
    "rotor_speed_std": ("rpm", "rotor speed std"),
    "power_mean": ("MW", "generator power mean"),
    "blade_pitch_mean": ("deg", "blade pitch mean"),
    "blade_pitch_min": ("deg", "blade pitch min"),
    "blade_pitch_max": ("deg", "blade pitch max"),
    "blade_pitch_travel_per_s": ("deg/s", "blade pitch travel per second"),
}


def band_energy(time, pitch, wave) -> dict[str, float]:
    """Fig. 12's propagated energy per band [m deg] from a run's pitch and wave elevation."""
    dt = float(time[1] - time[0])
    n = min(len(time), int(round(SEGMENT / dt)))
    f, s_pitch = welch(pitch - np.mean(pitch), fs=1 / dt, nperseg=n)
    _, s_wave = welch(wave - np.mean(wave), fs=1 / dt, nperseg=n)
    omega = 2 * np.pi * f
    density = np.sqrt(s_pitch * s_wave) / (2 * np.pi)     # per rad/s
    out = {}
    for name, (low, high) in BANDS.items():
        inside = (omega >= low) & (omega <= high)
        out[name] = float(trapezoid(density[inside], omega[inside])) if inside.sum() > 1 else 0.0
    return out


def run_metrics(time, pitch, rotor, beta, torque, wave, gearbox: float, t_from: float) -> dict:
    """The metrics of one run after t_from (paper units in; METRICS' units out)."""
    keep = time >= t_from
    if keep.sum() < 10:
        raise InputError(f"t_from {t_from:g} s: leaves {keep.sum()} samples of a run ending at "
                         f"{time[-1]:g} s")
    t, p, w, b = time[keep], pitch[keep], rotor[keep], beta[keep]
    power = torque[keep] * w * RPM_TO_RAD_S * gearbox / 1e3
    span = t[-1] - t[0]
    return {"pitch_std": float(np.std(p)), "pitch_max_abs": float(np.max(np.abs(p))),
            "rotor_speed_mean": float(np.mean(w)), "rotor_speed_std": float(np.std(w)),
            "power_mean": float(np.mean(power)), "blade_pitch_mean": float(np.mean(b)),
            "blade_pitch_min": float(np.min(b)), "blade_pitch_max": float(np.max(b)),
            "blade_pitch_travel_per_s": float(np.sum(np.abs(np.diff(b))) / span) if span > 0 else 0.0,
            "band_energy": band_energy(t, p, wave[keep])}


def series_metrics(series, gearbox: float, t_from: float) -> dict:
    return run_metrics(series.time, series["pitch"], series["rotor_speed"], series["blade_pitch"],
                       series["generator_torque"], series["wave_elevation"], gearbox, t_from)


def _ratios(closed: dict, open_: dict) -> dict:
    return {"pitch_std_ratio": closed["pitch_std"] / open_["pitch_std"],
            "band_energy_ratio": {k: (closed["band_energy"][k] / v if v > 0 else None)
                                  for k, v in open_["band_energy"].items()}}


def _with_ratios(runs: dict) -> dict:
    """{name: metrics} with every closed-loop run's ratios against "open loop" added."""
    return {name: {**m, **(_ratios(m, runs["open loop"]) if name != "open loop" else {})}
            for name, m in runs.items()}


def predict(params, series, laws: dict, t_from: float, heading: float) -> dict:
    """{name: metrics (+ ratios against "open loop")} of a linear model driven by the run's own
    wave and wind; `laws` {name: PitchPD or None for open loop}, "open loop" among them."""
    model = model_of(params)
    op = model.params.operating_point
    n = len(series)
    inputs = RunInputs(series.dt, series["wave_elevation"], series["wind_speed"],
                       np.full(n, op["blade_pitch"]), np.full(n, op["generator_torque"]), heading,
                       series.rate("wave_elevation"))
    gearbox = model.params.gyroscopic["gearbox_ratio"]
    out = {}
    for name, law in laws.items():
        r = simulate(model, inputs, controller=law)
        out[name] = run_metrics(r.time, r["pitch"], r["rotor_speed"], r["blade_pitch"],
                                r["generator_torque"], series["wave_elevation"], gearbox, t_from)
    return _with_ratios(out)


class _SeesOpenLoop:
    """A pitch law that sees the measured open-loop pitch plus the model's response to the law's
    own blade pitch (`disturbance` {measured name: added series}); see predict_on_open_loop."""

    def __init__(self, law, dt: float, disturbance: dict):
        self.law, self.dt, self.period, self.measured = law, dt, law.period, law.measured
        self._added = np.column_stack([disturbance[n] for n in law.measured])

    def reset(self):
        self.law.reset()

    def update(self, t, y):
        k = min(int(round(t / self.dt)), len(self._added) - 1)
        return self.law.update(t, np.asarray(y) + self._added[k])


def predict_on_open_loop(params, open_run, laws: dict, t_from: float, heading: float) -> dict:
    """What a model predicts for each pitch law when only its blade-pitch path is used: the law
    sees the measured open-loop pitch plus the model's response to the law's blade pitch (no
    waves, the operating point's wind). For a linear plant this output-disturbance form is the
    closed loop exactly, whatever drives the pitch, so the model's wave path (what its OE fit
    misses) drops out and what is left of a gap is the blade-pitch path and the plant's
    nonlinearity. `laws` as in predict."""
    model = model_of(params)
    op, offsets = model.params.operating_point, dict(zip(RESULT_NAMES, model.offsets))
    n, dt = len(open_run), open_run.dt
    inputs = RunInputs(dt, np.zeros(n), np.full(n, op["wind_speed"]), np.full(n, op["blade_pitch"]),
                       np.full(n, op["generator_torque"]), heading, np.zeros(n))
    pitch_open = open_run["pitch"] - offsets["pitch"]           # deviation from the operating point
    seen = {"pitch": pitch_open, "pitch_rate": open_run.rate("pitch")}
    gearbox = model.params.gyroscopic["gearbox_ratio"]
    wave = open_run["wave_elevation"]
    out = {}
    for name, law in laws.items():
        r = simulate(model, inputs, controller=law and _SeesOpenLoop(law, dt, seen))
        pitch = pitch_open + r["pitch"]
        rotor = open_run["rotor_speed"] + r["rotor_speed"] - offsets["rotor_speed"]
        out[name] = run_metrics(r.time, pitch, rotor, r["blade_pitch"], r["generator_torque"], wave,
                                gearbox, t_from)
    return _with_ratios(out)


@dataclass
class Verification:
    """OpenFAST's runs measured, and each model's prediction of them."""

    measured: dict                  # {run name: metrics (+ ratios)}
    predicted: dict                 # {model label: {run name: metrics (+ ratios)}}
    gains: dict                     # {run name: {"kp", "kd"}} (deg/deg, deg/(deg/s))
    window: tuple                   # (t_from, t_end) s
    sea: dict
    traces: dict = field(repr=False, default_factory=dict)  # {run: (time, pitch, blade_pitch)}
    sensitivity: dict = field(default_factory=dict)          # coefficient_sensitivity's

    def to_dict(self) -> dict:
        return {"measured": self.measured, "predicted": self.predicted, "gains": self.gains,
                "sensitivity": {"of": "the first model on OpenFAST's open loop, pitch std ratio",
                                **SENSITIVITY, "ratios": self.sensitivity},
                "window_s": list(self.window), "sea": self.sea, "metrics": METRICS,
                "bands": {k: list(v) for k, v in BANDS.items()}}

    def plot(self, path=None):
        from .verify_plot import plot_fig14

        return plot_fig14(self, path)


def verify(runs: dict, gains: dict, models: dict, t_from: float, sea: dict) -> Verification:
    """`runs` {name: Series} with "open loop" among them and the others run with `gains[name]`
    (kp, kd of PitchPD on each model's operating point); `models` {label: parameter set}."""
    if "open loop" not in runs:
        raise InputError("verify: needs an open-loop run")
    first = next(iter(models.values()))
    gearbox = model_of(first).params.gyroscopic["gearbox_ratio"]
    measured = {name: series_metrics(s, gearbox, t_from) for name, s in runs.items()}
    measured = _with_ratios(measured)
    ref = runs["open loop"]
    heading = sea.get("heading_deg", 30.0)
    predicted = {}
    for label, params in models.items():
        predicted[label] = predict(params, ref, _laws(params, runs, gains), t_from, heading)
        predicted[f"{label} on OpenFAST's open loop"] = predict_on_open_loop(
            params, ref, _laws(params, runs, gains), t_from, heading)
    traces = {name: (s.time, s["pitch"], s["blade_pitch"]) for name, s in runs.items()}
    sensitivity = coefficient_sensitivity(first, ref, runs, gains, t_from, heading)
    return Verification(measured, predicted, gains, (t_from, float(ref.span[1])), sea, traces,
                        sensitivity)


# The pitch equation's own coefficients, scaled by each factor: how far a prediction moves with
# them says how much of a gap an identification error of that size can explain (a loop near the
# model's stability edge moves most).
SENSITIVITY = {"coefficients": ("D_phi", "K_phi"), "factors": (0.8, 1.2)}


def coefficient_sensitivity(params, open_run, runs: dict, gains: dict, t_from: float,
                            heading: float) -> dict:
    """{coefficient: {factor: {run: pitch std ratio}}} of predict_on_open_loop on `params`
    with one pitch coefficient scaled."""
    base, out = model_of(params).params, {}
    for name in SENSITIVITY["coefficients"]:
        value = base.coefficient(name)
        out[name] = {}
        for factor in SENSITIVITY["factors"]:
            scaled = base.with_coefficients(**{name: value * factor})
            pred = predict_on_open_loop(scaled, open_run, _laws(scaled, runs, gains), t_from, heading)
            out[name][f"{factor:g}"] = {r: m["pitch_std_ratio"] for r, m in pred.items() if r != "open loop"}
    return out


def _laws(params, runs, gains) -> dict:
    """A fresh law per run (None for open loop) on a parameter file."""
    settings = model_of(params).params
    return {name: None if name == "open loop" else _pd_on(settings, gains[name]) for name in runs}


def _pd_on(params, gains: dict) -> PitchPD:
    """The PD of `gains` on a parameter file's operating point and actuator limits."""
    return make_law("pd", params, None, kp=gains["kp"], kd=gains["kd"])


STEP_TIMES = (2.0, 10.0, 30.0, 100.0)     # s after the step: the response read there


def step_response(result, t_step: float, step_deg: float) -> dict:
    """A collective blade-pitch step of `step_deg` at `t_step` (torque held, no waves): the
    platform pitch and rotor speed changes per degree at STEP_TIMES after it, against their
    values just before (deg/deg, rpm/deg), and the largest pitch change of either sign in the
    first 10 s (the sign of the immediate response)."""
    t = result.time
    k0 = int(np.searchsorted(t, t_step)) - 1
    pitch, rotor = result["pitch"], result["rotor_speed"]
    out = {"step_deg": step_deg, "t_step_s": t_step, "pitch_deg_per_deg": {}, "rotor_rpm_per_deg": {}}
    for after in STEP_TIMES:
        k = int(np.searchsorted(t, t_step + after))
        if k < t.size:
            out["pitch_deg_per_deg"][f"{after:g} s"] = float((pitch[k] - pitch[k0]) / step_deg)
            out["rotor_rpm_per_deg"][f"{after:g} s"] = float((rotor[k] - rotor[k0]) / step_deg)
    first = (pitch[k0:int(np.searchsorted(t, t_step + 10.0))] - pitch[k0]) / step_deg
    out["first_10_s_extremes_deg_per_deg"] = [float(first.min()), float(first.max())]
    return out


def step_inputs(inputs: RunInputs, t_step: float, step_deg: float) -> RunInputs:
    """The run's inputs with the blade pitch stepped by `step_deg` from `t_step` on."""
    beta = np.array(inputs.blade_pitch, dtype=float)
    beta[inputs.time >= t_step] += step_deg
    return RunInputs(inputs.dt, inputs.wave_elevation, inputs.wind_speed, beta, inputs.generator_torque,
                     inputs.wave_heading, inputs.wave_elevation_rate)
