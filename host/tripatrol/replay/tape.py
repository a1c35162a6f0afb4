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
records (``mcapio.read_raw_records``), checks each with the C decoder
(``tp_log_decode``, held to the description by tests/protocol_check.py)
and takes the few fields a tape needs straight from the bytes, at the
offsets the protocol description gives; it makes the same Tape as reading
through read_log (tests/test_replay_speed_smoke.py).
"""
from __future__ import annotations

import json
import operator
import os
import struct
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Optional

from .._core import ffi, lib
from ..errors import TripatrolError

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
    return Tape(robot=robot, path=log.path, rounds=rounds, snapshots=snapshots, hello=hello,
                events_logged=events_logged, gaps=gaps, broken_snapshots=broken)


# ---- the fast way: raw records --------------------------------------------------------

class _Layout:
    """Where the tape's fields sit in a record, from the protocol
    description (the header's fields, each message's fields up to its first
    of variable size)."""

    _FMT = {1: "B", 2: "H", 4: "I"}

    def __init__(self, proto):
        self.proto = proto
        hfields = proto.desc.headers[proto.message("input").header].fields
        self.hdr_len = sum(f.size for f in hfields)
        if self.hdr_len != HDR:
            raise TripatrolError(f"records.json gives records a {self.hdr_len}-byte header, the C core "
                                 f"a {HDR}-byte one: rebuild tripatrol")
        self.header = struct.Struct(">" + "".join(self._FMT[f.size] for f in hfields))
        names = [f.name for f in hfields]
        self.h_robot, self.h_round, self.h_seq = (names.index(k) for k in ("robot", "round", "seq"))
        self.robot_round_seq = operator.itemgetter(self.h_robot, self.h_round, self.h_seq)
        self.records_json = proto.records_json()
        self.code = {n: proto.message(n).code for n in ("hello", "snap", "input", "event", "output")}
        self.at = {n: self._offsets(proto, n) for n in ("snap", "input")}
        flags_at, flags = self.at["input"]["flags"]
        self.flags_at = flags_at
        self.moved, self.more, self.part, self.astray = (flags[k] for k in ("moved", "more", "part", "astray"))
        self.msgs_at = self.at["input"]["msgs"][0]
        snap = self.at["snap"]
        self.snap_at = {k: snap[k][0] for k in ("snap", "part", "parts")}
        self.size_at, self.data_at = snap["size"][0], snap["data"][0]
        size_field = next(f for f in proto.message("snap").fields if f.name == "size")
        self.size_struct = struct.Struct(">" + self._FMT[size_field.size])

    @staticmethod
    def _offsets(proto, name: str) -> dict:
        """field -> (offset, bits) for the fields at a fixed offset; bits:
        sub-field -> (shift, mask) of a bits field (most significant first)."""
        m = proto.message(name)
        out, at = {}, 0
        for f in proto.desc.headers[m.header].fields + m.fields:
            bits = {}
            if f.type == "bits":
                shift = 8 * f.size
                for b in f.bits:
                    shift -= b.bits
                    bits[b.name] = (shift, (1 << b.bits) - 1)
            out[f.name] = (at, bits)
            if f.size is None:
                break
            at += f.size
        return out


_LAYOUT: Optional[_Layout] = None


def _layout() -> _Layout:
    global _LAYOUT
    if _LAYOUT is None:
        from ..protocol import get
        _LAYOUT = _Layout(get())
    return _LAYOUT


class RecordLog:
    """A log file's records, read the fast way (``read_records``): the raw
    records as (log time, bytes), in file order, with the protocol they
    are decoded by (this host's)."""

    def __init__(self, path: str, raw: list, proto):
        self.path = path
        self.raw = raw
        self.proto = proto
        self._robots: Optional[list[int]] = None

    def robots_in(self) -> list[int]:
        """robots_in: the robots of a good INPUT record."""
        if self._robots is None:
            self._robots = self._find_robots()
        return list(self._robots)

    def _find_robots(self) -> list[int]:
        lay = _layout()
        c_input, header, hr, hlen = lay.code["input"], lay.header.unpack_from, lay.h_robot, lay.hdr_len
        decode, rec, ok = lib.tp_log_decode, ffi.new("tp_log_rec *"), int(lib.TP_LOG_OK)
        found: set[int] = set()
        for _, b in self.raw:
            if len(b) >= hlen and b[0] == c_input:
                robot = header(b, 0)[hr]
                if robot not in found and decode(b, len(b), rec) == ok:
                    found.add(robot)
        return sorted(found)

    def tape(self, robot: int) -> Tape:
        return _tape_of(self, robot)


def read_records(path) -> "RecordLog | LogFile":
    """A log file read for its tapes: a RecordLog, the fast way; or, when
    the file was written with another protocol description than this
    host's, the file read by read_log (decoded by the description it
    carries).  Either goes to robots_in and read_tape."""
    from ..logs.mcapio import read_log, read_raw_records
    path = os.fspath(path)
    lay = _layout()
    raw, schema = read_raw_records(path)
    if schema is not None and schema != lay.records_json:
        try:
            same = json.loads(schema) == lay.proto.docs[lay.proto.file]
        except (ValueError, RecursionError):
            same = False
        if not same:
            return read_log(path)
    return RecordLog(path, raw, lay.proto)


def _tape_of(log: RecordLog, robot: int) -> Tape:
    """read_tape's grouping (above), on raw records: a record counts when
    the C decoder finds it good (as read_log's decoding would); its round
    is unwrapped over every record of the robot with a header, good or not
    (tripatrol.logs.records.RobotBook)."""
    lay = _layout()
    proto = log.proto
    c_hello, c_snap, c_input, c_event, c_output = (lay.code[k] for k in
                                                   ("hello", "snap", "input", "event", "output"))
    header, pick, hlen = lay.header.unpack_from, lay.robot_round_seq, lay.hdr_len
    decode, rec, ok_status = lib.tp_log_decode, ffi.new("tp_log_rec *"), int(lib.TP_LOG_OK)
    fa = lay.flags_at
    (m_sh, m_mk), (more_sh, more_mk), (p_sh, p_mk), (a_sh, a_mk) = lay.moved, lay.more, lay.part, lay.astray
    msgs_at = lay.msgs_at
    s_snap, s_part, s_parts = (lay.snap_at[k] for k in ("snap", "part", "parts"))
    s_size, s_data = lay.size_at, lay.data_at
    size_of = lay.size_struct.unpack_from
    rounds: list[Round] = []
    add_round = rounds.append
    snapshots: list[Snapshot] = []
    hello_raw = None
    events_logged = False
    gaps = broken = 0
    cur: Optional[Round] = None
    cur_round = None
    cur_more = False
    snap: Optional[dict] = None
    next_seq = None      # the sequence number after the last good record's
    last16 = rnd = None
    for t, raw in log.raw:
        # a record whose header says another robot is not this robot's, good
        # or not (a decoded header is the raw one, when there is one)
        if len(raw) < hlen:
            continue
        rid, r16, seq = pick(header(raw, 0))
        if rid != robot:
            continue
        if decode(raw, len(raw), rec) != ok_status:
            d = proto.decode(raw)
            if d.robot is None or d.round is None:
                continue
            if last16 is not None:
                dd = (d.round - last16) & 0xFFFF
                rnd += dd - 0x10000 if dd >= 0x8000 else dd
            else:
                rnd = d.round
            last16 = d.round
            if not d.ok:
                continue
            seq = d.seq
        elif last16 is not None:
            if r16 != last16:
                dd = (r16 - last16) & 0xFFFF
                rnd += dd - 0x10000 if dd >= 0x8000 else dd
                last16 = r16
        else:
            rnd = last16 = r16
        if seq != next_seq and next_seq is not None and cur is not None:
            gaps += 1
            cur.complete = False
        next_seq = (seq + 1) & 0xFF
        code = raw[0]
        if code == c_input:
            f = raw[fa]
            if (f >> p_sh) & p_mk == 0:
                cur = Round(round=rnd, msgs=raw[msgs_at:], moved=_moved((f >> m_sh) & m_mk, (f >> a_sh) & a_mk),
                            complete=True, t=t)
                cur_round = rnd
                add_round(cur)
            elif cur is None or cur_round != rnd:
                continue
            else:
                cur.msgs += raw[msgs_at:]
            cur_more = (f >> more_sh) & more_mk
        elif code == c_output:
            if cur is not None and cur.output is None and rnd == cur_round:
                cur.output = raw
                if cur_more:
                    cur.complete = False
        elif code == c_event:
            events_logged = True
            if cur is not None and cur.output is None:
                cur.events.append(raw)
        elif code == c_snap:
            number, part = raw[s_snap], raw[s_part]
            if part == 0:
                snap = {"snap": number, "round": rnd, "parts": raw[s_parts], "size": size_of(raw, s_size)[0],
                        "data": bytearray(), "got": 0}
            if snap is None or number != snap["snap"] or part != snap["got"]:
                if snap is not None and part != 0:
                    broken += 1
                snap = None
                continue
            snap["got"] += 1
            snap["data"] += raw[s_data:]
            if snap["got"] == snap["parts"]:
                if len(snap["data"]) == snap["size"]:
                    snapshots.append(Snapshot(round=snap["round"], index=len(rounds), data=bytes(snap["data"])))
                else:
                    broken += 1
                snap = None
        elif code == c_hello:
            hello_raw = raw
    for r in rounds:
        if r.output is None:
            r.complete = False
    hello = proto.decode(hello_raw).values if hello_raw is not None else None
    return Tape(robot=robot, path=log.path, rounds=rounds, snapshots=snapshots, hello=hello,
                events_logged=events_logged, gaps=gaps, broken_snapshots=broken)
