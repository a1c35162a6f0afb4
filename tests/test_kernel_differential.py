"""Differential property test: the C kernel against the pure-Python reference.

Random connected graphs of maximum degree 3 and 4, random starts, 1-5
robots, every exact policy (and the rotor-router, which is deterministic):
identical trajectories and identical metrics.
"""
import random

from hypothesis import given, settings, strategies as st

import reference
from helpers.graphgen import random_connected
from tripatrol.graph import Graph
from tripatrol.policies import EXACT_POLICIES
from tripatrol.sim import run_graph


@st.composite
def cases(draw):
    n = draw(st.integers(1, 24))
    max_degree = draw(st.sampled_from([3, 4]))
    extra = draw(st.integers(0, 2 * n))
    adj = random_connected(n, max_degree, extra, random.Random(draw(st.integers(0, 2**32))))
    robots = draw(st.integers(1, 5))
    starts = draw(st.lists(st.integers(0, n - 1), min_size=robots, max_size=robots))
    steps = draw(st.integers(0, 150))
    a = draw(st.integers(0, steps))
    b = draw(st.integers(a, steps))
    policy = draw(st.sampled_from(EXACT_POLICIES + ("rotor",)))
    return adj, policy, starts, steps, (a, b)


@settings(max_examples=500)
@given(cases())
def test_kernel_equals_reference(case):
    adj, policy, starts, steps, window = case
    ref = reference.run(adj, policy, starts, steps, window)
    res = run_graph(Graph.from_adjacency(adj), policy, starts, steps, window, trace=True)
    assert res.trace.tolist() == ref["positions"]
    assert res.max_refresh == ref["max_refresh"]
    assert res.refresh_count == ref["refresh_count"]
    if ref["mean_refresh"] is None:
        assert res.mean_refresh is None
    else:
        assert abs(res.mean_refresh - ref["mean_refresh"]) < 1e-9
    assert res.per_vertex_max_refresh.tolist() == ref["per_vertex_max_refresh"]
    assert res.visits.tolist() == ref["visits"]
    assert res.lower_bound == ref["lower_bound"]
