"""The Python package's import graph: no circle, no arrow running back up the
layers docs/ARCHITECTURE.md declares ("The Python package's layers"), no
library module importing the command line, and no import of a tripatrol
module hidden inside a function (which is how circles hide).

Read from the source with `ast`, so nothing is imported or run.  To draw the
graph yourself: ``python tests/test_import_graph.py`` prints every arrow
between the package's parts.
"""
from __future__ import annotations

import ast
import os
import sys
from collections import defaultdict

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGE_DIR = os.path.join(ROOT, "host", "tripatrol")

#: the layers, lowest first (docs/ARCHITECTURE.md): a module may import its
#: own layer and those below, never one above.  A name stands for a module
#: and everything under it; a module takes the layer of its longest prefix.
LAYERS = (
    ("foundation", ("tripatrol", "tripatrol.errors", "tripatrol._core", "tripatrol._json",
                    "tripatrol.outputs", "tripatrol.progress", "tripatrol.figures", "tripatrol.engine")),
    ("descriptions", ("tripatrol.protocol", "tripatrol.graph", "tripatrol.policies", "tripatrol.firmware",
                      "tripatrol.metrics", "tripatrol.argtypes")),
    ("links and images", ("tripatrol.link", "tripatrol.image")),
    ("device tools", ("tripatrol.logs", "tripatrol.flash", "tripatrol.reflash")),
    ("environments", ("tripatrol.env",)),
    ("simulation", ("tripatrol.sim",)),
    ("analysis", ("tripatrol.replay", "tripatrol.worstcase")),
    ("experiments", ("tripatrol.experiments",)),
    ("sweeps", ("tripatrol.sweep",)),
    ("lab tests", ("tripatrol.testing",)),
    ("command line", ("tripatrol.cli", "tripatrol.__main__")),
)

#: tripatrol.testing is imported by pytest at the start of every session of
#: a project that has tripatrol installed (its pytest11 entry point), so it
#: imports the library (numpy, the C core) only inside the fixtures and
#: checks that use it: the one place a tripatrol import may sit in a function.
LAZY_ALLOWED = ("tripatrol.testing",)

#: Known problems in code another branch is reworking right now (the image
#: loader, the swarm re-flash and its command line): imports inside
#: functions, listed so they stay visible.  Remove each once that branch is
#: merged.
KNOWN_LATER_LAZY = ("tripatrol.image", "tripatrol.reflash", "tripatrol.cli.flash_swarm",
                    "tripatrol.cli.image")


def modules(package_dir: str = PACKAGE_DIR) -> dict[str, tuple[str, bool]]:
    """{dotted name: (path, is a package)} of every module under package_dir."""
    base = os.path.dirname(package_dir)
    out = {}
    for dirpath, dirnames, filenames in os.walk(package_dir):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
        for f in sorted(filenames):
            if not f.endswith(".py"):
                continue
            path = os.path.join(dirpath, f)
            parts = os.path.relpath(path, base)[:-3].split(os.sep)
            is_pkg = parts[-1] == "__init__"
            if is_pkg:
                parts = parts[:-1]
            out[".".join(parts)] = (path, is_pkg)
    return out


def _targets(name: str, is_pkg: bool, node, mods) -> list[str]:
    """The modules an import statement of module `name` imports."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if node.level:
        pkg = name.split(".") if is_pkg else name.split(".")[:-1]
        pkg = pkg[:len(pkg) - (node.level - 1)]
        prefix = ".".join(pkg + ([node.module] if node.module else []))
    else:
        prefix = node.module
    # `from pkg import sub` imports the submodule; `from mod import name`, mod
    return [f"{prefix}.{a.name}" if f"{prefix}.{a.name}" in mods else prefix for a in node.names]


def imports(mods) -> list[tuple[str, str, bool, int]]:
    """Every arrow (importer, imported, inside a function, line) between
    modules of the package."""
    edges = []
    for name, (path, is_pkg) in mods.items():
        with open(path, encoding="utf-8") as f:
            tree = ast.parse(f.read(), path)

        def walk(node, in_function, name=name, is_pkg=is_pkg):  # (called in this pass of the loop only)
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.Import, ast.ImportFrom)):
                    for t in _targets(name, is_pkg, child, mods):
                        if t.split(".")[0] == "tripatrol" and t != name:
                            edges.append((name, t, in_function, child.lineno))
                walk(child, in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                                 ast.Lambda)))
        walk(tree, False)
    return edges


def layer_of(name: str) -> int:
    best, level = -1, None
    for i, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (name == p or name.startswith(p + ".")) and len(p) > best:
                best, level = len(p), i
    return level


def _under(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def circles(edges) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    graph = defaultdict(set)
    for a, b, _, _ in edges:
        graph[a].add(b)
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def problems(edges) -> list[str]:
    """Everything wrong with these arrows, one line each."""
    out = []
    for comp in circles(edges):
        out.append("circle: " + " <-> ".join(comp))
    for a, b, lazy, line in edges:
        where = f"{a} (line {line}) imports {b}"
        if _under(b, ("tripatrol.cli",)) and not _under(a, ("tripatrol.cli", "tripatrol.__main__")):
            out.append(f"{where}: only the command line imports tripatrol.cli")
        la, lb = layer_of(a), layer_of(b)
        if la is None or lb is None:
            out.append(f"{where}: {a if la is None else b} is in no layer (add it to LAYERS)")
        elif lb > la:
            out.append(f"{where}: an arrow up from {LAYERS[la][0]} to {LAYERS[lb][0]}")
        if lazy and not _under(a, LAZY_ALLOWED + KNOWN_LATER_LAZY):
            out.append(f"{where} inside a function: import it at the top of the module")
    return out


def test_the_package_has_no_circle_no_arrow_up_and_no_hidden_import():
    mods = modules()
    assert "tripatrol.sim.emulator" in mods and "tripatrol.cli" in mods  # the walk found the package
    edges = imports(mods)
    assert len(edges) > 200
    assert problems(edges) == []


def test_every_module_has_a_layer():
    assert [m for m in modules() if layer_of(m) is None] == []


@pytest.fixture
def fake_package(tmp_path):
    """A package of a few modules, written as given: {relative path: source}."""
    def make(files):
        root = tmp_path / "tripatrol"
        for rel, src in files.items():
            p = root / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(src)
        return problems(imports(modules(str(root))))
    return make


def test_the_check_sees_each_kind_of_problem(fake_package):
    assert fake_package({"__init__.py": "", "errors.py": "", "sim/__init__.py": "from .. import errors\n"}) == []
    found = fake_package({
        "__init__.py": "",
        "errors.py": "from .sim import world\n",                        # up, and a circle
        "sim/__init__.py": "",
        "sim/world.py": "from ..errors import X\n\ndef f():\n    from ..env import model\n",  # hidden
        "env/__init__.py": "",
        "env/model.py": "from ..cli import main\n",                     # the command line
        "cli/__init__.py": "",
    })
    assert any(p.startswith("circle: tripatrol.errors <-> tripatrol.sim.world") for p in found)
    assert any("tripatrol.errors (line 1) imports tripatrol.sim.world: an arrow up" in p for p in found)
    assert any("tripatrol.sim.world (line 4) imports tripatrol.env.model inside a function" in p
               for p in found)
    assert any("tripatrol.env.model (line 1) imports tripatrol.cli: only the command line" in p
               for p in found)


if __name__ == "__main__":  # the arrows between the package's parts
    def part(m):
        return ".".join(m.split(".")[:2])
    arrows = defaultdict(set)
    for a, b, _, _ in imports(modules()):
        if part(a) != part(b):
            arrows[part(a)].add(part(b))
    for a in sorted(arrows, key=lambda m: (layer_of(m), m)):
        print(f"{a} [{LAYERS[layer_of(a)][0]}] -> {', '.join(sorted(arrows[a]))}")
    sys.exit(0)
