"""An experiment reconstructed from its robots' logs alone.

Each recorded patroller's black box says where it was put (its first
snapshot: the triangle it was placed in), which moves it asked for (its
OUTPUT digests: the target triangle) and when a move was done (the moved
flag of its INPUT).  From them: every patroller's trajectory, the visits
(time, triangle) and the refresh metrics, computed by the emulator's own
code (tripatrol.metrics.refresh) over those visits.

Time is the log's: a record's time minus the first patroller's first
INPUT, in rounds of the HELLO's round length.  For an emulated run with
synchronous rounds this is the emulator's own clock, and the metrics equal
the emulator's; with unsynchronised rounds a patroller learns of an
arrival at its next step, which may fall in the next round, so an arrival
may count up to one round late.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .._core import ffi, lib
from ..errors import TripatrolError
from ..metrics import refresh
from .tape import Tape


@dataclass
class Experiment:
    patrollers: dict[int, list[tuple[int, int]]]   # robot id -> [(round, triangle entered)]
    n: int                                          # triangles the metrics are over
    window: tuple[int, int]
    max_refresh: int
    mean_refresh: Optional[float]
    per_triangle_max_refresh: np.ndarray
    visits: np.ndarray                              # per triangle
    rounds: int                                     # the last round seen
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"patrollers": {str(k): v for k, v in self.patrollers.items()}, "triangles": self.n,
                "window": list(self.window), "max_refresh": self.max_refresh,
                "mean_refresh": self.mean_refresh, "rounds": self.rounds,
                "per_triangle_max_refresh": self.per_triangle_max_refresh.tolist(),
                "visits": self.visits.tolist(), "notes": self.notes}


def _first_state(tape: Tape):
    node = ffi.new("tp_node *")
    s = tape.snapshots[0] if tape.snapshots else None
    if s is None or lib.tp_snap_decode(node, s.data, len(s.data)) != 0:
        return None, None
    return node, s


@dataclass
class PatrolTrace:
    """What the experiment needs of one recorded patroller's tape (small:
    a worker replaying the tape sends it back): the log times of its
    first and last rounds, its round length (its HELLO's), and the
    triangles it entered with the log time of each entry."""
    robot: int
    first_t: int
    last_t: int
    round_ms: Optional[int]         # None: no HELLO
    entered: list[tuple[int, int]]  # (log time in ns, triangle)


def trace_of(tape: Tape) -> Optional[PatrolTrace]:
    """A patroller's trace (None for a mapping robot or an empty tape):
    placed where its first snapshot says, then each triangle its OUTPUT
    asked to move to (the C decoder reads it), entered when an INPUT says
    the move was done."""
    node, snap = _first_state(tape)
    if node is None or int(node.cfg.role) != int(lib.TP_ROLE_PATROLLER) or not tape.n_rounds:
        return None
    c = tape.packed.c
    entered: list[tuple[int, int]] = []
    pat = node.pat
    # placed by the experimenter: an arrival from no triangle, still to report
    if snap.index < c.n_rounds and pat.has_expect and pat.arrived and \
            int(getattr(pat, "from")) == int(lib.TP_TRI_NONE):
        entered.append((int(c.rounds[snap.index].t), int(pat.expect)))
    target = None
    out_code, ok = int(lib.TP_LOG_OUTPUT), int(lib.TP_LOG_OK)
    rec = ffi.new("tp_log_rec *")
    there = int(lib.TP_MOVED_THERE)
    for r in c.rounds[snap.index:c.n_rounds]:
        if r.moved and target is not None:
            # a move that ended elsewhere or was given up entered no triangle
            # the log can name: the patroller locates itself afresh
            if r.moved == there:
                entered.append((int(r.t), target))
            target = None
        o = r.output
        if o.len and c.data[o.off] == out_code and lib.tp_log_decode(c.data + o.off, o.len, rec) == ok \
                and rec.u.output.has_move:
            target = int(rec.u.output.move_to)
    hello = tape.hello
    return PatrolTrace(robot=tape.robot, first_t=int(c.rounds[0].t), last_t=int(c.rounds[c.n_rounds - 1].t),
                       round_ms=int(hello["round_ms"]) if hello else None,
                       entered=entered)


def reconstruct(tapes: list, *, n: Optional[int] = None, window: Optional[tuple[int, int]] = None,
                proto=None) -> Experiment:
    """The experiment of these tapes (every recorded robot of one run, as
    Tapes or as their PatrolTraces; the patrollers are the ones that
    count).  n: the triangles of the region (default: the highest triangle
    visited + 1)."""
    traces = [t if isinstance(t, PatrolTrace) else trace_of(t) for t in tapes]
    pats = [t for t in traces if t is not None]
    if not pats:
        raise TripatrolError("no recorded patroller: the trajectories and refresh times need the "
                             "patrollers' logs (record them too)")
    round_ms = next((t.round_ms for t in pats if t.round_ms is not None), None)
    if not round_ms:
        raise TripatrolError("no HELLO record gives the round length")
    round_ns = round_ms * 1_000_000
    t0 = min(t.first_t for t in pats)
    when = lambda t: int(round((t - t0) / round_ns))
    trajectories = {t.robot: [(when(x), tri) for x, tri in t.entered] for t in pats}
    times = np.array([x for tr in trajectories.values() for x, _ in tr], dtype=np.int64)
    tris = np.array([y for tr in trajectories.values() for _, y in tr], dtype=np.int64)
    last = max(when(t.last_t) for t in pats)
    notes = []
    if n is None:
        n = int(tris.max()) + 1 if len(tris) else 0
        notes.append(f"the region's size is not known: the metrics are over triangles 0..{n - 1} "
                     "(give the environment for all of them)")
    elif len(tris) and int(tris.max()) >= n:
        raise TripatrolError(f"a patroller entered triangle {int(tris.max())}, but the region has {n}")
    a, b = window if window is not None else (0, last)
    res = refresh(times, tris, n, a, b)
    return Experiment(patrollers=trajectories, n=n, window=(a, b), max_refresh=res.max_refresh,
                      mean_refresh=res.mean_refresh, per_triangle_max_refresh=res.per_vertex,
                      visits=np.bincount(tris, minlength=n).astype(np.int64), rounds=last, notes=notes)
