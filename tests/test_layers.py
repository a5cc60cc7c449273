"""One direction of dependency: every module's imports checked against the layer table.

Layers, lowest first; a module may import its own layer and the layers below it, and, in
any layer, its own package or one to its left in :data:`PACKAGES` (never one to its right:
no assist module imports the worker or the master, no worker module imports the master). Layers below the
ROS shell import no ROS (rclpy, message packages, rosbags); this is read from the source
(every ``import``, lazy ones inside functions included), so it needs no ROS install.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sa_qd_assist", "sa_qd_worker", "sa_qd_master")

#: (layer name, module prefixes), lowest first. docs/design.md describes each.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("core", ("sa_qd_assist.core",)),
    ("policies", ("sa_qd_assist.policies",)),
    ("sim", ("sa_qd_worker.sim",)),
    ("search", ("sa_qd_master.search",)),
    ("runs", ("sa_qd_master.runs",)),
    ("report", ("sa_qd_master.report",)),
    ("ros", ("sa_qd_assist.ros", "sa_qd_worker.ros", "sa_qd_master.ros")),
    ("cli", ("sa_qd_worker.cli", "sa_qd_master.cli")),
)
ROS_LAYER = "ros"
#: Top-level distributions that bring ROS in; forbidden below the ROS shell.
ROS_MODULES = ("rclpy", "rosbags", "mcap_ros2", "sa_qd_msgs", "std_msgs", "geometry_msgs", "sensor_msgs",
               "rosgraph_msgs", "builtin_interfaces", "rcl_interfaces", "visualization_msgs", "tf2_msgs")


def layer_of(module: str) -> int | None:
    """Index of ``module``'s layer in :data:`LAYERS`; None for a package ``__init__`` or a foreign module."""
    for i, (_, prefixes) in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    return None


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(source: str, module: str) -> list[tuple[int, str]]:
    """``(line, imported module)`` for every import in ``source`` (relative ones resolved)."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = module.split(".")[: -node.level]
                base = ".".join([*pkg, base] if base else pkg)
            # `from pkg import mod` imports pkg.mod when that is a module of ours
            names = [f"{base}.{a.name}" for a in node.names]
            out += [(node.lineno, n if layer_of(n) is not None else base) for n in names]
    return out


def violations(source: str, module: str) -> list[str]:
    """Every wrong-way import of ``module`` (given its ``source``), as readable messages."""
    mine = layer_of(module)
    if mine is None:
        return []
    my_pkg = PACKAGES.index(module.split(".")[0])
    found = []
    for line, imp in imports_of(source, module):
        top = imp.split(".")[0]
        if top in ROS_MODULES and mine < layer_of_name(ROS_LAYER):
            found.append(f"{module}:{line} imports {imp} (ROS) below the ROS shell")
            continue
        if top not in PACKAGES:
            continue
        theirs = layer_of(imp)
        if theirs is None:  # a package __init__ (only docstrings): harmless
            continue
        if theirs > mine:
            found.append(f"{module}:{line} imports {imp}: layer {LAYERS[mine][0]} may not import "
                         f"layer {LAYERS[theirs][0]}")
        elif PACKAGES.index(top) > my_pkg:
            found.append(f"{module}:{line} imports {imp}: {PACKAGES[my_pkg]} may not import {top}")
    return found


def layer_of_name(name: str) -> int:
    return [n for n, _ in LAYERS].index(name)


MODULES = sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def test_every_module_is_in_a_layer():
    loose = [module_name(p) for p in MODULES
             if layer_of(module_name(p)) is None and p.name != "__init__.py"]
    assert not loose, f"modules outside every layer of tests/test_layers.py: {loose}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_imports_follow_the_layers(path):
    assert violations(path.read_text(), module_name(path)) == []


@pytest.mark.parametrize(("module", "source", "expected"), [
    ("sa_qd_assist.core.scenario", "from sa_qd_master.runs.config import RunConfig\n", "layer core may not import"),
    ("sa_qd_worker.sim.episode", "def f():\n    import rclpy\n", "(ROS) below the ROS shell"),
    ("sa_qd_assist.ros.conversions", "from sa_qd_worker.ros import bag\n", "sa_qd_assist may not import"),
    ("sa_qd_master.search.spaces", "from ..runs import config\n", "layer search may not import"),
    # against the package direction from a higher layer (its layer rule alone would allow them)
    ("sa_qd_assist.ros.assistance_node", "from sa_qd_master.runs import config\n", "sa_qd_assist may not import"),
    ("sa_qd_worker.cli.worker", "def f():\n    from sa_qd_master.runs.config import RunConfig\n",
     "sa_qd_worker may not import"),
    ("sa_qd_assist.ros.ros_common", "import sa_qd_worker.sim.episode\n", "sa_qd_assist may not import"),
])
def test_a_wrong_way_import_is_reported(module, source, expected):
    found = violations(source, module)
    assert len(found) == 1 and expected in found[0], found


def test_a_right_way_import_passes():
    assert violations("from sa_qd_assist.core.scenario import Scenario\nimport numpy\n",
                      "sa_qd_master.runs.config") == []


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of ours it imports (lazy imports included; package ``__init__``s left out)."""
    mods = {module_name(p): p for p in MODULES if p.name != "__init__.py"}
    graph = {}
    for m, p in mods.items():
        deps = set()
        for _, imp in imports_of(p.read_text(), m):
            while imp and imp not in mods:
                imp = imp.rpartition(".")[0]
            if imp and imp != m:
                deps.add(imp)
        graph[m] = deps
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def test_no_import_circle():
    assert cycles(import_graph()) == []


def test_an_import_circle_is_found():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
