"""Plain-text tables for the terminal."""
from __future__ import annotations

import json
import math
import sys
from typing import Any, Iterable, Sequence


def fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        return f"{value:.2f}"
    return str(value)


def print_fields(pairs: Iterable[tuple[str, Any]], out=None) -> None:
    """Aligned 'name  value' lines."""
    out = out or sys.stdout
    pairs = list(pairs)
    width = max(len(k) for k, _ in pairs)
    for k, v in pairs:
        print(f"{k:<{width}}  {fmt(v)}", file=out)


def print_table(headers: Sequence[str], rows: Iterable[Sequence[Any]], out=None) -> None:
    """A table with a rule under the header: a column of numbers is
    right-aligned, any other column left-aligned."""
    out = out or sys.stdout
    rows = [list(r) for r in rows]
    cells = [[fmt(c) for c in row] for row in rows]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(headers)]
    numeric = [all(isinstance(r[i], (int, float)) or r[i] is None for r in rows)
               for i in range(len(headers))]
    align = [">" if num else "<" for num in numeric]

    def line(values):
        return "  ".join(f"{v:{a}{w}}" for v, a, w in zip(values, align, widths)).rstrip()

    print(line(headers), file=out)
    print(line(["-" * w for w in widths]), file=out)
    for r in cells:
        print(line(r), file=out)


def print_json(obj: Any, out=None) -> None:
    out = out or sys.stdout
    json.dump(obj, out)
    out.write("\n")


def add_force(parser, what: str = "the output") -> None:
    """The --force of a command that writes files (tripatrol.outputs)."""
    parser.add_argument("--force", action="store_true",
                        help=f"replace {what} if it exists (an existing one is refused without it)")
