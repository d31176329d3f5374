"""The house rules ARCHITECTURE.md states, checked on the code as it is.

- rclpy is imported only by the ROS shell (`*/nodes/` and the interface package
  fowt_msgs_py): importing any other module, with everything it pulls in, loads no rclpy.
- Package dependencies point one way, fowt_msgs_py <- fowt_sim <- fowt_control, and every
  package.xml declares the project packages its Python code imports.
- ARCHITECTURE.md names every subpackage there is, and nothing that is gone.
- No function in src/ is longer than 60 lines.
- No import cycle between modules (late imports inside functions count; annotations-only
  imports under TYPE_CHECKING do not); fowt_control/commands/ is the top layer, imported by
  nothing else; the command-line convention (commandline, child_process, progress) imports
  nothing of the core above it.
- The law factory (laws.LAWS) is the only list of law names.
- An import inside a function is one of the kinds ARCHITECTURE.md names (slow to import,
  ROS only, a command's own modules, a plot module, a listed cycle); any other is at the top.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SRC = REPO / "src"
PACKAGES = ("fowt_msgs_py", "fowt_sim", "fowt_control")
# package -> the project packages it may import (acyclic by construction of this table)
ALLOWED = {"fowt_msgs_py": set(), "fowt_sim": {"fowt_msgs_py"},
           "fowt_control": {"fowt_msgs_py", "fowt_sim"}}
SHELL = ("fowt_sim.nodes", "fowt_control.nodes")


def _modules(package: str) -> list[str]:
    root = SRC / package
    names = []
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def _core_modules() -> list[str]:
    return [m for pkg in ("fowt_sim", "fowt_control") for m in _modules(pkg)
            if not m.startswith(SHELL)]


def test_only_the_ros_shell_imports_rclpy():
    core = _core_modules()
    assert "fowt_sim.core.model" in core and "fowt_control.laws" in core    # the scan sees the core
    code = ("import importlib, sys\n"
            f"for name in {core!r}:\n"
            "    importlib.import_module(name)\n"
            "    if 'rclpy' in sys.modules:\n"
            "        print(name); break\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "", f"importing {done.stdout.strip()} loads rclpy"


def _project_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), str(path))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
    return found & set(PACKAGES)


@pytest.mark.parametrize("package", PACKAGES)
def test_dependencies_point_down_and_are_declared(package):
    declared = {e.text for e in ET.parse(SRC / package / "package.xml").getroot()
                if e.tag in ("depend", "exec_depend")}
    used = set()
    for path in (SRC / package / package).rglob("*.py"):
        imports = _project_imports(path) - {package}
        assert imports <= ALLOWED[package], f"{path.relative_to(REPO)} imports {imports}"
        used |= imports
    launch = SRC / package / "launch"
    for path in launch.glob("*.launch.py") if launch.is_dir() else ():
        used |= _project_imports(path) - {package}
    assert used <= declared, f"{package}/package.xml does not declare {used - declared}"


def test_architecture_md_names_every_subpackage():
    text = (REPO / "ARCHITECTURE.md").read_text()
    named = set(re.findall(r"`((?:fowt_\w+)(?:/\w+)*)/`", text))
    actual = {str(p.parent.relative_to(SRC / p.relative_to(SRC).parts[0]))
              for pkg in PACKAGES for p in (SRC / pkg / pkg).rglob("__init__.py")}
    assert actual - named == set(), f"ARCHITECTURE.md does not name {sorted(actual - named)}"
    assert named - actual == set(), f"ARCHITECTURE.md names missing {sorted(named - actual)}"


def test_no_function_longer_than_a_screen():
    """A body a reader holds in their head: at most 60 lines per function in src/."""
    long = []
    for path in sorted(SRC.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > 60:
                    long.append(f"{path.relative_to(REPO)}:{node.lineno} {node.name} ({lines} lines)")
    assert long == [], "\n".join(long)


# -- what issue 21 settled: one law list, no import cycle, commands/ on top -------------------
def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts[1:])      # drop the package folder
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking_only(tree) -> set[int]:
    """Line numbers of imports under `if TYPE_CHECKING:` (annotations only, never run)."""
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            lines |= {n.lineno for stmt in node.body for n in ast.walk(stmt) if hasattr(n, "lineno")}
    return lines


def _import_graph() -> dict[str, set[str]]:
    """module -> the project modules it imports, at the top or inside a function (a late
    import dodges a cycle at run time but is the same dependency); `from pkg import name`
    counts as pkg.name where that is a module."""
    paths = {_module_name(p): p for pkg in PACKAGES for p in (SRC / pkg / pkg).rglob("*.py")}
    graph = {}
    for name, path in paths.items():
        tree = ast.parse(path.read_text(), str(path))
        skip = _type_checking_only(tree)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        found = set()
        for node in ast.walk(tree):
            if getattr(node, "lineno", None) in skip:
                continue
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[:len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                for a in node.names:
                    found.add(f"{base}.{a.name}" if f"{base}.{a.name}" in paths else base)
        graph[name] = {m for m in found if m in paths and m != name}
    return graph


def test_no_import_cycle():
    graph = _import_graph()
    assert "fowt_sim.core.model" in graph["fowt_sim.core.params"]          # the scan sees imports
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):                   # Tarjan: every strongly connected set of two or more is a cycle
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                cycles.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert cycles == [], f"import cycles: {cycles}"


def test_nothing_below_the_commands_imports_them():
    """fowt_control/commands/ is the top layer: no module outside it imports from it (the
    `fowt` dispatcher names them by string)."""
    graph = _import_graph()
    above = [m for m, deps in graph.items() if not m.startswith("fowt_control.commands")
             for d in deps if d.startswith("fowt_control.commands")]
    assert above == [], f"import from fowt_control.commands: {above}"


def test_the_command_line_convention_sits_below_the_core():
    """commandline, child_process and progress import nothing of the model, the MCAP core or
    the nodes: every package above them may use them."""
    graph = _import_graph()
    for low in ("fowt_sim.commandline", "fowt_sim.child_process", "fowt_sim.progress"):
        bad = {d for d in graph[low] if d.startswith(("fowt_sim.", "fowt_control."))}
        assert bad == set(), f"{low} imports {bad}"


def test_the_law_factory_is_the_only_list_of_laws():
    """No module but laws.py spells out several law names in one tuple, list or set: every
    interface takes its laws from laws.LAWS (laws_for, NODE_LAWS)."""
    from fowt_control.laws import LAWS, make_law

    lists = []
    for path in sorted(SRC.rglob("*.py")):
        if path.name == "laws.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
                names = [e.value for e in node.elts if isinstance(e, ast.Constant) and e.value in LAWS]
                if len(names) >= 3:
                    lists.append(f"{path.relative_to(REPO)}:{node.lineno} {names}")
    assert lists == [], "\n".join(lists)
    with pytest.raises(ValueError, match="law: 'lqr' is not one of off, nominal, pd"):
        make_law("lqr", None, None)


def test_the_core_imports_neither_the_mcap_core_nor_argparse():
    """fowt_sim.core sits below the MCAP core and the command line (issue 27): a recording
    reaches the scenario as a reader handed in (fowt_sim.recordings), flags are built above
    it (fowt_sim.run_arguments). Late imports count."""
    graph = _import_graph()
    up = {m: sorted(d for d in deps if d.startswith("fowt_sim.mcap_io"))
          for m, deps in graph.items() if m.startswith("fowt_sim.core")}
    assert {m: d for m, d in up.items() if d} == {}
    parsers = [str(p.relative_to(REPO)) for p in (SRC / "fowt_sim" / "fowt_sim" / "core").rglob("*.py")
               if re.search(r"^\s*import argparse|^\s*from argparse", p.read_text(), re.M)]
    assert parsers == []


# The kinds of import a function may make (ARCHITECTURE.md, "Imports inside functions");
# every other import goes to the top of its module.
SLOW_TO_IMPORT = {          # a node or a command that does not need them starts without them
    "matplotlib", "control", "scipy.signal", "distributed", "jinja2", "tqdm", "zstandard",
    "fatpack", "yaml", "fowt_sim.core.yaml_file", "fowt_sim.mcap_io.reader"}
ROS_ONLY = {"rclpy", "diagnostic_msgs"}   # fowt_msgs_py is imported by the ROS-free core too
# validation imports identification.data, whose package's __init__ imports identification.core
CYCLES = {("fowt_control.identification.core", "fowt_control.validation")}


def _late_imports() -> list[tuple[str, str, int]]:
    """(module, imported module, line) of every import inside a function in src/."""
    found = []
    for pkg in PACKAGES:
        for path in (SRC / pkg / pkg).rglob("*.py"):
            tree = ast.parse(path.read_text(), str(path))
            name = _module_name(path)
            package = name if path.name == "__init__.py" else name.rpartition(".")[0]
            for func in ast.walk(tree):
                if not isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    continue
                for node in ast.walk(func):
                    if isinstance(node, ast.Import):
                        found += [(name, a.name, node.lineno) for a in node.names]
                    elif isinstance(node, ast.ImportFrom):
                        base = node.module or ""
                        if node.level:
                            up = package.split(".")[:len(package.split(".")) - node.level + 1]
                            base = ".".join(up + ([base] if base else []))
                        found.append((name, base, node.lineno))
    return sorted(set(found))


def _late_import_allowed(module: str, target: str) -> bool:
    root = target.split(".")[0]
    return (module.startswith("fowt_control.commands")          # a command loads what it runs
            or target.endswith("_plot")                          # plots (matplotlib) apart
            or target in SLOW_TO_IMPORT or root in SLOW_TO_IMPORT or root in ROS_ONLY
            or (module, target) in CYCLES)


def _reaches(graph: dict[str, set[str]], start: str) -> set[str]:
    """Every module importing `start` loads: its imports, theirs, and each one's package."""
    seen, todo = set(), [start]
    while todo:
        m = todo.pop()
        parents = [".".join(m.split(".")[:i]) for i in range(1, m.count(".") + 1)]
        for nxt in graph.get(m, set()) | {p for p in parents if p in graph}:
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def test_imports_inside_functions_are_of_the_kinds_architecture_names():
    late = _late_imports()
    assert any(m == "fowt_control.design" and t == "control" for m, t, _ in late)   # the scan sees them
    bad = [f"{m}:{n} imports {t}" for m, t, n in late if not _late_import_allowed(m, t)]
    assert bad == [], "move to the module's top (or name the reason in ARCHITECTURE.md): " + "; ".join(bad)
    # every listed cycle is still one (else its import belongs at the top)
    graph = _import_graph()
    assert [c for c in CYCLES if c[0] not in _reaches(graph, c[1])] == []
