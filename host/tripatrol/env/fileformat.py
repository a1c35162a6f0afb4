"""The environment file: JSON, ``"format": "tripatrol-env/1"``.

Fields (see docs/ENVIRONMENTS.md):

- ``adjacency`` (required): the dual graph, ``adjacency[i]`` = the triangles
  sharing a side with triangle i, sorted;
- ``points``: the mapping robots' positions ``[[x, y], ...]``;
- ``triangles``: three robot indices per triangle, counter-clockwise;
  triangle i is dual vertex i, so ``adjacency`` must be exactly their dual;
- ``owners``: the robot that owns each triangle (one of its three);
- ``region``: ``{"outer": [[x, y], ...], "holes": [[[x, y], ...], ...]}``;
- ``start``: start vertex hints (a list of dual vertices);
- ``name``, ``max_side``, ``min_angle``: what it was built as and with;
- anything else (``worstcase``, ``build``, ``vertex_positions``,
  ``arc_costs``, ``ros``, ...) is kept as read and written back.

A file with only ``adjacency`` is a valid environment (just a graph).
"""
from __future__ import annotations

import json
import math
import os
from typing import Any

import numpy as np

from ..errors import GraphError, TripatrolError
from ..graph import Graph, _read_json
from ..outputs import write
from . import mesh
from .model import Env
from .region import Region
from .rosgraph import load_ros_graph

FORMAT = "tripatrol-env/1"
KNOWN = ("format", "name", "adjacency", "points", "triangles", "owners", "region", "start",
         "max_side", "min_angle")


def _int_list(value, what: str, source: str, upper: int | None = None) -> list[int]:
    if not isinstance(value, list):
        raise TripatrolError(f"{source}: \"{what}\" must be a list of integers")
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int):
            raise TripatrolError(f"{source}: \"{what}\"[{i}] is {v!r}, not an integer")
        if v < 0 or (upper is not None and v >= upper):
            raise TripatrolError(f"{source}: \"{what}\"[{i}] = {v} is out of range 0..{(upper or 1) - 1}")
        out.append(v)
    return out


def _points(value, source: str) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise TripatrolError(f"{source}: \"points\" must be a non-empty list of [x, y] pairs")
    for i, p in enumerate(value):
        if (not isinstance(p, list) or len(p) != 2
                or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)
                or not all(math.isfinite(c) for c in p)):
            raise TripatrolError(f"{source}: \"points\"[{i}] is {p!r}, not a pair of finite numbers [x, y]")
    return np.asarray(value, dtype=np.float64)


def _triangles(value, n_points: int, source: str) -> np.ndarray:
    if not isinstance(value, list):
        raise TripatrolError(f"{source}: \"triangles\" must be a list of [a, b, c] robot indices")
    for i, t in enumerate(value):
        if (not isinstance(t, list) or len(t) != 3
                or not all(isinstance(c, int) and not isinstance(c, bool) for c in t)):
            raise TripatrolError(f"{source}: \"triangles\"[{i}] is {t!r}, not three robot indices")
        if any(c < 0 or c >= n_points for c in t):
            raise TripatrolError(f"{source}: \"triangles\"[{i}] = {t} names a robot outside 0..{n_points - 1}")
        if len(set(t)) != 3:
            raise TripatrolError(f"{source}: \"triangles\"[{i}] = {t} repeats a robot")
    return np.asarray(value, dtype=np.int64).reshape(-1, 3)


def env_from_json_obj(obj: Any, source: str = "environment") -> Env:
    """An Env from a parsed file; every malformed field is a one-line error."""
    if not isinstance(obj, dict):
        raise TripatrolError(f"{source}: expected a JSON object with an \"adjacency\" list")
    fmt = obj.get("format")
    if fmt is not None and fmt != FORMAT:
        raise TripatrolError(f"{source}: unsupported format {fmt!r} (this tripatrol reads {FORMAT!r})")
    if "adjacency" not in obj:
        raise TripatrolError(f"{source}: missing the \"adjacency\" list")
    name = obj.get("name", "")
    if not isinstance(name, str):
        raise TripatrolError(f"{source}: \"name\" must be a string")
    try:
        graph = Graph.from_adjacency(obj["adjacency"], name=name)
    except GraphError as e:
        raise GraphError(f"{source}: {e}") from None
    n = graph.n
    points = triangles = owners = region = None
    if obj.get("points") is not None:
        points = _points(obj["points"], source)
    if obj.get("triangles") is not None:
        if points is None:
            raise TripatrolError(f"{source}: \"triangles\" given without \"points\"")
        triangles = _triangles(obj["triangles"], len(points), source)
        if len(triangles) != n:
            raise TripatrolError(f"{source}: {len(triangles)} triangles but the adjacency has {n} vertices")
        area = mesh.signed_areas(points, triangles)
        if (area <= 0).any():
            i = int(np.flatnonzero(area <= 0)[0])
            kind = "is degenerate (zero area)" if area[i] == 0 else "is clockwise, not counter-clockwise"
            raise TripatrolError(f"{source}: triangle {i} {kind}")
        try:
            dual = mesh.graph_from_nbr(mesh.neighbours(triangles, len(points)))
        except TripatrolError as e:
            raise TripatrolError(f"{source}: {e}") from None
        if not (np.array_equal(dual.offsets, graph.offsets) and np.array_equal(dual.arcs, graph.arcs)):
            bad = next(v for v in range(n) if dual.neighbours(v) != graph.neighbours(v))
            raise TripatrolError(
                f"{source}: \"adjacency\" is not the dual graph of \"triangles\": triangle {bad} "
                f"shares sides with {dual.neighbours(bad)} but adjacency lists {graph.neighbours(bad)}")
    if obj.get("owners") is not None:
        if triangles is None:
            raise TripatrolError(f"{source}: \"owners\" given without \"triangles\"")
        owners = np.asarray(_int_list(obj["owners"], "owners", source, len(points)), dtype=np.int64)
        if len(owners) != n:
            raise TripatrolError(f"{source}: {len(owners)} owners for {n} triangles")
    if obj.get("region") is not None:
        region = Region.from_json_obj(obj["region"], f"{source}: region")
    start = obj.get("start")
    if start is not None:
        if isinstance(start, int) and not isinstance(start, bool):
            start = [start]
        start = _int_list(start, "start", source, n)
    bounds = {}
    for key in ("max_side", "min_angle"):
        v = obj.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)):
            raise TripatrolError(f"{source}: \"{key}\" must be a number")
        bounds[key] = None if v is None else float(v)
    extra = {k: v for k, v in obj.items() if k not in KNOWN}
    if "worstcase" in extra and not isinstance(extra["worstcase"], dict):
        raise TripatrolError(f"{source}: \"worstcase\" must be an object")
    if "vertex_positions" in extra:
        vp = extra["vertex_positions"]
        _points(vp, source + " (vertex_positions)")
        if len(vp) != n:
            raise TripatrolError(f"{source}: {len(vp)} vertex positions for {n} vertices")
    env = Env(graph=graph, name=name, points=points, triangles=triangles, owners=owners,
              region=region, start=start, max_side=bounds["max_side"],
              min_angle=bounds["min_angle"], extra=extra)
    return env


def env_to_json_obj(env: Env) -> dict:
    obj: dict[str, Any] = {"format": FORMAT}
    if env.name:
        obj["name"] = env.name
    if env.start is not None:
        obj["start"] = [int(s) for s in env.start]
    if env.max_side is not None:
        obj["max_side"] = env.max_side
    if env.min_angle is not None:
        obj["min_angle"] = env.min_angle
    for k, v in env.extra.items():
        if k not in KNOWN:
            obj[k] = v
    obj["adjacency"] = env.graph.adjacency
    if env.points is not None:
        obj["points"] = env.points.tolist()
    if env.triangles is not None:
        obj["triangles"] = env.triangles.tolist()
    if env.owners is not None:
        obj["owners"] = env.owners.tolist()
    if env.region is not None:
        obj["region"] = env.region.to_json_obj()
    return obj


def save_env(env: Env, path: str | os.PathLike) -> None:
    """The environment file, written atomically (tripatrol.outputs)."""
    write(path, (json.dumps(env_to_json_obj(env), separators=(",", ":")) + "\n").encode("utf-8"))


def load_env_file(path: str | os.PathLike) -> Env:
    """Read an environment file: tripatrol-env JSON, or a patrolling_sim
    ``.graph`` file (by its extension)."""
    if str(path).endswith(".graph"):
        return load_ros_graph(path)
    env = env_from_json_obj(_read_json(path), source=str(path))
    if not env.name:
        env.name = os.path.basename(str(path))
    return env
