#!/usr/bin/env python3
"""Worst-case stack of a whole firmware image, from GCC's
-fstack-usage -fcallgraph-info=su output (one .ci per object).

    stack_usage.py --root tp_lm3s_reset_handler --isrs a,b,c [--fast-isrs d]
                   [--objdir DIR] file.ci ...

The deepest path from the root (each function's frame as GCC reports it,
summed along the calls), plus, on top of it, the deepest interrupt handler
with the 32 bytes the Cortex-M3 stacks on entry and 4 of alignment padding
(the handlers named share one priority, so they never nest: one of them at
a time sits on main's stack).  Handlers of --fast-isrs run one level above
the others (the r-one's IR tick) and may pre-empt any of them: the
deepest of those, with its own entry frame, is added on top of that.

Indirect calls (function pointers: the port's pieces, the event sink, the
tick callback, a driver's bus) are resolved from a table (--indirect FILE,
or several FILE,FILE: lines `caller: target target ...`, `-` for none):
the deepest target counts.  A function with an indirect call the table
does not name is an error, so a new callback cannot slip past the count.
A table may also name functions of another program that this one calls
(the boot loader's exported verifier): `= NAME BYTES` gives NAME's worst
case, measured in that program's own build.  Calls into the C library and
libgcc (memcpy, memset, division helpers) and to functions without a .ci
(weak stubs in assembly) are outside the graph: each is counted as
--extern-frame bytes (default 32) and listed.

Exits 1 when a frame on the worst path is dynamic or an indirect call is
undeclared, 2 on bad arguments; recursion is an error.  Standard library
only.
"""
from __future__ import annotations

import argparse
import os
import re
import sys

NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
SIZE = re.compile(r"(\d+) bytes \(([a-z,]+)\)")
EXC_FRAME = 32 + 4
INDIRECT = "__indirect_call"
KNOWN = "="  # the table's entry of functions outside the image with a known worst case


class Graph:
    def __init__(self) -> None:
        self.frame: dict[str, int] = {}
        self.kind: dict[str, str] = {}
        self.calls: dict[str, set[str]] = {}
        self.statics: dict[str, dict[str, str]] = {}  # object stem -> name -> title

    def load(self, path: str) -> None:
        with open(path, encoding="utf-8") as f:
            text = f.read()
        local = self.statics.setdefault(path[:-3], {})
        for title, label in NODE.findall(text):
            m = SIZE.search(label.replace("\\n", "\n"))
            if m:
                self.frame[title] = int(m.group(1))
                self.kind[title] = m.group(2)
                if ":" in title:
                    local[title.rsplit(":", 1)[1]] = title
        for src, dst in EDGE.findall(text):
            self.calls.setdefault(src, set()).add(dst)


def load_indirect(paths: str) -> dict:
    """The targets of each caller's indirect calls: lines `caller: t1 t2 ...`
    (`-` for none), `#` comments; and under KNOWN the functions of another
    program (`= NAME BYTES`), name -> their worst-case stack.  paths: one
    file, or several joined by commas."""
    table: dict = {KNOWN: {}}
    for path in paths.split(","):
        with open(path, encoding="utf-8") as f:
            for line in f:
                line = line.split("#", 1)[0].strip()
                if not line:
                    continue
                if line.startswith("= "):
                    name, size = line[2:].split()
                    table[KNOWN][name] = int(size)
                    continue
                caller, _, rest = line.partition(": ")  # a static caller is FILE:NAME
                table[caller.strip()] = [t for t in rest.split() if t != "-"]
    return table


def resolve(graph: Graph, name: str) -> str | None:
    """A function's title: its own name, or file:name for a static one
    (also GCC's clones, name.isra.0 / name.constprop.0 / name.part.0)."""
    if name in graph.frame:
        return name
    hits = [t for t in graph.frame
            if t.rsplit(":", 1)[-1] == name or t.rsplit(":", 1)[-1].startswith(name + ".")]
    return hits[0] if len(hits) == 1 else (hits[0] if hits else None)


def analyse(graph: Graph, root: str, table: dict[str, list[str]], extern_frame: int):
    """(depth, path, external functions, unresolved indirect callers)."""
    external: set[str] = set()
    unresolved: set[str] = set()
    memo: dict[str, tuple[int, list[str]]] = {}
    onpath: list[str] = []

    def key(title: str) -> str:
        return title.rsplit(":", 1)[-1].split(".")[0]

    def targets(caller: str) -> list[str]:
        names = table.get(caller, table.get(key(caller)))
        if names is None:
            unresolved.add(caller)
            return []
        out = []
        for n in names:
            # another program's function counts at its known worst case,
            # whatever this image's objects hold of the same name
            t = None if n in table.get(KNOWN, {}) else resolve(graph, n)
            if t is None:
                if n not in table.get(KNOWN, {}):
                    external.add(n)
                out.append(n)
            else:
                out.append(t)
        return out

    def depth(f: str) -> tuple[int, list[str]]:
        if f in memo:
            return memo[f]
        if f in onpath:
            raise SystemExit(f"stack_usage: recursion through {' -> '.join(onpath[onpath.index(f):] + [f])}")
        if f in table.get(KNOWN, {}):  # another program's, its worst case known
            return table[KNOWN][f], [f]
        if f not in graph.frame:
            weak = resolve(graph, f)  # GCC names weak definitions file:name
            if weak is None or weak in onpath:
                external.add(f)
                return extern_frame, [f]
            memo[f] = depth(weak)
            return memo[f]
        onpath.append(f)
        best, path = 0, []
        for g in sorted(graph.calls.get(f, ())):
            if g == INDIRECT:
                for t in targets(f):
                    d, p = depth(t)
                    if d > best or not path:
                        best, path = d, ["(indirect)"] + p
                continue
            d, p = depth(g)
            if d > best or not path:
                best, path = d, p
        onpath.pop()
        memo[f] = (graph.frame[f] + best, [f] + path)
        return memo[f]

    total, path = depth(root)
    return total, path, external, unresolved


def deepest_isr(graph, isrs, table, extern_frame):
    """The deepest of the handlers present: (name, depth with entry, path, externals, unresolved)."""
    worst, worst_depth, worst_path, ext, unres = None, 0, [], set(), set()
    for isr in isrs:
        if isr not in graph.frame:
            continue
        d, p, e, u = analyse(graph, isr, table, extern_frame)
        ext |= e
        unres |= u
        if d + EXC_FRAME > worst_depth:
            worst, worst_depth, worst_path = isr, d + EXC_FRAME, p
    return worst, worst_depth, worst_path, ext, unres


def report(graph, root, isrs, table, extern_frame, out=sys.stdout, fast_isrs=()):
    """Print the worst case; return (total, main's, worst isr, its depth incl. entry, ok).
    The depth of the deepest interrupt includes the deepest fast handler's."""
    ok = True
    total_main, path_main, ext, unres = analyse(graph, root, table, extern_frame)
    print(f"worst-case stack from {root}: {total_main} bytes", file=out)
    for f in path_main:
        if f == "(indirect)":
            print("         (indirect call)", file=out)
            continue
        known = table.get(KNOWN, {}).get(f)
        lib = f not in graph.frame or known is not None
        size = known if known is not None else extern_frame if lib else graph.frame[f]
        print(f"  {size:5d}  {f.rsplit(':', 1)[-1]}"
              + ("  (the boot loader's, its worst case)" if known is not None
                 else "  (C library, counted)" if lib else ""), file=out)
    paths = []
    for level, names in (("interrupt", isrs), ("fast interrupt, above it", fast_isrs)):
        worst, depth, path, e, u = deepest_isr(graph, names, table, extern_frame)
        ext |= e
        unres |= u
        if worst:
            print(f"  + the deepest {level}, {worst}: {depth} bytes ({EXC_FRAME} of exception entry): "
                  + " -> ".join(f.rsplit(":", 1)[-1] for f in path if f != "(indirect)"), file=out)
        paths.append((worst, depth, path))
    (worst_isr, worst_isr_depth, isr_path), (_fast, fast_depth, fast_path) = paths
    worst_isr_depth += fast_depth
    isr_path = isr_path + fast_path
    total = total_main + worst_isr_depth
    print(f"  = {total} bytes", file=out)
    if ext:
        print("  outside the graph (each counted as %d bytes): %s" % (extern_frame, ", ".join(sorted(ext))),
              file=out)
    if unres:
        print("stack_usage: indirect calls with no declared targets in: " + ", ".join(sorted(unres)),
              file=sys.stderr)
        ok = False
    dynamic = [f for f in path_main + isr_path if graph.kind.get(f, "static") != "static"]
    if dynamic:
        print("stack_usage: dynamic frames on the worst path: " + ", ".join(dynamic), file=sys.stderr)
        ok = False
    return total, total_main, worst_isr, worst_isr_depth, ok


def load_graph(files: list[str]) -> Graph:
    g = Graph()
    for path in files:
        g.load(path)
    return g


def ci_files(objdir: str) -> list[str]:
    found = []
    for dirpath, _dirs, names in os.walk(objdir):
        found += [os.path.join(dirpath, n) for n in names if n.endswith(".ci")]
    return sorted(found)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", default="tp_lm3s_reset_handler")
    ap.add_argument("--isrs", default="", help="comma-separated interrupt handlers (one priority)")
    ap.add_argument("--fast-isrs", default="",
                    help="comma-separated handlers one priority above --isrs (added on top)")
    ap.add_argument("--indirect", help="the targets of each caller's indirect calls (caller: t1 t2 ...)")
    ap.add_argument("--extern-frame", type=int, default=32)
    ap.add_argument("--objdir", help="find the .ci files (and objects) under this directory")
    ap.add_argument("files", nargs="*")
    a = ap.parse_args(argv[1:])
    files = a.files + (ci_files(a.objdir) if a.objdir else [])
    if not files:
        ap.print_usage(sys.stderr)
        return 2
    g = load_graph(files)
    if a.root not in g.frame:
        print(f"stack_usage: {a.root} not found", file=sys.stderr)
        return 2
    isrs = [s for s in a.isrs.split(",") if s]
    fast = [s for s in a.fast_isrs.split(",") if s]
    table = load_indirect(a.indirect) if a.indirect else {}
    _total, _m, _i, _d, ok = report(g, a.root, isrs, table, a.extern_frame, fast_isrs=fast)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
