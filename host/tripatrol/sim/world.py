"""Building and driving the C world model (host/csrc/world.c) from an Env.

World owns every array the C side points into (nodes, outboxes, links,
grid, the arrival log) and every object a node points at (the loggers
attached with ``attach_logger``), and keeps them alive as long as the C
can reach them; ``snapshot``/``restore`` copy the arrays, since the whole
state of the swarm lives in them and in nothing else.

Constants shared with the C (roles, the id space, drop reasons, table
sizes) are read from it through cffi, never restated here.
"""
from __future__ import annotations

import math
import mmap
import numbers
import os
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .._core import ffi, lib
from ..cnames import names, strerror
from ..errors import TripatrolError
from ..policies import policy_id
from .physics import Physics

ROLE_MAPPING, ROLE_PATROLLER = int(lib.TP_ROLE_MAPPING), int(lib.TP_ROLE_PATROLLER)
MAX_ROBOT_ID = int(lib.TP_ROBOT_NONE) - 1  # TP_ROBOT_NONE means "none"
#: the firmware's drop reasons (tp_drop), by value: DROP_REASONS[k] names drop[k]
DROP_REASONS = names(lib.tp_drop_name, lib.TP_DROP_COUNT)
RANGE_MARGIN = 1.02  # the range reaches the longest side with a little room
#: mapping robots a thread of the world's step takes at a time (a spatial
#: block); a world has at most one thread per two such chunks, since with
#: fewer robots the waits of each slot cost more than a thread gains (tests
#: set it to 1 to cut small swarms into many pieces)
CHUNK_ROBOTS = 128
#: the largest inbox entries kept from round to round (World._link_rx): a
#: larger swarm's are built every round from the senders' records, which
#: stay in the caches when those entries would not
LINK_RX_BYTES_MAX = 16 << 20


#: arrays this large are given mappings of their own, in huge pages
HUGE_PAGES_FROM = 2 << 20


class _Array:
    """A zeroed array of n `ctype` for the world's state, aligned to 64
    bytes (a cache line).  A large one gets an anonymous mapping of its
    own and asks for huge pages (at 10^5 robots the nodes alone are 100 MB,
    whose 4 KB pages the TLB cannot cover: measured +33% robot-rounds/s at
    100,599 robots, none at 10,166).  `ptr` is what the C side points at,
    `buf` its bytes (snapshots)."""

    def __init__(self, ctype: str, n: int):
        size = max(1, n) * ffi.sizeof(ctype)
        if size >= HUGE_PAGES_FROM:
            self._keep = mmap.mmap(-1, size)  # page-aligned, zeroed
            if hasattr(mmap, "MADV_HUGEPAGE"):
                try:
                    self._keep.madvise(mmap.MADV_HUGEPAGE)
                except OSError:
                    pass  # no huge pages here: ordinary ones
            base = ffi.from_buffer("char[]", self._keep)
        else:
            self._keep = ffi.new("char[]", size + 64)
            base = self._keep + (-int(ffi.cast("uintptr_t", self._keep)) % 64)
        self.ptr = ffi.cast(f"{ctype} *", base)
        self.buf = ffi.buffer(base, size)


def default_threads() -> int:
    """Threads of the world's step when none are asked for: every core."""
    return os.cpu_count() or 1


@dataclass
class Channel:
    """The radio/IR channel: independent loss, optional Gilbert-Elliott
    bursts per receiver, bearing resolution."""
    loss: float = 0.0  # loss probability per message and receiver (good state)
    burst_loss: float = 0.0  # loss probability in the bad state
    burst_enter: float = 0.0  # per step, good -> bad
    burst_leave: float = 0.5  # per step, bad -> good
    sectors: int = 8  # IR receivers (bearing resolution); 0 = exact
    range: Optional[float] = None  # metres; default: the longest side * 1.02


def _prob32(p: float, what: str) -> int:
    if not 0.0 <= p <= 1.0:
        raise TripatrolError(f"{what} must be a probability in [0, 1] (got {p})")
    return min(int(round(p * 2**32)), 2**32 - 1)


def _sides(triangles: np.ndarray) -> np.ndarray:
    """Unique undirected triangulation sides (a < b)."""
    e = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    e.sort(axis=1)
    return np.unique(e, axis=0)


def _grid(points: np.ndarray, cell: float):
    """Cell CSR of the points: (x0, y0, w, h, cell_of_point, cell_off, cell_items)."""
    x0, y0 = points.min(axis=0) - 1e-9
    w = int(math.floor((points[:, 0].max() - x0) / cell)) + 1
    h = int(math.floor((points[:, 1].max() - y0) / cell)) + 1
    cx = np.floor((points[:, 0] - x0) / cell).astype(np.int64)
    cy = np.floor((points[:, 1] - y0) / cell).astype(np.int64)
    cells = cy * w + cx
    items = np.argsort(cells, kind="stable").astype(np.int32)
    off = np.zeros(w * h + 1, dtype=np.int32)
    np.cumsum(np.bincount(cells, minlength=w * h), out=off[1:])
    return x0, y0, w, h, cx, cy, off, items


def _links(points: np.ndarray, rng: float, grid) -> tuple[np.ndarray, np.ndarray]:
    """All ordered pairs (i, j), i != j, within range, found through the grid
    (never all pairs).  Returned as CSR (off, to) sorted by i then j."""
    x0, y0, w, h, cx, cy, off, items = grid
    n = len(points)
    src_all, dst_all = [], []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            nx, ny = cx + dx, cy + dy
            ok = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
            i = np.nonzero(ok)[0]
            c = ny[ok] * w + nx[ok]
            counts = off[c + 1] - off[c]
            src = np.repeat(i, counts)
            starts = np.repeat(off[c], counts)
            within = np.arange(len(src)) - np.repeat(np.cumsum(counts) - counts, counts)
            dst = items[starts + within]
            d2 = ((points[src] - points[dst]) ** 2).sum(axis=1)
            keep = (d2 <= rng * rng) & (src != dst)
            src_all.append(src[keep])
            dst_all.append(dst[keep])
    src = np.concatenate(src_all)
    dst = np.concatenate(dst_all)
    order = np.lexsort((dst, src))
    src, dst = src[order], dst[order]
    link_off = np.zeros(n + 1, dtype=np.int32)
    np.cumsum(np.bincount(src, minlength=n), out=link_off[1:])
    return link_off, dst.astype(np.int32)


def _bearings(points, headings, src, dst, sectors: int) -> np.ndarray:
    """Bearing (256 units a turn) at which src hears dst, quantised: the
    C's tp_world_bearing (what the patrollers hear), for every link."""
    x = np.ascontiguousarray(points[:, 0], dtype=np.float64)
    y = np.ascontiguousarray(points[:, 1], dtype=np.float64)
    h = np.ascontiguousarray(headings, dtype=np.float64)
    src = np.ascontiguousarray(src, dtype=np.int32)
    dst = np.ascontiguousarray(dst, dtype=np.int32)
    out = np.zeros(len(src), dtype=np.uint8)
    if len(src):
        lib.tp_world_link_bearings(ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", y),
                                   ffi.from_buffer("double[]", h), ffi.from_buffer("int32_t[]", src),
                                   ffi.from_buffer("int32_t[]", dst), len(src), int(sectors),
                                   ffi.from_buffer("uint8_t[]", out))
    return out


def _robot_ids(n_map: int, max_pat: int, link_off: np.ndarray, link_to: np.ndarray) -> np.ndarray:
    """16-bit robot ids.  Ids need only be unique among the robots one
    robot can hear and their neighbours (two hops), so a swarm larger than
    the id space reuses them far apart: mapping robot i gets i mod M, and a
    clash within two hops is recoloured greedily.  The patrollers, which go
    everywhere, take the top max_pat ids, which no mapping robot uses."""
    space = MAX_ROBOT_ID + 1 - max_pat  # ids 0..space-1 for mapping robots
    ids = np.arange(n_map + max_pat, dtype=np.int64)
    ids[n_map:] = space + np.arange(max_pat)
    if n_map <= space:
        return ids
    ids[:n_map] %= space
    adj = [link_to[link_off[i]:link_off[i + 1]] for i in range(n_map)]
    for i in range(space, n_map):  # only reused ids can clash
        near = set()
        for j in adj[i]:
            near.add(int(ids[j]))
            near.update(int(ids[k]) for k in adj[j] if k != i)
        if int(ids[i]) in near:
            ids[i] = next(c for c in range(space) if c not in near)
    return ids


#: the fields of tp_world that hold addresses (arrays, hooks)
_WORLD_POINTERS = tuple(name for name, f in ffi.typeof("tp_world").fields
                        if f.type.kind in ("pointer", "function"))


class World:
    """A swarm of tp_nodes at an environment's points, plus patroller slots."""

    def __init__(self, env, policy: str, *, max_patrollers: int, seed: int = 0,
                 channel: Channel | None = None, slots_per_round: int = 1, jitter: int = 0,
                 move_rounds: int | None = None, speed: float | None = None,
                 log_capacity: int = 1 << 16, threads: int | None = None, physics=None):
        if not getattr(env, "has_mesh", False) or env.owners is None:
            raise TripatrolError(f"{env.name or 'this environment'}: the emulator needs robot "
                                 "positions, triangles and owners (an adjacency-only file is not enough)")
        ch = channel or Channel()
        pts = np.asarray(env.points, dtype=np.float64)
        tris = np.asarray(env.triangles, dtype=np.int64)
        owners = np.asarray(env.owners, dtype=np.int64)
        self.env, self.policy = env, policy
        self.n_map, self.n_tri = len(pts), len(tris)
        self.max_pat = int(max_patrollers)
        if self.max_pat >= MAX_ROBOT_ID // 2:
            raise TripatrolError(f"{self.max_pat} patrollers exceed the 16-bit robot ids")
        n_bots = self.n_map + self.max_pat
        self.slots_per_round = int(slots_per_round)
        if int(jitter) < 0 or (int(jitter) > 0 and
                               2 * (self.slots_per_round - int(jitter)) <= self.slots_per_round + int(jitter)):
            # the world keeps two outbox versions per robot: a sender twice as
            # fast as a receiver would overwrite one it has not heard yet
            raise TripatrolError(f"a jitter of {jitter} slots in rounds of {slots_per_round}: the "
                                 "fastest period must be more than half the slowest")

        sides = _sides(tris)
        longest = float(np.sqrt(((pts[sides[:, 0]] - pts[sides[:, 1]]) ** 2).sum(axis=1)).max())
        rng_m = float(ch.range) if ch.range is not None else longest * RANGE_MARGIN
        if rng_m < longest:
            raise TripatrolError(f"range {rng_m:g} m is shorter than the longest side ({longest:g} m): "
                                 "the two robots of that side could not hear each other")
        self.range = rng_m
        grid = _grid(pts, rng_m)
        link_off, link_to = _links(pts, rng_m, grid)
        rs = np.random.default_rng(seed)
        headings = rs.uniform(0.0, 2 * np.pi, self.n_map)
        src = np.repeat(np.arange(self.n_map), np.diff(link_off))
        link_bearing = _bearings(pts, headings, src, link_to, ch.sectors)
        centroids = pts[tris].mean(axis=1)

        # arrays the C side points into; kept as attributes so they live on
        self._keep = dict(link_off=link_off, link_to=link_to, link_bearing=link_bearing,
                          cell_off=grid[6], cell_items=grid[7],
                          cx=np.ascontiguousarray(centroids[:, 0]),
                          cy=np.ascontiguousarray(centroids[:, 1]),
                          tri_v=np.ascontiguousarray(tris, dtype=np.int32).ravel(),
                          tri_owner=np.ascontiguousarray(owners, dtype=np.int32))
        self._arrays = {  # the large state, by field of tp_world
            "nodes": _Array("char", lib.tp_world_node_size() * n_bots),
            "radio": _Array("tp_wradio", 2 * n_bots),  # two cache lines a robot and version
            "bots": _Array("tp_wbot", n_bots),  # a cache line a robot
            "sent": _Array("tp_wsent", 2 * n_bots)}
        self._nodes = self._arrays["nodes"].ptr
        self._radio, self._bots = self._arrays["radio"].ptr, self._arrays["bots"].ptr
        self._sent = self._arrays["sent"].ptr
        self._radio_n = ffi.new("uint8_t[]", 2 * n_bots)
        # what each mapping robot hears from its links, rebuilt from the
        # arrays (tp_world_links_rx): derived state, not in snapshots; a
        # swarm whose entries would not stay in the caches has none
        rx_entries = lib.tp_world_link_rx_size(self.n_map, int(link_off[-1]))
        if rx_entries * ffi.sizeof("tp_rx") <= LINK_RX_BYTES_MAX:
            self._link_rx_array = _Array("tp_rx", rx_entries)
            self._link_rx = self._link_rx_array.ptr
            self._link_rx_n = ffi.new("int16_t[]", max(1, self.n_map))
        else:
            self._link_rx = self._link_rx_n = ffi.NULL
        self._pats = ffi.new("tp_wpat[]", max(self.max_pat, 1))
        pair_cap = max(self.max_pat, 1) * 256
        self._pair_pat = ffi.new("int32_t[]", pair_cap)
        self._pair_next = ffi.new("int32_t[]", pair_cap)
        self._log = ffi.new("tp_arrival[]", log_capacity)

        w = self.w = ffi.new("tp_world *")
        w.n_map, w.n_bots, w.n_tri, w.n_pat, w.max_pat = self.n_map, n_bots, self.n_tri, 0, self.max_pat
        w.nodes = ffi.cast("struct tp_node *", self._nodes)
        w.radio, w.bots, w.sent, w.pats = self._radio, self._bots, self._sent, self._pats
        w.radio_n, w.link_rx, w.link_rx_n = self._radio_n, self._link_rx, self._link_rx_n
        k = self._keep
        w.link_off = ffi.from_buffer("int32_t[]", k["link_off"])
        w.link_to = ffi.from_buffer("int32_t[]", k["link_to"])
        w.link_bearing = ffi.from_buffer("uint8_t[]", k["link_bearing"])
        w.grid_x0, w.grid_y0, w.grid_w, w.grid_h = float(grid[0]), float(grid[1]), grid[2], grid[3]
        w.grid_cell = rng_m
        w.cell_off = ffi.from_buffer("int32_t[]", k["cell_off"])
        w.cell_items = ffi.from_buffer("int32_t[]", k["cell_items"])
        w.tri_cx = ffi.from_buffer("double[]", k["cx"])
        w.tri_cy = ffi.from_buffer("double[]", k["cy"])
        w.tri_v = ffi.from_buffer("int32_t[]", k["tri_v"])
        w.tri_owner = ffi.from_buffer("int32_t[]", k["tri_owner"])
        w.pair_pat, w.pair_next, w.pair_cap = self._pair_pat, self._pair_next, pair_cap
        w.range, w.sectors = rng_m, int(ch.sectors)
        w.slot, w.slots, w.jitter = 0, self.slots_per_round, int(jitter)
        if physics is not None:  # moves last as long as driving takes (sim/physics.py)
            w.move_slots, w.speed = 1, 0.0
        elif move_rounds is not None:
            if int(move_rounds) < 1:
                raise TripatrolError(f"--move-rounds must be at least 1 (got {move_rounds})")
            w.move_slots, w.speed = int(move_rounds) * self.slots_per_round, 0.0
        else:
            if speed is None or speed <= 0:
                raise TripatrolError("give a fixed move time (rounds) or a positive speed (m/round)")
            w.move_slots, w.speed = 0, float(speed) / self.slots_per_round
        w.loss_good = _prob32(ch.loss, "the loss probability")
        w.loss_bad = _prob32(ch.burst_loss, "the burst loss probability")
        w.p_enter_bad = _prob32(ch.burst_enter, "the burst entry probability")
        w.p_leave_bad = _prob32(ch.burst_leave, "the burst exit probability")
        w.seed = (seed * 0x9E3779B97F4A7C15 + 0x632BE59BD9B4E019) & 0xFFFFFFFFFFFFFFFF
        self.threads = threads  # the setter checks it
        w.log, w.log_cap, w.log_len = self._log, log_capacity, 0

        self.ids = _robot_ids(self.n_map, self.max_pat, link_off, link_to)
        pid = policy_id(policy)
        phases = rs.integers(0, self.slots_per_round, n_bots) if self.slots_per_round > 1 else np.zeros(n_bots, int)
        clock_span = 1 << (8 * ffi.sizeof("tp_time"))  # the firmware clock (tp_time) wraps here
        clocks = rs.integers(0, clock_span, n_bots) if self.slots_per_round > 1 else np.zeros(n_bots, int)
        for i in range(n_bots):
            b = self._bots[i]
            mapping = i < self.n_map
            b.x, b.y = (float(pts[i, 0]), float(pts[i, 1])) if mapping else (0.0, 0.0)
            b.heading = float(headings[i]) if mapping else 0.0
            b.alive = 1 if mapping else 0
            b.next_slot = int(phases[i])
            rc = lib.tp_world_init_robot(w, i, int(self.ids[i]), ROLE_MAPPING if mapping else ROLE_PATROLLER,
                                         pid, ((seed << 20) ^ i) & 0xFFFFFFFFFFFFFFFF, int(clocks[i]))
            if rc != 0:
                raise TripatrolError(f"robot {i}: the firmware refused its configuration "
                                     f"({strerror(lib.tp_world_strerror, rc)})")
        for p in range(self.max_pat):
            self._pats[p].robot = self.n_map + p
            self._pats[p].target = -1
        lib.tp_world_links_rx(w)
        self._sides, self._tris, self._owners = sides, tris, owners
        for x, kind, args in self._deployment_calls():
            if kind == "side":
                if lib.tp_world_add_side(w, x, args[0]) != 0:
                    raise TripatrolError(f"robot {x}: more triangulation neighbours than its table holds "
                                         f"(TP_NBR_MAX = {lib.TP_NBR_MAX}); use a coarser triangulation")
            else:
                rc = lib.tp_world_add_owned(w, x, *args)
                if rc != 0:
                    raise TripatrolError(f"robot {x}: cannot take triangle {args[0]}: "
                                         f"{strerror(lib.tp_node_strerror, rc)}")

        self.physics = Physics(self, physics, seed) if physics is not None else None
        self.arrivals: list[np.ndarray] = []  # drained log chunks: (slot, patroller, tri)
        self.placed = 0
        self._external = None  # flags of the robots stepped outside (QEMU), or None
        self._ext_owner = None  # their stepper (tripatrol.sim.qemu.QemuSwarm)
        #: robot index -> the logger its node's event sink points at (kept
        #: alive here for as long as the sink points at it)
        self._sinks: dict = {}

    # ---- event sinks (loggers) ---------------------------------------------------
    def attach_logger(self, i: int, logger) -> None:
        """Point robot i's event sink at `logger` (a tripatrol.logs.robotlog
        .RobotLogger), which the world keeps alive until detach_logger."""
        if not 0 <= i < self.n_map + self.max_pat:
            raise TripatrolError(f"robot index {i} does not exist")
        ev = self.w.nodes[i].cfg.events
        ev.event = logger.event_hook  # the firmware's tp_logger_on_event
        ev.ctx = logger.ctx
        self._sinks[i] = logger

    def detach_logger(self, i: int) -> None:
        """Robot i's events go nowhere again; only then is its logger let go."""
        ev = self.w.nodes[i].cfg.events
        ev.event = ffi.NULL
        ev.ctx = ffi.NULL
        if self.w.bbox != ffi.NULL:
            self.w.bbox[i] = ffi.NULL
        self._sinks.pop(i, None)

    def attach_black_box(self, i: int) -> None:
        """Record robot i's rounds (inbox and outbox) into the logger
        attached to it (attach_logger first), as a robot's own loop does."""
        if i not in self._sinks:
            raise TripatrolError(f"robot index {i} has no logger to record into")
        if self.w.bbox == ffi.NULL:
            self._bbox = ffi.new("struct tp_logger *[]", self.n_map + self.max_pat)
            self.w.bbox = self._bbox
        self.w.bbox[i] = self._sinks[i].ptr

    def _reapply_sinks(self) -> None:
        """Every node's sink as attach/detach left it (after a restore, whose
        node bytes may name a logger since let go)."""
        for i in range(self.n_map + self.max_pat):
            ev = self.w.nodes[i].cfg.events
            lg = self._sinks.get(i)
            ev.event = lg.event_hook if lg is not None else ffi.NULL
            ev.ctx = lg.ctx if lg is not None else ffi.NULL

    # ---- deployment ------------------------------------------------------------
    def _deployment_calls(self):
        """(robot index, "side", (neighbour id,)) and (robot index, "owned",
        (tri, a, b, c)) in the order the robots are deployed."""
        ids = self.ids
        for a, b in self._sides.tolist():
            for x, y in ((a, b), (b, a)):
                yield x, "side", (int(ids[y]),)
        for t, (a, b, c) in enumerate(self._tris.tolist()):
            yield int(self._owners[t]), "owned", (t, int(ids[a]), int(ids[b]), int(ids[c]))

    def deployment(self, i: int) -> list[tuple]:
        """Robot i's deployment calls, in order, as its node received them:
        ("side", id) and ("owned", tri, a, b, c)."""
        return [(kind, *args) for x, kind, args in self._deployment_calls() if x == i]

    def set_external(self, indices, owner) -> None:
        """Robots stepped outside world.c (its callback), or none."""
        if not indices:
            self.w.external = ffi.NULL
            self._external, self._ext_owner = None, None
            return
        flags = ffi.new("uint8_t[]", self.n_map + self.max_pat)
        for i in indices:
            flags[i] = 1
        self._external, self._ext_owner = flags, owner
        self.w.external = flags

    # ---- threads -----------------------------------------------------------
    @property
    def threads(self) -> int:
        """Threads asked for (the results do not depend on it)."""
        return int(self.w.threads)

    @threads.setter
    def threads(self, n: int | None) -> None:
        n = default_threads() if n is None else n
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
            raise TripatrolError(f"threads must be a whole number of at least 1 (got {n!r})")
        self.w.threads = min(int(n), 2**31 - 1)
        self.w.chunk = CHUNK_ROBOTS

    @property
    def threads_used(self) -> int:
        """Threads a run would use now: no more than asked for, and no
        more than one per 2 * CHUNK_ROBOTS mapping robots."""
        return int(lib.tp_world_threads_used(self.w))

    # ---- time ------------------------------------------------------------
    @property
    def slot(self) -> int:
        return int(self.w.slot)

    @property
    def round(self) -> int:
        return self.slot // self.slots_per_round

    def _drain(self) -> None:
        n = int(self.w.log_len)
        if n:
            raw = np.frombuffer(ffi.buffer(self._log, n * ffi.sizeof("tp_arrival")), dtype=np.dtype(
                [("slot", "<i8"), ("patroller", "<i4"), ("tri", "<i4")])).copy()
            self.arrivals.append(raw)
            self.w.log_len = 0
        if self.physics is not None:
            self.physics.drain()

    def run_rounds(self, rounds: int) -> None:
        todo = int(rounds) * self.slots_per_round
        while todo > 0:
            before = self.slot
            rc = lib.tp_world_run(self.w, todo)
            todo -= self.slot - before
            if rc == lib.TP_WORLD_EFULL:
                self._drain()
            elif rc == lib.TP_WORLD_EEXT and self._ext_owner is not None:
                self._drain()
                self._ext_owner.raise_error()
            elif rc != 0:
                raise TripatrolError(f"the world refused to run: {strerror(lib.tp_world_strerror, rc)}")
        self._drain()

    # ---- events ------------------------------------------------------------
    def add_patroller(self, tri: int) -> int:
        if self.placed >= self.max_pat:
            raise TripatrolError(f"no free patroller slot ({self.max_pat} reserved)")
        if not 0 <= tri < self.n_tri:
            raise TripatrolError(f"start triangle {tri} is out of range (0..{self.n_tri - 1})")
        p = self.placed
        if lib.tp_world_place_patroller(self.w, p, int(tri)) == -1:
            self._drain()
            lib.tp_world_place_patroller(self.w, p, int(tri))
        self.placed += 1
        i = self.n_map + p
        if self._external is not None and self._external[i]:
            # the placement tp_world_place_patroller gave the twin
            ids, (a, b, c) = self.ids, self._tris[tri].tolist()
            self._ext_owner.placed(i, int(tri), int(ids[self._owners[tri]]), int(ids[a]),
                                   int(ids[b]), int(ids[c]))
        return p

    def kill_robot(self, robot: int) -> bool:
        """Silence mapping robot `robot`.  Returns False (and changes
        nothing) if it was already silent."""
        if not 0 <= robot < self.n_map:
            raise TripatrolError(f"mapping robot {robot} does not exist (0..{self.n_map - 1})")
        return lib.tp_world_kill(self.w, int(robot)) == 1

    def kill_patroller(self, p: int) -> bool:
        """Silence patroller `p`.  Returns False (and changes nothing) if it
        was already silent."""
        if not 0 <= p < self.placed:
            raise TripatrolError(f"patroller {p} does not exist (0..{self.placed - 1})")
        return lib.tp_world_kill(self.w, self.n_map + int(p)) == 1

    def alive_patrollers(self) -> int:
        return sum(int(self._bots[self.n_map + p].alive) for p in range(self.placed))

    def alive_mapping(self) -> np.ndarray:
        return np.array([self._bots[i].alive for i in range(self.n_map)], dtype=bool)

    def arrival_log(self) -> np.ndarray:
        self._drain()
        if not self.arrivals:
            return np.zeros(0, dtype=[("slot", "<i8"), ("patroller", "<i4"), ("tri", "<i4")])
        if len(self.arrivals) > 1:
            self.arrivals = [np.concatenate(self.arrivals)]
        return self.arrivals[0]

    def counters(self) -> dict:
        c = self.w.c
        nd = int(lib.TP_DROP_COUNT)
        drops = ffi.new("uint64_t[]", nd)
        lib.tp_world_node_drops(self.w, drops, nd)
        return {"sent_ir": int(c.sent_ir), "sent_radio": int(c.sent_radio), "heard": int(c.heard),
                "lost": int(c.lost), "inbox_full": int(c.inbox_full), "moves": int(c.moves),
                "node_drops": [int(drops[i]) for i in range(nd)]}

    # ---- state -------------------------------------------------------------
    def _buffers(self):
        """The world's state, as buffers (link_rx is derived from them)."""
        return [a.buf for a in self._arrays.values()] + [
            ffi.buffer(self._radio_n), ffi.buffer(self._pats), ffi.buffer(self._log)]

    def snapshot(self) -> dict:
        if self._external is not None:
            raise TripatrolError("a world with QEMU robots cannot be snapshotted (their state is in QEMU)")
        if self.physics is not None:
            raise TripatrolError("a world with physics cannot be snapshotted (its bodies are not kept)")
        self._drain()
        return {"bufs": [bytes(b) for b in self._buffers()],
                "world": bytes(ffi.buffer(self.w)), "placed": self.placed,
                "arrivals": [a.copy() for a in self.arrivals]}

    def restore(self, snap: dict) -> None:
        """Back to the state of `snap` (taken from a world of the same
        shape).  The pointers stay this world's own: the snapshot's bytes
        hold the addresses of the arrays (and the loggers, QEMU hooks) of
        whichever world it was taken from, which may be gone."""
        sizes = [len(b) for b in self._buffers()] + [ffi.sizeof("tp_world")]
        if [len(d) for d in snap["bufs"]] + [len(snap["world"])] != sizes:
            raise TripatrolError("this snapshot is of a world of another shape")
        ptrs = {name: getattr(self.w, name) for name in _WORLD_POINTERS}
        for b, data in zip(self._buffers(), snap["bufs"]):
            b[:] = data
        ffi.buffer(self.w)[:] = snap["world"]
        for name, value in ptrs.items():
            setattr(self.w, name, value)
        lib.tp_world_links_rx(self.w)
        self._reapply_sinks()
        self.placed = snap["placed"]
        self.arrivals = [a.copy() for a in snap["arrivals"]]
