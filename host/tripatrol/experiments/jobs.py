"""Running the experiment's tasks on J worker processes, with progress.

A task is a top-level function and its arguments (picklable), a key for
its result, an estimate of its cost (the costliest start first, so that
no long task is left to run alone at the end) and a label for the
progress line.  With one job everything runs in this process.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any, Callable

from ..progress import ProgressBar


@dataclass
class Task:
    key: Any
    fn: Callable
    args: tuple
    cost: float = 1.0
    label: str = ""


def _call(fn, args):
    """The task's result and the seconds it took (measured where it ran)."""
    t0 = time.monotonic()
    out = fn(*args)
    return out, time.monotonic() - t0


def Progress(total: int, title: str, stream=None, enabled: bool | None = None):
    """The experiment's progress: a bar on a terminal, shown at once;
    elsewhere a line per finished task with what it took."""
    return ProgressBar(total, title, stream=stream, enabled=enabled, delay=0.0, unit="tasks", lines=True)


def default_jobs() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_tasks(tasks: list[Task], jobs: int, progress: Progress | None = None) -> dict:
    """Run every task; {key: result}.  An exception in a task is raised here."""
    order = sorted(tasks, key=lambda t: -t.cost)
    out = {}
    if jobs <= 1 or len(order) <= 1:
        for t in order:
            out[t.key], took = _call(t.fn, t.args)
            if progress:
                progress.step(t.label, took)
        return out
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    pool = ProcessPoolExecutor(max_workers=jobs)
    try:
        pending = {pool.submit(_call, t.fn, t.args): t for t in order}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for f in done:
                t = pending.pop(f)
                out[t.key], took = f.result()
                if progress:
                    progress.step(t.label, took)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return out
