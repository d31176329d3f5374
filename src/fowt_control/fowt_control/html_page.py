"""An HTML page of sections (text, figures, tables), rendered from the Jinja2 template
`templates/report.html.j2`: the experiment's report and a study's page are built on it."""

from __future__ import annotations

import re
from pathlib import Path

from .figures import Figures

TEMPLATE = "report.html.j2"
NUMBER = re.compile(r"^[+-]?\d[\d.e+-]*$")


def pretty(unit: str) -> str:
    return unit.replace("*", "·")


def num(v, digits: int = 4) -> str:
    """A number to `digits` significant digits; blank for None or NaN."""
    if v is None or isinstance(v, str):
        return v or ""
    v = float(v)
    return "" if v != v else f"{v:.{digits}g}"


class Page:
    """Sections holding figures, tables and text; `numbered()` numbers them in reading order.
    `draw(job)`: a figure to draw, all of them side by side once the page is built
    (`figures.draw_all()`)."""

    def __init__(self, title: str, files_dir: Path):
        self.title, self.files_dir = title, files_dir
        self.sections: list[dict] = []
        self.figures = Figures()
        self.draw = self.figures.add

    def section(self, ident: str, title: str, *texts: str):
        """A section; the page's top line links it by the title's words before any '('."""
        self.sections.append({"id": ident, "title": title, "short": title.split(" (")[0],
                              "items": [{"kind": "text", "text": t} for t in texts if t]})

    def add(self, item: dict):
        self.sections[-1]["items"].append(item)

    def rel(self, path: Path) -> str:
        return path.relative_to(self.files_dir.parent).as_posix()

    def figure(self, path: Path, caption: str, half: bool = False):
        self.add({"kind": "figure", "src": self.rel(path), "caption": caption, "half": half})

    def table(self, caption: str, columns: list[str], rows: list[list], ident: str | None = None,
              classes: list[list[str]] | None = None):
        """rows of cells: numbers are shown to 4 significant digits, None as a blank, and
        right-aligned (class n) like text that reads as a number; `classes` adds per cell."""
        cells = [[{"text": c if isinstance(c, str) else num(c),
                   "cls": " ".join(filter(None, ["" if isinstance(c, str) and not NUMBER.match(c) else "n",
                                                 classes[i][j] if classes else ""]))}
                  for j, c in enumerate(r)] for i, r in enumerate(rows)]
        self.add({"kind": "table", "ident": ident, "caption": caption, "columns": columns, "rows": cells})

    def numbered(self) -> tuple[list[str], list[str]]:
        """Number figures and tables in reading order; (figure paths, table ids)."""
        figures, tables = [], []
        for item in (i for s in self.sections for i in s["items"]):
            if item["kind"] == "figure":
                figures.append(item["src"])
                item["number"], item["id"] = len(figures), f"fig-{len(figures)}"
            elif item["kind"] == "table":
                tables.append(item["ident"] or f"tab-{len(tables) + 1}")
                item["number"], item["id"] = len(tables), tables[-1]
        return figures, tables


def render(page: Page, **context) -> str:
    import jinja2

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined)
    return env.get_template(TEMPLATE).render(title=page.title, sections=page.sections, **context)
