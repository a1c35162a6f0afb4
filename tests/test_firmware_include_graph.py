"""The firmware's parts include one another without a circle and without an
arrow back up: the core includes no other part, no part includes a board,
and every quoted include is a file under firmware/ (never host/ or tests/,
which a robot does not link).

A part is a folder of firmware/ (core, log, boot, ...), one driver
(drivers/<name>) or one board (boards/<name>). An include resolves as the
compiler would find it with the parts' include dirs: beside the including
file, then a part's include/ tree (tripatrol/x.h), then a driver's or
board's own headers by file name.
"""
import collections
import os
import re

from helpers import ROOT

FW = os.path.join(ROOT, "firmware")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def part_of(path: str, fw: str = FW) -> str:
    rel = os.path.relpath(path, fw).split(os.sep)
    return "/".join(rel[:2]) if rel[0] in ("drivers", "boards") else rel[0]


def sources(fw: str = FW) -> list:
    return sorted(os.path.join(d, f) for d, _, fs in os.walk(fw) for f in fs if f.endswith((".c", ".h")))


def include_graph(fw: str = FW) -> tuple:
    """(part -> the parts it includes, the includes that resolve to no
    firmware file as (file, name))."""
    files = sources(fw)
    in_tree, by_name = {}, collections.defaultdict(list)
    for p in files:
        rel = os.path.relpath(p, fw).split(os.sep)
        if "include" in rel:
            in_tree["/".join(rel[rel.index("include") + 1:])] = p
        by_name[os.path.basename(p)].append(p)
    graph, unresolved = collections.defaultdict(set), []
    for p in files:
        with open(p, encoding="utf-8") as f:
            names = INCLUDE.findall(f.read())
        for name in names:
            beside = os.path.normpath(os.path.join(os.path.dirname(p), name))
            if os.path.isfile(beside) and beside.startswith(fw + os.sep):
                target = beside
            elif name in in_tree:
                target = in_tree[name]
            elif "/" not in name and len(by_name.get(name, [])) == 1:
                target = by_name[name][0]
            else:
                unresolved.append((os.path.relpath(p, ROOT), name))
                continue
            if part_of(target, fw) != part_of(p, fw):
                graph[part_of(p, fw)].add(part_of(target, fw))
    return graph, unresolved


def a_circle(graph: dict) -> list:
    """One circle of the graph as a list of parts (first == last), or []."""
    state, path = {}, []

    def visit(n):
        state[n] = "open"
        path.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == "open":
                return path[path.index(m):] + [m]
            if m not in state and (found := visit(m)):
                return found
        state[n] = "done"
        path.pop()
        return []

    for n in sorted(graph):
        if n not in state and (found := visit(n)):
            return found
    return []


def arrows_up(graph: dict) -> list:
    """Arrows that run back up: out of the core, or into a board from a
    part that is not a board."""
    bad = [("core", t) for t in sorted(graph.get("core", ()))]
    bad += [(s, t) for s in sorted(graph) for t in sorted(graph[s])
            if t.startswith("boards/") and not s.startswith("boards/")]
    return bad


def test_the_firmware_parts_have_no_circle_and_no_arrow_up():
    graph, unresolved = include_graph()
    assert not unresolved, f"includes that are no firmware file (a robot links firmware/ only): {unresolved}"
    assert len(graph) >= 10  # the scan sees the parts (core, log, boot, the drivers, the boards...)
    assert "core" in graph["log"] and "crypto" in graph["boot"]
    assert not a_circle(graph), f"a circle of includes: {' -> '.join(a_circle(graph))}"
    assert not arrows_up(graph), f"arrows back up: {arrows_up(graph)}"


def test_the_check_sees_a_circle_an_arrow_up_and_a_host_include(tmp_path):
    fw = tmp_path / "firmware"
    files = {
        "core/include/tripatrol/a.h": '#include "tripatrol/b.h"\n',   # core -> log: up
        "log/include/tripatrol/b.h": '#include "tripatrol/c.h"\n',
        "boot/include/tripatrol/c.h": '#include "tripatrol/b.h"\n',   # log <-> boot: a circle
        "boot/src/c.c": '#include "board.h"\n#include "idmatch_simd.h"\n',  # a board; a host file
        "boards/x/board.h": "",
    }
    for rel, text in files.items():
        (fw / rel).parent.mkdir(parents=True, exist_ok=True)
        (fw / rel).write_text(text)
    graph, unresolved = include_graph(str(fw))
    assert unresolved == [(os.path.relpath(str(fw / "boot/src/c.c"), ROOT), "idmatch_simd.h")]
    assert a_circle(graph) in (["boot", "log", "boot"], ["log", "boot", "log"])
    assert arrows_up(graph) == [("core", "log"), ("boot", "boards/x")]
