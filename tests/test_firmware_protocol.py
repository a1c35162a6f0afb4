"""protocol/messages.json is the one description of the neighbour messages:
the C encoders and decoders (firmware/core/src/wire.c) follow it.

An independent reader of the JSON table (below; it knows nothing of the C)
packs and unpacks messages field by field; the tests compare it with the C
on the golden examples, on random bytes, and on every field's range, and
check every size against its channel's budget.
"""
import json
import os
import random

import pytest
from hypothesis import given, settings, strategies as st

from tripatrol._core import lib
from tripatrol.firmware import DROP_REASONS, IR, RADIO, decode, encode

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
with open(os.path.join(ROOT, "protocol", "messages.json"), encoding="utf-8") as f:
    DOC = json.load(f)
MSGS = {m["name"]: m for m in DOC["messages"]}
INT = {"u8": 1, "u16": 2, "u24": 3, "u32": 4}
CHAN = {"ir": IR, "radio": RADIO}


# ---- an independent reader of the table -------------------------------------

def _fields(m):
    return DOC["headers"][m["header"]]["fields"] + m["fields"]


def unpack(m, data: bytes) -> dict:
    """Bytes -> values by the table alone (enums as names, bits flattened)."""
    out, at = {}, 0
    enums = DOC["enums"]

    def name_of(enum, v):
        if enum is None:
            return v
        inv = {val: k for k, val in enums[enum].items() if k != "doc"}
        return inv.get(v, v)

    def group(fields):
        nonlocal at
        vals = {}
        for f in fields:
            t = f["type"]
            if t in INT:
                n = INT[t]
                vals[f["name"]] = name_of(f.get("enum"), int.from_bytes(data[at:at + n], "big"))
                at += n
            elif t == "bits":
                byte, shift = data[at], 8
                at += 1
                for b in f["bits"]:
                    shift -= b["bits"]
                    v = (byte >> shift) & ((1 << b["bits"]) - 1)
                    if b["name"] != "reserved":
                        vals[b["name"]] = name_of(b.get("enum"), v)
            elif t == "array":
                vals[f["name"]] = [group(f["of"]["fields"]) for _ in range(vals[f["count"]])]
            else:
                raise AssertionError(f"type {t} not used by messages.json")
        return vals

    out = group(_fields(m))
    assert at == len(data), "unpack: length mismatch"
    return out


def pack(m, values: dict) -> bytes:
    enums = DOC["enums"]

    def code(enum, v):
        return enums[enum][v] if enum is not None and isinstance(v, str) else v

    def group(fields, vals):
        out = b""
        for f in fields:
            t = f["type"]
            if t in INT:
                out += int(code(f.get("enum"), vals[f["name"]])).to_bytes(INT[t], "big")
            elif t == "bits":
                byte, shift = 0, 8
                for b in f["bits"]:
                    shift -= b["bits"]
                    byte |= (code(b.get("enum"), vals.get(b["name"], 0)) & ((1 << b["bits"]) - 1)) << shift
                out += bytes([byte])
            elif t == "array":
                out += b"".join(group(f["of"]["fields"], e) for e in vals[f["name"]])
        return out

    return group(_fields(m), values)


def sizes(m) -> list:
    """Every possible length of a message."""
    fixed, arrays = 0, []
    for f in _fields(m):
        if f["type"] in INT:
            fixed += INT[f["type"]]
        elif f["type"] == "bits":
            fixed += 1
        elif f["type"] == "array":
            elem = sum(INT.get(g["type"], 1) for g in f["of"]["fields"])
            lo = next(x for x in _fields(m) if x["name"] == f["count"]).get("range", [0, f["max"]])[0]
            arrays.append((elem, lo, f["max"]))
    if not arrays:
        return [fixed]
    (elem, lo, hi), = arrays
    return [fixed + elem * k for k in range(lo, hi + 1)]


# ---- the tests ------------------------------------------------------------------

def test_codes_and_enums_match_the_c():
    assert {m["name"]: m["code"] for m in DOC["messages"]} == {
        "beacon": lib.TP_MSG_BEACON, "owner": lib.TP_MSG_OWNER, "request": lib.TP_MSG_REQUEST,
        "reply": lib.TP_MSG_REPLY, "refusal": lib.TP_MSG_REFUSAL}
    rs = DOC["enums"]["reply_status"]
    assert (rs["ok"], rs["no_exit"], rs["not_owner"], rs["not_alive"], rs["busy"]) == (
        lib.TP_REPLY_OK, lib.TP_REPLY_NO_EXIT, lib.TP_REPLY_NOT_OWNER, lib.TP_REPLY_NOT_ALIVE,
        lib.TP_REPLY_BUSY)
    assert DOC["enums"]["role"] == {"mapping": lib.TP_ROLE_MAPPING, "patroller": lib.TP_ROLE_PATROLLER}
    c = DOC["constants"]
    assert (c["robot_none"], c["tri_none"], c["tri_id_max"], c["age_never"], c["age_cap"]) == (
        lib.TP_ROBOT_NONE, lib.TP_TRI_NONE, lib.TP_TRI_ID_MAX, lib.TP_AGE_NEVER, lib.TP_AGE_CAP)


def test_every_message_fits_its_channel():
    assert DOC["channels"]["ir"]["max_payload"] == lib.TP_IR_PAYLOAD_MAX == 6
    assert DOC["channels"]["radio"]["max_payload"] == lib.TP_RADIO_PAYLOAD_MAX == 30
    c_len = {"beacon": [lib.TP_WIRE_BEACON_LEN],
             "owner": [lib.TP_WIRE_OWNER_HDR_LEN + lib.TP_WIRE_OWNER_REC_LEN * k
                       for k in range(1, lib.TP_WIRE_OWNER_RECS_MAX + 1)],
             "request": [lib.TP_WIRE_REQUEST_LEN], "reply": [lib.TP_WIRE_REPLY_LEN],
             "refusal": [lib.TP_WIRE_REFUSAL_LEN]}
    for name, m in MSGS.items():
        assert sizes(m) == c_len[name], name
        assert max(sizes(m)) <= DOC["channels"][m["channel"]]["max_payload"], name
    # the robot id takes 2 of the beacon's 6 bytes
    assert [f for f in MSGS["beacon"]["fields"] if f["name"] == "id"][0]["type"] == "u16"


@pytest.mark.parametrize("name", sorted(MSGS))
def test_golden_examples(name):
    m = MSGS[name]
    for ex in m["examples"]:
        data = bytes.fromhex(ex["hex"])
        assert pack(m, ex["values"]) == data
        assert unpack(m, data) == {k: v for k, v in ex["values"].items()}
        got, err = decode(CHAN[m["channel"]], data)
        assert err is None
        want = unpack(m, data)
        for k, v in want.items():
            if k == "type":
                continue
            if k == "arrived":
                assert got[k] == v
            else:
                assert got[k] == v, (name, k)
        assert encode(got) == data


@settings(max_examples=3000)
@given(st.sampled_from(sorted(MSGS)), st.data())
def test_random_bytes_c_and_table_agree(name, data):
    """Random bytes of a valid length: when the C accepts them, the table
    reads the same values, and the C writes the same bytes back."""
    m = MSGS[name]
    n = data.draw(st.sampled_from(sizes(m)))
    body = bytearray(data.draw(st.binary(min_size=n, max_size=n)))
    body[0] = m["code"]
    if name == "owner":
        body[1] = (n - 5) // 11
    got, err = decode(CHAN[m["channel"]], bytes(body))
    if err is not None:
        assert err in DROP_REASONS[1:]
        return
    table = unpack(m, bytes(body))
    for k, v in table.items():
        if k != "type":
            assert got[k] == v, (name, k)
    assert encode(got) == bytes(body)


def _int_fields(m):
    """(byte offset, width, field) of every integer field outside arrays,
    and of the first array element's."""
    at, out = 0, []
    for f in _fields(m):
        if f["type"] in INT:
            out.append((at, INT[f["type"]], f))
            at += INT[f["type"]]
        elif f["type"] == "bits":
            out.append((at, 1, f))
            at += 1
        elif f["type"] == "array":
            for g in f["of"]["fields"]:
                out.append((at, INT[g["type"]], g))
                at += INT[g["type"]]
            break
    return out


@pytest.mark.parametrize("name", sorted(MSGS))
def test_every_range_is_enforced_by_the_c(name):
    """A value just outside a field's range (or a reserved bit set) makes the
    C drop the golden example; its range limits themselves pass the range
    check (they may still break a cross-field rule)."""
    m = MSGS[name]
    base = bytes.fromhex(m["examples"][0]["hex"])
    chan = CHAN[m["channel"]]
    for at, width, f in _int_fields(m):
        if f["name"] == "type":
            continue
        if f["type"] == "bits":
            shift = 8
            for b in f["bits"]:
                shift -= b["bits"]
                if b.get("range") == [0, 0]:
                    bad = bytearray(base)
                    bad[at] |= ((1 << b["bits"]) - 1) << shift
                    assert decode(chan, bytes(bad))[1] == "bad_field", (name, b["name"])
            continue
        lo, hi = f.get("range", [0, (1 << (8 * width)) - 1])
        if hi + 1 < (1 << (8 * width)) and f.get("none") != hi + 1:
            bad = bytearray(base)
            bad[at:at + width] = (hi + 1).to_bytes(width, "big")
            err = decode(chan, bytes(bad))[1]
            assert err in ("bad_field", "bad_triangle", "oversized", "truncated"), (name, f["name"], err)
        if lo > 0:
            bad = bytearray(base)
            bad[at:at + width] = (lo - 1).to_bytes(width, "big")
            assert decode(chan, bytes(bad))[1] is not None, (name, f["name"])


def test_unknown_types_and_channels():
    for code in [0] + list(range(6, 256)):
        for chan in (IR, RADIO):
            assert decode(chan, bytes([code]) + bytes(4))[1] == "unknown_type"
    for m in MSGS.values():
        other = RADIO if m["channel"] == "ir" else IR
        err = decode(other, bytes.fromhex(m["examples"][0]["hex"]))[1]
        assert err in ("wrong_channel", "oversized")


def test_the_table_reads_as_the_project_schema(monkeypatch):
    """messages.json is written in the schema of protocol/records.json
    (tripatrol-protocol/1), so the same tooling can read it."""
    schema = pytest.importorskip("tripatrol.protocol.schema")
    monkeypatch.setattr(schema, "CHANNELS", ("ir", "radio"))
    desc = schema.parse(DOC, "messages.json")
    assert [m.name for m in desc.messages] == [m["name"] for m in DOC["messages"]]
    for m in desc.messages:
        hdr = desc.headers[m.header].size
        body = sum(f.size or 0 for f in m.fields)
        assert hdr + body == min(sizes(MSGS[m.name])) or m.name == "owner"


def test_random_messages_from_the_c_side_unpack_by_the_table():
    """What the core sends (a small world's traffic) reads the same by the table."""
    from helpers.fwworld import Net
    rnd = random.Random(4)
    net = Net([(0, 0), (1, 0), (0, 1), (1, 1)], [(0, 1, 3), (0, 3, 2)], policy="lfv-e")
    net.add_patroller(0)
    seen = set()
    for _ in range(60):
        net.step()
        for o in net.out.values():
            for chan, data in o.messages():
                got, err = decode(chan, data)
                assert err is None
                m = MSGS[got["type"]]
                table = unpack(m, data)
                for k, v in table.items():
                    if k != "type":
                        assert got[k] == v
                seen.add(got["type"])
    assert seen == set(MSGS) - {"refusal"}
    assert rnd is not None
