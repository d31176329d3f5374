"""The structure of Eqs. (26)-(32): which coefficient multiplies which signal.

This table is the single source of truth for the parameter file, the state-space
assembly and the identification. Every DoF equation has the form

    q_ddot = sum_k coef_k * signal_k

where a signal is the DoF's own velocity or position, another DoF's true
velocity or position, or an exogenous input (effective wave, wind, blade pitch,
generator torque) or its time derivative.

Units (the paper's, Table 1): surge, sway, heave in m; roll, pitch, yaw in deg;
rotor speed in rpm; wave elevation in m; wind in m/s; blade pitch in deg;
generator torque in kN*m on the high-speed shaft.
"""

from __future__ import annotations

from dataclasses import dataclass

DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw", "rotor")
DOF_UNITS = {
    "surge": "m", "sway": "m", "heave": "m",
    "roll": "deg", "pitch": "deg", "yaw": "deg", "rotor": "rpm",
}
INPUTS = ("wave", "wind", "blade_pitch", "generator_torque")
INPUT_UNITS = {"wave": "m", "wind": "m/s", "blade_pitch": "deg", "generator_torque": "kN*m"}

# State vector xi (DESIGN section 2): velocity then position of every DoF.
STATE_NAMES = tuple(
    name for dof in DOFS for name in (f"{dof}_rate", dof)
)


# A run's columns (a result, a recording, a table) name the rotor's state by what it is.
COLUMN_OF_STATE = {"rotor_rate": "rotor_acceleration", "rotor": "rotor_speed"}
RESULT_NAMES = tuple(COLUMN_OF_STATE.get(n, n) for n in STATE_NAMES)
DOF_COLUMNS = RESULT_NAMES[1::2]      # the position of every DoF (the rotor's: its speed)
# The one column/units table, in the paper's units: every reader, writer and check takes its
# units from here. The *_cmd columns are the controller's commands as a recording holds them.
COLUMN_UNITS = {
    "time": "s",
    **{COLUMN_OF_STATE.get(d, d): u for d, u in DOF_UNITS.items()},
    **{COLUMN_OF_STATE.get(f"{d}_rate", f"{d}_rate"): f"{u}/s" for d, u in DOF_UNITS.items()},
    "wave_elevation": "m", "wave_elevation_rate": "m/s", "wave_heading": "deg",
    "wind_speed": INPUT_UNITS["wind"], "blade_pitch": INPUT_UNITS["blade_pitch"],
    "generator_torque": INPUT_UNITS["generator_torque"],
    "blade_pitch_cmd": INPUT_UNITS["blade_pitch"], "generator_torque_cmd": INPUT_UNITS["generator_torque"],
}


def units_of(names) -> dict[str, str]:
    """COLUMN_UNITS for these columns."""
    return {n: COLUMN_UNITS[n] for n in names}


def vel_index(dof: str) -> int:
    return 2 * DOFS.index(dof)


def pos_index(dof: str) -> int:
    return 2 * DOFS.index(dof) + 1


@dataclass(frozen=True)
class Term:
    """One coefficient of one equation.

    source: "vel:<dof>" / "pos:<dof>" for a DoF's true velocity / position,
    or an input name from INPUTS; order 1 means the input's time derivative.
    gyroscopic terms follow the `gyroscopic` switch of the parameter file.
    """

    name: str
    source: str
    order: int = 0
    gyroscopic: bool = False
    doc: str = ""


def _t(name, source, order=0, gyroscopic=False, doc=""):
    return Term(name, source, order, gyroscopic, doc)


TERMS: dict[str, tuple[Term, ...]] = {
    # Eq. (27)
    "surge": (
        _t("D_x", "vel:surge", doc="damping"),
        _t("K_x", "pos:surge", doc="restoring (mooring)"),
        _t("Fh_dx", "wave", 1, doc="wave-rate drag, Eq. (10)"),
        _t("Fh_kx", "wave", 0, doc="wave elevation"),
        _t("Fa_dw", "pos:rotor", doc="thrust change with rotor speed"),
        _t("Fa_vx", "wind", doc="thrust change with wind"),
        _t("Fa_dx", "blade_pitch", 1, doc="blade-pitch rate"),
        _t("Fa_kx", "blade_pitch", 0, doc="thrust change with blade pitch"),
    ),
    # Eq. (28)
    "sway": (
        _t("D_y", "vel:sway", doc="damping"),
        _t("K_y", "pos:sway", doc="restoring (mooring)"),
        _t("Fh_dy", "wave", 1, doc="wave-rate drag, Eq. (11)"),
        _t("Fh_ky", "wave", 0, doc="wave elevation"),
    ),
    # Eq. (29)
    "heave": (
        _t("D_z", "vel:heave", doc="damping"),
        _t("K_z", "pos:heave", doc="restoring (waterplane)"),
        _t("Fh_dz", "wave", 1, doc="wave rate"),
        _t("Fh_kz", "wave", 0, doc="buoyancy on relative elevation, Eq. (12)"),
    ),
    # Eqs. (30), (33)
    "roll": (
        _t("D_theta", "vel:roll", doc="damping"),
        _t("K_theta", "pos:roll", doc="restoring"),
        _t("Th_dtheta", "wave", 1, doc="wave-rate torque"),
        _t("Th_ktheta", "wave", 0, doc="wave torque"),
        _t("Th_theta_ydot", "vel:sway", doc="sway-velocity coupling"),
        _t("Ta_theta_v", "wind", doc="wind"),
        _t("Ta_dtheta", "blade_pitch", 1, doc="blade-pitch rate"),
        _t("Ta_ktheta", "blade_pitch", 0, doc="blade pitch"),
        _t("Te_dtheta", "generator_torque", 1, doc="generator-torque rate"),
        _t("Te_ktheta", "generator_torque", 0, doc="generator torque reaction"),
    ),
    # Eqs. (31), (34)
    "pitch": (
        _t("D_phi", "vel:pitch", doc="damping"),
        _t("K_phi", "pos:pitch", doc="restoring"),
        _t("Fd_phi", "wave", 1, doc="wave-rate torque"),
        _t("Fk_phi", "wave", 0, doc="wave torque"),
        _t("Fh_phi_xdot", "vel:surge", doc="surge-velocity coupling"),
        _t("G_phi_psidot", "vel:yaw", gyroscopic=True, doc="gyroscopic, Eq. (8)"),
        _t("Ta_phi_w", "pos:rotor", doc="rotor speed"),
        _t("Ta_phi_v", "wind", doc="wind (thrust moment)"),
        _t("Ta_dphi", "blade_pitch", 1, doc="blade-pitch rate"),
        _t("Ta_kphi", "blade_pitch", 0, doc="blade pitch"),
    ),
    # Eqs. (32), (35)
    "yaw": (
        _t("D_psi", "vel:yaw", doc="damping"),
        _t("K_psi", "pos:yaw", doc="restoring"),
        _t("Fd_psi", "wave", 1, doc="wave-rate torque"),
        _t("Fk_psi", "wave", 0, doc="wave torque"),
        _t("G_psi_phidot", "vel:pitch", gyroscopic=True, doc="gyroscopic, Eq. (8)"),
        _t("C_psi_wdot", "vel:rotor", doc="rotor acceleration"),
        _t("C_psi_w", "pos:rotor", doc="rotor speed"),
    ),
    # Eq. (26) with the relative-wind coupling of section 4.4
    "rotor": (
        _t("L_w", "vel:rotor", doc="induction (generator current), Eq. (22)"),
        _t("D_w", "pos:rotor", doc="damping, Eq. (22)"),
        _t("Tfb_dzeta", "wave", 1, doc="wave-rate feedback"),
        _t("Tfb_kzeta", "wave", 0, doc="wave feedback"),
        _t("Ta_v", "wind", doc="aerodynamic torque with wind"),
        _t("Ta_w_xdot", "vel:surge", doc="relative wind: surge velocity"),
        _t("Ta_w_phidot", "vel:pitch", doc="relative wind: pitch rate at the hub"),
        _t("T_dbeta", "blade_pitch", 1, doc="blade-pitch rate"),
        _t("T_kbeta", "blade_pitch", 0, doc="aerodynamic torque with blade pitch"),
        _t("T_e", "generator_torque", 0, doc="generator counter-torque, Eq. (24)"),
    ),
}

# Effective wave of each DoF, Eq. (25): factor on zeta as a function of heading.
# "cos": zeta*cos(gamma), "sin": zeta*sin(gamma), "one": zeta itself.
WAVE_PROJECTION = {
    "surge": "cos", "sway": "sin", "heave": "one",
    "roll": "sin", "pitch": "cos", "yaw": "one", "rotor": "cos",
}


def coefficient_names(dof: str) -> tuple[str, ...]:
    return tuple(t.name for t in TERMS[dof])
