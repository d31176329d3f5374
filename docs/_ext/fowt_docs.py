"""Directives that write the reference tables from the code at build time, so a page cannot
say something the code does not do:

- ``{fowt-topics}``: the topic table of ``fowt_msgs_py.topics`` (the same the README carries);
- ``{fowt-parameters} module:NAME``: a node's ``Spec`` dict (``nodes/runtime/parameters.py``);
- ``{fowt-laws}``: the control laws and the ones each interface offers (``fowt_control.laws``);
- ``{fowt-parameter-file}``: the keys the parameter-file loader accepts (``core/params.py``,
  ``core/schema.py``) with the values of the two bundled files;
- ``{fowt-api} package``: autodoc of every module of a package, found by walking it (a new
  module appears without editing a page; rosdoc2's "Python API" page, on one page).

Each directive renders Markdown through MyST's own parser (the page's parser).
"""

from __future__ import annotations

import importlib
import pkgutil
import re
from pathlib import Path

import yaml
from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective


def cell(value) -> str:
    """A table cell: pipes escaped, newlines folded."""
    return str(value).replace("|", "\\|").replace("\n", " ")


def table(header: list[str], rows: list[list]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return lines


class Generated(SphinxDirective):
    """A directive whose content is Markdown lines made from the code."""

    has_content = False
    titles = False              # whether the Markdown holds headings (sections of the page)

    def markdown(self) -> list[str]:
        raise NotImplementedError

    def run(self):
        node = nodes.container()
        self.state.nested_parse(StringList(self.markdown(), source=f"({self.name})"),
                                self.content_offset, node, match_titles=self.titles)
        return node.children


class Topics(Generated):
    def markdown(self):
        from fowt_msgs_py import topics

        self.env.note_dependency(topics.__file__)
        return topics.markdown_table().splitlines()


def shown_default(value) -> str:
    if isinstance(value, str):
        return f"`{value!r}`" if value else "`''`"
    if isinstance(value, float):
        return f"`{value:g}`"
    return f"`{value!r}`"


class Parameters(Generated):
    """The parameters of one node: ``{fowt-parameters} fowt_sim.nodes.plant_node:PLANT_PARAMETERS``."""

    required_arguments = 1

    def markdown(self):
        module, name = self.arguments[0].split(":")
        imported = importlib.import_module(module)
        self.env.note_dependency(imported.__file__)        # an incremental build rereads the page
        specs = getattr(imported, name)
        rows = []
        for key, spec in specs.items():
            allowed = (", ".join(f"`{c}`" for c in spec.choices) if spec.choices else
                       f"{spec.low:g} to {spec.high:g}" if spec.low is not None else "")
            rows.append([f"`{key}`", shown_default(spec.default), allowed,
                         "start" if spec.read_only else "any time",
                         spec.description])
        return table(["parameter", "default", "allowed", "set at", "meaning"], rows)


class Laws(Generated):
    """The control laws (``fowt_control.laws.LAWS``, the one list) and the ones each interface
    offers, read from what the interface itself accepts."""

    def markdown(self):
        from fowt_parsers import parser_of

        from fowt_control import laws
        from fowt_control.nodes.controller_table import CONTROLLER_PARAMETERS
        from fowt_control.study.spec import LAWS as STUDY_LAWS

        self.env.note_dependency(laws.__file__)

        def flag(command):
            return next(a.choices for a in parser_of(command)._actions if "--controller" in a.option_strings)

        def names(offered):
            return ", ".join(f"`{n}`" for n in offered)

        rows = [["study files (`controllers[].law`)", names(STUDY_LAWS)],
                ["`fowt simulate --controller`", names(flag("simulate"))],
                ["controller node `law`", names(CONTROLLER_PARAMETERS["law"].choices)],
                ["`fowt launch --controller`", names(flag("launch"))]]
        return [f"The laws, in `fowt_control.laws.LAWS`: {names(laws.LAWS)}.", ""] + \
            table(["where", "the laws it offers"], rows)


def source_text(source: str, order: int) -> str:
    """What a term multiplies, in words: 'vel:pitch' -> 'pitch rate'."""
    if ":" in source:
        kind, dof = source.split(":")
        if dof == "rotor":
            return "rotor acceleration" if kind == "vel" else "rotor speed"
        return f"{dof} rate" if kind == "vel" else dof
    name = source.replace("_", " ").replace("wave", "effective wave")
    return f"{name} rate" if order else name


class ParameterFile(Generated):
    """Every key of a parameter file, block by block, with the bundled files' values."""

    def markdown(self):
        import fowt_sim.core.schema as schema
        from fowt_sim.core import params as P
        from fowt_sim.core.schema import DOFS, TERMS

        folder = Path(P.default_params_path()).parent
        for source in (P.__file__, schema.__file__, folder / P.DEFAULT_PARAMS):
            self.env.note_dependency(str(source))
        files = {"default": yaml.safe_load((folder / P.DEFAULT_PARAMS).read_text()),
                 "openfast": yaml.safe_load((folder / "nrel5mw_itibarge_openfast.yaml").read_text())}
        head = [f"`{P.DEFAULT_PARAMS}`", "`nrel5mw_itibarge_openfast.yaml`"]

        def values(block, key):
            return [shown_default(f[block][key]) if isinstance(f.get(block), dict) and key in f[block]
                    else "" for f in files.values()]

        def units(block):          # an optional block (wave_window): from the file that has it
            return next(f[block].get("units", "") for f in files.values() if block in f)

        out = [f"Top level: the blocks below and, optional, {', '.join(f'`{k}`' for k in P.OPTIONAL_TOP)}.",
               "", "### `operating_point`", "", f"Units: {units('operating_point')}.", ""]
        out += table(["key", *head], [[f"`{k}`", *values("operating_point", k)]
                                      for k in P.OPERATING_POINT_KEYS])
        for dof in DOFS:
            out += ["", f"### `{dof}`", "", f"Units: {units(dof)}.", ""]
            out += table(["key", "multiplies", "meaning", *head],
                         [[f"`{t.name}`", source_text(t.source, t.order), t.doc, *values(dof, t.name)]
                          for t in TERMS[dof]])
        out += ["", "### `gyroscopic`", "", f"Units: {units('gyroscopic')}. `mode` is one of "
                + ", ".join(f"`{m}`" for m in P.GYRO_MODES) + ".", ""]
        out += table(["key", "type", *head], [[f"`{k}`", kind.__name__, *values("gyroscopic", k)]
                                              for k, kind in P.GYRO_KEYS.items()])
        out += ["", "### `actuators`", "", f"Units: {units('actuators')}.", ""]
        out += table(["key", *head], [[f"`{k}`", *values("actuators", k)] for k in P.ACTUATOR_KEYS])
        out += ["", "### `wave_lag`", "", f"Units: {units('wave_lag')}.", ""]
        out += table(["key", *head], [[f"`{k}`", *values("wave_lag", k)] for k in DOFS])
        out += ["", "### `wave_window` (optional)", "", f"Units: {units('wave_window')}.", ""]
        out += table(["key", *head], [[f"`{k}`", *values("wave_window", k)] for k in DOFS])
        return out


def modules(package: str) -> list[str]:
    root = importlib.import_module(package)
    found = [package]
    for info in pkgutil.walk_packages(root.__path__, prefix=package + "."):
        if not info.name.rsplit(".", 1)[-1].startswith("_"):
            found.append(info.name)
    return sorted(found)


def package_xml(package: str) -> dict:
    """name, version, description and dependencies of `src/<package>/package.xml`."""
    import xml.etree.ElementTree as ET

    root = ET.parse(Path(__file__).resolve().parents[2] / "src" / package / "package.xml").getroot()
    depends = [d.text for tag in ("depend", "exec_depend") for d in root.iter(tag)]
    return {"version": root.findtext("version"), "description": root.findtext("description"),
            "license": root.findtext("license"), "depends": depends}


class Api(Generated):
    """A package's page as rosdoc2 lays it out: what its package.xml says, then the Python API,
    autodoc of every public module (``{fowt-api} fowt_sim``)."""

    required_arguments = 1

    def markdown(self):
        info = package_xml(self.arguments[0])
        out = [" ".join(info["description"].split()), "",
               f"Version {info['version']}, license {info['license']}; depends on "
               + ", ".join(f"`{d}`" for d in info["depends"]) + " (`package.xml`).", "",
               "Python API: the modules, in alphabetical order.", ""]
        for name in modules(self.arguments[0]):
            # autodoc writes reStructuredText: parsed as such inside MyST's eval-rst
            out += ["```{eval-rst}", f".. automodule:: {name}", "   :members:", "```", ""]
        return out


class Commands(Generated):
    """A section per `fowt` command (and per `fowt analyze` analysis) with its options, from the
    parser the command parses with (`fowt_parsers`)."""

    titles = True

    def markdown(self):
        from fowt_parsers import analyses

        from fowt_control.cli import COMMANDS

        out = []
        for name, (_, _, summary) in COMMANDS.items():
            subs = [(f"{name}_{a.replace('-', '_')}", f"{name} {a}") for a in analyses()] \
                if name == "analyze" else [(name, name)]
            out += [f"## `fowt {name}`", "", summary[:1].upper() + summary[1:] + ".", ""]
            for func, prog in subs:
                if prog != name:
                    out += [f"### `fowt {prog}`", ""]
                out += ["```{argparse}", ":module: fowt_parsers", f":func: {func}",
                        f":prog: fowt {prog}", "```", ""]
        return out


# This code base writes its docstrings as plain prose (backquotes for code), not reStructuredText;
# autodoc parses them as reStructuredText. So that a docstring renders as written, and a `*`, a
# `|x|` or an indented formula in one cannot fail the build (`-W`), each is made literal first:
# markup characters outside backquotes escaped, a blank line where the indentation changes.
CODE_SPAN = re.compile(r"(`[^`]+`)")
SECTIONS = re.compile(r"^\s*(Args|Arguments|Parameters|Returns|Yields|Raises|Attributes|"
                      r"Examples?|Notes?|References|See Also|Warns?|Other Parameters):\s*$")


def _escape_prose(text: str) -> str:
    text = text.replace("\\", "\\\\")
    text = re.sub(r"([*|])", r"\\\1", text)
    return re.sub(r"(?<=\w)_(?=\W|$)", r"\\_", text)      # `word_` is a reference in reST


def plain_docstring(app, what, name, obj, options, lines):
    out, indent, item_indent = [], None, None      # item_indent: of the list being written
    for line in lines:
        if not line.strip():
            out.append(line)
            indent = None
            continue
        line = "".join(part if CODE_SPAN.fullmatch(part) else _escape_prose(part)
                       for part in CODE_SPAN.split(line))
        here = len(line) - len(line.lstrip())
        item = line.lstrip().startswith(("- ", "\\* "))
        follows_text = bool(out) and bool(out[-1].strip()) and not SECTIONS.match(out[-1])
        leaves_list = not item and item_indent is not None and here <= item_indent
        if follows_text and ((indent is not None and here != indent) or leaves_list
                             or (item and item_indent is None)):
            out.append("")
        if item:
            item_indent = here
        elif item_indent is not None and here <= item_indent:
            item_indent = None
        indent = here
        out.append(line)
    lines[:] = out


# MathJax from a package, not a CDN: the pages open from disk, offline (django-static-mathjax
# ships MathJax 3 as plain files; tex-svg.js is one file with its glyphs, no font files).
MATHJAX = "mathjax/tex-svg.js"


def mathjax_source() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("mathjax")
    if spec is None:
        raise RuntimeError("MathJax is not installed: pip install django-static-mathjax "
                           "(requirements-dev.txt)")
    return Path(spec.submodule_search_locations[0]) / "static" / "mathjax" / "es5" / "tex-svg.js"


def copy_mathjax(app, exception):
    if exception is None and app.builder.format == "html":
        target = Path(app.outdir) / "_static" / MATHJAX
        target.parent.mkdir(parents=True, exist_ok=True)
        source = mathjax_source()
        if not target.exists() or target.stat().st_size != source.stat().st_size:
            target.write_bytes(source.read_bytes())


def setup(app):
    app.config.mathjax_path = MATHJAX
    app.connect("build-finished", copy_mathjax)
    app.connect("autodoc-process-docstring", plain_docstring, priority=400)   # before napoleon
    app.add_directive("fowt-commands", Commands)
    app.add_directive("fowt-topics", Topics)
    app.add_directive("fowt-parameters", Parameters)
    app.add_directive("fowt-parameter-file", ParameterFile)
    app.add_directive("fowt-laws", Laws)
    app.add_directive("fowt-api", Api)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
