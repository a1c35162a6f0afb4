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


def _trajectory(tape: Tape, proto, t0: int, round_ns: int) -> list[tuple[int, int]]:
    node, snap = _first_state(tape)
    out: list[tuple[int, int]] = []
    rounds = tape.rounds[snap.index:] if snap is not None else []
    if not rounds:
        return out
    pat = node.pat
    # placed by the experimenter: an arrival from no triangle, still to report
    placed = pat.has_expect and pat.arrived and int(getattr(pat, "from")) == int(lib.TP_TRI_NONE)
    when = lambda r: int(round((r.t - t0) / round_ns))  # noqa: E731
    if placed:
        out.append((when(rounds[0]), int(pat.expect)))
    target = None
    out_code = int(lib.TP_LOG_OUTPUT)
    for r in rounds:
        if r.moved and target is not None:
            out.append((when(r), target))
            target = None
        if r.output and r.output[0] == out_code:
            v = proto.decode(r.output).values
            if v["oflags"]["has_move"]:
                target = int(v["move_to"])
    return out


def reconstruct(tapes: list[Tape], *, n: Optional[int] = None, window: Optional[tuple[int, int]] = None,
                proto=None) -> Experiment:
    """The experiment of these tapes (every recorded robot of one run; the
    patrollers are the ones that count).  n: the triangles of the region
    (default: the highest triangle visited + 1)."""
    from ..protocol import load
    proto = proto or load()
    pats = []
    for tape in tapes:
        node, _ = _first_state(tape)
        if node is not None and int(node.cfg.role) == int(lib.TP_ROLE_PATROLLER) and tape.rounds:
            pats.append(tape)
    if not pats:
        raise TripatrolError("no recorded patroller: the trajectories and refresh times need the "
                             "patrollers' logs (record them too)")
    round_ms = next((int(t.hello["round_ms"]) for t in pats if t.hello), None)
    if not round_ms:
        raise TripatrolError("no HELLO record gives the round length")
    round_ns = round_ms * 1_000_000
    t0 = min(t.rounds[0].t for t in pats)
    trajectories = {t.robot: _trajectory(t, proto, t0, round_ns) for t in pats}
    times = np.array([x for tr in trajectories.values() for x, _ in tr], dtype=np.int64)
    tris = np.array([y for tr in trajectories.values() for _, y in tr], dtype=np.int64)
    last = max(int(round((t.rounds[-1].t - t0) / round_ns)) for t in pats)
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
