"""Named environments, built on demand and cached.

``build(name)`` returns the Env of a name from ``list_names()``; the same
name always gives the same environment (same robots, same triangle ids),
with or without the cache.  Builds are kept in memory for the process and,
for the ones that cost a search (``paper193``) or real time (large
``open:N`` and ``random:SEED:N``), on disk under ``$TRIPATROL_CACHE`` or
``~/.cache/tripatrol``, keyed by a hash of the builder version and the
name.  A cache that cannot be written is silently skipped.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from typing import Callable

import numpy as np
from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union

from ..errors import TripatrolError
from . import families, mesh
from .model import Env, env_from_mesh
from .region import Region, rectangle, regular_polygon
from .triangulate import triangulate

#: bump when any builder changes what it builds
BUILD_VERSION = "env-build-2"
PAPER193_TARGET = 193
_memory: dict[str, Env] = {}


# --- helpers ------------------------------------------------------------------

def _from_region(region: Region, max_side: float, name: str, area: float | None = None,
                 extra: dict | None = None, min_angle: float = 20.0,
                 boundary_step: float | None = None) -> Env:
    pts, tris = triangulate(region, max_side, min_angle=min_angle, area=area,
                            boundary_step=boundary_step)
    return env_from_mesh(pts, tris, name=name, region=region, max_side=max_side,
                         min_angle=min_angle, extra=extra, renumber=False)


def _about(region: Region, n: int, name: str, extra: dict) -> Env:
    """Roughly n triangles: one trial build, then the area bound corrected
    by the count it gave (Triangle's counts scale with 1/area)."""
    area = region.area / (0.62 * n)
    side = 3.0 * math.sqrt(area)  # loose: the area bound does the shaping
    # the outline in steps of the typical side (that of an equilateral
    # triangle of the area bound), so no boundary side is much longer
    step = math.sqrt(4 * area / math.sqrt(3))
    pts, tris = triangulate(region, side, area=area, boundary_step=step)
    area *= len(tris) / n
    side = 3.0 * math.sqrt(area)
    step = math.sqrt(4 * area / math.sqrt(3))
    extra = dict(extra, area_bound=area)
    return _from_region(region, side, name, area=area, extra=extra, boundary_step=step)


# --- the environments -----------------------------------------------------------

def paper193_region() -> Region:
    """A 14 x 9 hall with two pillars, the size of the paper's simulation."""
    return Region.from_coords(rectangle(0, 0, 14, 9),
                              [rectangle(3, 3.5, 5.5, 5.5), rectangle(8.5, 3, 11, 6.5)])


def paper193_search() -> tuple[float, Env]:
    """Deterministic scan of the area bound (side bound 2.0), from large to
    small, until the triangulation has exactly 193 triangles."""
    region = paper193_region()
    side = 2.0
    for i in range(2000):
        area = round(1.5 - 0.0005 * i, 6)
        pts, tris = triangulate(region, side, area=area)
        if len(tris) == PAPER193_TARGET:
            env = env_from_mesh(pts, tris, name="paper193", region=region, max_side=side,
                                min_angle=20.0, renumber=False,
                                extra={"build": {"search": "area = 1.5 - 0.0005 i, max_side 2.0",
                                                 "i": i, "area_bound": area}})
            return area, env
    raise TripatrolError("paper193: no area bound gave exactly 193 triangles")  # pragma: no cover


def paper193() -> Env:
    return paper193_search()[1]


def hardware16() -> Env:
    """16 mapping robots on a triangular lattice (rows of 3, 4, 5 and 4,
    0.5 m apart): 19 equilateral triangles, as in the paper's robot test."""
    s = 0.5
    pts = []
    for j, count in enumerate((3, 4, 5, 4)):
        for i in range(count):
            pts.append(((i - (count - 1) / 2) * s, j * s * math.sqrt(3) / 2))
    pts = np.asarray(pts)
    import triangle as tr
    out = tr.triangulate({"vertices": pts}, "")
    if len(out["vertices"]) != 16:  # pragma: no cover - Triangle adds no points here
        raise TripatrolError("hardware16: the triangulation added robots")
    from shapely.geometry import MultiPoint
    hull = MultiPoint([tuple(p) for p in pts]).convex_hull
    region = Region.from_geometry(hull)
    return env_from_mesh(out["vertices"], out["triangles"], name="hardware16", region=region,
                         max_side=s, min_angle=20.0)


#: layouts of the robot experiment (hw16:SEED): the lattice's spacing drawn
#: from this range (m), each robot moved within this share of it, every
#: angle at least this, every side within the IR's full-power reach
HW16_SPACING = (0.4, 0.6)
HW16_JITTER = 0.15
HW16_MIN_ANGLE = 20.0
HW16_MAX_SIDE = 2.0


#: the arrangements of 16 robots a layout starts from: rows of a
#: triangular lattice (hardware16's is the first), or a square grid
HW16_ROWS = ((3, 4, 5, 4), (4, 4, 4, 4), (5, 6, 5), "square")


def _hw16_base(kind) -> np.ndarray:
    """16 points at unit spacing."""
    if kind == "square":
        return np.asarray([(i, j) for j in range(4) for i in range(4)], dtype=float)
    pts = []
    for j, count in enumerate(kind):
        for i in range(count):
            pts.append(((i - (count - 1) / 2), j * math.sqrt(3) / 2))
    return np.asarray(pts)


def hw16_layout(seed: int) -> Env:
    """A plausible layout of the paper's robot experiment, which does not
    give its own: 16 robots in one of HW16_ROWS's arrangements at a
    spacing drawn from HW16_SPACING, each moved by up to HW16_JITTER of the
    spacing in a random direction, keeping the arrangement's own
    triangulation (its Delaunay: the jitter adds no slivers along the
    edge); drawn again until no triangle folds over, every angle is at
    least HW16_MIN_ANGLE degrees and every side within HW16_MAX_SIDE (the
    robots of a side hear each other)."""
    import triangle as tr
    from shapely.geometry import MultiPoint
    rng = np.random.default_rng([seed, 16])
    kind = HW16_ROWS[int(rng.integers(0, len(HW16_ROWS)))]
    base = _hw16_base(kind)
    tris = np.asarray(tr.triangulate({"vertices": base}, "")["triangles"])

    def signed(p):
        a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
        return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    sense = np.sign(signed(base))
    for _ in range(1000):
        s = float(rng.uniform(*HW16_SPACING))
        r = HW16_JITTER * s * np.sqrt(rng.uniform(0, 1, len(base)))
        a = rng.uniform(0, 2 * math.pi, len(base))
        pts = base * s + np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        if (np.sign(signed(pts)) != sense).any():
            continue
        if (mesh.angles_deg(pts, tris).min() < HW16_MIN_ANGLE
                or mesh.side_lengths(pts, tris).max() > HW16_MAX_SIDE):
            continue
        region = Region.from_geometry(MultiPoint([tuple(p) for p in pts]).convex_hull)
        return env_from_mesh(pts, tris, name=f"hw16:{seed}", region=region, max_side=HW16_MAX_SIDE,
                             min_angle=HW16_MIN_ANGLE,
                             extra={"family": {"name": "hw16", "seed": seed, "spacing_m": s,
                                               "rows": kind if kind == "square" else list(kind)}})
    raise TripatrolError(f"hw16:{seed}: no well-shaped layout in 1,000 draws")  # pragma: no cover


def rooms() -> Env:
    """A 12 x 8 floor: four rooms off a hall, doors 1 m wide, a pillar."""
    t = 0.2
    walls = [
        box(0, 4 - t / 2, 2, 4 + t / 2), box(3, 4 - t / 2, 8, 4 + t / 2), box(9, 4 - t / 2, 12, 4 + t / 2),
        box(4 - t / 2, 0, 4 + t / 2, 1.5), box(4 - t / 2, 2.5, 4 + t / 2, 5.5), box(4 - t / 2, 6.5, 4 + t / 2, 8),
        box(8 - t / 2, 4, 8 + t / 2, 6), box(8 - t / 2, 7, 8 + t / 2, 8),
    ]
    floor = box(0, 0, 12, 8).difference(unary_union(walls)).difference(box(9.7, 1.2, 10.3, 1.8))
    return _from_region(Region.from_geometry(floor.buffer(0)), 0.8, "rooms")


def corridor() -> Env:
    """A corridor 1.6 m wide that folds back twice (about 70 m long)."""
    path = LineString([(0, 0), (20, 0), (20, 6), (2, 6), (2, 12), (22, 12)])
    shape = path.buffer(0.8, cap_style="flat", join_style="mitre")
    return _from_region(Region.from_geometry(shape), 0.8, "corridor")


def open_n(n: int) -> Env:
    """An open square hall of roughly n triangles."""
    side = math.sqrt(max(n, 1))
    region = Region.from_coords(rectangle(0, 0, side, side))
    return _about(region, n, f"open:{n}", {"family": {"name": "open", "n": n}})


def random_region(seed: int) -> Region:
    """A random star-shaped hall with up to three polygonal pillars."""
    rng = np.random.default_rng(seed)
    k = 14
    ang = np.sort((np.arange(k) + rng.uniform(-0.3, 0.3, k)) * 2 * math.pi / k)
    rad = rng.uniform(0.75, 1.0, k)
    outer = np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
    poly = Polygon(outer)
    holes: list[Polygon] = []
    for _ in range(40):
        if len(holes) >= int(rng.integers(0, 4)) + (1 if not holes else 0) and len(holes) >= 1:
            break
        r = float(rng.uniform(0.06, 0.14))
        c = rng.uniform(-0.6, 0.6, 2)
        h = Polygon(regular_polygon(float(c[0]), float(c[1]), r, int(rng.integers(3, 7)),
                                    float(rng.uniform(0, math.pi))))
        if poly.buffer(-0.1).contains(h) and all(h.distance(o) > 0.1 for o in holes):
            holes.append(h)
    return Region.from_coords(outer, [list(h.exterior.coords) for h in holes])


def random_n(seed: int, n: int) -> Env:
    region = random_region(seed)
    scale = math.sqrt(n / region.area) if region.area > 0 else 1.0
    scaled = Region.from_coords(region.outer * scale, [h * scale for h in region.holes])
    return _about(scaled, n, f"random:{seed}:{n}", {"family": {"name": "random", "seed": seed, "n": n}})


# --- the registry ---------------------------------------------------------------

#: name (or pattern) -> description
NAMES = {
    "paper193": "a 14 x 9 hall with two pillars in exactly 193 triangles, as in the paper's simulation",
    "hardware16": "16 mapping robots (19 triangles) on a lattice, as in the paper's robot experiment",
    "rooms": "a floor of rooms and a hall with doors and a pillar",
    "corridor": "a long folded corridor, 1.6 m wide",
    "open:N": "an open square hall of roughly N triangles (N up to 1,000,000)",
    "random:SEED:N": "a random hall with pillars, roughly N triangles, from SEED",
    "chain4:K": "the paper's chain of K 4-cycles in series (4K triangles), start hint recorded",
    "strip:K": "a K x 1 strip cut by diagonals: a path of 2K triangles",
    "hw16:SEED": "a plausible layout of the robot experiment: 16 robots in rows of a triangular lattice "
                 "or a square grid, 0.4-0.6 m apart, each moved up to 15 % of it, angles of at least 20 degrees",
}
_FIXED: dict[str, Callable[[], Env]] = {
    "paper193": paper193, "hardware16": hardware16, "rooms": rooms, "corridor": corridor,
}
MAX_OPEN = 1_000_000


def list_names() -> list[tuple[str, str]]:
    return list(NAMES.items())


def _int_param(text: str, what: str, name: str, minimum: int, maximum: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise TripatrolError(f"environment {name!r}: {what} must be an integer (got {text!r})") from None
    if not minimum <= v <= maximum:
        raise TripatrolError(f"environment {name!r}: {what} must be between {minimum:,} and {maximum:,} (got {v:,})")
    return v


def _builder(name: str) -> tuple[Callable[[], Env], bool]:
    """(builder, worth a disk cache) for a name; TripatrolError if unknown."""
    if name in _FIXED:
        return _FIXED[name], name == "paper193"
    head, _, rest = name.partition(":")
    parts = rest.split(":") if rest else []
    if head == "open" and len(parts) == 1:
        n = _int_param(parts[0], "N", name, 2, MAX_OPEN)
        return (lambda: open_n(n)), n >= 20000
    if head == "random" and len(parts) == 2:
        seed = _int_param(parts[0], "SEED", name, 0, 2**63 - 1)
        n = _int_param(parts[1], "N", name, 2, MAX_OPEN)
        return (lambda: random_n(seed, n)), n >= 20000
    if head == "hw16" and len(parts) == 1:
        seed = _int_param(parts[0], "SEED", name, 0, 2**31 - 1)
        return (lambda: hw16_layout(seed)), False
    if head in families.FAMILIES and len(parts) == 1:
        k = _int_param(parts[0], "K", name, 1, 100_000)
        return (lambda: families.FAMILIES[head][0](k)), False
    if head in ("open", "random", "hw16") or head in families.FAMILIES:
        pattern = next(p for p in NAMES if p.startswith(head + ":"))
        raise TripatrolError(f"environment {name!r}: expected the form {pattern}")
    raise TripatrolError(f"unknown environment {name!r} (choose from {', '.join(NAMES)}, or give a file)")


def is_name(text: str) -> bool:
    try:
        _builder(text)
        return True
    except TripatrolError:
        return False


def cache_dir() -> str:
    return os.environ.get("TRIPATROL_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "tripatrol")


def cache_path(name: str) -> str:
    key = hashlib.sha256(f"{BUILD_VERSION}\0{name}".encode()).hexdigest()[:20]
    safe = "".join(c if c.isalnum() else "_" for c in name)
    return os.path.join(cache_dir(), f"{safe}-{key}.json")


def _cache_read(name: str) -> Env | None:
    path = cache_path(name)
    try:
        with open(path, encoding="utf-8") as f:
            obj = json.load(f)
        if obj.get("build_version") != BUILD_VERSION or obj.get("name") != name:
            return None
        region = Region.from_json_obj(obj["region"]) if obj.get("region") else None
        return env_from_mesh(np.asarray(obj["points"]), np.asarray(obj["triangles"]), name=name,
                             region=region, start=obj.get("start"), max_side=obj.get("max_side"),
                             min_angle=obj.get("min_angle"), extra=obj.get("extra", {}),
                             renumber=False, owners=np.asarray(obj["owners"]))
    except (OSError, ValueError, KeyError, TypeError, TripatrolError):
        return None


def _cache_write(env: Env) -> None:
    obj = {"build_version": BUILD_VERSION, "name": env.name, "points": env.points.tolist(),
           "triangles": env.triangles.tolist(), "owners": env.owners.tolist(),
           "region": env.region.to_json_obj() if env.region else None, "start": env.start,
           "max_side": env.max_side, "min_angle": env.min_angle, "extra": env.extra}
    path = cache_path(env.name)
    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(obj, f, separators=(",", ":"))
        os.replace(tmp, path)
    except OSError:
        pass


def build(name: str, use_cache: bool = True) -> Env:
    """The named environment (see NAMES)."""
    name = str(name).strip()
    builder, on_disk = _builder(name)
    if use_cache and name in _memory:
        return _copy(_memory[name])
    env = _cache_read(name) if (use_cache and on_disk) else None
    if env is None:
        env = builder()
        env.name = name
        env.graph = type(env.graph)(offsets=env.graph.offsets, arcs=env.graph.arcs, name=name,
                                    meta=env.graph.meta)
        if use_cache and on_disk:
            _cache_write(env)
    env.extra.setdefault("build", {})
    env.extra["build"] = dict(env.extra["build"], name=name, version=BUILD_VERSION)
    if use_cache:
        _memory[name] = env
    return _copy(env)


def _copy(env: Env) -> Env:
    """A shallow copy whose mutable fields can be changed safely."""
    out = Env(graph=env.graph, name=env.name, points=env.points, triangles=env.triangles,
              owners=env.owners, region=env.region, start=None if env.start is None else list(env.start),
              max_side=env.max_side, min_angle=env.min_angle, extra=json.loads(json.dumps(env.extra)))
    out._nbr = env._nbr
    return out
