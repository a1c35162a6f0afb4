"""A robot's recorded rounds, read from its log: the tape a replay plays.

A robot whose black box is on sends, each round, its snapshot when one is
due (SNAP parts, before the step), the messages its step took (INPUT
parts), the events of the step (EVENT, if events are logged) and the
digest of what the step sent (OUTPUT).  ``read_tape`` groups a robot's
records into those rounds, in the order they were sent; the round numbers
are the log's, unwrapped (the robot's own counter, modulo 2^16 on the
wire).

``read_tape`` takes a read log file (``read_log``), or a path, or what
``read_records`` made of a path: the fast way, which reads the file's raw
records (``mcapio.read_raw``: undecoded, left where the chunks hold them)
and groups them in C (host/csrc/tape.c: each record checked by the C
decoder, ``tp_log_decode``, held to the description by
tests/helpers/protocol_check.py); it makes the same Tape as reading through
read_log (tests/test_replay_speed_smoke.py).
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Optional

from .._core import ffi, lib
from ..errors import TripatrolError
from ..logs.analyze import why_incomplete
from ..logs.capture import lost_per_robot
from ..logs.mcapio import read_log, read_raw
from ..logs.mcaplayout import RUN_METADATA, SUMMARY_METADATA
from ..protocol import get

if TYPE_CHECKING:
    from ..logs.mcapio import LogFile

HDR = int(lib.TP_LOG_HDR_LEN)


@dataclass
class Round:
    round: int                       # unwrapped round number (the INPUT's)
    msgs: bytes = b""                # the INPUT parts' messages, concatenated
    moved: int = 0                   # tp_inbox.moved (TP_MOVED_*): 0 none, 1 there, 2 elsewhere, 3 given up
    events: list = field(default_factory=list)  # the EVENT records (raw), in order
    output: Optional[bytes] = None   # the OUTPUT record (raw)
    complete: bool = False           # every INPUT part and the OUTPUT seen
    t: int = 0                       # the log's time of the round's INPUT (ns)


def _moved(moved: int, astray: int) -> int:
    """tp_inbox.moved from an INPUT record's moved and astray flags."""
    return 0 if not moved else 1 + int(astray)


@dataclass
class Snapshot:
    round: int                       # the round it was taken at, before that round's step
    index: int                       # the index in Tape.rounds of that round
    data: bytes


class Tape:
    """A robot's recorded rounds (``rounds``, a list of Round), its
    snapshots and what says whether its log is whole.  A tape read the
    fast way (``read_records``) holds its rounds in the C form the replay
    runs (``packed``, host/csrc/tape.h) and makes the Round objects only
    when asked; one read through read_log holds the Rounds and makes the C
    form when replayed."""

    def __init__(self, robot: int, path: str, rounds: Optional[list] = None, snapshots: Optional[list] = None,
                 hello: Optional[dict] = None, events_logged: bool = False, gaps: int = 0,
                 broken_snapshots: int = 0, incomplete: Optional[list] = None, run: Optional[dict] = None,
                 packed: "Optional[PackedTape]" = None):
        self.robot, self.path = robot, path
        self._rounds, self._packed = rounds, packed
        self.snapshots: list[Snapshot] = list(snapshots or [])
        self.hello = hello                   # the robot's last HELLO's values
        self.events_logged = events_logged   # the recording holds EVENT records
        self.gaps = gaps                     # records lost inside the black box (sequence gaps)
        self.broken_snapshots = broken_snapshots  # snapshots missing a part
        self.incomplete = list(incomplete or [])  # why the robot's log is not whole (logs.analyze.why_incomplete)
        self.run = run                       # the recording's run (its "tripatrol.run" metadata), if it says one

    def _fields(self) -> tuple:
        return (self.robot, self.path, self.rounds, self.snapshots, self.hello, self.events_logged, self.gaps,
                self.broken_snapshots, self.incomplete, self.run)

    def __eq__(self, other) -> bool:
        """Equal as the dataclass it was: field by field, the rounds included."""
        return isinstance(other, Tape) and self._fields() == other._fields()

    __hash__ = None  # type: ignore[assignment]  (mutable, as a dataclass)

    def __repr__(self) -> str:
        return f"Tape(robot={self.robot}, path={self.path!r}, {self.n_rounds} rounds, " \
               f"{len(self.snapshots)} snapshots, incomplete={self.incomplete!r})"

    @property
    def rounds(self) -> list:
        if self._rounds is None:
            self._rounds = self._packed.rounds()
        return self._rounds

    @property
    def packed(self) -> "PackedTape":
        """The rounds in the C form (tp_tape) that tp_tape_replay runs."""
        if self._packed is None:
            self._packed = PackedTape.of_rounds(self._rounds, self.events_logged)
        return self._packed

    @property
    def n_rounds(self) -> int:
        return len(self._rounds) if self._rounds is not None else int(self._packed.c.n_rounds)

    def round_at(self, i: int) -> Round:
        """Round i (an index of ``rounds``), without making the others."""
        return self._rounds[i] if self._rounds is not None else self._packed.round(i)

    @property
    def complete(self) -> bool:
        return not self.incomplete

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


#: arrays that are not zeroed first: a robot's hour takes megabytes of them
_UNCLEARED = ffi.new_allocator(should_clear_after_alloc=False)


class PackedTape:
    """A tape's rounds in the C form (tape.h's tp_tape, ``c``) and the
    buffers it points into."""

    def __init__(self, c, keep: list):
        self.c, self._keep = c, keep

    @classmethod
    def build(cls, raw, robot: int) -> "PackedTape":
        """robot's rounds from a RawLog's records (tp_tape_build)."""
        n, size = len(raw), max(len(raw.data), 1)
        c = ffi.new("tp_tape *")
        new = _UNCLEARED  # (tp_tape_build writes every byte it hands out)
        keep = [ffi.from_buffer("uint8_t[]", raw.data), ffi.from_buffer("uint64_t[]", raw.off),
                ffi.from_buffer("uint32_t[]", raw.size), ffi.from_buffer("int64_t[]", raw.t),
                new("tp_tape_round[]", max(n, 1)), new("uint8_t[]", size), new("tp_tape_ref[]", max(n, 1)),
                new("tp_tape_snap[]", max(n, 1)), new("uint8_t[]", size)]
        c.data, c.off, c.len, c.t = keep[:4]
        c.n = n
        c.rounds, c.msgs, c.events, c.snaps, c.snap_data = keep[4:]
        c.rounds_cap = c.events_cap = c.snaps_cap = max(n, 1)
        c.msgs_cap = c.snap_cap = size
        if lib.tp_tape_build(c, robot) != 0:
            raise TripatrolError(f"{raw.path}: robot {robot}'s tape does not fit its arrays (a bug)")
        return cls(c, keep)

    @classmethod
    def of_rounds(cls, rounds: list, events_logged: bool) -> "PackedTape":
        """Round objects (read_log's tape) in the C form."""
        n = len(rounds)
        data, msgs, events = bytearray(), bytearray(), []
        c = ffi.new("tp_tape *")
        cr = ffi.new("tp_tape_round[]", max(n, 1))
        for i, r in enumerate(rounds):
            x = cr[i]
            x.round, x.t, x.moved, x.complete = r.round, r.t, int(r.moved), bool(r.complete)
            x.msgs_off, x.msgs_len = len(msgs), len(r.msgs)
            msgs += r.msgs
            x.ev_first, x.ev_n = len(events), len(r.events)
            for e in r.events:
                events.append((len(data), len(e)))
                data += e
            if r.output is not None:
                x.output.off, x.output.len = len(data), len(r.output)
                data += r.output
        ce = ffi.new("tp_tape_ref[]", max(len(events), 1))
        for k, (off, length) in enumerate(events):
            ce[k].off, ce[k].len = off, length
        keep = [ffi.from_buffer("uint8_t[]", bytes(data) or b"\0"), ffi.from_buffer("uint8_t[]", bytes(msgs) or b"\0"),
                cr, ce]
        c.data, c.msgs, c.rounds, c.events = keep
        c.n_rounds, c.n_events, c.msgs_len = n, len(events), len(msgs)
        c.events_logged = bool(events_logged)
        c.hello = -1
        return cls(c, keep)

    def _bytes(self, base, ref) -> Optional[bytes]:
        return ffi.buffer(base + ref.off, ref.len)[:] if ref.len else None

    def round(self, i: int) -> Round:
        c = self.c
        r = c.rounds[i]
        events = [ffi.buffer(c.data + e.off, e.len)[:] for e in c.events[r.ev_first:r.ev_first + r.ev_n]]
        return Round(round=r.round, msgs=ffi.buffer(c.msgs + r.msgs_off, r.msgs_len)[:], moved=int(r.moved),
                     events=events, output=self._bytes(c.data, r.output), complete=bool(r.complete), t=r.t)

    def rounds(self) -> list:
        return [self.round(i) for i in range(int(self.c.n_rounds))]


def robots_in(log) -> list[int]:
    """The robots whose black-box records a log holds (a read log file, a
    path, or ``read_records``' answer)."""
    if isinstance(log, (str, os.PathLike)):
        log = read_records(log)
    if isinstance(log, RecordLog):
        return log.robots_in()
    return sorted({r.robot for r in log.records if r.ok and r.name == "input" and r.robot is not None})


def read_tape(log, robot: Optional[int] = None) -> Tape:
    """The tape of `robot` (default: the only robot with black-box records)
    from a read log file (tripatrol.logs.mcapio.read_log), a log file's
    path, or ``read_records(path)``."""
    if isinstance(log, (str, os.PathLike)):
        log = read_records(log)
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
    if isinstance(log, RecordLog):
        return log.tape(robot)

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
                cur = Round(round=rec.round, moved=_moved(f["moved"], f.get("astray", 0)), t=rec.t)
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
    incomplete = why_incomplete(
        truncation=log.truncation if log.truncated else "", damaged=len(log.damaged),
        lost=lost_per_robot(log.book, log.ends).get(robot, 0), robots=[robot], ends=log.ends,
        end=log.summary.get("end"))
    return Tape(robot=robot, path=log.path, rounds=rounds, snapshots=snapshots, hello=hello,
                events_logged=events_logged, gaps=gaps, broken_snapshots=broken, incomplete=incomplete,
                run=log.metadata.get(RUN_METADATA))


# ---- the fast way: raw records --------------------------------------------------------

_PROTO = None


def _proto():
    """This host's description (loaded once) and its records.json as a file holds it."""
    global _PROTO
    if _PROTO is None:
        proto = get()
        _PROTO = (proto, proto.records_json())
    return _PROTO


class RecordLog:
    """A log file's records, read the fast way (``read_records``): its
    raw records (a RawLog: undecoded, where each sits in the file's
    chunks), with the protocol they are decoded by (this host's)."""

    def __init__(self, path: str, info, proto):
        self.path = path
        self.info = info
        self.proto = proto
        self._robots: Optional[list[int]] = None

    @property
    def raw(self) -> list:
        """The records as (log time, bytes), in file order."""
        return self.info.records

    @property
    def run(self) -> Optional[dict]:
        return self.info.metadata.get(RUN_METADATA)

    def incomplete(self, robot: int, records: int, lost: int) -> list[str]:
        """Why robot's part of the file is not whole (why_incomplete)."""
        i = self.info
        lost = max(lost, i.ends.get(robot, records) - records)
        return why_incomplete(truncation=i.truncation, damaged=i.damaged, lost=lost, robots=[robot],
                              ends=i.ends, end=i.metadata.get(SUMMARY_METADATA, {}).get("end"))

    def robots_in(self) -> list[int]:
        """robots_in: the robots of a good INPUT record (tp_tape_robots)."""
        if self._robots is None:
            c = ffi.new("tp_tape *")
            keep = [ffi.from_buffer("uint8_t[]", self.info.data), ffi.from_buffer("uint64_t[]", self.info.off),
                    ffi.from_buffer("uint32_t[]", self.info.size)]
            c.data, c.off, c.len = keep
            c.n = len(self.info)
            ids = ffi.new("uint16_t[]", 65536)
            k = lib.tp_tape_robots(c, ids, 65536)
            self._robots = [int(ids[j]) for j in range(k)]
        return list(self._robots)

    def tape(self, robot: int) -> Tape:
        """read_tape's grouping (above), on the raw records, in C
        (tp_tape_build): a record counts when the C decoder finds it good
        (as read_log's decoding would); its round is unwrapped over every
        record of the robot with a header, good or not
        (tripatrol.logs.records.RobotBook)."""
        packed = PackedTape.build(self.info, robot)
        c = packed.c
        snapshots = [Snapshot(round=int(x.round), index=int(x.index),
                              data=ffi.buffer(c.snap_data + x.data_off, x.size)[:])
                     for x in c.snaps[0:c.n_snaps]]
        hello = None
        if c.hello >= 0:
            i = int(c.hello)
            off, size = int(self.info.off[i]), int(self.info.size[i])
            hello = self.proto.decode(bytes(self.info.data[off:off + size])).values
        return Tape(robot=robot, path=self.path, snapshots=snapshots, hello=hello,
                    events_logged=bool(c.events_logged), gaps=int(c.gaps), broken_snapshots=int(c.broken),
                    incomplete=self.incomplete(robot, int(c.records), int(c.lost)), run=self.run,
                    packed=packed)


def read_records(path) -> "RecordLog | LogFile":
    """A log file read for its tapes: a RecordLog, the fast way; or, when
    the file was written with another protocol description than this
    host's, the file read by read_log (decoded by the description it
    carries).  Either goes to robots_in and read_tape."""
    path = os.fspath(path)
    proto, records_json = _proto()
    info = read_raw(path)
    schema = info.schema
    if schema is not None and schema != records_json:
        try:
            same = json.loads(schema) == proto.docs[proto.file]
        except (ValueError, RecursionError):
            same = False
        if not same:
            return read_log(path)
    return RecordLog(path, info, proto)
