"""Pictures of environments, as the paper's figures draw them.

The triangulation in black, the mapping robots as black dots, the dual
graph in blue (triangle centroids joined across shared sides), the owner of
each triangle marked by a short red tick from the centroid towards it; with
``heat``, triangles are coloured by their maximum refresh time.  Rendered
headless with matplotlib's Agg backend.
"""
from __future__ import annotations

import os

import numpy as np

from ..errors import TripatrolError
from ..figures import pyplot
from ..outputs import check, save_figure
from . import mesh

FORMATS = (".png", ".svg", ".pdf")


#: the largest --dpi drawn (a picture of 8 x 8 inches at this is 100 megapixels)
MAX_DPI = 1200


def _check_path(path: str, dpi: int = 150, force: bool = True) -> None:
    """A picture file name `path` can take (and, unless `force`, free)."""
    if os.path.isdir(path):
        raise TripatrolError(f"{path}: is a directory; give a picture file name "
                             f"({', '.join('NAME' + e for e in FORMATS)})")
    parent = os.path.dirname(os.path.abspath(str(path)))
    if not os.path.isdir(parent):
        raise TripatrolError(f"cannot write {path}: no such directory {parent}")
    if not 1 <= int(dpi) <= MAX_DPI:
        raise TripatrolError(f"--dpi {dpi}: use 1 .. {MAX_DPI}")
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in FORMATS:
        raise TripatrolError(f"{path}: unknown picture format {ext or '(none)'!r} (use {', '.join(FORMATS)})")
    check(path, force)


def _save(fig, path: str, dpi: int) -> None:
    plt = pyplot()
    try:
        save_figure(fig, path, dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)


def _layout(env) -> np.ndarray:
    pos = env.centroids()
    if pos is not None:
        return pos
    import networkx as nx
    g = nx.Graph()
    g.add_nodes_from(range(env.n))
    g.add_edges_from(env.graph.edges())
    if env.n < 500:  # networkx's dense (numpy-only) force layout
        lay = nx.spring_layout(g, seed=0)
    else:
        planar, _ = nx.check_planarity(g)
        lay = nx.planar_layout(g) if planar else nx.circular_layout(g)
    return np.asarray([lay[v] for v in range(env.n)])


def draw_env(env, path: str, heat=None, dpi: int = 150, title: str | None = None) -> None:
    plt = pyplot()
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D
    _check_path(path, dpi)
    n = env.n
    big = n > 20000
    fig, ax = plt.subplots(figsize=(8, 8))
    ax.set_aspect("equal")
    ax.axis("off")
    if env.has_mesh:
        pts, tri = env.points, env.triangles
        if heat is not None:
            tpc = ax.tripcolor(pts[:, 0], pts[:, 1], tri, facecolors=np.asarray(heat, dtype=float),
                               cmap="YlOrRd", edgecolors="none")
            fig.colorbar(tpc, ax=ax, shrink=0.7, label="max refresh time")
        keys = mesh.primal_edges(tri, len(pts))
        a, b = keys // len(pts), keys % len(pts)
        segs = np.stack([pts[a], pts[b]], axis=1)
        ax.add_collection(LineCollection(segs, colors="black", linewidths=0.3 if big else 0.8, zorder=2))
        if not big:
            ax.scatter(pts[:, 0], pts[:, 1], s=6 if n > 2000 else 14, c="black", zorder=4)
    pos = _layout(env)
    edges = np.asarray(env.graph.edges(), dtype=np.int64).reshape(-1, 2)
    if len(edges):
        dual = np.stack([pos[edges[:, 0]], pos[edges[:, 1]]], axis=1)
        ax.add_collection(LineCollection(dual, colors="tab:blue", linewidths=0.2 if big else 0.7, zorder=3))
    if not big:
        ax.scatter(pos[:, 0], pos[:, 1], s=3 if n > 2000 else 8, c="tab:blue", zorder=5)
    if env.has_mesh and env.owners is not None:
        own = env.points[env.owners]
        ticks = np.stack([pos, pos + 0.45 * (own - pos)], axis=1)
        ax.add_collection(LineCollection(ticks, colors="tab:red", linewidths=0.3 if big else 1.2, zorder=6))
    if heat is not None and not env.has_mesh:
        sc = ax.scatter(pos[:, 0], pos[:, 1], c=np.asarray(heat, dtype=float), cmap="YlOrRd", s=30, zorder=6)
        fig.colorbar(sc, ax=ax, shrink=0.7, label="max refresh time")
    if env.start:
        ax.scatter(pos[env.start, 0], pos[env.start, 1], s=60, facecolors="none", edgecolors="tab:green",
                   linewidths=1.5, zorder=7)
    ax.autoscale_view()
    # the legend: what each mark is
    keys = []
    if env.has_mesh:
        keys += [Line2D([], [], color="black", lw=0.8, marker="o", ms=4, label="triangulation, mapping robots")]
    keys += [Line2D([], [], color="tab:blue", lw=0.7, marker="o", ms=3, label="dual graph (triangle centroids)")]
    if env.has_mesh and env.owners is not None:
        keys += [Line2D([], [], color="tab:red", lw=1.2, label="owner: tick towards the owning robot")]
    if env.start:
        keys += [Line2D([], [], ls="none", marker="o", ms=8, mfc="none", mec="tab:green", mew=1.5,
                        label="start triangle")]
    ax.legend(handles=keys, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=2, fontsize=8,
              frameon=False)
    label = title or env.name or "environment"
    ax.set_title(f"{label}: {n} triangles" + (f", {env.robots} robots" if env.robots else ""))
    _save(fig, path, dpi)


def draw_growth(growth, path: str, dpi: int = 150) -> None:
    plt = pyplot()
    _check_path(path, dpi)
    ks = np.asarray([r.k for r in growth.rows], dtype=float)
    fig, ax = plt.subplots(figsize=(7, 5))
    for metric, label, colour in (("max_refresh", "max refresh after cover", "tab:red"),
                                  ("cover_time", "cover time", "tab:blue")):
        ys = np.asarray([getattr(r, "max_refresh" if metric == "max_refresh" else "cover") for r in growth.rows],
                        dtype=float)
        ax.plot(ks, ys, "o", color=colour, label=label)
        best = growth.fits[metric][2]
        if best is not None:
            kk = np.linspace(ks.min(), ks.max(), 200)
            ax.plot(kk, best(kk), "-", color=colour, alpha=0.6, label=f"fit {best.formula()}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("K")
    ax.set_ylabel("steps")
    ax.set_title(f"{growth.family}, {growth.policy}, {growth.robots} robot(s)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    _save(fig, path, dpi)
