"""`tripatrol log ...`: capture, show, count and export experiment logs."""
from __future__ import annotations

import os
import sys

from .. import argtypes, outputs
from .._core import lib
from ..errors import TripatrolError
from ..link.can import RECEIVE_BUFFER, check_between_processes, open_bus, to_messages
from ..link.framing import encode_frame
from ..link.uart import open_serial
from ..logs.analyze import describe, export_csv, export_jsonl, select, stats
from ..logs.capture import Capture, capture_can, capture_serial, status_stream
from ..logs.mcapio import LogWriter, read_log
from ..logs.standin import StandinRobot
from ..logs.stream import LogStream, StreamClosed, parse_log_stream
from ..outputs import check, open_stream
from ..protocol import get
from ._output import add_force, print_fields, print_json, print_table


def register(sub) -> None:
    p = sub.add_parser("log", help="capture and inspect robot log streams (serial, CAN)",
                       description="Capture a robot log stream (COBS frames over serial, or CAN frames) "
                                   "into an MCAP file, and look at it afterwards. See docs/LOGS.md.")
    lsub = p.add_subparsers(dest="log_command", metavar="ACTION")
    lsub.required = True

    q = lsub.add_parser("capture", help="capture a log stream into an MCAP file",
                        description="Read a log stream from a serial port (any pyserial URL: /dev/ttyUSB0, "
                                    "/dev/pts/N, socket://127.0.0.1:PORT, loop://) or a CAN bus (any "
                                    "python-can interface: socketcan:can0, udp_multicast:ADDR between "
                                    "processes on one machine) and write raw bytes or frames, decoded "
                                    "records and metadata to FILE (MCAP, opens in Foxglove). A socket:// "
                                    "port is retried for --connect-wait seconds (default 5) while nobody "
                                    "listens yet. Runs until Ctrl-C, --duration, --max-records, or the end "
                                    "of the stream (a socket:// or pty stream closed by the other end; on "
                                    "CAN, every robot heard has ended its stream); the file is flushed at "
                                    "least every --flush seconds, so a killed capture keeps all but the "
                                    "last moments.")
    src = q.add_mutually_exclusive_group(required=True)
    src.add_argument("--port", metavar="URL", help="serial port or pyserial URL")
    src.add_argument("--can", metavar="INTERFACE:CHANNEL", help="python-can bus")
    q.add_argument("--baud", type=argtypes.positive_int, default=230400, help="serial baud rate (default 230400)")
    q.add_argument("--connect-wait", type=argtypes.nonnegative_float, default=5.0, metavar="S",
                   help="socket://: keep trying to connect for S seconds (default 5)")
    q.add_argument("-o", "--output", required=True, metavar="FILE.mcap")
    add_force(q, "FILE.mcap (and the --can-log file)")
    q.add_argument("--can-log", metavar="FILE", help="CAN: also write the raw frames (.log candump, .asc, .blf)")
    q.add_argument("--duration", type=argtypes.positive_float, metavar="S", help="stop after S seconds")
    q.add_argument("--max-records", type=argtypes.positive_int, metavar="N", help="stop after N records")
    q.add_argument("--flush", type=argtypes.positive_float, default=0.5, metavar="S",
                   help="flush the file every S seconds (default 0.5)")
    q.add_argument("--compression", choices=("zstd", "lz4", "none"), default="zstd")
    q.add_argument("--hello", action="store_true", help="ask every robot for a HELLO at the start")
    q.add_argument("--run", metavar="ID",
                   help="say which run the capture is of (the file's \"tripatrol.run\" metadata): give the "
                        "captures of one experiment the same ID, so that `tripatrol replay DIR` takes "
                        "them as one run and refuses files of another")
    q.add_argument("--quiet", action="store_true", help="no status line, no summary")
    q.set_defaults(func=run_capture)

    q = lsub.add_parser("show", help="print the records of a log, one per line")
    q.add_argument("file", metavar="FILE")
    _filters(q)
    q.add_argument("--limit", type=argtypes.positive_int, metavar="N", help="at most N records")
    q.set_defaults(func=run_show)

    q = lsub.add_parser("stats", help="counts: records, bad frames, robots, rounds",
                        description="Count what a log holds. With --json: one object with at least "
                                    "records, bad_frames, robots, first_round, last_round.")
    q.add_argument("file", metavar="FILE")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.set_defaults(func=run_stats)

    q = lsub.add_parser("export", help="write the decoded records as CSV or JSON lines")
    q.add_argument("file", metavar="FILE")
    fmt = q.add_mutually_exclusive_group(required=True)
    fmt.add_argument("--csv", action="store_true")
    fmt.add_argument("--jsonl", action="store_true")
    q.add_argument("-o", "--output", metavar="OUT", help="write to OUT (default: standard output)")
    add_force(q, "OUT")
    _filters(q)
    q.set_defaults(func=run_export)

    q = lsub.add_parser("synth", help="serve stand-in robot log streams (made by the firmware's C logger)",
                        description="Serve the log stream of stand-in robots (made-up values, real bytes: "
                                    "the firmware's C logger and encoders) on tcp:HOST:PORT (waits for a "
                                    "client), pty (prints its path) or can:INTERFACE:CHANNEL, for trying "
                                    "`tripatrol log capture` without robots. The emulator serves real "
                                    "ones with `tripatrol sim ... --log-stream`.")
    q.add_argument("streams", nargs="+", metavar="ROBOT=TARGET",
                   help="e.g. 3=tcp:127.0.0.1:5000, 4=pty, 5=can:udp_multicast:239.74.163.2")
    q.add_argument("--rounds", type=argtypes.positive_int, default=100, help="rounds to send (default 100)")
    q.add_argument("--realtime", action="store_true", help="pace rounds at --round-ms")
    q.add_argument("--round-ms", type=argtypes.round_ms, default=500.0, metavar="MS",
                   help="round length (default 500)")
    q.add_argument("--baud", type=argtypes.positive_int, metavar="B", help="byte streams: hold to B baud")
    q.add_argument("--seed", type=argtypes.seed, default=0)
    q.add_argument("--bulk", type=_bulk, default=0, metavar="K",
                   help="K extra console lines per round (at most the logger's ring in bytes, "
                        "TP_LOG_RING: more could not fit a round anyway)")
    q.add_argument("--wait", type=argtypes.positive_float, metavar="S",
                   help="give up when no reader comes within S seconds")
    q.set_defaults(func=run_synth)


def _bulk(text: str) -> int:
    """--bulk: 0 .. TP_LOG_RING lines a round (a line takes a byte at least)."""
    return argtypes.c_int("int64_t", 0, int(lib.TP_LOG_RING))(text)


def _filters(q) -> None:
    q.add_argument("--robot", type=argtypes.integer, metavar="ID", help="only this robot")
    q.add_argument("--type", metavar="T", help="only this record type (event, round, ..., unknown, or a code)")
    q.add_argument("--from", dest="first", type=argtypes.integer, metavar="R", help="rounds from R")
    q.add_argument("--to", dest="last", type=argtypes.integer, metavar="R", help="rounds up to R")


# ---- capture ------------------------------------------------------------------------

def run_capture(args) -> int:

    proto = get()
    if args.can_log and not args.can:
        raise TripatrolError("--can-log goes with --can")
    outputs.check(args.output, args.force)  # before the port opens: nothing is read for nothing
    if args.can_log:
        outputs.check(args.can_log, args.force, "--can-log")
    if args.port:
        port = open_serial(args.port, args.baud, connect_wait=args.connect_wait)
        source = f"serial {args.port} @ {args.baud}"
    else:
        check_between_processes(args.can, "--can")
        bus = open_bus(args.can, receive_buffer=RECEIVE_BUFFER)
        source = f"can {args.can}"
    try:
        run = {"run": args.run, "protocol_hash": f"0x{proto.hash:08X}"} if args.run else None
        writer = LogWriter(args.output, proto, source, flush_every=args.flush, compression=args.compression,
                           run=run, force=args.force)
        cap = Capture(writer, proto, status_out=None if args.quiet else status_stream())
        hello = proto.encode("hello_req", {"robot": int(lib.TP_ROBOT_NONE), "token": 0}) if args.hello else None
        if args.port:
            if hello:
                port.write(encode_frame(hello))
            stats = capture_serial(port, cap, duration=args.duration, max_records=args.max_records)
        else:
            if hello:
                for msg in to_messages(hello):
                    bus.send(msg)
            stats = capture_can(bus, cap, can_log=args.can_log, force=args.force, duration=args.duration,
                                max_records=args.max_records)
    finally:
        if args.port:
            port.close()
        else:
            bus.shutdown()
    if not args.quiet:
        robots = stats["robots"]
        extra = f", {stats['unknown']} of unknown types (kept raw)" if stats["unknown"] else ""
        lost = f", {stats['lost']} lost" if stats["lost"] else ""
        print(f"captured {stats['records']} records from {len(robots)} robot(s), "
              f"{stats['bad_frames']} bad frames{extra}{lost} into {args.output} ({stats['end']})",
              file=sys.stderr)
    return 0


# ---- show / stats / export -------------------------------------------------------------

def _load(path: str):
    if not os.path.exists(path):
        raise TripatrolError(f"{path}: no such file")
    log = read_log(path)
    if log.truncated:
        print(f"tripatrol: warning: {path} ends early ({log.truncation}); "
              f"read up to its last complete chunk", file=sys.stderr)
    if log.damaged:
        print(f"tripatrol: warning: {path} has {len(log.damaged)} damaged chunk(s) (skipped, "
              f"{log.lost_in_file} records lost with them); read the rest", file=sys.stderr)
    return log


def _selected(args, log):
    return select(log, robot=args.robot, rtype=args.type, first=args.first, last=args.last)


def run_show(args) -> int:
    log = _load(args.file)
    recs = _selected(args, log)
    if args.limit:
        recs = recs[:args.limit]
    for r in recs:
        print(describe(r, log.protocol))
    return 0


def run_stats(args) -> int:
    log = _load(args.file)
    s = stats(log)
    if args.json:
        print_json(s)
        return 0
    drops = ", ".join(f"{k} {v}" for k, v in {**s["frame_drops"], **s["can_drops"]}.items() if v)
    print_fields([
        ("file", s["file"]),
        ("source", s["source"]),
        ("start", s["start_time"]),
        ("protocol", (s["protocol_hash"] or "- (the file names none)")
         + (f" (robots {', '.join(map(str, s['protocol_differs']))} speak another: see their HELLO)"
            if s["protocol_differs"] else "")),
        ("complete", "yes" if s["complete"] else f"no ({s['incomplete']})"),
        ("records", s["records"]),
        ("bad frames", f"{s['bad_frames']}" + (f" ({drops})" if drops else "")),
        ("lost", f"{s['lost']}" + (f" ({s['lost_in_file']} in damaged chunks of the file)"
                                    if s["lost_in_file"] else "")),
        ("unknown types", ", ".join(f"{k}: {v}" for k, v in s["unknown_types"].items()) or "none"),
        ("malformed", s["malformed"]),
        ("robot ids", ", ".join(map(str, s["robots"])) or "none"),
        ("rounds", f"{s['first_round']} .. {s['last_round']}" if s["robots"] else "-"),
        ("duration", f"{s['duration']:.1f} s"),
    ])
    if s["by_type"]:
        print()
        print_table(["type", "records"], sorted(s["by_type"].items()))
    if s["per_robot"]:
        print()
        print_table(["robot id", "records", "sent", "lost", "first round", "last round", "protocol"],
                    [[int(k), v["records"], v.get("sent"), v["lost"], v["first_round"], v["last_round"],
                      v.get("protocol_hash")] for k, v in s["per_robot"].items()])
    return 0


def run_export(args) -> int:
    if args.output:
        check(args.output, args.force)
    log = _load(args.file)
    recs = _selected(args, log)
    out = sys.stdout
    if args.output:
        out = open_stream(args.output, force=args.force, binary=False)
    try:
        n = export_csv(recs, out) if args.csv else export_jsonl(recs, out)
    finally:
        if out is not sys.stdout:
            out.close()
    if args.output:
        print(f"wrote {n} records to {args.output}", file=sys.stderr)
    return 0


# ---- synth ------------------------------------------------------------------------------

def run_synth(args) -> int:

    specs = [parse_log_stream(s) for s in args.streams]
    for _, target in specs:
        if target.kind == "can":
            check_between_processes(f"{target.interface}:{target.channel}", "log synth")
    robots = [r for r, _ in specs]
    if len(set(robots)) != len(robots):
        raise TripatrolError("each robot can have one log stream")

    def say(text: str) -> None:
        print(text, flush=True)

    streams, bots = [], []
    try:
        for rid, target in specs:
            bot = StandinRobot(rid, seed=args.seed + rid, round_ms=int(args.round_ms), bulk=args.bulk)
            s = LogStream(target, robot=rid, realtime=args.realtime, round_ms=args.round_ms,
                          baud=args.baud, announce=say, on_command=bot.command)
            s.open()
            streams.append(s)
            bots.append(bot)
        for s in streams:
            s.wait_ready(args.wait)
        live = list(range(len(streams)))
        for _ in range(args.rounds):
            for i in list(live):
                try:
                    streams[i].send_round(bots[i].step())
                except StreamClosed as e:
                    print(f"tripatrol: {e}", file=sys.stderr)
                    live.remove(i)
            if not live:
                break
    except KeyboardInterrupt:
        pass
    finally:
        for s in streams:
            s.close()
    for s in streams:
        print(f"robot {s.robot}: {s.rounds} rounds, {s.records} records sent", file=sys.stderr)
    return 0
