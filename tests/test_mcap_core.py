"""The ROS-free MCAP core: rosbag2 schema text, writer, split bags, cut-short files, reader."""

from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.reader import read_ros2_messages

from fowt_sim.mcap_io import reader as R
from fowt_sim.mcap_io.schema import SEPARATOR, find_msg_file, message_definition, msg_dependencies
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


def write_fowt(path, n=200, dt=0.01, cmd_every=5, topics=None, **kw):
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
    with pytest.raises(FileExistsError):
        McapWriter(path)
    with pytest.raises(ValueError):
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
    csv = tmp_path / "run.csv"
    run.to_csv(csv)
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("time [s],surge [m]") and len(lines) == 201
    assert len(run.window(0.5, 1.0)) == 50


def test_read_run_names_missing_topics(tmp_path):
    path = tmp_path / "partial.mcap"
    write_fowt(path, n=20, topics=["/fowt/platform/pose", "/fowt/wave"]).close()
    with pytest.raises(R.MissingTopicsError) as exc:
        R.read_run(path)
    msg = str(exc.value)
    assert "/fowt/rotor/joint_states" in msg and "/fowt/wind" in msg and "/fowt/wave," not in msg
    with pytest.raises(FileNotFoundError):
        R.read_run(tmp_path / "nothing.mcap")
