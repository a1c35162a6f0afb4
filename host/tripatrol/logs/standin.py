"""A stand-in robot: a real log stream made by the firmware's C logger.

Until the emulator streams its robots, this produces what one robot's
firmware would log: HELLO at boot and every ``hello_every`` rounds, patrol
events (decisions, arrivals, neighbours found and lost, drops), an
end-of-round summary with its neighbours and owned triangles (whose
counters follow the events), drop counters every ``drops_every`` rounds and
a console line every ``text_every`` rounds.  The values are made up (seeded,
reproducible); the bytes are not: every record is queued with the C
logger (tp_logger_put: robot id, sequence number, C encoder) and taken out
of its ring (tp_logger_pop), exactly as a robot's UART or CAN driver does.

    bot = StandinRobot(robot=3, seed=1)
    for records in bot.rounds(100): ...      # one list of record bytes per round
    bot.command(record)                      # a host command, as the robot takes it
"""
from __future__ import annotations

import random
from typing import Iterator, Optional

from .._core import ffi, lib

_TRI_NONE, _ROBOT_NONE = int(lib.TP_TRI_NONE), int(lib.TP_ROBOT_NONE)
_NEVER, _AGE_CAP = int(lib.TP_AGE_NEVER), int(lib.TP_AGE_CAP)
#: the event kinds it makes up, with their codes (tp_event_kind)
_KIND = {k: int(getattr(lib, "TP_EV_" + k.upper()))
         for k in ("decision", "arrival", "refusal", "nbr_found", "nbr_lost", "drop")}
_DROP_REASONS = int(lib.TP_DROP_COUNT) - 1  # tp_drop 1.. (0 is no reason)


class StandinRobot:
    def __init__(self, robot: int = 1, *, role: str = "mapping", seed: int = 0, round_ms: int = 500,
                 first_round: int = 0, neighbours: int = 4, owned: int = 2, events: tuple = (0, 3),
                 text_every: int = 5, drops_every: int = 10, hello_every: int = 20, bulk: int = 0):
        self.robot = robot
        self.rng = random.Random(seed)
        self.role = 1 if role == "patroller" else 0
        self._log = ffi.new("tp_logger *")
        lib.tp_logger_init(self._log, robot, self.role, round_ms)
        self._rec = ffi.new("tp_log_rec *")
        self._out = ffi.new("uint8_t[]", lib.TP_LOG_MAX_LEN)
        self.now = first_round & 0xFFFF
        self.started = False
        self.events = events
        self.text_every, self.drops_every, self.hello_every = text_every, drops_every, hello_every
        self.bulk = bulk  # extra console lines per round (to saturate a link)
        self.nbrs = [robot + 1 + i for i in range(neighbours)]
        base = robot * 10
        self.tris = [{"tri": base + k, "visits": 0, "age": _NEVER, "uses": [0, 0, 0], "valid": 1}
                     for k in range(owned)]
        self.drops = [0] * _DROP_REASONS
        self.produced: list[bytes] = []
        self._round_out: list[bytes] = []  # taken out of the C ring, not yet sent

    # ---- what the robot logs ----------------------------------------------------
    def _put(self) -> None:
        lib.tp_logger_put(self._log, self._rec)
        self._drain()

    def _drain(self) -> list[bytes]:
        out = []
        while True:
            n = lib.tp_logger_pop(self._log, self._out, lib.TP_LOG_MAX_LEN)
            if n == 0:
                break
            out.append(bytes(ffi.buffer(self._out, n)))
        self._round_out.extend(out)
        return out

    def _event(self, kind: str, arg: int = 0, subject: int = _ROBOT_NONE, tri: int = _TRI_NONE,
               tri2: int = _TRI_NONE) -> None:
        r = self._rec
        ffi.memmove(r, bytes(ffi.sizeof("tp_log_rec")), ffi.sizeof("tp_log_rec"))
        r.type = lib.TP_LOG_EVENT
        r.round = self.now
        r.u.event.kind = _KIND[kind]
        r.u.event.arg = arg
        r.u.event.subject = subject
        r.u.event.tri = tri
        r.u.event.tri2 = tri2
        self._put()

    def _text(self, text: str, level: int = 1) -> None:
        data = text.encode("utf-8")
        lib.tp_logger_text(self._log, self.now, level, data, len(data))
        self._drain()

    def _summary(self) -> None:
        r = self._rec
        ffi.memmove(r, bytes(ffi.sizeof("tp_log_rec")), ffi.sizeof("tp_log_rec"))
        r.type = lib.TP_LOG_ROUND
        r.round = self.now
        o = r.u.round
        o.role = self.role
        o.cur = _TRI_NONE
        o.n_known = len(self.tris) * 3
        o.n_nbr = min(len(self.nbrs), lib.TP_LOG_ROUND_NBR_MAX)
        for i, n in enumerate(self.nbrs[:o.n_nbr]):
            o.nbr[i] = n
        o.n_owned = min(len(self.tris), lib.TP_LOG_ROUND_OWNED_MAX)
        for i, t in enumerate(self.tris[:o.n_owned]):
            e = o.owned[i]
            e.tri = t["tri"]
            e.valid = t["valid"]
            e.never = 1 if t["age"] == _NEVER else 0
            e.age = t["age"]
            e.visits = t["visits"] & 0xFFFF
            for k in range(3):
                e.uses[k] = t["uses"][k] & 0xFFFF
                if t["uses"][k] == 0:
                    e.edge_never |= 1 << k
        self._put()

    def _drops(self) -> None:
        r = self._rec
        ffi.memmove(r, bytes(ffi.sizeof("tp_log_rec")), ffi.sizeof("tp_log_rec"))
        r.type = lib.TP_LOG_DROPS
        r.round = self.now
        r.u.drops.lost = self._log.lost
        r.u.drops.n = len(self.drops)
        for i, c in enumerate(self.drops):
            r.u.drops.count[i] = c & 0xFFFFFFFF
        self._put()

    # ---- rounds -----------------------------------------------------------------------
    def step(self) -> list[bytes]:
        """One round: the records the robot produced, in order."""
        rng = self.rng
        boot = not self.started
        if boot:
            self.started = True
            lib.tp_logger_hello(self._log, self.now)
            self._drain()
            self._text(f"robot {self.robot} up", level=1)
        else:
            self.now = (self.now + 1) & 0xFFFF
        for t in self.tris:
            if t["age"] != _NEVER:
                t["age"] = min(t["age"] + 1, _AGE_CAP)
        for _ in range(rng.randint(*self.events)):
            what = rng.random()
            t = rng.choice(self.tris)
            if what < 0.4:
                t["visits"] += 1
                t["age"] = 0
                self._event("arrival", subject=200, tri=t["tri"], tri2=rng.choice([_TRI_NONE, t["tri"] + 100]))
            elif what < 0.8:
                side = rng.randrange(3)
                t["uses"][side] += 1
                self._event("decision", arg=side, subject=200, tri=t["tri"], tri2=t["tri"] + 100 + side)
            elif what < 0.9:
                reason = rng.randint(1, _DROP_REASONS)
                self.drops[reason - 1] += 1
                self._event("drop", arg=reason)
            else:
                self._event(rng.choice(["nbr_found", "nbr_lost"]), subject=rng.choice(self.nbrs))
        if self.hello_every and not boot and self.now % self.hello_every == 0:
            lib.tp_logger_hello(self._log, self.now)
            self._drain()
        self._summary()
        if self.drops_every and self.now % self.drops_every == 0:
            self._drops()
        if self.text_every and self.now % self.text_every == 0:
            self._text(f"round {self.now}: {sum(t['visits'] for t in self.tris)} visits so far")
        for i in range(self.bulk):
            self._text(f"bulk {self.now}.{i} " + "x" * rng.randint(20, 120), level=0)
        out, self._round_out = self._round_out, []
        self.produced.extend(out)
        return out

    def rounds(self, n: Optional[int] = None) -> Iterator[list[bytes]]:
        i = 0
        while n is None or i < n:
            yield self.step()
            i += 1

    def command(self, record: bytes) -> int:
        """A host command (record bytes, unframed); its answer goes out with
        the next round.  Returns the C status (tp_log_status)."""
        rc = lib.tp_logger_command(self._log, self.now, record, len(record))
        self._drain()
        return rc

    @property
    def logger(self):
        return self._log
