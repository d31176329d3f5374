"""The documentation site: `make docs` builds it (warnings as errors, internal links checked),
its generated tables come from the code, and in a browser its index, a tutorial and the
model's page show no broken image or link and their equations typeset."""

from __future__ import annotations

import html
import os
import re
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest
from support import ROOT, probed

DOCS = ROOT / "docs"
# Half a minute of Sphinx and Chromium, and no module of src: `make test-all` (and `make docs`)
pytestmark = pytest.mark.long


def sphinx(builder: str, out: Path) -> None:
    env = dict(os.environ, MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", builder,
                           "-d", str(out / "doctrees"), str(DOCS), str(out / builder)],
                          capture_output=True, text=True, timeout=900, env=env)
    assert done.returncode == 0, f"sphinx -b {builder}:\n{done.stderr[-4000:]}"


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """One build for the module, as `make docs` does it: html, then linkcheck on its doctrees."""
    out = tmp_path_factory.mktemp("docs")
    sphinx("html", out)
    sphinx("linkcheck", out)
    return out / "html"


def plain(text: str) -> str:
    """Text as a page shows it, compared with the code's: no markup, straight quotes, one space."""
    text = text.replace("`", "").replace("\u2019", "'").replace("\u201c", '"').replace("\u201d", '"')
    return " ".join(text.split())


def text_of(page: Path) -> str:
    return plain(re.sub(r"<[^>]+>", "", html.unescape(page.read_text())))


def test_the_makefile_builds_as_this_test_does():
    recipe = re.search(r"^docs: .*\n((?:\t.*\n)+)", (ROOT / "Makefile").read_text(), re.M)[1]
    assert "-W --keep-going" in recipe and "-b html" in recipe and "-b linkcheck" in recipe
    assert "docs/_build/html" in recipe


def test_generated_tables_hold_what_the_code_says(site):
    from fowt_control.cli import COMMANDS
    from fowt_control.nodes.controller_table import CONTROLLER_PARAMETERS
    from fowt_msgs_py.topics import ALL_TOPICS
    from fowt_sim.core.schema import TERMS
    from fowt_sim.nodes.plant_node import PLANT_PARAMETERS

    topics = text_of(site / "reference" / "topics.html")
    assert all(t.name in topics and t.type in topics for t in ALL_TOPICS)
    nodes = text_of(site / "reference" / "nodes.html")
    for specs in (PLANT_PARAMETERS, CONTROLLER_PARAMETERS):
        assert all(name in nodes and plain(spec.description) in nodes for name, spec in specs.items())
    commands = text_of(site / "reference" / "commands.html")
    assert all(f"fowt {name}" in commands for name in COMMANDS)
    assert "--exchange-period" in commands and "--allow-prior" in commands     # options, from parsers
    keys = text_of(site / "reference" / "parameter-file.html")
    assert all(t.name in keys for terms in TERMS.values() for t in terms)
    api = text_of(site / "api" / "fowt_sim.html")
    assert "fowt_sim.core.model" in api and "Apache-2.0" in api


# What the browser loaded, once MathJax has typeset.
SEEN = """({images: [...document.images].map(i => [i.src, i.naturalWidth]),
           links: [...document.querySelectorAll("a[href]")].map(a => a.href),
           math: document.querySelectorAll("mjx-container").length,
           mathErrors: document.querySelectorAll("mjx-merror").length})"""
TYPESET = "window.MathJax && MathJax.startup ? MathJax.startup.promise : Promise.resolve()"


def broken(links: list[str]) -> list[str]:
    """The file:// links whose file, or whose #anchor in it, is not there."""
    bad = []
    for link in links:
        url = urlparse(link)
        if url.scheme != "file":
            continue
        target = Path(unquote(url.path))
        target = target.with_name(target.name.removeprefix("probe-"))     # the page itself
        if target.is_dir():
            target = target / "index.html"
        if not target.is_file():
            bad.append(link)
        elif url.fragment and f'id="{url.fragment}"' not in target.read_text(errors="replace"):
            bad.append(link)
    return bad


@pytest.mark.parametrize("name", ["index.html", "tutorials/controller-python.html", "design/model.html"])
def test_page_in_chromium(site, name, tmp_path):
    page = site / name
    info = probed(page, tmp_path / "profile", SEEN, TYPESET)
    assert all(width > 0 for _, width in info["images"]), info["images"]
    internal = [link for link in info["links"] if link.startswith("file:")]
    assert len(internal) >= 10, info["links"]              # the navigation, at least
    assert broken(info["links"]) == []
    if name == "index.html":
        assert len(info["images"]) >= 1
    if name == "design/model.html":
        assert info["math"] >= 30 and info["mathErrors"] == 0, info
