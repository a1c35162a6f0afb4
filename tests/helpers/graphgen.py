"""Random connected graphs of bounded degree, for property tests and benches."""
from __future__ import annotations

import random


def random_connected(n: int, max_degree: int, extra_edges: int, rng: random.Random) -> list[list[int]]:
    """A random spanning tree with degree <= max_degree, plus up to
    `extra_edges` random edges that keep the degree bound."""
    adj: list[set[int]] = [set() for _ in range(n)]
    for v in range(1, n):
        choices = [u for u in range(v) if len(adj[u]) < max_degree]
        u = rng.choice(choices)  # never empty: a tree always has a leaf
        adj[u].add(v)
        adj[v].add(u)
    for _ in range(extra_edges):
        u, w = rng.randrange(n), rng.randrange(n)
        if u != w and w not in adj[u] and len(adj[u]) < max_degree and len(adj[w]) < max_degree:
            adj[u].add(w)
            adj[w].add(u)
    return [sorted(a) for a in adj]
