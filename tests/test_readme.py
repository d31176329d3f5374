"""What the README promises a new user: the two set-up commands, the topic table as in code,
a short page whose links lead into the documentation. (Its commands: test_docs_commands.py.)"""

import re
from pathlib import Path

from fowt_msgs_py.topics import ALL_TOPICS, markdown_table

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_two_setup_commands_and_ci_runs_the_test_one():
    setup = README.split("## Set-up", 1)[1].split("```")[1]
    commands = [line.split("#")[0].strip() for line in setup.strip().splitlines()[1:]]
    assert commands == ["make run", "make test"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert re.search(r"^make test-all$", ci, re.M)       # both tiers: make test's and the long runs
    recipes = (ROOT / "Makefile").read_text()
    assert '-m "not long"' in re.search(r"^test: .*\n\t(.*)$", recipes, re.M)[1]
    assert "-m" not in re.search(r"^test-all: .*\n\t(.*)$", recipes, re.M)[1].split("pytest", 1)[1]


def test_topic_table_is_the_one_in_code():
    assert markdown_table() in README
    for topic in ALL_TOPICS:
        assert f"`{topic.name}`" in README


def test_short_and_every_link_leads_to_a_file():
    """At most 150 lines; the rest is in docs/, which the links reach."""
    assert README.count("\n") <= 150
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README)
    assert sum(link.startswith("docs/") for link in links) >= 10, links
    missing = [link for link in links if not (ROOT / link).is_file()]
    assert not missing, missing
