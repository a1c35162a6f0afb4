"""`tripatrol robot`: host commands to running robots (ping, a HELLO, the
hand-over to the boot loader), over a serial port or a CAN bus."""
from __future__ import annotations

import sys

from .. import argtypes
from .._core import lib
from ..cnames import names
from ..errors import RunFailure, TripatrolError
from ..link import commands
from ..link.can import open_bus
from ..link.uart import open_serial
from ._output import print_json, print_table

#: the loader's modes ENTER_LOADER can ask for (tp_log_loader_mode)
MODES = names(lib.tp_log_loader_mode_name, lib.TP_LOG_LOADER_MODES)

EPILOG = """exit status: 0 every robot asked answered ok; 1 a robot answered but
refused (e.g. enter-loader on an image with no loader to hand over to: the
tripatrol-loader and emulated images); 2 bad arguments, or a port that
cannot be opened; 6 no answer, or the port failed while open."""


def register(sub) -> None:
    p = sub.add_parser("robot", help="send a host command to running robots (ping, hello, enter-loader)",
                       description="Send one host command (protocol/records.json) to a robot, or to every "
                                   "robot on the link (no --robot), and print each robot's ACK. "
                                   "enter-loader hands the robot over to the r-one's own boot loader in "
                                   f"MODE ({', '.join(MODES)}), as typing bx, bh or br on its "
                                   "console does; on a serial port the loader's first line is shown.",
                       epilog=EPILOG)
    p.add_argument("action", choices=("ping", "hello", "enter-loader"))
    p.add_argument("mode", nargs="?", choices=MODES,
                   help=f"enter-loader: the loader's mode (default {MODES[0]})")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--port", metavar="URL", help="serial port or pyserial URL")
    src.add_argument("--can", metavar="INTERFACE:CHANNEL", help="python-can bus")
    p.add_argument("--robot", type=argtypes.c_int("tp_robot_id", high=int(lib.TP_ROBOT_NONE) - 1), metavar="ID",
                   help="one robot (default: every robot)")
    p.add_argument("--baud", type=argtypes.positive_int, default=230400, help="serial baud rate (default 230400)")
    p.add_argument("--timeout", type=argtypes.positive_float, default=2.0, metavar="S",
                   help="seconds to wait for the ACKs (default 2)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


_NAMES = {"ping": "ping", "hello": "hello_req", "enter-loader": "enter_loader"}


def run(args) -> int:
    if args.mode is not None and args.action != "enter-loader":
        raise TripatrolError(f"robot {args.action}: MODE goes with enter-loader only")
    values = {"mode": args.mode or MODES[0]} if args.action == "enter-loader" else {}
    robot = commands.known_robot(args.robot)
    name = _NAMES[args.action]
    if args.port:
        port = open_serial(args.port, args.baud)
        try:
            answers = commands.send_serial(port, name, robot, timeout=args.timeout,
                                           linger=0.5 if args.action == "enter-loader" else 0.0, **values)
        finally:
            port.close()
    else:
        bus = open_bus(args.can)
        try:
            answers = commands.send_can(bus, name, robot, timeout=args.timeout, **values)
        finally:
            bus.shutdown()
    if args.robot is not None:
        try:
            commands.check_one(answers, args.robot, args.action, args.timeout)
        except commands.CommandError as e:
            if answers:  # it answered, but refused: exit 1, still in --json
                if args.json:
                    print_json({"ok": False, "error": str(e), "answers": [vars(a) | {"records": []}
                                                                          for a in answers]})
                else:
                    print(f"tripatrol: {e}", file=sys.stderr)
                return 1
            raise
    elif not answers:
        raise RunFailure(f"no robot answered {args.action} within {args.timeout:g} s")
    ok = all(a.status == "ok" for a in answers)
    if args.json:
        print_json({"ok": ok, "answers": [{"robot": a.robot, "status": a.status, "text": a.text}
                                          for a in sorted(answers, key=lambda a: a.robot)]})
    else:
        rows = [(a.robot, a.status, a.text.strip().splitlines()[0] if a.text.strip() else "")
                for a in sorted(answers, key=lambda a: a.robot)]
        print_table(("robot", "answer", "then on the line"), rows)
    return 0 if ok else 1
