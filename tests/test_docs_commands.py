"""Every shell command in the documentation (docs/**/*.md and README.md) is run by the suite.

A shell block (```bash, ```sh, ```console) carries a marker on the line above it:

- `<!-- run -->`, or `<!-- run: OLD => NEW; ... -->` with the shortenings the test makes
  (durations, windows; `{port}` is a free TCP port, `{domain}` the test's ROS domain): this
  test runs the page's run blocks in order, each in a bash of its own, in a scratch copy of
  the repository's root (`.venv` and `src` linked, `../shared` the reference folder beside it);
- `<!-- file: NAME -->` on any block: its text is written to NAME there first (a tutorial's
  Python file, a study file);
- `<!-- run-by: PATH::TEST -->`: that test runs the command (it must exist);
  `<!-- run-by: PATH -->`: that repository file runs every line of the block verbatim;
- `<!-- not-run: REASON -->`: only `docker` commands (no Docker engine where the suite runs).

A shell block without a marker fails `test_every_shell_block_is_run_somewhere`.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from support import HAVE_REFERENCE, REFERENCE_DIR, ROOT, ROSCO_WHEEL_HERE, claim_domain_id, spawn

from fowt_control.cli import COMMANDS
from fowt_sim.child_process import stop_groups

SHELL = ("bash", "sh", "shell", "console")
NOT_RUN_PROGRAMS = ("docker",)
FENCE = re.compile(r"(?:<!--[ \t]*(?P<marker>[^\n]*?)[ \t]*-->[ \t]*\n)?^(?P<fence>```+)(?P<lang>[^\n`]*)\n"
                   r"(?P<body>.*?)^(?P=fence)[ \t]*$", re.S | re.M)


@dataclass
class Block:
    page: Path
    line: int
    lang: str
    body: str
    marker: str

    @property
    def kind(self) -> str:
        return self.marker.split(":", 1)[0].strip()

    @property
    def value(self) -> str:
        return self.marker.split(":", 1)[1].strip() if ":" in self.marker else ""

    @property
    def shell(self) -> bool:
        return self.lang.strip().split(" ")[0] in SHELL

    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    def substitutions(self) -> list[tuple[str, str]]:
        if self.kind != "run" or not self.value:
            return []
        return [tuple(part.strip() for part in sub.split("=>", 1)) for sub in self.value.split(";")]


def pages() -> list[Path]:
    docs = ROOT / "docs"
    found = [p for p in docs.rglob("*.md") if "_build" not in p.relative_to(docs).parts]
    return sorted(found) + [ROOT / "README.md"]


def blocks(page: Path) -> list[Block]:
    text = page.read_text()
    return [Block(page, text.count("\n", 0, m.start("fence")) + 1, m["lang"], m["body"], m["marker"] or "")
            for m in FENCE.finditer(text)]


ALL = [b for p in pages() for b in blocks(p)]


def test_the_pages_have_shell_blocks():
    """The parser finds the documentation's commands (else every check below passes vacuously)."""
    runnable = [b for b in ALL if b.shell and b.kind == "run"]
    assert len(runnable) >= 15 and len({b.page for b in runnable}) >= 8, [b.where() for b in runnable]


def test_every_shell_block_is_run_somewhere():
    unmarked = [b.where() for b in ALL if b.shell and b.kind not in ("run", "run-by", "not-run")]
    assert not unmarked, f"shell blocks no test runs (mark them, see this file's docstring): {unmarked}"


def test_not_run_only_where_the_suite_cannot():
    for b in (b for b in ALL if b.kind == "not-run"):
        lines = [ln for ln in b.body.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
        assert b.value and all(ln.split()[0] in NOT_RUN_PROGRAMS for ln in lines), b.where()


def test_run_by_names_what_exists():
    for b in (b for b in ALL if b.kind == "run-by"):
        path, _, test = b.value.partition("::")
        source = (ROOT / path).read_text()
        if test:
            assert re.search(rf"^def {re.escape(test)}\(", source, re.M), f"{b.where()}: no {b.value}"
        else:
            for line in b.body.splitlines():
                command = line.split("#")[0].strip()
                assert not command or re.search(rf"^\s*{re.escape(command)}\s*$", source, re.M), \
                    f"{b.where()}: {path} does not run {command!r}"


def test_every_substitution_applies():
    """A shortening that no longer matches its block would run the long command, or another."""
    for b in ALL:
        for old, _ in b.substitutions():
            assert old and old in b.body, f"{b.where()}: {old!r} is not in the block"


def test_every_fowt_command_named_exists():
    used = {m for b in ALL if b.shell for m in re.findall(r"\bfowt ([a-z][a-z-]+)", b.body)}
    assert used and used <= set(COMMANDS), used - set(COMMANDS)


# ---------------------------------------------------------------------------- running the pages
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def script(page: Path, workdir: Path, domain: int) -> str:
    """The page's run blocks, each in a shell of its own as a reader would type it (its `%1` is its
    own first background job), in order, stopping at the first that fails."""
    lines = ["set -uo pipefail"]
    values = {"{port}": str(free_port()), "{domain}": str(domain)}
    for n, b in enumerate(blocks(page)):
        if b.kind == "file":
            (workdir / b.value).write_text(b.body)
        elif b.kind == "run":
            body = b.body
            for old, new in b.substitutions():
                for key, value in values.items():
                    new = new.replace(key, value)
                body = body.replace(old, new)
            (workdir / f"block{n}.sh").write_text("set -euo pipefail\n" + body)
            lines += [f"echo '=== {b.where()}'", f"bash block{n}.sh || exit $?"]
    return "\n".join(lines) + "\n"


RUN_PAGES = [p for p in pages() if any(b.kind == "run" for b in blocks(p))]
TUTORIALS = ROOT / "docs" / "tutorials"     # run by test_docs_tutorials.py (another xdist worker)


# make test runs the README's commands; make test-all every page's
@pytest.mark.parametrize("page", [pytest.param(p, marks=() if p.name == "README.md" else pytest.mark.long)
                                  for p in RUN_PAGES if TUTORIALS not in p.parents],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_page_commands_run(page, tmp_path):
    run_page(page, tmp_path)


def run_page(page: Path, tmp_path: Path) -> None:
    """Run the page's commands in a scratch copy of the repository root; fail with their output."""
    text = page.read_text()
    if "../shared/" in text and not HAVE_REFERENCE:
        pytest.skip(f"the page reads the reference run, not found at {REFERENCE_DIR}")
    if "rosco" in text and not ROSCO_WHEEL_HERE:
        pytest.skip("the page runs ROSCO: the rosco wheel is for Linux x86_64, Python >= 3.11")
    workdir = tmp_path / "repo"
    workdir.mkdir()
    (workdir / ".venv").symlink_to(Path(sys.prefix))
    (workdir / "src").symlink_to(ROOT / "src")
    if HAVE_REFERENCE:
        (tmp_path / "shared").symlink_to(REFERENCE_DIR.parent.parent)
    with claim_domain_id(range(110, 130)) as domain:
        (workdir / "page.sh").write_text(script(page, workdir, domain))
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
        env.pop("VIRTUAL_ENV", None)
        log = tmp_path / "page.log"
        with log.open("w") as out:
            proc = spawn(["bash", str(workdir / "page.sh")], cwd=workdir, env=env, stdout=out,
                         stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
            try:
                code = proc.wait(timeout=900)
            finally:    # what the page left running (a background `&` job) ends with it
                stop_groups([proc], (signal.SIGTERM, signal.SIGKILL), wait=10)
    assert code == 0, f"{page.relative_to(ROOT)}: exit {code}\n" + log.read_text()[-6000:]


def test_make_run_and_make_test_are_run():
    """`make run` (marked run-by this test) is the `fowt experiment` command Getting started runs;
    `make test-all`, both tiers, is what CI runs."""
    assert re.search(r"^make test-all$", (ROOT / ".ci" / "run").read_text(), re.M)
    recipe = re.search(r"^run: .*\n\t(.*)$", (ROOT / "Makefile").read_text(), re.M)[1]
    assert recipe.replace("$(VENV)", ".venv").replace("$(OUT)", "out/experiment") == \
        ".venv/bin/fowt experiment --out out/experiment"
    ran = [b for b in blocks(ROOT / "docs" / "getting-started.md") if b.kind == "run"]
    assert any(".venv/bin/fowt experiment --out out/experiment" in b.body for b in ran)

