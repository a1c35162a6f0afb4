"""Triangulation arithmetic: spatial order, dual graph, shape, diameter.

All of it is vectorised with numpy, so that a mesh of 100,000 triangles is
handled in well under a second.

Conventions (shared by every module of ``tripatrol.env``):

- ``points``: float64 array (P, 2), the mapping robots' positions;
- ``triangles``: int array (n, 3) of robot indices, counter-clockwise;
- side j of triangle t is the side *opposite* its corner j, i.e. the side
  (triangles[t, (j+1) % 3], triangles[t, (j+2) % 3]);
- ``nbr``: int array (n, 3); ``nbr[t, j]`` is the triangle across side j,
  or -1 when side j lies on the boundary (outline or a hole).
"""
from __future__ import annotations

import numpy as np

from ..errors import TripatrolError
from ..graph import Graph

HILBERT_BITS = 16


# The Hilbert curve as a machine of 4 states (how the current sub-square is
# turned: as is, transposed, anti-transposed, turned half round) reading one
# quadrant (x bit, y bit) per level.  Reading HILBERT_STEP levels at once
# through a table keeps the numpy work per point to a few operations.
HILBERT_STEP = 4


def _hilbert_tables(k: int) -> tuple[np.ndarray, np.ndarray]:
    """(digits, next state) for k levels at once, indexed by
    state << 2k | x bits << k | y bits."""
    turns = [lambda a, b: (a, b), lambda a, b: (b, a), lambda a, b: (1 - b, 1 - a), lambda a, b: (1 - a, 1 - b)]

    def compose(f: int, g: int) -> int:
        return next(h for h in range(4) if all(turns[h](a, b) == turns[f](*turns[g](a, b))
                                               for a in (0, 1) for b in (0, 1)))
    digit, step = [0] * 16, [0] * 16
    for st in range(4):
        for quad in range(4):
            rx, ry = turns[st](quad >> 1, quad & 1)
            digit[st * 4 + quad] = (3 * rx) ^ ry
            # the lower quadrants turn: mirrored and transposed (x set) or transposed
            step[st * 4 + quad] = compose((2 if rx else 1) if not ry else 0, st)
    D = np.zeros(4 << 2 * k, dtype=np.int64)
    N = np.zeros(4 << 2 * k, dtype=np.int64)
    for st in range(4):
        for xs in range(1 << k):
            for ys in range(1 << k):
                s, d = st, 0
                for i in range(k - 1, -1, -1):
                    q = s * 4 + (((xs >> i) & 1) << 1) + ((ys >> i) & 1)
                    d, s = (d << 2) | digit[q], step[q]
                D[(st << 2 * k) | (xs << k) | ys], N[(st << 2 * k) | (xs << k) | ys] = d, s
    return D, N


_HILBERT = _hilbert_tables(HILBERT_STEP)


def hilbert_index(xy: np.ndarray, bits: int = HILBERT_BITS) -> np.ndarray:
    """Index of each point along a Hilbert curve over the points' bounding
    square (one scale for both axes, so a long strip stays a strip)."""
    xy = np.asarray(xy, dtype=np.float64)
    if len(xy) == 0:
        return np.zeros(0, dtype=np.int64)
    if bits % HILBERT_STEP:
        raise ValueError(f"bits must be a multiple of {HILBERT_STEP}")
    lo = xy.min(axis=0)
    span = float((xy.max(axis=0) - lo).max())
    side = (1 << bits) - 1
    if span <= 0:
        q = np.zeros_like(xy, dtype=np.int64)
    else:
        q = np.clip(np.floor((xy - lo) / span * side + 0.5), 0, side).astype(np.int64)
    x, y = q[:, 0], q[:, 1]
    digits, nxt = _HILBERT
    k, mask = HILBERT_STEP, (1 << HILBERT_STEP) - 1
    d = np.zeros(len(xy), dtype=np.int64)
    state = np.zeros(len(xy), dtype=np.int64)
    for i in range(bits - k, -1, -k):
        idx = (state << 2 * k) | (((x >> i) & mask) << k) | ((y >> i) & mask)
        d = (d << 2 * k) | digits[idx]
        state = nxt[idx]
    return d


def spatial_order(xy: np.ndarray) -> np.ndarray:
    """A deterministic, spatially coherent order of points: along the
    Hilbert curve, ties by x, then y, then the input index."""
    xy = np.asarray(xy, dtype=np.float64)
    h = hilbert_index(xy)
    return np.lexsort((np.arange(len(xy)), xy[:, 1], xy[:, 0], h))


def orient_ccw(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """The triangles with every corner list turned counter-clockwise."""
    tri = np.array(triangles, dtype=np.int64, copy=True)
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    cw = cross < 0
    tri[cw, 1], tri[cw, 2] = tri[cw, 2].copy(), tri[cw, 1].copy()
    return tri


def signed_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    a, b, c = points[triangles[:, 0]], points[triangles[:, 1]], points[triangles[:, 2]]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def renumber(points: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop unused points, then number points and triangles in spatial order
    (triangles by centroid) and turn every triangle counter-clockwise, each
    starting from its smallest robot index.  Deterministic for given input."""
    points = np.asarray(points, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    used = np.unique(triangles)
    remap = np.full(len(points), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    points, triangles = points[used], remap[triangles]
    porder = spatial_order(points)
    rank = np.empty(len(points), dtype=np.int64)
    rank[porder] = np.arange(len(points))
    points, triangles = points[porder], rank[triangles]
    triangles = orient_ccw(points, triangles)
    # rotate each corner list to start from its smallest index (keeps CCW)
    shift = np.argmin(triangles, axis=1)
    idx = (shift[:, None] + np.arange(3)[None, :]) % 3
    triangles = np.take_along_axis(triangles, idx, axis=1)
    torder = spatial_order(points[triangles].mean(axis=1))
    return points, triangles[torder]


def side_keys(triangles: np.ndarray, n_points: int) -> np.ndarray:
    """(n, 3) int64 key of each side j (opposite corner j): min * P + max."""
    t = np.asarray(triangles, dtype=np.int64)
    a = t[:, [1, 2, 0]]
    b = t[:, [2, 0, 1]]
    return np.minimum(a, b) * n_points + np.maximum(a, b)


def neighbours(triangles: np.ndarray, n_points: int) -> np.ndarray:
    """``nbr[t, j]``: the triangle across side j of t, -1 on the boundary.
    Raises TripatrolError if a side is shared by more than two triangles."""
    n = len(triangles)
    keys = side_keys(triangles, n_points).ravel()
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    nbr = np.full(3 * n, -1, dtype=np.int64)
    if len(sk) > 2:
        triple = sk[2:] == sk[:-2]
        if triple.any():
            i = int(order[np.flatnonzero(triple)[0]])
            raise TripatrolError(f"triangle {i // 3}: a side is shared by more than two triangles")
    same = np.flatnonzero(sk[1:] == sk[:-1])
    a, b = order[same], order[same + 1]
    nbr[a] = b // 3
    nbr[b] = a // 3
    nbr = nbr.reshape(n, 3)
    return nbr


def graph_from_nbr(nbr: np.ndarray, name: str = "", meta: dict | None = None) -> Graph:
    """The dual Graph (CSR, as Graph.from_adjacency would lay it out) from a
    padded neighbour array (-1 = no neighbour), built without Python loops."""
    nbr = np.asarray(nbr, dtype=np.int64)
    n = len(nbr)
    src = np.repeat(np.arange(n, dtype=np.int64), nbr.shape[1]) if n else np.zeros(0, np.int64)
    dst = nbr.ravel()
    keep = dst >= 0
    src, dst = src[keep], dst[keep]
    order = np.lexsort((dst, src))
    src, dst = src[order], dst[order]
    if len(src) > 1 and np.any((src[1:] == src[:-1]) & (dst[1:] == dst[:-1])):
        i = int(np.flatnonzero((src[1:] == src[:-1]) & (dst[1:] == dst[:-1]))[0])
        raise TripatrolError(f"triangles {int(src[i])} and {int(dst[i])} share more than one side")
    if np.any(src == dst):
        raise TripatrolError(f"triangle {int(src[src == dst][0])} is its own neighbour")
    deg = np.bincount(src, minlength=n)
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(deg, out=offsets[1:])
    fwd = src < dst
    edge = np.empty(len(src), dtype=np.int64)
    edge[fwd] = np.arange(int(fwd.sum()))
    kf = src[fwd] * n + dst[fwd]
    kb = dst[~fwd] * n + src[~fwd]
    pos = np.searchsorted(kf, kb)
    if len(kb) and (np.any(pos >= len(kf)) or np.any(kf[np.minimum(pos, len(kf) - 1)] != kb)):
        raise TripatrolError("asymmetric neighbour table")
    edge[~fwd] = edge[fwd][pos]
    arcs = np.ascontiguousarray(np.stack([dst, edge], axis=1), dtype=np.int32)
    return Graph(offsets=offsets.astype(np.int32), arcs=arcs, name=name, meta=meta or {})


def padded_neighbours(graph: Graph) -> np.ndarray:
    """(n, max degree) neighbour table of a Graph, -1 padded."""
    deg = graph.degrees
    width = max(int(deg.max()) if graph.n else 0, 1)
    out = np.full((graph.n, width), -1, dtype=np.int64)
    rows = np.repeat(np.arange(graph.n), deg)
    cols = np.arange(len(rows)) - np.repeat(graph.offsets[:-1].astype(np.int64), deg)
    out[rows, cols] = graph.arcs[:, 0]
    return out


def angles_deg(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(n, 3) interior angle at each corner, in degrees."""
    p = points[triangles]  # n, 3, 2
    out = np.empty(triangles.shape, dtype=np.float64)
    for j in range(3):
        u = p[:, (j + 1) % 3] - p[:, j]
        v = p[:, (j + 2) % 3] - p[:, j]
        cross = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
        dot = (u * v).sum(axis=1)
        out[:, j] = np.degrees(np.arctan2(cross, dot))
    return out


def side_lengths(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(n, 3) length of side j (opposite corner j)."""
    p = points[triangles]
    return np.stack([np.hypot(*(p[:, (j + 2) % 3] - p[:, (j + 1) % 3]).T) for j in range(3)], axis=1)


def primal_edges(triangles: np.ndarray, n_points: int) -> np.ndarray:
    """Sorted unique keys (min * P + max) of the triangulation's sides."""
    return np.unique(side_keys(triangles, n_points).ravel())


# --- distances in the dual ---------------------------------------------------

def bfs_levels(nb: np.ndarray, source: int) -> np.ndarray:
    """Hop distance from `source` over a padded neighbour table (-1 unreached)."""
    n = len(nb)
    dist = np.full(n, -1, dtype=np.int64)
    dist[source] = 0
    frontier = np.array([source], dtype=np.int64)
    level = 0
    while len(frontier):
        level += 1
        cand = nb[frontier].ravel()
        cand = cand[cand >= 0]
        cand = cand[dist[cand] < 0]
        if not len(cand):
            break
        cand = np.unique(cand)
        dist[cand] = level
        frontier = cand
    return dist


def diameter(nb: np.ndarray) -> int:
    """Exact diameter of a connected graph given by a padded neighbour table
    (-1 if it is disconnected).  Small graphs: Floyd-Warshall on a matrix;
    large ones: iFUB (Crescenzi et al.), a few BFS on meshes."""
    n = len(nb)
    if n <= 1:
        return 0
    if n <= 96:
        big = n + 1
        d = np.full((n, n), big, dtype=np.int64)
        np.fill_diagonal(d, 0)
        rows = np.repeat(np.arange(n), nb.shape[1])
        cols = nb.ravel()
        ok = cols >= 0
        d[rows[ok], cols[ok]] = 1
        for k in range(n):
            np.minimum(d, d[:, k:k + 1] + d[k:k + 1, :], out=d)
        worst = int(d.max())
        return -1 if worst >= big else worst
    # iFUB: start from the middle of a double sweep
    d0 = bfs_levels(nb, 0)
    if (d0 < 0).any():
        return -1
    a = int(np.argmax(d0))
    da = bfs_levels(nb, a)
    b = int(np.argmax(da))
    db = bfs_levels(nb, b)
    half = int(da[b]) // 2
    mid = np.flatnonzero((da == half) & (db == int(da[b]) - half))
    u = int(mid[0]) if len(mid) else a
    du = bfs_levels(nb, u)
    lower = max(int(da[b]), int(du.max()))
    ecc_u = int(du.max())
    order = np.argsort(-du, kind="stable")
    i = 0
    for level in range(ecc_u, 0, -1):
        if lower >= 2 * level:
            return lower
        while i < len(order) and du[order[i]] == level:
            lower = max(lower, int(bfs_levels(nb, int(order[i])).max()))
            i += 1
        if lower >= 2 * (level - 1):
            return lower
    return lower
