"""The offline yardstick: a good closed walk through every triangle, and
that walk shared by r robots.

A robot with the whole map and unlimited computation would patrol a
shortest closed walk visiting every triangle (a TSP tour of the dual graph
under its shortest-path metric; a Hamiltonian cycle when one exists, length
n).  We compute a good one offline: networkx's Christofides tour of the
metric closure, then iterated local search (2-opt and Or-opt moves,
double-bridge kicks, deterministic for a seed).  The walk has length L
moves.  r robots placed evenly along it (robot k at offset floor(k L / r))
and all stepping forward give each triangle a maximum refresh time we
compute exactly from the walk (about ceil(L / r)): a real schedule to
compare the local policies with, not only n / r.

Lower bound on L: n plus the number of triangles next to a dead end (a
triangle with one neighbour is entered and left through that neighbour,
which is therefore visited at least twice).
"""
from __future__ import annotations

import numpy as np

from ..env import mesh


def metric(graph) -> np.ndarray:
    """All-pairs hop distances of the dual graph (BFS from every vertex)."""
    nb = mesh.padded_neighbours(graph)
    return np.stack([mesh.bfs_levels(nb, s) for s in range(graph.n)]).astype(np.int64)


def tour_length(D: np.ndarray, t: np.ndarray) -> int:
    return int(D[t, np.roll(t, -1)].sum())


BIG = np.int64(1) << 40


def two_opt(D: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Best-improvement 2-opt (reverse t[i+1..j]) until no move shortens the tour."""
    n = len(t)
    if n < 4:
        return t
    ii, jj = np.triu_indices(n, 2)
    ok = ~((ii == 0) & (jj == n - 1))
    ii, jj = ii[ok], jj[ok]
    while True:
        nx_ = np.roll(t, -1)
        delta = D[t[ii], t[jj]] + D[nx_[ii], nx_[jj]] - D[t[ii], nx_[ii]] - D[t[jj], nx_[jj]]
        k = int(np.argmin(delta))
        if delta[k] >= 0:
            return t
        i, j = int(ii[k]), int(jj[k])
        t[i + 1:j + 1] = t[i + 1:j + 1][::-1].copy()


def or_opt(D: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Best-improvement Or-opt: move 1-3 consecutive stops between two others
    (either way round) until no such move shortens the tour."""
    n = len(t)
    idx = np.arange(n)
    while True:
        best = (0, None)
        for seg in (1, 2, 3):
            if n < seg + 3:
                break
            s0, s1 = t, np.roll(t, -(seg - 1))  # segment t[i..i+seg-1]
            p, q = np.roll(t, 1), np.roll(t, -seg)
            gain = D[p, s0] + D[s1, q] - D[p, q]  # per i
            x, y = t, np.roll(t, -1)  # edge (x, x+1)
            fwd = D[x[None, :], s0[:, None]] + D[s1[:, None], y[None, :]] - D[x, y][None, :]
            bwd = D[x[None, :], s1[:, None]] + D[s0[:, None], y[None, :]] - D[x, y][None, :]
            # the edges from i-1 to i+seg-1 touch the segment
            rel = (idx[None, :] - idx[:, None]) % n
            bad = (rel >= n - 1) | (rel <= seg - 1)
            cost = np.minimum(np.where(bad, BIG, fwd), np.where(bad, BIG, bwd))
            imp = gain[:, None] - cost
            k = int(np.argmax(imp))
            if imp.flat[k] > best[0]:
                i, xpos = divmod(k, n)
                rev = bwd[i, xpos] < fwd[i, xpos]
                best = (int(imp.flat[k]), (i, xpos, seg, rev))
        if best[1] is None:
            return t
        i, xpos, seg, rev = best[1]
        r = np.roll(t, -i)
        segv, rest = r[:seg], r[seg:]
        xr = (xpos - i) % n - seg
        if rev:
            segv = segv[::-1]
        t = np.concatenate([rest[:xr + 1], segv, rest[xr + 1:]])


def _local(D, t):
    while True:
        before = tour_length(D, t)
        t = or_opt(D, two_opt(D, t))
        if tour_length(D, t) >= before:
            return t


def best_tour(graph, kicks: int = 200, seed: int = 0) -> dict:
    """A good closed walk through every vertex: {order, walk, length, ...}."""
    import networkx as nx
    from networkx.algorithms import approximation as ap

    n = graph.n
    D = metric(graph)
    if n <= 2:
        order = np.arange(n)
    else:
        K = nx.Graph()
        iu, ju = np.triu_indices(n, 1)
        K.add_weighted_edges_from(zip(iu.tolist(), ju.tolist(), D[iu, ju].tolist()))
        order = np.asarray(ap.christofides(K)[:-1], dtype=np.int64)
    start_len = tour_length(D, order) if n > 2 else 2 * (n - 1)
    t = _local(D, order.copy()) if n > 3 else order
    best, best_len = t.copy(), tour_length(D, t)
    rng = np.random.default_rng(seed)
    for _ in range(kicks if n > 7 else 0):
        a, b, c = sorted(rng.choice(np.arange(1, n), 3, replace=False))
        cand = np.concatenate([best[:a], best[b:c], best[a:b], best[c:]])  # double bridge
        cand = _local(D, cand)
        cl = tour_length(D, cand)
        if cl <= best_len:
            best, best_len = cand, cl
    walk = expand(graph, best)
    deg = np.diff(graph.offsets)
    leaves = np.flatnonzero(deg == 1)
    nbr_of_leaves = {int(graph.arcs[graph.offsets[v], 0]) for v in leaves}
    return {"order": best.tolist(), "walk": walk.tolist(), "length": int(len(walk)),
            "christofides": int(start_len), "lower_bound": int(n + len(nbr_of_leaves)) if n > 2 else int(n),
            "leaves": int(len(leaves)), "n": int(n), "kicks": int(kicks), "seed": int(seed),
            "hamiltonian": bool(len(walk) == n)}


def expand(graph, order) -> np.ndarray:
    """The closed walk in the dual graph: shortest paths between consecutive stops
    (the walk's last step returns to its first vertex)."""
    nb = mesh.padded_neighbours(graph)
    out = []
    order = list(order)
    for u, w in zip(order, order[1:] + order[:1]):
        # path u -> w by BFS levels from w
        lev = mesh.bfs_levels(nb, int(w))
        x = int(u)
        while x != w:
            x = int(min((y for y in nb[x] if y >= 0 and lev[y] == lev[x] - 1)))
            out.append(x)
    return np.asarray(out, dtype=np.int64)


def split_max_refresh(walk, n: int, r: int) -> int:
    """Exact maximum refresh time (moves) of r robots evenly spaced along the
    closed walk, all stepping forward once per move, in the steady state."""
    walk = np.asarray(walk, dtype=np.int64)
    L = len(walk)
    offs = (np.arange(r) * L) // r
    pos = np.arange(L)
    times = ((pos[None, :] - offs[:, None]) % L).ravel()  # when robot k is at walk position p
    verts = np.tile(walk, r)
    order = np.lexsort((times, verts))
    v, t = verts[order], times[order]
    gaps = np.diff(t)
    same = v[1:] == v[:-1]
    first = np.r_[True, ~same]
    last = np.r_[~same, True]
    wrap = t[first] + L - t[last]  # from the last visit of a period to the first of the next
    inner = gaps[same].max() if same.any() else 0
    seen = np.unique(v)
    if len(seen) < n:
        raise ValueError("the walk misses a vertex")
    return int(max(inner, wrap.max()))
