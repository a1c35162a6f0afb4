"""Robots wired together by hand, for the firmware tests (tests/test_firmware_*.py).

A ``Net`` holds mapping robots at points and patrollers in triangles, each a
``tripatrol.firmware.Node``.  Every round each robot hears what the robots
linked to it sent in the previous round: IR beacons from its triangulation
neighbours (a patroller: from the corners of its triangle), radio from
everyone.  ``kill`` silences a robot; a patroller's move takes
``move_rounds`` rounds, then it hears its new triangle's corners.

``grid`` lays out the triangles of ``tripatrol.graph.grid_dual(w, h)`` with
the same numbering, so a trajectory can be compared with ``run_graph``.
"""
from __future__ import annotations

import math
from collections import deque

from tripatrol.firmware import IR, RADIO, Node


def grid(w: int, h: int):
    """Points and triangles of grid_dual(w, h): square (x, y) is cut from
    its bottom-left to its top-right corner into a lower triangle 2*(y*w+x)
    (bottom and right sides) and an upper one 2*(y*w+x)+1 (top and left)."""
    pts = [(x, y) for y in range(h + 1) for x in range(w + 1)]
    idx = lambda x, y: y * (w + 1) + x
    tris = []
    for y in range(h):
        for x in range(w):
            bl, br, tl, tr = idx(x, y), idx(x + 1, y), idx(x, y + 1), idx(x + 1, y + 1)
            tris.append((bl, br, tr))  # lower
            tris.append((bl, tr, tl))  # upper
    return pts, tris


def owners(tris):
    """Ownership with adjacent owners joined by a side (as env/ownership.py):
    each triangle points at a side, none interior pointed at twice."""
    side = {}
    for t, c in enumerate(tris):
        for j in range(3):
            key = frozenset((c[(j + 1) % 3], c[(j + 2) % 3]))
            side.setdefault(key, []).append((t, j))
    nbr = [[-1, -1, -1] for _ in tris]
    for occ in side.values():
        if len(occ) == 2:
            (t, j), (u, k) = occ
            nbr[t][j], nbr[u][k] = u, t
    pointed = [-1] * len(tris)
    q = deque()
    for t in range(len(tris)):
        if -1 in nbr[t]:
            pointed[t] = nbr[t].index(-1)
            q.append(t)
    while q:
        p = q.popleft()
        for u in nbr[p]:
            if u >= 0 and pointed[u] < 0:
                pointed[u] = nbr[u].index(p)
                q.append(u)
    return [tris[t][pointed[t]] for t in range(len(tris))], nbr


class Net:
    def __init__(self, pts, tris, policy="lfv-e", ids=None, move_rounds=2, owner_of=None, **cfg):
        self.pts, self.tris = list(pts), [tuple(t) for t in tris]
        self.ids = list(ids) if ids is not None else [100 + 3 * i for i in range(len(pts))]
        own, self.adj = owners(self.tris)
        self.owner_of = list(owner_of) if owner_of is not None else own
        self.sides = {i: set() for i in range(len(pts))}
        for a, b, c in self.tris:
            for x, y in ((a, b), (b, c), (a, c)):
                self.sides[x].add(y)
                self.sides[y].add(x)
        self.nodes = {}
        for i in range(len(pts)):
            n = Node(self.ids[i], policy=policy, **cfg)
            for j in sorted(self.sides[i]):
                n.add_neighbour(self.ids[j])
            self.nodes[i] = n
        for t, (a, b, c) in enumerate(self.tris):
            self.nodes[self.owner_of[t]].add_owned_triangle(t, self.ids[a], self.ids[b], self.ids[c])
        self.alive = {i: True for i in self.nodes}
        self.out = {}
        self.pat = {}  # key -> dict(tri, target, left, moved, trajectory)
        self.move_rounds = move_rounds
        self.round = 0

    def add_patroller(self, start_tri: int, robot_id: int = 40000, **cfg) -> str:
        key = f"p{robot_id}"
        self.nodes[key] = Node(robot_id, role="patroller", **cfg)
        self.alive[key] = True
        self.pat[key] = {"tri": start_tri, "target": None, "left": 0, "moved": False,
                         "trajectory": [start_tri]}
        return key

    def kill(self, key) -> None:
        self.alive[key] = False

    def _pos(self, key):
        if key in self.pat:
            a, b, c = (self.pts[i] for i in self.tris[self.pat[key]["tri"]])
            return ((a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3)
        return self.pts[key]

    def _ir_link(self, frm, to) -> bool:
        if frm in self.pat and to in self.pat:
            return False
        if frm in self.pat or to in self.pat:
            p, m = (frm, to) if frm in self.pat else (to, frm)
            return m in self.tris[self.pat[p]["tri"]]
        return to in self.sides[frm]

    def _bearing(self, frm, to) -> int:
        (fx, fy), (tx, ty) = self._pos(frm), self._pos(to)
        return int(math.floor(math.atan2(fy - ty, fx - tx) / (2 * math.pi) * 256 + 256.5)) & 255

    def step(self, rounds: int = 1) -> None:
        for _ in range(rounds):
            heard = {k: [] for k in self.nodes}
            for frm, o in self.out.items():
                if not self.alive[frm]:
                    continue
                for to in self.nodes:
                    if to == frm or not self.alive[to]:
                        continue
                    if o.ir and self._ir_link(frm, to):
                        heard[to].append((IR, o.ir, self._bearing(frm, to)))
                    heard[to].extend((RADIO, r) for r in o.radio)
            new = {}
            for k, n in self.nodes.items():
                if not self.alive[k]:
                    continue
                moved = False
                if k in self.pat and self.pat[k]["moved"]:
                    moved, self.pat[k]["moved"] = True, False
                new[k] = n.step(heard[k], moved=moved)
                if k in self.pat and new[k].move is not None:
                    self.pat[k]["target"] = new[k].move["to"]
                    self.pat[k]["left"] = self.move_rounds
            self.out = new
            for p in self.pat.values():
                if p["left"] > 0:
                    p["left"] -= 1
                    if p["left"] == 0:
                        p["tri"] = p["target"]
                        p["moved"] = True
                        p["trajectory"].append(p["tri"])
            self.round += 1

    def run_until_moves(self, key: str, moves: int, limit: int = 100000) -> list:
        traj = self.pat[key]["trajectory"]
        while len(traj) < moves + 1 and self.round < limit:
            self.step()
        return traj[:moves + 1]

    def valid_at(self, i) -> set:
        return self.nodes[i].valid_triangles()
