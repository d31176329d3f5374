"""The ROS-free MCAP core: rosbag2 schema text, writer, split bags, cut-short files, reader."""

from __future__ import annotations

import contextlib
import io
import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message as McapMessage
from mcap.stream_reader import StreamReader
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.reader import read_ros2_messages

from fowt_msgs_py.checks import InputError
from fowt_sim.mcap_io import reader as R
from fowt_sim.mcap_io.definitions import SEPARATOR, find_msg_file, message_definition, msg_dependencies
from fowt_sim.mcap_io.repair import repair
from fowt_sim.mcap_io.writer import McapWriter, qos_dict, qos_to_yaml

SHARE = Path(sys.prefix) / "share"


def _msg(pkg_name: str) -> str:
    pkg, name = pkg_name.split("/")
    return (SHARE / pkg / "msg" / f"{name}.msg").read_text()


def _expected(top: str, deps: list[str]) -> str:
    """rosbag2's layout written out by hand: top text, then '\\n' + 80 '=' + 'MSG: dep' + text."""
    out = _msg(top)
    for d in deps:
        out += "\n" + "=" * 80 + "\nMSG: " + d + "\n" + _msg(d)
    return out


def test_pose_stamped_schema_is_rosbag2s_text():
    text = message_definition("geometry_msgs/msg/PoseStamped")
    # depth first, sorted: geometry_msgs/Pose (-> Point, Quaternion) before std_msgs/Header (-> Time)
    assert text == _expected("geometry_msgs/PoseStamped", [
        "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion",
        "std_msgs/Header", "builtin_interfaces/Time"])
    assert text.startswith("# A Pose with reference coordinate frame and timestamp\n")
    assert "\n\n" + "=" * 80 + "\nMSG: std_msgs/Header\n# Standard metadata" in text
    assert text.count("\n" + SEPARATOR + "\nMSG: ") == 5
    assert text.count("MSG: std_msgs/Header\n") == 1


def test_joint_state_schema_is_rosbag2s_text():
    text = message_definition("sensor_msgs/msg/JointState")
    assert text == _expected("sensor_msgs/JointState", ["std_msgs/Header",
                                                        "builtin_interfaces/Time"])
    lines = text.splitlines()
    i = lines.index("MSG: std_msgs/Header")
    assert lines[i - 1] == "=" * 80 and len(lines[i - 1]) == 80 and lines[i - 2] == ""


def test_dependencies_each_once_and_errors():
    text = message_definition("diagnostic_msgs/msg/DiagnosticArray")
    assert [ln for ln in text.splitlines() if ln.startswith("MSG: ")] == [
        "MSG: diagnostic_msgs/DiagnosticStatus", "MSG: diagnostic_msgs/KeyValue",
        "MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]
    assert msg_dependencies("int32 a\nstring[<=3] b\nPose[] p\n# Foo bar\nx/Y[4] y\n", "g") == [
        "g/Pose", "x/Y"]
    with pytest.raises(LookupError, match="no_such_msgs/msg/Thing"):
        message_definition("no_such_msgs/msg/Thing")
    with pytest.raises(ValueError):
        find_msg_file("not a type")


# ----------------------------------------------------------------------------- writing
def encoder(type_name: str):
    return serialize_dynamic(type_name, message_definition(type_name))[type_name]


def header(t: float) -> dict:
    return {"stamp": {"sec": int(t), "nanosec": int(round((t - int(t)) * 1e9))}, "frame_id": "world"}


def vec3(t, x, y, z):
    return {"header": header(t), "vector": {"x": x, "y": y, "z": z}}


def quat_pitch(theta):
    return {"x": 0.0, "y": math.sin(theta / 2), "z": 0.0, "w": math.cos(theta / 2)}


QOS = qos_to_yaml([qos_dict(depth=100)])


def write_fowt(path, n=200, dt=0.01, cmd_every=5, topics=None, bad_pose_at=None, **kw):
    enc = {t: encoder(t) for t in ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/TwistStamped",
                                   "sensor_msgs/msg/JointState", "geometry_msgs/msg/Vector3Stamped")}
    all_topics = {"/fowt/platform/pose": "geometry_msgs/msg/PoseStamped",
                  "/fowt/platform/twist": "geometry_msgs/msg/TwistStamped",
                  "/fowt/rotor/joint_states": "sensor_msgs/msg/JointState",
                  "/fowt/wave": "geometry_msgs/msg/Vector3Stamped",
                  "/fowt/wind": "geometry_msgs/msg/Vector3Stamped",
                  "/fowt/cmd/actuators": "sensor_msgs/msg/JointState"}
    topics = topics or list(all_topics)
    w = McapWriter(path, **kw)
    for t in topics:
        w.add_topic(t, all_topics[t], offered_qos_profiles=QOS, type_hash="RIHS01_" + "ab" * 32)
    t0 = 1_700_000_000_000_000_000
    for i in range(n):
        t = i * dt
        log = t0 + i * 10_000_000
        msgs = {
            "/fowt/platform/pose": {"header": header(t), "pose": {
                "position": {"x": 1 + t, "y": -t, "z": 0.1 * t}, "orientation": quat_pitch(0.001 * i)}},
            "/fowt/platform/twist": {"header": header(t), "twist": {
                "linear": {"x": 1.0, "y": -1.0, "z": 0.1}, "angular": {"x": 0.0, "y": 0.01, "z": 0.0}}},
            "/fowt/rotor/joint_states": {"header": header(t), "name": ["rotor", "blade_pitch", "generator"],
                                         "position": [t, math.radians(5.0 + 0.01 * i), 97 * t],
                                         "velocity": [12.1 * math.pi / 30, 0.0, 0.0],
                                         "effort": [0.0, 0.0, 43093.55 + 10.0 * i]},
            "/fowt/wave": vec3(t, 0.5 * math.sin(t), 0.5 * math.cos(t), math.radians(30.0)),
            "/fowt/wind": vec3(t, 14.0 + i, 0.0, 0.0),
        }
        if bad_pose_at and i in bad_pose_at:
            q = dict(zip("xyzw", bad_pose_at[i]))
            msgs["/fowt/platform/pose"]["pose"]["orientation"] = q
        if i % cmd_every == 0:
            msgs["/fowt/cmd/actuators"] = {"header": header(t), "name": ["blade_pitch", "generator"],
                                           "position": [math.radians(i / 10), 0.0], "velocity": [],
                                           "effort": [0.0, 1000.0 * i]}
        for topic, m in msgs.items():
            if topic in topics:
                w.write(topic, enc[all_topics[topic]](m), log, log - 1000)
    return w


def test_written_file_reads_back_with_mcap_ros2(tmp_path):
    path = tmp_path / "run.mcap"
    write_fowt(path, n=50).close()
    msgs = list(read_ros2_messages(str(path)))
    wind = [m for m in msgs if m.channel.topic == "/fowt/wind"]
    assert [m.ros_msg.vector.x for m in wind] == [14.0 + i for i in range(50)]
    assert wind[3].ros_msg.header.stamp.nanosec == 30_000_000
    assert wind[3].log_time_ns - wind[3].publish_time_ns == 1000
    js = [m.ros_msg for m in msgs if m.channel.topic == "/fowt/rotor/joint_states"]
    assert list(js[7].name) == ["rotor", "blade_pitch", "generator"] and js[7].effort[2] == 43093.55 + 70.0
    with open(path, "rb") as fh:
        r = make_reader(fh)
        assert r.get_header().profile == "ros2"
        s = r.get_summary()
        assert s.statistics.message_count == len(msgs) == 50 * 5 + 10
        assert s.statistics.chunk_count >= 1 and len(s.chunk_indexes) == s.statistics.chunk_count
        for ch in s.channels.values():
            assert ch.message_encoding == "cdr"
            assert s.schemas[ch.schema_id].encoding == "ros2msg"
            assert yaml.safe_load(ch.metadata["offered_qos_profiles"])[0]["reliability"] == "reliable"
            assert ch.metadata["topic_type_hash"] == "RIHS01_" + "ab" * 32
        md = [m for m in r.iter_metadata() if m.name == "rosbag2"]
        meta = yaml.safe_load(md[0].metadata["serialized_metadata"])
    assert meta["storage_identifier"] == "mcap" and meta["message_count"] == 260
    assert meta["relative_file_paths"] == ["run.mcap"]
    assert {t["topic_metadata"]["name"]: t["message_count"]
            for t in meta["topics_with_message_count"]}["/fowt/cmd/actuators"] == 10
    assert R.is_complete(path)


def test_split_directory_with_metadata_yaml(tmp_path):
    out = tmp_path / "bag"
    w = write_fowt(out, n=400, max_bag_size=20_000, chunk_size=4096)
    w.close()
    files = sorted(p.name for p in out.iterdir())
    assert "metadata.yaml" in files
    mcaps = R.bag_files(out)
    assert len(mcaps) >= 3
    assert [p.name for p in mcaps] == [f"bag_{i}.mcap" for i in range(len(mcaps))]
    info = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["relative_file_paths"] == [p.name for p in mcaps]
    assert info["message_count"] == sum(f["message_count"] for f in info["files"]) == 400 * 5 + 80
    for p in mcaps:                                        # every file complete on its own
        assert R.is_complete(p)
        assert len(list(read_ros2_messages(str(p)))) > 0
    winds = [m.msg.vector.x for m in R.read_messages(out, ["/fowt/wind"])]
    assert winds == [14.0 + i for i in range(400)]

    dur = tmp_path / "dur.mcap"                             # by duration: 1 s per file
    write_fowt(dur, n=350, max_bag_duration=1.0).close()
    d = tmp_path / "dur"
    assert [p.name for p in R.bag_files(d)] == ["dur_0.mcap", "dur_1.mcap", "dur_2.mcap", "dur_3.mcap"]
    assert R.topic_counts(d)["/fowt/wave"] == 350


def test_cut_short_file_reads_up_to_its_last_chunk(tmp_path):
    path = tmp_path / "live.mcap"
    w = write_fowt(path, n=100, topics=["/fowt/wind"], chunk_size=1 << 30, flush_interval=3600)
    w.flush()                                              # 100 messages in a closed chunk
    enc = encoder("geometry_msgs/msg/Vector3Stamped")
    for i in range(100, 130):                              # in the open chunk: lost on a kill
        w.write("/fowt/wind", enc(vec3(i * 0.01, 14.0 + i, 0, 0)), 2_000_000_000_000_000_000 + i)
    killed = tmp_path / "killed.mcap"
    shutil.copy(path, killed)                              # the file as a SIGKILL leaves it
    w.close()
    assert not R.is_complete(killed)
    assert [m.msg.vector.x for m in R.read_messages(killed)] == [14.0 + i for i in range(100)]
    # a complete file cut in the middle of its second chunk keeps the first chunk
    two = tmp_path / "two.mcap"
    w2 = write_fowt(two, n=100, topics=["/fowt/wind"], chunk_size=1 << 30, flush_interval=3600)
    w2.flush()
    size_one = two.stat().st_size
    for i in range(100, 200):
        w2.write("/fowt/wind", enc(vec3(i * 0.01, 14.0 + i, 0, 0)), 2_000_000_000_000_000_000 + i)
    w2.close()
    data = two.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: size_one + (len(data) - size_one) // 3])
    assert len(list(R.iter_raw(cut))) == 100


def test_flush_interval_closes_chunks(tmp_path, monkeypatch):
    from fowt_sim.mcap_io import writer as W

    now = [0.0]
    monkeypatch.setattr(W.time, "monotonic", lambda: now[0])
    path = tmp_path / "tick.mcap"
    w = write_fowt(path, n=10, topics=["/fowt/wind"], flush_interval=0.5)
    size = path.stat().st_size
    now[0] = 0.4
    w.tick()                                               # younger than 0.5 s: kept open
    assert path.stat().st_size == size and list(R.iter_raw(path)) == []
    now[0] = 0.6
    w.tick()                                               # nothing arriving: tick closes it
    assert path.stat().st_size > size
    assert len(list(R.iter_raw(path))) == 10
    enc = encoder("geometry_msgs/msg/Vector3Stamped")
    w.write("/fowt/wind", enc(vec3(0.1, 1.0, 0, 0)), 1)
    now[0] = 1.2
    w.write("/fowt/wind", enc(vec3(0.2, 2.0, 0, 0)), 2)   # a write closes a chunk 0.5 s old
    assert len(list(R.iter_raw(path))) == 12
    w.close()


def test_writer_refuses_bad_use(tmp_path):
    path = tmp_path / "a.mcap"
    w = McapWriter(path)
    with pytest.raises(KeyError):
        w.write("/nope", b"\x00\x01\x00\x00", 1)
    w.close()
    w.close()                                              # idempotent
    with pytest.raises(InputError, match="a.mcap exists"):
        McapWriter(path)
    with pytest.raises(InputError, match="at least 1024 bytes"):
        McapWriter(tmp_path / "b.mcap", max_bag_size=10)


# ----------------------------------------------------------------------------- FOWT runs
def test_read_run_aligns_in_paper_units(tmp_path):
    path = tmp_path / "run.mcap"
    write_fowt(path, n=200, cmd_every=5).close()
    run = R.read_run(path)
    assert len(run) == 200 and run.dt == pytest.approx(0.01)
    np.testing.assert_allclose(run.time, np.arange(200) * 0.01, atol=1e-9)
    np.testing.assert_allclose(run["surge"], 1 + run.time)
    np.testing.assert_allclose(run["pitch"], np.degrees(0.001 * np.arange(200)), atol=1e-9)
    np.testing.assert_allclose(run["roll"], 0.0, atol=1e-12)
    np.testing.assert_allclose(run["rotor_speed"], 12.1)
    # the joint state at t_k carries what was applied over [t_k-1, t_k); a run's column k is
    # the input over [t_k, t_k+1): the reader moves the actuators one sample earlier
    lead = np.minimum(np.arange(200) + 1, 199)
    np.testing.assert_allclose(run["blade_pitch"], 5.0 + 0.01 * lead, atol=1e-9)
    np.testing.assert_allclose(run["generator_torque"], 43.09355 + 0.01 * lead, atol=1e-9)
    np.testing.assert_allclose(run["wave_heading"], 30.0)
    np.testing.assert_allclose(run["wave_elevation"], 0.5 * np.sin(run.time), atol=1e-12)
    np.testing.assert_allclose(run["wind_speed"], 14.0 + np.arange(200))
    np.testing.assert_allclose(run["pitch_rate"], np.degrees(0.01))
    np.testing.assert_allclose(run["heave_rate"], 0.1)
    held = (np.arange(200) // 5) * 5                       # commands at 20 Hz: previous-value hold
    np.testing.assert_allclose(run["blade_pitch_cmd"], held / 10, atol=1e-9)
    np.testing.assert_allclose(run["generator_torque_cmd"], held * 1.0)
    assert run.units["generator_torque"] == "kN*m" and run.units["rotor_speed"] == "rpm"
    assert len(run.window(0.5, 1.0)) == 50


def test_read_run_names_missing_topics(tmp_path):
    path = tmp_path / "partial.mcap"
    write_fowt(path, n=20, topics=["/fowt/platform/pose", "/fowt/wave"]).close()
    with pytest.raises(R.MissingTopicsError) as exc:
        R.read_run(path)
    msg = str(exc.value)
    assert "/fowt/rotor/joint_states" in msg and "/fowt/wind" in msg and "/fowt/wave," not in msg
    with pytest.raises(R.McapFileError, match="nothing.mcap: no such recording"):
        R.read_run(tmp_path / "nothing.mcap")


# ----------------------------------------------------------------------------- damaged files
def chunk_layout(path):
    """(offset, length, messages) of every chunk: the offsets from the file's summary, the
    messages counted by mcap's own stream reader on each chunk's bytes."""
    data = path.read_bytes()
    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
    out = []
    for c in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        piece = io.BytesIO(data[c.chunk_start_offset:c.chunk_start_offset + c.chunk_length])
        n = 0
        with contextlib.suppress(EndOfFile):               # a chunk is not a whole file
            for r in StreamReader(piece, skip_magic=True).records:
                n += isinstance(r, McapMessage)
        out.append((c.chunk_start_offset, c.chunk_length, n))
    return out


def winds(path):
    return [m.msg.vector.x for m in R.read_messages(path, ["/fowt/wind"])]


def one_warning(caplog, *words):
    lines = [r.getMessage() for r in caplog.records if r.name.startswith("fowt_sim.mcap_io")]
    assert len(lines) == 1, lines
    assert all(w in lines[0] for w in words), (lines[0], words)
    return lines[0]


@pytest.mark.parametrize("compression", ["none", "zstd"])
def test_flipped_bytes_stop_at_the_named_chunk(tmp_path, caplog, compression):
    path = tmp_path / "run.mcap"
    write_fowt(path, n=300, topics=["/fowt/wind"], chunk_size=2048, compression=compression).close()
    chunks = chunk_layout(path)
    assert len(chunks) >= 4
    k = len(chunks) // 2
    offset, length, _ = chunks[k]
    data = bytearray(path.read_bytes())
    for i in range(offset + length // 2, offset + length // 2 + 50):    # 50 bytes inside chunk k
        data[i] ^= 0x5A
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    before = sum(c[2] for c in chunks[:k])
    assert winds(bad) == [14.0 + i for i in range(before)]             # nothing wrong, nothing after
    one_warning(caplog, f"{bad}: chunk at byte {offset}", f"recovered {before:,} messages")
    assert not R.is_complete(bad) and R.is_complete(path)


def test_flipped_bytes_in_a_run_leave_no_wrong_value(tmp_path, caplog):
    path = tmp_path / "run.mcap"
    write_fowt(path, n=400, chunk_size=8192).close()
    good = R.read_run(path)
    chunks = chunk_layout(path)
    offset, length, _ = chunks[2]
    data = bytearray(path.read_bytes())
    for i in range(offset + 100, offset + 150):
        data[i] ^= 0xFF
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    run = R.read_run(bad)
    assert 0 < len(run) < len(good)
    for name in run.names:                         # every row kept is the undamaged one
        np.testing.assert_array_equal(run[name][:-1], good[name][:len(run) - 1])
    one_warning(caplog, f"at byte {offset}")


def test_truncated_file_recovers_every_complete_chunk(tmp_path, caplog):
    path = tmp_path / "run.mcap"
    write_fowt(path, n=300, topics=["/fowt/wind", "/fowt/wave"], chunk_size=3000).close()
    chunks = chunk_layout(path)
    data = path.read_bytes()
    end_of_data = chunks[-1][0] + chunks[-1][1]
    cuts = [8, 20, chunks[1][0], chunks[1][0] + 5, chunks[2][0] + chunks[2][1] // 2,
            chunks[-1][0] + chunks[-1][1] - 1, len(data) - 30]
    for cut in cuts:
        caplog.clear()
        cut_file = tmp_path / f"cut{cut}.mcap"
        cut_file.write_bytes(data[:cut])
        expected = sum(c[2] for c in chunks if c[0] + c[1] <= cut)
        if cut > end_of_data:
            expected = sum(c[2] for c in chunks)
        assert len(list(R.iter_raw(cut_file))) == expected, cut
        one_warning(caplog, f"{cut_file}: no footer (truncated at byte", f"recovered {expected:,} messages")
        (report,) = R.check(cut_file)
        assert not report.complete and report.messages == expected


def test_the_warning_gives_the_recovered_seconds(tmp_path, caplog):
    path = tmp_path / "run.mcap"
    write_fowt(path, n=200, topics=["/fowt/wind"], chunk_size=1500).close()
    chunks = chunk_layout(path)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:chunks[3][0] + 10])
    n = sum(c[2] for c in chunks[:3])
    assert len(list(R.iter_raw(cut))) == n
    # messages are 10 ms apart in log time: n messages span (n - 1) * 0.01 s
    line = one_warning(caplog, f"recovered {n:,} messages, 0-{(n - 1) * 0.01:.1f} s")
    assert line.count("\n") == 0


@pytest.mark.parametrize("content,why", [(b"", "empty"), (b"\x89MC", "too short"),
                                         (b"time [s],pitch [deg]\n0,1\n", "bad magic"),
                                         (bytes(range(256)) * 10, "bad magic")])
def test_non_mcap_files_are_refused_naming_the_file(tmp_path, content, why):
    path = tmp_path / "x.mcap"
    path.write_bytes(content)
    for read in (lambda p: list(R.iter_raw(p)), R.read_run, R.check):
        with pytest.raises(R.McapFileError) as exc:
            read(path)
        assert str(exc.value) == f"{path}: not an MCAP file ({why})"


def test_zero_quaternion_rows_are_left_out_with_one_warning(tmp_path, caplog):
    path = tmp_path / "run.mcap"
    write_fowt(path, n=100, bad_pose_at={10: (0.0, 0.0, 0.0, 0.0), 20: (math.nan, 0, 0, 1.0)}).close()
    run = R.read_run(path)
    assert len(run) == 98
    assert 0.1 not in run.time and 0.2 not in np.round(run.time, 9)
    np.testing.assert_allclose(run["pitch"][:10], np.degrees(0.001 * np.arange(10)), atol=1e-9)
    one_warning(caplog, f"{path}: /fowt/platform/pose: 2 pose(s) left out, quaternion not a rotation "
                "(first: message 10, log time "
                f"{(1_700_000_000_000_000_000 + 10 * 10_000_000) / 1e9:.6f} s, zero quaternion "
                "(squared norm 0, need 1 +- 0.01))")


def test_non_unit_quaternion_rows_are_left_out_and_near_unit_ones_normalised(tmp_path, caplog):
    """The nodes' rule (convert.orientation_from_msg): within 1 +- 0.01 squared norm a
    quaternion is normalised, beyond it the pose is refused (here: left out, named)."""
    path = tmp_path / "run.mcap"
    half = math.sqrt(0.5)                   # roll 90 deg, then scaled
    write_fowt(path, n=50, bad_pose_at={5: (0.0, 0.0, 0.0, 2.0), 7: (half * 1.004, 0, 0, half * 1.004),
                                        30: (0.0, 0.0, 0.0, 0.5)}).close()
    run = R.read_run(path)
    assert len(run) == 48
    assert not np.isin(np.round(run.time, 9), [0.05, 0.3]).any()
    np.testing.assert_allclose(run["roll"][run.time.round(9) == 0.07], [90.0], atol=1e-9)
    one_warning(caplog, "/fowt/platform/pose: 2 pose(s) left out",
                "first: message 5,", "not a unit quaternion (squared norm 4, need 1 +- 0.01)")


# ----------------------------------------------------------------------------- repair
def killed_copy(tmp_path, n=250):
    """A file as a killed recorder leaves it: chunks flushed, no summary, a chunk cut short."""
    path = tmp_path / "live.mcap"
    w = write_fowt(path, n=n, chunk_size=4000)
    w.flush()
    w.write("/fowt/wind", encoder("geometry_msgs/msg/Vector3Stamped")(vec3(9.0, 1.0, 0, 0)), 3)
    data = path.read_bytes()
    killed = tmp_path / "killed.mcap"
    killed.write_bytes(data + data[100:180])                 # the start of a chunk never finished
    w.close()
    return killed, n * 5 + (n + 4) // 5


def test_repair_opens_with_the_standard_reader_and_rosbags(tmp_path, caplog):
    from rosbags.rosbag2 import Reader as RosbagsReader

    killed, n = killed_copy(tmp_path)
    with open(killed, "rb") as fh, pytest.raises(Exception):  # noqa: B017 - what users saw
        make_reader(fh).get_summary()
    original = killed.read_bytes()
    out = tmp_path / "repaired.mcap"
    report = repair(killed, out)
    assert killed.read_bytes() == original                    # the input is left alone
    assert not report.complete and report.messages == n and "no footer" in report.problem
    with open(out, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        summary = reader.get_summary()
        msgs = list(reader.iter_messages())
    assert summary.statistics.message_count == len(msgs) == n
    assert [m.data for _, _, m in msgs] == [m.data for m in R.iter_raw(killed)]
    assert R.is_complete(out)
    ros_msgs = list(read_ros2_messages(str(out)))
    assert len(ros_msgs) == n
    with RosbagsReader(out) as bag:
        assert bag.message_count == n
        assert {c.topic for c in bag.connections} == {c.topic for _, c, _ in msgs}
        assert sum(1 for _ in bag.messages()) == n
    assert R.read_run(out).time.size == 250
    in_place = tmp_path / "again.mcap"
    in_place.write_bytes(original)
    repair(in_place)
    assert R.is_complete(in_place) and len(list(R.iter_raw(in_place))) == n
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_repair_leaves_complete_and_refused_files_alone(tmp_path, monkeypatch):
    import fowt_sim.mcap_io.repair as repair_mod

    path = tmp_path / "run.mcap"
    write_fowt(path, n=20).close()
    before = path.read_bytes()
    assert repair(path).complete and path.read_bytes() == before
    garbage = tmp_path / "g.mcap"
    garbage.write_bytes(b"garbage" * 10)
    with pytest.raises(R.McapFileError, match="not an MCAP file"):
        repair(garbage)
    killed, _ = killed_copy(tmp_path)
    original = killed.read_bytes()

    def fail(*args, **kwargs):
        raise OSError("disk full")
    monkeypatch.setattr(repair_mod.McapWriter, "write", fail)
    with pytest.raises(InputError, match=r"killed.mcap: cannot write \(disk full\)"):
        repair(killed)
    assert killed.read_bytes() == original
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.mcap", "killed.mcap", "live.mcap",
                                                          "run.mcap"]


# ----------------------------------------------------------------------------- command line
@pytest.mark.parametrize("content", [b"", b"time,pitch\n0,1\n", bytes(range(256)) * 4])
def test_commands_refuse_a_non_mcap_file_in_one_line(tmp_path, capsys, content):
    from fowt_control.cli import main

    bad = tmp_path / "x.mcap"
    bad.write_bytes(content)
    good = tmp_path / "good.mcap"
    write_fowt(good, n=20).close()
    for argv in (["identify", str(bad), "--out", str(tmp_path / "p.yaml")],
                 ["validate", str(bad), "--params", "nrel5mw_itibarge.yaml"],
                 ["replay", str(bad)],
                 ["analyze", "compare", str(good), str(bad)]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"{bad}: not an MCAP file" in err[0], (argv, err)


def test_record_repair_command(tmp_path, capsys):
    from fowt_control.cli import main

    killed, n = killed_copy(tmp_path)
    out = tmp_path / "fixed.mcap"
    assert main(["record", "--repair", str(killed), "-o", str(out)]) == 0
    line = capsys.readouterr().out.strip().splitlines()
    assert len(line) == 1 and line[0].startswith(f"repaired {killed}: no footer")
    assert f"recovered {n:,} messages" in line[0] and str(out) in line[0]
    assert R.is_complete(out)
    assert main(["record", "--repair", str(killed), "-o", str(out)]) == 2       # exists
    assert "exists" in capsys.readouterr().err
    assert main(["record", "--repair", str(out)]) == 0
    assert "nothing to repair" in capsys.readouterr().out
