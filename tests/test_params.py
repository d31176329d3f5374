"""The parameter file: the paper's numbers verbatim, and every kind of bad file refused."""

import math

import pytest
import yaml

from fowt_sim.core.params import (
    ParameterError,
    default_params_path,
    load_params,
    paper_coefficients,
    save_params,
)
from fowt_sim.core.schema import DOFS, TERMS

# Eqs. (33)-(35) as printed in the paper, typed here on purpose: the production code reads them
# from the bundled file (params.paper_coefficients), and this copy is the independent witness.
PAPER = {
    "roll": dict(D_theta=-0.0182, K_theta=-0.2819, Th_dtheta=-0.5280, Th_ktheta=0.01895,
                 Ta_theta_v=0.00089, Ta_dtheta=0.02184, Ta_ktheta=0.00335, Te_dtheta=0.007686,
                 Te_ktheta=0.002594),
    "pitch": dict(D_phi=-0.1048, K_phi=-0.2678, Fd_phi=0.4314, Fk_phi=-0.0662, Ta_phi_v=0.0214,
                  Ta_dphi=0.1906, Ta_kphi=-0.0244),
    "yaw": dict(D_psi=-0.01222, K_psi=-0.02913, Fd_psi=-0.1316, Fk_psi=0.04354,
                G_psi_phidot=0.03978, C_psi_wdot=0.1542, C_psi_w=0.00808),
}


def raw():
    return yaml.safe_load(default_params_path().read_text())


def write(tmp_path, data):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_rotational_coefficients_are_the_papers_verbatim():
    params = load_params()
    for dof, coefs in PAPER.items():
        for name, value in coefs.items():
            assert params.coefficients[dof][name] == value, name


def test_paper_column_is_exactly_what_the_paper_prints():
    assert paper_coefficients() == PAPER


def test_every_term_of_eqs_26_to_32_is_present():
    data = raw()
    for dof in DOFS:
        assert set(data[dof]) - {"units"} == {t.name for t in TERMS[dof]}
    # terms the identification dropped are present with value 0
    assert data["pitch"]["G_phi_psidot"] == 0.0
    assert data["roll"]["Th_theta_ydot"] == 0.0


def test_operating_point_of_the_paper():
    op = load_params().operating_point
    assert (op["wind_speed"], op["blade_pitch"], op["rotor_speed"], op["generator_torque"],
            op["wave_heading"]) == (14.0, 8.0, 12.1, 43.09, 30.0)


def test_round_trip_through_save(tmp_path):
    params = load_params()
    path = tmp_path / "copy.yaml"
    save_params(params, path, header="copied")
    again = load_params(path)
    assert again.coefficients == params.coefficients
    assert again.gyroscopic == params.gyroscopic
    assert path.read_text().startswith("# copied")
    # The paper's point wave writes no window block; a window is written and read back.
    assert "wave_window" not in path.read_text()
    params.wave_window["heave"] = 5.0
    save_params(params, path)
    assert load_params(path).wave_window == dict.fromkeys(params.wave_window, 0.0) | {"heave": 5.0}


@pytest.mark.parametrize("mutate, words", [
    (lambda d: d["pitch"].update(K_phi_typo=1.0), ["pitch.K_phi_typo", "unknown key"]),
    (lambda d: d["pitch"].pop("K_phi"), ["pitch.K_phi", "missing"]),
    (lambda d: d.pop("yaw"), ["yaw", "missing"]),
    (lambda d: d["roll"].update(D_theta="fast"), ["roll.D_theta", "number"]),
    (lambda d: d["roll"].update(D_theta=True), ["roll.D_theta", "number"]),
    (lambda d: d["heave"].update(K_z=math.nan), ["heave.K_z", "finite"]),
    (lambda d: d["heave"].update(K_z=math.inf), ["heave.K_z", "finite"]),
    (lambda d: d["pitch"].update(K_phi=0.3), ["pitch", "unstable"]),
    (lambda d: d["rotor"].update(L_w=1.0), ["rotor", "unstable"]),
    (lambda d: d["wave_lag"].update(pitch=-0.5), ["wave_lag.pitch: -0.5, need a finite number in [0, 60] s"]),
    (lambda d: d.update(wave_window={**d["wave_lag"], "heave": -1.5}),
     ["wave_window.heave: -1.5, need a finite number in [0, 60] s"]),
    (lambda d: d.update(wave_window={"heave": 1.0}), ["wave_window.surge", "missing"]),
    (lambda d: d["gyroscopic"].update(mode="sideways"), ["gyroscopic.mode", "linear"]),
    (lambda d: d["gyroscopic"].update(generator_counter_rotating="yes"),
     ["gyroscopic.generator_counter_rotating", "bool"]),
    (lambda d: d["actuators"].update(blade_pitch_rate=-1.0), ["actuators.blade_pitch_rate", "> 0"]),
    (lambda d: d.update(extra_block={}), ["extra_block", "unknown key"]),
])
def test_bad_file_refused_naming_the_key(tmp_path, mutate, words):
    data = raw()
    mutate(data)
    with pytest.raises(ParameterError) as err:
        load_params(write(tmp_path, data))
    message = str(err.value)
    assert "\n" not in message
    for word in words:
        assert word in message


def test_unreadable_and_invalid_yaml(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_params(tmp_path / "nope.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("pitch: [1, 2\n")
    with pytest.raises(ParameterError, match="not valid YAML"):
        load_params(broken)
    listed = tmp_path / "list.yaml"
    listed.write_text("- 1\n- 2\n")
    with pytest.raises(ParameterError, match="mapping"):
        load_params(listed)
