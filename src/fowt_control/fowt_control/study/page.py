"""`fowt report DIR` of a study folder (runs.parquet, summary.parquet, study.json): what was
run, one figure per statistic kept (mean over seeds against the grid axis with the most
values, error bars the std over seeds, a line per controller, small multiples over the
other axes), and the summary as a table with named columns and units.

`figure_data` is the plain data the figures are drawn from (report_plot draws it); the page
is the experiment report's Page and template, so both pages look alike.
"""

from __future__ import annotations

import itertools
import json
import math
import shutil
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from fowt_msgs_py.checks import InputError
from fowt_sim.core.simulate import COLUMN_UNITS

from ..analysis.loads import LOAD_CHANNELS, lifetime_del, weibull_weights
from ..html_page import Page, render
from .page_plot import plot_statistic
from .run import ACTUATORS, stat_columns

# Condition axes of the grid in the order the x axis is chosen on a tie (seeds are
# averaged over, controllers are the lines).
AXES = ("sea state", "heading", "wind", "model")


def axis_label(axis: str, item: dict) -> str:
    """One value of an axis as the page shows it, from a grid item or a summary row."""
    if axis == "sea state":
        if item["sea_state"] is not None:
            return f"SSN {item['sea_state']}"
        return f"Hs {item['hs']:g} m, Tp {item['tp']:g} s"
    if axis == "heading":
        return f"{item['heading']:g} deg"
    if axis == "wind":
        return f"{item['wind']:g} m/s" + (f" ({item['turbulence']})" if item["turbulence"] else "")
    return item["model"]


def grid_axes(study: dict) -> dict[str, list[str]]:
    """The grid's axes and their values as the page shows them; with sea_by_wind the sea is
    the wind's (one axis of pairs: the wind's values, each sea in what_was_run)."""
    items = {"sea state": study["sea_states"], "heading": [{"heading": h} for h in study["headings"]],
             "wind": study["wind"], "model": study["models"]}
    names = [a for a in AXES if not (a == "sea state" and study.get("sea_by_wind"))]
    return {a: list(dict.fromkeys(axis_label(a, i) for i in items[a])) for a in names}


def stat_label(column: str) -> str:
    """'pitch_std' -> 'pitch std [deg]', 'blade_pitch_limit_hits' -> 'blade pitch limit hits [steps]'."""
    for actuator in ACTUATORS:
        if column.startswith(actuator + "_"):
            stat = column[len(actuator) + 1:]
            own = COLUMN_UNITS[actuator].replace("*", "·")
            unit = {"travel": own, "max_rate": f"{own}/s", "limit_hits": "steps"}[stat]
            return f"{actuator.replace('_', ' ')} {stat.replace('_', ' ')} [{unit}]"
    channel, stat = column.rsplit("_", 1)
    if stat == "DEL":
        return f"{channel} DEL [kN·m]"
    if column == "GenPwr_mean":
        return "electrical power mean [kW]"
    return f"{channel.replace('_', ' ')} {stat} [{COLUMN_UNITS[channel]}]"


SITE_MEAN_WIND = 10.0      # m/s, the site of the lifetime table (Weibull k 2): IEC class II's 8.5-10


def site_table(page, study: dict, summary: list[dict], mean_wind: float = SITE_MEAN_WIND):
    """Over a site: each controller's lifetime DEL per load channel and mean power, its
    conditions weighted by the site's Weibull wind (analysis.loads), beside the first
    controller's (the baseline). Only for a grid over wind alone (one of every other axis)."""
    axes = grid_axes(study)
    if any(len(v) > 1 for a, v in axes.items() if a != "wind") or len(axes["wind"]) < 2:
        return None
    winds = sorted({w["wind"] for w in study["wind"]})
    weights = weibull_weights(winds, mean_wind)
    columns = [(f"{name}_DEL", m) for name, m in LOAD_CHANNELS.values()] + [("GenPwr_mean", None)]
    values = {}
    for c in study["controllers"]:
        at = {r["wind"]: r for r in summary if r["controller"] == c["controller"]}
        mean = {col: [_value(at.get(w, {}).get(f"{col}_mean_over_seeds")) for w in winds]
                for col, _ in columns}
        values[c["controller"]] = [lifetime_del(mean[col], weights, m) if m
                                   else float(np.dot(weights, mean[col])) for col, m in columns]
    base = next(iter(values.values()))
    rows = [[ctrl, *(f"{v:.4g} ({v / b:.3f})" for v, b in zip(vals, base))] for ctrl, vals in values.items()]
    page.table(f"over a site: Weibull k 2, mean wind {mean_wind:g} m/s over {winds[0]:g}-{winds[-1]:g} m/s "
               "(each value, and its ratio to the first controller's)",
               ["controller", *(stat_label(col).replace(" mean", "") for col, _ in columns)], rows,
               ident="site-table")
    return {"mean_wind_m_s": mean_wind, "weights": weights.tolist(), "values": values}


def _value(v) -> float:
    return math.nan if v is None else float(v)


def figure_data(study: dict, summary: list[dict]) -> dict:
    """x axis (the one with the most values), panel axes (the others that vary), and per
    statistic: per panel, per controller, the mean and std over seeds at every x value."""
    axes = grid_axes(study)
    names = list(axes)
    x = max(names, key=lambda a: len(axes[a]))
    panel_axes = [a for a in names if a != x and len(axes[a]) > 1]
    controllers = [c["controller"] for c in study["controllers"]]
    rows = {(r["controller"], *(axis_label(a, r) for a in names)): r for r in summary}
    figures = []
    for column in stat_columns(study):
        panels = []
        for combo in itertools.product(*(axes[a] for a in panel_axes)):
            fixed = dict(zip(panel_axes, combo))
            lines = []
            for ctrl in controllers:
                at = [rows.get((ctrl, *({**fixed, x: v}.get(a, axes[a][0]) for a in names)), {})
                      for v in axes[x]]
                lines.append({"controller": ctrl,
                              "mean": [_value(r.get(f"{column}_mean_over_seeds")) for r in at],
                              "std": [_value(r.get(f"{column}_std_over_seeds")) for r in at]})
            panels.append({"title": ", ".join(f"{a} {v}" for a, v in fixed.items()), "lines": lines})
        figures.append({"column": column, "label": stat_label(column), "panels": panels})
    return {"x_axis": x, "x_values": axes[x], "panel_axes": panel_axes, "figures": figures}


def what_was_run(study: dict, runs: list[dict]) -> list[tuple[str, str]]:
    axes = grid_axes(study)
    failed = [r for r in runs if r["error"] is not None]
    expected = math.prod(len(v) for v in axes.values()) * len(study["controllers"]) * len(study["seeds"])
    ctrl = [c["controller"] + (f" ({c['law']}" + "".join(f", {k} {v:g}" for k, v in c["gains"].items())
                               + ")") for c in study["controllers"]]
    facts = [("study", f"{study['name']}: {study['duration']:g} s runs, dt {study['dt']:g} s, the first "
                       f"{study['transient']:g} s left out of the statistics, actuator limits "
                       f"{'on' if study['limits'] else 'off'}")]
    facts += [(a, ", ".join(v)) for a, v in axes.items()]
    if study.get("sea_by_wind"):
        facts.append(("sea by wind", ", ".join(f"{axis_label('wind', w)}: {axis_label('sea state', sea)}"
                                               for sea, w in zip(study["sea_by_wind"], study["wind"]))))
    facts += [("controllers", ", ".join(ctrl)), ("seeds", ", ".join(str(s) for s in study["seeds"])),
              ("runs", f"{len(runs)} of {expected}" + ("" if len(runs) == expected else
                                                      " (incomplete: run fowt study again to resume)")),
              ("failed runs", f"{len(failed)}" + (f" (first: run {failed[0]['run_id']}, {failed[0]['error']})"
                                                  if failed else ""))]
    return facts


def summary_table(page, study: dict, summary: list[dict]):
    axes = [a for a, v in grid_axes(study).items() if len(v) > 1] or ["sea state"]
    stats = stat_columns(study)
    columns = ["controller", *axes, "runs", "failed runs"]
    columns += [f"{stat_label(c)} {w}" for c in stats for w in ("mean", "std over seeds")]
    rows = [[r["controller"], *(axis_label(a, r) for a in axes), r["runs"], r["failed_runs"],
             *(r[f"{c}_{w}_over_seeds"] for c in stats for w in ("mean", "std"))] for r in summary]
    page.table("summary per condition: mean and std over seeds", columns, rows, ident="summary-table")


def read_study(folder: Path):
    marker = folder / "study.json"
    try:
        study = json.loads(marker.read_text())["study"]
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(f"{marker}: not readable as a fowt study's study.json ({exc})") from None
    return (study, pq.read_table(folder / "runs.parquet").to_pylist(),
            pq.read_table(folder / "summary.parquet").to_pylist())


def build_study_report(folder: Path, out: Path | None = None) -> dict:
    started = time.perf_counter()
    study, runs, summary = read_study(folder)
    out = Path(out) if out else folder / "report.html"
    files_dir = out.parent / f"{out.stem}_files"
    shutil.rmtree(files_dir, ignore_errors=True)       # a rebuilt page keeps no stale figure
    files_dir.mkdir(parents=True)
    page = Page(f"FOWT study report: {study['name']}", files_dir)
    page.section("summary", "What was run")
    data = figure_data(study, summary)
    page.section("figures", "Statistics against the grid",
                 f"Mean over seeds against {data['x_axis']}, error bars one std over seeds, a line per "
                 "controller" + (f"; a panel per {' and '.join(data['panel_axes'])}." if data["panel_axes"]
                                 else "."))
    for fig in data["figures"]:
        path = files_dir / f"{fig['column']}.png"
        plot_statistic(fig, data["x_axis"], data["x_values"], path)
        page.figure(path, f"{fig['label']} against {data['x_axis']}")
    page.section("table", "Summary table")
    summary_table(page, study, summary)
    if any(k.endswith("_DEL_mean_over_seeds") for k in (summary[0] if summary else {})):
        page.section("site", "Over a site: lifetime loads and mean power",
                     "Damage-equivalent loads combined over the site's time at each wind (Palmgren-"
                     "Miner, the Wöhler exponent of each channel) and the mean electrical power, "
                     "both weighted by the bins' share of a Weibull wind, normalized over the grid.")
        site_table(page, study, summary)
    figures, tables = page.numbered()
    out.write_text(render(page, facts=what_was_run(study, runs), passed=0, checked=0))
    size = out.stat().st_size + sum(p.stat().st_size for p in files_dir.rglob("*") if p.is_file())
    return {"report": str(out), "files": str(files_dir), "figures": figures, "tables": tables,
            "runs": len(runs), "failed_runs": sum(r["error"] is not None for r in runs),
            "size_bytes": size, "build_s": round(time.perf_counter() - started, 2)}
