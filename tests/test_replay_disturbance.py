"""A recorded disturbance (MCAP) replayed into a new run: the same sequence, another controller."""

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from fowt_control.laws import PitchPD
from fowt_msgs_py import convert, topics
from fowt_msgs_py.checks import InputError
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.simulate import simulate
from fowt_sim.mcap_io.writer import McapWriter
from fowt_sim.recordings import read_recording

DT, N = 0.05, 2400


def record(path, params, inputs, result):
    """Write what the plant and disturbance nodes publish, with the project's writer."""
    names = {t.name: t.type for t in (topics.PLATFORM_POSE, topics.ROTOR_JOINTS, topics.WAVE, topics.WIND)}
    with McapWriter(str(path)) as writer:
        for name, type_name in names.items():
            writer.add_topic(name, type_name)
        for k in range(N):
            stamp = convert.stamp_from_ns(convert.ns_from_seconds(k * DT))
            y = result.outputs[k].tolist()
            msgs = {
                topics.PLATFORM_POSE.name: convert.pose_from_outputs(y, stamp),
                topics.ROTOR_JOINTS.name: convert.joints_from_outputs(
                    y, result.blade_pitch[k], 0.0, result.generator_torque[k], 0.0, 97.0, stamp),
                topics.WAVE.name: convert.wave_msg(inputs.wave_elevation[k], inputs.wave_elevation_rate[k],
                                                   30.0, stamp),
                topics.WIND.name: convert.wind_msg(inputs.wind_speed[k], stamp),
            }
            for name, msg in msgs.items():
                writer.write(name, serialize_message(msg), int(round(k * DT * 1e9)))


def test_recorded_waves_and_wind_drive_a_new_run_identically(tmp_path):
    params = load_params()
    config = ScenarioConfig(sea_state=6, seed=7, wind_steps=((40.0, 1.0),), duration=N * DT)
    original = Scenario(config, params).inputs(N, DT)
    open_loop = simulate(params, original)
    bag = tmp_path / "run.mcap"
    record(bag, params, original, open_loop)

    recorded = ScenarioConfig(wave_file=str(bag), wind_file=str(bag), duration=N * DT)
    with pytest.raises(InputError, match="run.mcap: an MCAP recording"):
        Scenario(recorded, params)              # the core alone reads no MCAP: a reader is handed in
    again = Scenario(recorded, params, read_recording)
    replayed = again.inputs(N, DT)
    assert np.max(abs(replayed.wave_elevation - original.wave_elevation)) < 1e-12
    assert np.max(abs(replayed.wind_speed - original.wind_speed)) < 1e-12
    assert again.wave(40.0)[0] == original.wave_elevation[800]

    # the same sea against the PD: the disturbance is identical, only the controller differs
    closed = simulate(params, replayed, PitchPD())
    reference = simulate(params, original, PitchPD())
    assert np.max(abs(closed["pitch"] - reference["pitch"])) < 1e-9
    assert closed["pitch"][400:].std() < 0.6 * open_loop["pitch"][400:].std()


def test_wave_file_without_rate_gives_the_same_slope_per_step_and_in_batch(tmp_path):
    t = np.arange(0.0, 100.0, DT)
    path = tmp_path / "waves.csv"
    np.savetxt(path, np.column_stack([t, np.sin(0.6 * t)]), delimiter=",",
               header="time,wave_elevation", comments="")
    scenario = Scenario(ScenarioConfig(wave_file=str(path), duration=100.0), load_params())
    batch = scenario.inputs(len(t), DT)
    per_step = np.array([scenario.wave(tk)[1] for tk in t[:400]])
    assert np.max(abs(per_step - batch.wave_elevation_rate[:400])) < 1e-12
    assert np.max(abs(batch.wave_elevation_rate[10:-10] - 0.6 * np.cos(0.6 * t[10:-10]))) < 1e-3
