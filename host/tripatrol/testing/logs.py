"""Recorded logs for tests: which files, which robots, their replays.

The same reading and replaying ``tripatrol replay LOG|DIR`` does, as a
library: a directory means its .mcap files, and every robot a file holds
black-box records of is replayed.
"""
from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Optional

from ..errors import TripatrolError


def log_files(target) -> list[str]:
    """The log files of a file, a directory (its .mcap files), an emulated
    run's result (its ``recorded`` files), a {robot: path} mapping or a list
    of paths.  TripatrolError when there are none."""
    if isinstance(target, (str, os.PathLike)):
        p = os.fspath(target)
        if os.path.isdir(p):
            files = sorted(os.path.join(p, f) for f in os.listdir(p) if f.endswith(".mcap"))
            if not files:
                raise TripatrolError(f"{p}: no .mcap log files in it")
            return files
        if not os.path.exists(p):
            raise TripatrolError(f"{p}: no such file or directory")
        return [p]
    recorded = getattr(target, "recorded", None)
    if recorded is not None:
        if not recorded:
            raise TripatrolError("the run recorded no robot: run it with record=True "
                                 "(tripatrol_swarm) or record=DIR (run_emulated)")
        target = recorded
    if isinstance(target, Mapping):
        return [os.fspath(p) for _, p in sorted(target.items())]
    files = [os.fspath(p) for p in target]
    if not files:
        raise TripatrolError("no log files given")
    return files


def replay_files(files, robot: Optional[int] = None, *, start=None, stop=None, policy=None,
                 read=None) -> list:
    """The Verdict of every robot in the files (only of `robot` if given),
    in file order; several files must be of one run (replay.runs.one_run).
    read: how a file is read (default read_records, the fast way
    `tripatrol replay` reads: the same tapes as read_log's)."""
    from ..protocol import get
    from ..replay import read_tape, replay, robots_in
    from ..replay.tape import read_records

    read = read or read_records
    proto = get()
    files = list(files)
    if len(files) > 1:  # one run's files, as `tripatrol replay DIR` requires
        from ..replay.runs import one_run
        one_run(os.path.dirname(files[0]) or ".", files)
    out = []
    for path in files:
        log = read(path)
        robots = robots_in(log)
        if robot is not None:
            if robot not in robots:
                if len(files) == 1:
                    read_tape(log, robot)  # raises the reason, naming the robots it has
                continue
            robots = [robot]
        elif not robots:
            read_tape(log)  # raises the one-line reason
        for rid in robots:
            out.append(replay(read_tape(log, rid), start=start, stop=stop, policy=policy, proto=proto))
    if robot is not None and not out:
        raise TripatrolError(f"none of the {len(files)} log files holds black-box records of robot {robot}")
    return out
