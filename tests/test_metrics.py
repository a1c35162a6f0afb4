"""tripatrol.metrics (offline, from a visit log, used by the emulator)
against the kernel's online statistics: the same definitions, two codes."""
import random

import numpy as np
from hypothesis import given, settings, strategies as st

from helpers.graphgen import random_connected
from tripatrol.graph import Graph
from tripatrol.metrics import idleness_series, refresh
from tripatrol.policies import POLICIES
from tripatrol.sim import run_graph
from tripatrol.sim.kernel import spread_starts


@settings(max_examples=200)
@given(st.integers(1, 30), st.integers(0, 2**32), st.integers(1, 4), st.integers(0, 300),
       st.sampled_from(POLICIES), st.data())
def test_offline_metrics_equal_the_kernels(n, seed, robots, steps, policy, data):
    g = Graph.from_adjacency(random_connected(n, 3, n, random.Random(seed)))
    a = data.draw(st.integers(0, steps))
    b = data.draw(st.integers(a, steps))
    # (spread_starts by hand: more robots than vertices stack, which
    # run_graph's robots= refuses)
    res = run_graph(g, policy, starts=spread_starts(n, robots), steps=steps, window=(a, b), trace=True,
                    sample_every=7, seed=seed)
    # a visit is the start or a move (a robot on an isolated vertex stays put)
    moved = np.ones_like(res.trace, dtype=bool)
    moved[1:] = res.trace[1:] != res.trace[:-1]
    t = np.repeat(np.arange(steps + 1), robots)[moved.ravel()]
    v = res.trace.ravel()[moved.ravel()]
    off = refresh(t, v, n, a, b)
    assert off.max_refresh == res.max_refresh
    assert off.refresh_count == res.refresh_count
    assert off.per_vertex.tolist() == res.per_vertex_max_refresh.tolist()
    assert (off.mean_refresh is None) == (res.mean_refresh is None)
    if off.mean_refresh is not None:
        assert abs(off.mean_refresh - res.mean_refresh) < 1e-9
    samples = np.arange(7, steps + 1, 7)
    assert idleness_series(t, v, n, samples).tolist() == res.idleness.tolist()


def test_among_restricts_to_living_vertices():
    # vertex 2 is never visited; leaving it out removes its b + 1 score
    t = np.array([0, 3, 5, 0, 4])
    v = np.array([0, 0, 0, 1, 1])
    assert refresh(t, v, 3, 0, 10).max_refresh == 11
    r = refresh(t, v, 3, 0, 10, among=np.array([True, True, False]))
    assert r.max_refresh == 6 and r.per_vertex.tolist() == [5, 6, 0]
