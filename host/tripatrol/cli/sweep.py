"""`tripatrol sweep`: a grid of seeded patrol runs on dask, into one table;
`tripatrol sweep plot`: a figure of that table."""
from __future__ import annotations

import argparse
import sys
import textwrap
import time

from .. import argtypes, engine
from ..engine import SCHEDULERS
from ..env.draw import _check_path
from ..errors import TripatrolError
from ..progress import ProgressBar
from ..sweep import plot as sweep_plot, results, spec
from ..sweep.cell import run_grid

USAGE = ("tripatrol sweep SPEC -o RESULTS [--scheduler S] [--resume]\n"
         "       tripatrol sweep plot RESULTS --x COL --y COL [--hue COL] [--facet COL] "
         "[--where KEY=V[,V...]] [--spread std|minmax] -o FILE")
PLOT_ONLY = ("x", "y", "hue", "facet", "where", "spread")
#: seconds between the lines that show a sweep runs while no cell finishes
KEEPALIVE = 60.0
DESCRIPTION = "\n\n".join(textwrap.fill(para, 78) for para in (
    "tripatrol sweep SPEC -o RESULTS runs every cell of the grid a TOML SPEC describes (axes: mode, "
    "env, policy, robots, steps or rounds, window, seeds and the emulator's move_rounds, speed, loss, "
    "burst, async, add; the grid is their product), each one deterministic seeded run of the kernel "
    "or the emulator, on dask workers, and writes RESULTS (.parquet or .csv): a row per cell, its "
    "parameters and metrics. Cells are kept as they finish (in RESULTS.journal until folded in), so "
    "a killed sweep loses only the cells that were running; --resume runs only the cells RESULTS "
    "lacks. A cell whose run failed is a row with its error; the sweep goes on and exits with "
    "status 1. The grid is counted from its axes before anything is built: more than 100,000 "
    "cells is refused, and so is a cell beyond its run's own bounds. An existing RESULTS is "
    "refused unless --resume.",
    "tripatrol sweep plot RESULTS --x COL --y COL ... -o FILE draws y against x, the mean over seeds "
    "with error bars, a line per --hue value and a panel per --facet value.",
    "docs/SWEEPS.md has the format, the columns and a cluster example."))


def add_scheduler(p) -> None:
    p.add_argument("--scheduler", type=argtypes.scheduler, metavar="S",
                   help=f"where the runs go: {SCHEDULERS}. local (the default) starts a dask LocalCluster "
                        "of one worker process per CPU, local:N of N (at most 4 per CPU, within the "
                        "open-files limit); serial runs them in this process; "
                        "tcp://HOST:PORT is a running dask scheduler (`dask scheduler`, dask-jobqueue) "
                        "whose workers have this tripatrol installed")


def register(sub) -> None:
    p = sub.add_parser(
        "sweep", help="run a grid of seeded patrol runs (on dask) into one table; plot it",
        usage=USAGE, formatter_class=argparse.RawDescriptionHelpFormatter,
        description=DESCRIPTION)
    p.add_argument("target", metavar="SPEC|plot", help="the sweep's TOML spec, or `plot` to draw a results table")
    p.add_argument("table", nargs="?", metavar="RESULTS", help="plot: the results table (.parquet or .csv)")
    p.add_argument("-o", "--output", required=True, metavar="RESULTS|FILE",
                   help="sweep: the results table to write (.parquet or .csv); plot: the figure "
                        "(.png, .svg or .pdf)")
    run = p.add_argument_group("sweep SPEC")
    add_scheduler(run)
    run.add_argument("--resume", action="store_true",
                     help="continue into an existing RESULTS: run only the cells it lacks (and those "
                          "that failed)")
    plot = p.add_argument_group("sweep plot RESULTS")
    plot.add_argument("--force", action="store_true", help="replace FILE if it exists")
    plot.add_argument("--x", metavar="COL", help="the column along the x axis, e.g. robots")
    plot.add_argument("--y", metavar="COL", help="the metric on the y axis, e.g. max_refresh")
    plot.add_argument("--hue", metavar="COL", help="a line per value of this column, e.g. policy")
    plot.add_argument("--facet", metavar="COL", help="a panel per value of this column, e.g. env")
    plot.add_argument("--where", action="append", metavar="KEY=V[,V...]",
                      help="only the rows with these values (repeatable), e.g. window=0:2000")
    plot.add_argument("--spread", choices=("std", "minmax"), default=None,
                      help="error bars: std (default: mean +- standard deviation over seeds) or minmax")
    p.set_defaults(func=main)


def main(args) -> int:
    if args.target == "plot":
        return run_plot(args)
    given = [f"--{k}" for k in PLOT_ONLY if getattr(args, k) is not None]
    if args.force:
        given.append("--force")
    if given:
        raise TripatrolError(f"{', '.join(given)} go with `tripatrol sweep plot RESULTS` "
                             "(a sweep refuses an existing RESULTS: --resume continues it)")
    if args.table is not None:
        raise TripatrolError(f"tripatrol sweep takes one SPEC (got {args.table!r} too); "
                             "to draw a table: tripatrol sweep plot RESULTS")
    return run_sweep(args)


def run_plot(args) -> int:
    if args.table is None:
        raise TripatrolError("tripatrol sweep plot RESULTS: name the results table to plot")
    if args.scheduler is not None or args.resume:
        raise TripatrolError("--scheduler and --resume are for running a sweep, not for plot")
    for k in ("x", "y"):
        if getattr(args, k) is None:
            raise TripatrolError(f"tripatrol sweep plot needs --{k} COL")
    _check_path(args.output, force=args.force)
    df = results.read(args.table)
    kw = {} if args.spread is None else {"spread": args.spread}
    sweep_plot.plot(df, x=args.x, y=args.y, hue=args.hue, facet=args.facet, out=args.output, where=args.where, **kw)
    print(f"{args.output}: {args.y} against {args.x} ({len(df)} cells in {args.table})")
    return 0


def run_sweep(args) -> int:

    results.format_of(args.output)
    sweep = spec.load(args.target)
    sched = args.scheduler or engine.parse_scheduler("local")
    t0 = time.monotonic()
    with results.Writer(args.output, resume=args.resume, order=sweep.ids) as out:
        done = out.done
        todo = [c for c in sweep.cells if c["cell"] not in done]
        failed = 0
        if todo:
            bar = ProgressBar(len(todo), "sweep", delay=0.0, unit="cells", lines=True, line_every=0.1)
            try:
                with engine.open_pool(sched) as pool, \
                        bar.keepalive(KEEPALIVE, lambda: f"{failed} failed, {pool.running} running"):
                    for params, res in run_grid(pool, todo):
                        row = dict(params, **res)
                        out.add(row)
                        failed += row["error"] is not None
                        bar.step(f"{failed} failed, {pool.running} running")
            finally:
                bar.close()
        table = out.table()
    grid = table[table["cell"].isin(set(sweep.ids))]
    bad = int(results.failed(grid).sum())
    print(f"{args.output}: {len(sweep.cells)} cells ({len(todo)} run now, "
          f"{len(sweep.cells) - len(todo)} already there), {bad} failed, "
          f"{time.monotonic() - t0:.1f} s on {sched}")
    if bad:
        print(f"tripatrol: {bad} of {len(sweep.cells)} cells failed: their error column says why",
              file=sys.stderr)
        return 1
    return 0
