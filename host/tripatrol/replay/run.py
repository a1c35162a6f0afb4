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
from ..errors import TripatrolError
from ..logs.robotlog import RobotLogger
from ..policies import policy_id
from .tape import HDR, Tape

CONTEXT_ROUNDS = 3
SNAP_ERRORS = {-1: "its length does not match its contents", -2: "it was made by another core layout",
               -3: "a value is out of its range"}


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

    def to_dict(self) -> dict:
        d = {"robot": self.robot, "file": self.path, "rounds": self.rounds, "identical": self.identical,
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
                             f"{SNAP_ERRORS.get(rc, f'code {rc}')}")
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
            show = lambda x: "nothing" if x is None else (  # noqa: E731
                f"type {x['mtype']}, {x['len']} bytes, crc 0x{x['crc']:04x}")
            what.append(f"radio packet {k}: expected {show(a)}, got {show(b)}")
    if (e.get("oflags", {}).get("has_move"), e.get("move_to"), e.get("move_crc")) != \
            (g.get("oflags", {}).get("has_move"), g.get("move_to"), g.get("move_crc")):
        show = lambda x: (f"a move to triangle {x.get('move_to')}" if x.get("oflags", {}).get("has_move")  # noqa: E731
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
    from ..protocol import load
    proto = proto or load()
    check_firmware(tape)
    if start is not None and stop is not None and stop < start:
        raise TripatrolError(f"--to {stop} is before --from {start}")
    snap = tape.snapshot_at(start)
    node = _node_from(tape, snap.data)
    whatif = _configure(node, policy, settings or {})
    box = RobotLogger(tape.robot, int(node.cfg.role))  # the node's event sink and black box
    lib.tp_replay_attach(node, box.ptr)

    verdict = Verdict(robot=tape.robot, path=tape.path, first_round=None, last_round=None, rounds=0,
                      identical=True, whatif=whatif)
    # the last CONTEXT_ROUNDS rounds fed, summed up (_context) only when a
    # divergence needs them
    history: list = []
    cap = int(lib.TP_LOG_MAX_LEN)
    take, ptr, buf, outbox = lib.tp_logger_pop, box.ptr, ffi.new("uint8_t[]", cap), ffi.new("tp_outbox *")
    step, OUTPUT, EVENT = lib.tp_replay_round, int(lib.TP_LOG_OUTPUT), int(lib.TP_LOG_EVENT)
    events_logged, tail = tape.events_logged, HDR - 1
    for r in tape.rounds[snap.index:]:
        if stop is not None and r.round > stop:
            break
        if not r.complete:
            # a round of which a part was lost cannot be fed: the node's
            # state after it is unknown, so the replay ends there
            verdict.skipped += 1
            break
        msgs = r.msgs
        if step(node, ptr, msgs, len(msgs), int(r.moved), outbox) != 0:
            raise TripatrolError(f"{tape.path}: robot {tape.robot}, round {r.round}: its INPUT messages "
                                 "are malformed")
        got_out, got_ev = b"", []
        while True:  # what the logger wrote for the round, the OUTPUT and EVENTs kept
            n = take(ptr, buf, cap)
            if n == 0:
                break
            code = buf[0]
            if code == OUTPUT:
                got_out = ffi.buffer(buf, n)[:]
            elif code == EVENT:
                got_ev.append(ffi.buffer(buf, n)[:])
        counted = start is None or r.round >= start
        if counted:
            if verdict.first_round is None:
                verdict.first_round = r.round
            verdict.last_round = r.round
            verdict.rounds += 1
        exp = r.output
        # _same, inline: equal but for the sequence numbers
        exp_ev = r.events
        same = exp[:tail] == got_out[:tail] and exp[HDR:] == got_out[HDR:] and (not events_logged or (
            len(got_ev) == len(exp_ev) and (not exp_ev or all(_same(a, b) for a, b in zip(exp_ev, got_ev)))))
        if not same and counted:
            verdict.identical = False
            verdict.differing_rounds += 1
            if verdict.first_divergence is None:
                verdict.first_divergence = Divergence(
                    round=r.round,
                    what=_differences(proto, r.output, got_out, r.events, got_ev, tape.events_logged),
                    expected={"output": _decode(proto, r.output),
                              "events": [_event_text(proto, x) for x in r.events]},
                    got={"output": _decode(proto, got_out), "events": [_event_text(proto, x) for x in got_ev]},
                    context=[_context(proto, h) for h in history[-CONTEXT_ROUNDS:]])
            if not whatif:
                break
            exp_d, got_d = _decisions(proto, r.events), _decisions(proto, got_ev)
            if exp_d != got_d:
                verdict.decisions.append((r.round, exp_d, got_d))
        history.append(r)
        if len(history) > CONTEXT_ROUNDS:
            del history[0]
    return verdict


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
