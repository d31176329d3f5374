"""A recording as the scenario replays it (a wave or wind file that is an MCAP recording):
`mcap_io.read_run`, handed to `core.scenario.Scenario` by the layers that take user files, so
the core imports no MCAP reader."""

from __future__ import annotations


def read_recording(path):
    """The recording's `.time` and `.columns` (mcap_io.reader.Run)."""
    # imported on first use: a node that replays no file starts without the MCAP reader
    from .mcap_io.reader import read_run

    return read_run(path)
