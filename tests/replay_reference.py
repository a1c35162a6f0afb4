"""The replay loop as it was before it moved to C (one tp_replay_round a
round, from Python; tripatrol.replay.run before host/csrc/tape.c), kept
to hold tp_tape_replay to it: the same Verdict, divergence and what-if
included (tests/test_replay_loop.py).  Deliberately a copy: it shares
with the package only the summing-up helpers and the C step."""
from __future__ import annotations

from typing import Optional

from tripatrol._core import ffi, lib
from tripatrol.errors import TripatrolError
from tripatrol.logs.robotlog import RobotLogger
from tripatrol.replay.run import (
    CONTEXT_ROUNDS,
    Divergence,
    Verdict,
    _configure,
    _context,
    _decisions,
    _decode,
    _differences,
    _event_text,
    _node_from,
    _same,
    check_firmware,
)
from tripatrol.replay.tape import HDR


def replay(tape, *, start: Optional[int] = None, stop: Optional[int] = None, policy: Optional[str] = None,
           settings: Optional[dict] = None, proto=None) -> Verdict:
    from tripatrol.protocol import load
    proto = proto or load()
    check_firmware(tape)
    if start is not None and stop is not None and stop < start:
        raise TripatrolError(f"--to {stop} is before --from {start}")
    if tape.rounds and start is not None and start > tape.rounds[-1].round:
        raise TripatrolError(f"{tape.path}: --from {start} is past the end of robot {tape.robot}'s "
                             f"log (its rounds are {tape.rounds[0].round}..{tape.rounds[-1].round})")
    snap = tape.snapshot_at(start)
    node = _node_from(tape, snap.data)
    whatif = _configure(node, policy, settings or {})
    box = RobotLogger(tape.robot, int(node.cfg.role))
    lib.tp_replay_attach(node, box.ptr)
    verdict = Verdict(robot=tape.robot, path=tape.path, first_round=None, last_round=None, rounds=0,
                      identical=True, whatif=whatif)
    history: list = []
    cap = int(lib.TP_LOG_MAX_LEN)
    take, ptr, buf, outbox = lib.tp_logger_pop, box.ptr, ffi.new("uint8_t[]", cap), ffi.new("tp_outbox *")
    step, OUTPUT, EVENT = lib.tp_replay_round, int(lib.TP_LOG_OUTPUT), int(lib.TP_LOG_EVENT)
    events_logged, tail = tape.events_logged, HDR - 1
    stopped_at = None
    for r in tape.rounds[snap.index:]:
        if stop is not None and r.round > stop:
            break
        if not r.complete:
            verdict.skipped += 1
            stopped_at = r.round
            break
        msgs = r.msgs
        if step(node, ptr, msgs, len(msgs), 1 if r.moved else 0, outbox) != 0:
            raise TripatrolError(f"{tape.path}: robot {tape.robot}, round {r.round}: its INPUT messages "
                                 "are malformed")
        got_out, got_ev = b"", []
        while True:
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
        exp, exp_ev = r.output, r.events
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
    verdict.incomplete = list(tape.incomplete)
    if verdict.skipped:
        verdict.incomplete.append(f"the replay stopped at round {stopped_at}: part of its records were lost")
    if verdict.rounds == 0:
        if start is not None or stop is not None:
            raise TripatrolError(f"{tape.path}: robot {tape.robot} has no replayable round in "
                                 f"--from/--to (its snapshot is at round {snap.round}, its last round "
                                 f"{tape.rounds[-1].round if tape.rounds else '-'})")
        verdict.incomplete.append("no round after its first snapshot to replay")
    return verdict
