"""`tripatrol experiment paper`: re-run the seed paper's experiments and
write a report with figures and the claims judged."""
from __future__ import annotations

import shlex
import sys

from .. import argtypes
from ..engine import parse_scheduler
from ..experiments import EXPERIMENTS, run_paper
from ._output import add_force, print_table
from .sweep import add_scheduler


def register(sub) -> None:
    p = sub.add_parser("experiment", help="re-run the seed paper's experiments and write a report",
                       description="Re-run the seed paper's experiments (Fig. 4c and 4d on paper193, the "
                                   "robot experiment on hardware16, the worst-case theorems, an offline "
                                   "tour as a yardstick) and write DIR/report.md with PNG figures, "
                                   "DIR/results.json and the worst instances found. Prints the claims "
                                   "table and where the report is.")
    p.add_argument("name", choices=EXPERIMENTS, metavar="NAME", help=f"experiment: {', '.join(EXPERIMENTS)}")
    p.add_argument("-o", "--output", default="out/paper", metavar="DIR", help="output directory (default out/paper)")
    p.add_argument("--quick", action="store_true", help="a reduced run (shorter, fewer r), for tests")
    add_scheduler(p)
    add_force(p, "the report in DIR (report.md, results.json, the figures)")
    p.add_argument("--seed", type=argtypes.integer, default=0, help="seed of placements, loss and searches (default 0)")
    p.set_defaults(func=run)


def run(args) -> int:
    sched = args.scheduler or parse_scheduler("local")
    command = "tripatrol " + shlex.join(["experiment", args.name, "-o", args.output]
                                        + (["--quick"] if args.quick else [])
                                        + ["--scheduler", str(sched), "--seed", str(args.seed)])
    res = run_paper(outdir=args.output, quick=args.quick, scheduler=sched, seed=args.seed, command=command,
                    force=args.force)
    backend = ", ".join(res.measurements["backend"])
    print(f"The seed paper's claims, re-run ({'quick' if args.quick else 'full'}, seed {args.seed}, "
          f"backend {backend}, {res.elapsed:.0f} s):\n")
    print_table(["#", "verdict", "claim", "source"],
                [[i + 1, r["verdict"], r["claim"], r["source"]] for i, r in enumerate(res.claims)])
    print(f"\nreport: {res.report}  (measured values and criteria in its section 6; numbers in {res.results})")
    sys.stdout.flush()
    return 0
