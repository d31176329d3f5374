"""The house rules ARCHITECTURE.md states, checked on the code as it is.

- rclpy is imported only by the ROS shell (`*/nodes/` and the interface package
  fowt_msgs_py): importing any other module, with everything it pulls in, loads no rclpy.
- Package dependencies point one way, fowt_msgs_py <- fowt_sim <- fowt_control, and every
  package.xml declares the project packages its Python code imports.
- ARCHITECTURE.md names every subpackage there is, and nothing that is gone.
- No function in src/ is longer than 60 lines.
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
