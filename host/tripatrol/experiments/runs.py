"""One patrol run of the experiments: ``patrol_run(spec) -> RunOutcome``.

Every patrol run of ``tripatrol experiment`` goes through ``patrol_run``;
nothing else in this package calls the emulator or the kernel to patrol
(the worst-case section is graph-level by nature and uses
``tripatrol.env`` directly).  A ``RunSpec`` is small and picklable (the
environment travels by name), so specs can be farmed out to worker
processes; a ``RunOutcome`` holds what the analyses need: the refresh
metrics of the window, the worst-idleness series and, per patroller, the
rounds at which it entered which triangle.

All times are in rounds.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..env import resolve
from ..errors import TripatrolError
from ..sim import emulator, spread_starts
from ..sim.physics import PhysicsConfig


@dataclass(frozen=True)
class RunSpec:
    env: str  # a name (or file) that tripatrol.env.resolve understands
    policy: str
    rounds: int
    starts: tuple = ()  # triangle ids at round 0; empty: `robots` spread like spread_starts
    robots: int = 1
    additions: tuple = ()  # ((round, count), ...): patrollers added at that round
    move_rounds: int = 1
    seed: int = 0
    window: Optional[tuple] = None  # (a, b) in rounds, default (0, rounds]
    sample_every: Optional[int] = None  # worst idleness every k rounds
    loss: float = 0.0
    async_rounds: bool = False
    cruise_mms: Optional[int] = None  # on the floor (the patrollers drive) at this cruise speed; None: move_rounds
    trace: bool = True
    tag: tuple = ()  # the caller's key, e.g. ("fig4d", "lfv-e", 7, 1)

    def patrollers_at(self, t: int) -> int:
        """Patrollers present at round t (those added at t included)."""
        base = len(self.starts) if self.starts else self.robots
        return base + sum(c for (r, c) in self.additions if r <= t)

    def phases(self) -> list[tuple[int, int, int]]:
        """(a, b, patrollers) for each stretch between additions."""
        cuts = sorted({int(r) for r, _ in self.additions if 0 < r < self.rounds})
        edges = [0] + cuts + [self.rounds]
        return [(a, b, self.patrollers_at(a)) for a, b in zip(edges, edges[1:])]


@dataclass
class RunOutcome:
    spec: RunSpec
    backend: str  # "emulator"
    n: int
    max_refresh: int  # over the window, rounds
    mean_refresh: Optional[float]
    sample_every: Optional[int]
    idleness: Optional[np.ndarray]  # worst idleness at t = k, 2k, ... (rounds)
    # per patroller: (rounds, triangles) of each triangle it entered, in order
    entries: Optional[list] = None
    messages: dict = field(default_factory=dict)
    elapsed: float = 0.0

    # --- what the analyses read -------------------------------------------------
    def sample_times(self) -> np.ndarray:
        if self.idleness is None:
            return np.zeros(0, dtype=np.int64)
        return self.sample_every * np.arange(1, len(self.idleness) + 1, dtype=np.int64)

    def idleness_in(self, a: int, b: int) -> np.ndarray:
        """The worst-idleness samples taken at rounds t with a < t <= b."""
        t = self.sample_times()
        return self.idleness[(t > a) & (t <= b)] if self.idleness is not None else t

    def moves_in(self, a: int, b: int) -> int:
        """Moves (triangles entered) made by all patrollers in rounds (a, b]."""
        if not self.entries:
            raise TripatrolError("this run kept no trace of the patrollers' moves")
        return int(sum(((r > a) & (r <= b)).sum() for r, _ in self.entries))

    def rounds_per_move(self, a: int, b: int) -> float:
        """Patroller-rounds spent in (a, b] per move made: the measured cost of a move."""
        active = 0
        for i in range(len(self.entries or [])):
            joined = self._joined(i)
            active += max(0, b - max(a, joined))
        moves = self.moves_in(a, b)
        return active / moves if moves else float("inf")

    def _joined(self, i: int) -> int:
        """The round patroller i joined (0 for those present from the start)."""
        base = len(self.spec.starts) if self.spec.starts else self.spec.robots
        if i < base:
            return 0
        k = base
        for r, c in sorted(self.spec.additions):
            k += c
            if i < k:
                return int(r)
        return 0

    def walk(self, i: int = 0, a: int = 0, b: int | None = None) -> np.ndarray:
        """Triangles patroller i entered in rounds (a, b]."""
        r, tri = self.entries[i]
        b = self.spec.rounds if b is None else b
        return tri[(r > a) & (r <= b)]

    def cover_round(self, starts) -> Optional[int]:
        """First round by which every triangle was entered or started on."""
        first = np.full(self.n, np.iinfo(np.int64).max, dtype=np.int64)
        first[np.asarray(list(starts), dtype=np.int64)] = 0
        for r, tri in self.entries or []:
            np.minimum.at(first, tri, r)
        c = int(first.max())
        return None if c == np.iinfo(np.int64).max else c


def starts_of(spec: RunSpec, n: int) -> list[int]:
    return [int(s) for s in spec.starts] if spec.starts else spread_starts(n, spec.robots)


_ENVS: dict = {}


def load_env(name: str):
    """The environment of a spec, built once per process."""
    env = _ENVS.get(name)
    if env is None:
        env = _ENVS[name] = resolve(name)
    return env


def patrol_run(spec: RunSpec) -> RunOutcome:
    """Run one patrol in the emulator (the real firmware core in host/csrc/world.c)."""

    env = load_env(spec.env)
    t0 = time.perf_counter()
    physics = None
    if spec.cruise_mms is not None:
        physics = PhysicsConfig(cruise_mms=int(spec.cruise_mms))
    res = emulator.run_emulated(
        env, spec.policy, starts=list(spec.starts) or None,
        robots=None if spec.starts else spec.robots, rounds=spec.rounds, seed=spec.seed,
        move_rounds=None if physics else spec.move_rounds, loss=spec.loss, async_rounds=spec.async_rounds,
        add=tuple(spec.additions), window=spec.window, sample_every=spec.sample_every,
        physics=physics or False,
        threads=1)  # the plan's runs go side by side on the sweep engine: one core each
    out = _from_emulator(spec, env, res)
    out.elapsed = time.perf_counter() - t0
    return out


def _from_emulator(spec: RunSpec, env, res) -> RunOutcome:
    """Read an EmuResult (tripatrol/sim/emulator.py): its arrival log
    (round, patroller, triangle), placements included, becomes the entries."""
    entries = None
    arr = res.arrivals
    if spec.trace:
        arr = np.asarray(arr, dtype=np.int64).reshape(-1, 3)
        order = np.lexsort((arr[:, 0], arr[:, 1]))
        arr = arr[order]
        count = spec.patrollers_at(spec.rounds)
        entries = []
        for p in range(count):
            rows = arr[arr[:, 1] == p]
            entries.append((rows[:, 0].copy(), rows[:, 2].copy()))
    idle = res.idleness
    return RunOutcome(spec=spec, backend="emulator", n=env.n, max_refresh=int(res.max_refresh),
                      mean_refresh=res.mean_refresh, sample_every=spec.sample_every,
                      idleness=None if idle is None else np.asarray(idle, dtype=np.int64),
                      entries=entries, messages=dict(res.messages))
