"""The Environment: a triangulated region and its dual graph.

An Env always has a dual graph (``graph``; vertex i is triangle i).  When
it was built from a region (or read from a full file) it also knows the
mapping robots' positions, the triangles, their owners, the region and
start hints.  An Env read from a file with only an adjacency list has just
the graph: everything that needs a graph works on it.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Optional

import numpy as np

from ..graph import Graph
from . import mesh
from .ownership import assign_owners

if TYPE_CHECKING:  # pragma: no cover
    from .region import Region


@dataclass(eq=False)
class Env:
    graph: Graph
    name: str = ""
    points: Optional[np.ndarray] = None  # (P, 2) robot positions
    triangles: Optional[np.ndarray] = None  # (n, 3) robot indices, CCW
    owners: Optional[np.ndarray] = None  # (n,) robot index owning each triangle
    region: Optional["Region"] = None
    start: Optional[list[int]] = None  # start vertex hints
    max_side: Optional[float] = None  # the side-length bound it was built with
    min_angle: Optional[float] = None  # the angle bound it was built with
    extra: dict = field(default_factory=dict)  # other file fields, kept as read
    _nbr: Optional[np.ndarray] = field(default=None, repr=False)

    @property
    def n(self) -> int:
        return self.graph.n

    @property
    def robots(self) -> Optional[int]:
        return None if self.points is None else len(self.points)

    def digest(self) -> str:
        """16 hex digits that change with the dual graph, the triangles and
        their owners: which environment a recording was made on."""
        h = hashlib.sha256()
        for a in (self.graph.offsets, self.graph.arcs[:, 0], self.triangles, self.owners):
            if a is not None:
                b = np.ascontiguousarray(a, dtype="<i8")
                h.update(str(b.shape).encode() + b.tobytes())
            h.update(b"|")
        return h.hexdigest()[:16]

    @property
    def has_mesh(self) -> bool:
        return self.points is not None and self.triangles is not None

    @property
    def nbr(self) -> np.ndarray:
        """Padded neighbour table: per triangle the triangle across side j
        when the mesh is known, else the sorted neighbours (-1 padded)."""
        if self._nbr is None:
            if self.has_mesh:
                self._nbr = mesh.neighbours(self.triangles, len(self.points))
            else:
                self._nbr = mesh.padded_neighbours(self.graph)
        return self._nbr

    def centroids(self) -> Optional[np.ndarray]:
        if not self.has_mesh:
            pos = self.extra.get("vertex_positions")
            return None if pos is None else np.asarray(pos, dtype=np.float64)
        return self.points[self.triangles].mean(axis=1)

    def dual_diameter(self) -> int:
        return mesh.diameter(mesh.padded_neighbours(self.graph))


def env_from_mesh(points, triangles, *, name: str = "", region=None, start=None,
                  max_side=None, min_angle=None, extra=None, renumber: bool = True,
                  owners=None) -> Env:
    """An Env from points and triangles: renumbered in spatial order (unless
    renumber=False), with its dual graph and an owner assignment."""

    points = np.asarray(points, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    start_xy = None
    if renumber:
        if start is not None:
            # a start hint names triangles of the input numbering: follow them
            # through the renumbering by their centroids
            start_xy = points[triangles[np.asarray(start, dtype=np.int64)]].mean(axis=1)
        points, triangles = mesh.renumber(points, triangles)
    else:
        triangles = mesh.orient_ccw(points, triangles)
    nbr = mesh.neighbours(triangles, len(points))
    graph = mesh.graph_from_nbr(nbr, name=name)
    if start_xy is not None:
        cent = points[triangles].mean(axis=1)
        start = [int(np.argmin(((cent - xy) ** 2).sum(axis=1))) for xy in start_xy]
    if owners is None:
        owners = assign_owners(triangles, nbr)
    env = Env(graph=graph, name=name, points=points, triangles=triangles.astype(np.int64),
              owners=np.asarray(owners, dtype=np.int64), region=region,
              start=None if start is None else [int(s) for s in start],
              max_side=max_side, min_angle=min_angle, extra=dict(extra or {}))
    env._nbr = nbr
    return env
