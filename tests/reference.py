"""A small pure-Python reference of the patrol semantics (docs/SEMANTICS.md).

Written straight from the spec, for clarity rather than speed, and on
purpose in a different style from the C kernel: it keeps the full list of
visit times and computes the metrics afterwards, so the kernel's online
statistics are checked against an offline definition.
"""
from __future__ import annotations

import math


def simulate(adjacency, policy, starts, steps):
    """Positions of every robot for t = 0..steps, plus the final counters.

    Returns (positions, visit_times, visits, edge_uses) where positions[t]
    is the list of robot positions at t and visit_times[v] the sorted
    distinct visit times of v.
    """
    n = len(adjacency)
    nbrs = [sorted(a) for a in adjacency]
    last_visit = [-1] * n
    visits = [0] * n
    last_use = {}
    uses = {}
    rotor = [0] * n
    visit_times = [[] for _ in range(n)]

    def edge(u, w):
        return (u, w) if u < w else (w, u)

    pos = list(starts)
    for s in pos:
        last_visit[s] = 0
        visits[s] += 1
    for s in sorted(set(pos)):
        visit_times[s].append(0)
    positions = [list(pos)]

    for t in range(1, steps + 1):
        for i in range(len(pos)):
            u = pos[i]
            if not nbrs[u]:
                continue
            if policy == "rotor":
                w = nbrs[u][rotor[u]]
                rotor[u] = (rotor[u] + 1) % len(nbrs[u])
            else:
                def key(w, u=u):  # (used at once, by min below)
                    e = edge(u, w)
                    if policy == "lrv-v":
                        return last_visit[w]
                    if policy == "lfv-v":
                        return visits[w]
                    if policy == "lrv-e":
                        return last_use.get(e, -1)
                    if policy == "lfv-e":
                        return uses.get(e, 0)
                    raise ValueError(policy)
                # min() keeps the first of equal keys: the smallest id
                w = min(nbrs[u], key=key)
            e = edge(u, w)
            pos[i] = w
            last_visit[w] = t
            visits[w] += 1
            last_use[e] = t
            uses[e] = uses.get(e, 0) + 1
            if visit_times[w][-1:] != [t]:
                visit_times[w].append(t)
        positions.append(list(pos))
    return positions, visit_times, visits, uses


def metrics(visit_times, a, b):
    """max refresh, mean refresh (None without gaps), gap count and the
    per-vertex max refresh over the window (a, b], by the spec's words."""
    per_vertex = []
    gaps = []
    for times in visit_times:
        worst = 0
        for prev, nxt in zip(times, times[1:]):
            if a < nxt <= b:
                gaps.append(nxt - prev)
                worst = max(worst, nxt - prev)
        before_b = [t for t in times if t <= b]
        last = before_b[-1] if before_b else -1
        per_vertex.append(max(worst, b - last))
    mean = sum(gaps) / len(gaps) if gaps else None
    return max(per_vertex), mean, len(gaps), per_vertex


def run(adjacency, policy, starts, steps, window=None):
    """Everything the kernel reports, from the reference."""
    a, b = window if window is not None else (0, steps)
    positions, visit_times, visits, uses = simulate(adjacency, policy, starts, steps)
    mx, mean, count, per_vertex = metrics(visit_times, a, b)
    return {
        "positions": positions,
        "max_refresh": mx,
        "mean_refresh": mean,
        "refresh_count": count,
        "per_vertex_max_refresh": per_vertex,
        "visits": visits,
        "lower_bound": math.ceil(len(adjacency) / len(starts)),
    }
