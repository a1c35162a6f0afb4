"""Check the C core against a protocol description.

Python is made from protocol/records.json; the C encoders and decoders
(firmware/log/src/logcodec.c, logcan.c) are written by hand and *checked*
here against the same file, through cffi (their constants, enums and
structs are generated from it: tools/gen_protocol.py):

- type codes, fixed sizes, the minimum and maximum length of every record;
- that every field of the description is a member of the C struct of the
  same name (``bits`` sub-fields are members of their own, a ``str`` field
  X is X[] with X_len);
- field offsets: every scalar of a record is changed in turn, and the
  bytes the C encoder changes must be the bytes the description gives that
  field;
- the golden vectors of the description ("examples"), both ways: C encodes
  the values to the given bytes and decodes the bytes to the values;
- random well-formed records both ways (Python encodes, C decodes, and the
  other way round), and single-field violations of every rule rejected by
  both;
- enum values against the C enums they mirror, the CAN identifier layout,
  the framing constants and the protocol version and hash.

``check_c(proto)`` returns the list of problems (empty: C agrees).  Tests
call it on the real description and on mutated copies of it, which must
fail.  Test code, not part of the package: it reads the firmware headers of
the repository.
"""
from __future__ import annotations

import glob
import os
import random
import re
from typing import Any, Callable, Optional

from tripatrol._core import ffi, lib
from tripatrol.protocol import Protocol
from tripatrol.protocol.schema import INT_TYPES, Field, Group, Message

from . import ROOT as _ROOT

# the firmware headers, by part (core, log, ...): firmware/<part>/include/tripatrol
INCLUDES = sorted(glob.glob(os.path.join(_ROOT, "firmware", "*", "include", "tripatrol")))

# which C enum each enum of the description mirrors: header, enum tag, prefix,
# enumerators that are not values (sentinels)
C_ENUMS = {
    "event_kind": ("proto_core.h", "tp_event_kind", "TP_EV_", ()),
    "drop_reason": ("proto_core.h", "tp_drop", "TP_DROP_", ("NONE", "COUNT")),
    "role": ("proto_core.h", "tp_role", "TP_ROLE_", ()),
    "patroller_state": ("proto_core.h", "tp_pat_state", "TP_PAT_", ("STATES",)),
    "level": ("proto_records.h", "tp_log_level", "TP_LOG_", ()),
    "ack_status": ("proto_records.h", "tp_log_ack_status", "TP_LOG_ACK_", ()),
    "loader_mode": ("proto_records.h", "tp_log_loader_mode", "TP_LOG_LOADER_", ("MODES",)),
    "can_kind": ("proto_records.h", "tp_can_kind", "TP_CAN_", ()),
}


def c_enum(header: str, tag: str, prefix: str, skip=()) -> dict[str, int]:
    """Enumerators NAME = value of `enum tag { ... }` in a firmware header,
    as {lower-case name without prefix: value}."""
    path = next((os.path.join(d, header) for d in INCLUDES
                 if os.path.exists(os.path.join(d, header))), header)
    with open(path, encoding="utf-8") as f:
        text = re.sub(r"/\*.*?\*/", "", f.read(), flags=re.S)
    m = re.search(r"enum\s+" + re.escape(tag) + r"\s*\{(.*?)\}", text, flags=re.S)
    if not m:
        return {}
    out = {}
    for name, value in re.findall(r"(" + re.escape(prefix) + r"\w+)\s*=\s*(\d+)", m.group(1)):
        short = name[len(prefix):]
        if short not in skip:
            out[short.lower()] = int(value)
    return out


# ---- values: generating, normalising ----------------------------------------------

def _enum_int(proto: Protocol, enum: Optional[str], v):
    if isinstance(v, str) and enum:
        return proto.desc.enums[enum][v]
    return v


def normalise(proto: Protocol, m: Message, values: dict) -> dict:
    """values with enum names replaced by their numbers and bit fields
    nested (they may be given flat, as in the C structs), for comparing."""
    def norm_group(fields: list[Field], vals: dict) -> dict:
        vals = dict(vals)
        for f in fields:
            if f.type == "bits" and f.name not in vals:
                vals[f.name] = {b.name: vals.pop(b.name, 0) for b in f.bits}
        out = {}
        for f in fields:
            v = vals.get(f.name)
            if f.type in INT_TYPES:
                out[f.name] = _enum_int(proto, f.enum, v)
            elif f.type == "bits":
                out[f.name] = {b.name: _enum_int(proto, b.enum, v[b.name]) for b in f.bits}
            elif f.type == "array" and isinstance(f.of, Group):
                out[f.name] = [norm_group(f.of.fields, e) for e in v]
            elif f.type == "array":
                out[f.name] = list(v)
            elif f.type == "bytes" and isinstance(v, list):
                out[f.name] = bytes(v)  # a golden vector gives bytes as a list of numbers
            else:
                out[f.name] = v
        return out
    fields = proto.desc.headers[m.header].fields + m.fields
    return norm_group(fields, values)


def _int_bounds(f_type: str, rng) -> tuple[int, int]:
    nbytes, signed = INT_TYPES[f_type]
    lo, hi = (-(1 << (8 * nbytes - 1)), (1 << (8 * nbytes - 1)) - 1) if signed else (0, (1 << (8 * nbytes)) - 1)
    if rng:
        lo, hi = max(lo, rng[0]), min(hi, rng[1])
    return lo, hi


def gen_values(proto: Protocol, m: Message, rnd: random.Random, mode: str = "random") -> dict:
    """Well-formed values for message m: mode "random", "min" (counts and
    texts empty, numbers low) or "max" (counts and texts full, numbers high)."""
    def pick(lo, hi):
        return lo if mode == "min" else hi if mode == "max" else rnd.randint(lo, hi)

    def gen_group(fields: list[Field], is_header: bool) -> dict:
        vals: dict[str, Any] = {}
        for f in fields:
            if is_header and f.name == "type":
                vals["type"] = m.code
            elif f.type in INT_TYPES:
                counted = [g for g in fields if g.type == "array" and g.count == f.name]
                if counted:
                    cap = min(g.max for g in counted)
                    lo, hi = _int_bounds(f.type, f.range)
                    vals[f.name] = pick(lo, min(hi, cap))
                else:
                    vals[f.name] = pick(*_int_bounds(f.type, f.range))
            elif f.type == "bits":
                sub = {}
                for b in f.bits:
                    lo, hi = b.range if b.range else (0, (1 << b.bits) - 1)
                    sub[b.name] = pick(lo, hi)
                vals[f.name] = sub
            elif f.type == "array":
                n = vals[f.count] if isinstance(f.count, str) else f.count
                if isinstance(f.of, Group):
                    vals[f.name] = [gen_group(f.of.fields, False) for _ in range(n)]
                else:
                    vals[f.name] = [pick(*_int_bounds(f.of, None)) for _ in range(n)]
            elif f.type == "str":
                n = f.length if f.length is not None else pick(0, f.max)
                vals[f.name] = "".join(rnd.choice("abcxyz 0123456789") for _ in range(n))
            elif f.type == "bytes":
                n = f.length if f.length is not None else pick(0, f.max)
                vals[f.name] = bytes(rnd.randrange(256) for _ in range(n))
        return vals

    vals = gen_group(proto.desc.headers[m.header].fields, True)
    vals.update(gen_group(m.fields, False))
    return vals


# ---- values <-> C structs --------------------------------------------------------------

def _is_cmd(m: Message) -> bool:
    return m.channel == "command"


def _c_fill(proto: Protocol, cobj, fields: list[Field], vals: dict, problems: list, where: str) -> None:
    for f in fields:
        v = vals[f.name]
        try:
            if f.type in INT_TYPES:
                setattr(cobj, f.name, _enum_int(proto, f.enum, v))
            elif f.type == "bits":
                for b in f.bits:
                    setattr(cobj, b.name, _enum_int(proto, b.enum, v[b.name]))
            elif f.type == "array":
                arr = getattr(cobj, f.name)
                for i, e in enumerate(v):
                    if isinstance(f.of, Group):
                        _c_fill(proto, arr[i], f.of.fields, e, problems, f"{where}.{f.name}[{i}]")
                    else:
                        arr[i] = e
            elif f.type in ("str", "bytes"):
                data = v.encode("utf-8") if isinstance(v, str) else bytes(v)
                arr = getattr(cobj, f.name)
                ffi.memmove(arr, data, len(data))
                if f.length is None:
                    setattr(cobj, f.name + "_len", len(data))
        except (AttributeError, IndexError, OverflowError, TypeError) as e:
            problems.append(f"{where}.{f.name}: no matching C member ({e})")


def _c_read(proto: Protocol, cobj, fields: list[Field], vals_shape: Optional[dict] = None) -> dict:
    out: dict[str, Any] = {}
    for f in fields:
        if f.type in INT_TYPES:
            out[f.name] = int(getattr(cobj, f.name))
        elif f.type == "bits":
            out[f.name] = {b.name: int(getattr(cobj, b.name)) for b in f.bits}
        elif f.type == "array":
            n = out[f.count] if isinstance(f.count, str) else f.count
            arr = getattr(cobj, f.name)
            if isinstance(f.of, Group):
                out[f.name] = [_c_read(proto, arr[i], f.of.fields) for i in range(n)]
            else:
                out[f.name] = [int(arr[i]) for i in range(n)]
        elif f.type in ("str", "bytes"):
            n = f.length if f.length is not None else int(getattr(cobj, f.name + "_len"))
            data = bytes(ffi.buffer(getattr(cobj, f.name), n))
            out[f.name] = data.decode("utf-8", "replace") if f.type == "str" else data
    return out


def c_encode(proto: Protocol, m: Message, values: dict, problems: Optional[list] = None) -> bytes:
    """Encode values with the C encoder (b"" when C refuses)."""
    problems = problems if problems is not None else []
    ctype = "tp_log_cmd *" if _is_cmd(m) else "tp_log_rec *"
    rec = ffi.new(ctype)
    _c_fill(proto, rec, proto.desc.headers[m.header].fields, values, problems, m.name)
    if m.fields:
        try:
            body = getattr(rec.u, m.name)
        except AttributeError:
            problems.append(f"{m.name}: the C union has no member {m.name!r}")
            return b""
        _c_fill(proto, body, m.fields, values, problems, m.name)
    buf = ffi.new("uint8_t[]", 512)
    fn = lib.tp_log_cmd_encode if _is_cmd(m) else lib.tp_log_encode
    n = fn(rec, buf, 512)
    return bytes(ffi.buffer(buf, n))


def c_decode(proto: Protocol, m: Message, data: bytes) -> tuple[int, Optional[dict]]:
    """(status, values) from the C decoder; values None unless TP_LOG_OK."""
    ctype = "tp_log_cmd *" if _is_cmd(m) else "tp_log_rec *"
    rec = ffi.new(ctype)
    fn = lib.tp_log_cmd_decode if _is_cmd(m) else lib.tp_log_decode
    rc = fn(data, len(data), rec)
    if rc != lib.TP_LOG_OK:
        return rc, None
    vals = _c_read(proto, rec, proto.desc.headers[m.header].fields)
    if m.fields:
        vals.update(_c_read(proto, getattr(rec.u, m.name), m.fields))
    return rc, vals


# ---- field offsets -----------------------------------------------------------------

def _leaves(fields: list[Field], vals: dict, path=()) -> list[tuple]:
    """Paths of the scalars of a value set that can be changed in place."""
    out = []
    for f in fields:
        if f.type in INT_TYPES and f.name != "type":
            out.append(path + (f.name,))
        elif f.type == "bits":
            out += [path + (f.name, b.name) for b in f.bits if not b.range]
        elif f.type == "array":
            for i, e in enumerate(vals[f.name]):
                if isinstance(f.of, Group):
                    out += _leaves(f.of.fields, e, path + (f.name, i))
                else:
                    out.append(path + (f.name, i))
    return out


def _get(vals, path):
    for p in path:
        vals = vals[p]
    return vals


def _set(vals, path, v):
    for p in path[:-1]:
        vals = vals[p]
    vals[path[-1]] = v


def _counted(fields: list[Field]) -> set[str]:
    out = set()
    for f in fields:
        if f.type == "array":
            if isinstance(f.count, str):
                out.add(f.count)
            if isinstance(f.of, Group):
                out |= _counted(f.of.fields)
    return out


def _diff(a: bytes, b: bytes) -> list[int]:
    short, long = min(len(a), len(b)), max(len(a), len(b))
    return [i for i in range(short) if a[i] != b[i]] + list(range(short, long))


def check_offsets(proto: Protocol, m: Message, rnd: random.Random) -> list[str]:
    """Change each scalar of a full record in turn: the bytes the C encoder
    changes must be the bytes the Python (description) encoding changes."""
    import copy
    problems: list[str] = []
    base = gen_values(proto, m, rnd, "max")
    # mid-range values so that both a step up and a step down stay in range
    fields = proto.desc.headers[m.header].fields + m.fields
    counted = _counted(fields)
    for path in _leaves(fields, base):
        if path[-1] in counted or path[-1] == "robot" and m.header == "record":
            continue
        v = copy.deepcopy(base)
        old = _get(v, path)
        if isinstance(old, str):
            continue
        _set(v, path, old ^ 1)
        try:
            py_a, py_b = proto.encode(m.name, base), proto.encode(m.name, v)
        except Exception:
            continue  # the flipped value breaks a rule: not an offset probe
        c_a, c_b = c_encode(proto, m, base), c_encode(proto, m, v)
        want, got = _diff(py_a, py_b), _diff(c_a, c_b)
        if want != got:
            problems.append(f"{m.name}: field {'.'.join(map(str, path))}: the description puts it at "
                            f"byte(s) {want}, the C encoder at {got}")
    return problems


# ---- rule violations ------------------------------------------------------------

def violations(proto: Protocol, m: Message, rnd: random.Random) -> list[tuple[str, bytes]]:
    """Encoded records that each break one rule: truncated, one byte too
    long, a range broken (counts above their maximum, reserved bits set)."""
    vals = gen_values(proto, m, rnd, "random")
    good = proto.encode(m.name, vals)
    out = [("truncated by one byte", good[:-1]), ("one byte too long", good + b"\x00")]
    hlen = proto.header_len[m.header]
    out.append(("header only, cut", good[:hlen - 1]))
    # break the range of each ranged scalar by writing the raw byte(s)
    offset = 0
    for f in proto.desc.headers[m.header].fields + m.fields:
        size = f.size
        if size is None:
            break
        if f.type in INT_TYPES and f.range:
            lo, hi = f.range
            top = (1 << (8 * size)) - 1
            for bad in ([hi + 1] if hi < top else []) + ([lo - 1] if lo > 0 else []):
                b = bytearray(good)
                b[offset:offset + size] = bad.to_bytes(size, "big")
                out.append((f"{f.name} = {bad} out of range", bytes(b)))
        if f.type == "bits":
            shift = 8
            for bf in f.bits:
                shift -= bf.bits
                if bf.range and bf.range == (0, 0):
                    b = bytearray(good)
                    b[offset] |= 1 << shift
                    out.append((f"{f.name}.{bf.name} set", bytes(b)))
        offset += size
    return out


# ---- the whole check -----------------------------------------------------------

def check_c(proto: Protocol, seed: int = 1234, random_cases: int = 40) -> list[str]:
    """Every way the C core disagrees with `proto` (empty: none)."""
    problems: list[str] = []
    rnd = random.Random(seed)
    desc = proto.desc

    # protocol version and hash
    if desc.version != lib.TP_PROTO_VERSION:
        problems.append(f"version: description {desc.version}, C TP_PROTO_VERSION {lib.TP_PROTO_VERSION}")
    if proto.hash != lib.TP_PROTO_HASH:
        problems.append(f"hash: description 0x{proto.hash:08X}, C TP_PROTO_HASH 0x{lib.TP_PROTO_HASH:08X} "
                        "(run `make protohash` and rebuild)")

    # framing
    fr = desc.framing
    if fr.get("max_record") != lib.TP_FRAME_MAX_RECORD:
        problems.append(f"framing.max_record: {fr.get('max_record')} vs C {lib.TP_FRAME_MAX_RECORD}")
    crc = fr.get("crc", {})
    if crc:
        def py_crc(data: bytes) -> int:
            reg = crc["init"]
            for byte in data:
                reg ^= byte << 8
                for _ in range(8):
                    reg = ((reg << 1) ^ crc["poly"]) & 0xFFFF if reg & 0x8000 else (reg << 1) & 0xFFFF
            return reg ^ crc["xorout"]
        for sample in (b"123456789", bytes(range(40)), b"\x00\xff" * 7):
            if py_crc(sample) != lib.tp_frame_crc(sample, len(sample)):
                problems.append(f"framing.crc: parameters give 0x{py_crc(sample):04X}, C gives "
                                f"0x{lib.tp_frame_crc(sample, len(sample)):04X} for {sample[:9]!r}...")
                break
        if crc.get("check") != lib.tp_frame_crc(b"123456789", 9):
            problems.append(f"framing.crc.check: {crc.get('check')} vs C {lib.tp_frame_crc(b'123456789', 9)}")

    # CAN layout
    can = desc.can
    for idf in can.get("id_fields", []):
        name = idf["name"].upper()
        for key in ("shift", "bits"):
            c = getattr(lib, f"TP_CAN_{name}_{key.upper()}", None)
            if c != idf[key]:
                problems.append(f"can.id_fields.{idf['name']}.{key}: {idf[key]} vs C {c}")
    if can.get("in_id") != lib.TP_CAN_IN_ID:
        problems.append(f"can.in_id: {can.get('in_id')} vs C {lib.TP_CAN_IN_ID}")
    if can.get("max_frames") != lib.TP_CAN_MAX_FRAMES:
        problems.append(f"can.max_frames: {can.get('max_frames')} vs C {lib.TP_CAN_MAX_FRAMES}")
    if 8 - can.get("first_len_bytes", -1) != lib.TP_CAN_FIRST_DATA:
        problems.append(f"can.first_len_bytes: {can.get('first_len_bytes')} vs C {8 - lib.TP_CAN_FIRST_DATA}")
    if lib.tp_can_frames_for(lib.TP_FRAME_MAX_RECORD) != can.get("max_frames"):
        problems.append("can.max_frames: the longest record takes "
                        f"{lib.tp_can_frames_for(lib.TP_FRAME_MAX_RECORD)} frames in C")

    # enums
    for ename, (header, tag, prefix, skip) in C_ENUMS.items():
        if ename not in desc.enums:
            continue
        c = c_enum(header, tag, prefix, skip)
        if c != desc.enums[ename]:
            problems.append(f"enum {ename}: description {desc.enums[ename]} vs C enum {tag} ({header}) {c}")

    # type codes: each message's C constant, and what C's decoder knows
    log_codes = {m.code for m in desc.messages if m.channel == "log"}
    cmd_codes = {m.code for m in desc.messages if m.channel == "command"}
    for m in desc.messages:
        cname = ("TP_LOG_CMD_" if _is_cmd(m) else "TP_LOG_") + m.name.upper()
        c = getattr(lib, cname, None)
        if c != m.code:
            problems.append(f"{m.name}: code {m.code} vs C {cname} = {c}")
    rec = ffi.new("tp_log_rec *")
    cmd = ffi.new("tp_log_cmd *")
    for code in range(256):
        hdr = bytes([code, 0, 1, 0, 0, 0]) + bytes(250)
        c_knows = lib.tp_log_decode(hdr[:250], 250, rec) != lib.TP_LOG_ETYPE
        if c_knows != (code in log_codes):
            problems.append(f"record type {code}: {'known' if c_knows else 'unknown'} to the C decoder, "
                            f"{'not ' if code not in log_codes else ''}in the description")
        c_knows = lib.tp_log_cmd_decode(hdr[:250], 250, cmd) != lib.TP_LOG_ETYPE
        if c_knows != (code in cmd_codes):
            problems.append(f"command type {code}: {'known' if c_knows else 'unknown'} to the C decoder, "
                            f"{'not ' if code not in cmd_codes else ''}in the description")

    for m in desc.messages:
        # struct members (a value set touching every field)
        mp: list[str] = []
        full = gen_values(proto, m, rnd, "max")
        c_encode(proto, m, full, mp)
        problems += sorted(set(mp))
        if mp:
            continue
        # fixed sizes
        st = proto.structs[m.name]
        lname = ("TP_LOG_" + m.name.upper() + "_LEN")
        c_len = getattr(lib, lname, None)
        try:
            py_len = st.sizeof()
        except Exception:
            py_len = None
        if py_len is not None and c_len is not None and py_len != c_len:
            problems.append(f"{m.name}: {py_len} bytes in the description, C {lname} = {c_len}")
        if py_len is not None and c_len is None:
            problems.append(f"{m.name}: fixed size {py_len} but no C constant {lname}")

        # min and max lengths, random records, both ways
        cases = [gen_values(proto, m, rnd, "min"), full] + \
            [gen_values(proto, m, rnd, "random") for _ in range(random_cases)]
        for mode, vals in zip(["min", "max"] + ["random"] * random_cases, cases):
            py = proto.encode(m.name, vals)
            c = c_encode(proto, m, vals)
            if py != c:
                problems.append(f"{m.name} ({mode}): description encodes {py.hex()}, C encodes {c.hex() or 'nothing'}")
                break
            rc, cv = c_decode(proto, m, py)
            if rc != lib.TP_LOG_OK or cv != normalise(proto, m, vals):
                problems.append(f"{m.name} ({mode}): C decodes {py.hex()} to {cv} (status {rc})")
                break
            d = proto.decode(c, m.channel)
            if not d.ok or normalise(proto, m, {**d.header, **d.values}) != normalise(proto, m, vals):
                problems.append(f"{m.name} ({mode}): Python decodes C's {c.hex()} to {d.values} ({d.error})")
                break

        # golden vectors
        for i, ex in enumerate(m.examples):
            want = bytes.fromhex(ex["hex"])
            got = c_encode(proto, m, ex["values"])
            if got != want:
                problems.append(f"{m.name} example {i}: C encodes {got.hex() or 'nothing'}, the vector is {ex['hex']}")
            rc, cv = c_decode(proto, m, want)
            if rc != lib.TP_LOG_OK or cv != normalise(proto, m, ex["values"]):
                problems.append(f"{m.name} example {i}: C decodes {ex['hex']} to {cv} (status {rc})")

        # offsets
        problems += check_offsets(proto, m, rnd)

        # rule violations: both sides reject
        for what, data in violations(proto, m, rnd):
            rc, _ = c_decode(proto, m, data)
            d = proto.decode(data, m.channel)
            if (rc == lib.TP_LOG_OK) != d.ok:
                problems.append(f"{m.name}: {what} ({data.hex()}): C {'accepts' if rc == 0 else 'rejects'}, "
                                f"the description {'accepts' if d.ok else 'rejects'}")
    return problems


def python_matches_examples(proto: Protocol) -> list[str]:
    """The golden vectors against the Python side alone."""
    problems = []
    for m in proto.messages:
        for i, ex in enumerate(m.examples):
            want = bytes.fromhex(ex["hex"])
            try:
                got = proto.encode(m.name, ex["values"])
            except Exception as e:
                problems.append(f"{m.name} example {i}: {e}")
                continue
            if got != want:
                problems.append(f"{m.name} example {i}: Python encodes {got.hex()}, the vector is {ex['hex']}")
            d = proto.decode(want, m.channel)
            if not d.ok or normalise(proto, m, {**d.header, **d.values}) != normalise(proto, m, ex["values"]):
                problems.append(f"{m.name} example {i}: Python decodes to {d.values} ({d.error})")
    return problems


Checker = Callable[[Protocol], list]
