"""An input's samples by stamp (no ROS here): what the plant's supervision and the controller's
hub wind keep of a disturbance topic until a step or tick takes it."""

from __future__ import annotations


class StampBuffer:
    """Samples by stamp (ns): the one of a stamp, the one holding at a stamp, the newest."""

    # Samples kept before `drop_before` drops any: a few late ones stay for a reader that is
    # behind, without pruning on every sample.
    KEEP = 64

    def __init__(self):
        self.by_stamp: dict[int, object] = {}
        self.newest = None
        self.newest_stamp = -1

    def put(self, stamp_ns: int, value) -> None:
        self.by_stamp[stamp_ns] = value
        if stamp_ns >= self.newest_stamp:
            self.newest, self.newest_stamp = value, stamp_ns

    def get(self, stamp_ns: int):
        return self.by_stamp.get(stamp_ns)

    def holding(self, stamp_ns: int):
        """The sample holding at stamp_ns (the newest stamped at or before it, else the oldest)
        once one stamped at or after it has come (a sender sends in stamp order); else None."""
        if self.newest_stamp < stamp_ns or not self.by_stamp:
            return None
        held = max((s for s in self.by_stamp if s <= stamp_ns), default=min(self.by_stamp))
        self.drop_before(held)
        return self.by_stamp[held]

    def drop_before(self, stamp_ns: int) -> None:
        """Forget the samples stamped before stamp_ns, once more than KEEP are kept."""
        if len(self.by_stamp) > self.KEEP:
            for key in [k for k in self.by_stamp if k < stamp_ns]:
                del self.by_stamp[key]

    def keep_newest(self) -> None:
        """For a reader of the newest sample only (on system time): the older ones may go."""
        self.drop_before(self.newest_stamp)
