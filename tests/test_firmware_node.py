"""The firmware core through cffi: robots wired together by hand.

A single triangle, two adjacent triangles with a patroller, a robot dying,
a grid patrolled exactly as the graph kernel patrols its dual graph, and
hostile bytes.  The C unit tests (tests/c/test_*.c) go into each part.
"""
import pytest
from hypothesis import given, settings, strategies as st

from helpers.fwworld import Net, grid
from tripatrol.errors import TripatrolError
from tripatrol.firmware import IR, RADIO, Node, decode, encode
from tripatrol.graph import grid_dual
from tripatrol.policies import EXACT_POLICIES
from tripatrol.sim import run_graph

TIMEOUT = 4  # TP_DEFAULT_NBR_TIMEOUT


def test_single_triangle_recognised_by_all_three():
    net = Net([(0, 0), (1, 0), (0, 1)], [(0, 1, 2)], ids=[7, 300, 65000])
    net.step()
    assert all(not net.valid_at(i) for i in range(3))  # nothing heard yet
    net.step(2)
    for i in range(3):
        t = net.nodes[i].triangle(0)
        assert t["valid"] and t["member"]
        assert t["owner"] == net.ids[net.owner_of[0]]
        assert set(t["corners"]) == {7, 300, 65000}
        assert t["age"] is None and t["visits"] == 0
    owner = net.nodes[net.owner_of[0]].triangle(0)
    assert owner["owned"] and owner["across"] == [None, None, None]
    # neighbours: the two others, both deployed sides, with bearings
    nb = {n["id"]: n for n in net.nodes[0].neighbours()}
    assert set(nb) == {300, 65000} and all(n["side"] and n["alive"] for n in nb.values())
    assert nb[300]["bearing"] == 0 and nb[65000]["bearing"] == 64  # east, north


def test_two_triangles_patrolled_back_and_forth():
    # square 0-1-3-2 cut along 0-3: triangles 0 = (0, 1, 3) and 1 = (0, 3, 2)
    net = Net([(0, 0), (1, 0), (0, 1), (1, 1)], [(0, 1, 3), (0, 3, 2)], policy="lrv-v")
    p = net.add_patroller(0)
    traj = net.run_until_moves(p, 10)
    assert traj == [0, 1] * 5 + [0]
    # each robot knows both triangles; the owners know each other's across
    for i in range(4):
        corners = {t["id"] for t in net.nodes[i].triangles() if t["member"] and t["valid"]}
        assert corners == {t for t, c in enumerate(net.tris) if i in c}
    o0 = net.nodes[net.owner_of[0]].triangle(0)
    assert 1 in o0["across"]
    # visits and both copies of the one dual edge: every arrival counted
    # once, every crossing once in each copy; the last arrival may still be
    # unreported (the patroller is moving, or its request is on the way),
    # the last decision not yet known to the patroller
    for _ in range(7):
        net.step()
        pat, moves = net.nodes[p].patroller(), net.nodes[p].stats()["pat_moves"]
        pending = int(pat["arrived"] or pat["state"] == "moving")
        tris = [net.nodes[net.owner_of[t]].triangle(t) for t in (0, 1)]
        visits = sum(t["visits"] for t in tris)
        uses = sum(sum(t["edge_uses"]) for t in tris)
        assert moves + 1 - pending <= visits <= moves + 1
        # + 1: a decision whose reply is still on its way to the patroller
        assert 2 * moves - pending <= uses <= 2 * moves + 1
    st_ = net.nodes[p].stats()
    assert st_["pat_retries"] == 0 and sum(st_["drop"].values()) == 0


def test_robot_dies_its_triangles_vanish_everywhere_within_the_timeout():
    # a fan of 4 triangles around robot 0; robot 3 dies
    pts = [(0, 0), (1, 0), (1, 1), (0, 1), (-1, 0)]
    tris = [(0, 1, 2), (0, 2, 3), (0, 3, 4)]
    net = Net(pts, tris)
    net.step(4)
    for i in range(5):
        assert net.valid_at(i) == {t for t, c in enumerate(tris) if i in c}
    net.kill(3)
    dead = {t for t, c in enumerate(tris) if 3 in c}  # 1 and 2
    gone_at = {}
    for r in range(1, TIMEOUT + 3):
        net.step()
        for i in (0, 1, 2, 4):
            if not (net.valid_at(i) & dead) and i not in gone_at:
                gone_at[i] = r
    # at its corners (0, 2, 4) within the timeout; at 1, which only knows
    # them as the owner of an adjacent triangle, one round later at most
    for i in (0, 2, 4):
        assert gone_at[i] <= TIMEOUT
    assert gone_at.get(1, 0) <= TIMEOUT + 1
    assert net.valid_at(0) == {0} and net.valid_at(1) == {0}
    assert 3 not in {n["id"] for n in net.nodes[0].neighbours() if n["alive"]}


@pytest.mark.parametrize("policy", EXACT_POLICIES + ("rotor",))
def test_grid_patrol_equals_the_kernel_on_its_dual_graph(policy):
    pts, tris = grid(3, 2)
    g = grid_dual(3, 2)
    net = Net(pts, tris, policy=policy, move_rounds=3)
    p = net.add_patroller(4)
    traj = net.run_until_moves(p, 60)
    ref = run_graph(g, policy, starts=[4], steps=60, trace=True)
    assert traj == ref.trace[:, 0].tolist()


def test_deployment_errors_are_reported():
    n = Node(5)
    with pytest.raises(TripatrolError, match="not one of|out of range"):
        n.add_owned_triangle(1, 6, 7, 8)
    n.add_owned_triangle(1, 5, 6, 7)
    with pytest.raises(TripatrolError, match="known already"):
        n.add_owned_triangle(1, 5, 6, 8)
    n.step()
    with pytest.raises(TripatrolError, match="before the first round"):
        n.add_neighbour(9)
    with pytest.raises(TripatrolError, match="role"):
        Node(6, role="patroller").add_neighbour(5)
    with pytest.raises(TripatrolError, match="setting"):
        Node(7, colour="red")


def test_codec_round_trip_and_counters():
    b = encode({"type": "beacon", "id": 2, "ver": 3})
    assert decode(IR, b) == ({"type": "beacon", "id": 2, "role": "mapping", "ver": 3}, None)
    assert decode(RADIO, b) == (None, "wrong_channel")
    assert decode(IR, b[:-1]) == (None, "truncated")
    n = Node(1)
    n.add_owned_triangle(10, 1, 2, 3)
    n.step([(IR, b), (IR, encode({"type": "beacon", "id": 1})), (RADIO, b"\x09" * 5),
            (RADIO, b"\x03" * 40)])
    s = n.stats()
    assert s["rx"]["beacon"] == 1
    assert s["drop"] == {"truncated": 0, "oversized": 1, "unknown_type": 1, "wrong_channel": 0,
                         "bad_field": 0, "own_id": 1, "bad_triangle": 0, "conflict": 0}


@settings(max_examples=200)
@given(st.lists(st.tuples(st.sampled_from([IR, RADIO, 7]), st.binary(max_size=40),
                          st.integers(0, 255)), max_size=30), st.integers(1, 6))
def test_hostile_bytes_are_counted_never_trusted(msgs, rounds):
    n = Node(1, policy="lrv-e")
    n.add_neighbour(4)
    n.add_owned_triangle(10, 1, 2, 3)
    for _ in range(rounds):
        out = n.step(msgs)
        for chan, data in out.messages():
            assert decode(chan, data)[1] is None  # what it sends is well formed
    s = n.stats()
    handled = sum(s["drop"].values()) + sum(s["rx"].values())
    assert handled == rounds * len(msgs)
    t = n.triangle(10)
    assert t["owned"] and t["corners"][0] == 1  # the deployment is intact
    assert len(n.neighbours()) <= 12 and len(n.triangles()) <= 24
