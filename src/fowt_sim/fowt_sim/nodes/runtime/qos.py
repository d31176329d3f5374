"""QoS of a node's writers faster than real time."""

from __future__ import annotations

from rclpy.qos import HistoryPolicy

from fowt_msgs_py import topics

FAST_DEPTH = 2000          # writer history of the outputs in fast/lockstep (see deep_qos)


def deep_qos(topic, mode: str):
    """The topic table's QoS; faster than real time with KEEP_ALL history. A reliable keep-last
    writer drops its oldest unacknowledged sample when its history is full, so a reader that
    lags (a recorder, a test) would lose samples; a keep-all writer blocks instead, and the run
    slows to its slowest reliable reader. Realtime keeps keep-last: a slow reader must not
    stall the real-time loop. History is not part of QoS matching."""
    profile = topics.qos_profile(topic)
    if mode != "realtime":
        profile.history = HistoryPolicy.KEEP_ALL
        profile.depth = max(profile.depth, FAST_DEPTH)
    return profile
