"""The turbine markers (fowt_msgs_py.markers) and the shipped Foxglove layout (no ROS graph)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from fowt_msgs_py import markers, rotation, topics

REPO = Path(__file__).resolve().parent.parent
LAYOUT = REPO / "src" / "fowt_sim" / "foxglove" / "fowt_run.json"
LEVEL = (0.0, 0.0, 0.0, 1.0)


def _parts(position=(0.0, 0.0, 0.0), orientation=LEVEL, azimuth=0.0) -> dict:
    return {p.name: p for p in markers.turbine_parts(position, orientation, azimuth)}


def test_the_barge_is_the_platform_pose_and_the_tower_stands_on_it():
    q = (0.0, math.sin(math.radians(5)), 0.0, math.cos(math.radians(5)))     # pitch 10 deg
    parts = _parts((3.0, -1.0, 0.5), q)
    assert parts["barge"].position == (3.0, -1.0, 0.5) and parts["barge"].orientation == q
    # the tower's middle, 43.8 m up its axis, leans 10 deg downwind (+x) with the platform
    x, y, z = parts["tower"].position
    assert x == pytest.approx(3.0 + 43.8 * math.sin(math.radians(10)))
    assert z == pytest.approx(0.5 + 43.8 * math.cos(math.radians(10)))
    assert y == pytest.approx(-1.0)
    assert parts["tower"].scale[2] == 87.6 and parts["rotor"].scale[:2] == (126.0, 126.0)


def test_the_rotor_turns_with_the_azimuth_about_the_shaft():
    up = _parts(azimuth=0.0)["blade 1"].position
    assert up == pytest.approx((-5.0, 0.0, 90.0 + 30.75))
    # a quarter turn about +x takes the blade from +z to -y
    quarter = _parts(azimuth=math.pi / 2)["blade 1"].position
    assert quarter == pytest.approx((-5.0, -30.75, 90.0))
    # the disc's axis (a cylinder's local z) lies along the shaft whatever the azimuth
    for azimuth in (0.0, 1.0, 4.0):
        axis = rotation.rotate(_parts(azimuth=azimuth)["rotor"].orientation, (0.0, 0.0, 1.0))
        assert abs(axis[0]) == pytest.approx(1.0)


def _script_fields(layout: dict) -> dict[str, set[str]]:
    """Output topic -> the fields of its `Output` type, of each user script, whose inputs are
    recorded topics."""
    fields = {}
    for node in layout["userNodes"].values():
        source = node["sourceCode"]
        for topic in json.loads(re.search(r"export const inputs = (\[.*?\]);", source).group(1)):
            assert topic in {t.name for t in topics.ALL_TOPICS}, (node["name"], topic)
        output = re.search(r'export const output = "(/studio_script/\w+)";', source).group(1)
        declared = re.search(r"type Output = \{(.*?)\};", source, re.S).group(1)
        fields[output] = set(re.findall(r"(\w+): number", declared))
    return fields


def _topic_field(path: str) -> tuple[str, str]:
    return re.match(r"(/[\w/]+)\.?(\w*)", path).groups()


def test_the_layout_plots_recorded_topics():
    layout = json.loads(LAYOUT.read_text())
    paths = [p["value"] for cfg in layout["configById"].values() for p in cfg.get("paths", [])]
    assert len(paths) == 8, paths
    scripts = _script_fields(layout)
    for path in paths:
        topic, field = _topic_field(path)
        assert topic in {t.name for t in topics.ALL_TOPICS} or field in scripts.get(topic, ()), path
    # x = simulated time `t` of the y value's own script topic: Foxglove pairs x and y by
    # message, so x from another topic would not line up
    for key, cfg in layout["configById"].items():
        if key.startswith("Plot"):
            assert cfg["xAxisVal"] == "custom", key
            x_topic, x_field = _topic_field(cfg["xAxisPath"]["value"])
            assert x_field == "t" and "t" in scripts.get(x_topic, ()), key
            assert {_topic_field(p["value"])[0] for p in cfg["paths"]} == {x_topic}, key
    panels = {key.split("!")[0] for key in layout["configById"]}
    assert panels == {"Plot", "3D"}
    assert any(topics.MARKERS.name in json.dumps(cfg) for key, cfg in layout["configById"].items()
               if key.startswith("3D"))
