"""The kernel's library API beyond the exact contract: random walk, windows,
idleness series, streaming, start placement and argument checks."""
import numpy as np
import pytest

import reference
from helpers.graphgen import random_connected
from spec_examples import CYCLE6_CHORD
from tripatrol.errors import TripatrolError
from tripatrol.graph import Graph, grid_dual
from tripatrol.sim import kernel as kernel_mod, run_graph, spread_starts

GRID = grid_dual(6, 5)


def test_random_walk_is_reproducible_from_its_seed():
    a = run_graph(GRID, "random", robots=3, steps=500, seed=7, trace=True)
    b = run_graph(GRID, "random", robots=3, steps=500, seed=7, trace=True)
    c = run_graph(GRID, "random", robots=3, steps=500, seed=8, trace=True)
    assert np.array_equal(a.trace, b.trace)
    assert not np.array_equal(a.trace, c.trace)


def test_random_walk_moves_along_edges_and_uses_every_neighbour():
    res = run_graph(GRID, "random", starts=[0], steps=5000, seed=1, trace=True)
    moves = set()
    for u, w in zip(res.trace[:-1, 0], res.trace[1:, 0]):
        assert w in GRID.neighbours(int(u))
        moves.add((int(u), int(w)))
    # after 5000 steps on 30 vertices every arc has been taken
    assert len(moves) == 2 * GRID.m


def test_window_end_before_the_run_end_measures_only_up_to_b():
    g = Graph.from_adjacency(CYCLE6_CHORD)
    long = run_graph(g, "lfv-e", [0, 3], 100, window=(10, 40), trace=True)
    short = run_graph(g, "lfv-e", [0, 3], 40, window=(10, 40), trace=True)
    assert long.max_refresh == short.max_refresh
    assert long.mean_refresh == short.mean_refresh
    assert np.array_equal(long.per_vertex_max_refresh, short.per_vertex_max_refresh)
    assert np.array_equal(long.trace[:41], short.trace)
    ref = reference.run(CYCLE6_CHORD, "lfv-e", [0, 3], 100, (10, 40))
    assert long.max_refresh == ref["max_refresh"]


def test_unvisited_vertex_scores_b_plus_one():
    # a path 0-1-2-3-4-5 with one robot at 0: after 2 steps 3, 4, 5 are unvisited
    path = [[1], [0, 2], [1, 3], [2, 4], [3, 5], [4]]
    res = run_graph(Graph.from_adjacency(path), "lrv-v", [0], 2)
    assert res.per_vertex_max_refresh.tolist() == [2, 1, 0, 3, 3, 3]
    assert res.max_refresh == 3


def test_idleness_series_is_the_worst_current_idleness():
    adj = random_connected(20, 3, 10, __import__("random").Random(3))
    res = run_graph(Graph.from_adjacency(adj), "lrv-e", [0, 5], 300, sample_every=7, trace=True)
    assert res.idleness is not None and len(res.idleness) == 300 // 7
    last = np.full(20, -1)
    expected = []
    for t, row in enumerate(res.trace.tolist()):
        for v in row:
            last[v] = t
        if t > 0 and t % 7 == 0:
            expected.append(int(t - last.min()))
    assert res.idleness.tolist() == expected


def test_streamed_positions_equal_the_kept_trace(monkeypatch):
    monkeypatch.setattr(kernel_mod, "TRACE_CHUNK", 17)  # force many chunks
    chunks = []
    res = run_graph(GRID, "rotor", robots=4, steps=100, window=(30, 60), trace=True,
                    on_positions=lambda t0, rows: chunks.append((t0, rows.copy())))
    assert chunks[0][0] == 0 and chunks[1][0] == 1
    streamed = np.concatenate([rows for _, rows in chunks])
    assert np.array_equal(streamed, res.trace)
    plain = run_graph(GRID, "rotor", robots=4, steps=100, window=(30, 60))
    assert plain.max_refresh == res.max_refresh


def test_spread_starts_rule():
    assert spread_starts(111, 3) == [0, 37, 74]
    assert spread_starts(5, 5) == [0, 1, 2, 3, 4]
    assert spread_starts(2, 4) == [0, 0, 1, 1]
    res = run_graph(GRID, "lfv-e", robots=3, steps=10)
    assert res.starts == spread_starts(GRID.n, 3)


def test_isolated_vertex_robot_stays():
    g = Graph.from_adjacency([[]])
    res = run_graph(g, "lrv-v", [0], 10, trace=True)
    assert res.trace[:, 0].tolist() == [0] * 11
    assert res.max_refresh == 10 and res.visits.tolist() == [1]


def test_counters_and_lower_bound():
    res = run_graph(GRID, "lfv-e", robots=4, steps=1000)
    assert res.visits.sum() == 4 * 1001  # one visit per robot per step, plus the starts
    assert res.edge_uses.sum() == 4 * 1000
    assert res.lower_bound == -(-GRID.n // 4)
    assert res.ratio == res.max_refresh / res.lower_bound


@pytest.mark.parametrize("kwargs,message", [
    (dict(policy="lrv", starts=[0], steps=5), "unknown policy 'lrv'"),
    (dict(policy="lrv-v", starts=[99], steps=5), "start vertex 99 is out of range"),
    (dict(policy="lrv-v", starts=[0], steps=-1), "must not be negative"),
    (dict(policy="lrv-v", starts=[0], steps=5, window=(2, 9)), "window (2, 9] is outside the run"),
    (dict(policy="lrv-v", starts=[0], steps=5, window=(4, 3)), "outside the run"),
    (dict(policy="lrv-v", starts=[], steps=5), "at least one robot"),
    (dict(policy="lrv-v", robots=0, steps=5), "at least 1"),
    (dict(policy="lrv-v", starts=[0], steps=5, sample_every=0), "sampling interval"),
])
def test_bad_arguments_are_named(kwargs, message):
    with pytest.raises(TripatrolError) as e:
        run_graph(GRID, **kwargs)
    assert message in str(e.value)
