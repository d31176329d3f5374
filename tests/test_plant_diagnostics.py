"""The plant's verdicts, apart from ROS: the closing line's guarantees and the status level."""

from __future__ import annotations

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
