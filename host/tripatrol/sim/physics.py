"""The emulator's physical world (host/csrc/physics.c) from Python.

``Physics(world, cfg, seed)`` gives a ``World`` (sim/world.py) its floor:
every patroller becomes an r-one body driven by the navigation controller
(firmware/nav), the mapping robots discs at their positions, IR the
r-one's geometry; a move then lasts as long as driving takes, and ends when
the navigation says so.  This object owns every array the C side points
into (the patrollers' bodies, the move log, the path samples) and keeps
them alive with the world; the world drains it with its arrival log.

Constants shared with the C (the motor period, the navigation's defaults,
TP_MOVED_*) are read from it, never restated here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .._core import ffi, lib
from ..cnames import names
from ..errors import TripatrolError

#: tp_phys_move as numpy reads it
MOVE_DTYPE = np.dtype([("start_slot", "<i8"), ("end_slot", "<i8"), ("patroller", "<i4"), ("from", "<i4"),
                       ("to", "<i4"), ("ended", "<i4"), ("how", "u1"), ("pad", "u1"), ("bumps", "<u2"),
                       ("waits", "<u2"), ("path_mm", "<f8"), ("dist_mm", "<f8"), ("turn_rad", "<f8")],
                      align=True)
#: tp_phys_sample
SAMPLE_DTYPE = np.dtype([("slot", "<i8"), ("patroller", "<i4"), ("pad", "<i4"), ("x", "<f8"), ("y", "<f8"),
                         ("th", "<f8")], align=True)
#: how a move ended (tp_inbox.moved), by value
HOW = {i: n for i, n in enumerate(names(lib.tp_moved_name, int(lib.TP_MOVED_GAVE_UP) + 1))
       if i != int(lib.TP_MOVED_NONE)}
ROUND_MS = 500  # the r-one's round
#: the bearings of a world with physics: the r-one's 16 directions (its 8
#: receivers and the pairs between them), for the mapping robots' links too
SECTORS = 16
LOG_CAPACITY = 1 << 16


def _nav_defaults() -> dict:
    cfg = ffi.new("tp_nav_cfg *")
    lib.tp_nav_cfg_default(cfg)
    return {name: getattr(cfg, name) for name, _ in ffi.typeof("tp_nav_cfg").fields}


NAV_DEFAULTS = _nav_defaults()


def _prob32(p: float, what: str) -> int:
    if not 0.0 <= p <= 1.0:
        raise TripatrolError(f"{what} must be a probability in [0, 1] (got {p})")
    return min(int(round(p * 2**32)), 2**32 - 1)


@dataclass
class PhysicsConfig:
    """The floor's parameters.  The navigation's are its C defaults
    (NAV_DEFAULTS) unless given; faults are per patroller round while a
    move is under way."""
    cruise_mms: Optional[int] = None  # the navigation's cruise speed (mm/s)
    nav: Optional[dict] = None        # any other tp_nav_cfg field by name
    p_bump: float = 0.0               # a phantom bump (one sensor, one period)
    p_lose: float = 0.0               # a corner of the move falls silent ...
    lose_rounds: int = 3              # ... for this many rounds
    path_every: int = 0               # slots between samples of the bodies (0: none)
    rx_half: float = 33.75            # receivers' and emitters' half-angles, degrees
    tx_half: float = 33.75


def _vertex_triangles(n_map: int, tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CSR of the triangles around each mapping robot."""
    t = np.repeat(np.arange(len(tris), dtype=np.int32), 3)
    v = tris.ravel()
    order = np.argsort(v, kind="stable")
    off = np.zeros(n_map + 1, dtype=np.int32)
    np.cumsum(np.bincount(v, minlength=n_map), out=off[1:])
    return off, np.ascontiguousarray(t[order], dtype=np.int32)


class Physics:
    """The physical world of one World (see the module docstring)."""

    def __init__(self, world, cfg: PhysicsConfig | None = None, seed: int = 0):
        cfg = cfg or PhysicsConfig()
        self.world, self.cfg = world, cfg
        n_pat = max(world.max_pat, 1)
        self._pats = ffi.new("char[]", int(lib.tp_phys_pat_size()) * n_pat)
        self._ids = np.ascontiguousarray(world.ids, dtype=np.uint16)
        self._vt_off, self._vt_tri = _vertex_triangles(world.n_map, np.asarray(world._tris, dtype=np.int64))
        self._moves = ffi.new("tp_phys_move[]", LOG_CAPACITY)
        self._path = ffi.new("tp_phys_sample[]", LOG_CAPACITY if cfg.path_every else 1)
        ph = self.ph = ffi.new("tp_phys *")
        ph.pats = ffi.cast("struct tp_phys_pat *", self._pats)
        ph.ids = ffi.from_buffer("uint16_t[]", self._ids)
        ph.vt_off = ffi.from_buffer("int32_t[]", self._vt_off)
        ph.vt_tri = ffi.from_buffer("int32_t[]", self._vt_tri)
        lib.tp_nav_cfg_default(ffi.addressof(ph.nav))
        nav = dict(cfg.nav or {})
        if cfg.cruise_mms is not None:
            nav["cruise_mms"] = cfg.cruise_mms
        for name, value in nav.items():
            if name not in NAV_DEFAULTS:
                raise TripatrolError(f"the navigation has no setting {name!r} "
                                     f"(it has {', '.join(sorted(NAV_DEFAULTS))})")
            try:
                setattr(ph.nav, name, int(value))
            except OverflowError:
                raise TripatrolError(f"navigation setting {name}={value} is out of range") from None
        if ph.nav.cruise_mms < 1:
            raise TripatrolError(f"the cruise speed must be at least 1 mm/s (got {ph.nav.cruise_mms})")
        ph.rx_half, ph.tx_half = float(cfg.rx_half), float(cfg.tx_half)
        ph.slot_us = ROUND_MS * 1000 // world.slots_per_round
        ph.p_bump = _prob32(cfg.p_bump, "the bump fault's probability")
        ph.p_lose = _prob32(cfg.p_lose, "the lost-corner fault's probability")
        if not 1 <= int(cfg.lose_rounds) <= 255:
            raise TripatrolError(f"a lost corner stays silent 1..255 rounds (got {cfg.lose_rounds})")
        ph.lose_rounds = int(cfg.lose_rounds)
        ph.rng = (seed * 0xD1B54A32D192ED03 + 0x8CB92BA72F3D8DD7) & 0xFFFFFFFFFFFFFFFF or 1
        ph.moves, ph.moves_cap, ph.moves_len = self._moves, LOG_CAPACITY, 0
        ph.path, ph.path_cap, ph.path_len = self._path, len(self._path), 0
        if int(cfg.path_every) < 0:
            raise TripatrolError(f"path samples every {cfg.path_every} slots: give 0 (none) or more")
        ph.path_every = int(cfg.path_every)
        self.moves: list[np.ndarray] = []
        self.samples: list[np.ndarray] = []
        world.w.phys = ph

    def drain(self) -> None:
        """Move the C logs into Python (the world calls it with its own)."""
        ph = self.ph
        for buf, n, out, dt in ((self._moves, int(ph.moves_len), self.moves, MOVE_DTYPE),
                                (self._path, int(ph.path_len), self.samples, SAMPLE_DTYPE)):
            if n:
                out.append(np.frombuffer(ffi.buffer(buf, n * dt.itemsize), dtype=dt).copy())
        ph.moves_len = ph.path_len = 0

    def move_log(self) -> np.ndarray:
        self.drain()
        return np.concatenate(self.moves) if self.moves else np.zeros(0, dtype=MOVE_DTYPE)

    def path_log(self) -> np.ndarray:
        self.drain()
        return np.concatenate(self.samples) if self.samples else np.zeros(0, dtype=SAMPLE_DTYPE)

    def counters(self) -> dict:
        c = self.ph.c
        return {name: int(getattr(c, name)) for name, _ in ffi.typeof("tp_phys_counters").fields}

    def locate(self, x: float, y: float) -> int:
        """The triangle holding (x, y) (metres), or -1."""
        return int(lib.tp_phys_locate(self.world.w, float(x), float(y)))


def config_of(physics) -> Optional[PhysicsConfig]:
    """run_emulated's physics argument: False/None (off), True (the
    defaults) or a PhysicsConfig."""
    if physics is None or physics is False:
        return None
    if physics is True:
        return PhysicsConfig()
    if isinstance(physics, PhysicsConfig):
        return physics
    raise TripatrolError(f"physics must be True, False or a PhysicsConfig (got {physics!r})")


@dataclass
class PhysicsResult:
    """What the floor recorded in a run.  Times in rounds since the
    placement of the first patrollers (the run's round 0)."""
    moves: np.ndarray        # MOVE_DTYPE, one row per move ended
    samples: np.ndarray      # SAMPLE_DTYPE (when sampled)
    counters: dict
    slots_per_round: int
    t0_slot: int
    cruise_mms: int

    @classmethod
    def of(cls, world, t0_round: int) -> "PhysicsResult":
        ph = world.physics
        return cls(moves=ph.move_log(), samples=ph.path_log(), counters=ph.counters(),
                   slots_per_round=world.slots_per_round, t0_slot=t0_round * world.slots_per_round,
                   cruise_mms=int(ph.ph.nav.cruise_mms))

    def rounds(self, slots: np.ndarray) -> np.ndarray:
        return (np.asarray(slots, dtype=np.float64) - self.t0_slot) / self.slots_per_round

    @property
    def durations(self) -> np.ndarray:
        """Rounds each move took, from the core's order to its end."""
        m = self.moves
        return (m["end_slot"] - m["start_slot"]) / self.slots_per_round

    def summary(self) -> dict:
        m, d = self.moves, self.durations
        how = {name: int(np.sum(m["how"] == v)) for v, name in HOW.items()}

        def stats(x):
            x = np.asarray(x, dtype=np.float64)
            return None if not len(x) else {"mean": float(x.mean()), "min": float(x.min()),
                                            "max": float(x.max()), "std": float(x.std())}
        corr = {}
        if len(m) > 2 and np.ptp(d) > 0:
            for key, x in (("path", m["path_mm"]), ("distance", m["dist_mm"]), ("turn", m["turn_rad"])):
                if np.ptp(x) > 0:
                    corr[key] = float(np.corrcoef(d, x)[0, 1])
        return {"moves": int(len(m)), "ended": how, "cruise_mms": self.cruise_mms,
                "duration_rounds": stats(d), "path_mm": stats(m["path_mm"]),
                "distance_mm": stats(m["dist_mm"]), "turn_deg": stats(np.degrees(m["turn_rad"])),
                "bumps": int(m["bumps"].sum()) if len(m) else 0,
                "correlation_with_duration": corr, "counters": self.counters}
