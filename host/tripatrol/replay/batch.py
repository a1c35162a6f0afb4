"""Replaying many log files at once: one task per file on the sweep
engine (tripatrol.engine), the way `tripatrol replay DIR` does.

Each task reads its file the fast way (tape.read_records), replays every
robot it holds (or the one asked for) and sends back, per robot, its
Verdict, whether its tape is whole, and, for a patroller, the little the
experiment needs of it (experiment.PatrolTrace): no tape crosses between
processes.  The answers come back in file order whatever order the tasks
end in, and a file that cannot be replayed raises what the files before
it would not have: the first failing file's error, as one process
replaying them in order would.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Optional

from .. import engine
from ..protocol import get
from .experiment import PatrolTrace, trace_of
from .run import Verdict, replay
from .tape import read_records, read_tape, robots_in


@dataclass
class Replayed:
    """One robot of a file, replayed."""
    verdict: Verdict
    tape_complete: bool               # its log is whole (the tape's, not the replay's, verdict)
    trace: Optional[PatrolTrace]      # a patroller's trace for the experiment; None otherwise


def replay_file(path: str, robot: Optional[int] = None, start: Optional[int] = None,
                stop: Optional[int] = None, policy: Optional[str] = None,
                settings: Optional[dict] = None) -> list[Replayed]:
    """Every robot of one file replayed (only `robot` if given); a
    TripatrolError when the file cannot be (no black-box records, robot not
    in it, ...)."""
    log = read_records(path)  # the raw records only: decoded where the tape needs them
    robots = [robot] if robot is not None else robots_in(log)
    if robot is None and not robots:
        read_tape(log)  # raises the one-line reason
    out = []
    for rid in robots:
        tape = read_tape(log, rid)
        v = replay(tape, start=start, stop=stop, policy=policy, settings=settings, proto=get())
        out.append(Replayed(v, tape.complete, trace_of(tape)))
    return out


def replay_files(files: list, *, robot: Optional[int] = None, start: Optional[int] = None,
                 stop: Optional[int] = None, policy: Optional[str] = None, settings: Optional[dict] = None,
                 scheduler=None) -> list[Replayed]:
    """replay_file of every file, in file order: on `scheduler` (a
    tripatrol.engine Scheduler or its text), by default on a process pool of a
    worker per CPU; in this process when there is one file or one CPU."""
    files = [os.fspath(f) for f in files]
    if scheduler is None:
        workers = min(engine.default_workers(), len(files))
        scheduler = engine.Scheduler("processes", workers) if workers > 1 else engine.Scheduler("serial")
    tasks = [engine.Task(k, replay_file, (f, robot, start, stop, policy, settings), cost=_size(f),
                         label=os.path.basename(f)) for k, f in enumerate(files)]
    done: dict = {}
    with engine.open_pool(scheduler) as pool:
        for o in pool.run(tasks):
            done[o.task.key] = o
    for k in range(len(files)):
        if done[k].error is not None:
            raise done[k].error
    return [r for k in range(len(files)) for r in done[k].value]


def _size(path: str) -> float:
    try:
        return float(os.path.getsize(path))
    except OSError:
        return 0.0
