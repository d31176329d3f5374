"""The plant's verdicts, apart from ROS: the closing line's guarantees, the status level and
the /diagnostics keys the ROS tests and the docs name."""

from __future__ import annotations

import threading
from types import SimpleNamespace

import numpy as np

from fowt_sim.core.actuators import BETA_RATE, TAU_RANGE
from fowt_sim.nodes.plant import diagnostics


def _close(**kw):
    args = dict(lockstep=True, fallback_steps=0, allow_fallback=False, lost="", recording=False,
                done=True, dropped=False)
    return diagnostics.closing_line("done after 10 steps", **{**args, **kw})


def test_lockstep_fallback_breaks_the_run_unless_allowed():
    assert _close() == ("done after 10 steps", False)
    assert _close(fallback_steps=3) == ("done after 10 steps; not deterministic: 3 steps on fallback", True)
    assert _close(fallback_steps=3, allow_fallback=True)[1] is False
    assert _close(fallback_steps=3, lockstep=False) == ("done after 10 steps; 3 steps on fallback", False)


def test_loss_breaks_the_run_only_when_recording():
    lost = "lost: 2 dropped on /fowt/platform/pose"
    assert _close(lost=lost) == (f"done after 10 steps; {lost} (no recording asked for)", False)
    assert _close(lost=lost, recording=True) == (f"done after 10 steps; {lost}", True)
    # stopped by a signal: a reader leaving with samples pending is expected, a drop is not
    assert _close(lost=lost, recording=True, done=False)[1] is False
    assert _close(lost=lost, recording=True, done=False, dropped=True)[1] is True


def test_status_level_and_counters():
    ok = {"state_finite": True, "overruns": 0}
    assert diagnostics.status(ok, False, False) == (0, "ok")
    assert diagnostics.status(ok, False, True)[0] == 1
    assert diagnostics.status({**ok, "overruns": 4}, False, False) == (1, "4 overruns")
    assert diagnostics.status({"state_finite": False, "overruns": 0}, True, False)[0] == 2
    counters = diagnostics.StepCounters()
    counters.count(BETA_RATE | TAU_RANGE, on_fallback=True)
    counters.count(0, on_fallback=False)
    assert counters.fallback_steps == 1
    assert counters.limit_values() == {"limited_steps": 1, "limited_blade_pitch_range": 0,
                                       "limited_blade_pitch_rate": 1, "limited_generator_torque_range": 1,
                                       "limited_generator_torque_rate": 0}


def _report(state: str = "ok", disturbance_fallback: bool = False, outputs=(0.0,) * 14):
    plant = SimpleNamespace(step_count=10, time=0.5, outputs=lambda: np.array(outputs))
    pacing = SimpleNamespace(diagnostics=lambda: {"overruns": 0})       # lockstep's pacing
    commands = SimpleNamespace(received=4, rejected=1, last_reason="position[0] (blade_pitch): nan",
                               state=state, fallbacks=int(state == "fallback"))
    supervision = SimpleNamespace(lock=threading.Lock(), commands=commands,
                                  disturbance_fallback=disturbance_fallback)
    return diagnostics.Report("lockstep", plant, pacing, supervision)


def test_the_lockstep_diagnostics_keys_in_order():
    report = _report()
    report.counters.count(0, on_fallback=True)
    dropped = {"dropped /fowt/platform/pose": 0, "dropped /clock": 2}
    rejected = {"rejected /fowt/wave": 0, "rejected /fowt/cmd/actuators": 1, "callback errors": 0}
    values, level, message = report.values(dropped, rejected)
    assert list(values) == [
        "mode", "step_count", "sim_time", "real_time_factor", "overruns",
        "round_trip_p50_ms", "round_trip_p99_ms", "round_trip_max_ms", "round_trips",
        "commands_received", "commands_rejected", "last_rejection", "watchdog", "fallbacks",
        "fallback steps", "dropped /fowt/platform/pose", "dropped /clock",
        "rejected /fowt/wave", "rejected /fowt/cmd/actuators", "callback errors",
        "limited_steps", "limited_blade_pitch_range", "limited_blade_pitch_rate",
        "limited_generator_torque_range", "limited_generator_torque_rate", "state_finite"]
    assert (values["mode"], values["step_count"], values["sim_time"]) == ("lockstep", 10, 0.5)
    assert (values["commands_received"], values["commands_rejected"], values["watchdog"]) == (4, 1, "ok")
    assert values["fallback steps"] == 1 and values["dropped /clock"] == 2
    assert values["rejected /fowt/cmd/actuators"] == 1
    assert values["state_finite"] is True and (level, message) == (0, "ok")


def test_the_diagnostics_level_says_which_fallback():
    no_command = _report(state="fallback").values({}, {})
    assert no_command[1:] == (1, "watchdog: no command, holding the operating point")
    assert no_command[0]["watchdog"] == "fallback"
    no_disturbance = _report(disturbance_fallback=True).values({}, {})
    assert no_disturbance[1:] == (1, "watchdog: no disturbance, holding the last sample")
    diverged = _report(state="fallback", outputs=(0.0, float("nan"))).values({}, {})
    assert diverged[0]["state_finite"] is False and diverged[1:] == (2, "non-finite plant state")
