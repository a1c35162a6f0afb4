"""The pieces of `tripatrol experiment`: one patrol run, the offline tour,
the statistics, the task runner and its progress line."""
import io
import math
import re

import numpy as np
import pytest

from tripatrol import engine
from tripatrol.experiments import paper, stats, yardstick
from tripatrol.experiments.plan import make_plan, move_distance
from tripatrol.experiments.runs import RunSpec, load_env, patrol_run
from tripatrol.graph import Graph


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TRIPATROL_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def test_spec_phases():
    s = RunSpec(env="paper193", policy="lfv-e", rounds=300, starts=(0,), additions=((100, 2), (200, 6)))
    assert s.phases() == [(0, 100, 1), (100, 200, 3), (200, 300, 9)]
    assert s.patrollers_at(99) == 1 and s.patrollers_at(100) == 3
    assert RunSpec(env="x", policy="lrv-v", rounds=10, robots=4).phases() == [(0, 10, 4)]


def test_one_run_with_an_addition():
    env = load_env("hardware16")
    assert move_distance(env) == pytest.approx(0.5 / math.sqrt(3))
    m = 6  # about 0.1 m/s at 0.5 s rounds
    s = RunSpec(env="hardware16", policy="lfv-e", rounds=1200, starts=(0,), additions=((600, 2),),
                move_rounds=m, sample_every=10, trace=True)
    o = patrol_run(s)
    assert len(o.entries) == 3
    assert len(o.idleness) == 120 and (o.idleness >= 0).all()
    c = o.rounds_per_move(300, 600)
    assert c >= m  # a move takes its motion plus the protocol's rounds
    assert o.moves_in(0, 1200) == sum(((r > 0) & (r <= 1200)).sum() for r, _ in o.entries)
    assert o.cover_round([0]) is not None and o.cover_round([0]) <= 600
    # the added patrollers move only after they were added
    assert all((r >= 600).all() for r, _ in o.entries[1:])
    assert o.max_refresh >= o.idleness_in(600, 1200).max() - 10


def test_quick_plan_is_smaller():
    full, quick = make_plan(), make_plan(quick=True)
    assert full.fig4d_robots == tuple(range(1, 16)) and full.fig4c_rounds == 30000
    assert quick.fig4c_rounds < full.fig4c_rounds and len(quick.fig4d_robots) < 15
    assert full.hw_phase_rounds == 22 * 60 * 2 and full.hw_tail_rounds == 10 * 60 * 2


def _cycle(n):
    return Graph.from_adjacency([[(i - 1) % n, (i + 1) % n] for i in range(n)])


def test_split_of_a_closed_walk_is_exact():
    walk = list(range(6))
    assert yardstick.split_max_refresh(walk, 6, 1) == 6
    assert yardstick.split_max_refresh(walk, 6, 2) == 3
    assert yardstick.split_max_refresh(walk, 6, 4) == 2  # offsets 0, 1, 3, 4
    # a walk through a vertex twice: 0 1 2 1 (a path of 3), one robot
    assert yardstick.split_max_refresh([0, 1, 2, 1], 3, 1) == 4
    assert yardstick.split_max_refresh([0, 1, 2, 1], 3, 2) == 2
    with pytest.raises(ValueError):
        yardstick.split_max_refresh([0, 1], 3, 1)


def test_tour_on_small_graphs():
    t = yardstick.best_tour(_cycle(9), kicks=5)
    assert t["length"] == 9 and t["hamiltonian"]
    path = Graph.from_adjacency([[1], [0, 2], [1, 3], [2]])
    t = yardstick.best_tour(path, kicks=5)
    assert t["length"] == 6 == t["lower_bound"] and not t["hamiltonian"]
    env = load_env("chain4:3")
    t = yardstick.best_tour(env.graph, kicks=20, seed=1)
    assert set(t["walk"]) == set(range(env.n)) and t["length"] >= t["lower_bound"]


def test_stats():
    f = stats.speedup_fit([1, 2, 4, 8], [100, 50, 25, 12.5])
    assert f["beta"] == pytest.approx(1.0) and f["r2_loglog"] == pytest.approx(1.0)
    assert f["a"] == pytest.approx(100) and f["b"] == pytest.approx(0, abs=1e-9)
    assert stats.find_period([5, 1, 2, 3] + [1, 2, 3] * 20) == 3
    assert stats.find_period(list(range(50))) is None
    assert stats.settled(100, 300) == (200, 300)
    s = stats.summary([1, 2, 3])
    assert s["mean"] == 2 and s["cv"] == pytest.approx(np.std([1, 2, 3]) / 2)


def _square(x):
    return x * x


def test_tasks_run_costliest_first_and_progress_is_a_line_per_task_off_a_terminal():
    # (the same tasks on dask workers: tests/test_sweep_dask.py)
    tasks = [engine.Task(i, _square, (i,), cost=i, label=f"t{i}") for i in range(6)]
    buf = io.StringIO()
    bar = paper.Progress(len(tasks), "t", stream=buf)
    with engine.open_pool("serial") as pool:
        assert pool.workers == 1
        assert engine.run_tasks(pool, tasks, bar) == {i: i * i for i in range(6)}
    bar.close()
    lines = buf.getvalue().splitlines()
    assert bar.done == 6 and len(lines) == 6 and "\r" not in buf.getvalue()
    for k, line in enumerate(lines, 1):
        assert re.match(rf"t: {k}/6 tasks at \d+ s: t\d \(\d+\.\d s\)$", line), line
    assert [line.split(": ")[2].split(" (")[0] for line in lines] == [f"t{i}" for i in range(5, -1, -1)]
    quiet = io.StringIO()
    bar = paper.Progress(len(tasks), "t", stream=quiet, enabled=False)
    with engine.open_pool("serial") as pool:
        engine.run_tasks(pool, tasks, bar)
    assert quiet.getvalue() == ""
    shown = io.StringIO()
    bar = paper.Progress(2, "t", stream=shown, enabled=True)
    with engine.open_pool("serial") as pool:
        assert engine.run_tasks(pool, tasks[:2], bar) == {0: 0, 1: 1}
    assert "2/2 tasks" in shown.getvalue()


def test_a_task_that_raises_stops_the_experiment_with_its_error():
    tasks = [engine.Task(i, divmod, (1, i), cost=-i) for i in range(3)]
    with engine.open_pool("serial") as pool:
        with pytest.raises(ZeroDivisionError):
            engine.run_tasks(pool, tasks)
        outs = list(pool.run(tasks))
    assert [o.ok for o in outs] == [False, True, True] and outs[2].value == (0, 1)


@pytest.mark.parametrize("text, kind, workers", [
    ("serial", "serial", None), ("local:3", "local", 3), ("tcp://10.0.0.1:8786", "tcp", None)])
def test_scheduler_texts(text, kind, workers):
    s = engine.parse_scheduler(text)
    assert (s.kind, s.workers, str(s)) == (kind, workers, text)
    assert engine.parse_scheduler("local").workers == engine.default_workers()
