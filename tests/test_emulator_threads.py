"""The emulator's world step on several threads gives the run it gives on
one: everything run_emulated returns, the recorded files byte for byte and
the log streams' records, with loss, bursts, unsynchronised rounds, kills
and additions (1, 2, 3 and 8 threads; the threads take the robots one at a
time, so that they really share every slot)."""
import json
import os
import socket
import threading
import time

import numpy as np
import pytest

import tripatrol.logs.capture
import tripatrol.logs.chunkfile
import tripatrol.logs.mcapio
import tripatrol.sim.emulator as emulator
import tripatrol.sim.record
import tripatrol.sim.world as world
from tripatrol.env import build
from tripatrol.errors import TripatrolError
from tripatrol.sim.emulator import run_emulated
from tripatrol.sim.world import World

THREADS = (1, 2, 3, 8)


@pytest.fixture
def threads_used(monkeypatch):
    """Threads that take one robot at a time; the list collects
    how many threads each run_rounds of run_emulated really used."""
    monkeypatch.setattr(world, "CHUNK_ROBOTS", 1)
    used = []

    class Counting(World):
        def run_rounds(self, rounds):
            used.append(self.threads_used)
            super().run_rounds(rounds)

    monkeypatch.setattr(emulator, "World", Counting)
    return used


def _everything(res) -> str:
    """All a run returns, as one text: the JSON form and every array."""
    d = res.to_dict(per_vertex=True)
    d["arrivals"] = res.arrivals.tolist()
    d["per_vertex"] = res.per_vertex_max_refresh.tolist()
    d["visits"] = res.visits.tolist()
    d["idleness"] = None if res.idleness is None else np.asarray(res.idleness).tolist()
    d["trajectories"] = sorted(res.trajectories().items())
    d["log_records"] = {str(k): [r.hex() for r in v] for k, v in sorted(res.log_records.items())}
    return json.dumps(d, sort_keys=True, default=str)


def _same_for_any_threads(used, **kw):
    env = build(kw.pop("env"))
    first = None
    for n in THREADS:
        used.clear()
        got = _everything(run_emulated(env, threads=n, **kw))
        assert max(used) == n
        if first is None:
            first = got
        assert got == first, f"{n} threads"
    return json.loads(first)


def test_synchronous_with_loss_bursts_kills_and_additions(threads_used):
    d = _same_for_any_threads(threads_used, env="paper193", policy="lfv-e", robots=3, rounds=1200,
                              move_rounds=1, loss=0.2, burst=(0.05, 0.3, 0.9), sample_every=100,
                              add=[(300, 2)], kill=[(500, "robot", 40), (800, "patroller", 1)])
    assert d["messages"]["lost"] > 0 and d["messages"]["moves"] > 100
    assert [p["patrollers"] for p in d["phases"]] == [3, 5, 5, 4]


def test_unsynchronised_with_loss_kills_and_additions(threads_used):
    d = _same_for_any_threads(threads_used, env="hardware16", policy="lrv-v", robots=1, rounds=250,
                              loss=0.1, async_rounds=True, speed=0.1, add=[(80, 1)],
                              kill=[(120, "robot", 5)])
    assert d["messages"]["lost"] > 0 and d["messages"]["moves"] > 10


def test_a_floor_runs_on_one_thread_and_gives_the_same_run(threads_used):
    """The floor (physics.c) keeps one random stream and shared counters
    while patrollers hear: whatever is asked, it steps on one thread, and
    the run is the one threads=1 gives."""
    from tripatrol.sim.physics import PhysicsConfig
    env = build("paper193")
    cfg = PhysicsConfig(p_bump=0.05, p_lose=0.05, lose_rounds=3)
    runs = []
    for n in (1, 4):
        threads_used.clear()
        res = run_emulated(env, "lfv-e", robots=2, rounds=300, loss=0.1, physics=cfg, threads=n)
        assert set(threads_used) == {1}
        runs.append((res.arrivals.tolist(), res.physics.summary()["counters"]))
    assert runs[0] == runs[1]
    assert runs[0][1]["phantom_bumps"] > 0  # the floor's random stream was drawn from


class _FixedClock:
    """The clocks the recorder and the log writer read, stopped: their
    files then hold nothing that depends on when they were written."""
    time_ns = staticmethod(lambda: 1_700_000_000_000_000_000)
    monotonic = staticmethod(lambda: 1000.0)
    sleep = staticmethod(time.sleep)
    time = staticmethod(lambda: 1_700_000_000.0)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _drain(port, ready):
    """A reader of the log stream on `port` that throws the bytes away."""
    assert ready.wait(20)
    with socket.create_connection(("127.0.0.1", port), timeout=30) as s:
        while s.recv(65536):
            pass


def test_recordings_and_log_streams_are_byte_for_byte_the_same(threads_used, tmp_path, monkeypatch):
    for mod in (tripatrol.sim.record, tripatrol.logs.capture, tripatrol.logs.mcapio,
                tripatrol.logs.chunkfile):
        monkeypatch.setattr(mod, "time", _FixedClock)
    # each recording names its run with an id new at every run: one id here
    real = tripatrol.sim.record.run_metadata
    monkeypatch.setattr(tripatrol.sim.record, "run_metadata",
                        lambda *a, **k: dict(real(*a, **k), run="0" * 32))
    env = build("paper193")
    files, results = {}, {}
    for n in THREADS:
        out = tmp_path / f"t{n}"
        port, ready = _free_port(), threading.Event()
        reader = threading.Thread(target=_drain, args=(port, ready))
        reader.start()
        try:
            res = run_emulated(env, "lfv-e", robots=2, rounds=150, move_rounds=1, loss=0.1,
                               kill=[(60, "robot", 40)], add=[(90, 1)], record=str(out),
                               record_robots=[39, 41, 90, 65533, 65534], threads=n,
                               log_streams=[f"42=tcp:127.0.0.1:{port}"],
                               announce=lambda text, ready=ready: ready.set(), wait_timeout=20)
        finally:
            ready.set()
            reader.join(30)
        assert max(threads_used) == n
        results[n] = _everything(res)
        files[n] = {name: (out / name).read_bytes() for name in sorted(os.listdir(out))}
    assert len(files[1]) == 5 and len(json.loads(results[1])["log_records"]["42"]) > 150
    for n in THREADS[1:]:
        assert results[n] == results[1], f"{n} threads"
        assert files[n].keys() == files[1].keys()
        for name in files[1]:
            assert files[n][name] == files[1][name], f"{name}, {n} threads"


def test_threads_used_and_bad_counts(monkeypatch):
    env = build("paper193")  # 117 mapping robots
    w = World(env, "lfv-e", max_patrollers=1, move_rounds=1, threads=4)
    assert w.threads == 4 and w.threads_used == 1  # less than two chunks: one thread
    monkeypatch.setattr(world, "CHUNK_ROBOTS", 29)
    w.threads = 4
    assert w.threads_used == 2
    w.threads = None
    assert w.threads == world.default_threads()
    for bad in (0, -1, 1.5, "2", True):
        with pytest.raises(TripatrolError, match="threads must be a whole number"):
            World(env, "lfv-e", max_patrollers=1, move_rounds=1, threads=bad)
    with pytest.raises(TripatrolError, match="fastest period must be more than half"):
        World(env, "lfv-e", max_patrollers=1, move_rounds=1, slots_per_round=3, jitter=1)
