"""fowt_control.analysis.loads: damage-equivalent loads, against the textbook and pCrunch."""

from __future__ import annotations

import numpy as np
import pytest

from fowt_control.analysis.loads import LOAD_CHANNELS, damage_equivalent_load, run_loads
from fowt_msgs_py.checks import InputError

T, DT = 600.0, 0.05
TIME = np.arange(0.0, T, DT)


@pytest.mark.parametrize("m", [4.0, 10.0])
def test_a_constant_amplitude_sine_gives_the_textbook_del(m):
    """A sine of amplitude A at f Hz over T s is f*T cycles of range 2A: cycled once a second
    instead, the same damage takes the range 2A f^(1/m)."""
    amplitude, f = 3.0, 0.2
    y = 50.0 + amplitude * np.sin(2 * np.pi * f * TIME)
    assert damage_equivalent_load(y, m, T) == pytest.approx(2 * amplitude * f ** (1 / m), rel=1e-9)


def test_a_load_without_cycles_has_none_and_bad_input_is_one_line():
    assert damage_equivalent_load(np.full(TIME.size, 7.0), 4.0, T) == 0.0
    assert damage_equivalent_load(TIME, 4.0, T) == 0.0             # monotonic: no reversal
    with pytest.raises(InputError, match="1 not finite"):
        damage_equivalent_load(np.r_[np.sin(TIME), np.nan], 4.0, T)
    with pytest.raises(InputError, match="duration"):
        damage_equivalent_load(np.sin(TIME), 4.0, 0.0)


def _irregular(seed=1):
    rng = np.random.default_rng(seed)
    return (1e4 + 2e3 * np.sin(2 * np.pi * 0.1 * TIME) + 800 * np.sin(2 * np.pi * 0.45 * TIME + 1)
            + 300 * rng.standard_normal(TIME.size))


@pytest.mark.parametrize("m", [4.0, 10.0])
def test_the_del_of_an_irregular_load_is_pcrunchs_within_one_percent(m):
    """pCrunch (NREL's post-processor, the field's reference) bins the ranges into 100 bins
    first; the counted ranges land within 1 % of it (measured: 0.01 % at m 4, 0.05 % at m 10)."""
    fatigue = pytest.importorskip("pCrunch").FatigueParams
    y = _irregular()
    assert damage_equivalent_load(y, m, T) == pytest.approx(fatigue(slope=m).compute_del(y, T), rel=0.01)


def test_run_loads_takes_every_load_channel_there_after_t_from():
    y = _irregular()
    channels = {"Time": TIME, "TwrBsMyt": y, "RootMyc1": y, "PtfmPitch": y}
    out = run_loads(channels, t_from=100.0)
    assert set(out) == {"TwrBsMyt_DEL", "RootMyc1_DEL"}
    keep = TIME >= 100.0
    span = TIME[keep][-1] - TIME[keep][0]
    m_tower = LOAD_CHANNELS["tower base fore-aft"][1]
    assert out["TwrBsMyt_DEL"] == damage_equivalent_load(y[keep], m_tower, span)
    assert out["RootMyc1_DEL"] > out["TwrBsMyt_DEL"]        # m 10 weighs the largest ranges more


def test_every_run_of_the_deck_writes_the_load_channels():
    """The per-run deck (core.openfast.deck: the bundled deck stays the reference run's) adds
    every load channel to ElastoDyn's OutList."""
    from fowt_sim.core.openfast.deck import CHANNELS

    assert {name for name, _ in LOAD_CHANNELS.values()} <= set(CHANNELS["EDFile"])


@pytest.mark.long
def test_openfasts_own_load_channels_give_pcrunchs_dels(tmp_path):
    """A run writes the four load channels; their DELs over a 120 s run with the project's
    SSN 6 sea are pCrunch's within 1 % (measured 2026-12-25 on a 200 s run: 0.16-0.47 %)."""
    import support

    from fowt_sim.core.openfast import read_out
    from fowt_sim.core.openfast.deck import DEFAULT_DECK
    from fowt_sim.core.openfast.options import OpenFastConfig, sea_and_wind
    from fowt_sim.core.openfast.plant import OpenFastPlant
    from fowt_sim.core.params import load_params
    from fowt_sim.core.scenario import Scenario, ScenarioConfig
    from fowt_sim.core.simulate import run_plant

    support.openfast_library()
    fatigue = pytest.importorskip("pCrunch").FatigueParams
    params, duration = load_params(None), 120.0
    scenario = Scenario(ScenarioConfig(duration=duration, seed=2), params)
    config = OpenFastConfig(str(DEFAULT_DECK), str(tmp_path), None, *sea_and_wind(scenario, duration))
    with OpenFastPlant(params, config, DT, duration) as plant:
        run_plant(plant, scenario.inputs(int(duration / DT), DT))
    channels = read_out(plant.out_path).channels
    out = run_loads(channels)
    assert set(out) == {f"{name}_DEL" for name, _ in LOAD_CHANNELS.values()}
    span = channels["Time"][-1] - channels["Time"][0]
    for name, m in LOAD_CHANNELS.values():
        assert out[f"{name}_DEL"] > 0
        reference = fatigue(slope=m).compute_del(channels[name], span)
        assert out[f"{name}_DEL"] == pytest.approx(reference, rel=0.01)


def test_mean_power_is_the_mean_after_t_from():
    from fowt_control.analysis.loads import mean_power

    t = np.arange(0.0, 10.0, 0.5)
    assert mean_power({"Time": t, "GenPwr": np.where(t < 4.0, 0.0, 5000.0)}, 4.0) == {"GenPwr_mean": 5000.0}
    assert mean_power({"Time": t}, 4.0) == {}


def test_weibull_weights_by_hand():
    """Rayleigh (k 2) of mean 10 m/s: P(V < 10) = 1 - exp(-pi/4) = 0.544062, P(10 < V < 20) =
    exp(-pi/4) - exp(-pi) = 0.412724; winds 5 and 15 m/s have the bins 0-10 and 10-20 m/s, so
    their shares of that range are 0.568635 and 0.431365."""
    from fowt_control.analysis.loads import weibull_weights

    np.testing.assert_allclose(weibull_weights([15.0, 5.0], 10.0), [0.568635, 0.431365], atol=2e-6)
    assert weibull_weights([14.0], 10.0).tolist() == [1.0]


def test_lifetime_del_is_the_miner_mix_of_the_conditions():
    """Half the time at DEL 2, half at 4, m 4: (0.5 * 2^4 + 0.5 * 4^4)^(1/4) = 136^(1/4); one
    condition alone is itself."""
    from fowt_control.analysis.loads import lifetime_del

    assert lifetime_del([2.0, 4.0], [0.5, 0.5], 4.0) == pytest.approx(3.414953, rel=1e-6)
    assert lifetime_del([7.0, 3.0], [1.0, 0.0], 10.0) == pytest.approx(7.0)
