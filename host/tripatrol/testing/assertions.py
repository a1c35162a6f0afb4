"""The checks a lab's tests make, as plain functions.

Each raises AssertionError whose message says what a researcher needs to
act on: which robot diverged and at which round, which triangle waited too
long and between which rounds, the numbers against the bound.  Times are in
rounds, as in an emulated run's result (EmuResult).
"""
from __future__ import annotations

import os
from typing import Optional

from ..errors import TripatrolError
from . import logs

#: triangles (or robots) listed in a message before "... and N more"
SHOWN = 10


def assert_replay_identical(target, robot: Optional[int] = None, *, start: Optional[int] = None,
                            stop: Optional[int] = None, allow_incomplete: bool = False) -> list:
    """Every recorded robot, replayed through this tripatrol's C core, does
    exactly what its log says it did (tripatrol replay).

    target: a log file, a directory of them (its .mcap files), an emulated
    run's result (its ``recorded`` files) or a RecordedLogs (tripatrol_logs).
    robot: replay only this robot.  start/stop: rounds, as ``--from/--to``.
    Fails when a robot diverges (the first divergence: round and what
    differed), when a file cannot be replayed, when files of two runs are
    given together, when a robot has no round to replay, or when a log is
    not whole (cut, damaged, records lost, no end of stream: identical as
    far as it goes is not verified), unless `allow_incomplete` (a capture
    stopped by hand has no end of stream).  Returns the Verdicts.
    """
    __tracebackhide__ = True  # pytest: the failure shows at the caller's line
    try:
        if callable(getattr(target, "replay", None)):  # a RecordedLogs: its files read once
            verdicts = target.replay(robot, start=start, stop=stop)
        else:
            verdicts = logs.replay_files(logs.log_files(target), robot, start=start, stop=stop)
    except TripatrolError as e:
        # a log that cannot be replayed fails the check: nothing was verified
        raise AssertionError(f"cannot replay: {e}") from None
    empty = [v for v in verdicts if v.rounds == 0]
    if empty:
        v = empty[0]
        raise AssertionError(f"robot {v.robot} ({v.path}): no round to replay after its first snapshot"
                             + (" in the rounds asked for" if start is not None or stop is not None else ""))
    cut = [v for v in verdicts if v.identical and not v.complete and not allow_incomplete]
    if cut:
        v = cut[0]
        more = f" (and {len(cut) - 1} more)" if len(cut) > 1 else ""
        raise AssertionError(f"robot {v.robot} ({v.path}): its log is incomplete ({'; '.join(v.incomplete)}): "
                             f"identical as far as it goes, the rest not verified{more} "
                             "(allow_incomplete=True to accept that)")
    bad = [v for v in verdicts if not v.identical]
    if bad:
        lines = [divergence_text(bad[0])]
        if len(verdicts) > 1:
            where = ", ".join(f"robot {v.robot} at round {v.first_divergence.round}" for v in bad[:SHOWN])
            more = f" and {len(bad) - SHOWN} more" if len(bad) > SHOWN else ""
            lines.append(f"{len(bad)} of {len(verdicts)} robots diverge: {where}{more}")
        raise AssertionError("\n".join(lines))
    return verdicts


def divergence_text(v) -> str:
    """A diverging Verdict as the replay CLI tells it: the round, what
    differed, the rounds before as recorded."""
    d = v.first_divergence
    lines = [f"robot {v.robot} does not replay as recorded: it diverges at round {d.round} "
             f"(replayed rounds {v.first_round}..{v.last_round} of {os.fspath(v.path)})"]
    lines += [f"  {w}" for w in d.what]
    if d.context:
        lines.append("  the rounds before, as recorded:")
        for c in d.context:
            ev = f"; events: {', '.join(map(str, c['events']))}" if c.get("events") else ""
            lines.append(f"    round {c.get('round')}: heard {c.get('messages')}; sent {c.get('output')}{ev}")
    lines.append(f"  (see it with: tripatrol replay {os.fspath(v.path)} --robot {v.robot})")
    return "\n".join(lines)


def _run_text(result) -> str:
    """'hardware16, lfv-e, 1 patroller': which run a message is about."""
    parts = [str(x) for x in (getattr(result, "env", None), getattr(result, "policy", None)) if x]
    r = getattr(result, "robots", None)
    if r is not None:
        parts.append(f"{r} patroller{'s' if r != 1 else ''}")
    return ", ".join(parts)


def _live_triangles(result):
    """The triangles that still exist at the end of the run: all of them,
    unless mapping robots were killed; then those the emulator measured
    (it zeroes the refresh of the triangles that vanished)."""
    n = int(result.n)
    phases = getattr(result, "phases", None) or []
    if not phases or phases[-1].triangles == n:
        return None
    alive = result.per_vertex_max_refresh > 0
    if int(alive.sum()) != phases[-1].triangles or tuple(result.window)[1] != result.rounds:
        raise ValueError("mapping robots were killed in this run and the triangles that remain "
                         "cannot be told from the result: pass triangles=[...]")
    return alive


def assert_all_visited_within(result, rounds: int, after: int = 0, *, triangles=None) -> None:
    """No triangle waits more than `rounds` rounds for a visit, from round
    `after` to the end of the run.

    Precisely, for each triangle v, from the result's arrivals (round,
    patroller, triangle; a patroller's start counts as a visit): with
    after < t1 < ... < tk the rounds v was visited in (after, end], every
    gap t1 - after, t(i+1) - t(i) and end - tk is at most `rounds` (end:
    the run's last round; a triangle never visited waits end - after).
    That is the emulator's max refresh over the window (after, end]
    (tripatrol.metrics.refresh) with every triangle counted as visited at
    `after` as well: the wait for a first visit counts too, and a wait that
    began before `after` counts from `after`.

    triangles: the triangles that must be visited (ids, or a boolean mask);
    default all, or those that remain when mapping robots were killed.
    """
    __tracebackhide__ = True
    import numpy as np

    from ..metrics import refresh

    if getattr(result, "arrivals", None) is None:
        raise TypeError("assert_all_visited_within needs a run's arrivals (an emulated run's result)")
    n, end = int(result.n), int(result.rounds)
    after, rounds = int(after), int(rounds)
    if not 0 <= after < end:
        raise ValueError(f"after={after} is outside the run (0 <= after < {end} rounds)")
    if triangles is None:
        among = _live_triangles(result)
    else:
        among = np.asarray(triangles)
        if among.dtype != bool:
            mask = np.zeros(n, dtype=bool)
            mask[among.astype(np.int64)] = True
            among = mask
    arr = np.asarray(result.arrivals, dtype=np.int64)
    times = np.concatenate([arr[:, 0], np.full(n, after, dtype=np.int64)])
    verts = np.concatenate([arr[:, 2], np.arange(n, dtype=np.int64)])
    worst = refresh(times, verts, n, after, end, among=among).per_vertex
    bad = np.flatnonzero(worst > rounds)
    if not len(bad):
        return
    bad = bad[np.lexsort((bad, -worst[bad]))]  # longest wait first
    counted = n if among is None else int(np.count_nonzero(among))
    lines = [f"{len(bad)} of {counted} triangles wait more than {rounds} rounds for a visit "
             f"in rounds {after}..{end} ({_run_text(result)}):"]
    for v in bad[:SHOWN]:
        seen = arr[(arr[:, 2] == v) & (arr[:, 0] > after) & (arr[:, 0] <= end), 0]
        lines.append(f"  triangle {int(v)}: {int(worst[v])} rounds, {_where(np.unique(seen).tolist(), after, end)}")
    if len(bad) > SHOWN:
        lines.append(f"  ... and {len(bad) - SHOWN} more: {', '.join(str(int(v)) for v in bad[SHOWN:])}")
    raise AssertionError("\n".join(lines))


def _where(seen: list[int], after: int, end: int) -> str:
    """Where a triangle's longest wait is, in words (for the message only:
    whether the check passes is refresh's answer)."""
    if not seen:
        return f"without any visit (rounds {after}..{end})"
    marks = [after] + seen + [end]
    k = max(range(len(marks) - 1), key=lambda i: marks[i + 1] - marks[i])
    lo, hi = marks[k], marks[k + 1]
    if k == 0:
        return f"before its first visit, at round {hi}" + (f" (counted from round {after})" if after else "")
    if k == len(marks) - 2:
        return f"from its last visit, at round {lo}, to the end of the run (round {end})"
    return f"between its visits at rounds {lo} and {hi}"


def assert_max_refresh_below(result, bound: float) -> None:
    """The run's max refresh (result.max_refresh: the longest time, in
    rounds, any triangle waited between visits over the result's window,
    as tripatrol.metrics.refresh defines it) is below `bound` rounds."""
    __tracebackhide__ = True
    import numpy as np

    mx = int(result.max_refresh)
    if mx < bound:
        return
    per = np.asarray(result.per_vertex_max_refresh)
    worst = int(np.argmax(per))
    over = np.flatnonzero(per >= bound)
    over = over[np.lexsort((over, -per[over]))]
    a, b = (int(x) for x in result.window)
    shown = ", ".join(f"{int(v)} ({int(per[v])})" for v in over[:SHOWN])
    more = f", ... and {len(over) - SHOWN} more" if len(over) > SHOWN else ""
    msg = (f"max refresh {mx} rounds is not below {bound:g}: the worst triangle is {worst} "
           f"({int(per[worst])} rounds between visits), over rounds {a}..{b} ({_run_text(result)}); "
           f"{len(over)} of {len(per)} triangles reach {bound:g} rounds: {shown}{more}")
    lb = getattr(result, "lower_bound_rounds", None)
    if lb is not None:
        msg += (f". For scale: no patrol does better than ceil(n/r) = {result.lower_bound} moves, "
                f"{lb:.0f} rounds at this run's {result.rounds_per_move:.2f} rounds per move")
    raise AssertionError(msg)
