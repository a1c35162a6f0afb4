"""`tripatrol flash IMAGE --port URL`: send a firmware image to a robot's
boot loader (XMODEM-1K or the Stellaris serial boot loader protocol)."""
from __future__ import annotations

import argparse
import sys

from ..errors import TripatrolError
from . import _args, flash_swarm
from ._output import print_fields, print_json
from .image import address, target_name, version


def data_size(text: str) -> int:
    from ..flash import stellaris
    from ..protocol import boot
    s = boot.get().sflash
    v = _args.positive_int(text)
    try:
        return stellaris.check_data_size(v, s)
    except stellaris.StellarisError as e:
        raise argparse.ArgumentTypeError(str(e).replace("--data-size ", "")) from None


def register(sub) -> None:
    p = sub.add_parser("flash", help="send a firmware image to a robot's boot loader",
                       description="Check that IMAGE (.elf, .hex, .bin) fits its flash map, seal it when "
                                   "the map's loader wants a trailer, and send it over URL (any pyserial "
                                   "URL: /dev/ttyUSB0, socket://HOST:PORT, loop://). Exit 2 with one line "
                                   "on any failure; success only when every block was acknowledged.")
    p.add_argument("image", metavar="IMAGE")
    p.add_argument("--port", metavar="URL",
                   help="serial port or pyserial URL (required, except with --swarm --emulate)")
    p.add_argument("--protocol", choices=("xmodem", "stellaris"),
                   help="default: the map's first protocol (xmodem)")
    p.add_argument("--baud", type=_args.positive_int, default=230400, help="baud rate (default 230400)")
    p.add_argument("--verify", action="store_true",
                   help="after the transfer, wait for the image's HELLO and compare its protocol hash "
                        "with the image's identity block")
    p.add_argument("--no-run", action="store_true", help="stellaris: do not send RUN at the end")
    p.add_argument("--target", type=target_name, metavar="T", help="the flash map (default: from the base)")
    p.add_argument("--address", type=address, metavar="A", help="where a .bin goes (default: inferred)")
    p.add_argument("--data-size", type=data_size, metavar="N",
                   help="stellaris: data bytes per packet (default 76; 4..252, a multiple of 4)")
    p.add_argument("--timeout", type=_args.positive_float, default=10.0, metavar="S",
                   help="seconds for the loader's first answer and for the HELLO of --verify (default 10)")
    p.add_argument("--image-version", type=version, metavar="N",
                   help="the version sealed into the trailer (default: kept, else 0; with --swarm "
                        "one above --running-version)")
    p.add_argument("--key", metavar="KEYFILE",
                   help="the lab's key: sign the image on the fly when it is not signed yet (a signed "
                        "image must be signed with this key)")
    p.add_argument("--autobaud", action="store_true", help="stellaris: send 0x55 0x55 first")
    p.add_argument("--json", action="store_true", help="print one JSON object at the end")
    p.set_defaults(func=run)
    flash_swarm.add_options(p)


def run(args) -> int:
    flash_swarm.check_args(args)
    if args.swarm:
        return flash_swarm.run(args)
    if args.port is None:
        raise TripatrolError("flash: --port URL is required (or --swarm --emulate --env E)")
    from ..flash import session
    from ..image import sign
    from ..progress import ProgressBar
    key = sign.read_key(args.key) if args.key else None
    bar = ProgressBar(1, "flash", delay=0.5, unit="bytes")
    try:
        res = session.flash(args.image, args.port, protocol=args.protocol, baud=args.baud,
                            verify=args.verify, no_run=args.no_run, target=args.target,
                            address=args.address, data_size=args.data_size, timeout=args.timeout,
                            image_version=args.image_version, autobaud=args.autobaud, key=key,
                            progress=lambda done, total: bar.update(done, total))
    finally:
        bar.close()
    if args.json:
        print_json(res)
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
         else f"yes: HELLO from robot {res['hello']['robot']} with protocol hash {res['hello']['hash']}"),
    ])
    sys.stdout.flush()
    return 0
