#!/usr/bin/env python3
"""The black box's bandwidth, measured (docs/LOGS.md, "The black box: bandwidth").

Records a paper193 run with the emulator (robot 90, whose neighbour table
is full: 12 neighbours, and a patroller), with the firmware's own logger
and its black box on, reads the files back and counts, per round and per
record type, what the records cost on the r-one's two log links:

  UART  230400 baud 8N1 (10 bits a byte: 23040 bytes/s); a record is one
        frame (protocol/framing.md: record + CRC-16, COBS, 0x00), its bytes
        given by the C encoder (tp_frame_encode, through
        tripatrol.link.framing.encode_frame).
  CAN   1 Mbit/s, 29-bit identifiers; a record is the frames of
        firmware/log/include/tripatrol/logcan.h (tp_can_segment, checked
        against tp_can_frames_for), a frame of n data bytes counted at its
        worst-case length with bit stuffing:
            bits(n) = g + 8n + 13 + floor((g + 8n - 1) / 4),  g = 54
        (g: the 54 bits of an extended frame that are stuffed besides the
        data: SOF, 11-bit base id, SRR, IDE, 18-bit id extension, RTR, r1,
        r0, DLC 4, CRC 15; 13: CRC delimiter, ACK slot and delimiter, EOF 7
        and the 3-bit intermission, never stuffed; at most one stuff bit
        per 4 bits after the first: Davis, Burns, Bril, Lukkien 2007).
        8 data bytes: 160 bits.

The capacity of a round is what the link carries in one 500 ms round:
11,520 bytes on the UART, 500,000 bits on CAN.  Rounds are the world's:
every record a robot sends after world round k is stamped k * round_ms
in the file, so the records of one stamp are one round's (snapshot parts
included: they are taken before the step and leave with the round).

It also gives the theoretical worst round of a full inbox: the C logger's
own INPUT records (tp_logger_bbox_input) of TP_ROBOT_INBOX_MAX messages of
31 bytes (the longest an INPUT records; a radio packet carries at most
TP_RADIO_PAYLOAD_MAX = 30), the largest OUTPUT (TP_RADIO_TX_MAX packets),
a full snapshot (TP_SNAP_MAX) and the largest ordinary records (HELLO,
ROUND of TP_NBR_MAX neighbours and TP_OWNED_MAX owned triangles, DROPS),
plus an allowance for EVENT records (one per message taken, one decision
per request served, every neighbour lost, every triangle changing: an
allowance, not a proved bound).

    python tools/bbox_bandwidth.py [--rounds 600] [--snap-period 100] [--keep DIR] [--json]
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import re
import sys
import tempfile
from dataclasses import dataclass, field

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..")
if importlib.util.find_spec("tripatrol") is None:  # run from a checkout without the package installed
    sys.path.insert(0, os.path.join(ROOT, "host"))

from tripatrol._core import ffi, lib
from tripatrol.link.framing import encode_frame

UART_BAUD = 230400
UART_BITS_PER_BYTE = 10  # 8N1: start, 8 data, stop
CAN_BITRATE = 1_000_000
ROUND_MS = 500
ENV, POLICY, ROBOT = "paper193", "lfv-e", 90

BBOX = ("input", "output", "snap")
ORDINARY = ("hello", "round", "drops", "event", "text", "ack")

CAN_G_EXTENDED = 54  # stuffed bits of a 29-bit-id frame besides the data
CAN_TAIL = 13        # CRC delimiter, ACK 2, EOF 7, intermission 3


def can_frame_bits(n: int) -> int:
    """Worst-case bits on the bus of one 29-bit-id CAN frame of n data bytes."""
    g = CAN_G_EXTENDED
    return g + 8 * n + CAN_TAIL + (g + 8 * n - 1) // 4


def c_define(header: str, name: str) -> int:
    """An integer #define of a firmware header (for constants cffi does not see)."""
    with open(os.path.join(ROOT, header)) as f:
        m = re.search(r"^#define\s+%s\s+(\d+)u?\b" % re.escape(name), f.read(), re.M)
    if m is None:
        raise ValueError(f"{header} defines no integer {name}")
    return int(m.group(1))


def inbox_max() -> int:
    return c_define("firmware/robot/include/tripatrol/robot.h", "TP_ROBOT_INBOX_MAX")


def capacity(round_ms: float = ROUND_MS) -> dict:
    """What one round of round_ms carries: UART bytes, CAN bits."""
    return {"uart_bytes": UART_BAUD / UART_BITS_PER_BYTE * round_ms / 1000.0,
            "can_bits": CAN_BITRATE * round_ms / 1000.0}


@dataclass
class Cost:
    records: int = 0
    raw: int = 0        # record bytes
    uart: int = 0       # framed bytes on the UART
    can_frames: int = 0
    can_bits: int = 0
    ring: int = 0       # bytes the logger's ring holds for them (1 + length each)

    def add(self, other: "Cost") -> None:
        self.records += other.records
        self.raw += other.raw
        self.uart += other.uart
        self.can_frames += other.can_frames
        self.can_bits += other.can_bits
        self.ring += other.ring


_can_buf = ffi.new("tp_can_frame[]", int(lib.TP_CAN_MAX_FRAMES))


def record_cost(raw: bytes) -> Cost:
    """What one record costs on each link."""
    n = lib.tp_can_segment(raw, len(raw), _can_buf, int(lib.TP_CAN_MAX_FRAMES))
    if n <= 0 or n != lib.tp_can_frames_for(len(raw)):
        raise ValueError(f"a record of {len(raw)} bytes does not go on CAN ({n} frames)")
    bits = sum(can_frame_bits(int(_can_buf[k].dlc)) for k in range(n))
    return Cost(1, len(raw), len(encode_frame(raw)), n, bits, 1 + len(raw))


# ---- recording and measuring -------------------------------------------------------

def record_run(where: str, rounds: int = 600, robots: int = 3, robot: int = ROBOT,
               snap_period: int | None = None, seed: int = 0) -> dict[int, str]:
    """Record `robot` and the first patroller of an emulated paper193 run
    into where/robot-ID.mcap; {robot id: path}."""
    from tripatrol.env import resolve
    from tripatrol.sim.emulator import run_emulated
    from tripatrol.sim.world import MAX_ROBOT_ID
    patroller = MAX_ROBOT_ID + 1 - robots  # the patrollers take the top ids
    res = run_emulated(resolve(ENV), POLICY, robots=robots, rounds=rounds, move_rounds=1, seed=seed,
                       record=where, record_robots=[robot, patroller], snap_period=snap_period)
    return dict(res.recorded)


@dataclass
class Measure:
    robot: int
    rounds: int
    n_nbr_max: int
    lost: int                                   # records missing (seq gaps)
    msgs_max: int = 0                           # most messages one round's INPUT held
    per_type: dict[str, Cost] = field(default_factory=dict)          # totals
    per_type_max: dict[str, int] = field(default_factory=dict)       # worst round, UART bytes
    per_round: list[dict[str, Cost]] = field(default_factory=list)   # type -> cost, per round
    snap_rounds: list[int] = field(default_factory=list)             # indices into per_round
    # per_round[k] is world round k (the file stamps its records k * round_ms after the
    # start; a patroller that joins later counts its own rounds from 0 then)

    def group(self, i: int, names) -> Cost:
        c = Cost()
        for name in names:
            if name in self.per_round[i]:
                c.add(self.per_round[i][name])
        return c

    def total(self, i: int) -> Cost:
        return self.group(i, list(self.per_round[i]))

    def mean(self, names=None) -> Cost:
        c = Cost()
        for name, v in self.per_type.items():
            if names is None or name in names:
                c.add(v)
        n = max(self.rounds, 1)
        return Cost(c.records, c.raw // n, c.uart / n, c.can_frames / n, c.can_bits / n, c.ring / n)

    def worst(self, names=None, key="uart", rounds=None) -> tuple[int, Cost]:
        """(round index, its cost) of the round costing most on `key`."""
        best, at = None, -1
        for i in (range(len(self.per_round)) if rounds is None else rounds):
            c = self.total(i) if names is None else self.group(i, names)
            if best is None or getattr(c, key) > getattr(best, key):
                best, at = c, i
        return at, best or Cost()


def measure(path: str) -> Measure:
    """Per round and per record type costs of one recorded robot's file."""
    from tripatrol.logs.mcapio import read_log
    lf = read_log(path)
    by_t: dict[int, dict[str, Cost]] = {}
    robot, n_nbr, lost, last = None, 0, 0, None
    inbox: dict[int, int] = {}
    for r in lf.records:
        if r.robot is None:
            continue
        robot = r.robot
        name = r.name or r.type
        by_t.setdefault(r.t, {}).setdefault(name, Cost()).add(record_cost(r.raw))
        if r.name == "round" and r.ok:
            n_nbr = max(n_nbr, int(r.values.get("n_nbr", 0)))
        if r.name == "input" and r.ok:
            msgs = bytes(r.values["msgs"])
            i = 0
            while i < len(msgs):
                i += 2 + (msgs[i] & 0x1F)
                inbox[r.t] = inbox.get(r.t, 0) + 1
        if r.seq is not None:
            if last is not None:
                lost += (r.seq - last - 1) % 256
            last = r.seq
    m = Measure(robot=robot if robot is not None else -1, rounds=len(by_t), n_nbr_max=n_nbr, lost=lost,
                msgs_max=max(inbox.values(), default=0))
    for i, t in enumerate(sorted(by_t)):
        m.per_round.append(by_t[t])
        if "snap" in by_t[t]:
            m.snap_rounds.append(i)
        for name, c in by_t[t].items():
            m.per_type.setdefault(name, Cost()).add(c)
            m.per_type_max[name] = max(m.per_type_max.get(name, 0), c.uart)
    return m


# ---- the theoretical worst round -------------------------------------------------------

def input_lengths(n_msgs: int, msg_len: int) -> list[int]:
    """Lengths of the INPUT records of n_msgs messages of msg_len bytes, as
    tp_logger_bbox_input cuts them (2 + len bytes a message, parts of at
    most TP_LOG_INPUT_MSGS_MAX bytes, at most TP_LOG_INPUT_PARTS parts)."""
    cap, parts_max, per = int(lib.TP_LOG_INPUT_MSGS_MAX), int(lib.TP_LOG_INPUT_PARTS), 2 + min(msg_len, 31)
    parts, used = [], 0
    for _ in range(n_msgs):
        if used + per > cap and len(parts) < parts_max - 1:
            parts.append(used)
            used = 0
        if used + per > cap:
            break
        used += per
    parts.append(used)
    return [int(lib.TP_LOG_HDR_LEN) + 1 + n for n in parts]


def full_inbox_input(n_msgs: int | None = None, msg_len: int = 31) -> tuple[list[bytes], int]:
    """What the C logger itself (tp_logger_bbox_input, a fresh logger with
    its black box on) queues for an inbox of n_msgs radio messages of
    msg_len bytes (default: TP_ROBOT_INBOX_MAX of 31): (the INPUT records
    it kept, in order; how many it lost because its ring was full)."""
    n_msgs = inbox_max() if n_msgs is None else n_msgs
    keep = []
    rx = ffi.new("tp_rx[]", n_msgs)
    for k in range(n_msgs):
        data = ffi.new("uint8_t[]", bytes([2]) + bytes((k + j) & 0xFF for j in range(msg_len - 1)))
        keep.append(data)
        rx[k].data, rx[k].len, rx[k].chan, rx[k].bearing = data, msg_len, lib.TP_CHAN_RADIO, 0
    inbox = ffi.new("tp_inbox *")
    inbox.rx, inbox.n, inbox.moved = rx, n_msgs, 0
    lg = ffi.new("tp_logger *")
    lib.tp_logger_init(lg, 1, 0, ROUND_MS)
    lg.en_bbox = 1
    cfg = ffi.new("tp_node_cfg *")
    lib.tp_node_cfg_default(cfg, 1, 0)
    node = ffi.new("tp_node *")
    if lib.tp_node_init(node, cfg) != 0:
        raise RuntimeError("tp_node_init refused the default configuration")
    lost0 = int(lg.lost)
    lib.tp_logger_bbox_input(lg, node, inbox)
    buf, recs = ffi.new("uint8_t[]", int(lib.TP_LOG_MAX_LEN)), []
    while True:
        n = lib.tp_logger_pop(lg, buf, int(lib.TP_LOG_MAX_LEN))
        if n == 0:
            break
        recs.append(bytes(ffi.buffer(buf, n)))
    return [r for r in recs if r[0] == 7], int(lg.lost) - lost0


def theoretical() -> dict[str, list[int]]:
    """Record lengths of the worst round, by type (INPUT as the C logger
    cuts a full inbox; the others at their largest lengths)."""
    hdr = int(lib.TP_LOG_HDR_LEN)
    snap = int(lib.TP_SNAP_MAX)
    part = int(lib.TP_LOG_SNAP_DATA_MAX)
    snap_lens = [hdr + 5 + min(part, snap - k) for k in range(0, snap, part)]
    n_events = (inbox_max() + int(lib.TP_REQ_PER_ROUND) + int(lib.TP_NBR_MAX) + int(lib.TP_TRI_MAX))
    return {
        "input": input_lengths(inbox_max(), 31),
        "output": [hdr + 13 + 4 * int(lib.TP_RADIO_TX_MAX)],
        "snap": snap_lens,
        "hello": [int(lib.TP_LOG_HELLO_LEN)],
        "round": [hdr + 7 + 2 * min(int(lib.TP_NBR_MAX), 24)
                  + int(lib.TP_LOG_ROUND_OWNED_LEN) * min(int(lib.TP_OWNED_MAX), 12)],
        "drops": [hdr + 5 + 4 * (int(lib.TP_DROP_COUNT) - 1)],
        "event": [int(lib.TP_LOG_EVENT_LEN)] * n_events,
    }


def theoretical_costs() -> dict[str, Cost]:
    out = {}
    for name, lens in theoretical().items():
        c = Cost()
        for n in lens:
            c.add(record_cost(bytes([1]) + bytes(n - 1)))  # a record's costs depend on its length
        out[name] = c
    return out


# ---- the table -------------------------------------------------------------------------

def _pct(x: float, cap: float) -> str:
    return f"{100.0 * x / cap:5.1f} %"


def rows(m: Measure, cap: dict) -> list[tuple]:
    """(what, UART bytes, % UART, CAN frames, CAN bits, % CAN) rows of one robot."""
    out = []
    order = [t for t in BBOX + ORDINARY if t in m.per_type] + \
        sorted(t for t in m.per_type if t not in BBOX + ORDINARY)
    for name in order:
        c = m.mean([name])
        out.append((f"  {name} (mean)", c.uart, _pct(c.uart, cap["uart_bytes"]), c.can_frames,
                    c.can_bits, _pct(c.can_bits, cap["can_bits"])))
    for label, names in (("black box", BBOX), ("ordinary", ORDINARY), ("all", None)):
        c = m.mean(names)
        out.append((f"{label}, mean round", c.uart, _pct(c.uart, cap["uart_bytes"]), c.can_frames,
                    c.can_bits, _pct(c.can_bits, cap["can_bits"])))
        for key, _ckey in (("uart", "uart_bytes"), ("can_bits", "can_bits")):
            i, w = m.worst(names, key)
            if key == "uart":
                out.append((f"{label}, worst round (world round {i}{', a snapshot' if i in m.snap_rounds else ''})",
                            w.uart, _pct(w.uart, cap["uart_bytes"]), w.can_frames, w.can_bits,
                            _pct(w.can_bits, cap["can_bits"])))
    nos = [i for i in range(len(m.per_round)) if i not in m.snap_rounds]
    if nos:
        i, w = m.worst(None, "uart", nos)
        out.append((f"all, worst round without a snapshot (world round {i})", w.uart, _pct(w.uart, cap["uart_bytes"]),
                    w.can_frames, w.can_bits, _pct(w.can_bits, cap["can_bits"])))
    return out


def print_table(title: str, table, out=sys.stdout) -> None:
    print(title, file=out)
    print(f"  {'':56s} {'UART B':>8s} {'of UART':>8s} {'CAN fr':>7s} {'CAN bits':>9s} {'of CAN':>8s}",
          file=out)
    for what, uart, pu, frames, bits, pc in table:
        print(f"  {what:56s} {uart:8.0f} {pu:>8s} {frames:7.1f} {bits:9.0f} {pc:>8s}", file=out)


def report(ms: list[Measure], cap: dict, out=sys.stdout) -> dict:
    summary = {"capacity": cap, "robots": {}}
    for m in ms:
        print_table(f"robot {m.robot}: {m.rounds} rounds, up to {m.n_nbr_max} neighbours and "
                    f"{m.msgs_max} messages a round, {len(m.snap_rounds)} snapshot rounds, "
                    f"{m.lost} records lost", rows(m, cap), out)
        _, w = m.worst(None, "uart")
        _, wb = m.worst(BBOX, "uart")
        _, wr = m.worst(None, "ring", [i for i in range(len(m.per_round)) if i not in m.snap_rounds])
        summary["robots"][m.robot] = {
            "rounds": m.rounds, "n_nbr_max": m.n_nbr_max, "msgs_max": m.msgs_max, "lost": m.lost,
            "mean_uart": m.mean().uart, "mean_bbox_uart": m.mean(BBOX).uart,
            "worst_uart": w.uart, "worst_bbox_uart": wb.uart, "worst_can_bits": m.worst(None, "can_bits")[1].can_bits,
            "worst_ring_no_snap": wr.ring,
            "per_type_mean_uart": {k: m.mean([k]).uart for k in m.per_type},
        }
        print(file=out)
    th = theoretical_costs()
    table = []
    for name, c in th.items():
        table.append((f"  {name} ({c.records} records)", c.uart, _pct(c.uart, cap["uart_bytes"]),
                      c.can_frames, c.can_bits, _pct(c.can_bits, cap["can_bits"])))
    tot = {}
    for label, names in (("black box", BBOX), ("ordinary, events included", ORDINARY), ("all", BBOX + ORDINARY)):
        c = Cost()
        for name in names:
            if name in th:
                c.add(th[name])
        tot[label] = c
        table.append((label, c.uart, _pct(c.uart, cap["uart_bytes"]), c.can_frames, c.can_bits,
                      _pct(c.can_bits, cap["can_bits"])))
    print_table(f"theoretical worst round: a full inbox ({inbox_max()} messages of 31 bytes), a full "
                f"snapshot ({int(lib.TP_SNAP_MAX)} bytes), the largest OUTPUT, HELLO, ROUND and DROPS, "
                f"{th['event'].records} EVENTs", table, out)
    ins = th["input"]
    kept, lost = full_inbox_input()
    print(f"  the full inbox's INPUT needs {ins.ring} bytes of the logger's {int(lib.TP_LOG_RING)}-byte ring "
          f"at once (a round's records other than the SNAP parts wait for the drain after the step): "
          f"an empty C logger keeps {len(kept)} of its {ins.records} parts and loses {lost}", file=out)
    summary["full_inbox_ring"] = {"need": ins.ring, "ring": int(lib.TP_LOG_RING), "kept": len(kept), "lost": lost}
    summary["theoretical"] = {k: {"records": c.records, "raw": c.raw, "uart": c.uart, "can_frames": c.can_frames,
                                  "can_bits": c.can_bits, "ring": c.ring} for k, c in th.items()}
    summary["theoretical_total"] = {k: {"uart": c.uart, "can_bits": c.can_bits, "ring": c.ring}
                                    for k, c in tot.items()}
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=600)
    ap.add_argument("--snap-period", type=int, default=None,
                    help=f"rounds between snapshots (default {int(lib.TP_LOG_DEFAULT_SNAP_PERIOD)})")
    ap.add_argument("--keep", metavar="DIR", help="record into DIR and keep the files")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON after the tables")
    args = ap.parse_args(argv)
    cap = capacity()
    print(f"capacity of a {ROUND_MS} ms round: UART {cap['uart_bytes']:.0f} bytes "
          f"({UART_BAUD} baud 8N1), CAN {cap['can_bits']:.0f} bits ({CAN_BITRATE} bit/s, 29-bit ids, "
          f"worst-case stuffing: an 8-byte frame is {can_frame_bits(8)} bits)\n")
    with tempfile.TemporaryDirectory() as tmp:
        where = args.keep or tmp
        paths = record_run(where, rounds=args.rounds, snap_period=args.snap_period)
        ms = [measure(paths[rid]) for rid in sorted(paths)]
    summary = report(ms, cap)
    if args.json:
        print(json.dumps(summary, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
