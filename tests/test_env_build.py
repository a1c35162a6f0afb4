"""Environments: counts, invariants, determinism, ownership, regions."""

import numpy as np
import pytest
from shapely.geometry import Polygon

from tripatrol.env import Region, build, build_region_env, check_ownership, env_from_mesh, mesh, named
from tripatrol.errors import TripatrolError
from tripatrol.graph import Graph


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TRIPATROL_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


NAMES = ["paper193", "hardware16", "rooms", "corridor", "open:500", "open:3000",
         "random:1:400", "random:42:1500", "chain4:1", "chain4:5", "strip:4"]


def assert_invariants(env, min_angle=20.0):
    g = env.graph
    n = env.n
    # planar embedding given by the triangles: no two triangles overlap
    polys = [Polygon(env.points[t]) for t in env.triangles]
    areas = mesh.signed_areas(env.points, env.triangles)
    assert (areas > 0).all(), "every triangle counter-clockwise, non-degenerate"
    from shapely.ops import unary_union
    assert unary_union(polys).area == pytest.approx(areas.sum(), rel=1e-9)
    if env.region is not None:
        assert env.region.area == pytest.approx(areas.sum(), rel=1e-6)
    # the adjacency is exactly the dual of the triangles, in the CSR layout of Graph
    nbr = mesh.neighbours(env.triangles, len(env.points))
    for t in range(0, n, max(1, n // 200)):
        shared = sorted(int(w) for w in nbr[t] if w >= 0)
        assert g.neighbours(t) == shared
        for w in shared:
            assert len(set(env.triangles[t]) & set(env.triangles[w])) == 2
    ref = Graph.from_adjacency(g.adjacency)
    assert np.array_equal(ref.offsets, g.offsets) and np.array_equal(ref.arcs, g.arcs)
    assert int(g.degrees.max()) <= 3
    assert g.is_connected()
    assert check_ownership(env) == []
    assert mesh.angles_deg(env.points, env.triangles).min() >= min_angle - 1e-6
    if env.max_side is not None:
        assert mesh.side_lengths(env.points, env.triangles).max() <= env.max_side * (1 + 1e-9)
    # every robot is used by some triangle
    assert len(np.unique(env.triangles)) == len(env.points)


@pytest.mark.parametrize("name", NAMES)
def test_named_invariants(name):
    assert_invariants(build(name))


def test_counts():
    assert build("paper193").n == 193
    assert len(build("paper193").region.holes) >= 1
    hw = build("hardware16")
    assert hw.robots == 16
    assert build("chain4:7").n == 28
    assert build("strip:5").n == 10
    for n in (1000, 20000):
        got = build(f"open:{n}").n
        assert abs(got - n) <= 0.05 * n, (n, got)
    got = build("random:3:5000").n
    assert abs(got - 5000) <= 0.05 * 5000


def test_paper193_without_cache_is_the_same(tmp_path, monkeypatch):
    a = build("paper193")
    monkeypatch.setenv("TRIPATROL_CACHE", str(tmp_path / "fresh"))
    named._memory.clear()
    b = build("paper193")  # built from scratch, then written to the fresh cache
    named._memory.clear()
    c = build("paper193")  # read from the fresh cache
    for e in (b, c):
        assert np.array_equal(a.points, e.points)
        assert np.array_equal(a.triangles, e.triangles)
        assert np.array_equal(a.owners, e.owners)
        assert a.graph.adjacency == e.graph.adjacency
    assert list((tmp_path / "fresh").iterdir()), "the cache file was written"


@pytest.mark.parametrize("name", ["rooms", "random:5:800", "chain4:4"])
def test_deterministic(name):
    a = build(name, use_cache=False)
    b = build(name, use_cache=False)
    assert np.array_equal(a.points, b.points)
    assert np.array_equal(a.triangles, b.triangles)
    assert a.graph.adjacency == b.graph.adjacency
    assert np.array_equal(a.owners, b.owners)


def test_different_seeds_differ():
    assert not np.array_equal(build("random:1:400").points, build("random:2:400").points)


def test_numbering_is_spatially_coherent():
    env = build("open:5000")
    cent = env.centroids()
    edges = np.asarray(env.graph.edges())
    gaps = np.abs(edges[:, 0] - edges[:, 1])
    # neighbours are mostly near each other in id order (a Hilbert order):
    assert np.median(gaps) < 0.01 * env.n
    # and consecutive ids are near each other in space
    step = np.hypot(*(cent[1:] - cent[:-1]).T)
    assert np.median(step) < 2 * env.max_side


def test_open_100000_builds_fast():
    import time
    t0 = time.perf_counter()
    env = build("open:100000", use_cache=False)
    took = time.perf_counter() - t0
    assert env.n >= 95000
    assert int(env.graph.degrees.max()) == 3
    assert check_ownership(env) == []
    assert took < 20, took


def test_chain4_dual_is_a_chain_of_4_cycles():
    import networkx as nx
    k = 5
    env = build(f"chain4:{k}")
    g = nx.Graph(env.graph.edges())
    assert g.number_of_nodes() == 4 * k
    assert g.number_of_edges() == 4 * k + (k - 1)
    cycles = nx.minimum_cycle_basis(g)
    assert len(cycles) == k and all(len(c) == 4 for c in cycles)
    bridges = list(nx.bridges(g))
    assert len(bridges) == k - 1
    # each bridge joins opposite corners (W, E) of consecutive cycles
    start = env.start[0]
    assert g.degree(start) == 2
    assert env.centroids()[start][0] == pytest.approx(1 / 6)


def test_region_from_coords_and_geometry():
    outer = [[0, 0], [4, 0], [4, 3], [0, 3]]
    hole = [[1, 1], [2, 1], [2, 2], [1, 2]]
    r1 = Region.from_coords(outer, [hole])
    r2 = Region.from_geometry(Polygon(outer, [hole]))
    assert r1.area == pytest.approx(11) == r2.area
    e1 = build_region_env(r1, 0.6)
    e2 = build_region_env(r2, 0.6)
    assert_invariants(e1)
    assert np.array_equal(e1.triangles, e2.triangles)
    assert mesh.side_lengths(e1.points, e1.triangles).max() <= 0.6 * (1 + 1e-9)


@pytest.mark.parametrize("outer,holes,message", [
    ([[0, 0], [2, 2], [2, 0], [0, 2]], [], "intersects itself"),
    ([[0, 0], [1, 1], [2, 2]], [], "zero"),
    ([[0, 0], [1, 0]], [], "at least 3"),
    ([[0, 0], [4, 0], [4, 4], [0, 4]], [[[5, 5], [6, 5], [6, 6]]], "outside the region"),
    ([[0, 0], [4, 0], [4, 4], [0, 4]], [[[3, 1], [5, 1], [5, 2]]], "crosses the outline"),
    ([[0, 0], [4, 0], [4, 4], [0, 4]], [[[1, 1], [2, 1], [2, 2], [1, 2]], [[1.5, 1.5], [3, 1.5], [3, 3]]],
     "overlaps hole 0"),
    ([[0, 0], [4, 0], [4, 4], [0, 4]], [[[0, 1], [1, 1], [1, 2]]], "touches the outline"),
    ([[0, 0], [4, 0], [4, 4], [0, 4]], [[[1, 1], [2, 1], [1.5, 1], [1, 1.0]]], "zero"),
])
def test_bad_regions(outer, holes, message):
    with pytest.raises(TripatrolError, match=message):
        Region.from_coords(outer, holes)


def test_side_length_that_cannot_be_met():
    r = Region.from_coords([[0, 0], [100, 0], [100, 100], [0, 100]])
    with pytest.raises(TripatrolError, match="cannot be met"):
        build_region_env(r, 0.01)
    with pytest.raises(TripatrolError, match="positive"):
        build_region_env(r, -1)


def test_sharp_corner_is_reported():
    r = Region.from_coords([[0, 0], [10, 0], [10, 0.8]])  # a 4.6 degree corner
    with pytest.raises(TripatrolError, match="sharper"):
        build_region_env(r, 1.0)


def test_unknown_names():
    with pytest.raises(TripatrolError, match="unknown environment"):
        build("nowhere")
    with pytest.raises(TripatrolError, match="integer"):
        build("open:lots")
    with pytest.raises(TripatrolError, match="between"):
        build("open:1")
    with pytest.raises(TripatrolError, match="form"):
        build("random:3")


def test_ownership_check_catches_a_bad_assignment():
    env = build("chain4:3")
    assert check_ownership(env) == []
    # give each triangle of square 0 the corner that is its own but makes
    # two adjacent owners far apart: take a triangle and its neighbour and
    # hand them owners that share no side
    g = env.graph
    tri, pts = env.triangles, env.points
    edges = {tuple(sorted((int(a), int(b)))) for t in tri for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    found = False
    for u, w in g.edges():
        for ou in tri[u]:
            for ow in tri[w]:
                if ou != ow and tuple(sorted((int(ou), int(ow)))) not in edges:
                    bad = env.owners.copy()
                    bad[u], bad[w] = ou, ow
                    env2 = env_from_mesh(pts, tri, renumber=False, owners=bad)
                    v = check_ownership(env2)
                    assert any(f"triangles {u} and {w}" in line for line in v)
                    found = True
                    break
            if found:
                break
        if found:
            break
    assert found
    bad = env.owners.copy()
    bad[0] = next(p for p in range(len(pts)) if p not in tri[0])
    v = check_ownership(env_from_mesh(pts, tri, renumber=False, owners=bad))
    assert any("is not one of its robots" in line for line in v)


def test_owners_point_at_distinct_interior_sides():
    # the construction's invariant: the side opposite each owner is never
    # an interior side that the neighbour across it also points at
    env = build("rooms")
    tri, own = env.triangles, env.owners
    nbr = env.nbr
    j = np.argmax(tri == own[:, None], axis=1)
    across = nbr[np.arange(env.n), j]
    inner = across >= 0
    back = np.argmax(tri[across[inner]] == own[across[inner]][:, None], axis=1)
    assert not np.any(nbr[across[inner], back] == np.flatnonzero(inner))


def test_diameter_matches_networkx():
    import networkx as nx
    for name in ("rooms", "corridor", "random:9:700", "chain4:6"):
        env = build(name)
        g = nx.Graph(env.graph.edges())
        assert env.dual_diameter() == nx.diameter(g)
