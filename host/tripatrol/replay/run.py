"""Replaying a robot's tape through the C core, to the first divergence.

The node is rebuilt from a snapshot (tp_snap_decode), each recorded round's
messages are handed to it as its inbox (tp_replay_round: the same core the
robot runs, with the robot's own logger as its event sink and black box),
and what that logger writes for the round (the OUTPUT digest, the EVENTs)
is compared with what the robot wrote.  A what-if replay changes the node's
configuration first and reports every round that then goes differently
(its inputs stay the recorded ones: the neighbours do not react).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

from .._core import ffi, lib
from ..cnames import strerror
from ..errors import TripatrolError
from ..logs.robotlog import RobotLogger
from ..policies import policy_id
from ..protocol import get
from .tape import HDR, Tape

CONTEXT_ROUNDS = 3


@dataclass
class Divergence:
    round: int
    what: list[str]              # one line per difference
    expected: dict               # the recorded OUTPUT (and events), decoded
    got: dict                    # the replayed ones
    context: list[dict]          # the rounds before, as recorded


@dataclass
class Verdict:
    robot: int
    path: str
    first_round: Optional[int]
    last_round: Optional[int]
    rounds: int                  # rounds replayed
    identical: bool
    first_divergence: Optional[Divergence] = None
    differing_rounds: int = 0    # what-if: rounds whose output differs
    decisions: list = field(default_factory=list)  # what-if: (round, expected, got) of decisions
    skipped: int = 0             # rounds not replayable (part of their records lost)
    whatif: dict = field(default_factory=dict)
    incomplete: list = field(default_factory=list)  # why the log (so the verdict) is not whole

    @property
    def complete(self) -> bool:
        """The whole log replayed: a verdict about the whole recording."""
        return not self.incomplete

    @property
    def verdict(self) -> str:
        """"diverges" (what-if: "differs"), else "incomplete" when the log
        is not whole (identical as far as it goes), else "identical"."""
        if not self.identical:
            return "differs" if self.whatif else "diverges"
        return "identical" if self.complete else "incomplete"

    def to_dict(self) -> dict:
        d = {"robot": self.robot, "file": self.path, "rounds": self.rounds, "identical": self.identical,
             "complete": self.complete, "verdict": self.verdict, "incomplete": list(self.incomplete),
             "first_round": self.first_round, "last_round": self.last_round, "skipped": self.skipped}
        if self.first_divergence is not None:
            dv = self.first_divergence
            d["first_divergence"] = {"round": dv.round, "what": dv.what, "expected": dv.expected,
                                     "got": dv.got, "context": dv.context}
        if self.whatif:
            d["whatif"] = self.whatif
            d["differing_rounds"] = self.differing_rounds
            d["decisions"] = [{"round": r, "expected": e, "got": g} for r, e, g in self.decisions]
        return d


#: what a what-if may change: the node's configuration (tp_node_cfg), but
#: who the robot is, where its counter starts and where its events go
SETTABLE = tuple(name for name, _ in ffi.typeof("tp_node_cfg").fields
                 if name not in ("id", "role", "policy", "first_round", "events"))


def _configure(node, policy: Optional[str], settings: dict) -> dict:
    """Apply a what-if's configuration (tp_replay_configure checks it as
    tp_node_init would); returns what was changed."""
    if policy is None and not settings:
        return {}
    cfg = ffi.new("tp_node_cfg *")
    cfg[0] = node.cfg
    changed = {}
    if policy is not None:
        cfg.policy = policy_id(policy)
        changed["policy"] = policy
    for key, value in settings.items():
        if key not in SETTABLE:
            raise TripatrolError(f"--set {key}: not a setting of the node (choose from {', '.join(SETTABLE)})")
        top = (1 << (8 * ffi.sizeof(dict(ffi.typeof("tp_node_cfg").fields)[key].type))) - 1
        if not 0 <= int(value) <= top:
            raise TripatrolError(f"--set {key}={value}: out of range 0..{top}")
        setattr(cfg, key, int(value))
        changed[key] = int(value)
    if lib.tp_replay_configure(node, cfg) != 0:
        raise TripatrolError("the what-if configuration is not one the node accepts ("
                             + ", ".join(f"{k}={v}" for k, v in changed.items()) + "): timeouts and periods "
                             "must be at least 1")
    return changed


def check_firmware(tape: Tape) -> None:
    """A log from firmware of another protocol is refused, not misread."""
    h = tape.hello
    if h is None:
        return
    ours = int(lib.TP_PROTO_HASH)
    if int(h.get("hash", ours)) != ours or int(h.get("version", lib.TP_PROTO_VERSION)) != int(lib.TP_PROTO_VERSION):
        raise TripatrolError(f"{tape.path}: robot {tape.robot} runs firmware of protocol "
                             f"0x{int(h.get('hash', 0)):08X} (version {h.get('version')}); this tripatrol "
                             f"replays protocol 0x{ours:08X} only: use the tripatrol of that firmware")


def _node_from(tape: Tape, data: bytes):
    node = ffi.new("tp_node *")
    rc = lib.tp_snap_decode(node, data, len(data))
    if rc != 0:
        raise TripatrolError(f"{tape.path}: robot {tape.robot}'s snapshot cannot be read: "
                             f"{strerror(lib.tp_snap_strerror, rc)}")
    return node


def _decode(proto, raw: bytes) -> dict:
    d = proto.decode(raw)
    if not d.ok:
        return {"error": d.error, "hex": raw.hex()}
    return {k: v for k, v in d.values.items() if k not in ("type", "robot", "round", "seq")}


def _same(a: bytes, b: bytes) -> bool:
    """Two records equal but for their sequence numbers."""
    return a[:HDR - 1] == b[:HDR - 1] and a[HDR:] == b[HDR:]


def _differences(proto, exp_out: bytes, got_out: bytes, exp_ev: list, got_ev: list,
                 events_logged: bool) -> list[str]:
    what = []
    e, g = _decode(proto, exp_out), _decode(proto, got_out)
    if e.get("ir_len") != g.get("ir_len") or e.get("ir_crc") != g.get("ir_crc"):
        what.append(f"IR beacon: expected {e.get('ir_len')} bytes (crc 0x{e.get('ir_crc', 0):04x}), "
                    f"got {g.get('ir_len')} bytes (crc 0x{g.get('ir_crc', 0):04x})")
    er, gr = e.get("radio", []), g.get("radio", [])
    for k in range(max(len(er), len(gr))):
        a = er[k] if k < len(er) else None
        b = gr[k] if k < len(gr) else None
        if a != b:
            show = lambda x: "nothing" if x is None else (
                f"type {x['mtype']}, {x['len']} bytes, crc 0x{x['crc']:04x}")
            what.append(f"radio packet {k}: expected {show(a)}, got {show(b)}")
    if (e.get("oflags", {}).get("has_move"), e.get("move_to"), e.get("move_crc")) != \
            (g.get("oflags", {}).get("has_move"), g.get("move_to"), g.get("move_crc")):
        show = lambda x: (f"a move to triangle {x.get('move_to')}" if x.get("oflags", {}).get("has_move")
                          else "no move")
        what.append(f"move: expected {show(e)}, got {show(g)}")
    if events_logged:
        for k in range(max(len(exp_ev), len(got_ev))):
            a = exp_ev[k] if k < len(exp_ev) else None
            b = got_ev[k] if k < len(got_ev) else None
            if a is None or b is None or not _same(a, b):
                what.append(f"event {k}: expected {_event_text(proto, a)}, got {_event_text(proto, b)}")
    elif (e.get("n_events"), e.get("events_crc")) != (g.get("n_events"), g.get("events_crc")):
        what.append(f"events: expected {e.get('n_events')} (crc 0x{e.get('events_crc', 0):04x}), "
                    f"got {g.get('n_events')} (crc 0x{g.get('events_crc', 0):04x})")
    return what or ["the OUTPUT records differ"]


def _event_text(proto, raw: Optional[bytes]) -> str:
    if raw is None:
        return "nothing"
    v = _decode(proto, raw)
    parts = [str(v.get("kind"))]
    if v.get("subject") not in (None, int(lib.TP_ROBOT_NONE)):
        parts.append(f"robot {v['subject']}")
    for k in ("tri", "tri2"):
        if v.get(k) not in (None, int(lib.TP_TRI_NONE)):
            parts.append(f"{k} {v[k]}")
    if v.get("arg"):
        parts.append(f"arg {v['arg']}")
    return " ".join(parts)


def _decisions(proto, events: list) -> list[str]:
    return [_event_text(proto, raw) for raw in events
            if _decode(proto, raw).get("kind") in ("decision", "move", "refusal")]


def replay(tape: Tape, *, start: Optional[int] = None, stop: Optional[int] = None,
           policy: Optional[str] = None, settings: Optional[dict] = None, proto=None) -> Verdict:
    """Replay rounds [start, stop] of the tape (default: all from its first
    snapshot).  With `policy` or `settings` ({cfg field: value}, see
    SETTABLE), a what-if: the node goes on under that configuration."""
    proto = proto or get()
    check_firmware(tape)
    if start is not None and stop is not None and stop < start:
        raise TripatrolError(f"--to {stop} is before --from {start}")
    if tape.n_rounds and start is not None and start > tape.round_at(tape.n_rounds - 1).round:
        raise TripatrolError(f"{tape.path}: --from {start} is past the end of robot {tape.robot}'s "
                             f"log (its rounds are {tape.round_at(0).round}..{tape.round_at(tape.n_rounds - 1).round})")
    snap = tape.snapshot_at(start)
    node = _node_from(tape, snap.data)
    whatif = _configure(node, policy, settings or {})
    box = RobotLogger(tape.robot, int(node.cfg.role))  # the node's event sink and black box
    lib.tp_replay_attach(node, box.ptr)

    verdict = Verdict(robot=tape.robot, path=tape.path, first_round=None, last_round=None, rounds=0,
                      identical=True, whatif=whatif)
    packed = tape.packed
    run = ffi.new("tp_tape_run *")
    run.resume = snap.index
    run.has_start, run.start = start is not None, start or 0
    run.has_stop, run.stop = stop is not None, stop or 0
    got = ffi.new("uint8_t[]", int(lib.TP_TAPE_GOT_MAX))
    stopped_at = None
    while True:
        # the rounds up to one that differs (or the end), in C; the
        # rounds before a divergence are summed up only when there is one
        lib.tp_tape_replay(packed.c, node, box.ptr, run, got, len(got))
        if run.why == lib.TP_TAPE_INCOMPLETE:
            # a round of which a part was lost cannot be fed: the node's
            # state after it is unknown, so the replay ends there
            verdict.skipped += 1
            stopped_at = tape.round_at(run.at).round
            break
        if run.why == lib.TP_TAPE_MALFORMED:
            raise TripatrolError(f"{tape.path}: robot {tape.robot}, round {tape.round_at(run.at).round}: its "
                                 "INPUT messages are malformed")
        if run.why != lib.TP_TAPE_DIFFERS:
            break
        i = run.at
        r = tape.round_at(i)
        got_out, got_ev = _got(got, run.got_len)
        verdict.identical = False
        verdict.differing_rounds += 1
        if verdict.first_divergence is None:
            verdict.first_divergence = Divergence(
                round=r.round,
                what=_differences(proto, r.output, got_out, r.events, got_ev, tape.events_logged),
                expected={"output": _decode(proto, r.output), "events": [_event_text(proto, x) for x in r.events]},
                got={"output": _decode(proto, got_out), "events": [_event_text(proto, x) for x in got_ev]},
                context=[_context(proto, tape.round_at(k)) for k in range(max(snap.index, i - CONTEXT_ROUNDS), i)])
        if not whatif:
            break
        exp_d, got_d = _decisions(proto, r.events), _decisions(proto, got_ev)
        if exp_d != got_d:
            verdict.decisions.append((r.round, exp_d, got_d))
        run.resume = i + 1
    if run.counted:
        verdict.rounds = int(run.counted)
        verdict.first_round, verdict.last_round = int(run.first_round), int(run.last_round)
    verdict.incomplete = list(tape.incomplete)
    if verdict.skipped:
        verdict.incomplete.append(f"the replay stopped at round {stopped_at}: part of its records were lost")
    if verdict.rounds == 0:
        if start is not None or stop is not None:
            last = tape.round_at(tape.n_rounds - 1).round if tape.n_rounds else "-"
            raise TripatrolError(f"{tape.path}: robot {tape.robot} has no replayable round in "
                                 f"--from/--to (its snapshot is at round {snap.round}, its last round {last})")
        verdict.incomplete.append("no round after its first snapshot to replay")
    return verdict


def _got(buf, length: int) -> tuple[bytes, list]:
    """The OUTPUT and the EVENTs the replay wrote for a round (tp_tape_run's
    got: each record its length byte, then its bytes)."""
    data = ffi.buffer(buf, length)[:]
    out, events, at = b"", [], 0
    while at < length:
        n = data[at]
        rec = data[at + 1:at + 1 + n]
        if rec[0] == int(lib.TP_LOG_OUTPUT):
            out = rec
        else:
            events.append(rec)
        at += 1 + n
    return out, events


def _context(proto, r) -> dict:
    """A round before a divergence, as recorded."""
    return {"round": r.round, "messages": _count_msgs(r.msgs),
            "output": _summary(proto, r.output), "events": [_event_text(proto, x) for x in r.events]}


def _count_msgs(msgs: bytes) -> int:
    rx = ffi.new("tp_rx[]", int(lib.TP_REPLAY_RX_MAX))
    return max(int(lib.tp_replay_inbox(msgs, len(msgs), rx, int(lib.TP_REPLAY_RX_MAX))), 0)


def _summary(proto, raw: Optional[bytes]) -> str:
    if not raw:
        return "no OUTPUT"
    v = _decode(proto, raw)
    parts = [f"beacon {v.get('ir_len')} B", f"{v.get('n_radio')} radio"]
    if v.get("oflags", {}).get("has_move"):
        parts.append(f"move to {v.get('move_to')}")
    parts.append(f"{v.get('n_events')} events")
    return ", ".join(parts)
