#!/usr/bin/env python3
"""Write the seed corpus of the fuzz targets (tests/fuzz/corpus/<target>).

Seeds are well-formed messages laid out as protocol/messages.json says and
log records, commands and frames as protocol/records.json says (its golden
vectors), so the fuzzers start from inputs that reach deep into the
decoders, the node, the logger and the CAN reassembler.  Standard library
only, except the snapshot seeds (and the logger's real black-box records):
real snapshots of robots of a short emulated run (paper193, robot 90 with
12 neighbours and a patroller), which need the built host package
(`make setup`); without it those seed files are left as they are.
`make fuzz-seeds` reruns it; the committed
corpus is this output merged with what a long fuzzing run found (kept small
with libFuzzer's -merge=1).
"""
import binascii
import json
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
RECORDS = os.path.join(HERE, "..", "..", "protocol", "records.json")
IR, RADIO = 0, 1
NONE16, NONE24 = 0xFFFF, 0xFFFFFF


def u24(v):
    return struct.pack(">I", v)[1:]


def beacon(rid, role=0, ver=0):
    return bytes([1, 0x80 if role else 0]) + struct.pack(">HB", rid, ver)


def owner(sender, ver, recs):
    out = bytes([2, len(recs)]) + struct.pack(">HB", sender, ver)
    for tri, a, b, age, visits in recs:
        out += u24(tri) + struct.pack(">HHHH", min(a, b), max(a, b), age, visits)
    return out


def request(p, o, seq, tri, arrived=False, frm=NONE24, since=0):
    return (bytes([3, 0x80 if arrived else 0]) + struct.pack(">HHB", p, o, seq) + u24(tri)
            + u24(frm if arrived else NONE24) + bytes([since if arrived else 0]))


def reply(o, p, seq, tri, nxt, nowner, a, b, apex):
    return (bytes([4]) + struct.pack(">HHB", o, p, seq) + u24(tri) + u24(nxt)
            + struct.pack(">HHHH", nowner, min(a, b), max(a, b), apex))


def refusal(o, p, seq, tri, status):
    return bytes([5]) + struct.pack(">HHB", o, p, seq) + u24(tri) + bytes([status])


def rec(ctl_chan, to_p, end, data, bearing=0):
    return bytes([ctl_chan | (2 if to_p else 0) | (4 if end else 0) | (bearing & 0xF8),
                  len(data)]) + data


# ---- log records, frames, CAN (protocol/records.json, protocol/framing.md) ----

def golden():
    """(name, bytes) of every golden vector of records.json: records, then commands."""
    with open(RECORDS) as f:
        spec = json.load(f)
    out = []
    for m in spec["messages"]:
        for i, ex in enumerate(m.get("examples", [])):
            out.append((m["code"], "%s%d" % (m["name"], i), bytes.fromhex(ex["hex"])))
    return out


def frame(rec):
    """COBS(record || crc16) 0x00; CRC-16/GENIBUS, big-endian."""
    crc = binascii.crc_hqx(rec, 0xFFFF) ^ 0xFFFF
    body = rec + struct.pack(">H", crc)
    out, block = bytearray(), bytearray()
    for b in body:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += bytes([255]) + block
                block = bytearray()
    out += bytes([len(block) + 1]) + block
    return bytes(out) + b"\x00"


def hdr(rtype, robot=7, rnd=1, seq=0):
    return struct.pack(">BHHB", rtype, robot, rnd, seq)


def round_rec(n_nbr, n_owned, robot=7):
    out = hdr(3, robot) + bytes([0x80 | 0x30 | 0x08]) + b"\x00\x00\x0a" + bytes([40, n_nbr])
    out += b"".join(struct.pack(">H", 100 + i) for i in range(n_nbr)) + bytes([n_owned])
    for i in range(n_owned):
        out += b"\x00\x01" + bytes([i, 0x80 | 0x38]) + struct.pack(">HHHHH", i, 2 * i, 1, 2, 3)
    return out


def input_msgs(n, size=None):
    """n inbox messages as an INPUT record carries them: chan << 7 | len,
    bearing (IR), then the message (beacons on IR, owner states on radio)."""
    out = b""
    for i in range(n):
        if i % 3 == 2:
            m = owner(100 + i, i, [(1000 + i, 100 + i, 200 + i, i, 3 * i)] * (1 + i % 2))
            if size is not None:
                m = (m + bytes(31))[:size]
            out += bytes([0x80 | len(m), 0]) + m
        else:
            m = beacon(100 + i, i % 2, i)
            out += bytes([len(m), (i * 37) & 0xF8]) + m
    return out


def input_rec(msgs, moved=0, more=0, part=0, rnd=1):
    return hdr(7, rnd=rnd) + bytes([(moved << 7) | (more << 6) | (part << 3)]) + msgs


def output_rec(n_radio, move_to=NONE24, n_events=0, rnd=1):
    out = hdr(8, rnd=rnd) + bytes([0x80 if move_to != NONE24 else 0, 6]) + struct.pack(">HB", 0x1234, n_radio)
    out += b"".join(bytes([2 + i % 4, 10 + i]) + struct.pack(">H", 0xA000 + i) for i in range(n_radio))
    return out + u24(move_to) + struct.pack(">HBH", 0 if move_to == NONE24 else 0xBEEF, n_events,
                                            0xFFFF if n_events == 0 else 0x4242)


def snap_rec(data, snap=1, part=0, parts=1, size=None):
    return hdr(9) + struct.pack(">BBBH", snap, part, parts, len(data) if size is None else size) + data


def log_records():
    recs = {name: b for code, name, b in golden() if code < 32}
    recs["round-max"] = round_rec(24, 12)
    recs["drops-max"] = hdr(4) + struct.pack(">IB", 3, 16) + b"".join(
        struct.pack(">I", i) for i in range(16))
    recs["text-max"] = hdr(5) + bytes([1]) + bytes(range(1, 244))
    recs["text-empty"] = hdr(5) + bytes([3])
    # the black box: INPUT (empty, a full part of 243 bytes, a later part),
    # OUTPUT (no radio, the format's 8 packets, a move), SNAP (a full part,
    # the last part of three)
    big = input_msgs(12)
    recs["input-empty"] = input_rec(b"", moved=1)
    recs["input-full"] = input_rec((big + bytes(243))[:243], more=1)
    recs["input-part"] = input_rec(input_msgs(5), part=3)
    recs["output-none"] = output_rec(0)
    recs["output-max"] = output_rec(8, n_events=3)
    recs["output-move"] = output_rec(4, move_to=70001, n_events=1)
    recs["snap-full"] = snap_rec(bytes(range(239)), part=0, parts=3, size=700)
    recs["snap-last"] = snap_rec(bytes(range(222)), snap=255, part=2, parts=3, size=700)
    return recs


def log_commands():
    cmds = {name: b for code, name, b in golden() if code >= 32}
    cmds["set_log-reserved"] = bytes([34, 0, 7, 1, 0xF1, 1, 1, 1])
    cmds["unknown"] = bytes([40, 0, 7, 1])
    return cmds


def frame_seeds():
    recs = list(log_records().values()) + list(log_commands().values())
    seeds = {}
    for i, r in enumerate(recs):
        seeds["frame%02d" % i] = frame(r)
    seeds["stream"] = b"\x00" + b"".join(frame(r) for r in recs[:6])
    seeds["max-nonzero"] = frame(bytes((i % 255) + 1 for i in range(250)))
    seeds["max-zeros"] = frame(bytes(250))
    seeds["empty"] = frame(b"")
    seeds["garbage-then-frame"] = b"\x13\x37\xff\x02" + b"\x00" + frame(recs[0])
    seeds["overlong-then-frame"] = bytes([0x41]) * 300 + b"\x00" + frame(recs[1])
    bad = bytearray(frame(recs[0]))
    bad[3] ^= 0x10
    seeds["crc-error"] = bytes(bad) + frame(recs[2])
    seeds["cobs-error"] = b"\x05\x01\x00" + b"\x02\x05\x00" + frame(recs[3])
    return seeds


# logrec: a mode byte, then a record (0), a command (1), field values (2) or
# a logger script (3): op % 11, then its arguments (fuzz_logrec.c).
(LR_CMD, LR_TEXT, LR_EVENT, LR_HELLO, LR_POP, LR_FRAME, LR_CAN, LR_ROUND, LR_PUT, LR_PEEK,
 LR_DROP) = range(11)


def lr_cmd(raw, now=5):
    return bytes([LR_CMD, len(raw)]) + struct.pack(">H", now) + raw


def lr_text(n, first=0x41, level=1, now=3):
    """n bytes of text: first, first + 1, ..."""
    return bytes([LR_TEXT, level]) + struct.pack(">H", now) + bytes([n, first])


def lr_event(kind=4, arg=0, rnd=9, robot=12, tri=70, tri2=0xFFFFFFFF):
    return bytes([LR_EVENT, kind, arg]) + struct.pack(">HHII", rnd, robot, tri, tri2)


def lr_fields_hello():
    return bytes([1]) + struct.pack(">HHB", 7, 2, 3) + bytes([1]) + struct.pack(
        ">I", 0xDD2C8D98) + bytes([0, 24, 64, 12]) + struct.pack(">H", 500)


def lr_fields_round():
    out = bytes([3]) + struct.pack(">HHB", 7, 2, 3) + bytes([1, 2, 0, 1, 0])
    out += struct.pack(">I", 70) + bytes([2, 2]) + struct.pack(">HH", 8, 9) + bytes([1])
    out += struct.pack(">I", 70) + bytes([1, 0, 5, 0]) + struct.pack(">HHHHH", 1, 2, 3, 4, 5)
    return out


def lr_fields_cmd(ctype=34, robot=7, token=9, mask=(1, 0, 1, 1, 0, 0), periods=(2, 5, 0)):
    return bytes([ctype]) + struct.pack(">HB", robot, token) + bytes(mask) + bytes(periods)


def logrec_seeds():
    seeds = {}
    for name, b in log_records().items():
        seeds["rec-" + name] = bytes([0]) + b
    for name, b in log_commands().items():
        seeds["cmd-" + name] = bytes([1]) + b
    seeds["fields-hello"] = bytes([2]) + lr_fields_hello() + lr_fields_cmd()
    seeds["fields-round"] = bytes([2]) + lr_fields_round() + lr_fields_cmd(32, 0xFFFF)
    seeds["fields-event"] = bytes([2, 2]) + struct.pack(">HHBBBHII", 7, 1, 0, 1, 2, 3, 70, 71) \
        + lr_fields_cmd(33)
    seeds["fields-text"] = bytes([2, 5]) + struct.pack(">HHB", 7, 1, 0) + bytes([2, 3]) + b"abc"
    seeds["fields-drops"] = bytes([2, 4]) + struct.pack(">HHBIB", 7, 1, 0, 9, 2) \
        + struct.pack(">II", 1, 2)
    # the black box's records, field by field in the record's order (flags
    # one value a byte, then the counts and what they count)
    seeds["fields-input"] = bytes([2, 7]) + struct.pack(">HHB", 7, 1, 0) + bytes([1, 0, 2, 0, 8]) \
        + input_msgs(1) + b"\x01\x00"
    seeds["fields-output"] = bytes([2, 8]) + struct.pack(">HHB", 7, 1, 0) + bytes([1, 0, 6]) \
        + struct.pack(">HB", 0x1234, 2) + bytes([2, 12]) + struct.pack(">H", 0xABCD) + bytes([4, 20]) \
        + struct.pack(">HIHBH", 0x55AA, 70001, 0xBEEF, 2, 0x4242)
    seeds["fields-snap"] = bytes([2, 9]) + struct.pack(">HHB", 7, 1, 0) + struct.pack(">BBBHB", 3, 1, 4, 801, 5) \
        + b"\x00\x01\x02\x03\x04"
    seeds["fields-move_end"] = bytes([2, 10]) + struct.pack(">HHB", 7, 1, 0) + bytes([2]) \
        + struct.pack(">IH", 70, 17)
    ping7, ping_all, ping_other = (bytes([33, 0, 7, 1]), bytes([33, 0xFF, 0xFF, 2]),
                                   bytes([33, 0, 8, 3]))
    hello_req = bytes([32, 0, 7, 4])
    quiet = bytes([34, 0, 7, 5, 0x00, 0, 0, 0])
    loud = bytes([34, 0xFF, 0xFF, 6, 0xF0, 1, 1, 1])
    seeds["logger-commands"] = bytes([3]) + lr_cmd(ping7) + lr_cmd(ping_all) + lr_cmd(ping_other) \
        + lr_cmd(hello_req) + lr_cmd(bytes([34, 0, 7, 5, 0x01, 0, 0, 0])) + lr_cmd(bytes([99, 0, 7, 1])) \
        + lr_cmd(bytes([33, 0, 7])) + lr_cmd(bytes([33, 0, 7, 1, 0])) \
        + bytes([LR_POP, 250, LR_FRAME, 1, 0, LR_CAN, 31, LR_POP, 3])
    seeds["logger-quiet"] = bytes([3]) + lr_cmd(quiet) + lr_text(10) + lr_event() \
        + bytes([LR_ROUND, LR_ROUND]) + lr_cmd(loud) + lr_text(6, 0x61) + lr_event() \
        + bytes([LR_ROUND, LR_POP, 250, LR_POP, 250])
    seeds["logger-rounds"] = bytes([3]) + bytes([LR_ROUND] * 25) + bytes(
        [LR_CAN, 31, LR_FRAME, 1, 0, LR_POP, 8, LR_CAN, 2])
    seeds["logger-full"] = bytes([3]) + b"".join(lr_text(243, 65 + i) for i in range(6)) \
        + lr_cmd(ping7) + bytes([LR_POP, 250, LR_FRAME, 1, 0x2C, LR_CAN, 31]) \
        + b"".join(lr_text(200 + i, 97 + i) for i in range(3)) + lr_text(255) + bytes([LR_HELLO, 0, 1])
    seeds["logger-put"] = bytes([3, LR_PUT]) + lr_fields_round() + bytes([LR_PUT]) \
        + lr_fields_hello() + lr_event(2, 0, 1, 2, 0x1000000, 3) + bytes([LR_CAN, 31] * 4)
    seeds["logger-peek-drop"] = bytes([3]) + lr_text(40) + lr_event() + lr_text(3) \
        + bytes([LR_PEEK, 250, LR_PEEK, 10, LR_DROP, LR_PEEK, 20, LR_POP, 250, LR_DROP, LR_DROP,
                 LR_PEEK, 250])
    return seeds


# logcan: slots byte (% 5), then op & 7 (6, 7 as 0, 1) and its arguments
# (fuzz_logcan.c): 0 raw frame, 1 layout frame, 2 record, 3 two records,
# 4 record losing a frame, 5 flush.
def lc_raw(fid, dlc, data=b"", extended=True, any_dlc=False):
    op = 0 | (0x40 if any_dlc else 0) | (0 if extended else 0x80)
    return bytes([op]) + struct.pack(">IB", fid, dlc) + data[:min(dlc % (256 if any_dlc else 9), 8)]


def lc_frame(rtype, kind, index, robot, data):
    return bytes([1, (rtype & 0x3F) | (kind << 6), index, robot, len(data)]) + data


def lc_rec(rec, max_frames=31):
    return bytes([2, max_frames, len(rec)]) + rec


def lc_two(a, b):
    return bytes([3, len(a)]) + a + bytes([len(b)]) + b


def lc_lossy(rec, lost):
    return bytes([4, len(rec)]) + rec + bytes([lost])


def logcan_seeds():
    recs = [b for code, name, b in golden()]
    big = hdr(5, 9) + bytes([2]) + bytes(range(1, 244))
    seeds = {}
    seeds["records"] = bytes([2]) + b"".join(lc_rec(r) for r in recs)
    seeds["record-max"] = bytes([1]) + lc_rec(big) + lc_rec(big, 30) + lc_rec(recs[0], 2)
    seeds["interleaved"] = bytes([2]) + lc_two(recs[0], recs[2]) + lc_two(big, hdr(5, 10) + b"\x01hello world")
    seeds["one-slot"] = bytes([1]) + lc_two(recs[0], recs[2]) + lc_two(recs[1], recs[4])
    seeds["no-slot"] = bytes([0]) + lc_rec(recs[0]) + lc_rec(recs[5]) + lc_two(recs[0], recs[5])
    seeds["lossy"] = bytes([4]) + lc_lossy(big, 0) + lc_lossy(big, 5) + lc_lossy(big, 30) \
        + lc_lossy(recs[0], 1) + bytes([5])
    seeds["evict"] = bytes([2]) + b"".join(
        lc_frame(3, 1, 0, r, bytes([30, 1, 2, 3, 4, 5, 6, 7])) for r in (1, 2, 3)) \
        + lc_frame(3, 2, 1, 1, bytes(8)) + lc_frame(3, 2, 1, 3, bytes(8)) + bytes([5])
    seeds["errors"] = bytes([3]) + lc_frame(3, 2, 1, 1, bytes(8)) \
        + lc_frame(3, 1, 0, 1, bytes([12, 1, 2, 3, 4, 5, 6, 7])) + lc_frame(3, 2, 2, 1, bytes(5)) \
        + lc_frame(3, 1, 0, 1, bytes([12, 1, 2, 3, 4, 5, 6, 7])) + lc_frame(3, 2, 1, 1, bytes(4)) \
        + lc_frame(3, 1, 0, 1, bytes([8, 1, 2, 3, 4, 5, 6, 7])) + lc_frame(3, 1, 0, 1, bytes(7)) \
        + lc_frame(3, 3, 0, 1, bytes(2)) + lc_frame(0, 0, 0, 1, bytes(2)) \
        + lc_frame(3, 0, 4, 1, bytes(2)) + lc_frame(3, 1, 0, 2, bytes([9]) + bytes(7)) \
        + lc_frame(3, 0, 0, 2, bytes(3))
    seeds["foreign"] = bytes([2]) + lc_raw(0x123, 8, bytes(8), extended=False) \
        + lc_raw(0x3FFFFFFF, 2, b"ab") + lc_raw(0x01800007, 12, bytes(8), any_dlc=True) \
        + lc_raw(0x01000007, 3, b"xyz") + bytes([5])
    return seeds


# snapshot: a mode byte (bit 0: 0 = the target puts the layout hash in
# front, 1 = the bytes are the whole snapshot), then the snapshot
# (fuzz_snapshot.c).  Real snapshots come from the black box of a short
# emulated run, as a lab's log holds them: the SNAP parts put together.
def recorded_snapshots(rounds=101, snap_period=50):
    """{name: snapshot bytes} of robot 90 of paper193 (12 neighbours) and a
    patroller at rounds 0, 50 and 100, and {name: record} of one INPUT,
    OUTPUT and SNAP record of each; None without the host package."""
    import tempfile
    sys.path.insert(0, os.path.join(HERE, "..", "..", "host"))
    try:
        from tripatrol.env import resolve
        from tripatrol.logs.mcapio import read_log
        from tripatrol.sim.emulator import run_emulated
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as d:
        res = run_emulated(resolve("paper193"), "lfv-e", robots=3, rounds=rounds, move_rounds=1,
                           record=d, record_robots=[90, 65532], snap_period=snap_period)
        snaps, real = {}, {}
        # 65532: the first of the 3 patrollers (they take the top robot ids)
        for rid, who in ((90, "owner12"), (65532, "patroller")):
            parts = {}
            for r in read_log(res.recorded[rid]).records:
                if r.name == "snap":
                    v = r.values
                    parts.setdefault((r.round, v["snap"]), {})[v["part"]] = (v["parts"], v["data"])
                elif r.name in ("input", "output") and r.round == 60:
                    real.setdefault("%s-%s" % (r.name, who), r.raw)
                if r.name == "snap" and r.round == 50 and r.values["part"] == 1:
                    real.setdefault("snap-%s" % who, r.raw)
            for (rnd, _), got in sorted(parts.items()):
                total = next(iter(got.values()))[0]
                if sorted(got) == list(range(total)):
                    snaps["%s-r%d" % (who, rnd)] = b"".join(bytes(got[k][1]) for k in range(total))
    return snaps, real


def snapshot_seeds():
    got = recorded_snapshots()
    if got is None:
        return None
    snaps, real = got
    seeds = {}
    for name, s in snaps.items():
        seeds[name] = bytes([0]) + s[4:]          # the target adds the layout hash
        seeds[name + "-whole"] = bytes([1]) + s  # hash included
    s = snaps["owner12-r100"]
    seeds["short"] = bytes([0]) + s[4:-1]
    seeds["long"] = bytes([0]) + s[4:] + b"\x00"
    bad = bytearray(s)
    bad[0] ^= 0x01
    seeds["bad-layout"] = bytes([1]) + bytes(bad)
    seeds["empty"] = bytes([0])
    return seeds, real


# ---- the boot loader's port (tests/fuzz/fuzz_boot.c's script) ----

def boot_seeds():
    """Scripts of fuzz_boot: its NEW image (400 bytes + a 72-byte trailer)
    sent whole by XMODEM (128- and 1024-byte blocks) and by the Stellaris
    protocol, with a resent block, a cut, and the board's resets."""
    xm128 = b"".join(bytes([0xA0, n]) for n in range(1, 5)) + b"\xc0"
    xm1k = b"\xa1\x01\xc0"
    sf = (b"\x01\x55\x55" + b"\xb3\xb1\xb3" + b"\xb2\xb3" * 7 + b"\xb4")
    return {
        "xmodem-128": b"\x84" + xm128 + b"\xff",
        "xmodem-1k": b"\x84" + xm1k + b"\xff",
        "xmodem-damaged": b"\xa0\x01\xa2\x02\x10\xa0\x02\xa0\x02\xa0\x03\xa0\x04\xc0",
        "xmodem-cut": b"\xc2\x05\x01" + xm128 + b"\xff" + xm128,
        "xmodem-timeout": b"\xa0\x01\x05\x01\x03\xfc\x00\x00\x00\x9f\x9f\xa0\x02\xc1\xc1",
        "stellaris": sf,
        "stellaris-cut": b"\xc2\x09\x00" + sf + b"\xff" + sf,
        "stellaris-raw": b"\x0a\x00\x00\x03\x20\x20\x03\x23\x23\x00\xcc\x0b" + b"\xb0\x05\x21\x00\x00\x00\x00",
    }


# ---- SHA-256 / HMAC (tests/fuzz/fuzz_crypto.c's layout) ----

def crypto_seeds():
    """Inputs of fuzz_crypto: [count | piece lengths | key length | key | message],
    at the block boundaries (55, 56, 64 bytes) and with a key over 64 bytes."""
    def seed(pieces, key, msg):
        return bytes([len(pieces)]) + bytes(pieces) + bytes([len(key)]) + key + msg
    return {
        "empty": seed([], b"", b""),
        "abc": seed([1], b"k", b"abc"),
        "pad-boundary": seed([55, 1], b"\x0b" * 20, b"a" * 56),
        "two-blocks": seed([63, 2, 64], b"Jefe", bytes(range(130))),
        "long-key": seed([7], b"\xaa" * 131, b"Test Using Larger Than Block-Size Key"),
    }


# ---- Ed25519 (tests/fuzz/fuzz_ed25519.c's layout) ----

def ed25519_seeds():
    """Inputs of fuzz_ed25519: [mode | pieces << 4, piece lengths, ...]:
    RFC 8032's TEST 1 and TEST 3 raw (mode 0), TEST SHA(abc) unchanged and
    with a bit of R, of the key and of the message changed (mode 1), with
    S + 3L (mode 2)."""
    t1 = bytes.fromhex("e5564300c360ac729086e2cc806e828a84877f1eb8e5d974d873e065224901555fb8821590a33bac"
                       "c61e39701cf9b46bd25bf5f0595bbe24655141438e7a100b"
                       "d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a")
    t3 = bytes.fromhex("6291d657deec24024827e69c3abe01a30ce548a284743a445e3680d7db5ac3ac18ff9b538d16f290"
                       "ae67f760984dc6594a7c15e9716ed28dc027beceea1ec40a"
                       "fc51cd8e6218a1a38da47ed00230f0580816ed13ba3303ac5deb911548908025af82")
    return {
        "test1": bytes([0]) + t1,
        "test3-pieces": bytes([0x20, 1, 0]) + t3,
        "abc": bytes([0x31, 7, 60, 1, 0xFF, 0xFF]),
        "abc-r-bit": bytes([0x01, 0x00, 0x05]),
        "abc-key-bit": bytes([0x01, 0x02, 0x10]),
        "abc-msg-bit": bytes([0x11, 32, 0x04, 0x00]),
        "abc-s-plus-3l": bytes([0x02, 2]),
    }


# ---- the re-flash decoder (tests/fuzz/fuzz_rlnc.c's layout) ----

def rlnc_seeds():
    """Inputs of fuzz_rlnc: [k | payload | mode | ...]: a page of 32 packets of
    26 bytes sent uncoded, then coded repairs (mode odd), and raw packets with
    wrong lengths (mode even)."""
    k, pay = 32, 26
    page = bytes((i * 7 + 3) & 0xFF for i in range(k * pay))
    def seeds(*ss):
        return b"".join(s.to_bytes(2, "big") for s in ss)
    coded = bytes([k, pay, 1]) + len(page).to_bytes(2, "big") + page
    return {
        "systematic": coded + seeds(*range(k)),
        "lossy": coded + seeds(*[i for i in range(k) if i % 3]) + seeds(*range(1000, 1012)),
        "repeats": coded + seeds(0x8000 | 40, 41, 0x8000 | 3) + seeds(*range(100, 140)),
        "short-page": bytes([8, 10, 3]) + (35).to_bytes(2, "big") + page[:35] + seeds(*range(8, 20)),
        "raw": bytes([4, 5, 0]) + bytes([0, 7]) + b"\x00\x09" + b"abcde" + bytes([1, 9, 1, 2, 3, 4, 5, 6, 7, 8, 9]),
    }


# ---- the IR driver's receiver (tests/fuzz/fuzz_rone_ir.c's layout) ----

def rone_ir_seeds():
    """Inputs of fuzz_rone_ir: [payload bits - 1 | options | ops]: whole frames
    of another robot (op 4, the light from the driver's own schedule), a
    send and its reflections (ops 5 and 6), raw receiver runs (ops 0..3)
    and silence (op 7); the payloads are beacons (protocol/messages.json)."""
    def frame(recv, facing, slot_max, payload):
        return bytes([0x80 | slot_max, recv]) + payload + bytes([facing])
    def send(payload):
        return bytes([0xA0, 0]) + payload
    def echo(runs, extra=0):
        return bytes([0xDF, extra]) * runs
    def raw(value, ticks):
        return bytes([ticks - 1, value])
    b1, b2 = beacon(0x0102, 1, 0x33), beacon(7)
    return {
        "beacon": bytes([39, 0]) + frame(0x03, 0x01, 19, b1) + bytes([0xE0, 3]),
        "beacon-near-far": bytes([39, 0]) + frame(0x18, 0x30, 6, b2) + frame(0x80, 0x81, 1, b1),
        "roneos-id": bytes([7, 0]) + frame(0x0C, 0x60, 12, b"\x2a") + frame(0xFF, 0xFF, 19, b"\x00"),
        "echo": bytes([39, 1]) + send(b1) + echo(20) + bytes([0xE0, 0]),
        "listen": bytes([39, 0x7E]) + raw(0x04, 6) + send(b2) + frame(0x40, 0x08, 9, b1) + echo(20, 0x01),
        "glitches": bytes([39, 0]) + raw(0x01, 1) + raw(0, 8) + raw(0xF0, 3) + raw(0x0F, 32) * 4
                    + frame(0x22, 0x02, 19, b2),
    }


def main():
    wire = {
        "beacon": bytes([IR]) + beacon(0x0102, 1, 0x33),
        "beacon-mapping": bytes([IR]) + beacon(7),
        "owner1": bytes([RADIO]) + owner(0x1234, 7, [(0xABCDEF, 0x102, 0x304, 5, 0xFFFE)]),
        "owner2": bytes([RADIO]) + owner(0x1234, 7, [(0xABCDEF, 0x102, 0x304, 5, 0xFFFE),
                                                     (1, 0x102, 0x506, 0xFFFF, 0)]),
        "request": bytes([RADIO]) + request(0x9000, 0x42, 200, 70000, True, 69999, 3),
        "request-plain": bytes([RADIO]) + request(0x9000, 0x42, 1, 70000),
        "reply": bytes([RADIO]) + reply(0x42, 0x9000, 200, 70000, 70001, 0x11, 0x11, 0x42, 0x77),
        "refusal": bytes([RADIO]) + refusal(0x42, 0x9000, 200, 70000, 4),
        "empty": bytes([RADIO]),
    }
    # The node target: M = 1 (sides 2..6) owns 10 = (1, 2, 3), 11 = (1, 3, 4).
    n = {}
    n["member-claims"] = (rec(RADIO, 0, 0, owner(2, 0, [(12, 1, 5, 3, 9)]))
                          + rec(RADIO, 0, 1, owner(4, 0, [(13, 1, 6, NONE16, 0)]))
                          + rec(IR, 0, 0, beacon(5)) + rec(IR, 0, 1, beacon(6)))
    n["request-cycle"] = (rec(IR, 0, 1, beacon(5))
                          + rec(RADIO, 0, 1, request(77, 1, 0, 10, True))
                          + rec(RADIO, 0, 1, request(77, 1, 0, 10, True, NONE24, 2))
                          + rec(RADIO, 0, 1, request(77, 1, 1, 11, True, 10, 0))
                          + rec(RADIO, 0, 1, request(78, 1, 0, 11, False)))
    n["patroller-locates"] = (rec(IR, 1, 0, beacon(1), 0) + rec(IR, 1, 0, beacon(2), 88)
                              + rec(IR, 1, 1, beacon(3), 176)
                              + rec(IR, 1, 0, beacon(1), 0) + rec(IR, 1, 0, beacon(2), 88)
                              + rec(IR, 1, 1, beacon(3), 176)
                              + rec(IR, 1, 0, beacon(1), 0) + rec(IR, 1, 0, beacon(2), 88)
                              + rec(IR, 1, 1, beacon(3), 176))
    n["patroller-reply"] = (rec(IR, 1, 0, beacon(1)) + rec(IR, 1, 0, beacon(2), 88)
                            + rec(IR, 1, 0, beacon(3), 176)
                            + rec(RADIO, 1, 1, owner(1, 1, [(10, 2, 3, NONE16, 0)]))
                            + rec(RADIO, 1, 1, reply(1, 900, 0, 10, 11, 1, 1, 3, 4))
                            + rec(RADIO, 1, 1, refusal(1, 900, 0, 10, 1)))
    n["hostile"] = (rec(IR, 0, 0, beacon(1)) + rec(RADIO, 0, 0, owner(2, 0, [(10, 1, 3, 0, 0)]))
                    + rec(RADIO, 0, 0, owner(3, 0, [(99, 1, 77, 0, 0)]))
                    + rec(RADIO, 0, 0, request(1, 1 if False else 2, 0, 10))
                    + rec(IR, 0, 1, b"\x01\x00\xff\xff\x00") + rec(RADIO, 0, 1, b"\x07" * 13))
    n["overflow"] = b"".join(rec(IR, i % 2, i % 7 == 6, beacon(100 + i)) for i in range(40))
    lr = logrec_seeds()
    snaps = snapshot_seeds()
    if snaps is None:
        print("seeds.py: the snapshot seeds need the built host package (make setup); "
              "corpus/snapshot and the logger's real black-box seeds are left as they are",
              file=sys.stderr)
        snaps = {}
    else:
        snaps, real = snaps
        for name, b in real.items():
            lr["rec-real-" + name] = bytes([0]) + b
    for sub, seeds in (("wire", wire), ("node", n), ("frame", frame_seeds()),
                       ("logrec", lr), ("logcan", logcan_seeds()), ("snapshot", snaps),
                       ("boot", boot_seeds()), ("crypto", crypto_seeds()),
                       ("ed25519", ed25519_seeds()), ("rlnc", rlnc_seeds()),
                       ("rone_ir", rone_ir_seeds())):
        d = os.path.join(HERE, "corpus", sub)
        os.makedirs(d, exist_ok=True)
        for name, data in seeds.items():
            with open(os.path.join(d, "seed-" + name), "wb") as f:
                f.write(data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
