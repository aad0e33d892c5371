"""The package layout rules (README.md, "Layout"): imports point down only, no import circle inside a
package, no import of another module's private name (in hht_monitor_node), rclpy only where allowed, no
module over 500 lines. Read from the sources with ast, so a violation names file and line.

An import inside a function counts as much as one at the top: the modules still depend on each other."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("msgs_util", "rotor_sim_node", "hht_monitor_node", "rotor_hht")
#: what each package may import of the others
ALLOWED = {
    "msgs_util": set(),
    "rotor_sim_node": {"msgs_util"},
    "hht_monitor_node": {"msgs_util"},
    "rotor_hht": {"msgs_util", "rotor_sim_node", "hht_monitor_node"},
}
ROS_MODULES = {"rclpy", "rcl_interfaces", "diagnostic_msgs", "std_msgs", "sensor_msgs", "rosgraph_msgs",
               "builtin_interfaces", "launch", "launch_ros"}
#: the node modules, the ROS-tooling modules (record, play, delay; the launcher) and the benchmark's
#: listener node
ROS_ALLOWED = {"rotor_sim_node/node.py", "hht_monitor_node/node.py", "rotor_hht/ros_tools.py",
               "rotor_hht/ros_run.py", "rotor_hht/listener_node.py", "hht_monitor_node/fleet.py",
               "rotor_hht/fleet_player.py", "rotor_hht/fleet_listener.py"}
MAX_LINES = 500
#: packages whose modules import no private name (``_x``) of another module
PRIVATE_CHECKED = ("hht_monitor_node",)


def _sources(root: Path, pkg: str):
    return sorted((root / pkg).rglob("*.py"))


def _imports(p: Path):
    tree = ast.parse(p.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module.split(".")[0]


def upward_imports(root: Path) -> list[str]:
    """``file:line imports pkg`` for every import of a package the importing one may not import."""
    bad = []
    for pkg in PACKAGES:
        for p in _sources(root, pkg):
            for line, top in _imports(p):
                if top in PACKAGES and top != pkg and top not in ALLOWED[pkg]:
                    bad.append(f"{p.relative_to(root).as_posix()}:{line} imports {top}")
    return bad


def misplaced_ros_imports(root: Path) -> list[str]:
    """``file:line imports module`` for every ROS import outside the modules allowed to have one."""
    bad = []
    for pkg in PACKAGES:
        for p in _sources(root, pkg):
            rel = p.relative_to(root).as_posix()
            for line, top in _imports(p):
                if top in ROS_MODULES and rel not in ROS_ALLOWED:
                    bad.append(f"{rel}:{line} imports {top}")
    return bad


def _module_name(root: Path, p: Path) -> str:
    parts = list(p.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _package_imports(root: Path, pkg: str):
    """``{module: path}`` of the package and ``(module, line, imported module, names)`` for each import of
    one of its modules by another (relative imports resolved; ``from m import x`` of a submodule x is an
    import of m.x)."""
    mods = {_module_name(root, p): p for p in _sources(root, pkg)}

    def known(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    edges = []
    for m, p in mods.items():
        here = m if p.name == "__init__.py" else m.rpartition(".")[0]
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [(known(a.name), ()) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = here.split(".")[:len(here.split(".")) - node.level + 1] if node.level else []
                src = ".".join(base + ([node.module] if node.module else []))
                targets = [(f"{src}.{a.name}", ()) if f"{src}.{a.name}" in mods else (known(src), (a.name,))
                           for a in node.names]
            else:
                continue
            for t, names in targets:
                if t is not None and t != m and t.split(".")[0] == pkg:
                    edges.append((m, node.lineno, t, names))
    return mods, edges


def import_circles(root: Path, pkg: str) -> list[str]:
    """One line per set of modules of ``pkg`` that import each other (directly or round a longer
    circle): the modules, then each of their imports of one another as ``file:line imports module``."""
    mods, edges = _package_imports(root, pkg)
    graph: dict = {}
    for m, line, t, _ in edges:
        graph.setdefault(m, {}).setdefault(t, line)
    reach = {m: _reachable(graph, m) for m in mods}
    bad, seen = [], set()
    for m in sorted(mods):
        circle = sorted(n for n in reach[m] if m in reach[n])
        if len(circle) > 1 and m not in seen:
            seen.update(circle)
            links = [f"{mods[a].relative_to(root).as_posix()}:{graph[a][b]} imports {b}"
                     for a in circle for b in sorted(graph.get(a, {})) if b in circle]
            bad.append(" <-> ".join(circle) + ": " + "; ".join(links))
    return bad


def _reachable(graph: dict, start: str) -> set:
    """The modules ``start`` imports, directly or not, and itself."""
    out, todo = {start}, [start]
    while todo:
        for n in graph.get(todo.pop(), {}):
            if n not in out:
                out.add(n)
                todo.append(n)
    return out


def private_imports(root: Path, pkg: str) -> list[str]:
    """``file:line imports module._name`` for every private name imported from another module of the
    package (a private submodule, ``from . import _kernels``, is a module of its own and allowed)."""
    mods, edges = _package_imports(root, pkg)
    return [f"{mods[m].relative_to(root).as_posix()}:{line} imports {t}.{n}" for m, line, t, names in edges
            for n in names if n.startswith("_") and not n.startswith("__")]


def long_modules(root: Path, pkg: str) -> list[str]:
    return [f"{p.relative_to(root).as_posix()}: {n} lines" for p in _sources(root, pkg)
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES]


def test_imports_point_down_only():
    bad = upward_imports(ROOT)
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("pkg", PACKAGES)
def test_no_import_circle_inside_a_package(pkg):
    bad = import_circles(ROOT, pkg)
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("pkg", PRIVATE_CHECKED)
def test_no_private_name_of_another_module_imported(pkg):
    bad = private_imports(ROOT, pkg)
    assert not bad, "\n".join(bad)


def test_ros_only_in_node_and_tooling_modules():
    bad = misplaced_ros_imports(ROOT)
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("pkg", PACKAGES)
def test_no_module_over_500_lines(pkg):
    long = long_modules(ROOT, pkg)
    assert not long, "\n".join(long)


def _tree(root):
    """A writer of files below ``root`` (the packages' __init__.py written first)."""
    def write(rel, text):
        f = root / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text, encoding="utf-8")

    for pkg in PACKAGES:
        write(f"{pkg}/__init__.py", "")
    return write


def test_the_checkers_report_each_violation_of_a_tree(tmp_path):
    """The same checkers on a small tree with one violation of each rule (and allowed imports beside
    them): each violation is reported with its file and line, and nothing else is."""
    write = _tree(tmp_path)
    write("msgs_util/wire.py", "import os\n\nfrom hht_monitor_node.pipeline import MonitorPipeline\n")      # upward
    write("rotor_sim_node/model/beam.py", "import numpy\nfrom msgs_util import topics\nimport rotor_hht.cli\n")
    write("hht_monitor_node/node.py", "import rclpy\nfrom msgs_util.chunk import vibration_chunk\n")      # allowed
    write("hht_monitor_node/pipeline.py", "from std_msgs.msg import String\n")                          # ROS
    write("rotor_hht/cli.py", "from rotor_sim_node.model import run\nfrom hht_monitor_node import node\n")
    write("rotor_hht/studies/big.py", "x = 1\n" * (MAX_LINES + 1))                                   # too long
    write("rotor_hht/studies/ok.py", "x = 1\n" * MAX_LINES)
    assert upward_imports(tmp_path) == ["msgs_util/wire.py:3 imports hht_monitor_node",
                                        "rotor_sim_node/model/beam.py:3 imports rotor_hht"]
    assert misplaced_ros_imports(tmp_path) == ["hht_monitor_node/pipeline.py:1 imports std_msgs"]
    assert long_modules(tmp_path, "rotor_hht") == [f"rotor_hht/studies/big.py: {MAX_LINES + 1} lines"]
    assert long_modules(tmp_path, "msgs_util") == []


def test_the_circle_and_private_name_checkers_report_each_violation(tmp_path):
    """A small package with a two-module circle (one import inside a function), a three-module circle
    through a relative import of a submodule, a private name imported, and imports beside them that are
    allowed (a one-way chain, a private submodule, a module of a subpackage importing its package's
    sibling): each violation is reported with file and line, nothing else is."""
    write = _tree(tmp_path)
    write("hht_monitor_node/pipeline.py", "import numpy\nfrom hht_monitor_node.arrays import cut\n")
    write("hht_monitor_node/arrays.py", "def run():\n    from .pipeline import Pipe\n")               # circle of 2
    write("hht_monitor_node/a.py", "from . import b\n")
    write("hht_monitor_node/b.py", "from hht_monitor_node.c import x\n")
    write("hht_monitor_node/c.py", "from .a import y\nfrom .hht import _kernels\n")                  # circle of 3
    write("hht_monitor_node/hht/__init__.py", "from . import emd\n")
    write("hht_monitor_node/hht/_kernels.py", "")
    write("hht_monitor_node/hht/emd.py", "from .. import zones\nfrom ..zones import _fail, limits\n")   # private name
    write("hht_monitor_node/zones.py", "from msgs_util import topics\n")
    write("msgs_util/topics.py", "from msgs_util import chunk\n")
    write("msgs_util/chunk.py", "")
    assert import_circles(tmp_path, "hht_monitor_node") == [
        "hht_monitor_node.a <-> hht_monitor_node.b <-> hht_monitor_node.c: hht_monitor_node/a.py:1 imports "
        "hht_monitor_node.b; hht_monitor_node/b.py:1 imports hht_monitor_node.c; hht_monitor_node/c.py:1 imports "
        "hht_monitor_node.a",
        "hht_monitor_node.arrays <-> hht_monitor_node.pipeline: hht_monitor_node/arrays.py:2 imports "
        "hht_monitor_node.pipeline; hht_monitor_node/pipeline.py:2 imports hht_monitor_node.arrays"]
    assert private_imports(tmp_path, "hht_monitor_node") == ["hht_monitor_node/hht/emd.py:2 imports hht_monitor_node.zones._fail"]
    assert private_imports(tmp_path, "msgs_util") == [] and import_circles(tmp_path, "msgs_util") == []
