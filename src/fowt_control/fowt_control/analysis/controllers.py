"""Controllers side by side on the same disturbances (issue 13): open loop, the paper's pitch PD,
ROSCO and ROSCO + PD, on several seeds of one sea state and turbulent wind.

Per run (after `t_from`): platform pitch and roll std (deg), rotor speed std and max (rpm),
blade pitch travel (sum of |changes|, deg) and largest rate (deg/s), generator power mean and
std (MW, torque times generator speed on the high-speed shaft, no losses). The table gives the
mean over the seeds and the spread (std over seeds) of each. `fowt analyze controllers --out
RUN_DIR` writes it as RUN_DIR/controllers.json, which `fowt report RUN_DIR` shows.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from fowt_msgs_py.checks import InputError
from fowt_msgs_py.units import RPM_TO_RAD_S
from fowt_sim.core.io_tables import sample_step
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.simulate import simulate

from ..laws import hub_wind

# The laws (of laws.LAWS) the comparison runs, with their labels in the table.
LABELS = {"off": "open loop", "pd": "paper PD (Eq. 36)", "rosco": "ROSCO", "rosco+pd": "ROSCO + PD"}
CONTROLLERS = tuple(LABELS)
TABLE_FILE = "controllers.json"
METRICS = {  # name -> (unit, label)
    "pitch_std": ("deg", "platform pitch std"),
    "roll_std": ("deg", "platform roll std"),
    "rotor_speed_std": ("rpm", "rotor speed std"),
    "rotor_speed_max": ("rpm", "rotor speed max"),
    "blade_pitch_travel": ("deg", "blade pitch travel"),
    "blade_pitch_rate_max": ("deg/s", "blade pitch rate max"),
    "power_mean": ("MW", "generator power mean"),
    "power_std": ("MW", "generator power std"),
}


def run_metrics(result, t_from: float, gearbox: float) -> dict[str, float]:
    keep = result.time >= t_from
    dt = sample_step(result.time)
    beta = result["blade_pitch"][keep]
    power = result["generator_torque"][keep] * result["rotor_speed"][keep] * RPM_TO_RAD_S * gearbox / 1e3
    return {"pitch_std": float(np.std(result["pitch"][keep])),
            "roll_std": float(np.std(result["roll"][keep])),
            "rotor_speed_std": float(np.std(result["rotor_speed"][keep])),
            "rotor_speed_max": float(np.max(result["rotor_speed"][keep])),
            "blade_pitch_travel": float(np.sum(np.abs(np.diff(beta)))),
            "blade_pitch_rate_max": float(np.max(np.abs(np.diff(beta))) / dt),
            "power_mean": float(np.mean(power)), "power_std": float(np.std(power))}


def compare_controllers(params, make_law, config: ScenarioConfig, seeds, dt: float,
                        t_from: float = 0.0, controllers=CONTROLLERS, progress=None) -> dict:
    """{controller: {metric: {"mean", "spread", "runs": [per seed]}}}. `make_law(name, wind)`
    gives the law of a controller name (None: open loop); `wind` is the run's hub wind (t -> m/s).
    `progress(done, note)`: called after each run (seed x controller)."""
    gearbox = params.gyroscopic["gearbox_ratio"]
    runs = {name: [] for name in controllers}
    n_steps = int(round(config.duration / dt))
    for seed in seeds:
        inputs = Scenario(replace(config, seed=seed), params).inputs(n_steps, dt)
        for name in controllers:
            law = make_law(name, hub_wind(inputs.wind_speed, dt))
            try:
                result = simulate(params, inputs, controller=law)
            finally:
                getattr(law, "close", lambda: None)()
            runs[name].append(run_metrics(result, t_from, gearbox))
            if progress is not None:
                progress(sum(map(len, runs.values())), f"seed {seed} {name} done")
    return {name: {m: {"mean": float(np.mean([r[m] for r in rows])),
                       "spread": float(np.std([r[m] for r in rows])),
                       "runs": [r[m] for r in rows]} for m in METRICS}
            for name, rows in runs.items()}


def cell(entry: dict, digits: int = 3) -> str:
    """A metric of one controller: 'mean ± spread'."""
    return f"{entry['mean']:.{digits}g} ± {entry['spread']:.2g}"


def markdown(table: dict) -> list[str]:
    """The table as markdown lines: a row per metric, a column per controller (mean +/- spread)."""
    names = list(table)
    lines = ["| metric | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for metric, (unit, label) in METRICS.items():
        lines.append(f"| {label} [{unit}] | " + " | ".join(cell(table[n][metric]) for n in names) + " |")
    return lines


def describe(data: dict) -> str:
    """What a comparison (the command's JSON) ran, in one line."""
    sea = data["sea"]
    return (f"Hs {sea['hs']:g} m, Tp {sea['tp']:g} s, wind {data['wind']:g} m/s class {data['turbulence']}, "
            f"{data['duration_s']:g} s from {data['t_from_s']:g} s, seeds "
            f"{','.join(map(str, data['seeds']))} (mean ± std over seeds)")


def save(data: dict, run_dir) -> Path:
    path = Path(run_dir) / TABLE_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1))
    return path


def load(path) -> dict:
    """A comparison `save` wrote; InputError naming the file and what is wrong with it."""
    try:
        data = json.loads(Path(path).read_text())
        describe(data)
        for metrics in data["controllers"].values():
            for metric in METRICS:
                float(metrics[metric]["mean"]), float(metrics[metric]["spread"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise InputError(f"{path}: not a comparison of fowt analyze controllers "
                         f"({type(exc).__name__}: {exc})") from None
    return data
