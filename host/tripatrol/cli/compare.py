"""`tripatrol compare`: every policy on a built-in graph, as one table.
(Named apart from `make demo`, which re-runs the paper's experiments.)"""
from __future__ import annotations

from .. import argtypes
from ..graph import grid_dual
from ..policies import POLICIES
from ..sim import run_graph
from ._output import print_table


def register(sub) -> None:
    p = sub.add_parser("compare", help="every policy on a built-in graph, as one table",
                       description="Run every policy with the C kernel on the dual graph of a "
                                   "triangulated 10x10 grid (200 triangles) and print the "
                                   "maximum refresh time after the first cover.")
    p.add_argument("--steps", type=argtypes.positive_int, default=20000, help="steps per run (default 20000)")
    p.add_argument("--robots", type=argtypes.int_list, default=[1, 3, 8],
                   help="robot counts to try (default 1,3,8)")
    p.set_defaults(func=run)


def run(args) -> int:
    graph = grid_dual(10, 10)
    half = args.steps // 2
    print(f"the dual graph of a 10 x 10 grid of squares, each cut in two: {graph.n} triangles, "
          f"{graph.m} dual edges; {args.steps} steps, measured over ({half}, {args.steps}]\n")
    rows = []
    for policy in POLICIES:
        for r in args.robots:
            res = run_graph(graph, policy, robots=r, steps=args.steps, window=(half, args.steps))
            rows.append([policy, r, res.max_refresh, res.mean_refresh, res.lower_bound, res.ratio])
    print_table(["policy", "robots", "max refresh", "mean refresh", "ceil(n/r)", "ratio"], rows)
    return 0
