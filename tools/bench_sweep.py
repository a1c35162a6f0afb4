"""`make bench`, sweep section: short kernel cells through the sweep's own
path, cells per second and the scheduling overhead per cell.

A grid of 1,000 kernel cells (paper193, 4 policies x 5 team sizes x 50
seeds, 40,000 steps: about 1 to 6 ms each) made by the sweep's spec code
and run as `tripatrol sweep` runs them, `cell.run_grid(pool, cells)`: cheap
cells grouped into batches, one engine task a batch.  The baseline is the
engine's serial pool (every batch in this process), in the same run; then
the same grid on a dask LocalCluster of 2 worker processes, after a warm-up
that imports tripatrol and builds the environment in each worker; and, for
comparison, one dask task per cell (no batching), and the grid split over
2 forked processes without dask: what this machine gives two processes at
once, the bound for the cluster.

The overhead per cell is the worker time not spent in a cell's run:
(workers x wall - the cells' own seconds) / cells.  On a machine of 2
cores the dask scheduler and client, in this process, share the cores with
the workers, so CPU time per cell is reported for this process and for the
workers.
"""
from __future__ import annotations

import time

GRID = dict(env="paper193", policy=["lfv-e", "lrv-v", "lrv-e", "lfv-v"], robots=[1, 2, 3, 4, 5],
            steps=40000)
SEEDS, QUICK_SEEDS = 50, 3   # 1,000 cells; 60 with --quick
WORKERS = 2
WARM_CELLS = 20
REPEATS = 2
#: the per-cell overhead must be small against the run: at most this fraction of a cell's seconds
TARGET_OVERHEAD = 0.1


def _cells(quick: bool) -> list:
    from tripatrol.sweep import spec
    return spec.grid(dict(GRID, seeds=QUICK_SEEDS if quick else SEEDS), "bench")


def _grid(pool, cells):
    """The sweep's way: batches (cell.run_grid); {cell id: result}."""
    from tripatrol.sweep.cell import run_grid
    return {p["cell"]: r for p, r in run_grid(pool, cells)}


def _one_task_per_cell(pool, cells):
    """No batching: a dask task per cell."""
    from tripatrol import engine
    from tripatrol.sweep.cell import cost, run_cell
    return {o.task.key: (o.value if o.ok else {"error": repr(o.error)})
            for o in pool.run([engine.Task(c["cell"], run_cell, (c,), cost(c)) for c in cells])}


def _share(cells):
    """One process's share of the grid, and the CPU seconds it took."""
    from tripatrol.sweep.cell import run_cells
    c0 = time.process_time()
    return run_cells(cells), time.process_time() - c0


def _plain_processes(cells) -> dict:
    """The grid split over WORKERS forked processes, no dask: what the
    machine itself gives two processes at once (the cores may share
    caches or more)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    shares = [cells[i::WORKERS] for i in range(WORKERS)]
    t0, c0 = time.perf_counter(), time.process_time()
    with ProcessPoolExecutor(WORKERS, mp_context=multiprocessing.get_context("fork")) as ex:
        done = list(ex.map(_share, shares))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    values = {c["cell"]: r for share, (res, _) in zip(shares, done) for c, r in zip(share, res)}
    return dict(wall=wall, cpu=cpu, worker_cpu=sum(w for _, w in done), values=values, workers=WORKERS)


def _worker_cpu(pool) -> float:
    """CPU seconds the worker processes have used so far (0 for the serial pool)."""
    client = getattr(pool, "client", None)
    return sum(client.run(time.process_time).values()) if client is not None else 0.0


def _timed(run, pool, cells) -> dict:
    """run(pool, cells): wall and CPU seconds (this process, the workers)
    and each cell's result."""
    w0 = _worker_cpu(pool)
    t0, c0 = time.perf_counter(), time.process_time()
    values = run(pool, cells)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    wcpu = _worker_cpu(pool) - w0
    if len(values) != len(cells) or any(v["error"] for v in values.values()):
        raise SystemExit("bench: a sweep cell failed or went missing")
    return dict(wall=wall, cpu=cpu, worker_cpu=wcpu, values=values, workers=pool.workers)


def _best(run, pool, cells, repeats: int) -> dict:
    """The fastest of `repeats` runs (these machines are shared)."""
    return min((_timed(run, pool, cells) for _ in range(repeats)), key=lambda r: r["wall"])


def _row(name: str, r: dict, n: int) -> dict:
    run = sum(v["seconds"] for v in r["values"].values())
    return dict(name=name, wall=r["wall"], rate=n / r["wall"], cell_ms=1e3 * run / n,
                overhead_ms=1e3 * (r["workers"] * r["wall"] - run) / n, cpu_ms=1e3 * r["cpu"] / n,
                worker_cpu_ms=1e3 * r["worker_cpu"] / n if r["worker_cpu"] else None)


def bench_sweep(quick: bool) -> dict:
    from tripatrol import engine
    from tripatrol.sweep.cell import batches

    cells = _cells(quick)
    n = len(cells)
    repeats = 1 if quick else REPEATS
    with engine.open_pool("serial") as pool:
        _timed(_grid, pool, cells[:WARM_CELLS])
        serial = _best(_grid, pool, cells, repeats)
    # forked before any dask thread exists, with paper193 already built
    plain = min((_plain_processes(cells) for _ in range(repeats)), key=lambda r: r["wall"])
    t0 = time.perf_counter()
    with engine.open_pool(f"local:{WORKERS}") as pool:
        start = time.perf_counter() - t0
        _timed(_one_task_per_cell, pool, cells[:WARM_CELLS])  # each worker imports tripatrol, builds paper193
        tasks = len(batches(cells, pool.workers))
        runs = [(f"local:{WORKERS}, the sweep's {tasks} batches", _best(_grid, pool, cells, repeats)),
                (f"local:{WORKERS}, a task per cell", _best(_one_task_per_cell, pool, cells, repeats))]
    rows = [_row("serial (this process)", serial, n)]
    runs.insert(0, (f"{WORKERS} plain processes, no dask", plain))
    for name, r in runs:
        # a cell is a seeded deterministic run: where it ran changes nothing
        if any(r["values"][k]["max_refresh"] != v["max_refresh"] for k, v in serial["values"].items()):
            raise SystemExit(f"bench: {name} computed other numbers than the serial run")
        rows.append(_row(name, r, n))
    return dict(cells=n, start=start, rows=rows, repeats=repeats)


def print_header(quick: bool) -> None:
    seeds = QUICK_SEEDS if quick else SEEDS
    n = len(GRID["policy"]) * len(GRID["robots"]) * seeds
    print(f"\nsweep: {n:,} kernel cells ({GRID['env']}, {len(GRID['policy'])} policies x "
          f"{len(GRID['robots'])} team sizes x {seeds} seeds, {GRID['steps']:,} steps), serial "
          f"against a dask LocalCluster of {WORKERS} workers")
    print(f"(best of {1 if quick else REPEATS}; per cell: its run's own ms, the overhead, the CPU ms of "
          "this process, which holds the dask scheduler and client, and of the workers)")
    print(f"{'what':<34} {'wall s':>7} {'cells/s':>8} {'vs serial':>10} {'cell ms':>8} "
          f"{'overhead ms':>12} {'CPU ms here':>12} {'CPU ms workers':>15}")


def print_sweep(res: dict) -> None:
    base = res["rows"][0]["rate"]
    for r in res["rows"]:
        wcpu = f"{r['worker_cpu_ms']:15.2f}" if r["worker_cpu_ms"] is not None else f"{'-':>15}"
        print(f"{r['name']:<34} {r['wall']:7.2f} {r['rate']:8.0f} {r['rate'] / base:9.2f}x {r['cell_ms']:8.2f} "
              f"{r['overhead_ms']:12.2f} {r['cpu_ms']:12.2f} {wcpu}", flush=True)
    plain, grid = res["rows"][1], res["rows"][2]
    print(f"(LocalCluster start-up {res['start']:.1f} s, not in the walls)")
    print(f"\nsweep: {grid['rate']:.0f} cells/s on local:{WORKERS} against {base:.0f} serial "
          f"({grid['rate'] / base:.2f}x); overhead {grid['overhead_ms']:.2f} ms per cell against "
          f"{grid['cell_ms']:.2f} ms of run (target <= {TARGET_OVERHEAD:.0%} of it); "
          f"{grid['rate'] / plain['rate']:.2f}x what {WORKERS} plain processes do on this machine")
