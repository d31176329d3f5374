"""Load, validate and write the model parameter file (YAML).

A file is refused as a whole, before anything uses it: unknown key, missing key,
wrong type, non-finite value, negative wave lag or window, or an unstable open-loop model
each raise ParameterError naming the key and the reason.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import yaml

from fowt_msgs_py.checks import InputError, check_number, user_file

from .model import LinearModel, build_model, model_of
from .schema import DOFS, TERMS, coefficient_names
from .yaml_file import read_yaml

DEFAULT_PARAMS = "nrel5mw_itibarge.yaml"
GYRO_MODES = ("linear", "rotor_speed_scaled", "off")
OPERATING_POINT_KEYS = (
    "wind_speed", "blade_pitch", "rotor_speed", "generator_torque", "wave_heading",
    "surge", "sway", "heave", "roll", "pitch", "yaw",
)
GYRO_KEYS = {
    "mode": str, "generator_counter_rotating": bool, "identified_counter_rotating": bool,
    "rotor_inertia": float, "generator_inertia": float, "gearbox_ratio": float,
}
ACTUATOR_KEYS = (
    "blade_pitch_range", "blade_pitch_rate", "generator_torque_range", "generator_torque_rate",
)
OPTIONAL_TOP = ("name", "provenance", "validation", "wave_window")
# The DoFs whose equations the paper prints with numbers (Eqs. 33-35).
PAPER_DOFS = ("roll", "pitch", "yaw")


class ParameterError(InputError):
    """A parameter file or value that cannot be used; the message names the key."""


@dataclass
class ModelParams:
    """The content of a parameter file, validated. Units as in the file."""

    coefficients: dict[str, dict[str, float]]
    operating_point: dict[str, float]
    gyroscopic: dict
    actuators: dict[str, float]
    wave_lag: dict[str, float]
    # Optional in a file (all 0 = the paper's point wave), so written only when used.
    wave_window: dict[str, float] = field(default_factory=lambda: dict.fromkeys(DOFS, 0.0))
    name: str = ""
    provenance: str = ""
    validation: dict = field(default_factory=dict)
    source: str = ""

    @property
    def point_waves(self) -> bool:
        """Every DoF feels the projected elevation itself (Eq. 25): no lag, no window."""
        return not any(self.wave_lag.values()) and not any(self.wave_window.values())

    def copy(self) -> ModelParams:
        return copy.deepcopy(self)

    def coefficient(self, name: str) -> float:
        for coefs in self.coefficients.values():
            if name in coefs:
                return coefs[name]
        raise KeyError(name)

    def with_coefficients(self, **values: float) -> ModelParams:
        """A copy with some coefficients replaced, e.g. with_coefficients(K_phi=-0.3)."""
        new = self.copy()
        for name, value in values.items():
            for coefs in new.coefficients.values():
                if name in coefs:
                    coefs[name] = float(value)
                    break
            else:
                raise ParameterError(f"{name}: no such coefficient")
        return new

    def to_dict(self) -> dict:
        out: dict = {}
        if self.name:
            out["name"] = self.name
        if self.provenance:
            out["provenance"] = self.provenance
        if self.validation:
            out["validation"] = self.validation
        out["operating_point"] = {"units": _UNITS["operating_point"], **self.operating_point}
        for dof in DOFS:
            out[dof] = {"units": _UNITS[dof], **self.coefficients[dof]}
        out["gyroscopic"] = {"units": _UNITS["gyroscopic"], **self.gyroscopic}
        out["actuators"] = {"units": _UNITS["actuators"], **self.actuators}
        out["wave_lag"] = {"units": _UNITS["wave_lag"], **self.wave_lag}
        if any(self.wave_window.values()):
            out["wave_window"] = {"units": _UNITS["wave_window"], **self.wave_window}
        return out


_UNITS = {
    "operating_point": "wind_speed m/s, blade_pitch deg, rotor_speed rpm, generator_torque "
    "kN*m (high-speed shaft), wave_heading deg, platform offsets m and deg",
    "surge": "x m, wave m, rotor rpm, wind m/s, blade_pitch deg",
    "sway": "y m, wave m",
    "heave": "z m, wave m",
    "roll": "theta deg, wave m, sway m, wind m/s, blade_pitch deg, generator_torque kN*m",
    "pitch": "phi deg, wave m, surge m, yaw deg, rotor rpm, wind m/s, blade_pitch deg",
    "yaw": "psi deg, wave m, pitch deg, rotor rpm",
    "rotor": "w rpm, wave m, surge m, pitch deg, wind m/s, blade_pitch deg, "
    "generator_torque kN*m",
    "gyroscopic": "rotor_inertia and generator_inertia kg*m^2 (generator on the high-speed shaft)",
    "actuators": "blade_pitch_range deg (+/- around the operating point), blade_pitch_rate "
    "deg/s, generator_torque_range kN*m (+/-), generator_torque_rate kN*m/s",
    "wave_lag": "s (delay of the effective wave each DoF feels; 0 = the paper's model)",
    "wave_window": "s (the effective wave is the elevation's mean over this window, then "
    "delayed by the lag; 0 = the paper's point elevation)",
}


def default_params_path() -> Path:
    return Path(str(resources.files("fowt_sim") / "params" / DEFAULT_PARAMS))


def paper_coefficients() -> dict[str, dict[str, float]]:
    """The coefficients the paper prints, Eqs. (33)-(35), for comparison columns. The bundled
    file holds them verbatim (its one copy); a term it has at 0 the paper dropped, and it has
    no paper value."""
    coefficients = load_params(default_params_path()).coefficients
    return {dof: {name: value for name, value in coefficients[dof].items() if value != 0.0}
            for dof in PAPER_DOFS}


def params_path(name_or_path: str | Path | None) -> Path:
    """A path as given, or a file name looked up among the installed parameter files."""
    if name_or_path is None:
        return default_params_path()
    path = Path(name_or_path)
    if path.exists() or path.is_absolute() or len(path.parts) > 1:
        return path
    bundled = Path(str(resources.files("fowt_sim") / "params" / path.name))
    return bundled if bundled.exists() else path


def load_params(name_or_path: str | Path | None = None, check_stability: bool = True) -> ModelParams:
    """The parameter file, refused as a whole (the module docstring); load_model when the
    model of it is needed too (built once, for the stability check and for the caller)."""
    if check_stability:
        return load_model(name_or_path).params
    path = params_path(name_or_path)
    data = read_yaml(path, "parameter file", ParameterError)
    try:
        params = params_from_dict(data, check_stability=False)
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from None
    params.source = str(path)
    return params


def load_model(name_or_path: str | Path | None = None) -> LinearModel:
    """The model of a parameter file (load_params), checked open-loop stable."""
    params = load_params(name_or_path, check_stability=False)
    model = build_model(params)
    try:
        check_open_loop_stable(model)
    except ParameterError as exc:
        raise ParameterError(f"{params.source}: {exc}") from None
    return model


def _number(block: str, key: str, value, low=-math.inf, high=math.inf, low_open=False,
            unit="") -> float:
    return check_number(f"{block}.{key}", value, low, high, low_open=low_open, unit=unit,
                        error=ParameterError)


def _block(data: dict, block: str, keys, optional=("units",)) -> dict:
    if block not in data:
        raise ParameterError(f"{block}: missing block")
    values = data[block]
    if not isinstance(values, dict):
        raise ParameterError(f"{block}: expected a mapping, got {type(values).__name__}")
    unknown = sorted(set(values) - set(keys) - set(optional))
    if unknown:
        raise ParameterError(f"{block}.{unknown[0]}: unknown key (allowed: {', '.join(keys)})")
    missing = [k for k in keys if k not in values]
    if missing:
        raise ParameterError(f"{block}.{missing[0]}: missing key")
    return values


def params_from_dict(data, check_stability: bool = True) -> ModelParams:
    if not isinstance(data, dict):
        raise ParameterError("expected a mapping at the top level")
    allowed = set(OPTIONAL_TOP) | {"operating_point", "gyroscopic", "actuators", "wave_lag", *DOFS}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ParameterError(f"{unknown[0]}: unknown key (allowed: {', '.join(sorted(allowed))})")
    # Checked block by block in the file's order, so the first bad key is the one named.
    coefficients = {dof: _numbers(data, dof, coefficient_names(dof)) for dof in DOFS}
    operating_point = _operating_point(data)
    gyroscopic = _gyroscopic(data)
    actuators = _numbers(data, "actuators", ACTUATOR_KEYS, positive=True)
    wave_lag = _wave_shape(data, "wave_lag")
    wave_window = _wave_shape(data, "wave_window") if "wave_window" in data \
        else dict.fromkeys(DOFS, 0.0)
    for key in ("name", "provenance"):
        if key in data and not isinstance(data[key], str):
            raise ParameterError(f"{key}: expected text, got {data[key]!r}")
    validation = data.get("validation") or {}
    if not isinstance(validation, dict):
        raise ParameterError("validation: expected a mapping")

    params = ModelParams(
        coefficients=coefficients, operating_point=operating_point, gyroscopic=gyroscopic,
        actuators=actuators, wave_lag=wave_lag, wave_window=wave_window, name=data.get("name", ""),
        provenance=data.get("provenance", ""), validation=validation,
    )
    if check_stability:
        check_open_loop_stable(params)
    return params


def _numbers(data: dict, block: str, keys, positive: bool = False) -> dict[str, float]:
    values = _block(data, block, keys)
    out = {}
    for key in keys:
        out[key] = _number(block, key, values[key], 0.0 if positive else -math.inf, low_open=positive)
    return out


def _operating_point(data: dict) -> dict[str, float]:
    operating_point = _numbers(data, "operating_point", OPERATING_POINT_KEYS)
    _number("operating_point", "rotor_speed", operating_point["rotor_speed"], 0.0, low_open=True,
            unit="rpm")
    return operating_point


def _gyroscopic(data: dict) -> dict:
    gyro_block = _block(data, "gyroscopic", tuple(GYRO_KEYS))
    gyroscopic = {}
    for key, kind in GYRO_KEYS.items():
        value = gyro_block[key]
        if kind is float:
            value = _number("gyroscopic", key, value, 0.0, low_open=True)
        elif not isinstance(value, kind):
            raise ParameterError(f"gyroscopic.{key}: expected {kind.__name__}, got {value!r}")
        gyroscopic[key] = value
    if gyroscopic["mode"] not in GYRO_MODES:
        raise ParameterError(
            f"gyroscopic.mode: {gyroscopic['mode']!r} is not one of {', '.join(GYRO_MODES)}")
    return gyroscopic


def _wave_shape(data: dict, block: str) -> dict[str, float]:
    values = _block(data, block, DOFS)
    # >= 0: a lead (negative lag) or a window reaching into the future is not causal
    return {dof: _number(block, dof, values[dof], 0.0, 60.0, unit="s") for dof in DOFS}


def check_open_loop_stable(params: ModelParams | LinearModel) -> None:
    """ParameterError naming the DoF of the model's least stable pole if it is unstable."""
    model = model_of(params)
    poles = model.poles()
    worst = poles[poles.real.argmax()]
    if worst.real >= 0:
        dof = model.dominant_dof(worst)
        names = [t.name for t in TERMS[dof][:2]]
        raise ParameterError(
            f"{dof}: open-loop model unstable (pole {worst:.4g} 1/s, check {' and '.join(names)}"
            " and the couplings)")


def save_params(params: ModelParams, path: str | Path, header: str = "") -> None:
    text = yaml.safe_dump(params.to_dict(), sort_keys=False, width=100)
    if header:
        text = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines()) + text
    with user_file(path):
        Path(path).write_text(text)
