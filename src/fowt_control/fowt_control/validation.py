"""Validate a parameter file against a run (OpenFAST `.out`, CSV, NPZ or MCAP).

The whole coupled model (fowt_sim.core.simulate, limits off) is driven by the run's own inputs,
wave elevation (projected, averaged and lagged as the file says), wind, blade pitch and generator
torque, from the run's measured state at the start, and every DoF and the rotor speed are
compared with the run: fit % = 100 (1 - ||y - y_hat|| / ||y - mean(y)||), RMSE, the ratio of
standard deviations, and Welch PSDs. ROS-free.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.signal import welch

from fowt_sim.core.effective_wave import effective_waves
from fowt_sim.core.model import LinearModel, model_of
from fowt_sim.core.params import ModelParams, load_model
from fowt_sim.core.schema import DOF_COLUMNS, DOFS, STATE_NAMES, units_of
from fowt_sim.core.simulate import RunInputs, simulate

from .figures import draw
from .identification.data import DataError, Series, load_series, resolve_heading

SIGNALS = DOF_COLUMNS
UNITS = units_of(SIGNALS)


@dataclass
class SignalFit:
    fit: float            # %
    rmse: float           # signal unit
    std_ratio: float      # std(model) / std(run)
    unit: str
    fit_fluctuation: float = float("nan")   # %, both series with their means removed


@dataclass
class ValidationResult:
    """Model vs run on [t_from, t_to): per-signal fits, the two series, PSDs."""

    params_name: str
    source: str
    t_from: float
    t_to: float
    time: np.ndarray
    measured: dict[str, np.ndarray]
    simulated: dict[str, np.ndarray]
    fits: dict[str, SignalFit]
    psd: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=dict)
    sim_time_s: float = 0.0

    def table(self) -> str:
        rows = [f"{'signal':<12} {'fit %':>7} {'fit-mean %':>10} {'RMSE':>9} {'unit':<5} "
                f"{'std ratio':>9}"]
        for name, f in self.fits.items():
            rows.append(f"{name:<12} {f.fit:7.1f} {f.fit_fluctuation:10.1f} {f.rmse:9.4f} {f.unit:<5} "
                        f"{f.std_ratio:9.3f}")
        rows.append("fit-mean: the fit of the fluctuations (both means removed), for a model whose "
                    "operating point is not the run's mean")
        return "\n".join(rows)

    def to_dict(self) -> dict:
        return {"params": self.params_name, "source": self.source, "from": self.t_from,
                "to": self.t_to, "simulation_time_s": self.sim_time_s,
                "fits": {k: {"fit_percent": round(v.fit, 3), "rmse": round(v.rmse, 6),
                             "fit_fluctuation_percent": round(v.fit_fluctuation, 3),
                             "std_ratio": round(v.std_ratio, 4), "unit": v.unit}
                         for k, v in self.fits.items()}}

    def plot(self, directory, prefix: str = "validation") -> list[str]:
        """Overlays like the paper's Figs. 6-8 and a PSD comparison, drawn side by side
        (fowt_control.figures); returns the PNG paths."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        groups = {"rotor": ("rotor_speed",), "translational": ("surge", "sway", "heave"),
                  "rotational": ("roll", "pitch", "yaw")}
        paths = [directory / f"{prefix}_{group}.png" for group in groups] + [directory / f"{prefix}_psd.png"]
        draw([lambda names=names, path=path: self._plot_overlay(names, path)
              for names, path in zip(groups.values(), paths)] + [lambda: self._plot_psd(paths[-1])])
        return [str(p) for p in paths]

    def _plot_overlay(self, names, path) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(len(names), 1, figsize=(10, 2.6 * len(names)), sharex=True,
                                 squeeze=False)
        for ax, name in zip(axes[:, 0], names):
            f = self.fits[name]
            ax.plot(self.time, self.measured[name], color="tab:blue", lw=1.0, label="run")
            ax.plot(self.time, self.simulated[name], "--", color="tab:orange", lw=1.0,
                    label=f"model (fit {f.fit:.1f}%, RMSE {f.rmse:.3g} {f.unit})")
            ax.set_ylabel(f"{name} [{f.unit}]")
            ax.legend(loc="upper right", fontsize=8)
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(f"{self.params_name} vs {Path(self.source).name}")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    def _plot_psd(self, path) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(4, 2, figsize=(11, 10), squeeze=False)
        for ax, name in zip(axes.flat, SIGNALS):
            fr, p_run, p_model = self.psd[name]
            ax.semilogy(fr, p_run, color="tab:blue", label="run")
            ax.semilogy(fr, p_model, "--", color="tab:orange", label="model")
            ax.set_xlim(0, 0.3)
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel(f"{name} PSD [{self.fits[name].unit}²/Hz]")
            ax.grid(alpha=0.3)
        axes.flat[0].legend()
        axes.flat[-1].axis("off")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)


def run_inputs(series: Series, i0: int, i1: int, heading: float) -> RunInputs:
    return RunInputs(series.dt, series["wave_elevation"][i0:i1], series["wind_speed"][i0:i1],
                     series["blade_pitch"][i0:i1], series["generator_torque"][i0:i1], heading,
                     series.rate("wave_elevation")[i0:i1])


def initial_state(model: LinearModel, series: Series, i: int, heading: float) -> np.ndarray:
    """Deviation state at sample i from the measured positions and rates: s_q = q_dot - b1 u."""
    params = model.params
    op = params.operating_point
    lag_waves = effective_waves(series["wave_elevation"][: i + 1], heading, params.wave_lag,
                                series.dt, params.wave_window)[-1]
    u = np.concatenate([lag_waves, [series["wind_speed"][i] - op["wind_speed"],
                                    series["blade_pitch"][i] - op["blade_pitch"],
                                    series["generator_torque"][i] - op["generator_torque"]]])
    y = np.empty(len(STATE_NAMES))
    for k, dof in enumerate(DOFS):
        col = "rotor_speed" if dof == "rotor" else dof
        y[2 * k] = series.rate(col)[i]
        y[2 * k + 1] = series[col][i]
    x = y - model.offsets
    x[0::2] -= (model.D @ u)[0::2]
    return x


def validate(params, source, t_from: float = 200.0, t_to: float | None = None,
             warmup: float = 20.0, heading: float | None = None) -> ValidationResult:
    """Drive the full model with the run's inputs and compare on [t_from, t_to) (s).

    The simulation starts `warmup` s before t_from (when the data reach back so far) from the
    measured state there, so the wave delay line is filled before the comparison starts.
    """
    model = model_of(params) if isinstance(params, (ModelParams, LinearModel)) else load_model(params)
    params = model.params
    series = load_series(source)
    lo, hi = series.span
    if not lo - 1e-9 <= t_from < hi:
        raise DataError(f"--from {t_from:g} s is outside the data ({lo:g} to {hi:g} s, {series.source})")
    t_to = hi if t_to is None else t_to
    series.check_window((t_from, t_to), "--from/--to")
    heading = resolve_heading(heading, series, params)
    i_start = series.index(max(lo, t_from - warmup))
    i0, i1 = series.index(t_from), series.index(t_to)
    t0 = time.perf_counter()
    x0 = initial_state(model, series, i_start, heading)
    result = simulate(model, run_inputs(series, i_start, i1, heading), apply_limits=False, x0=x0)
    sim_time = time.perf_counter() - t0
    k0 = i0 - i_start
    measured, simulated, fits, psd = {}, {}, {}, {}
    fs = 1.0 / series.dt
    nper = min(i1 - i0, int(round(200.0 * fs)))
    for name in SIGNALS:
        y = series[name][i0:i1]
        y_hat = np.asarray(result[name])[k0:]
        measured[name], simulated[name] = y, y_hat
        den = np.linalg.norm(y - y.mean())
        fit = 100.0 * (1.0 - np.linalg.norm(y - y_hat) / den) if den > 0 else float("nan")
        std_ratio = float(np.std(y_hat) / np.std(y)) if np.std(y) > 0 else float("nan")
        dev = np.linalg.norm((y - y.mean()) - (y_hat - y_hat.mean()))
        fit_dev = 100.0 * (1.0 - dev / den) if den > 0 else float("nan")
        fits[name] = SignalFit(float(fit), float(np.sqrt(np.mean((y - y_hat) ** 2))), std_ratio,
                               UNITS[name], float(fit_dev))
        fr, p_run = welch(y - y.mean(), fs=fs, nperseg=nper)
        _, p_model = welch(y_hat - y_hat.mean(), fs=fs, nperseg=nper)
        psd[name] = (fr, p_run, p_model)
    name = params.name or Path(params.source or "params").name
    return ValidationResult(name, series.source, float(series.time[i0]), float(t_to),
                            series.time[i0:i1], measured, simulated, fits, psd, sim_time)
