"""Triangulating a region with Shewchuk's Triangle.

``triangulate(region, max_side)`` returns points and triangles such that
every triangle has all angles >= ``min_angle`` (20 degrees by default) and
every side <= ``max_side``: a side is a link between two mapping robots and
must be shorter than their communication range.

How the side bound is met: the outline and the holes are cut into pieces
of at most ``max_side``; Triangle refines with the quality switch ``q`` and
an area bound ``a`` (an equilateral triangle of side L has area
sqrt(3)/4 L^2); the result is checked, and while a side is too long the
area bound is lowered and Triangle runs again.  A bound that would need too
many triangles, or that is still not met after the refinements, is a
TripatrolError naming it.
"""
from __future__ import annotations

import math

import numpy as np
import triangle as tr

from ..errors import TripatrolError
from . import mesh
from .region import Region

#: the paper's well-shaped triangles
DEFAULT_MIN_ANGLE = 20.0
#: refuse a build larger than this many triangles
MAX_TRIANGLES = 3_000_000
#: how many times the area bound is lowered to meet the side bound
REFINEMENTS = 12


def _fmt(x: float) -> str:
    """A number in Triangle's switch syntax (positional: no exponent)."""
    return np.format_float_positional(float(x), trim="-", unique=True)


def _densify(ring: np.ndarray, max_len: float) -> np.ndarray:
    out = []
    k = len(ring)
    for i in range(k):
        a, b = ring[i], ring[(i + 1) % k]
        pieces = max(1, int(math.ceil(float(np.hypot(*(b - a))) / max_len - 1e-9)))
        for s in range(pieces):
            out.append(a + (b - a) * (s / pieces))
    return np.asarray(out)


def triangle_input(region: Region, max_side: float) -> dict:
    verts, segs, holes = [], [], []
    base = 0
    for ring in region.rings():
        dense = _densify(ring, max_side)
        k = len(dense)
        verts.append(dense)
        segs.append(np.stack([base + np.arange(k), base + (np.arange(k) + 1) % k], axis=1))
        base += k
    for h in region.holes:
        from shapely.geometry import Polygon
        p = Polygon(h).representative_point()
        holes.append([p.x, p.y])
    d = {"vertices": np.concatenate(verts), "segments": np.concatenate(segs)}
    if holes:
        d["holes"] = np.asarray(holes, dtype=np.float64)
    return d


def estimate_triangles(region: Region, area_bound: float) -> int:
    """Triangle's quality meshes average about 0.6 of the area bound."""
    return int(region.area / (0.6 * area_bound)) + 1


def triangulate(region: Region, max_side: float, min_angle: float = DEFAULT_MIN_ANGLE,
                area: float | None = None, max_triangles: int = MAX_TRIANGLES,
                boundary_step: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Points (P, 2) and triangles (n, 3), renumbered in spatial order and
    counter-clockwise, meeting the angle and side bounds.  The outline is cut
    into pieces of at most `boundary_step` (default max_side): a step near
    the interior's typical side keeps the boundary sides from being much
    longer than the rest, which sets the radio range the swarm needs."""
    try:
        max_side = float(max_side)
        min_angle = float(min_angle)
    except (TypeError, ValueError):
        raise TripatrolError("the side length and the angle must be numbers") from None
    if not math.isfinite(max_side) or max_side <= 0:
        raise TripatrolError(f"the maximum side length must be a positive number (got {max_side})")
    if not 0 <= min_angle <= 33.8:
        # Triangle's quality refinement is guaranteed to end only up to about 33.8 degrees
        raise TripatrolError(f"the minimum angle must be between 0 and 33.8 degrees (got {min_angle})")
    area_bound = float(area) if area is not None else math.sqrt(3) / 4 * max_side ** 2
    if area_bound <= 0 or not math.isfinite(area_bound):
        raise TripatrolError(f"the area bound must be a positive number (got {area})")
    est = estimate_triangles(region, area_bound)
    if est > max_triangles:
        raise TripatrolError(
            f"maximum side {max_side:g} cannot be met: this region would need about {est:,} "
            f"triangles (the limit is {max_triangles:,}); use a longer side")
    step = max_side if boundary_step is None else min(float(boundary_step), max_side)
    data = triangle_input(region, step)
    longest = float("inf")
    for _ in range(REFINEMENTS + 1):
        out = tr.triangulate(data, f"pq{_fmt(min_angle)}a{_fmt(area_bound)}")
        points = np.asarray(out["vertices"], dtype=np.float64)
        tris = np.asarray(out["triangles"], dtype=np.int64)
        if len(tris) == 0:
            raise TripatrolError("Triangle produced no triangles: the region is degenerate")
        lengths = mesh.side_lengths(points, tris)
        longest = float(lengths.max())
        if longest <= max_side * (1 + 1e-9):
            break
        area_bound *= 0.7
        if estimate_triangles(region, area_bound) > max_triangles:
            break
    else:
        pass
    if longest > max_side * (1 + 1e-9):
        raise TripatrolError(f"maximum side {max_side:g} cannot be met: the longest side is still "
                             f"{longest:.4g} after {REFINEMENTS} refinements")
    points, tris = mesh.renumber(points, tris)
    worst = float(mesh.angles_deg(points, tris).min())
    if worst < min_angle - 1e-6:
        raise TripatrolError(
            f"a triangle has an angle of {worst:.2f} degrees, below the minimum of {min_angle:g}: "
            "the region has a corner sharper than that")
    return points, tris
