"""One cell of a sweep: ``run_cell(params) -> metrics``.

A cell is one deterministic seeded run: the graph kernel
(tripatrol.sim.run_graph) on the environment's dual graph, or the swarm
emulator (tripatrol.sim.emulator.run_emulated) on the environment, with
the parameters the spec gave it (sweep/spec.py).  It depends on nothing
but them, so the worker that runs it changes nothing.  A run that raises
is a failed cell, not a failed sweep: its text goes in `error`.
"""
from __future__ import annotations

import time

from ..engine import Task
from ..errors import TripatrolError
from ..experiments.runs import load_env
from ..sim import run_graph
from ..sim.emulator import ASYNC_SLOTS, run_emulated
from .results import METRICS
from .spec import add_events, describe


def run_cell(params: dict) -> dict:
    """The metric columns of the cell's run, its `error` (None) and `seconds`."""
    t0 = time.perf_counter()
    try:
        out = (_kernel if params["mode"] == "kernel" else _emulate)(params)
        out["error"] = None
    except Exception as e:  # recorded in the table; KeyboardInterrupt still stops the sweep
        out = {"error": error_text(e)}
    out["seconds"] = time.perf_counter() - t0
    return out


def run_cells(cells: list) -> list:
    """run_cell of each cell of a batch, in order."""
    return [run_cell(p) for p in cells]


def error_text(e: BaseException) -> str:
    """An exception as one line: its message (with its type unless it is bad input)."""
    text = " ".join(str(e).split())
    if isinstance(e, TripatrolError):
        return text or type(e).__name__
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def _window(params: dict) -> tuple[int, int]:
    a, b = params["window"].split(":")
    return int(a), int(b)


def _kernel(p: dict) -> dict:
    graph = load_env(p["env"]).graph
    r = run_graph(graph, p["policy"], robots=p["robots"], steps=p["steps"], window=_window(p),
                  seed=p["seed"])
    out = dict.fromkeys(METRICS)
    out.update(n=r.n, lower_bound=r.lower_bound, max_refresh=r.max_refresh, mean_refresh=r.mean_refresh,
               refresh_count=r.refresh_count, ratio=r.ratio,
               # one move a step: the kernel's times are in moves already
               max_refresh_moves=float(r.max_refresh),
               mean_refresh_moves=r.mean_refresh)
    return out


def _emulate(p: dict) -> dict:
    env = load_env(p["env"])
    burst = tuple(float(x) for x in p["burst"].split(":")) if p["burst"] else None
    r = run_emulated(env, p["policy"], robots=p["robots"], rounds=p["rounds"], seed=p["seed"],
                     move_rounds=p["move_rounds"], speed=p["speed"] if p["move_rounds"] is None else None,
                     loss=p["loss"], burst=burst, async_rounds=bool(p["async"]),
                     add=add_events(p["add"]), window=_window(p),
                     threads=1)  # the sweep runs cells side by side: one core each
    m = r.messages
    out = dict.fromkeys(METRICS)
    out.update(n=r.n, mapping_robots=r.mapping_robots, lower_bound=r.lower_bound,
               max_refresh=r.max_refresh, mean_refresh=r.mean_refresh, refresh_count=r.refresh_count,
               ratio=r.ratio, rounds_per_move=r.rounds_per_move, max_refresh_moves=r.max_refresh_moves,
               mean_refresh_moves=r.mean_refresh_moves, moves=m.get("moves"), sent_ir=m.get("sent_ir"),
               sent_radio=m.get("sent_radio"), heard=m.get("heard"), lost=m.get("lost"),
               inbox_full=m.get("inbox_full"))
    return out


#: robot-steps per second of the kernel, robot-rounds of the emulator (to
#: order cells, costliest first; nothing depends on them being right)
KERNEL_RATE, EMULATOR_RATE = 1e8, 5e6


def cost(p: dict) -> float:
    """A cell's expected seconds, roughly."""
    if p["mode"] == "kernel":
        return p["steps"] * p["robots"] / KERNEL_RATE
    env = load_env(p["env"])
    robots = len(env.points) if getattr(env, "points", None) is not None else 0
    return p["rounds"] * (robots + p["robots"]) * (ASYNC_SLOTS if p["async"] else 1) / EMULATOR_RATE


#: a batch of cheap cells is one task of about this many seconds: a dask
#: task costs some milliseconds of its own, as much as a small kernel run
BATCH_SECONDS = 0.25


def batches(cells: list, workers: int) -> list:
    """The cells in tasks: each alone when it costs BATCH_SECONDS or more,
    else with neighbours in the grid up to that, and never so few tasks
    that workers would wait (at least 4 per worker while cells last)."""
    most = max(1, len(cells) // (4 * max(1, workers)))
    out, batch, total = [], [], 0.0
    for p in cells:
        c = cost(p)
        if batch and (total + c > BATCH_SECONDS or len(batch) >= most):
            out.append(batch)
            batch, total = [], 0.0
        batch.append(p)
        total += c
    if batch:
        out.append(batch)
    return out


def run_grid(pool, cells: list):
    """Run `cells` on an engine pool (engine.open_pool) in batches;
    yield (params, result) for each cell as its batch finishes.  A batch
    that never returned (its worker died, ...) gives each of its cells the
    error as its result."""
    tasks = [Task(b[0]["cell"], run_cells, (b,), sum(map(cost, b)), describe(b[0]))
             for b in batches(cells, pool.workers)]
    for o in pool.run(tasks):
        batch = o.task.args[0]
        lost = {"error": error_text(o.error), "seconds": None} if not o.ok else None
        for params, res in zip(batch, o.value if o.ok else [lost] * len(batch)):
            yield params, res
