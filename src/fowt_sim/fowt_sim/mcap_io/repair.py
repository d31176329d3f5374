"""Rewrite a cut-short or damaged recording as a complete rosbag2 MCAP file.

What `scan` recovers (every message up to the first problem, with its schema, channel,
QoS metadata, times and sequence number) is written again by `McapWriter`, which adds what
a killed recorder never wrote: the chunk and message indexes, statistics, the `rosbag2`
metadata record, the summary and the footer. The result opens with mcap's standard reader
and with rosbags. The output is written to a temporary file next to it and renamed over
the target only when complete, so a failure never costs the original.
"""

from __future__ import annotations

import os
from pathlib import Path

from fowt_msgs_py.checks import user_file

from .scan import FileReport, McapFileError, scan_messages
from .writer import McapWriter


def repair(path, output=None, *, overwrite: bool = False) -> FileReport:
    """Rewrite `path` (in place, or to `output`) with a summary and footer.

    Returns the report of what was wrong and what was recovered; a complete file is left
    as it is (`report.complete`). Raises McapFileError for a file that is missing or not
    MCAP, or when `output` exists and not `overwrite`.
    """
    src = Path(path)
    if not src.exists():
        raise McapFileError(f"{src}: no such recording")
    if not src.is_file():
        raise McapFileError(f"{src}: not a file (repair takes one .mcap file of a recording)")
    dst = Path(output) if output is not None else src
    if dst != src and dst.exists() and not overwrite:
        raise McapFileError(f"{dst}: the output file exists")
    tmp = dst.with_name(f".{dst.name}.repair-{os.getpid()}")
    report = FileReport(src)
    try:
        with user_file(dst):
            _rewrite(src, tmp, report)
            if report.complete:
                tmp.unlink()
            else:
                os.replace(tmp, dst)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return report


def _rewrite(src: Path, tmp: Path, report: FileReport) -> None:
    writer = McapWriter(tmp, overwrite=True)
    try:
        for m in scan_messages(src, report):
            if m.topic not in writer.topics:
                if m.schema is None or m.schema.encoding != "ros2msg":
                    raise McapFileError(f"{src}: topic {m.topic} has no ros2msg schema: "
                                        "not a rosbag2 recording this tool can repair")
                meta = m.channel.metadata
                writer.add_topic(m.topic, m.schema.name,
                                 offered_qos_profiles=meta.get("offered_qos_profiles", ""),
                                 type_hash=meta.get("topic_type_hash", ""),
                                 definition=m.schema.data.decode("utf-8"),
                                 serialization_format=m.channel.message_encoding)
            writer.write(m.topic, m.data, m.log_time_ns, m.publish_time_ns, m.sequence)
        writer.custom_data["repaired"] = report.problem or "complete"
    finally:
        writer.close()
