"""The replay regression corpus (tests/replay/): every recorded robot
replays identical through the current core, and the corpus is what its
SUMMARY.txt says (re-record both on purpose with `make replay-bless`).
The check is the one a lab's CI uses (tripatrol.testing, the pytest
plugin)."""
import os
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "replay")
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "tools"))

from replay_bless import summary_lines
from tripatrol.logs.mcapio import read_log
from tripatrol.replay import read_tape, replay, robots_in
from tripatrol.testing import assert_replay_identical


def _files():
    out = []
    for dirpath, _, files in sorted(os.walk(CORPUS)):
        out += [os.path.join(dirpath, f) for f in sorted(files) if f.endswith(".mcap")]
    return out


def test_the_corpus_is_there():
    files = _files()
    assert len(files) >= 8
    names = {os.path.basename(os.path.dirname(f)) for f in files}
    assert {"hardware16-lfv-e", "paper193-lrv-v-loss-async", "hardware16-random-kill"} <= names


@pytest.mark.parametrize("path", _files(), ids=lambda p: os.path.relpath(p, CORPUS))
def test_every_recorded_robot_replays_identical(path):
    # (a divergence here: a change to the core changed what this robot does;
    # if on purpose, `make replay-bless` and commit the new corpus)
    assert_replay_identical(path)
    log = read_log(path)
    assert robots_in(log)
    for rid in robots_in(log):
        tape = read_tape(log, rid)
        v = replay(tape)
        assert v.rounds == len(tape.rounds) and v.skipped == 0


def test_the_summary_is_the_corpus():
    with open(os.path.join(CORPUS, "SUMMARY.txt"), encoding="utf-8") as f:
        written = [line.rstrip("\n") for line in f if not line.startswith("#")]
    assert summary_lines(CORPUS) == written
