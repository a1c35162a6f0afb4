"""Looking at a captured log: filters, statistics, export."""
from __future__ import annotations

import csv
import datetime as dt
import json
from typing import Iterable, Optional, TextIO

from .._core import lib
from ..errors import TripatrolError
from .capture import END_CLOSED, lost_per_robot
from .mcapio import LogFile
from .records import LogRecord


def select(log: LogFile, robot: Optional[int] = None, rtype: Optional[str] = None,
           first: Optional[int] = None, last: Optional[int] = None) -> list[LogRecord]:
    """Records of one robot, of one type (a name, ``unknown`` or a code),
    with rounds in [first, last] (unwrapped rounds)."""
    if rtype is not None:
        known = set(log.protocol.names("log")) | {"unknown"}
        if rtype not in known and not rtype.isdigit():
            raise TripatrolError(f"unknown record type {rtype!r}: use one of {', '.join(sorted(known))} "
                                 "or a type code")
    out = []
    for r in log.records:
        if robot is not None and r.robot != robot:
            continue
        if rtype is not None:
            if rtype == "unknown":
                if r.error != "unknown_type":
                    continue
            elif rtype.isdigit():
                if r.code != int(rtype):
                    continue
            elif r.name != rtype:
                continue
        if first is not None and (r.round is None or r.round < first):
            continue
        if last is not None and (r.round is None or r.round > last):
            continue
        out.append(r)
    return out


def why_incomplete(*, truncation: str = "", damaged: int = 0, lost: int = 0, robots=(), ends=None,
                   end: Optional[str] = None) -> list[str]:
    """Why a log (or one robot's part of it) is not complete, one phrase
    each; empty when it is: the whole file read (`truncation` empty, no
    `damaged` chunks), nothing `lost` on the way, and the whole stream
    seen, that is an end marker from each of `robots` when the file has
    any (`ends`: robot -> records sent), else a capture that ended with
    the stream (its summary's `end`).  `log stats` and `replay` both say
    what this says."""
    why = []
    if truncation:
        why.append(f"the file ends early: {truncation}")
    if damaged:
        why.append(f"{damaged} damaged chunk(s) skipped")
    if lost:
        why.append(f"{lost} records lost")
    if ends:
        unended = sorted(r for r in robots if r not in ends)
        if unended:
            why.append(f"no end of stream from robot(s) {', '.join(map(str, unended))}")
    elif end != END_CLOSED and not truncation:
        why.append("the end of the stream was not seen" + (f" (the capture ended: {end})" if end else ""))
    return why


def stats(log: LogFile) -> dict:
    """Counts of a log.  ``records``: well-formed records; ``bad_frames``:
    frames dropped as damaged; ``robots``: robot ids seen; ``first_round``
    and ``last_round``: the smallest and largest (unwrapped) round."""
    by_type: dict[str, int] = {}
    unknown: dict[str, int] = {}
    malformed = 0
    rounds = [r.round for r in log.records if r.round is not None]
    per_robot: dict[int, dict] = {}
    for r in log.records:
        if r.ok:
            by_type[r.name] = by_type.get(r.name, 0) + 1
        elif r.error == "unknown_type":
            unknown[str(r.code)] = unknown.get(str(r.code), 0) + 1
        else:
            malformed += 1
        if r.robot is not None:
            p = per_robot.setdefault(r.robot, {"records": 0, "first_round": r.round, "last_round": r.round})
            p["records"] += 1
            if r.round is not None:
                p["first_round"] = min(p["first_round"], r.round)
                p["last_round"] = max(p["last_round"], r.round)
    lost = lost_per_robot(log.book, log.ends)
    for robot in log.ends:
        per_robot.setdefault(robot, {"records": 0, "first_round": None, "last_round": None})
    for robot, p in per_robot.items():
        p["lost"] = lost.get(robot, 0)
        if robot in log.ends:
            p["sent"] = log.ends[robot]
        hello = log.book.hellos.get(robot)
        if hello is not None:
            p["protocol_hash"] = f"0x{int(hello.get('hash', 0)):08X}"
    host_hash = log.capture.get("protocol_hash")
    differs = sorted(int(k) for k, p in per_robot.items()
                     if host_hash and p.get("protocol_hash") not in (None, host_hash))
    status = log.status or {}
    summary = log.summary
    bad = status.get("bad_frames")
    if "bad_frames" in summary:
        bad = int(summary["bad_frames"])
    ts = [r.t for r in log.records]
    lost_total = max(sum(lost.values()), log.lost_in_file)
    end = summary.get("end")
    why = why_incomplete(truncation=log.truncation if log.truncated else "", damaged=len(log.damaged),
                         lost=lost_total, robots=per_robot, ends=log.ends, end=end)
    return {
        "file": log.path,
        "records": sum(by_type.values()),
        "bad_frames": int(bad or 0),
        "frame_drops": status.get("frame_drops", {}),
        "can_drops": status.get("can_drops", {}),
        "unknown": sum(unknown.values()),
        "unknown_types": unknown,
        "malformed": malformed,
        "lost": lost_total,
        "lost_in_file": log.lost_in_file,
        "damaged_chunks": [{"chunk": d["chunk"], "reason": d["reason"], "messages": d["messages"]}
                           for d in log.damaged],
        "ended": sorted(log.ends),
        "robots": sorted(per_robot),
        "first_round": min(rounds) if rounds else None,
        "last_round": max(rounds) if rounds else None,
        "by_type": by_type,
        "per_robot": {str(k): v for k, v in sorted(per_robot.items())},
        "raw_bytes": log.raw_bytes,
        "can_frames": log.can_frames,
        "duration": round((max(ts) - min(ts)) / 1e9, 3) if ts else 0.0,
        "protocol_hash": host_hash,
        "protocol_differs": differs,
        "source": log.capture.get("source"),
        "start_time": log.capture.get("start_time"),
        "complete": not why,
        "incomplete": "; ".join(why) or None,
        "truncation": log.truncation or None,
        "end": end,
    }


def clock(t_ns: int) -> str:
    """A receive time (ns since the epoch) as a UTC date and time, to the ms."""
    when = dt.datetime.fromtimestamp(t_ns // 1_000_000_000, dt.timezone.utc)
    return f"{when:%Y-%m-%d %H:%M:%S}.{(t_ns // 1_000_000) % 1000:03d}Z"


def sentinels(proto, name: Optional[str]) -> dict[str, tuple[int, str]]:
    """Field -> (value, word) of the values that mean "none" or "never" in
    a record type: the protocol description's ``none``, and the C core's
    "no robot" (TP_ROBOT_NONE) for the robot a record is about, and "never"
    (TP_AGE_NEVER) for an age."""
    out: dict[str, tuple[int, str]] = {}
    try:
        msg = proto.message(name) if name else None
    except Exception:  # a type this description lacks: no sentinels
        msg = None

    def walk(fields):
        for f in fields:
            if f.none is not None:
                out[f.name] = (int(f.none), "none")
            if f.name == "subject":
                out[f.name] = (int(lib.TP_ROBOT_NONE), "none")
            if f.name == "age":
                out[f.name] = (int(lib.TP_AGE_NEVER), "never")
            if getattr(f.of, "fields", None):
                walk(f.of.fields)
    if msg is not None:
        walk(msg.fields)
    return out


def describe(r: LogRecord, proto=None) -> str:
    """One line for `tripatrol log show`."""
    head = f"{clock(r.t)}  robot {r.robot if r.robot is not None else '-':>5}  " \
           f"round {r.round if r.round is not None else '-':>6}  seq {r.seq if r.seq is not None else '-':>3}  " \
           f"{r.type:<7}"
    if not r.ok:
        what = "unknown type" if r.error == "unknown_type" else f"malformed ({r.error}: {r.detail})"
        return f"{head} {what}: {r.raw.hex()}"
    marks = sentinels(proto, r.name) if proto is not None else {}
    return f"{head} {_fields_text(r.values, marks)}"


def _word(k: str, v, marks: dict):
    mark = marks.get(k)
    if mark is not None and isinstance(v, int) and not isinstance(v, bool) and v == mark[0]:
        return mark[1]
    return v


def _fields_text(values: dict, marks: Optional[dict] = None) -> str:
    marks = marks or {}

    def show(k, v):
        if isinstance(v, dict):
            return "{" + " ".join(f"{a}={show(a, b)}" for a, b in v.items()) + "}"
        if isinstance(v, list):
            if v and all(isinstance(x, dict) for x in v):
                return "[" + ", ".join(show(k, x)[1:-1] for x in v) + "]"
            return json.dumps(v, separators=(",", ":"))
        if isinstance(v, str) and k == "text":
            return json.dumps(v)
        return _word(k, v, marks)

    return " ".join(f"{k}={show(k, v)}" for k, v in values.items())


def export_jsonl(records: Iterable[LogRecord], out: TextIO) -> int:
    n = 0
    for r in records:
        out.write(json.dumps(r.as_json(), separators=(",", ":")) + "\n")
        n += 1
    return n


def _flatten(obj: dict, prefix: str = "") -> dict:
    flat = {}
    for k, v in obj.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            flat.update(_flatten(v, key + "."))
        elif isinstance(v, list):
            flat[key] = json.dumps(v, separators=(",", ":"))
        else:
            flat[key] = v
    return flat


def export_csv(records: list[LogRecord], out: TextIO) -> int:
    """One row per record: t, robot, round, round16, seq, type, then the
    union of every record's fields (nested ones as a.b, lists as JSON)."""
    rows = [_flatten(r.as_json()) for r in records]
    base = ["t", "robot", "round", "round16", "seq", "type"]
    extra: list[str] = []
    seen = set(base)
    for row in rows:
        for k in row:
            if k not in seen:
                seen.add(k)
                extra.append(k)
    w = csv.DictWriter(out, fieldnames=base + extra, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow(row)
    return len(rows)
