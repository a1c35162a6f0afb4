#!/usr/bin/env python3
"""Write every file made from protocol/*.json (`make protocol`).

    tools/gen_protocol.py            write the files that changed
    tools/gen_protocol.py --check    exit 1 when one is stale
    tools/gen_protocol.py --out DIR  write them all under DIR (the layout
                                     of the repository), for a comparison

Each protocol file is described once, in its JSON; this tool turns it into

- a C header: type codes, lengths (fixed, or a macro of the variable
  counts), field offsets, limits, enums, and a name table per enum
  (`static inline const char *tp_<enum>_name(int)`, NULL when unknown);
  records.json's record structs too (member names are the field names);
- the cdef declarations Python reads them through (host/cdefs/0?-proto-*.cdef),
  so Python takes `lib.TP_...` and the name tables from the C.

The files and where they go:

  boot.json      firmware/boot/include/tripatrol/bootproto.h  (gen_bootproto.py)
  messages.json  firmware/core/include/tripatrol/proto_core.h, with the enums
                 of records.json and tether.json that are the core's own
                 types (roles, channels, event kinds, drop reasons,
                 patroller states: ENUMS below says which)
  records.json   firmware/log/include/tripatrol/proto_records.h
  tether.json    firmware/tether/include/tripatrol/proto_tether.h
  all of them    firmware/log/include/tripatrol/protohash.h (gen_protohash.py)

The generated files are committed; tests/test_protocol_generated.py fails
when one is stale.  Nothing in them is written by hand elsewhere.
"""
import argparse
import importlib.util
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOLS = os.path.join(ROOT, "tools")
PROTOCOL = os.path.join(ROOT, "protocol")


def _load_tool(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(TOOLS, name + ".py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# ---- the C names of the description's enums --------------------------------------
# enum of the description -> (C tag, enumerator prefix, typedef?, first
# enumerator not in the description (value 0) or None, sentinel after the
# last or None, the header it goes to).  "core": proto_core.h.
ENUMS = {
    "role": ("tp_role", "TP_ROLE_", False, None, None, "core"),
    "chan": ("tp_chan", "TP_CHAN_", False, None, None, "core"),
    "reply_status": ("tp_reply_status", "TP_REPLY_", False, None, "TP_REPLY_STATUSES", "core"),
    "event_kind": ("tp_event_kind", "TP_EV_", False, None, None, "core"),
    "drop_reason": ("tp_drop", "TP_DROP_", True, "TP_DROP_NONE", "TP_DROP_COUNT", "core"),
    "patroller_state": ("tp_pat_state", "TP_PAT_", False, None, "TP_PAT_STATES", "core"),
    "moved": ("tp_moved", "TP_MOVED_", False, "TP_MOVED_NONE", None, "core"),
    "can_kind": ("tp_can_kind", "TP_CAN_", False, None, None, "records"),
    "level": ("tp_log_level", "TP_LOG_", False, None, None, "records"),
    "ack_status": ("tp_log_ack_status", "TP_LOG_ACK_", False, None, None, "records"),
    "loader_mode": ("tp_log_loader_mode", "TP_LOG_LOADER_", False, None, "TP_LOG_LOADER_MODES", "records"),
}

SIZES = {"u8": 1, "i8": 1, "u16": 2, "i16": 2, "u24": 3, "u32": 4, "i32": 4}
CTYPES = {"u8": "uint8_t", "i8": "int8_t", "u16": "uint16_t", "i16": "int16_t", "u24": "uint32_t",
          "u32": "uint32_t", "i32": "int32_t"}


def _up(s: str) -> str:
    return s.upper().replace("-", "_")


def _values(enum: dict) -> list:
    return [(k, v) for k, v in enum.items() if k != "doc"]


# ---- layout of a message ------------------------------------------------------------

def _elem_size(of):
    """Bytes of an array element, or None when it varies."""
    if isinstance(of, str):
        return SIZES[of]
    sizes = [_field_size(f) for f in of["fields"]]
    return None if None in sizes else sum(sizes)


def _elem_bounds(of) -> tuple:
    """The least and the most bytes of an array element."""
    if isinstance(of, str):
        return SIZES[of], SIZES[of]
    lay = Layout([], of["fields"])
    return lay.min, lay.max


def _field_size(f):
    """Bytes of a field, or None when it varies."""
    t = f["type"]
    if t in SIZES:
        return SIZES[t]
    if t == "bits":
        total = sum(b["bits"] for b in f["bits"])
        if total % 8:
            raise SystemExit(f"gen_protocol: {f['name']}: bit fields of {total} bits")
        return total // 8
    if t == "array":
        e = _elem_size(f["of"])
        return e * f["count"] if isinstance(f["count"], int) and e is not None else None
    if t in ("bytes", "str"):
        return f["length"] if "length" in f else None
    raise SystemExit(f"gen_protocol: {f['name']}: unknown type {t!r}")


class Layout:
    """Lengths and offsets of one message, header included."""

    def __init__(self, header_fields, fields):
        self.offsets = []        # (field name, offset) while offsets are fixed
        self.fixed = 0           # bytes of every fixed-size field
        self.variable = []       # (field, bytes per unit, unit name)
        at = 0
        fixed_so_far = True
        counts = {f["name"]: f for f in fields}
        for f in list(header_fields) + list(fields):
            size = _field_size(f)
            if fixed_so_far:
                self.offsets.append((f["name"], at))
            if size is None:
                fixed_so_far = False
                if f["type"] == "array":
                    self.variable.append((f, _elem_bounds(f["of"]), f["count"]))
                else:
                    self.variable.append((f, (1, 1), f["name"] + "_len"))
            else:
                self.fixed += size
                at += size
        self.min = self.fixed
        self.max = self.fixed
        # a length macro of the counts, when every unit has one size
        self.by_counts = all(lo == hi for _, (lo, hi), _ in self.variable)
        for f, (unit_lo, unit_hi), count in self.variable:
            lo = 0
            if f["type"] == "array":
                rng = counts[count].get("range")
                lo = rng[0] if rng else 0
            self.min += unit_lo * lo
            self.max += unit_hi * f["max"]


# ---- C text -------------------------------------------------------------------------

def _banner(out, guard, what, source):
    out.append("/*")
    out.append(f" * tripatrol/{guard.lower()}.h - GENERATED by tools/gen_protocol.py from {source};")
    out.append(" * do not edit.  `make protocol` rewrites it and")
    out.append(" * tests/test_protocol_generated.py fails while it is stale.")
    out.append(" *")
    for line in what:
        out.append(f" * {line}".rstrip())
    out.append(" */")
    out.append(f"#ifndef TRIPATROL_{guard}_H")
    out.append(f"#define TRIPATROL_{guard}_H")
    out.append("")


def _enum_c(out, name, enum, source):
    tag, prefix, typedef, zero, sentinel, _ = ENUMS[name]
    vals = _values(enum)
    out.append(f"/* {source} enum {name} */")
    out.append(("typedef enum " if typedef else "enum ") + tag + " {")
    items = []
    if zero:
        items.append(f"{zero} = 0")
    items += [f"{prefix}{_up(k)} = {v}" for k, v in vals]
    if sentinel:
        items.append(f"{sentinel} = {max(v for _, v in vals) + 1}")
    for i, it in enumerate(items):
        out.append(f"    {it}{',' if i < len(items) - 1 else ''}")
    out.append("}" + (f" {tag};" if typedef else ";"))
    pairs = [(v, k) for k, v in vals]
    if zero:
        pairs.append((0, zero[len(prefix):].lower()))
    _name_table(out, tag, pairs)
    out.append("")


def _name_table(out, tag, pairs):
    out.append(f"static inline const char *{tag}_name(int v)")
    out.append("{")
    out.append("    switch (v) {")
    for v, k in sorted(pairs):
        out.append(f'    case {v}: return "{k}";')
    out.append("    default: return 0;")
    out.append("    }")
    out.append("}")


def _message_c(out, prefix, m, header_fields, cdef):
    p = f"{prefix}{_up(m['name'])}"
    lay = Layout(header_fields, m["fields"])
    out.append(f"/* {m['name']} (code {m['code']}) */")
    if not lay.variable:
        out.append(f"#define {p}_LEN {lay.fixed}")
        cdef.append(f"#define {p}_LEN ...")
    else:
        if lay.by_counts:
            args = ", ".join(c for _, _, c in lay.variable)
            body = " + ".join([str(lay.fixed)] + [f"{u} * ({c})" if u != 1 else f"({c})"
                                                   for _, (u, _), c in lay.variable])
            out.append(f"#define {p}_LEN({args}) ({body})")
        out.append(f"#define {p}_MIN_LEN {lay.min}")
        out.append(f"#define {p}_MAX_LEN {lay.max}")
        cdef.append(f"#define {p}_MIN_LEN ...")
        cdef.append(f"#define {p}_MAX_LEN ...")
    for name, off in lay.offsets[len(header_fields):]:
        out.append(f"#define {p}_OFF_{_up(name)} {off}")
    for f in m["fields"]:
        q = f"{p}_{_up(f['name'])}"
        if f["type"] == "bits":
            shift = 8 * _field_size(f)
            for b in f["bits"]:
                shift -= b["bits"]
                if b["name"] == "reserved":
                    continue
                out.append(f"#define {p}_{_up(b['name'])}_SHIFT {shift}")
                out.append(f"#define {p}_{_up(b['name'])}_BITS {b['bits']}")
        if f["type"] in ("array", "bytes", "str") and "max" in f:
            out.append(f"#define {q}_MAX {f['max']}")
            cdef.append(f"#define {q}_MAX ...")
        if f["type"] in ("bytes", "str") and "length" in f:
            out.append(f"#define {q}_LEN {f['length']}")
            cdef.append(f"#define {q}_LEN ...")
        if f["type"] == "array" and isinstance(f["of"], dict) and _elem_size(f["of"]) is not None:
            out.append(f"#define {q}_LEN {_elem_size(f['of'])}")
            cdef.append(f"#define {q}_LEN ...")
            at = 0
            for e in f["of"]["fields"]:
                out.append(f"#define {q}_OFF_{_up(e['name'])} {at}")
                at += _field_size(e)
    out.append("")


def _codes_c(out, tag, pairs, sentinel=None):
    out.append(f"enum {tag} {{")
    items = [f"{n} = {v}" for n, v, _ in pairs]
    if sentinel:
        items.append(f"{sentinel} = {max(v for _, v, _ in pairs) + 1}")
    for i, it in enumerate(items):
        out.append(f"    {it}{',' if i < len(items) - 1 else ''}")
    out.append("};")
    _name_table(out, tag, [(v, k) for _, v, k in pairs])
    out.append("")


def _cdef_enum(cdef, name, enum):
    tag, prefix, _, zero, sentinel, _ = ENUMS[name]
    for n in [zero] * bool(zero) + [f"{prefix}{_up(k)}" for k, _ in _values(enum)] + [sentinel] * bool(sentinel):
        cdef.append(f"#define {n} ...")
    cdef.append(f"const char *{tag}_name(int v);")


def _cdef_banner(source, header):
    return [f"/* GENERATED by tools/gen_protocol.py from {source}; do not edit (make protocol).",
            f" * The declarations of {header} that Python reads. */"]


# ---- structs (records.json) ---------------------------------------------------------

def _struct_members(fields, prefix, structs, where):
    members = []
    seen = set()

    def add(ctype, name, dim=""):
        if name in seen:
            raise SystemExit(f"gen_protocol: {where}: two members named {name}")
        seen.add(name)
        members.append(f"    {ctype} {name}{dim};")

    for f in fields:
        t = f["type"]
        if t in CTYPES:
            add(CTYPES[t], f["name"])
        elif t == "bits":
            for b in f["bits"]:
                add("uint8_t", b["name"])
        elif t == "array":
            dim = f["count"] if isinstance(f["count"], int) else f["max"]
            of = f["of"]
            if isinstance(of, str):
                add(CTYPES[of], f["name"], f"[{dim}]")
            else:
                sname = f"{prefix}{of['name']}"
                if sname not in structs:
                    structs[sname] = _struct_members(of["fields"], prefix, structs, of["name"])
                add(sname, f["name"], f"[{dim}]")
        elif t in ("bytes", "str"):
            ctype = "char" if t == "str" else "uint8_t"
            if "length" in f:
                add(ctype, f["name"], f"[{f['length']}]")
            else:
                add("uint8_t", f["name"] + "_len")
                add(ctype, f["name"], f"[{f['max']}]")
    return members


def _records_structs(doc):
    """typedef text of every record and command struct, and of tp_log_rec
    and tp_log_cmd, in dependency order."""
    structs = {}
    for m in doc["messages"]:
        if m["fields"]:
            members = _struct_members(m["fields"], "tp_log_", structs, m["name"])
            structs[f"tp_log_{m['name']}"] = members
    for union_of, name, hdr in (("log", "tp_log_rec", "record"), ("command", "tp_log_cmd", "command")):
        members = _struct_members(doc["headers"][hdr]["fields"], "tp_log_", structs, name)
        members.append("    union {")
        for m in doc["messages"]:
            if m["channel"] == union_of and m["fields"]:
                members.append(f"        tp_log_{m['name']} {m['name']};")
        members.append("    } u;")
        structs[name] = members
    out = []
    for name, members in structs.items():
        out.append(f"typedef struct {name} {{")
        out += members
        out.append(f"}} {name};")
    return out


# ---- the headers --------------------------------------------------------------------

def core_header(messages, records, tether):
    out, cdef = [], _cdef_banner("protocol/messages.json, records.json, tether.json", "tripatrol/proto_core.h")
    _banner(out, "PROTO_CORE",
            ["The neighbour messages (protocol/messages.json): their codes, lengths,",
             "field offsets and limits, and the sentinels of the core's types; and",
             "the enums the protocol files give the core's own types (roles,",
             "channels, reply statuses, event kinds, drop reasons, patroller",
             "states), each with its name table."],
            "protocol/messages.json, records.json, tether.json")
    out.append(f"#define TP_MESSAGES_VERSION {messages['version']}")
    cdef.append("#define TP_MESSAGES_VERSION ...")
    out.append("")
    out.append("/* messages.json constants: sentinels and limits */")
    for k, v in messages["constants"].items():
        if k == "doc":
            continue
        out.append(f"#define TP_{_up(k)} 0x{v:X}u")
        cdef.append(f"#define TP_{_up(k)} ...")
    out.append("")
    out.append("/* messages.json channels: payload bytes */")
    for k, v in messages["channels"].items():
        out.append(f"#define TP_{_up(k)}_PAYLOAD_MAX {v['max_payload']}")
        cdef.append(f"#define TP_{_up(k)}_PAYLOAD_MAX ...")
    out.append("")
    seen = {}
    for source, doc in (("messages.json", messages), ("records.json", records), ("tether.json", tether)):
        for name, enum in doc.get("enums", {}).items():
            if name not in ENUMS:
                raise SystemExit(f"gen_protocol: {source}: enum {name} has no C name (ENUMS)")
            if ENUMS[name][5] != "core":
                continue
            vals = dict(_values(enum))
            if name in seen:
                if seen[name] != vals:
                    raise SystemExit(f"gen_protocol: enum {name} differs between the protocol files")
                continue
            seen[name] = vals
            _enum_c(out, name, enum, source)
            _cdef_enum(cdef, name, enum)
    out.append("/* messages.json type codes */")
    codes = [(f"TP_MSG_{_up(m['name'])}", m["code"], m["name"]) for m in messages["messages"]]
    _codes_c(out, "tp_msg_type", codes, "TP_MSG_TYPES")
    for n, _, _ in codes:
        cdef.append(f"#define {n} ...")
    cdef.append("#define TP_MSG_TYPES ...")
    cdef.append("const char *tp_msg_type_name(int v);")
    hdr = messages["headers"]["neighbour"]["fields"]
    for m in messages["messages"]:
        _message_c(out, "TP_WIRE_", m, hdr, cdef)
    out.append("#endif /* TRIPATROL_PROTO_CORE_H */")
    return "\n".join(out) + "\n", "\n".join(cdef) + "\n"


def records_header(records):
    out, cdef = [], _cdef_banner("protocol/records.json", "tripatrol/proto_records.h")
    _banner(out, "PROTO_RECORDS",
            ["The log records and host commands (protocol/records.json): codes,",
             "lengths, field offsets, limits, the framing and CAN layouts, the",
             "enums of the log itself, and the record structs (member names are",
             "the field names; a \"bits\" sub-field is a member of its own; a",
             "variable \"bytes\"/\"str\" field X is X[] with X_len).  The enums",
             "records.json gives the core's types are in proto_core.h."],
            "protocol/records.json")
    out.append("#include <stdint.h>")
    out.append("")
    out.append(f"#define TP_RECORDS_VERSION {records['version']}")
    cdef.append("#define TP_RECORDS_VERSION ...")
    fr = records["framing"]
    out.append("")
    out.append("/* framing: frame := COBS(record || crc16_be) delimiter */")
    out.append(f"#define TP_FRAME_DELIMITER {fr['delimiter']}u")
    out.append(f"#define TP_FRAME_MAX_RECORD {fr['max_record']}u")
    for k in ("poly", "init", "xorout", "check"):
        out.append(f"#define TP_FRAME_CRC_{_up(k)} 0x{fr['crc'][k]:04X}u")
    cdef.append("#define TP_FRAME_MAX_RECORD ...")
    can = records["can"]
    out.append("")
    out.append("/* CAN: the 29-bit identifier's fields */")
    out.append(f"#define TP_CAN_ID_BITS {can['id_bits']}")
    for f in can["id_fields"]:
        out.append(f"#define TP_CAN_{_up(f['name'])}_SHIFT {f['shift']}")
        out.append(f"#define TP_CAN_{_up(f['name'])}_BITS {f['bits']}")
        cdef.append(f"#define TP_CAN_{_up(f['name'])}_SHIFT ...")
        cdef.append(f"#define TP_CAN_{_up(f['name'])}_BITS ...")
    out.append(f"#define TP_CAN_IN_ID {can['in_id']}        /* record bytes carried by the identifier */")
    out.append(f"#define TP_CAN_FIRST_DATA {8 - can['first_len_bytes']}   /* payload bytes in a FIRST frame */")
    out.append(f"#define TP_CAN_MAX_FRAMES {can['max_frames']}   /* frames of the longest record */")
    for k in ("IN_ID", "FIRST_DATA", "MAX_FRAMES"):
        cdef.append(f"#define TP_CAN_{k} ...")
    out.append("")
    for name, enum in records["enums"].items():
        if ENUMS[name][5] == "records":
            _enum_c(out, name, enum, "records.json")
            _cdef_enum(cdef, name, enum)
    out.append("/* type codes: records 1..31, host commands 32..63 (6 bits in a CAN identifier) */")
    codes = [((f"TP_LOG_CMD_{_up(m['name'])}" if m["channel"] == "command" else f"TP_LOG_{_up(m['name'])}"),
              m["code"], m["name"]) for m in records["messages"]]
    _codes_c(out, "tp_log_type", codes)
    for n, _, _ in codes:
        cdef.append(f"#define {n} ...")
    cdef.append("const char *tp_log_type_name(int v);")
    hdrs = {k: v["fields"] for k, v in records["headers"].items()}
    out.append(f"#define TP_LOG_HDR_LEN {Layout(hdrs['record'], []).fixed}     /* type, robot, round, seq */")
    out.append(f"#define TP_LOG_CMD_HDR_LEN {Layout(hdrs['command'], []).fixed} /* type, robot, token */")
    cdef += ["#define TP_LOG_HDR_LEN ...", "#define TP_LOG_CMD_HDR_LEN ..."]
    out.append("")
    for m in records["messages"]:
        _message_c(out, "TP_LOG_", m, hdrs[m["header"]], cdef)
    _fixed_records_c(out, records)
    out.append("/* the records' contents, one struct per type */")
    structs = _records_structs(records)
    out += structs
    cdef += structs
    out.append("")
    out.append("#endif /* TRIPATROL_PROTO_RECORDS_H */")
    return "\n".join(out) + "\n", "\n".join(cdef) + "\n"


CMAX = {"uint8_t": 0xFF, "uint16_t": 0xFFFF, "uint32_t": 0xFFFFFFFF}


def _fixed_records_c(out, records):
    """The log records of scalar fields only, as lists C walks
    (logcodec.c encodes, decodes and checks every one of them from these):
    a new record of that kind needs no hand-written codec."""
    fixed = [m for m in records["messages"]
             if m["channel"] == "log" and m["fields"] and all(f["type"] in SIZES for f in m["fields"])]
    out.append("/* the records of scalar fields only: X(TYPE, member) each */")
    out.append("#define TP_LOG_FIXED_RECORDS(X) \\")
    out.append(" \\\n".join(f"    X({_up(m['name'])}, {m['name']})" for m in fixed))
    for m in fixed:
        p = f"TP_LOG_{_up(m['name'])}"
        out.append(f"/* {m['name']}: F(member, field, bytes) in wire order; {p}_VALID(v) the ranges */")
        out.append(f"#define {p}_FIELDS(F) \\")
        out.append(" \\\n".join(f"    F({m['name']}, {f['name']}, {SIZES[f['type']]})" for f in m["fields"]))
        checks = []
        for f in m["fields"]:
            if f["type"].startswith("i"):
                raise SystemExit(f"gen_protocol: {m['name']}.{f['name']}: a signed field in a fixed record")
            top = (1 << (8 * SIZES[f["type"]])) - 1
            lo, hi = f.get("range", (0, top))
            cmax = CMAX[CTYPES[f["type"]]]
            if lo > 0:
                checks.append(f"(v)->{f['name']} >= {lo}u")
            if hi < cmax:
                checks.append(f"(v)->{f['name']} <= {hi}u")
        out.append(f"#define {p}_VALID(v) ({' && '.join(checks) if checks else '1'})")
    out.append("")


def tether_header(tether):
    out, cdef = [], _cdef_banner("protocol/tether.json", "tripatrol/proto_tether.h")
    _banner(out, "PROTO_TETHER",
            ["The tether between a QEMU robot and the emulator (protocol/tether.json):",
             "codes, lengths, field offsets and limits.  Its channel enum is the",
             "core's tp_chan (proto_core.h)."],
            "protocol/tether.json")
    out.append(f"#define TP_TETHER_VERSION {tether['version']}")
    cdef.append("#define TP_TETHER_VERSION ...")
    out.append("")
    codes = [(f"TP_TETHER_{_up(m['name'])}", m["code"], m["name"]) for m in tether["messages"]]
    _codes_c(out, "tp_tether_type", codes)
    for n, _, _ in codes:
        cdef.append(f"#define {n} ...")
    cdef.append("const char *tp_tether_type_name(int v);")
    hdr = tether["headers"]["tether"]["fields"]
    for m in tether["messages"]:
        _message_c(out, "TP_TETHER_", m, hdr, cdef)
    out.append("#endif /* TRIPATROL_PROTO_TETHER_H */")
    return "\n".join(out) + "\n", "\n".join(cdef) + "\n"


def outputs() -> dict:
    """{path relative to ROOT: text} of every generated file."""
    docs = {}
    for name in ("messages", "records", "tether", "boot"):
        with open(os.path.join(PROTOCOL, name + ".json"), encoding="utf-8") as f:
            docs[name] = json.load(f)
    boot = _load_tool("gen_bootproto")
    hashgen = _load_tool("gen_protohash")
    core_h, core_cdef = core_header(docs["messages"], docs["records"], docs["tether"])
    rec_h, rec_cdef = records_header(docs["records"])
    teth_h, teth_cdef = tether_header(docs["tether"])
    inc = "firmware/{}/include/tripatrol/{}"
    return {
        os.path.relpath(boot.HEADER, ROOT): boot.header_text(docs["boot"]),
        os.path.relpath(hashgen.HEADER, ROOT): hashgen.canon.header_text(hashgen.canon.load_docs(PROTOCOL)),
        inc.format("core", "proto_core.h"): core_h,
        inc.format("log", "proto_records.h"): rec_h,
        inc.format("tether", "proto_tether.h"): teth_h,
        "host/cdefs/01-proto-core.cdef": core_cdef,
        "host/cdefs/02-proto-records.cdef": rec_cdef,
        "host/cdefs/03-proto-tether.cdef": teth_cdef,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only check that every file is up to date")
    ap.add_argument("--out", metavar="DIR", help="write every file under DIR instead")
    args = ap.parse_args()
    stale = []
    for rel, text in outputs().items():
        path = os.path.join(args.out or ROOT, rel)
        try:
            with open(path, encoding="utf-8") as f:
                old = f.read()
        except FileNotFoundError:
            old = None
        if old == text and not args.out:
            continue
        if args.check:
            stale.append(rel)
            continue
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        if not args.out:
            print(f"wrote {rel}")
    for rel in stale:
        print(f"{rel} is stale: run `make protocol`", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
