"""The plant node's ROS-free bookkeeping: the command supervisor (watchdog)."""

from __future__ import annotations

from support import import_ros

supervision = import_ros("fowt_sim.nodes.plant.supervision")


def test_watchdog_falls_back_and_resumes():
    sup = supervision.CommandSupervisor((8.0, 43.09), timeout=0.5)
    assert sup.current(0.0) == ((8.0, 43.09), None) and sup.state == "waiting"
    assert sup.offer(0, (9.0, 44.0), now=0.0)
    assert sup.current(0.3) == ((9.0, 44.0), "first command: closed loop") and sup.state == "ok"
    assert sup.current(0.4) == ((9.0, 44.0), None)            # said once
    value, said = sup.current(0.51)
    assert value == (8.0, 43.09) and "falling back" in said and sup.fallbacks == 1
    assert sup.current(0.6)[1] is None                       # said once
    assert not sup.offer(1, None, now=0.7, reason="non-finite")
    assert sup.rejected == 1 and sup.current(0.7)[0] == (8.0, 43.09)
    sup.offer(2, (10.0, 45.0), now=0.8)
    value, said = sup.current(0.8)
    assert value == (10.0, 45.0) and "resumed" in said and sup.state == "ok"


def test_older_stamps_do_not_replace_the_newest_and_take_is_exact():
    sup = supervision.CommandSupervisor((8.0, 43.09), timeout=1.0)
    sup.offer(50, (9.0, 1.0), now=0.0)
    sup.offer(40, (7.0, 1.0), now=0.1)
    assert sup.last == (9.0, 1.0)
    assert sup.take(40, now=0.2) == (7.0, 1.0) and sup.take(40, now=0.2) is None
    assert sup.trip() and sup.trip() is None and sup.fallbacks == 1
