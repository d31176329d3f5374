"""The plant's step grid, apart from a ROS graph: which step k is a tick, publishes, takes a
new disturbance sample, shows markers, ends the run."""

from __future__ import annotations

from support import import_ros

stepping = import_ros("fowt_sim.nodes.plant.stepping")


def _steps(predicate, n=25):
    return [k for k in range(n) if predicate(k)]


def test_each_period_counts_in_steps():
    grid = stepping.StepGrid(0.01, duration=0.2, control_period=0.06, publish_period=0.03,
                             disturbance_period=0.04, markers_period=0.1)
    assert _steps(grid.tick) == [0, 6, 12, 18, 24]
    assert _steps(grid.publishes) == [0, 3, 6, 9, 12, 15, 18, 21, 24]
    assert _steps(grid.new_disturbance) == [0, 4, 8, 12, 16, 20, 24]
    assert _steps(grid.markers) == [0, 10, 20]
    assert not grid.done(19) and grid.done(20)


def test_zero_periods_mean_every_step_no_markers_no_end():
    grid = stepping.StepGrid(0.01, duration=0.0, control_period=0.0, publish_period=0.0,
                             disturbance_period=0.0, markers_period=0.0)
    assert _steps(grid.tick) == _steps(grid.publishes) == _steps(grid.new_disturbance) == list(range(25))
    assert _steps(grid.markers) == [] and not grid.done(10**9)


def test_duration_and_control_period_change_at_run_time():
    grid = stepping.StepGrid(0.01, duration=1.0, control_period=0.05, publish_period=0.0,
                             disturbance_period=0.0, markers_period=0.0)
    grid.set_control_period(0.02)
    grid.set_duration(0.1)
    assert _steps(grid.tick, 12) == [0, 2, 4, 6, 8, 10] and grid.done(10) and not grid.done(9)
