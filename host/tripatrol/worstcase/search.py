"""A search for bad instances: duals of triangulations that make a policy
patrol slowly.

Score of an instance (a triangulation and a start triangle): run the
policy from the start to the first cover C, then on over (C, C + W] with
W = 8 n d (n triangles, d the dual diameter), and take the maximum refresh
time over that window (``patrol.refresh_after_cover``).  The search
maximises the score divided by n*d by default (``objective="nd"``; also
"n" or "raw"), the normalisation of the Vertex-Ant-Walk bound 2 n d.

``search(policy, N)`` looks at instances of exactly N triangles (the
normalised score favours the smallest instances, so a search over every
size up to N ends on a tiny one); ``exact=False`` searches every size from
2 to N and keeps the best of each (``searched["best_by_n"]``).

Two phases, deterministic for a given seed (the budget may cut them off;
what was searched is recorded):

1. exhaustive: every connected sub-triangulation (a set of triangles whose
   union is a region with holes, no two triangles meeting only at a robot)
   of a few small templates, by increasing size up to the triangle limit
   (exactly N: of that size only), every start; duals that come out
   identical (same numbered adjacency) are scored once;
2. local search from the best of phase 1 and from random sub-triangulations
   of larger templates: perturb a robot, flip a side, remove a triangle,
   glue a triangle onto the boundary, move the start (exactly N: a removal
   comes with a glue, so that the size stays N); a move is kept when it
   does not lower the objective, and the search restarts when stuck.

Every instance is a real triangulation with all angles >= 20 degrees.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
import shapely

from ..env import mesh
from ..env.model import Env, env_from_mesh
from ..env.region import Region
from ..errors import TripatrolError
from ..policies import policy_id
from .patrol import default_window, refresh_after_cover

MIN_ANGLE = 20.0
OBJECTIVES = ("nd", "n", "raw")


# --- templates -------------------------------------------------------------------

def kite_grid(a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
    """a x b unit squares, each cut by both diagonals (4 triangles)."""
    pts, index = [], {}

    def p(x, y):
        if (x, y) not in index:
            index[(x, y)] = len(pts)
            pts.append((x, y))
        return index[(x, y)]
    tris = []
    for i in range(a):
        for j in range(b):
            c = p(i + 0.5, j + 0.5)
            bl, br, tl, tr_ = p(i, j), p(i + 1, j), p(i, j + 1), p(i + 1, j + 1)
            tris += [(tl, bl, c), (bl, br, c), (tr_, tl, c), (br, tr_, c)]
    return np.asarray(pts, dtype=float), np.asarray(tris)


def diag_grid(a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
    """a x b unit squares, each cut by one diagonal."""
    pts = np.asarray([(x, y) for y in range(b + 1) for x in range(a + 1)], dtype=float)
    idx = lambda x, y: y * (a + 1) + x
    tris = []
    for i in range(a):
        for j in range(b):
            tris += [(idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)), (idx(i, j), idx(i + 1, j + 1), idx(i, j + 1))]
    return pts, np.asarray(tris)


def lattice(cols: int, rows: int) -> tuple[np.ndarray, np.ndarray]:
    """A parallelogram of the equilateral triangular lattice: 2*cols*rows triangles."""
    h = math.sqrt(3) / 2
    pts = np.asarray([(x + 0.5 * y, h * y) for y in range(rows + 1) for x in range(cols + 1)], dtype=float)
    idx = lambda x, y: y * (cols + 1) + x
    tris = []
    for x in range(cols):
        for y in range(rows):
            tris += [(idx(x, y), idx(x + 1, y), idx(x, y + 1)), (idx(x + 1, y), idx(x + 1, y + 1), idx(x, y + 1))]
    return pts, np.asarray(tris)


#: small templates, searched exhaustively (in this order)
SMALL_TEMPLATES = {"kite2x2": (kite_grid, (2, 2)), "kite3x1": (kite_grid, (3, 1)),
                   "lattice3x3": (lattice, (3, 3)), "diag3x2": (diag_grid, (3, 2))}
#: larger templates the local search draws random instances from
LARGE_TEMPLATES = {"kite4x3": (kite_grid, (4, 3)), "lattice5x4": (lattice, (5, 4)),
                   "kite6x1": (kite_grid, (6, 1)), "diag5x3": (diag_grid, (5, 3))}


# --- sub-triangulations ------------------------------------------------------------

def is_region(tris: np.ndarray, n_points: int) -> bool:
    """True if the triangles form a connected region in which every robot's
    triangles form one fan (no two parts meet only at a robot)."""
    if len(tris) == 0:
        return False
    nbr = mesh.neighbours(tris, n_points)
    # connected dual
    seen = np.zeros(len(tris), dtype=bool)
    seen[0] = True
    stack = [0]
    while stack:
        u = stack.pop()
        for w in nbr[u]:
            if w >= 0 and not seen[w]:
                seen[w] = True
                stack.append(int(w))
    if not seen.all():
        return False
    # one fan per robot: interior sides at v >= (triangles at v) - 1
    k = np.bincount(tris.ravel(), minlength=n_points)
    keys = mesh.side_keys(tris, n_points)
    inner = np.unique(keys[nbr >= 0])
    e = np.bincount(np.concatenate([inner // n_points, inner % n_points]), minlength=n_points)
    used = k > 0
    return bool(np.all(e[used] >= k[used] - 1))


def connected_subsets(tris: np.ndarray, n_points: int, max_size: int):
    """Yield (size, tuple of triangle indices) of every connected set of
    triangles that forms a region, by increasing size."""
    nbr = mesh.neighbours(tris, n_points)
    nb = [set(int(w) for w in row if w >= 0) for row in nbr]
    level = {frozenset([i]) for i in range(len(tris))}
    size = 1
    while level and size <= max_size:
        for s in sorted(level, key=lambda s: sorted(s)):
            idx = tuple(sorted(s))
            if size >= 2 and is_region(tris[list(idx)], n_points):
                yield size, idx
        if size == max_size:
            return
        nxt = set()
        for s in level:
            border = set().union(*(nb[i] for i in s)) - s
            for w in border:
                nxt.add(s | {w})
        level = nxt
        size += 1


# --- instances and their scores ------------------------------------------------------

@dataclass
class Instance:
    points: np.ndarray
    triangles: np.ndarray
    start: int  # a triangle index in the spatial numbering of `env()`
    origin: str = ""

    def env(self) -> Env:
        pts, tris = mesh.renumber(self.points, self.triangles)
        return env_from_mesh(pts, tris, renumber=False, min_angle=MIN_ANGLE)


@dataclass
class Scored:
    value: float
    max_refresh: int
    n: int
    d: int
    cover: int
    steps: int
    window: tuple[int, int]
    start: int
    instance: Instance


def _objective(max_refresh: int, n: int, d: int, objective: str) -> float:
    if objective == "raw":
        return float(max_refresh)
    if objective == "n":
        return max_refresh / n
    return max_refresh / (n * max(d, 1))


class Scorer:
    def __init__(self, policy: str, objective: str, robots: int = 1):
        self.policy = policy
        self.objective = objective
        self.robots = robots
        self.evals = 0
        self.cache: dict[tuple, Scored] = {}

    def score(self, inst: Instance, env: Env | None = None, start: int | None = None) -> Scored:
        env = env or inst.env()
        n = env.n
        start = inst.start if start is None else start
        start = min(max(int(start), 0), n - 1)
        key = (env.graph.offsets.tobytes(), env.graph.arcs.tobytes(), start)
        hit = self.cache.get(key)
        if hit is not None:
            return Scored(**{**hit.__dict__, "instance": Instance(inst.points, inst.triangles, start, inst.origin)})
        d = mesh.diameter(env.nbr)
        starts = [(start + (i * n) // self.robots) % n for i in range(self.robots)]
        s = refresh_after_cover(env.graph, self.policy, starts, default_window(n, d))
        self.evals += 1
        out = Scored(value=_objective(s.max_refresh, n, d, self.objective), max_refresh=s.max_refresh,
                     n=n, d=d, cover=s.cover, steps=s.steps, window=s.window, start=start,
                     instance=Instance(inst.points, inst.triangles, start, inst.origin))
        self.cache[key] = out
        return out


# --- local moves -----------------------------------------------------------------------

def _well_shaped(points, tris) -> bool:
    if (mesh.signed_areas(points, tris) <= 1e-12).any():
        return False
    return bool(mesh.angles_deg(points, tris).min() >= MIN_ANGLE - 1e-9)


def _no_overlap(points, tris) -> bool:
    polys = shapely.polygons(points[np.asarray(tris)])
    total = float(shapely.area(polys).sum())
    return abs(shapely.union_all(polys).area - total) <= 1e-9 * max(total, 1.0)


def _compact(points, tris):
    used = np.unique(tris)
    remap = np.full(len(points), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return points[used], remap[tris]


def move(inst: Instance, rng: np.random.Generator, max_triangles: int,
         exact: bool = False) -> Instance | None:
    """One random local change, or None if the drawn change is not valid.
    exact: keep the number of triangles (a removal is followed by a glue)."""
    out = _move_exact(inst, rng) if exact else _move(inst, rng, max_triangles)
    if out is not None and not out.origin.endswith(", changed by local moves"):
        out.origin = f"{out.origin}, changed by local moves"
    return out


def _move_exact(inst: Instance, rng: np.random.Generator) -> Instance | None:
    n = len(inst.triangles)
    kind = str(rng.choice(["perturb", "flip", "start", "swap"], p=[.3, .3, .1, .3]))
    if kind != "swap":
        return _move(inst, rng, n, kind=kind)
    less = _move(inst, rng, n, kind="remove")
    if less is None:
        return None
    for _ in range(8):
        more = _move(less, rng, n, kind=str(rng.choice(["glue", "fill"])))
        if more is not None and len(more.triangles) == n:
            return more
    return None


def _move(inst: Instance, rng: np.random.Generator, max_triangles: int,
          kind: str | None = None) -> Instance | None:
    pts, tris = inst.points, inst.triangles
    n_pts = len(pts)
    if kind is None:
        kind = rng.choice(["perturb", "flip", "remove", "glue", "fill", "start"], p=[.2, .2, .2, .15, .15, .1])
    n = len(tris)
    if kind == "start":
        return Instance(pts, tris, int(rng.integers(n)), inst.origin)
    if kind == "perturb":
        v = int(rng.integers(n_pts))
        step = 0.15 * float(mesh.side_lengths(pts, tris).mean())
        new = pts.copy()
        new[v] += rng.normal(0, step, 2)
        inc = np.flatnonzero((tris == v).any(axis=1))
        if not _well_shaped(new, tris[inc]) or not _no_overlap(new, tris):
            return None
        return Instance(new, tris, inst.start, inst.origin)
    nbr = mesh.neighbours(tris, n_pts)
    if kind == "flip":
        cand = np.argwhere(nbr >= 0)
        if not len(cand):
            return None
        t, j = (int(x) for x in cand[rng.integers(len(cand))])
        u = int(nbr[t, j])
        a = int(tris[t, j])  # opposite corner in t
        b, c = int(tris[t, (j + 1) % 3]), int(tris[t, (j + 2) % 3])
        ju = [k for k in range(3) if tris[u, k] not in (b, c)][0]
        dpt = int(tris[u, ju])
        # t = (a, b, c) CCW, u has side (c, b); flip b-c to a-d
        new_t = np.array([[a, b, dpt], [a, dpt, c]])
        if not _well_shaped(pts, new_t):
            return None
        keep = np.ones(n, dtype=bool)
        keep[[t, u]] = False
        new = np.concatenate([tris[keep], new_t])
        if mesh.neighbours(new, n_pts).shape[0] != n:
            return None
        return Instance(pts, new, inst.start, inst.origin)
    if kind == "remove":
        if n <= 2:
            return None
        cand = np.flatnonzero((nbr < 0).any(axis=1))
        t = int(cand[rng.integers(len(cand))])
        keep = np.ones(n, dtype=bool)
        keep[t] = False
        new = tris[keep]
        if not is_region(new, n_pts):
            return None
        p2, t2 = _compact(pts, new)
        return Instance(p2, t2, max(0, min(inst.start, len(t2) - 1)), inst.origin)
    if n >= max_triangles:
        return None
    if kind == "glue":
        cand = np.argwhere(nbr < 0)
        t, j = (int(x) for x in cand[rng.integers(len(cand))])
        b, c = pts[tris[t, (j + 1) % 3]], pts[tris[t, (j + 2) % 3]]
        mid, e = (b + c) / 2, c - b
        out = np.array([e[1], -e[0]])  # right of b->c: outside a CCW triangle
        apex = mid + out * (math.sqrt(3) / 2) * rng.uniform(0.8, 1.2) + e * rng.uniform(-0.15, 0.15)
        new_pts = np.vstack([pts, apex])
        new_t = np.array([[tris[t, (j + 2) % 3], tris[t, (j + 1) % 3], n_pts]])
        if not _well_shaped(new_pts, new_t):
            return None
        if np.min(np.hypot(*(pts - apex).T)) < 0.3 * float(np.hypot(*e)):
            return None
        new = np.concatenate([tris, new_t])
        if not _no_overlap(new_pts, new) or not is_region(new, n_pts + 1):
            return None
        return Instance(new_pts, new, inst.start, inst.origin)
    # fill: a triangle over two boundary sides that meet at a robot
    bsides = [(int(tris[t, (j + 1) % 3]), int(tris[t, (j + 2) % 3])) for t, j in np.argwhere(nbr < 0)]
    by_start = {}
    for s in bsides:
        by_start.setdefault(s[0], []).append(s)
    pairs = [(s, s2) for s in bsides for s2 in by_start.get(s[1], [])]
    if not pairs:
        return None
    (x, y), (_, z) = pairs[int(rng.integers(len(pairs)))]
    if x == z:
        return None
    # boundary sides run clockwise around the region (they are sides of CCW
    # triangles seen from outside), so the gap triangle is (z, y, x)
    new_t = np.array([[z, y, x]])
    if not _well_shaped(pts, new_t):
        return None
    new = np.concatenate([tris, new_t])
    try:
        ok = _no_overlap(pts, new) and is_region(new, n_pts)
    except TripatrolError:
        return None
    return Instance(pts, new, inst.start, inst.origin) if ok else None


# --- the search ----------------------------------------------------------------------------

@dataclass
class SearchResult:
    best: Scored
    policy: str
    objective: str
    seed: int
    budget: float
    evaluations: int
    searched: dict = field(default_factory=dict)
    top: list = field(default_factory=list)
    by_size: dict = field(default_factory=dict)  # n -> the best Scored of n triangles (objective)


def _template_for(n: int, rng: np.random.Generator):
    """(name, points, triangles) of a template with at least n triangles."""
    fits = [(name, fn, argv) for name, (fn, argv) in LARGE_TEMPLATES.items() if len(fn(*argv)[1]) >= n]
    if fits:
        name, fn, argv = fits[int(rng.integers(len(fits)))]
        pts, tris = fn(*argv)
        return name, pts, tris
    side = math.ceil(math.sqrt(n / 4)) + 1  # kite squares hold 4, lattice cells 2
    choices = [(f"kite{side}x{side}", kite_grid, (side, side)),
               (f"lattice{side + 1}x{side + 1}", lattice, (side + 1, side + 1)),
               (f"diag{side + 1}x{side + 1}", diag_grid, (side + 1, side + 1))]
    name, fn, argv = choices[int(rng.integers(len(choices)))]
    pts, tris = fn(*argv)
    return name, pts, tris


def search(policy: str, max_triangles: int, budget: float = 10.0, seed: int = 0,
           objective: str = "nd", robots: int = 1, max_evals: int | None = None,
           exhaustive_share: float = 0.4, progress=None, exact: bool = False) -> SearchResult:
    """The worst instance found of `max_triangles` triangles (exact) or of
    2 .. `max_triangles` triangles (not exact)."""
    policy_id(policy)
    if objective not in OBJECTIVES:
        raise TripatrolError(f"unknown objective {objective!r} (choose from {', '.join(OBJECTIVES)})")
    if max_triangles < 2:
        raise TripatrolError(f"--triangles must be at least 2 (got {max_triangles})")
    if max_triangles > 400:
        raise TripatrolError(f"--triangles is limited to 400 for the search (got {max_triangles})")
    if not budget > 0:
        raise TripatrolError(f"--budget must be positive (got {budget})")
    rng = np.random.default_rng(seed)
    scorer = Scorer(policy, objective, robots)
    t0 = time.monotonic()
    evals_cap = max_evals if max_evals is not None else float("inf")

    def out_of_time(share: float = 1.0) -> bool:
        return (time.monotonic() > t0 + budget * share) or scorer.evals >= evals_cap * share

    best: Scored | None = None
    top: list[Scored] = []
    by_n: dict[int, Scored] = {}
    by_size: dict[int, Scored] = {}

    def consider(s: Scored) -> None:
        nonlocal best
        if best is None or s.value > best.value:
            best = s
        if s.n not in by_size or s.value > by_size[s.n].value:
            by_size[s.n] = s
        if s.n not in by_n or s.max_refresh > by_n[s.n].max_refresh:
            by_n[s.n] = s
        top.append(s)
        top.sort(key=lambda x: -x.value)
        del top[8:]

    # phase 1: exhaustive over small templates, by size
    ex = {"templates": {}, "complete_up_to": 0}
    gens = {}
    for name, (fn, argv) in SMALL_TEMPLATES.items():
        pts, tris = fn(*argv)
        gens[name] = (pts, tris, connected_subsets(tris, len(pts), min(max_triangles, len(tris))))
        ex["templates"][name] = {"triangles": len(tris), "subsets": 0, "done": False}
    pending = {name: None for name in gens}
    size = max_triangles if exact else 2
    if exact:
        for name, (_pts, tris, _gen) in gens.items():
            if len(tris) < max_triangles:
                ex["templates"][name]["done"] = True
    stopped = False
    while not stopped and any(not ex["templates"][k]["done"] for k in gens):
        for name, (pts, tris, gen) in gens.items():
            info = ex["templates"][name]
            while not info["done"]:
                if out_of_time(exhaustive_share):
                    stopped = True
                    break
                item = pending[name]
                if item is None:
                    item = next(gen, None)
                    if item is None:
                        info["done"] = True
                        break
                if item[0] > size:
                    pending[name] = item
                    break
                pending[name] = None
                if item[0] < size:
                    continue  # exact: only subsets of the asked size
                p2, t2 = _compact(pts, tris[list(item[1])])
                inst = Instance(p2, t2, 0, f"{name} subset of {item[0]}")
                env = inst.env()
                for s in range(env.n):
                    consider(scorer.score(inst, env, start=s))
                info["subsets"] += 1
            if stopped:
                break
        if not stopped and (not exact or any(len(t[1]) >= size for t in gens.values())):
            ex["complete_up_to"] = size
        size += 1
        if size > max_triangles:
            break
    ex["evaluations"] = scorer.evals

    # phase 2: local search
    ls = {"restarts": 0, "moves_tried": 0, "moves_valid": 0, "improvements": 0}
    seeds = [s.instance for s in top[:4]]
    large = list(LARGE_TEMPLATES.items())

    def random_instance() -> Instance:
        if exact:
            for _ in range(50):
                inst = exact_instance()
                if inst is not None:
                    return inst
            raise TripatrolError(f"found no region of {max_triangles} triangles in the templates")
        name, (fn, argv) = large[int(rng.integers(len(large)))]
        pts, tris = fn(*argv)
        target = int(rng.integers(2, min(max_triangles, len(tris)) + 1))
        nbr = mesh.neighbours(tris, len(pts))
        chosen = {int(rng.integers(len(tris)))}
        frontier = set(int(w) for w in nbr[next(iter(chosen))] if w >= 0)
        while len(chosen) < target and frontier:
            w = sorted(frontier)[int(rng.integers(len(frontier)))]
            frontier.discard(w)
            if is_region(tris[sorted(chosen | {w})], len(pts)):
                chosen.add(w)
                frontier |= set(int(x) for x in nbr[w] if x >= 0) - chosen
        p2, t2 = _compact(pts, tris[sorted(chosen)])
        return Instance(p2, t2, int(rng.integers(len(t2))), f"random subset of {name}")

    def exact_instance() -> Instance | None:
        """A random connected region of exactly max_triangles triangles."""
        name, pts, tris = _template_for(max_triangles, rng)
        nbr = mesh.neighbours(tris, len(pts))
        first = int(rng.integers(len(tris)))
        chosen = {first}
        frontier = set(int(w) for w in nbr[first] if w >= 0)
        while len(chosen) < max_triangles and frontier:
            w = sorted(frontier)[int(rng.integers(len(frontier)))]
            frontier.discard(w)
            if is_region(tris[sorted(chosen | {w})], len(pts)):
                chosen.add(w)
                frontier |= set(int(x) for x in nbr[w] if x >= 0) - chosen
        if len(chosen) != max_triangles:
            return None
        p2, t2 = _compact(pts, tris[sorted(chosen)])
        return Instance(p2, t2, int(rng.integers(len(t2))), f"random subset of {name}")

    while not out_of_time():
        ls["restarts"] += 1
        inst = seeds.pop(0) if seeds else random_instance()
        cur = scorer.score(inst)
        consider(cur)
        stuck = 0
        while stuck < 60 and not out_of_time():
            ls["moves_tried"] += 1
            cand = move(cur.instance, rng, max_triangles, exact=exact)
            if cand is None:
                stuck += 1
                continue
            ls["moves_valid"] += 1
            s = scorer.score(cand)
            if s.value >= cur.value:
                if s.value > cur.value:
                    ls["improvements"] += 1
                    stuck = 0
                else:
                    stuck += 1
                cur = s
                consider(s)
            else:
                stuck += 1
    if best is None:  # the budget ran out before anything was scored
        consider(scorer.score(random_instance()))
    searched = {"exhaustive": ex, "local": ls, "elapsed": round(time.monotonic() - t0, 3),
                "stopped_by": "evaluations" if scorer.evals >= evals_cap else "budget",
                "robots": robots, "max_triangles": max_triangles, "max_evals": max_evals,
                "exact": exact,
                "best_by_n": {str(k): {"max_refresh": v.max_refresh, "d": v.d, "cover_time": v.cover,
                                       "per_nd": v.max_refresh / (v.n * max(v.d, 1))}
                              for k, v in sorted(by_n.items())},
                "best_by_size": {str(k): {"max_refresh": v.max_refresh, "d": v.d, "cover_time": v.cover,
                                          "per_nd": v.max_refresh / (v.n * max(v.d, 1)), "value": v.value}
                                 for k, v in sorted(by_size.items())}}
    assert best is not None
    return SearchResult(best=best, policy=policy, objective=objective, seed=seed, budget=budget,
                        evaluations=scorer.evals, searched=searched, top=top, by_size=by_size)


def best_of_size(res: SearchResult, n: int) -> SearchResult:
    """The result with the best instance of `n` triangles as its best (when
    one was scored; else the result as it is)."""
    pick = res.by_size.get(n)
    if pick is None:
        return res
    return replace(res, best=pick)


def result_env(res: SearchResult, name: str = "worstcase") -> Env:
    """The best instance as an Env, with its `worstcase` record."""
    b = res.best
    env = b.instance.env()
    try:
        env.region = Region.from_geometry(shapely.union_all(shapely.polygons(env.points[env.triangles])))
    except TripatrolError:
        env.region = None
    env.name = f"{name}-{res.policy}"
    env.graph = type(env.graph)(offsets=env.graph.offsets, arcs=env.graph.arcs, name=env.name)
    env.start = [b.start]
    env.max_side = float(mesh.side_lengths(env.points, env.triangles).max())
    starts = [(b.start + (i * b.n) // max(1, _robots(res))) % b.n for i in range(_robots(res))]
    env.extra["worstcase"] = {
        "policy": res.policy, "starts": starts, "steps": b.steps, "window": list(b.window),
        "max_refresh": b.max_refresh, "cover_time": b.cover, "n": b.n, "dual_diameter": b.d,
        "per_n": b.max_refresh / b.n, "per_nd": b.max_refresh / (b.n * max(b.d, 1)),
        "vaw_bound_2nd": 2 * b.n * b.d, "objective": res.objective, "seed": res.seed,
        "budget": res.budget, "evaluations": res.evaluations, "origin": b.instance.origin,
        "searched": res.searched,
    }
    return env


def _robots(res: SearchResult) -> int:
    return int(res.searched.get("robots", 1))
