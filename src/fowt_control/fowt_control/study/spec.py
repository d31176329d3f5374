"""The study file: schema, validation (one line naming the key), grid expansion.

A study is a YAML mapping; every axis is a list and the runs are their product
(plant x model x sea state x heading x wind x controller x seed, seeds innermost so the runs
of one condition are neighbours; `plants: [linear, openfast]` runs the grid on the paper's
model and on OpenFAST itself, `openfast: {deck, sea}` says how). The validated study is a
plain dict (JSON types only): it is what a worker receives, and its fingerprint ties an
output folder to it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from pathlib import Path

from fowt_msgs_py.checks import InputError, check_number
from fowt_sim.core.openfast.deck import DEFAULT_DECK, DeckError, check_step, deck_dt, find_fst
from fowt_sim.core.openfast.options import SEAS
from fowt_sim.core.params import ParameterError, load_params, params_path
from fowt_sim.core.scenario import RANGES, TURBULENCE
from fowt_sim.core.simulate import DOF_COLUMNS
from fowt_sim.core.yaml_file import read_yaml

from ..laws import laws_for, make_law

# Every run steps its law at dt; a DISCON library (rosco, rosco+pd) is told dt as its period.
LAWS = laws_for("period")
DISCON_LAWS = ("rosco", "rosco+pd")
STATISTICS = ("mean", "std", "min", "max")
MAX_STEPS = 20_000_000          # per run, as `fowt simulate`
KEYS = ("name", "duration", "dt", "transient", "sea_states", "sea_by_wind", "headings", "wind", "seeds",
        "controllers", "models", "plants", "openfast", "channels", "statistics", "limits", "runs_per_task",
        "checkpoints", "keep")
PLANTS = ("linear", "openfast")
KEEP = ("recordings",)      # what a run leaves beside the rows (run._kept_as)
# Keys that say how the runs go or what they leave, not what their rows hold: not fingerprinted.
UNFINGERPRINTED = ("runs_per_task", "keep", "recordings_dir")


class StudyError(InputError):
    """A refused study file: the message names the file and the key."""


def _number(value, key, low, high, low_open=False, unit=""):
    return check_number(key, value, low, high, low_open=low_open, unit=unit, error=StudyError)


def _scenario_value(value, key, name):
    low, high, unit = RANGES[name]
    return _number(value, key, low, high, unit=unit)


def _integer(value, key, low, high):
    return check_number(key, value, low, high, integer=True, error=StudyError)


def _items(data, key, default):
    value = data.get(key, default)
    if not isinstance(value, list) or not value:
        raise StudyError(f"{key}: must be a non-empty list, got {value!r}")
    return value


def _each(data, key, default, parse) -> list:
    """parse(item, 'key[i]') of every item of the list under key."""
    return [parse(item, f"{key}[{i}]") for i, item in enumerate(_items(data, key, default))]


def _mapping(item, key, allowed):
    if not isinstance(item, dict):
        raise StudyError(f"{key}: must be a mapping, got {item!r}")
    for name in item:
        if name not in allowed:
            raise StudyError(f"{key}.{name}: unknown key (allowed: {', '.join(allowed)})")
    return item


def _sea_state(item, key):
    if not isinstance(item, dict):
        return {"sea_state": _integer(item, key, 0, 9), "hs": None, "tp": None, "gamma": None}
    _mapping(item, key, ("hs", "tp", "gamma"))
    for name in ("hs", "tp"):
        if name not in item:
            raise StudyError(f"{key}.{name}: missing (give a preset 0-9 or both hs and tp)")
    gamma = item.get("gamma")
    return {"sea_state": None, "hs": _scenario_value(item["hs"], f"{key}.hs", "hs"),
            "tp": _scenario_value(item["tp"], f"{key}.tp", "tp"),
            "gamma": None if gamma is None else _scenario_value(gamma, f"{key}.gamma", "gamma")}


def _wind(item, key):
    item = {"mean": item} if not isinstance(item, dict) else _mapping(item, key, ("mean", "turbulence"))
    turbulence = item.get("turbulence")
    if turbulence is not None and turbulence not in TURBULENCE:
        raise StudyError(f"{key}.turbulence: {turbulence!r} is not one of {', '.join(TURBULENCE)} "
                         "(IEC class) or null")
    return {"wind": _scenario_value(item.get("mean", 14.0), f"{key}.mean", "wind"), "turbulence": turbulence}


def _sea_by_wind(data, winds) -> list | None:
    """A design-load-case table: each wind speed's own sea (IEC 61400-3's normal sea state for
    that wind), given as a mapping mean wind [m/s] -> preset or {hs, tp[, gamma]}; every wind
    of the grid must have one. None when the study uses the sea_states axis instead."""
    table = data.get("sea_by_wind")
    if table is None:
        return None
    if "sea_states" in data:
        raise StudyError("sea_by_wind: give it or sea_states, not both")
    if not isinstance(table, dict) or not table:
        raise StudyError(f"sea_by_wind: must be a mapping of wind speed [m/s] to a sea, got {table!r}")
    seas = {}
    for speed, sea in table.items():
        key = f"sea_by_wind.{speed}"
        seas[_scenario_value(speed, f"{key} (the wind speed)", "wind")] = _sea_state(sea, key)
    for i, w in enumerate(winds):
        if w["wind"] not in seas:
            raise StudyError(f"sea_by_wind: no sea for wind[{i}] = {w['wind']:g} m/s (the table has "
                             f"{', '.join(f'{v:g}' for v in sorted(seas))})")
    return [seas[w["wind"]] for w in winds]


def _seas(data, winds) -> dict:
    """The sea axis, or the sea of each wind (only then a key of its own: the fingerprint of a
    study without one stays what it was)."""
    paired = _sea_by_wind(data, winds)
    if paired is None:
        return {"sea_states": _each(data, "sea_states", [6], _sea_state)}
    return {"sea_states": [], "sea_by_wind": paired}


def _controller(item, key, params, dt):
    """A controller of the grid: a label, a law, its gains; for the DISCON laws the library and
    its input file (default: the rosco wheel's ROSCO and the bundled NREL-5MW DISCON.IN),
    loaded here once, so a library that does not load stops the study before any run."""
    if not isinstance(item, dict):
        raise StudyError(f"{key}: must be a mapping (name, law, gains), got {item!r}")
    name = item.get("name")
    if not isinstance(name, str) or not name:
        raise StudyError(f"{key}.name: missing (a label for the controller)")
    law = item.get("law", name)
    law = "off" if law is False else law        # YAML 1.1 reads a bare off as false
    if law not in LAWS:
        raise StudyError(f"{key}.law: {law!r} is not one of {', '.join(LAWS)}")
    discon = [item.get("library"), item.get("infile")]
    for field, value in zip(("library", "infile"), discon):
        if value is not None and (law not in DISCON_LAWS or not isinstance(value, str)):
            raise StudyError(f"{key}.{field}: a file name for the laws {', '.join(DISCON_LAWS)} only")
    gains = {k: v for k, v in item.items() if k not in ("name", "law", "library", "infile")}
    try:
        base = make_law(law, params, dt if law in DISCON_LAWS else None, dt, discon=tuple(discon))
    except InputError as exc:
        raise StudyError(f"{key}: {str(exc).splitlines()[0]}") from None
    base = getattr(base, "pd", None) if law in DISCON_LAWS else base
    numeric = ("float", "float | None")
    allowed = ([] if base is None or not dataclasses.is_dataclass(base)
               else sorted(f.name for f in dataclasses.fields(base) if f.type in numeric))
    for gain, value in gains.items():
        if gain not in allowed:
            raise StudyError(f"{key}.{gain}: not a gain of {law} (one of {', '.join(allowed) or 'none'})")
        _number(value, f"{key}.{gain}", -1e6, 1e6, low_open=False)
    entry = {"controller": name, "law": law, "gains": {k: float(v) for k, v in sorted(gains.items())}}
    return {**entry, "discon": discon} if law in DISCON_LAWS else entry


def _model(item, key, folder: Path):
    if item is not None and not isinstance(item, str):
        raise StudyError(f"{key}: {item!r} is not a parameter file name or path (or null: bundled)")
    local = folder / item if item is not None else None
    path = local if local is not None and local.exists() else params_path(item)
    try:
        params = load_params(path)
    except ParameterError as exc:
        raise StudyError(f"{key}: {str(exc).splitlines()[0]}") from None
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    return {"model": item or "bundled", "model_path": str(Path(path).resolve()), "model_sha": digest}, params


def _subset(data, key, allowed, default):
    values = _items(data, key, list(default))
    for i, v in enumerate(values):
        if v not in allowed:
            raise StudyError(f"{key}[{i}]: {v!r} is not one of {', '.join(allowed)}")
    return list(dict.fromkeys(values))


def _seeds(value):
    if isinstance(value, int) and not isinstance(value, bool):
        return list(range(_integer(value, "seeds", 1, 1_000_000)))
    if not isinstance(value, list) or not value:
        raise StudyError(f"seeds: {value!r} is not a count or a non-empty list of seeds")
    return [_integer(s, f"seeds[{i}]", 0, 2**31 - 1) for i, s in enumerate(value)]


def _run_settings(data) -> dict:
    duration = _number(data.get("duration", 600.0), "duration", 0.0, 1e6, low_open=True, unit="s")
    dt = _number(data.get("dt", 0.01), "dt", 0.0, 1.0, low_open=True, unit="s")
    if round(duration / dt) > MAX_STEPS:
        raise StudyError(f"duration/dt: {round(duration / dt)} steps, more than the {MAX_STEPS:,} allowed")
    transient = _number(data.get("transient", 0.0), "transient", 0.0, duration, unit="s")
    if transient >= duration:
        raise StudyError(f"transient: {transient} s leaves nothing of the {duration} s run")
    limits = data.get("limits", True)
    if not isinstance(limits, bool):
        raise StudyError(f"limits: {limits!r} is not true or false")
    per_task = data.get("runs_per_task")
    return {"duration": duration, "dt": dt, "transient": transient, "limits": limits,
            "runs_per_task": None if per_task is None else _integer(per_task, "runs_per_task", 1, 100_000),
            "keep": _keep(data.get("keep", []))}


def _keep(value) -> list[str]:
    """`keep: recordings` (or a list of KEEP): each run's MCAP recording, and an OpenFAST
    run's .out, in the output folder's recordings/."""
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or any(not isinstance(v, str) or v not in KEEP for v in items):
        raise StudyError(f"keep: {value!r} is not one of {', '.join(KEEP)} (or a list of them)")
    return sorted(set(items))


def _openfast(data, plants, dt) -> dict | None:
    """The OpenFAST settings (deck, sea) when a run uses it; dt a multiple of the deck's."""
    item = _mapping(data.get("openfast") or {}, "openfast", ("deck", "sea"))
    if "openfast" not in plants:
        return None
    sea = item.get("sea", "series")
    if sea not in SEAS:
        raise StudyError(f"openfast.sea: {sea!r} is not one of {', '.join(SEAS)}")
    try:
        fst = find_fst(item.get("deck") or DEFAULT_DECK)[0]
        check_step("dt", dt, deck_dt(fst), fst)
    except DeckError as exc:
        raise StudyError(f"openfast.deck: {exc}") from None
    return {"deck": str(fst), "sea": sea}


def _checkpoints(data, plants, transient) -> float | None:
    """The time [s] each OpenFAST case's controllers branch from a checkpoint (run.Case):
    true is the transient's end, a number an earlier time (the controllers then settle
    before the rows' window opens); false or absent: no checkpoints."""
    value = data.get("checkpoints", False)
    if value is False:
        return None
    if value is True:
        value = transient
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise StudyError(f"checkpoints: {value!r} is not true, false or a time in s")
    if "openfast" not in plants:
        raise StudyError("checkpoints: only OpenFAST runs branch from a checkpoint (plants has no openfast)")
    if not 0 < value <= transient:
        raise StudyError(f"checkpoints: the branch time {value:g} s must be after 0 and at most the "
                         f"transient ({transient:g} s), where the rows begin")
    return float(value)


def validate(data, folder: Path) -> dict:
    """The normalized study (a JSON-able dict) or StudyError naming the key."""
    if not isinstance(data, dict):
        raise StudyError("the study must be a YAML mapping of keys (sea_states, controllers, ...)")
    for key in data:
        if key not in KEYS:
            raise StudyError(f"{key}: unknown key (allowed: {', '.join(KEYS)})")
    name = data.get("name", "study")
    if not isinstance(name, str):
        raise StudyError(f"name: {name!r} is not a string")
    models = _each(data, "models", [None], lambda m, key: _model(m, key, folder))
    settings = _run_settings(data)
    controllers = _each(data, "controllers", [{"name": "pd"}],
                        lambda c, key: _controller(c, key, models[0][1], settings["dt"]))
    labels = [c["controller"] for c in controllers]
    if len(set(labels)) != len(labels):
        raise StudyError(f"controllers: names must be unique, got {labels}")
    plants = _subset(data, "plants", PLANTS, ["linear"])
    winds = _each(data, "wind", [14.0], _wind)
    return {
        "name": name, **settings, "plants": plants, "openfast": _openfast(data, plants, settings["dt"]),
        "checkpoints": _checkpoints(data, plants, settings["transient"]),
        "models": [m for m, _ in models],
        **_seas(data, winds),
        "headings": _each(data, "headings", [30.0], lambda h, key: _scenario_value(h, key, "heading")),
        "wind": winds,
        "controllers": controllers,
        "seeds": _seeds(data.get("seeds", 1)),
        "channels": _subset(data, "channels", DOF_COLUMNS, DOF_COLUMNS),
        "statistics": _subset(data, "statistics", STATISTICS, STATISTICS),
    }


def load_study(path) -> dict:
    """Read and validate a study file; StudyError names the file and the key."""
    path = Path(path)
    data = read_yaml(path, "study file", StudyError)
    try:
        return validate(data, path.parent)
    except StudyError as exc:
        raise StudyError(f"{path}: {exc}") from None


def fingerprint(study: dict) -> str:
    """What an output folder's rows depend on (UNFINGERPRINTED: how they are made or kept)."""
    # (a study without checkpoints keeps the fingerprint it had before the key existed)
    keyed = {k: v for k, v in study.items()
             if k not in UNFINGERPRINTED and (k, v) != ("checkpoints", None)}
    return hashlib.sha256(json.dumps(keyed, sort_keys=True).encode()).hexdigest()[:16]


def expand(study: dict) -> list[dict]:
    """Every run of the grid with its run_id (its place in the product). With sea_by_wind
    each wind brings its own sea: the sea and wind axes are one axis of pairs."""
    paired = study.get("sea_by_wind")
    if paired:
        axes = (study["plants"], study["models"], [None], study["headings"],
                list(zip(paired, study["wind"])), study["controllers"], study["seeds"])
    else:
        axes = (study["plants"], study["models"], study["sea_states"], study["headings"], study["wind"],
                study["controllers"], study["seeds"])
    runs = []
    for run_id, (plant, model, sea, heading, wind, ctrl, seed) in enumerate(itertools.product(*axes)):
        sea, wind = wind if paired else (sea, wind)
        runs.append({"run_id": run_id, "plant": plant, **model, **sea, "heading": heading, **wind, **ctrl,
                     "seed": seed})
    return runs
