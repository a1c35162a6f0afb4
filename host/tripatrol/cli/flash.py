"""`tripatrol flash IMAGE --port URL`: send a firmware image to a robot's
boot loader (XMODEM-1K or the Stellaris serial boot loader protocol)."""
from __future__ import annotations

import argparse
import sys
import textwrap

from .. import argtypes
from ..errors import TripatrolError
from ..flash import rone, session, stellaris
from ..image import sign
from ..progress import ProgressBar
from ..protocol import boot
from . import flash_swarm
from ._output import print_fields, print_json
from .image import address, target_name, version

RONE_EPILOG = """\
An image for the r-one's own map (--target rone, or inferred: an image at
0x0) goes the way the r-one's own loader (ronebl) needs, always: if ronebl does not already
NAK, the running application is sent bx and ronebl's banner and NAK awaited;
then XMODEM-1K in 1024-byte blocks, no block sent again unless ronebl NAKed
it at once; with --verify the HELLO of the image the robot then runs must
carry the image's protocol hash and the length and CRC-32 of the bytes sent.
Exit status: 0 flashed (and verified); 2 bad input, or the image refused
before a byte was sent; 3 ronebl's XMODEM not reached (nothing written);
4 the transfer failed after it started (the robot may hold part of the image:
the message says how to recover); 5 the robot does not run the image sent
(--verify); 6 the port went away. --json prints one object also on failure
("ok": false, "error", "stages").

--swarm --via ronebl: see docs/FLASHING.md."""


def data_size(text: str) -> int:
    s = boot.get().sflash
    v = argtypes.positive_int(text)
    try:
        return stellaris.check_data_size(v, s)
    except TripatrolError as e:
        raise argparse.ArgumentTypeError(str(e).replace("--data-size ", "")) from None


def register(sub) -> None:
    p = sub.add_parser("flash", help="send a firmware image to a robot's boot loader",
                       description="Check that IMAGE (.elf, .hex, .bin) fits its flash map, seal it when "
                                   "the map's loader wants a trailer, and send it over URL (any pyserial "
                                   "URL: /dev/ttyUSB0, socket://HOST:PORT, loop://). Success only when "
                                   "every block was acknowledged. Exit status: 0 flashed (and verified); "
                                   "2 bad input (nothing sent); 6 the transfer failed, or the device does "
                                   "not run the image sent (--verify); an r-one image: below. Every "
                                   "failure is one line.",
                       epilog=RONE_EPILOG + "\n\n" + textwrap.fill("--swarm: " + flash_swarm.EPILOG, 78),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("image", metavar="IMAGE")
    p.add_argument("--port", metavar="URL",
                   help="serial port or pyserial URL (required, except with --swarm --emulate)")
    p.add_argument("--protocol", choices=("xmodem", "stellaris"),
                   help="default: the map's first protocol (xmodem)")
    p.add_argument("--baud", type=argtypes.positive_int, default=230400, help="baud rate (default 230400)")
    p.add_argument("--verify", action="store_true",
                   help="after the transfer, wait for the image's HELLO and compare its protocol hash "
                        "with the image's identity block")
    p.add_argument("--no-run", action="store_true", help="stellaris: do not send RUN at the end")
    p.add_argument("--target", type=target_name, metavar="T", help="the flash map (default: from the base)")
    p.add_argument("--address", type=address, metavar="A", help="where a .bin goes (default: inferred)")
    p.add_argument("--data-size", type=data_size, metavar="N",
                   help="stellaris: data bytes per packet (default 76; 4..252, a multiple of 4)")
    p.add_argument("--timeout", type=argtypes.positive_float, default=10.0, metavar="S",
                   help="seconds for the loader's first answer and for the HELLO of --verify (default 10)")
    p.add_argument("--image-version", type=version, metavar="N",
                   help="the version sealed into the trailer (default: kept, else 0; with --swarm "
                        "one above --running-version)")
    p.add_argument("--key", metavar="KEYFILE",
                   help="the lab's private key: sign the image on the fly when it is not signed yet (a "
                        "signed image must be signed with this key)")
    p.add_argument("--pubkey", metavar="FILE[,FILE]",
                   help="the public keys the loader holds: the image must verify under one of them "
                        "(checked before a byte is sent); with --swarm --emulate, the keys the "
                        "emulated robots' loaders hold")
    p.add_argument("--autobaud", action="store_true", help="stellaris: send 0x55 0x55 first")
    p.add_argument("--plain-xmodem", action="store_true",
                   help="a receiver that is no r-one loader (lrzsz's rx, a terminal program): plain "
                        "XMODEM-1K, no console command, 128-byte tail blocks, a block sent again on "
                        "silence, and the first block unasked after 2 s of silence (a receiver whose "
                        "first NAK came before the port was open)")
    p.add_argument("--json", action="store_true", help="print one JSON object at the end")
    p.set_defaults(func=run)
    flash_swarm.add_options(p)


def run(args) -> int:
    flash_swarm.check_args(args)
    if args.swarm:
        return flash_swarm.run(args)
    if args.port is None:
        raise TripatrolError("flash: --port URL is required (or --swarm --emulate --env E)")
    key = sign.read_private(args.key) if args.key else None
    pubkeys = sign.read_publics(args.pubkey) if args.pubkey else None
    bar = ProgressBar(1, "flash", delay=0.5, unit="bytes")
    stages = rone.Stages()
    try:
        res = session.flash(args.image, args.port, protocol=args.protocol, baud=args.baud,
                            verify=args.verify, no_run=args.no_run, target=args.target,
                            address=args.address, data_size=args.data_size, timeout=args.timeout,
                            image_version=args.image_version, autobaud=args.autobaud, key=key,
                            pubkeys=pubkeys, progress=lambda done, total: bar.update(done, total),
                            stages=stages, plain=args.plain_xmodem)
    except TripatrolError as e:
        if args.json:  # one object, the error in it, also on failure
            print_json({"ok": False, "error": str(e), "exit_status": int(e.exit_status),
                        "file": args.image, "port": args.port, "stages": stages.items})
        raise
    finally:
        bar.close()
    if args.json:
        print_json({"ok": True, **res})
        return 0
    print_fields([
        ("flashed", f"{res['file']} -> {res['port']}"),
        ("target", f"{res['target']} at {res['address']}"),
        ("protocol", res["protocol"]),
        ("bytes", f"{res['bytes']} in {res['blocks']} blocks, {res['retries']} retries, "
                  f"{res['seconds']:.2f} s"),
        ("sealed", f"yes, version {res['image_version']}" if res["sealed"] else "no"),
        ("signed", (f"yes, key id {res['key_id']}" + (" (signed now)" if res["signed_now"] else ""))
         if res["signed"] else "no"),
        ("sent SHA-256", res["sha256"]),
        ("ran", "yes" if res["ran"] else "no (--no-run)"),
        ("verified", "not asked (--verify)" if res["verified"] is None
         else f"yes: HELLO from robot {res['hello']['robot']} with protocol hash {res['hello']['hash']}"
              + _image_check(res)),
    ] + ([("stages", "; ".join(_stage_text(s) for s in res["stages"]))] if res.get("stages") else []))
    sys.stdout.flush()
    return 0


def _image_check(res: dict) -> str:
    if "image_checked" not in res:
        return ""
    if not res["image_checked"]:
        return f" ({res['image_note']})"
    return f", image {res['image_len']} bytes with CRC-32 {res['image_crc']} as sent"


def _stage_text(s: dict) -> str:
    extra = ", ".join(f"{k} {v}" for k, v in s.items() if k not in ("stage", "at"))
    return f"{s['stage']} at {s['at']:.2f} s" + (f" ({extra})" if extra else "")
