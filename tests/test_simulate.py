"""The batch simulator against the per-step plant, and the sampled-data loop's physics."""

import numpy as np
import pytest

from fowt_control.analysis.pitch import pitch_loop
from fowt_control.laws import PitchPD
from fowt_sim.core.disturbances import IrregularWaves
from fowt_sim.core.effective_wave import effective_waves
from fowt_sim.core.model import model_of as load_model_of
from fowt_sim.core.params import load_params
from fowt_sim.core.plant import Plant
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.simulate import RESULT_NAMES, RunInputs, simulate


@pytest.fixture(scope="module")
def params():
    return load_params()


def chirp_inputs(params, duration=300.0, dt=0.01, seed=4, **extra):
    config = ScenarioConfig(excitation="chirp", wind_steps=((100.0, 1.0), (200.0, -1.5)), seed=seed,
                            duration=duration, **extra)
    return Scenario(config, params).inputs(int(duration / dt), dt)


def step_through(params, inputs, controller=None):
    plant = Plant(params, inputs.dt)
    N = inputs.n_steps
    Y = np.empty((N, 14))
    if controller:
        controller.reset()
        every = 1 if controller.period is None else round(controller.period / inputs.dt)
        rows = [RESULT_NAMES.index("pitch_rate"), RESULT_NAMES.index("pitch")]
    for k in range(N):
        Y[k] = plant.outputs()
        if controller is None:
            cmd = inputs.blade_pitch[k], inputs.generator_torque[k]
        elif k % every == 0:
            cmd = controller.update(k * inputs.dt, [Y[k, i] for i in rows])
        plant.step(inputs.wave_elevation[k], inputs.wave_heading, inputs.wind_speed[k], *cmd)
    return Y


def test_open_loop_batch_equals_the_plant_step_by_step(params):
    inputs = chirp_inputs(params, 120.0)
    batch = simulate(params, inputs)
    assert np.max(abs(batch.outputs - step_through(params, inputs))) < 1e-9


def test_closed_loop_batch_equals_the_plant_step_by_step(params):
    inputs = chirp_inputs(params, 120.0, sea_state=7)
    for period in (None, 0.05):
        batch = simulate(params, inputs, controller=PitchPD(period=period))
        steps = step_through(params, inputs, PitchPD(period=period))
        assert np.max(abs(batch.outputs - steps)) < 1e-9


def test_wave_lag_is_a_causal_delay(params):
    lagged = params.copy()
    lagged.wave_lag = dict(params.wave_lag, pitch=0.9, roll=0.9)
    t = np.arange(6000) * 0.01
    zeta = np.where(t > 1.0, 2.0 * np.sin(0.6 * (t - 1.0)) + np.sin(1.3 * (t - 1.0)), 0.0)
    inputs = RunInputs(0.01, zeta, np.full(6000, 14.0), np.full(6000, 8.0), np.full(6000, 43.09), 30.0)
    a, b = simulate(params, inputs), simulate(lagged, inputs)
    for dof in ("pitch", "roll"):
        assert np.max(abs(b[dof][90:] - a[dof][:-90])) < 1e-9
    assert np.max(abs(b["heave"] - a["heave"])) < 1e-12
    assert np.max(abs(step_through(lagged, inputs)[:, 9] - b["pitch"])) < 1e-9


def test_wave_window_is_the_mean_over_the_window(params):
    """A heave window of 4 s: the effective wave is the elevation's mean over the last 4 s.
    For zeta = A sin(w t) that mean is A (cos(w (t - 4)) - cos(w t)) / (4 w) (hand
    integration); its gain |sin(2 w)| / (2 w) is what the model's frequency response uses."""
    windowed = params.copy()
    windowed.wave_window = dict(params.wave_window, heave=4.0)
    assert not windowed.point_waves and params.point_waves
    dt, w, A = 0.01, 0.7, 1.5
    t = np.arange(20_000) * dt
    zeta = A * np.sin(w * t)
    eff = effective_waves(zeta, 30.0, windowed.wave_lag, dt, windowed.wave_window)
    heave = list(RESULT_NAMES[1::2]).index("heave")
    hand = A * (np.cos(w * (t - 4.0)) - np.cos(w * t)) / (4.0 * w)
    assert np.max(abs(eff[400:, heave] - hand[400:])) < 1e-4        # trapezoids at 0.01 s
    assert np.max(abs(eff[:, 4] - zeta * np.cos(np.radians(30.0)))) < 1e-12   # pitch: no window
    # The step-by-step plant feels the same wave as the batch simulator.
    inputs = RunInputs(dt, zeta, np.full(t.size, 14.0), np.full(t.size, 8.0), np.full(t.size, 43.09), 30.0)
    batch = simulate(windowed, inputs)
    assert np.max(abs(step_through(windowed, inputs)[:, 5] - batch["heave"])) < 1e-9
    # Steady state of the batch run against the model's gain at w (window included).
    gain = abs(load_model_of(windowed).frequency_response(w, "heave", "wave")[0])
    plain = abs(load_model_of(params).frequency_response(w, "heave", "wave")[0])
    assert gain / plain == pytest.approx(abs(np.sin(2.0 * w)) / (2.0 * w), rel=1e-9)
    late = batch["heave"][10_000:]
    assert (late.max() - late.min()) / 2 == pytest.approx(A * gain, rel=0.01)


def test_the_plants_wave_line_is_the_batch_shape_with_lag_window_and_a_heading_change():
    """WaveDelayLine (the plant's, one sample a step) against effective_waves (the batch): a
    lag and a window off the step grid, both together, one step's window, and the heading
    turning from 30 to 75 deg half-way: the same values (1e-9), the first samples included."""
    from fowt_sim.core.effective_wave import WaveDelayLine

    dt, n = 0.0125, 4000
    t = np.arange(n) * dt
    zeta = 0.3 + 1.5 * np.sin(0.7 * t) + 0.4 * np.sin(1.9 * t + 1.0)
    heading = np.where(t < t[n // 2], 30.0, 75.0)
    lags = dict(surge=0.0, sway=2.2437, heave=0.0, roll=1.0, pitch=0.5, yaw=0.0, rotor=0.0)
    windows = dict(surge=0.0125, sway=0.0, heave=5.0, roll=3.3, pitch=7.9, yaw=0.0, rotor=0.0)
    line = WaveDelayLine(lags, dt, windows)
    streamed = np.array([line.push(z, h) for z, h in zip(zeta, heading)])
    batch = effective_waves(zeta, heading, lags, dt, windows)
    assert np.max(abs(streamed - batch)) < 1e-9


def test_same_seed_same_run_other_seed_other_run(params):
    one = simulate(params, chirp_inputs(params, 60.0, seed=1))["pitch"]
    again = simulate(params, chirp_inputs(params, 60.0, seed=1))["pitch"]
    other = simulate(params, chirp_inputs(params, 60.0, seed=2))["pitch"]
    assert np.array_equal(one, again)
    assert np.max(abs(one - other)) > 0.1


def test_time_domain_std_ratio_matches_the_frequency_domain(params):
    """Section 6.2: 3600 s of SSN 6 waves alone, PD on vs off: within 0.01 of the frequency
    domain's ratio (two independent computations; this seed gives 0.435, the frequency domain
    0.437; the paper's 0.43 is test_analysis's)."""
    config = ScenarioConfig(sea_state=6, seed=11, duration=3600.0)
    inputs = Scenario(config, params).inputs(360_000, 0.01)
    open_std = simulate(params, inputs, outputs=("pitch",))["pitch"][20_000:].std()
    closed_std = simulate(params, inputs, PitchPD(), outputs=("pitch",))["pitch"][20_000:].std()
    expected = pitch_loop(params).std_ratio
    assert abs(closed_std / open_std - expected) < 0.01


def test_actuator_limits_hold_in_a_storm(params):
    config = ScenarioConfig(sea_state=9, seed=5, duration=300.0)
    inputs = Scenario(config, params).inputs(30_000, 0.01)
    run = simulate(params, inputs, PitchPD(kp=5.0, kd=5.0))
    beta = run.blade_pitch
    assert beta.min() >= 0.0 - 1e-12 and beta.max() <= 16.0 + 1e-12
    assert beta.min() < 0.5 and beta.max() > 15.5                     # it did saturate
    assert np.max(abs(np.diff(beta))) <= 8.0 * 0.01 + 1e-12            # 8 deg/s
    assert run.limit_steps["limited_steps"] > 0
    assert np.all(np.isfinite(run.outputs))


def test_batch_of_runs_equals_runs_one_by_one(params):
    config = [ScenarioConfig(seed=s, duration=60.0) for s in (1, 2, 3)]
    singles = [Scenario(c, params).inputs(6000, 0.01) for c in config]
    batch = RunInputs(0.01, np.stack([i.wave_elevation for i in singles]),
                      np.stack([i.wind_speed for i in singles]), singles[0].blade_pitch,
                      singles[0].generator_torque, 30.0)
    together = simulate(params, batch, PitchPD(), outputs=("pitch", "yaw"))
    for s, inputs in enumerate(singles):
        alone = simulate(params, inputs, PitchPD(), outputs=("pitch", "yaw"))
        assert np.max(abs(together.outputs[s] - alone.outputs)) < 1e-9


def test_rotor_speed_scaled_variant_runs_and_stays_close_at_small_speed_changes(params):
    p = params.copy()
    p.gyroscopic = dict(params.gyroscopic, mode="rotor_speed_scaled")
    inputs = chirp_inputs(params, 60.0)
    lin, nonlin = simulate(params, inputs), simulate(p, inputs)
    yaw_lin, yaw_non = lin["yaw"], nonlin["yaw"]
    assert np.all(np.isfinite(yaw_non))
    assert 0 < np.max(abs(yaw_non - yaw_lin)) < 0.2 * np.max(abs(yaw_lin))


class LoopOnly:
    """A PD that hides its linear form: forces the step loop."""

    def __init__(self, **kw):
        self.law = PitchPD(**kw)
        self.measured, self.period = self.law.measured, self.law.period

    def reset(self):
        self.law.reset()

    def update(self, t, y):
        return self.law.update(t, y)


def test_linear_fast_path_equals_the_step_loop(params):
    """Calm runs take the LTI shortcut, a storm run the loop; both equal the loop alone."""
    seas = [Scenario(ScenarioConfig(sea_state=s, seed=s, duration=120.0), params).inputs(12000, 0.01)
            for s in (5, 6, 9)]
    batch = RunInputs(0.01, np.stack([i.wave_elevation for i in seas]),
                      np.stack([i.wind_speed for i in seas]), seas[0].blade_pitch,
                      seas[0].generator_torque, 30.0)
    fast = simulate(params, batch, PitchPD())
    assert fast.limit_steps["linear_fast_path"] and fast.limit_steps["limited_runs"] == 1
    slow = simulate(params, batch, LoopOnly())
    assert np.max(abs(fast.outputs - slow.outputs)) < 1e-9
    single = simulate(params, seas[1], PitchPD())
    assert single.limit_steps["limited_runs"] == 0
    assert np.max(abs(single.outputs - simulate(params, seas[1], LoopOnly()).outputs)) < 1e-9


def test_heading_change_mid_run_matches_the_batch(params):
    inputs = chirp_inputs(params, 60.0)
    heading = np.where(np.arange(inputs.n_steps) < 3000, 30.0, 75.0)
    inputs.wave_heading = heading
    batch = simulate(params, inputs)
    plant = Plant(params, inputs.dt)
    Y = np.empty((inputs.n_steps, 14))
    for k in range(inputs.n_steps):
        Y[k] = plant.outputs()
        plant.step(inputs.wave_elevation[k], heading[k], inputs.wind_speed[k], inputs.blade_pitch[k],
                   inputs.generator_torque[k])
    assert np.max(abs(Y - batch.outputs)) < 1e-9
    steady = simulate(params, chirp_inputs(params, 60.0))
    assert np.max(abs(batch["roll"][3100:] - steady["roll"][3100:])) > 0.1    # the heading mattered


def test_closed_loop_with_couplings_into_pitch_equals_the_plant(params):
    """Pitch reading yaw (gyroscopic) and surge: the step loop runs on more states, still exact."""
    coupled = params.with_coefficients(G_phi_psidot=0.02, Fh_phi_xdot=0.01)
    inputs = chirp_inputs(coupled, 120.0, sea_state=8)
    batch = simulate(coupled, inputs, controller=LoopOnly())
    assert np.max(abs(batch.outputs - step_through(coupled, inputs, LoopOnly()))) < 1e-9
    assert batch.blade_pitch.max() > 15.9          # the limits acted: the step loop ran


def plant_loop(params, zeta, wind, x0=None):
    """One run through the per-step Plant with PitchPD, the way the ROS nodes run it."""
    plant, law = Plant(params, 0.01), PitchPD()
    plant.reset(x0)
    law.reset()
    rows = [RESULT_NAMES.index(n) for n in law.measured]
    Y, beta = np.empty((len(zeta), 14)), np.empty(len(zeta))
    for k in range(len(zeta)):
        Y[k] = plant.outputs()
        plant.step(zeta[k], 30.0, wind[k], *law.update(k * 0.01, [Y[k, i] for i in rows]))
        beta[k] = plant.beta
    return Y, beta


@pytest.mark.parametrize("outputs, per_run_wind, with_x0", [
    (("pitch",), False, False), (None, True, False), (("pitch", "surge"), False, True)])
def test_monte_carlo_batch_equals_each_seed_through_the_plant(params, outputs, per_run_wind, with_x0):
    """Seeds together (the LTI fast path, and the step loop for the storm run where the
    actuator limits act) against every seed alone through Plant.step()."""
    n = 6000
    zeta = np.vstack([IrregularWaves(5.0, 10.0, duration=600.0).sample_many([1, 2], 0.01, n)[0],
                      IrregularWaves(15.0, 17.0, duration=600.0).sample_many([3], 0.01, n)[0]])
    zeta *= np.minimum(np.arange(n) * 0.01 / 10.0, 1.0)
    wind = 14.0 + np.outer([0.0, 1.0, -1.0], np.ones(n)) if per_run_wind else np.full(n, 14.0)
    x0 = None
    if with_x0:
        x0 = np.zeros((3, 14))
        # pitch rate, pitch (small: no rate limit on the first step), surge
        x0[:, 8], x0[:, 9], x0[:, 1] = [0.03, -0.03, 0.0], [0.02, 0.0, -0.02], [1.0, 0.0, 2.0]
    batch = simulate(params, RunInputs(0.01, zeta, wind, np.full(n, 8.0), np.full(n, 43.09), 30.0),
                     PitchPD(), outputs=outputs, x0=x0)
    assert batch.limit_steps["linear_fast_path"] and batch.limit_steps["limited_runs"] == 1
    names = RESULT_NAMES if outputs is None else outputs
    for s in range(3):
        Y, beta = plant_loop(params, zeta[s], np.broadcast_to(wind, (3, n))[s],
                             None if x0 is None else x0[s])
        assert np.max(abs(batch.blade_pitch[s] - beta)) < 1e-9
        assert np.all(batch.generator_torque[s] == 43.09)
        for name in names:
            assert np.max(abs(batch[name][s] - Y[:, RESULT_NAMES.index(name)])) < 1e-9, (s, name)
    assert batch.blade_pitch[2].max() > 15.99 or batch.blade_pitch[2].min() < 0.01 \
        or np.max(abs(np.diff(batch.blade_pitch[2]))) > 0.08 - 1e-9         # a limit acted there
