"""The bulk reader (mcap_io.bulk, mcap_io.cdr) against mcap_ros2's decoder, message by message."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from support import assert_bulk_decodes_as_mcap_ros2
from test_mcap_core import encoder, header, write_fowt

from fowt_sim.mcap_io import bulk, cdr
from fowt_sim.mcap_io.scan import McapFileError


def _odd_messages(w) -> None:
    """What the plant never writes but a recording may hold: names missing, other frames,
    arrays of other lengths, a big-endian message (decoded one by one)."""
    js, pose = encoder("sensor_msgs/msg/JointState"), encoder("geometry_msgs/msg/PoseStamped")
    log = 1_800_000_000_000_000_000
    w.write("/fowt/rotor/joint_states", js({"header": header(9.0), "name": [], "position": [1.0, 2.0, 3.0],
                                            "velocity": [4.0], "effort": []}), log)
    w.write("/fowt/rotor/joint_states", js({"header": {**header(9.5), "frame_id": "platform"},
                                            "name": ["generator", "rotor"], "position": [],
                                            "velocity": [5.0, 6.0], "effort": [7.0, 8.0]}), log + 1)
    w.write("/fowt/platform/pose", pose({"header": {**header(9.7), "frame_id": "a_longer_frame"},
                                         "pose": {"position": {"x": -1.5}, "orientation": {"w": 1.0}}}),
            log + 2)
    big_endian = (b"\x00\x00\x00\x00" + struct.pack(">iiI", 10, 5, 6) + b"world\x00" + b"\x00" * 6
                  + struct.pack(">7d", 1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0))
    w.write("/fowt/platform/pose", big_endian, log + 3)


def test_every_message_decodes_as_mcap_ros2_decodes_it(tmp_path):
    path = tmp_path / "run.mcap"
    w = write_fowt(path, n=300, cmd_every=3)
    _odd_messages(w)
    w.close()
    assert assert_bulk_decodes_as_mcap_ros2(path) == 300 * 5 + 100 + 4
    pose = bulk.read_tables(path, ["/fowt/platform/pose"])["/fowt/platform/pose"]
    assert len(pose.groups) == 3                  # world, a_longer_frame, the big-endian one
    assert pose.column("pose.position.x")[-2:].tolist() == [-1.5, 1.0]


def test_unchunked_and_split_files_read_alike(tmp_path):
    one, split = tmp_path / "one.mcap", tmp_path / "split"
    write_fowt(one, n=120, compression="none", chunk_size=1 << 30).close()
    write_fowt(split, n=120, max_bag_size=4096).close()
    a = bulk.read_tables(one, ["/fowt/wind"])["/fowt/wind"]
    b = bulk.read_tables(split, ["/fowt/wind"])["/fowt/wind"]
    assert len(list(split.glob("*.mcap"))) > 2
    assert a.column("vector.x").tolist() == b.column("vector.x").tolist() == [14.0 + i for i in range(120)]
    assert (a.stamp_ns() == np.arange(120) * 10_000_000).all()


def test_a_message_index_that_lies_changes_no_value(tmp_path, caplog, monkeypatch):
    """The message indexes are not CRC-checked: where they disagree with the chunk they
    index, the file is framed record by record (and the data section CRC warns)."""
    from mcap.reader import make_reader

    path = tmp_path / "run.mcap"
    write_fowt(path, n=100, compression="none", chunk_size=4096).close()
    walked = []
    monkeypatch.setattr(bulk, "_walk", lambda *a, walk=bulk._walk: walked.append(1) or walk(*a))
    good = bulk.read_tables(path, ["/fowt/wind"])["/fowt/wind"].column("vector.x")
    assert good.tolist() == [14.0 + i for i in range(100)] and len(walked) == 1     # the first chunk
    with open(path, "rb") as fh:
        last = max(make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    data = bytearray(path.read_bytes())
    at = min(last.message_index_offsets.values())            # a message index of the last chunk
    struct.pack_into("<Q", data, at + 9 + 6 + 8, 9)         # its first entry's offset
    path.write_bytes(bytes(data))
    walked.clear()
    assert bulk.read_tables(path, ["/fowt/wind"])["/fowt/wind"].column("vector.x").tolist() == good.tolist()
    assert len(walked) > 1
    assert "data section CRC mismatch" in caplog.text


def test_a_message_cut_short_is_named(tmp_path):
    path = tmp_path / "run.mcap"
    w = write_fowt(path, n=5, topics=["/fowt/wave"])
    w.write("/fowt/wave", encoder("geometry_msgs/msg/Vector3Stamped")(
        {"header": header(1.0), "vector": {"x": 1.0}})[:20], 10**18)
    w.close()
    with pytest.raises(McapFileError, match=r"/fowt/wave message of 20 bytes does not decode as "
                                            r"geometry_msgs/msg/Vector3Stamped"):
        bulk.read_tables(path, ["/fowt/wave"])
    with pytest.raises(cdr.CdrError):
        cdr.layout("geometry_msgs/msg/Vector3Stamped", b"\x00\x01\x00\x00" + b"\x00" * 8)
