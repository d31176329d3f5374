"""Tables, JSON, plots and the parameter file of an IdentificationResult."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.signal import welch

from fowt_sim.core.params import paper_coefficients, save_params
from fowt_sim.core.schema import DOF_UNITS, DOFS, TERMS

from ..figures import draw


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.4g}"


def coefficient_table(res) -> str:
    """Eqs. (26)-(35) coefficient by coefficient: paper (33-35) / prior / ARX / OE."""
    methods = list(res.methods)
    head = f"{'DoF':<6} {'term':<14} {'paper':>9} {'prior':>9} " + " ".join(
        f"{m.upper():>9}" for m in methods) + "  note"
    rows = [head]
    printed = paper_coefficients()
    for dof in res.chosen:
        for term in TERMS[dof]:
            name = term.name
            vals = [res.equations[m][dof].model.coefficients[name] for m in methods]
            paper = printed.get(dof, {}).get(name)
            prior = res.prior.coefficients[dof][name]
            eq = res.equations[methods[-1]][dof]
            note = "kept: " + eq.kept[name] if name in eq.kept else (
                "" if name in eq.identified else ("dropped (0)" if prior == 0 else "prior"))
            if not any(vals) and prior == 0 and paper is None:
                continue
            rows.append(f"{dof:<6} {name:<14} {_fmt(paper):>9} {_fmt(prior):>9} "
                        + " ".join(f"{_fmt(v):>9}" for v in vals) + f"  {note}")
        for key in ("wave_window", "wave_lag"):
            vals = [getattr(res.equations[m][dof].model, key) for m in methods]
            rows.append(f"{dof:<6} {key + ' [s]':<15}{'-':>9} "
                        f"{_fmt(getattr(res.prior, key)[dof]):>9} "
                        + " ".join(f"{_fmt(v):>9}" for v in vals))
    return "\n".join(rows)


def fit_table(res) -> str:
    """Validation fit % and RMSE per DoF: each equation simulated alone (measured couplings)
    and the whole coupled model (fowt_sim.core.simulate) with the identified file."""
    methods = list(res.methods)
    head = f"{'DoF':<6} {'unit':<4} " + " ".join(
        f"{m.upper() + ' fit%':>9} {m.upper() + ' RMSE':>9}" for m in methods)
    if res.coupled:
        head += "  " + " ".join(f"{'coupled ' + m.upper():>12}" for m in methods)
    head += "  chosen"
    rows = [head]
    for dof in res.chosen:
        r = [res.equations[m][dof] for m in methods]
        line = f"{dof:<6} {DOF_UNITS[dof]:<4} " + " ".join(
            f"{e.fit_validate:9.1f} {e.rmse_validate:9.4g}" for e in r)
        if res.coupled:
            key = "rotor_speed" if dof == "rotor" else dof
            line += "  " + " ".join(f"{res.coupled[m].fits[key].fit:12.1f}" for m in methods)
        line += f"  {res.chosen[dof].method}"
        rows.append(line)
    rows.append(f"validation window {res.validate[0]:g}-{res.validate[1]:g} s; equations simulated "
                "from the measured state (not one-step prediction)")
    return "\n".join(rows)


def recorded_sea(series) -> dict:
    """What the run's sea and wind were, estimated from the record (not a sea-state preset):
    Hs = 4 std of the elevation, the peak period of its Welch PSD (200 s segments), the mean
    wind."""
    eta = series["wave_elevation"] - np.mean(series["wave_elevation"])
    fr, psd = welch(eta, fs=1 / series.dt, nperseg=min(len(eta), int(round(200 / series.dt))))
    return {"hs_m": float(4 * np.std(eta)), "peak_period_s": float(1 / fr[1:][np.argmax(psd[1:])]),
            "mean_wind_m_s": float(np.mean(series["wind_speed"]))}


def result_dict(res) -> dict:
    out = {
        "source": res.series.source, "train": list(res.train), "validate": list(res.validate),
        "prior": res.prior.source or res.prior.name, "wave_heading_deg": res.heading,
        "recorded_sea": recorded_sea(res.series),
        "methods": list(res.methods), "timings_s": {k: round(v, 4) for k, v in res.timings.items()},
        "notes": res.notes, "equations": {},
    }
    for dof, chosen in res.chosen.items():
        entry = {"chosen": chosen.method, "unit": DOF_UNITS[dof]}
        for m in res.methods:
            e = res.equations[m][dof]
            entry[m] = {
                "method": e.method, "fit_validate_percent": round(e.fit_validate, 3),
                "rmse_validate": round(e.rmse_validate, 6), "fit_train_percent": round(e.fit_train, 3),
                "coefficients": {k: float(v) for k, v in e.model.coefficients.items()},
                "wave_lag_s": e.model.wave_lag, "wave_window_s": e.model.wave_window,
                "offset_c": e.model.const, "ts_s": e.ts,
                "identified": e.identified, "kept": e.kept, "notes": e.notes,
                "time_s": round(e.time_s, 4),
            }
        out["equations"][dof] = entry
    if res.coupled:
        out["coupled_validation"] = {m: v.to_dict()["fits"] for m, v in res.coupled.items()}
    return out


def validation_block(res) -> dict:
    """The `validation:` block of the written file: provenance and the fits it was judged by."""
    block = {
        "source": str(res.series.source), "train_s": [float(x) for x in res.train],
        "validate_s": [float(x) for x in res.validate], "methods": list(res.methods),
        "chosen": {d: r.method for d, r in res.chosen.items()},
        "equation_fit_percent": {
            m: {d: round(float(e.fit_validate), 2) for d, e in res.equations[m].items()}
            for m in res.methods},
    }
    if res.coupled:
        block["coupled_fit_percent"] = {
            m: {k: round(float(v.fit), 2) for k, v in res.coupled[m].fits.items()}
            for m in res.coupled}
    return block


def save_identified(res, path, header: str = "") -> None:
    params = res.final.copy()
    params.validation = validation_block(res)
    if not params.provenance or params.provenance == res.prior.provenance:
        params.provenance = (f"identified by fowt identify ({'+'.join(res.methods)}) from "
                             f"{Path(str(res.series.source)).name}, train {res.train[0]:g}-"
                             f"{res.train[1]:g} s; unidentified values from "
                             f"{Path(res.prior.source).name if res.prior.source else 'the prior'}")
    if params.name == res.prior.name:
        params.name = (f"{res.prior.name.split(' (')[0]}, identified ({res.final_method_label()}) "
                       f"from {Path(str(res.series.source)).name}")
    lines = [header] if header else []
    lines += [f"Identified from {res.series.source}", f"train {res.train[0]:g}-{res.train[1]:g} s, "
              f"validate {res.validate[0]:g}-{res.validate[1]:g} s, methods {', '.join(res.methods)}",
              "", "Validation fit % (each equation simulated with measured couplings):"]
    lines += fit_table(res).splitlines()
    save_params(params, path, "\n".join(lines))


def plot_result(res, directory, coupled: bool = True) -> list[str]:
    """Figs. 6-8-style overlays of each equation on the validation window (run vs ARX vs OE),
    and (`coupled`) the coupled-model overlays and PSDs of the final file; drawn side by side
    (fowt_control.figures)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    groups = {"fig6_rotor": ("rotor",), "fig7_translational": ("surge", "sway", "heave"),
              "fig8_rotational": ("roll", "pitch", "yaw")}
    drawn = {directory / f"{fname}.png": [d for d in dofs if d in res.chosen]
             for fname, dofs in groups.items()}
    drawn = {path: dofs for path, dofs in drawn.items() if dofs}
    draw([lambda path=path, dofs=dofs: _plot_equations(res, dofs, path) for path, dofs in drawn.items()])
    paths = [str(p) for p in drawn]
    if coupled and res.coupled and "final" in res.coupled:
        paths += res.coupled["final"].plot(directory, prefix="coupled")
    return paths


def _plot_equations(res, dofs, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v0, _ = res.validate
    styles = {"arx": ("--", "tab:orange"), "oe": ("-.", "tab:green")}
    fig, axes = plt.subplots(len(dofs), 1, figsize=(10, 2.7 * len(dofs)), sharex=True, squeeze=False)
    for ax, dof in zip(axes[:, 0], dofs):
        first = res.equations[res.methods[0]][dof]
        t = v0 + res.series.dt * np.arange(len(first.y_validate))
        ax.plot(t, first.y_validate, color="tab:blue", lw=1.0, label="run")
        for m in res.methods:
            e = res.equations[m][dof]
            ls, color = styles[m]
            ax.plot(t, e.y_hat_validate, ls, color=color, lw=1.0,
                    label=f"{m.upper()} (fit {e.fit_validate:.1f}%, RMSE {e.rmse_validate:.3g})")
        unit = DOF_UNITS[dof]
        ax.set_ylabel(f"{'rotor speed' if dof == 'rotor' else dof} [{unit}]")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle("validation: run vs identified equations (simulation, measured couplings)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


__all__ = ["coefficient_table", "fit_table", "result_dict", "save_identified", "plot_result", "DOFS"]
