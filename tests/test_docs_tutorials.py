"""Every tutorial's commands run (as test_docs_commands.py runs the other pages': its docstring
says how). A file of its own so that pytest-xdist's `--dist loadfile` runs it beside those."""

import pytest
from support import ROOT
from test_docs_commands import RUN_PAGES, TUTORIALS, run_page


@pytest.mark.long
@pytest.mark.parametrize("page", [p for p in RUN_PAGES if TUTORIALS in p.parents],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_tutorial_commands_run(page, tmp_path):
    run_page(page, tmp_path)
