"""The robot's firmware core (firmware/), one robot at a time, from Python.

``Node`` wraps one ``tp_node`` of the C core built into ``tripatrol._core``:
set it up, deploy it, step it round by round with what it heard, and read
what it knows.  It is for tests, notebooks and hand-wired experiments; the
swarm emulator steps thousands of nodes in C.

    from tripatrol.firmware import Node, IR, RADIO
    a = Node(1, policy="lfv-e")
    a.add_owned_triangle(0, 1, 2, 3)           # deployment
    out = a.step([(IR, beacon_bytes, 64)])      # one round: what it heard
    out.ir, out.radio, out.move                 # what it sends, where to go
    a.triangles(), a.neighbours(), a.stats()

``decode`` and ``encode`` expose the wire codec (protocol/messages.json).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Optional, Sequence

from .._core import ffi, lib
from ..cnames import names, strerror
from ..errors import TripatrolError
from ..policies import policy_id

IR = lib.TP_CHAN_IR
RADIO = lib.TP_CHAN_RADIO
ROBOT_NONE = lib.TP_ROBOT_NONE
TRI_NONE = lib.TP_TRI_NONE
AGE_NEVER = lib.TP_AGE_NEVER

# the names are the C's (cnames): the protocol's from protocol/*.json, the
# core's ignore reasons from stats.h
MSG_TYPES = {code: ffi.string(lib.tp_msg_type_name(code)).decode()
             for code in range(1, lib.TP_MSG_TYPES)}
MSG_CODES = {v: k for k, v in MSG_TYPES.items()}
#: tp_drop, index = reason code (0 = accepted)
DROP_REASONS = names(lib.tp_drop_name, lib.TP_DROP_COUNT)
#: tp_ignore
IGNORE_REASONS = names(lib.tp_ignore_name, lib.TP_IGN_COUNT)
REPLY_STATUS = names(lib.tp_reply_status_name, lib.TP_REPLY_STATUSES)
PATROLLER_STATES = names(lib.tp_pat_state_name, lib.TP_PAT_STATES)
ROLES = {"mapping": lib.TP_ROLE_MAPPING, "patroller": lib.TP_ROLE_PATROLLER}


_CFG_KEYS = ("nbr_timeout", "announce_period", "publish_repeat", "reply_timeout", "max_retries",
             "cache_ttl", "cache_hold", "backoff", "locate_wait", "first_round", "seed")


@dataclass
class Outbox:
    """What a robot sends in one round, and (patroller) where it goes."""
    ir: bytes
    radio: list
    move: Optional[dict] = None

    def messages(self):
        """(channel, bytes) of everything sent, IR first."""
        out = [(IR, self.ir)] if self.ir else []
        return out + [(RADIO, r) for r in self.radio]


def _move(m) -> dict:
    return {"from": m.__getattribute__("from"), "to": m.to, "side_a": m.side_a,
            "side_b": m.side_b, "apex": m.apex, "owner": m.owner}


class Node:
    """One robot running the firmware core."""

    def __init__(self, robot_id: int, role: str = "mapping", policy: str = "lfv-e", **cfg):
        if role not in ROLES:
            raise TripatrolError(f"unknown role {role!r} (mapping or patroller)")
        self._node = ffi.new("tp_node *")
        self._cfg = ffi.new("tp_node_cfg *")
        self._out = ffi.new("tp_outbox *")
        lib.tp_node_cfg_default(self._cfg, int(robot_id), ROLES[role])
        self._cfg.policy = policy_id(policy)
        for k, v in cfg.items():
            if k not in _CFG_KEYS:
                raise TripatrolError(f"unknown node setting {k!r} (one of {', '.join(_CFG_KEYS)})")
            setattr(self._cfg, k, int(v))
        rc = lib.tp_node_init(self._node, self._cfg)
        if rc != lib.TP_NODE_OK:
            raise TripatrolError(f"robot {robot_id}: bad configuration ({strerror(lib.tp_node_strerror, rc)})")
        self.id = int(robot_id)
        self.role = role
        self._keep = []  # buffers the current inbox points into

    # ---- deployment ------------------------------------------------------
    def add_neighbour(self, robot_id: int) -> None:
        """A triangulation neighbour (a side), before the first round."""
        self._check(lib.tp_node_add_neighbour(self._node, int(robot_id)),
                    f"neighbour {robot_id}")

    def add_owned_triangle(self, tri: int, a: int, b: int, c: int) -> None:
        """Triangle `tri` (global id) with corners a, b, c, one of them this
        robot, is owned by this robot."""
        self._check(lib.tp_node_add_owned_triangle(self._node, int(tri), int(a), int(b), int(c)),
                    f"triangle {tri}")

    def _check(self, rc: int, what: str) -> None:
        if rc != lib.TP_NODE_OK:
            raise TripatrolError(f"robot {self.id}: {what}: {strerror(lib.tp_node_strerror, rc)}")

    # ---- the round -------------------------------------------------------
    def step(self, heard: Iterable[Sequence] = (), moved: bool = False) -> Outbox:
        """One round.  heard: (channel, bytes[, bearing]) of every message
        heard since the last round (bearing 0..255 for IR)."""
        heard = list(heard)
        rx = ffi.new("tp_rx[]", max(len(heard), 1))
        keep = []
        for i, h in enumerate(heard):
            chan, data = h[0], bytes(h[1])
            buf = ffi.new("uint8_t[]", data or b"\0")
            keep.append(buf)
            rx[i].data = buf
            rx[i].len = len(data)
            rx[i].chan = int(chan)
            rx[i].bearing = int(h[2]) & 0xFF if len(h) > 2 else 0
        inbox = ffi.new("tp_inbox *")
        inbox.rx = rx
        inbox.n = len(heard)
        inbox.moved = 1 if moved else 0
        lib.tp_node_step(self._node, inbox, self._out)
        o = self._out
        radio = [bytes(ffi.buffer(o.radio[i], o.radio_len[i])) for i in range(o.n_radio)]
        return Outbox(ir=bytes(ffi.buffer(o.ir, o.ir_len)), radio=radio,
                      move=_move(o.move) if o.has_move else None)

    # ---- looking inside ---------------------------------------------------
    @property
    def now(self) -> int:
        return int(lib.tp_node_now(self._node))

    @property
    def rounds(self) -> int:
        return int(self._node.rounds)

    @property
    def ver(self) -> int:
        return int(self._node.ver)

    def stats(self) -> dict:
        """Every counter: rx/tx per message type, drop and ignore per reason
        (by name), and the rest as they are named in tp_stats."""
        s = lib.tp_node_stats(self._node)
        out = {"rx": {MSG_TYPES[t]: s.rx[t] for t in MSG_TYPES},
               "tx": {MSG_TYPES[t]: s.tx[t] for t in MSG_TYPES},
               "drop": {DROP_REASONS[i]: s.drop[i] for i in range(1, len(DROP_REASONS))},
               "ignore": {IGNORE_REASONS[i]: s.ignore[i] for i in range(len(IGNORE_REASONS))}}
        for name in dir(s):
            if name not in ("rx", "tx", "drop", "ignore"):
                out[name] = int(getattr(s, name))
        return out

    def neighbours(self) -> list:
        info = ffi.new("tp_nbr_info *")
        out = []
        for i in range(lib.tp_node_nbr_count(self._node)):
            lib.tp_node_nbr_info(self._node, i, info)
            out.append({"id": info.id, "age": info.age, "bearing": info.bearing,
                        "side": bool(info.side), "alive": bool(info.alive),
                        "role": "patroller" if info.role else "mapping", "ver": info.ver})
        return out

    def triangles(self) -> list:
        """Every triangle record: id, owner, corners, owned/valid/member,
        age (None if never visited), visits; owned ones also the triangle
        across each side and the edge copies."""
        return [self._tri(i) for i in range(lib.tp_node_tri_count(self._node))]

    def triangle(self, tri: int) -> Optional[dict]:
        i = lib.tp_node_tri_find(self._node, int(tri))
        return None if i < 0 else self._tri(i)

    def valid_triangles(self) -> set:
        return {t["id"] for t in self.triangles() if t["valid"]}

    def _tri(self, i: int) -> dict:
        t = ffi.new("tp_tri_info *")
        lib.tp_node_tri_info(self._node, i, t)
        d = {"id": t.id, "owner": t.owner, "corners": tuple(t.v), "owned": bool(t.owned),
             "valid": bool(t.valid), "member": bool(t.member),
             "age": None if t.age == AGE_NEVER else t.age, "visits": t.visits}
        if t.owned:
            d["across"] = [None if x == TRI_NONE else x for x in t.across]
            d["edge_age"] = [None if x == AGE_NEVER else x for x in t.edge_age]
            d["edge_uses"] = list(t.edge_uses)
        return d

    def patroller(self) -> dict:
        p = lib.tp_node_patroller(self._node)
        none = lambda x: None if x == TRI_NONE else x
        return {"state": PATROLLER_STATES[p.state], "seq": p.seq, "arrived": bool(p.arrived),
                "cur": none(p.cur), "cur_owner": None if p.cur_owner == ROBOT_NONE else p.cur_owner,
                "tries": p.tries, "last_status": REPLY_STATUS[p.last_status]
                if p.last_status < len(REPLY_STATUS) else p.last_status}


# ---- the wire codec ---------------------------------------------------------

def decode(chan: int, data: bytes):
    """Decode one message heard on `chan`: (fields dict, None) or (None,
    drop reason name)."""
    data = bytes(data)
    m = ffi.new("tp_msg *")
    buf = ffi.new("uint8_t[]", data or b"\0")
    d = lib.tp_wire_decode(int(chan), buf, len(data), m)
    if d != lib.TP_DROP_NONE:
        return None, DROP_REASONS[d]
    return _fields(m), None


def _fields(m) -> dict:
    t = MSG_TYPES[m.type]
    if t == "beacon":
        b = m.u.beacon
        return {"type": t, "id": b.id, "role": "patroller" if b.role else "mapping", "ver": b.ver}
    if t == "owner":
        o = m.u.owner
        return {"type": t, "n": o.n, "sender": o.sender, "ver": o.ver,
                "rec": [{"tri": r.tri, "a": r.a, "b": r.b, "age": r.age, "visits": r.visits}
                        for r in o.rec[0:o.n]]}
    if t == "request":
        q = m.u.request
        return {"type": t, "patroller": q.patroller, "owner": q.owner, "seq": q.seq,
                "arrived": q.arrived, "tri": q.tri, "from": getattr(q, "from"), "since": q.since}
    r = m.u.reply
    d = {"type": t, "owner": r.owner, "patroller": r.patroller, "seq": r.seq, "tri": r.tri,
         "status": REPLY_STATUS[r.status]}
    if t == "reply":
        d.update(next=r.next, next_owner=r.next_owner, side_a=r.side_a, side_b=r.side_b, apex=r.apex)
    return d


def encode(fields: dict) -> bytes:
    """Encode a message given as decode() returns it; TripatrolError when a
    field breaks the protocol's rules."""
    m = ffi.new("tp_msg *")
    t = fields["type"]
    if t not in MSG_CODES:
        raise TripatrolError(f"unknown message type {t!r}")
    m.type = MSG_CODES[t]
    if t == "beacon":
        m.u.beacon.id = fields["id"]
        m.u.beacon.role = ROLES[fields.get("role", "mapping")]
        m.u.beacon.ver = fields.get("ver", 0)
    elif t == "owner":
        recs = fields["rec"]
        if not 1 <= len(recs) <= lib.TP_WIRE_OWNER_RECS_MAX:
            raise TripatrolError(f"an owner message holds 1 to {lib.TP_WIRE_OWNER_RECS_MAX} records")
        m.u.owner.sender = fields["sender"]
        m.u.owner.ver = fields.get("ver", 0)
        m.u.owner.n = len(recs)
        for i, r in enumerate(recs):
            for k in ("tri", "a", "b", "age", "visits"):
                setattr(m.u.owner.rec[i], k, r[k])
    elif t == "request":
        q = m.u.request
        q.patroller, q.owner, q.seq, q.tri = fields["patroller"], fields["owner"], fields["seq"], fields["tri"]
        q.arrived = int(fields.get("arrived", 0))
        setattr(q, "from", fields.get("from", TRI_NONE))
        q.since = fields.get("since", 0)
    else:
        r = m.u.reply
        r.owner, r.patroller, r.seq, r.tri = fields["owner"], fields["patroller"], fields["seq"], fields["tri"]
        r.status = REPLY_STATUS.index(fields.get("status", "ok"))
        r.next = fields.get("next", TRI_NONE)
        for k in ("next_owner", "side_a", "side_b", "apex"):
            setattr(r, k, fields.get(k, ROBOT_NONE))
    buf = ffi.new("uint8_t[]", 64)
    n = lib.tp_wire_encode(m, buf, 64)
    if n == 0:
        raise TripatrolError(f"{t} message breaks the protocol: {fields}")
    return bytes(ffi.buffer(buf, n))


__all__ = ["Node", "Outbox", "decode", "encode", "IR", "RADIO", "ROBOT_NONE", "TRI_NONE",
           "AGE_NEVER", "DROP_REASONS", "IGNORE_REASONS", "REPLY_STATUS", "MSG_TYPES"]
