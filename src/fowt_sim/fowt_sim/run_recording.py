"""A batch run (core.simulate's SimResult, any plant) written as the recorder would have
recorded it through the ROS graph: every step the plant's pose, twist and rotor joints, the
wave and wind, the actuators applied over the step as the command, and /clock, stamped with
the simulated time (log time = header stamp). `fowt identify`, `fowt validate`, the replayer
and Foxglove read it as a recording of the graph (`fowt study` with `keep: recordings`).

The messages are those the nodes send (runtime.serialized: convert's values, packed without
ROS). What a recording of the graph has and this has not: /rosout, /diagnostics, the markers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fowt_msgs_py import topics as T
from fowt_msgs_py.convert import next_azimuth
from fowt_msgs_py.units import NS

from .core.schema import RESULT_NAMES
from .mcap_io.definitions import message_definition
from .mcap_io.writer import McapWriter, qos_dict
from .nodes.runtime import serialized

TOPICS = (T.PLATFORM_POSE, T.PLATFORM_TWIST, T.ROTOR_JOINTS, T.WAVE, T.WIND, T.ACTUATOR_CMD, T.CLOCK)


def write_recording(result, path, gearbox_ratio: float, initial: tuple[float, float]) -> Path:
    """`result` (a single run with all of RESULT_NAMES) as an MCAP file at `path`; `initial`:
    the blade pitch [deg] and generator torque [kN*m] the plant held before the first step."""
    if tuple(result.output_names) != RESULT_NAMES or np.ndim(result.outputs) != 2:
        raise ValueError("write_recording: one run with every output (simulate(..., outputs=None))")
    t, y = result.time, result.outputs
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    beta, tau = np.asarray(result.blade_pitch, float), np.asarray(result.generator_torque, float)
    # The joints of step k carry what was applied up to t_k (the step before: the plant node's
    # rule, which the reader undoes), the command of step k what is applied over it.
    beta_held = np.concatenate([[initial[0]], beta[:-1]])
    tau_held = np.concatenate([[initial[1]], tau[:-1]])
    beta_rate = np.concatenate([[0.0], np.diff(beta_held) / dt]) if dt > 0 else np.zeros_like(beta)
    zeta, wind = result["wave_elevation"], result["wind_speed"]
    rate = result["wave_elevation_rate"]
    if not np.all(np.isfinite(rate)):          # (a run given no rate: the elevation's slope)
        rate = np.gradient(zeta, dt) if zeta.size > 1 else np.zeros_like(zeta)
    heading = result["wave_heading"]
    azimuth = 0.0
    with McapWriter(path, overwrite=True) as writer:
        for topic in TOPICS:
            writer.add_topic(topic.name, topic.type, offered_qos_profiles=[qos_dict()],
                             definition=message_definition(topic.type))
        for k in range(t.size):
            ns = int(round(t[k] * NS))
            messages = (
                (T.CLOCK, serialized.clock(ns)),
                (T.WAVE, serialized.wave(float(zeta[k]), float(rate[k]), float(heading[k]), ns)),
                (T.WIND, serialized.wind(float(wind[k]), ns)),
                (T.PLATFORM_POSE, serialized.pose(y[k], ns)),
                (T.PLATFORM_TWIST, serialized.twist(y[k], ns)),
                (T.ROTOR_JOINTS, serialized.joints(y[k], float(beta_held[k]), float(beta_rate[k]),
                                                   float(tau_held[k]), azimuth, gearbox_ratio, ns)),
                (T.ACTUATOR_CMD, serialized.command(float(beta[k]), float(tau[k]), ns)))
            for topic, data in messages:
                writer.write(topic.name, data, ns, ns)
            azimuth = next_azimuth(azimuth, y[k], dt)      # (the plant node's rule)
    return Path(path)
