"""The replay loop in C (tp_tape_replay) gives the Verdict the Python loop
gave (tests/replay_reference.py, the loop as it was): on every file of
the corpus, from its first snapshot and over --from/--to windows, as
what-ifs of every policy and of settings, and on files made to diverge,
to lose records and to be cut."""
from __future__ import annotations

import os

import pytest

import replay_reference
from tripatrol.errors import TripatrolError
from tripatrol.logs.mcapio import read_log
from tripatrol.policies import POLICIES
from tripatrol.replay.run import replay
from tripatrol.replay.tape import read_records, read_tape, robots_in

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "replay")
FILES = sorted(os.path.relpath(os.path.join(d, f), CORPUS) for d, _, fs in os.walk(CORPUS)
               for f in fs if f.endswith(".mcap"))


_TAPES: dict = {}


def _tapes(path) -> list:
    """The file's tapes, read once (the fast way: its Round objects are
    read_log's, tests/test_replay_speed_smoke.py)."""
    if path not in _TAPES:
        log = read_records(path)
        _TAPES[path] = [read_tape(log, rid) for rid in robots_in(log)]
    return _TAPES[path]


def _both(path, **kw):
    """The C loop's verdict and the reference's, on the same tape: equal
    (or the same error)."""
    out = []
    for tape in _tapes(path):
        runs = []
        for fn in (replay, replay_reference.replay):
            try:
                runs.append(fn(tape, **kw).to_dict())
            except TripatrolError as e:
                runs.append(("error", str(e)))
        assert runs[0] == runs[1], (tape.robot, kw)
        out.append(runs[0])
    return out


@pytest.mark.parametrize("rel", FILES)
def test_the_corpus_gives_the_reference_verdicts(rel):
    path = os.path.join(CORPUS, rel)
    for v in _both(path):
        assert v["identical"] and v["complete"]
        first, last = v["first_round"], v["last_round"]
        mid = (first + last) // 2
        for window in (dict(start=mid), dict(start=mid, stop=mid + 17), dict(stop=first + 5),
                       dict(start=last), dict(start=last + 1), dict(start=mid, stop=mid - 1)):
            _both(path, **window)


@pytest.mark.parametrize("policy", POLICIES)
def test_what_ifs_give_the_reference_verdicts(policy):
    for rel in ("hardware16-lfv-e/robot-3.mcap", "paper193-lrv-v-loss-async/robot-90.mcap",
                "hardware16-random-kill/robot-65533.mcap"):
        _both(os.path.join(CORPUS, rel), policy=policy)
    _both(os.path.join(CORPUS, "hardware16-lfv-e/robot-65534.mcap"), settings={"nbr_timeout": 3},
          start=50)


def test_damaged_files_give_the_reference_verdicts(tmp_path):
    from tripatrol.link.framing import encode_frame
    from tripatrol.logs.capture import END_CLOSED, Capture
    from tripatrol.logs.mcapio import LogWriter
    from tripatrol.protocol import load
    src = os.path.join(CORPUS, "paper193-lrv-v-loss-async/robot-90.mcap")
    log = read_log(src)
    proto = load()

    def rewrite(name, change):
        cap = Capture(LogWriter(str(tmp_path / name), proto, "test"), proto)
        for k, rec in enumerate(log.records):
            raw = change(k, rec.raw)
            if raw is not None:
                cap.feed_bytes(encode_frame(raw), rec.t)
        cap.finish(END_CLOSED)
        return str(tmp_path / name)
    outputs = [k for k, r in enumerate(log.records) if r.raw[0] == 8]
    k1, k2 = outputs[40], outputs[120]
    diverges = rewrite("diverges.mcap", lambda k, raw: raw[:-1] + bytes([raw[-1] ^ 1]) if k in (k1, k2) else raw)
    v = _both(diverges)[0]
    assert not v["identical"] and v["first_divergence"]
    _both(diverges, policy="lfv-e")  # a what-if goes on past both
    lost = rewrite("lost.mcap", lambda k, raw: None if k in (k1 + 1, 900) else raw)
    v = _both(lost)[0]
    assert v["skipped"] == 1 and not v["complete"]
    data = open(src, "rb").read()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:int(len(data) * 0.55)])
    v = _both(str(cut))[0]
    assert not v["complete"]
