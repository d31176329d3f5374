"""How far any linear model could go: the validation fit of an unconstrained causal FIR model
from the signals each equation of Eqs. (26)-(32) uses, beside the fit of that equation.

Issue 26 asks for OE fits of pitch, heave, roll >= 85 % and rotor >= 70 % on the live
experiment's validation half. A 2nd-order equation that misses a target can miss it because
of its structure (then a richer linear model reaches the target from the same signals) or
because the signals do not hold it (nonlinearity, an input not measured: then no linear
model does). The FIR model answers which: each signal's past `memory` seconds at 0.5 s
(the wave as the raw elevation, a coupling as the measured rate or position), ridge least
squares on the training window (the ridge weight chosen on its last fifth), simulated on the
validation window. numpy's solve is the whole fit: no dependency fits a ridge FIR.

Usage: identification_ceiling.py RUN [--train 200:1300] [--validate 1300:2400]
       [--summary identification.json]   (RUN: an .mcap, .out, .csv or .npz of fowt identify)
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from fowt_control.identification.data import RATE_OF, load_series, parse_window
from fowt_control.identification.equations import column_of, equation_signals, fit_percent
from fowt_sim.core.schema import DOFS

STEP = 0.5                                   # s, the FIR's tap spacing
MEMORY = {"rotor": 120.0}                    # s; every other DoF 60 s (its modes decay in < 60 s)
RIDGE = (0.0, 1e-3, 1e-2, 1e-1, 1.0)


def columns_of(dof: str) -> list[str]:
    """The measured columns of the equation's signals (own DoF excluded, constant left out)."""
    out = []
    for signal in equation_signals(dof):
        if signal.name == "wave":
            out.append("wave_elevation")
        elif signal.name in DOFS:
            col = column_of(signal.name)
            out.append(RATE_OF[col] if signal.b1 and not signal.b0 else col)
        else:
            out.append({"wind": "wind_speed"}.get(signal.name, signal.name))
    return out


def regressors(signals: list[np.ndarray], taps: int) -> np.ndarray:
    """[x(t), x(t - STEP), ..., x(t - taps STEP)] of every signal, and a constant."""
    cols = [np.concatenate([np.full(j, x[0]), x[: len(x) - j]]) for x in signals for j in range(taps + 1)]
    return np.column_stack(cols + [np.ones(len(signals[0]))])


def ridge(X: np.ndarray, y: np.ndarray, weight: float) -> np.ndarray:
    scale = np.linalg.norm(X, axis=0) + 1e-12
    A = X / scale
    return np.linalg.solve(A.T @ A + weight * np.eye(A.shape[1]), A.T @ y) / scale


def ceiling(series, dof: str, train, validate) -> tuple[float, list[str]]:
    """(validation fit %, the columns used) of the ridge FIR model of one DoF."""
    k = max(1, int(round(STEP / series.dt)))
    t = series.time[::k]
    window = slice(series.index(train[0]), series.index(train[1]))
    used = [c for c in columns_of(dof) if np.std(series[c][window]) > 0]     # (steady wind: none)
    memory = MEMORY.get(dof, 60.0)
    X = regressors([series[c][::k] for c in used], int(round(memory / STEP)))
    y = series[column_of(dof)][::k]
    tr = (t >= train[0] + memory) & (t < train[1])
    va = (t >= validate[0] + memory) & (t < validate[1])
    cut = np.flatnonzero(tr)[int(0.8 * tr.sum())]
    fit_part, check_part = tr & (np.arange(t.size) < cut), tr & (np.arange(t.size) >= cut)
    def check_fit(weight):
        return fit_percent(y[check_part], X[check_part] @ ridge(X[fit_part], y[fit_part], weight))

    best = max(RIDGE, key=check_fit)
    return fit_percent(y[va], X[va] @ ridge(X[tr], y[tr], best)), used


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run")
    parser.add_argument("--train", default="200:1300")
    parser.add_argument("--validate", default="1300:2400")
    parser.add_argument("--summary", help="fowt identify --summary JSON: its OE fits beside")
    args = parser.parse_args(argv)
    series = load_series(args.run)
    train, validate = parse_window(args.train, "--train"), parse_window(args.validate, "--validate")
    equations = json.load(open(args.summary))["equations"] if args.summary else {}
    print(f"{args.run}: train {train[0]:g}-{train[1]:g} s, validate {validate[0]:g}-{validate[1]:g} s")
    print(f"{'DoF':<6} {'equation fit %':>14} {'FIR ceiling %':>14}  memory  signals")
    for dof in DOFS:
        fit, used = ceiling(series, dof, train, validate)
        eq = equations.get(dof, {})
        own = eq.get(eq.get("chosen"), {}).get("fit_validate_percent") if eq else None
        own_text = f"{own:14.1f}" if own is not None else f"{'-':>14}"
        print(f"{dof:<6} {own_text} {fit:14.1f}  {MEMORY.get(dof, 60.0):4.0f} s  {', '.join(used)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
