"""What the README promises a new user: the two set-up commands, the topic table as in code."""

import re
from pathlib import Path

from fowt_control.cli import COMMANDS
from fowt_msgs_py.topics import ALL_TOPICS, markdown_table

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_two_setup_commands_and_ci_runs_the_test_one():
    setup = README.split("## Set-up", 1)[1].split("```")[1]
    commands = [line.split("#")[0].strip() for line in setup.strip().splitlines()]
    assert commands == ["make run", "make test"]
    ci = (Path(__file__).resolve().parents[1] / ".ci" / "run").read_text()
    assert re.search(r"^make test$", ci, re.M)


def test_topic_table_is_the_one_in_code():
    assert markdown_table() in README
    for topic in ALL_TOPICS:
        assert f"`{topic.name}`" in README


def test_every_fowt_command_in_the_readme_exists():
    used = set(re.findall(r"fowt ([a-z][a-z-]+)", README))
    assert used - set(COMMANDS) <= {"plant", "plant_node"}, used - set(COMMANDS)
