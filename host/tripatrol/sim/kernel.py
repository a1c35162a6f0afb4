"""The graph-level patrol kernel: the spec's semantics, run in C.

``run_graph`` is the notebook-friendly entry point; it returns a
``GraphRunResult`` with the refresh metrics of the window (a, b] and numpy
arrays of per-vertex figures.  All the stepping happens in
host/csrc/kernel.c, whose decisions come from firmware/core/src/policy.c.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import numpy as np

from .._core import ffi, lib
from ..cnames import strerror
from ..errors import TripatrolError
from ..graph import Graph
from ..policies import policy_id

#: steps per C call when positions are streamed out (bounds the buffer)
TRACE_CHUNK = 65536
#: seconds one C call should last: between calls Python handles signals
#: (Ctrl-C) and reports progress, so a run answers within about this long
CALL_SECONDS = 0.1
#: most samples of the idleness series kept in memory (8 bytes each)
MAX_SERIES = 1 << 27
#: most robot steps (steps x robots) a run may take: about half a day at
#: the kernel's hundred million robot steps a second (docs/BENCHMARKS.md),
#: as the emulator bounds its own (sim.emulator.MAX_ROBOT_STEPS)
MAX_ROBOT_STEPS = 4 * 10 ** 12
#: most positions (steps x robots) a streamed trace may write: about
#: 10 GB of JSON lines
MAX_TRACE_POSITIONS = 2 * 10 ** 9


def spread_starts(n: int, robots: int) -> list[int]:
    """R robots placed deterministically over vertex ids: robot i starts on
    vertex floor(i * n / R) (so 3 robots on 111 vertices start on 0, 37, 74)."""
    if robots < 1:
        raise TripatrolError(f"the number of robots must be at least 1 (got {robots})")
    return [(i * n) // robots for i in range(robots)]


#: the plural of the places a run starts on
PLURAL = {"vertex": "vertices", "triangle": "triangles"}


def check_run(n: int, starts, robots, length, window, *, thing: str, unit: str):
    """Shared checks of a run's arguments (kernel and emulator): the number of
    steps or rounds, the starts (given, or `robots` spread), the window.
    Returns (length, starts, (a, b)); raises TripatrolError naming the problem."""
    length = int(length)
    if length < 0:
        raise TripatrolError(f"the number of {unit} must not be negative (got {length})")
    if starts is None:
        if robots is None:
            raise TripatrolError(f"give the start {thing} of each robot or a number of robots")
        if int(robots) > n:
            # (spread over more robots than places would stack them; and a
            # typo of a huge count would only fill memory)
            raise TripatrolError(f"{robots} robots cannot be spread over {n} start {PLURAL.get(thing, thing + 's')}: "
                                 f"at most one robot per {thing} ({n}); give the starts (spread_starts) to stack them")
        starts = spread_starts(n, int(robots))
    starts = [int(s) for s in starts]
    if not starts:
        raise TripatrolError("at least one robot is needed")
    for s in starts:
        if not 0 <= s < n:
            raise TripatrolError(f"start {thing} {s} is out of range (there are {n}, 0..{n - 1})")
    a, b = (0, length) if window is None else (int(window[0]), int(window[1]))
    if not 0 <= a <= b <= length:
        raise TripatrolError(f"window ({a}, {b}] is outside the run: need 0 <= a <= b <= {unit} = {length}")
    return length, starts, (a, b)


def check_budget(steps: int, robots: int, trace: bool = False) -> None:
    """Refuse a kernel run out of all proportion, before it starts: more
    than MAX_ROBOT_STEPS robot steps, or a trace of more than
    MAX_TRACE_POSITIONS positions; each one line naming the largest run
    that fits."""
    work = int(steps) * int(robots)
    if work > MAX_ROBOT_STEPS:
        raise TripatrolError(f"{steps:,} steps of {robots} robot(s) are {work:,} robot steps; at most "
                             f"{MAX_ROBOT_STEPS:,} (about half a day of running): run at most "
                             f"{MAX_ROBOT_STEPS // int(robots):,} steps")
    if trace and (int(steps) + 1) * int(robots) > MAX_TRACE_POSITIONS:
        raise TripatrolError(f"a trace of {steps:,} steps of {robots} robot(s) writes "
                             f"{(int(steps) + 1) * int(robots):,} positions; at most {MAX_TRACE_POSITIONS:,} "
                             f"(about 10 GB): trace at most {MAX_TRACE_POSITIONS // int(robots) - 1:,} steps")


def lower_bound(n: int, robots: int) -> int:
    """ceil(n / r): no r robots, one move per step, refresh every vertex faster."""
    return -(-n // robots)


@dataclass
class GraphRunResult:
    policy: str
    n: int
    robots: int
    steps: int
    window: tuple[int, int]
    starts: list[int]
    seed: int
    max_refresh: int
    mean_refresh: Optional[float]  # None when no gap ended in the window
    refresh_count: int  # number of gaps that ended in the window
    lower_bound: int
    per_vertex_max_refresh: np.ndarray  # int64, n
    visits: np.ndarray  # int64, n: the visit counter (one per arriving robot)
    edge_uses: np.ndarray  # int64, m
    final_positions: list[int]
    sample_every: Optional[int] = None
    idleness: Optional[np.ndarray] = None  # worst idleness at t = k, 2k, ...
    trace: Optional[np.ndarray] = field(default=None, repr=False)  # (steps+1, r)

    @property
    def ratio(self) -> float:
        return self.max_refresh / self.lower_bound

    def to_dict(self, per_vertex: bool = True) -> dict:
        d = {
            "policy": self.policy,
            "n": self.n,
            "robots": self.robots,
            "steps": self.steps,
            "window": list(self.window),
            "starts": self.starts,
            "seed": self.seed,
            "max_refresh": self.max_refresh,
            "mean_refresh": self.mean_refresh,
            "refresh_count": self.refresh_count,
            "lower_bound": self.lower_bound,
            "ratio": self.ratio,
            "final_positions": self.final_positions,
        }
        return add_series(d, self, per_vertex)


def add_series(d: dict, result, per_vertex: bool) -> dict:
    """The arrays of a kernel or emulator result, for its JSON form (the
    per-vertex figures feed `tripatrol env show --heat`)."""
    if per_vertex:
        d["per_vertex_max_refresh"] = result.per_vertex_max_refresh.tolist()
        d["visits"] = result.visits.tolist()
    if result.idleness is not None:
        d["sample_every"] = result.sample_every
        d["idleness"] = result.idleness.tolist()
    return d


class _Kernel:
    """Owns the C kernel state and the arrays it points into."""

    def __init__(self, graph: Graph, policy: int, starts: Sequence[int], seed: int):
        self.graph = graph
        self.r = len(starts)
        self._offsets = np.ascontiguousarray(graph.offsets, dtype=np.int32)
        self._arcs = np.ascontiguousarray(graph.arcs, dtype=np.int32)
        self.vertices = ffi.new("tp_vertex_state[]", graph.n)
        self.edges = ffi.new("tp_counter[]", max(graph.m, 1))
        self.pos = np.zeros(max(self.r, 1), dtype=np.int32)
        self._starts = np.asarray(starts, dtype=np.int32)
        self.k = ffi.new("tp_kernel *")
        rc = lib.tp_kernel_init(
            self.k, policy, graph.n, graph.m,
            ffi.from_buffer("int32_t[]", self._offsets),
            ffi.from_buffer("tp_arc[]", self._arcs),
            self.vertices, self.edges, self.r,
            ffi.from_buffer("int32_t[]", self.pos),
            ffi.from_buffer("int32_t[]", self._starts),
            seed & 0xFFFFFFFFFFFFFFFF)
        if rc != 0:  # Python checks first; this is a guard, not the message
            raise TripatrolError(f"the kernel refused its setup: {strerror(lib.tp_kernel_strerror, rc)}")

    def counters(self, cdata, count: int) -> np.ndarray:
        return np.frombuffer(ffi.buffer(cdata, count * ffi.sizeof(cdata[0])),
                             dtype=np.int64).reshape(count, -1)


class _Pace:
    """Steps per C call, grown or shrunk so that a call lasts about CALL_SECONDS."""

    def __init__(self) -> None:
        self._clock = time.perf_counter
        self.steps = 64  # grows fast (x4 a call) to what CALL_SECONDS allows
        self._t = 0.0

    def start(self) -> None:
        self._t = self._clock()

    def took(self, steps: int) -> None:
        dt = self._clock() - self._t
        if steps < self.steps:
            return  # a short last call says little
        if dt <= 0:
            self.steps *= 4
        else:
            self.steps = int(min(max(steps * CALL_SECONDS / dt, 1), steps * 4.0))


def run_graph(graph: Graph, policy: str, starts: Sequence[int] | None = None,
              steps: int = 1000, window: tuple[int, int] | None = None, *,
              robots: int | None = None, seed: int = 0,
              sample_every: int | None = None, trace: bool = False,
              on_positions: Callable[[int, np.ndarray], None] | None = None,
              progress: Callable[[int, int], None] | None = None,
              ) -> GraphRunResult:
    """Run `policy` on `graph` for `steps` steps and measure refresh times.

    starts: the start vertex of each robot (robot i starts on starts[i]);
        or give `robots=R` to spread R robots with ``spread_starts``.
    window: (a, b), the window (a, b] of the spec; default (0, steps].
    sample_every: also record the worst current idleness every k steps.
    trace: keep every robot's position at every step (steps+1 rows).
    on_positions: called as on_positions(t0, rows) with the positions for
        t = t0, t0+1, ... in chunks, for streaming a trace of a long run.
    progress: called as progress(steps_done, steps) between the C calls.

    The C runs in calls of about CALL_SECONDS each, so Ctrl-C (a
    KeyboardInterrupt) stops a run of any length at once.
    """
    pid = policy_id(policy)
    n = graph.n
    graph.require_connected()
    steps, starts, (a, b) = check_run(n, starts, robots, steps, window, thing="vertex", unit="steps")
    check_budget(steps, len(starts), trace=trace or on_positions is not None)
    if sample_every is not None and int(sample_every) < 1:
        raise TripatrolError(f"the sampling interval must be at least 1 step (got {sample_every})")
    t_max = (1 << 63) - 1  # tp_kernel: int64_t steps
    if steps > t_max or (sample_every is not None and int(sample_every) > t_max):
        raise TripatrolError(f"at most {t_max} steps (a C int64_t)")
    if sample_every and steps // int(sample_every) > MAX_SERIES:
        raise TripatrolError(f"sampling every {sample_every} steps of {steps} keeps "
                             f"{steps // int(sample_every)} samples: at most {MAX_SERIES} (sample less often)")

    kr = _Kernel(graph, pid, starts, seed)
    k = kr.k
    lib.tp_kernel_set_window(k, a, b)
    series = None
    if sample_every:
        series = np.zeros(max(steps // int(sample_every), 1), dtype=np.int64)
        lib.tp_kernel_set_series(k, int(sample_every), ffi.from_buffer("int64_t[]", series), len(series))

    r = len(starts)
    if trace and (steps + 1) * r > MAX_SERIES * 2:
        raise TripatrolError(f"a trace of {steps} steps of {r} robots is too large to keep in memory "
                             "(stream it with on_positions, as `tripatrol sim --trace FILE` does)")
    kept = np.empty((steps + 1, r), dtype=np.int32) if trace else None
    if kept is not None:
        kept[0] = starts
    if on_positions is not None:
        on_positions(0, np.asarray([starts], dtype=np.int32))

    pace = _Pace()

    def advance(count: int) -> None:
        """Take `count` steps in short C calls, streaming positions out if asked."""
        streaming = kept is not None or on_positions is not None
        buf = np.empty((min(count, TRACE_CHUNK), r), dtype=np.int32) if streaming and count else None
        done = 0
        while done < count:
            c = min(count - done, pace.steps if buf is None else min(pace.steps, TRACE_CHUNK))
            t0 = k.t
            if buf is not None:
                lib.tp_kernel_set_trace(k, ffi.from_buffer("int32_t[]", buf), t0 + 1, c)
            pace.start()
            lib.tp_kernel_run(k, c)
            pace.took(c)
            if buf is not None:
                rows = buf[:c]
                if kept is not None:
                    kept[t0 + 1:t0 + 1 + c] = rows
                if on_positions is not None:
                    on_positions(t0 + 1, rows)
            done += c
            if progress is not None:
                progress(int(k.t), steps)
        if buf is not None:
            lib.tp_kernel_set_trace(k, ffi.NULL, 0, 0)

    advance(b)
    per_vertex = np.zeros(n, dtype=np.int64)
    max_refresh = int(lib.tp_kernel_window_close(k, ffi.from_buffer("int64_t[]", per_vertex)))
    gap_count, gap_sum = int(k.gap_count), int(k.gap_sum)
    advance(steps - b)

    vstate = kr.counters(kr.vertices, n)  # columns: last, count, max_gap, rotor
    estate = kr.counters(kr.edges, max(graph.m, 1))[:graph.m]
    return GraphRunResult(
        policy=policy, n=n, robots=r, steps=steps, window=(a, b), starts=starts,
        seed=seed, max_refresh=max_refresh,
        mean_refresh=(gap_sum / gap_count) if gap_count else None,
        refresh_count=gap_count, lower_bound=lower_bound(n, r),
        per_vertex_max_refresh=per_vertex, visits=vstate[:, 1].copy(),
        edge_uses=estate[:, 1].copy(), final_positions=kr.pos[:r].tolist(),
        sample_every=int(sample_every) if sample_every else None,
        idleness=series[:int(k.series_len)].copy() if series is not None else None,
        trace=kept)
