"""A robot's recorded rounds, read from its log: the tape a replay plays.

A robot whose black box is on sends, each round, its snapshot when one is
due (SNAP parts, before the step), the messages its step took (INPUT
parts), the events of the step (EVENT, if events are logged) and the
digest of what the step sent (OUTPUT).  ``read_tape`` groups a robot's
records into those rounds, in the order they were sent; the round numbers
are the log's, unwrapped (the robot's own counter, modulo 2^16 on the
wire).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

from .._core import lib
from ..errors import TripatrolError

HDR = int(lib.TP_LOG_HDR_LEN)


@dataclass
class Round:
    round: int                       # unwrapped round number (the INPUT's)
    msgs: bytes = b""                # the INPUT parts' messages, concatenated
    moved: bool = False
    events: list = field(default_factory=list)  # the EVENT records (raw), in order
    output: Optional[bytes] = None   # the OUTPUT record (raw)
    complete: bool = False           # every INPUT part and the OUTPUT seen
    t: int = 0                       # the log's time of the round's INPUT (ns)


@dataclass
class Snapshot:
    round: int                       # the round it was taken at, before that round's step
    index: int                       # the index in Tape.rounds of that round
    data: bytes


@dataclass
class Tape:
    robot: int
    path: str
    rounds: list[Round]
    snapshots: list[Snapshot]
    hello: Optional[dict]            # the robot's last HELLO's values
    events_logged: bool              # the recording holds EVENT records
    gaps: int                        # records lost inside the black box (sequence gaps)
    broken_snapshots: int            # snapshots missing a part

    def snapshot_at(self, round_: Optional[int]) -> Snapshot:
        """The last complete snapshot taken at or before round_ (the first
        one when round_ is None)."""
        if not self.snapshots:
            raise TripatrolError(f"{self.path}: robot {self.robot} has no complete snapshot: "
                                 "the black box was not on, or its SNAP records were lost")
        if round_ is None:
            return self.snapshots[0]
        best = None
        for s in self.snapshots:
            if s.round <= round_:
                best = s
        if best is None:
            raise TripatrolError(f"{self.path}: robot {self.robot}'s first snapshot is at round "
                                 f"{self.snapshots[0].round}, after --from {round_}")
        return best


def robots_in(log) -> list[int]:
    """The robots whose black-box records a log holds."""
    return sorted({r.robot for r in log.records if r.ok and r.name == "input" and r.robot is not None})


def read_tape(log, robot: Optional[int] = None) -> Tape:
    """The tape of `robot` (default: the only robot with black-box records)
    from a read log file (tripatrol.logs.mcapio.read_log)."""
    robots = robots_in(log)
    if robot is None:
        if not robots:
            raise TripatrolError(f"{log.path}: no black-box records (INPUT/OUTPUT/SNAP): record with "
                                 "`tripatrol sim --emulate --record DIR`, or turn a robot's black box "
                                 "on with SET_LOG")
        if len(robots) > 1:
            raise TripatrolError(f"{log.path} holds robots {', '.join(map(str, robots))}: "
                                 "choose one with --robot ID")
        robot = robots[0]
    elif robot not in robots:
        raise TripatrolError(f"{log.path}: no black-box records of robot {robot}"
                             + (f" (it has robots {', '.join(map(str, robots))})" if robots else ""))

    rounds: list[Round] = []
    snapshots: list[Snapshot] = []
    hello = None
    events_logged = False
    gaps = broken = 0
    cur: Optional[Round] = None
    snap: Optional[dict] = None
    last_seq = None
    for rec in log.records:
        if not rec.ok or rec.robot != robot:
            continue
        if last_seq is not None and rec.seq != (last_seq + 1) & 0xFF and cur is not None:
            gaps += 1
            cur.complete = False  # something of this round may be missing
        last_seq = rec.seq
        v = rec.values
        if rec.name == "hello":
            hello = v
        elif rec.name == "snap":
            if v["part"] == 0:
                snap = {"snap": v["snap"], "round": rec.round, "parts": v["parts"], "size": v["size"],
                        "data": bytearray()}
            if snap is None or v["snap"] != snap["snap"] or v["part"] != len(snap.get("got", [])):
                if snap is not None and v["part"] != 0:
                    broken += 1
                snap = None
                continue
            snap.setdefault("got", []).append(v["part"])
            snap["data"] += bytes(v["data"])
            if len(snap["got"]) == snap["parts"]:
                if len(snap["data"]) == snap["size"]:
                    snapshots.append(Snapshot(round=snap["round"], index=len(rounds), data=bytes(snap["data"])))
                else:
                    broken += 1
                snap = None
        elif rec.name == "input":
            f = v["flags"]
            if f["part"] == 0:
                cur = Round(round=rec.round, moved=bool(f["moved"]), t=rec.t)
                rounds.append(cur)
                cur.complete = True
            elif cur is None or cur.round != rec.round:
                continue  # a later part of a round whose start was lost
            cur.msgs += bytes(v["msgs"])
            cur._more = bool(f["more"])  # type: ignore[attr-defined]
        elif rec.name == "event" and cur is not None and cur.output is None:
            events_logged = True
            cur.events.append(rec.raw)
        elif rec.name == "event":
            events_logged = True
        elif rec.name == "output" and cur is not None and cur.output is None and rec.round == cur.round:
            cur.output = rec.raw
            if getattr(cur, "_more", False):
                cur.complete = False
    for r in rounds:
        if r.output is None:
            r.complete = False
    return Tape(robot=robot, path=log.path, rounds=rounds, snapshots=snapshots, hello=hello,
                events_logged=events_logged, gaps=gaps, broken_snapshots=broken)
