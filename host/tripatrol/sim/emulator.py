"""The software-in-the-loop emulator: a whole swarm of real firmware cores.

Every mapping robot and every patroller is a ``tp_node`` (firmware/core),
stepped round by round by the C world model in host/csrc/world.c, which
also models the channels (IR beacons with bearings, radio packets, range,
loss) and the patrollers' motion.  Python builds the world from an
environment, injects events (patrollers added, robots killed) and reads the
results back.

Contract (what callers may rely on):

    run_emulated(env, policy, *, starts=None, robots=None, rounds,
                 seed=0, move_rounds=None, speed=None, loss=0.0, burst=None,
                 async_rounds=False, add=(), kill=(), window=None,
                 sample_every=None, progress=None, log_streams=(),
                 threads=None) -> EmuResult

- ``env``: a ``tripatrol.env.Env`` with points, triangles and owners.
- ``starts``: triangle ids of the env (one per patroller at round 0), or
  ``robots=R`` spread like the kernel's ``spread_starts``.
- ``rounds``: rounds to run (at least 1, and at most what the arrival log
  and the time budget allow: see ``MAX_ARRIVALS``, ``MAX_ROBOT_STEPS``).
  Times in the result are in rounds.
- ``move_rounds``: fixed rounds per move; default from the distance between
  triangle centres and ``speed`` (metres per round).
- ``add``: (round, count) pairs: patrollers added at that round, spread over
  the triangles.  ``kill``: (round, "robot"|"patroller", id) triples; each
  robot or patroller can be killed once, and only once it exists.
- at most one patroller per triangle (``robots``, ``starts`` and ``add``
  together); the dual graph of the triangles must be connected.
- ``window``: (a, b) in rounds, default (0, rounds].
- ``sample_every``: worst idleness every k rounds (``idleness`` series).
- ``progress``: called as progress(rounds_done, rounds_total).
- ``threads``: threads of the world's step (default: every core); the
  result is bit-identical for any number.

EmuResult carries the kernel's metrics (max_refresh and mean_refresh in
rounds, lower_bound = ceil(n/r) in moves; the ``*_rounds`` / ``*_moves``
properties name the unit and convert at the measured rounds per move),
per-triangle arrays, message counters (sent, lost, dropped by reason), the
idleness series and the log of arrivals (round, patroller, triangle), one
row per move; ``trajectories()`` groups it per patroller.  Its JSON form
(``to_dict``) labels every time with its unit.
"""
from __future__ import annotations

import contextlib
import math
import sys
import time
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import numpy as np

from .. import argtypes
from .._core import ffi, lib
from ..errors import RunFailure, TripatrolError
from ..logs.robotlog import RobotLogger
from ..logs.stream import LogStream, StreamClosed, parse_log_stream
from ..metrics import idleness_series, refresh
from ..policies import policy_id
from . import qemu as qemu_mod, record as record_mod
from .kernel import add_series, check_run, lower_bound, spread_starts
from .physics import SECTORS as PHYSICS_SECTORS, PhysicsResult, config_of as physics_config_of
from .world import DROP_REASONS, ROLE_MAPPING, ROLE_PATROLLER, Channel, World

#: rounds the mapping robots run before the first patroller is placed, so
#: that every robot has heard its neighbours and their triangles
WARMUP_ROUNDS = 12
#: rounds per C call (progress is reported between calls)
CHUNK_ROUNDS = 2000
#: slots per round of unsynchronised rounds (--async)
ASYNC_SLOTS = 8
#: most arrivals a run may log: each takes 16 bytes in the log and about
#: ten times that while the refresh metrics are computed (about 2.5 GB)
MAX_ARRIVALS = 1 << 24
#: most robot steps (robots x rounds, slots with --async) a run may take:
#: about half a day at the emulator's tens of millions of steps a second
MAX_ROBOT_STEPS = 10 ** 12
#: seconds the run waits for every --log-stream reader by default
LOG_WAIT_SECONDS = 30.0
#: the patrollers' speed when neither it nor the move time is given, metres
#: per round: 10 cm/s at 500 ms rounds (`tripatrol sim`, a sweep's cells)
DEFAULT_SPEED = 0.05


def move_rounds(text: str) -> int:
    """Rounds a move takes (an argument's text): at least 1, and as slots
    (up to ASYNC_SLOTS per round) within the C world's move time
    (tp_world.move_slots)."""
    ctype = dict(ffi.typeof("tp_world").fields)["move_slots"].type.cname
    return argtypes.c_int(ctype, 1, argtypes.c_limits(ctype)[1] // ASYNC_SLOTS)(text)


def _per_move(x, rounds_per_move):
    return None if x is None or not rounds_per_move else x / rounds_per_move


@dataclass
class Phase:
    """Metrics of one stretch of the run between events.  start, end and
    the refresh times are in rounds; the lower bound ceil(n/r) is in moves
    (one move a step); rounds_per_move, measured over the phase, converts."""
    start: int
    end: int
    patrollers: int
    max_refresh_rounds: int
    mean_refresh_rounds: Optional[float]
    lower_bound_moves: int
    triangles: int  # triangles that exist in this phase
    rounds_per_move: Optional[float] = None

    @property
    def lower_bound_rounds(self) -> Optional[float]:
        return None if self.rounds_per_move is None else self.lower_bound_moves * self.rounds_per_move

    @property
    def max_refresh_moves(self) -> Optional[float]:
        return _per_move(self.max_refresh_rounds, self.rounds_per_move)

    @property
    def mean_refresh_moves(self) -> Optional[float]:
        return _per_move(self.mean_refresh_rounds, self.rounds_per_move)

    def to_dict(self) -> dict:
        return {"start_round": self.start, "end_round": self.end, "patrollers": self.patrollers,
                "triangles": self.triangles,
                "max_refresh_rounds": self.max_refresh_rounds,
                "mean_refresh_rounds": self.mean_refresh_rounds,
                "lower_bound_moves": self.lower_bound_moves,
                "rounds_per_move": self.rounds_per_move,
                "lower_bound_rounds": self.lower_bound_rounds,
                "max_refresh_moves": self.max_refresh_moves,
                "mean_refresh_moves": self.mean_refresh_moves}


@dataclass
class EmuResult:
    policy: str
    env: str
    n: int
    mapping_robots: int
    robots: int  # patrollers alive at the end
    rounds: int
    window: tuple[int, int]
    seed: int
    move_rounds: Optional[int]
    max_refresh: int  # rounds
    mean_refresh: Optional[float]  # rounds
    refresh_count: int
    lower_bound: int  # moves: ceil(n/r)
    per_vertex_max_refresh: np.ndarray  # rounds
    visits: np.ndarray
    messages: dict
    phases: list[Phase]
    rounds_per_move: Optional[float]  # measured: mean rounds between a patroller's arrivals
    sample_every: Optional[int] = None
    idleness: Optional[np.ndarray] = None
    arrivals: Optional[np.ndarray] = field(default=None, repr=False)  # (round, patroller, tri)
    #: per streamed robot id: every log record its firmware produced, in order
    log_records: dict = field(default_factory=dict, repr=False)
    #: per QEMU robot id (run_emulated(qemu=...)): see tripatrol.sim.qemu.QemuSwarm.results
    qemu: dict = field(default_factory=dict, repr=False)
    #: run_emulated(record=DIR): robot id -> the log file written for it
    recorded: dict = field(default_factory=dict, repr=False)
    #: run_emulated(physics=...): the floor's record (tripatrol.sim.physics)
    physics: Optional[PhysicsResult] = field(default=None, repr=False)

    @property
    def max_refresh_rounds(self) -> int:
        return self.max_refresh

    @property
    def mean_refresh_rounds(self) -> Optional[float]:
        return self.mean_refresh

    @property
    def lower_bound_moves(self) -> int:
        return self.lower_bound

    @property
    def lower_bound_rounds(self) -> Optional[float]:
        """ceil(n/r) moves, in rounds at the measured pace of a move."""
        return None if self.rounds_per_move is None else self.lower_bound * self.rounds_per_move

    @property
    def max_refresh_moves(self) -> Optional[float]:
        """The max refresh in moves at the measured pace of a move."""
        return _per_move(self.max_refresh, self.rounds_per_move)

    @property
    def mean_refresh_moves(self) -> Optional[float]:
        return _per_move(self.mean_refresh, self.rounds_per_move)

    @property
    def ratio(self) -> Optional[float]:
        """max refresh / ceil(n/r), both in moves (None when no patroller
        moved twice, so that no pace was measured)."""
        m = self.max_refresh_moves
        return None if m is None else m / self.lower_bound

    def trajectories(self) -> dict[int, list[tuple[int, int]]]:
        """Per patroller: (round, triangle) of every triangle it entered."""
        out: dict[int, list[tuple[int, int]]] = {}
        for r, p, t in self.arrivals.tolist():
            out.setdefault(p, []).append((r, t))
        return out

    def to_dict(self, per_vertex: bool = True) -> dict:
        d = {
            "mode": "emulate", "policy": self.policy, "env": self.env, "n": self.n,
            "mapping_robots": self.mapping_robots, "robots": self.robots,
            "rounds": self.rounds, "window_rounds": list(self.window), "seed": self.seed,
            "move_rounds": self.move_rounds,
            "max_refresh_rounds": self.max_refresh, "mean_refresh_rounds": self.mean_refresh,
            "refresh_count": self.refresh_count, "lower_bound_moves": self.lower_bound,
            "rounds_per_move": self.rounds_per_move, "lower_bound_rounds": self.lower_bound_rounds,
            "max_refresh_moves": self.max_refresh_moves,
            "mean_refresh_moves": self.mean_refresh_moves, "ratio": self.ratio,
            "messages": self.messages,
            "phases": [p.to_dict() for p in self.phases],
        }
        if self.qemu:
            d["qemu"] = {str(rid): _qemu_dict(v) for rid, v in sorted(self.qemu.items())}
        if self.physics is not None:
            d["physics"] = self.physics.summary()
        return add_series(d, self, per_vertex)


def _qemu_dict(v: dict) -> dict:
    ins = v.get("instructions")
    return {"rounds": v["rounds"], "stats": v["stats"], "records": len(v["records"]),
            "instructions_max": int(ins.max()) if ins is not None and len(ins) else None,
            "instructions_mean": float(ins.mean()) if ins is not None and len(ins) else None}


def _events(rounds: int, initial: int, n_map: int, add, kill) -> list[tuple[int, str, int]]:
    """The run's events, sorted by round (additions before kills at the
    same round).  A kill must name a robot or patroller that exists by
    then, and each only once: a second kill would change nothing but the
    counts."""
    ev = []
    for r, count in add:
        if not 0 <= int(r) <= rounds or int(count) < 1:
            raise TripatrolError(f"--add {r}:{count}: need 0 <= ROUND <= {rounds} and COUNT >= 1")
        ev.append((int(r), "add", int(count)))
    killed: dict = {}
    for r, what, ident in kill:
        if not 0 <= int(r) <= rounds:
            raise TripatrolError(f"--kill at round {r} is outside the run (0..{rounds})")
        if what not in ("robot", "patroller"):
            raise TripatrolError(f"--kill {r}:{what}={ident}: say robot=ID or patroller=ID")
        if what == "robot" and not 0 <= int(ident) < n_map:
            raise TripatrolError(f"--kill {r}:robot={ident}: mapping robot {ident} does not exist "
                                 f"(0..{n_map - 1})")
        key = (what, int(ident))
        if key in killed:
            raise TripatrolError(f"--kill: {what} {ident} is killed twice (rounds {killed[key]} and {r}); "
                                 "a dead robot cannot die again")
        killed[key] = int(r)
        ev.append((int(r), what, int(ident)))
    ev.sort(key=lambda e: (e[0], e[1] != "add"))
    placed = initial
    for r, what, x in ev:
        if what == "add":
            placed += x
        elif what == "patroller" and not 0 <= x < placed:
            raise TripatrolError(f"--kill {r}:patroller={x}: by round {r} there are {placed} "
                                 f"patrollers (0..{placed - 1})")
    return ev


def _move_lengths(env) -> np.ndarray:
    """Distances (metres) between the centres of adjacent triangles."""
    pts = np.asarray(env.points, dtype=np.float64)
    c = pts[np.asarray(env.triangles, dtype=np.int64)].mean(axis=1)
    g = env.graph
    src = np.repeat(np.arange(g.n), np.diff(np.asarray(g.offsets)))
    dst = np.asarray(g.arcs)[:, 0]
    return np.hypot(*(c[dst] - c[src]).T)


def _check_budget(env, rounds: int, patrollers: int, slots: int, move_rounds, speed) -> None:
    """Refuse a run that cannot be meant: moves so slow that none ends
    within the run, or a run whose arrival log or running time is out of
    all proportion (MAX_ARRIVALS, MAX_ROBOT_STEPS)."""
    if move_rounds is not None:
        shortest = int(move_rounds) * slots  # slots a move takes
    else:
        speed = float(speed)
        if not (math.isfinite(speed) and speed > 0):
            raise TripatrolError(f"the speed must be a positive finite number of metres per round (got {speed})")
        lengths = _move_lengths(env)
        d = float(lengths.min()) if len(lengths) else 0.0
        per_slot = speed / slots
        moves_slots = d / per_slot
        if moves_slots > (rounds + WARMUP_ROUNDS) * slots:
            raise TripatrolError(
                f"at {speed:g} m per round the shortest move ({d:.3g} m) takes "
                f"{moves_slots / slots:.3g} rounds, longer than the run ({rounds} rounds): "
                "nothing would move (give a faster --speed or --move-rounds)")
        shortest = max(1, math.ceil(moves_slots))
    total_slots = (rounds + WARMUP_ROUNDS) * slots
    if total_slots >= int(lib.TP_WORLD_MOVE_SLOTS_MAX):
        raise TripatrolError(f"{rounds} rounds are more than the world's clock holds "
                             f"({int(lib.TP_WORLD_MOVE_SLOTS_MAX) // slots - WARMUP_ROUNDS} rounds)")
    arrivals = patrollers * (1 + rounds * slots // shortest)
    if arrivals > MAX_ARRIVALS:
        most = max(1, (MAX_ARRIVALS // max(patrollers, 1) - 1) * shortest // slots)
        raise TripatrolError(
            f"{rounds} rounds of {patrollers} patroller(s), one move every {shortest / slots:g} "
            f"round(s), may log up to {arrivals:,} arrivals; at most {MAX_ARRIVALS:,} are kept "
            f"(about {MAX_ARRIVALS * 160 >> 30} GB to measure): run at most {most:,} rounds")
    steps = (len(env.points) + patrollers) * total_slots
    if steps > MAX_ROBOT_STEPS:
        robots = steps // total_slots
        raise TripatrolError(
            f"{rounds} rounds of {robots} robots are {steps:,} robot steps; at most "
            f"{MAX_ROBOT_STEPS:,} (hours of running): run at most "
            f"{max(1, MAX_ROBOT_STEPS // (robots * slots) - WARMUP_ROUNDS):,} rounds")


def run_emulated(env, policy: str, *, starts: Sequence[int] | None = None,
                 robots: int | None = None, rounds: int, seed: int = 0,
                 move_rounds: int | None = None, speed: float | None = None,
                 loss: float = 0.0, burst: tuple[float, float, float] | None = None,
                 async_rounds: bool = False, add=(), kill=(), window=None,
                 sample_every: int | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 sectors: int = 8, log_streams: Sequence = (), realtime: bool = False,
                 round_ms: float = 500.0, announce: Callable[[str], None] | None = None,
                 wait_timeout: float | None = LOG_WAIT_SECONDS, qemu: Sequence | str = (),
                 qemu_timeout: float | None = None, qemu_shadow: bool = True,
                 qemu_image: str | None = None, record: str | None = None,
                 record_robots: Sequence[int] | None = None,
                 snap_period: int | None = None, record_force: bool = False,
                 threads: int | None = None, physics=False) -> EmuResult:
    """Run the swarm (see the module docstring for the contract).

    log_streams: "ROBOT=TARGET" texts (or parsed (robot, target) pairs): the
        log stream of robot ROBOT (its id), made by the firmware's own logger,
        is served on TARGET (tcp:HOST:PORT, pty, can:INTERFACE:CHANNEL); the
        run starts stepping once every reader is there, and then steps one
        round per C call.  wait_timeout: seconds to wait for all the readers
        together (default LOG_WAIT_SECONDS; None waits for ever); then the
        run is refused.
    realtime: pace the rounds at round_ms (the r-one's 500 ms) instead of
        running as fast as possible; one round per C call.
    qemu: robots (ids, or "pN" for patroller N; a list or "A,B,...") that
        run the real robot image under QEMU, in lockstep with the world
        (tripatrol.sim.qemu).  Their emulated twins are stepped on the same
        inboxes and must send the same bytes (qemu_shadow); the result's
        ``qemu`` holds per robot id its counters, per-round ticks and the
        log records its UART0 carried.  qemu_timeout: seconds a QEMU robot
        may take to answer one round.
    record: a directory: each recorded robot (record_robots: ids; default
        every robot) gets its firmware logger with the black box on and
        writes DIR/robot-ID.mcap, the files a lab capture writes
        (tripatrol.sim.record); snap_period: rounds between its snapshots.
        One round per C call.  A directory that holds recordings already is
        refused unless record_force (then they are deleted first); each
        file says which run it is of (record.run_metadata).
    threads: threads of the world's step (default: every core; see
        tripatrol.sim.world.World.threads_used for how many a swarm gets).
        The result does not depend on it, recordings and log streams
        included.
    """
    policy_id(policy)
    n = env.n
    if int(rounds) < 1:
        raise TripatrolError(f"the number of rounds must be at least 1 (got {rounds}): "
                             "no refresh time is measured in an empty run")
    if robots is not None and int(robots) > n:
        raise TripatrolError(f"{robots} patrollers for {n} triangles: at most one patroller "
                             f"per triangle ({n})")
    rounds, starts, (a, b) = check_run(n, starts, robots, rounds, window, thing="triangle",
                                       unit="rounds")
    if a == b:
        raise TripatrolError(f"the window ({a}, {b}] is empty: measure over a window with A < B")
    if sample_every is not None and int(sample_every) < 1:
        raise TripatrolError(f"the sampling interval must be at least 1 round (got {sample_every})")
    phys = physics_config_of(physics)  # a floor: moves last as long as driving takes
    if move_rounds is None and speed is None and phys is None:
        raise TripatrolError("give a move time in rounds (move_rounds) or a speed in metres per round")
    if move_rounds is not None and int(move_rounds) < 1:
        raise TripatrolError(f"--move-rounds must be at least 1 (got {move_rounds})")
    if getattr(env, "has_mesh", False):
        env.graph.require_connected(f"{env.name or 'the environment'}: the dual graph of its triangles")
    n_map = len(env.points) if getattr(env, "points", None) is not None else 0
    events = _events(rounds, len(starts), n_map, add, kill)
    max_pat = len(starts) + sum(e[2] for e in events if e[1] == "add")
    if max_pat > n:
        raise TripatrolError(f"{max_pat} patrollers (with --add) for {n} triangles: at most one "
                             f"patroller per triangle ({n})")
    slots = ASYNC_SLOTS if async_rounds else 1
    if getattr(env, "has_mesh", False):
        _check_budget(env, rounds, max_pat, slots, 1 if phys else move_rounds, speed)

    channel = Channel(loss=float(loss), sectors=PHYSICS_SECTORS if phys else int(sectors))
    if burst is not None:
        channel.burst_enter, channel.burst_leave, channel.burst_loss = (float(x) for x in burst)
    world = World(env, policy, max_patrollers=max_pat, seed=seed, channel=channel,
                  slots_per_round=slots, jitter=1 if async_rounds else 0,
                  move_rounds=move_rounds, speed=speed, threads=threads, physics=phys)

    swarm = None
    if qemu:
        indices, labels = qemu_mod.parse_qemu_robots(qemu, world)
        swarm = qemu_mod.QemuSwarm(world, indices, labels, image=qemu_image,
                                   timeout=qemu_timeout or qemu_mod.ANSWER_TIMEOUT,
                                   round_ms=round_ms, shadow=qemu_shadow)
    streams = recorders = None
    guard = qemu_mod.terminate_cleanly() if swarm is not None else contextlib.nullcontext()
    with guard:
        try:
            if swarm is not None:
                swarm.start()
            streams = _LogStreams(world, log_streams, round_ms, announce, wait_timeout, swarm)
            if record is not None:
                recorders = record_mod.Recorders(world, record, record_robots, round_ms=round_ms,
                                      snap_period=snap_period, streamed=set(streams.records),
                                      source=f"{env.name} {policy} seed {seed}", swarm=swarm,
                                      force=record_force, run=record_mod.run_metadata(env, policy, seed))
            pace = _Pacer(round_ms) if realtime else None
            res = _run(world, streams, pace, env, policy, starts, rounds, seed, move_rounds,
                       events, (a, b), sample_every, progress, slots, recorders)
            if swarm is not None:
                res.qemu = swarm.results()
            if recorders:
                res.recorded = recorders.paths()
            return res
        finally:
            if recorders is not None:
                recorders.close()
            if streams is not None:
                streams.close()
            if swarm is not None:
                swarm.close()


class _LogStreams:
    """The robots whose firmware log is streamed out, round by round.

    A streamed robot's node points at its RobotLogger (a C tp_logger that
    Python owns): the World holds the logger for as long as the node points
    at it (World.attach_logger), and a stream that ends detaches it first."""

    def __init__(self, world: World, specs, round_ms, announce, wait_timeout, swarm=None):
        self.world, self.live, self.records = world, [], {}
        if not specs:
            return
        try:
            self._open(specs, round_ms, announce, swarm)
            self._wait(wait_timeout)
        except BaseException:
            self.close()
            raise

    def _open(self, specs, round_ms, announce, swarm) -> None:

        world = self.world
        index = {int(rid): i for i, rid in enumerate(world.ids.tolist())}
        for spec in specs:
            rid, target = parse_log_stream(spec) if isinstance(spec, str) else spec
            if rid not in index or index[rid] >= world.n_map + world.max_pat:
                raise TripatrolError(f"--log-stream: no robot has id {rid} "
                                     f"(mapping robots are 0..{world.n_map - 1})")
            if rid in self.records:
                raise TripatrolError(f"--log-stream: robot {rid} has two streams")
            i = index[rid]
            if swarm is not None and i in swarm.bots:
                # a QEMU robot: its stream is what its UART0 carries
                lg = _QemuLog(swarm.bots[i])
                on_command = lg.bot.host_command
            else:
                lg = RobotLogger(rid, ROLE_PATROLLER if i >= world.n_map else ROLE_MAPPING,
                                 int(round_ms))
                world.attach_logger(i, lg)
                node = world.w.nodes[i]
                lg.hello(node.now)
                on_command = (lambda rec, lg=lg, node=node: lg.command(node.now, rec))
            stream = LogStream(target, robot=rid, round_ms=round_ms,
                               announce=announce or (lambda text: print(text, flush=True)),
                               on_command=on_command)
            self.records[rid] = []
            self.live.append((rid, i, lg, stream))
            stream.open()

    def _wait(self, wait_timeout) -> None:
        """Every reader, within wait_timeout seconds for all of them."""
        deadline = None if wait_timeout is None else time.monotonic() + float(wait_timeout)
        for _, _, _, stream in self.live:
            left = None
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    left = 1e-3  # one last look: a reader may be waiting already
            try:
                stream.wait_ready(left)
            except RunFailure:
                raise RunFailure(f"--log-stream: no reader came to {stream.where} within "
                                 f"{float(wait_timeout):g} s (wait longer with --log-wait S)") from None

    def __bool__(self) -> bool:
        return bool(self.live)

    def _drop(self, entry) -> None:
        rid, i, lg, stream = entry
        if not isinstance(lg, _QemuLog):
            self.world.detach_logger(i)  # before the logger can go
        self.live.remove(entry)
        stream.close()

    def pump(self) -> None:
        """After a round: each streamed robot's records go out."""

        for entry in list(self.live):
            rid, i, lg, stream = entry
            lg.end_round(ffi.addressof(self.world.w.nodes[i]))
            recs = lg.take()
            self.records[rid].extend(recs)
            try:
                stream.send_round(recs)
            except StreamClosed as e:
                print(f"tripatrol: robot {rid}: {e}; the run goes on", file=sys.stderr)
                self._drop(entry)

    def close(self) -> None:
        for entry in list(self.live):
            self._drop(entry)


class _QemuLog:
    """A QEMU robot's log stream, in the RobotLogger shape _LogStreams uses:
    the records are its image's, read from its UART0."""

    def __init__(self, bot):
        self.bot = bot

    def end_round(self, node) -> None:
        pass

    def take(self) -> list[bytes]:
        return self.bot.take_records()


class _Pacer:
    """Real time: round k ends no earlier than k * round_ms after the start."""

    def __init__(self, round_ms: float):
        self.time, self.period = time, float(round_ms) / 1000.0
        self.t0, self.k = None, 0

    def wait(self) -> None:
        if self.t0 is None:
            self.t0 = self.time.monotonic()
        self.k += 1
        delay = self.t0 + self.k * self.period - self.time.monotonic()
        if delay > 0:
            self.time.sleep(delay)


def _run(world, streams, pace, env, policy, starts, rounds, seed, move_rounds, events, window,
         sample_every, progress, slots, recorders=None) -> EmuResult:
    n = env.n
    a, b = window

    def advance(k: int) -> None:
        if not streams and pace is None and not recorders:
            world.run_rounds(k)
            return
        for _ in range(k):
            if recorders:
                recorders.before_round()
            world.run_rounds(1)
            if recorders:
                recorders.after_round()
            if streams:
                streams.pump()
            if pace is not None:
                pace.wait()

    # Round 0 of the run is the round the first patrollers are placed, after
    # the mapping robots' warm-up; times below are run rounds.
    advance(WARMUP_ROUNDS)
    t0 = world.round

    def run_until(r: int) -> None:
        while world.round - t0 < r:
            advance(min(CHUNK_ROUNDS, r - (world.round - t0)))
            if progress is not None:
                progress(world.round - t0, rounds)

    for s in starts:
        world.add_patroller(s)
    boundaries = [0]
    alive_after = {}  # round -> patrollers alive after its events, as the world counts them
    for r, what, x in events:
        run_until(r)
        if what == "add":
            for s in spread_starts(n, x):
                world.add_patroller(s)
        elif what == "robot":
            if not world.kill_robot(x):  # _events let no robot die twice
                raise TripatrolError(f"mapping robot {x} was already dead at round {r}")
        elif not world.kill_patroller(x):
            raise TripatrolError(f"patroller {x} was already dead at round {r}")
        alive_after[r] = world.alive_patrollers()
        if boundaries[-1] != r:
            boundaries.append(r)
    run_until(rounds)
    if boundaries[-1] != rounds:
        boundaries.append(rounds)

    log = world.arrival_log()
    times = (log["slot"] - t0 * slots) // slots  # rounds since the placement
    tris = log["tri"].astype(np.int64)
    alive_at = _alive_triangles(env, events)
    res = refresh(times, tris, n, a, b, among=alive_at(b))
    visits = np.bincount(tris, minlength=n).astype(np.int64)
    pats = log["patroller"].astype(np.int64)

    phases = []
    pat_alive = len(starts)
    for lo, hi in zip(boundaries, boundaries[1:]):
        if lo in alive_after:  # events at lo belong to the phase they start
            pat_alive = alive_after[lo]
        mask = alive_at(lo)
        ph = refresh(times, tris, n, lo, hi, among=mask)
        phases.append(Phase(start=lo, end=hi, patrollers=pat_alive,
                            max_refresh_rounds=ph.max_refresh, mean_refresh_rounds=ph.mean_refresh,
                            lower_bound_moves=lower_bound(int(mask.sum()), max(pat_alive, 1)),
                            triangles=int(mask.sum()),
                            rounds_per_move=_rounds_per_move(times, pats, lo, hi)))

    idle = None
    if sample_every:
        k = int(sample_every)
        idle = idleness_series(times, tris, n, np.arange(k, rounds + 1, k), among=alive_at(rounds))
    c = world.counters()
    messages = {"sent_ir": c["sent_ir"], "sent_radio": c["sent_radio"], "heard": c["heard"],
                "lost": c["lost"], "inbox_full": c["inbox_full"], "moves": c["moves"],
                "dropped": {r: c["node_drops"][i] for i, r in enumerate(DROP_REASONS) if i > 0}}
    alive_end = world.alive_patrollers()
    rpm = _rounds_per_move(times, pats, 0, rounds)
    return EmuResult(
        policy=policy, env=env.name, n=n, mapping_robots=world.n_map, robots=alive_end,
        rounds=rounds, window=(a, b), seed=seed, move_rounds=move_rounds,
        max_refresh=res.max_refresh, mean_refresh=res.mean_refresh,
        refresh_count=res.refresh_count,
        lower_bound=lower_bound(int(alive_at(b).sum()), max(alive_end, 1)),
        per_vertex_max_refresh=res.per_vertex, visits=visits, messages=messages, phases=phases,
        rounds_per_move=rpm,
        log_records=dict(streams.records),
        sample_every=int(sample_every) if sample_every else None, idleness=idle,
        arrivals=np.stack([times, log["patroller"].astype(np.int64), tris], axis=1),
        physics=PhysicsResult.of(world, t0) if world.physics is not None else None)


def _rounds_per_move(times: np.ndarray, pats: np.ndarray, lo: int, hi: int) -> Optional[float]:
    """Mean rounds between consecutive arrivals of the same patroller, over
    the arrivals in [lo, hi] (None if no patroller arrived twice)."""
    keep = (times >= lo) & (times <= hi)
    t, p = times[keep], pats[keep]
    order = np.lexsort((t, p))
    same = p[order][1:] == p[order][:-1]
    intervals = np.diff(t[order])[same]
    return float(intervals.mean()) if len(intervals) else None


def _alive_triangles(env, events) -> Callable[[int], np.ndarray]:
    """alive_at(r): the triangles none of whose corners was killed at or
    before round r (they vanish from the swarm within the neighbour timeout)."""
    tris = np.asarray(env.triangles)
    kills = [(r, x) for r, what, x in events if what == "robot"]

    def alive_at(r: int) -> np.ndarray:
        dead = [x for kr, x in kills if kr <= r]
        if not dead:
            return np.ones(len(tris), dtype=bool)
        return ~np.isin(tris, dead).any(axis=1)
    return alive_at
