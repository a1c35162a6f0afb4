"""`tripatrol image ...`: what a firmware image is, sealing and signing it,
and making the lab's signing key."""
from __future__ import annotations

import argparse
import os

from .. import outputs
from ..errors import TripatrolError
from . import _args
from ._output import add_force, print_fields, print_json


#: an address of the 32-bit space: 0x4000, 16384
address = _args.uint32("is not an address (0x4000 or 16384)", "is outside the 32-bit address space")
#: the trailer's 32-bit version (decimal or 0x...)
version = _args.uint32("is not an integer", "does not fit the trailer's 32-bit version")


def target_name(text: str) -> str:
    from ..protocol import boot
    maps = boot.get().maps
    if text not in maps:
        raise argparse.ArgumentTypeError(f"{text!r} is not a flash map ({', '.join(maps)})")
    return text


def _sealing_args(q) -> None:
    """What `seal` and `sign` both take: the output, where a .bin goes, the
    map and the version."""
    q.add_argument("-o", "--output", required=True, metavar="OUT")
    add_force(q, "OUT")
    q.add_argument("--address", type=address, metavar="A", help="where a .bin goes (default: inferred)")
    q.add_argument("--target", type=target_name, metavar="T", help="the flash map (default: from the base)")
    q.add_argument("--version", dest="image_version", type=version, metavar="N",
                   help="the image version in the trailer (default: kept, or 0)")


def register(sub) -> None:
    p = sub.add_parser("image", help="look at firmware images and seal them",
                       description="Firmware images (.elf, .hex, .bin) and the flash maps of "
                                   "protocol/boot.json.")
    isub = p.add_subparsers(dest="image_command", metavar="ACTION")
    isub.required = True

    q = isub.add_parser("info", help="board, target, addresses, checksums, identity block, trailer",
                        description="Print what the image is for and whether it fits its flash map "
                                    "(exit 2 with the reason when it does not).")
    q.add_argument("file", metavar="FILE", help=".elf, .hex or .bin")
    q.add_argument("--address", type=address, metavar="A", help="where a .bin goes (default: inferred)")
    q.add_argument("--target", type=target_name, metavar="T", help="the flash map (default: from the base)")
    q.add_argument("--key", metavar="KEYFILE",
                   help="also check the signature under this key (exit 2 when it does not verify)")
    q.add_argument("--json", action="store_true", help="one JSON object")
    q.set_defaults(func=run_info)

    q = isub.add_parser("seal", help="write the image sealed for a tpboot map",
                        description="Pad the image to 4 bytes, write its length into vector-table word 7 "
                                    "and append the trailer (protocol/boot.json). OUT ending in .hex is "
                                    "written as Intel HEX, anything else as a raw .bin.")
    q.add_argument("file", metavar="FILE")
    _sealing_args(q)
    q.set_defaults(func=run_seal)

    q = isub.add_parser("sign", help="write the image sealed and signed with the lab's key",
                        description="Seal the image (as `image seal`) with trailer flags bit 0 set and "
                                    "append the signature block: HMAC-SHA256 under KEYFILE over the image "
                                    "and its trailer (protocol/boot.json \"signature\"). A loader "
                                    "provisioned with the key runs only images signed with it. OUT ending "
                                    "in .hex is written as Intel HEX, anything else as a raw .bin.")
    q.add_argument("file", metavar="IMAGE")
    q.add_argument("--key", required=True, metavar="KEYFILE",
                   help="the key file: one line of hex (as keygen writes it)")
    _sealing_args(q)
    q.set_defaults(func=run_sign)

    q = isub.add_parser("keygen", help="make a new signing key for the lab",
                        description="Write 32 random bytes as one line of hex to FILE (mode 0600) and print "
                                    "the key id. FILE is written beside its name and renamed over it: "
                                    "a symbolic link there is replaced, never followed. Whoever holds "
                                    "the file can sign images every loader provisioned with it will "
                                    "run: keep it secret.")
    q.add_argument("-o", "--output", required=True, metavar="FILE")
    q.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    q.set_defaults(func=run_keygen)


def run_info(args) -> int:
    from ..image import info, load, sign
    key = sign.read_key(args.key) if args.key else None
    img = load.load(args.file, address=args.address, target=args.target)
    d = info.describe(img, args.target, key=key)
    if args.json:
        print_json(d)
    else:
        print_fields(info.lines(d))
        for line in d["problems"]:
            print(f"  - {line}")
    if not d["fits"]:
        sig = d["signature"]["refusals"]
        other = [p for p in d["problems"] if p not in sig]
        if other:
            raise TripatrolError(f"{img.name} does not fit "
                                 f"{d['target'] or 'any flash map'}: {'; '.join(d['problems'])}")
        raise TripatrolError(f"{img.name}: a loader with that key refuses it: {'; '.join(sig)}")
    return 0


def run_seal(args) -> int:
    from ..image import fit, load, trailer
    outputs.check(args.output, args.force)
    img = load.load(args.file, address=args.address, target=args.target)
    fmap = fit.pick_map(img, args.target)
    if not fmap.trailer:
        raise TripatrolError(f"{fmap.name} ({fmap.loader}) takes no trailer: nothing to seal "
                             "(give --target for a tpboot map)")
    fit.check(img, fmap)
    sealed = trailer.seal(img.data, fmap, img.base, args.image_version)
    t = trailer.parse(sealed)
    _write(args.output, sealed, img.base, args.force)
    print(f"{os.path.basename(args.output)}: {len(sealed)} bytes sealed for {fmap.name} at 0x{img.base:08X}, "
          f"version {t.version}, image {t.image_len} bytes, CRC-32 0x{t.image_crc:08X}")
    return 0


def _write(out: str, data: bytes, base: int, force: bool) -> None:
    """raw, or Intel HEX at base when out ends in .hex (tripatrol.outputs)"""
    if out.lower().endswith(".hex"):
        import io
        from intelhex import IntelHex
        ih = IntelHex()
        ih.frombytes(data, offset=base)
        text = io.StringIO()
        ih.write_hex_file(text)
        data = text.getvalue().encode("ascii")
    outputs.write(out, data, force=force)


def run_sign(args) -> int:
    from ..image import fit, load, sign, trailer
    outputs.check(args.output, args.force)
    key = sign.read_key(args.key)
    img = load.load(args.file, address=args.address, target=args.target)
    fmap = fit.pick_map(img, args.target)
    if not fmap.trailer:
        raise TripatrolError(f"{fmap.name} ({fmap.loader}) takes no trailer and checks no signature: "
                             "nothing to sign (give --target for a tpboot map)")
    fit.check(img, fmap)
    signed = sign.sign(img.data, key, fmap, img.base, args.image_version)
    if len(signed) > fmap.image_max:
        raise TripatrolError(f"{img.name} signed is {len(signed)} bytes, more than the {fmap.image_max} "
                             f"bytes {fmap.name}'s run slot takes")
    t = trailer.parse(signed)
    _write(args.output, signed, img.base, args.force)
    print(f"{os.path.basename(args.output)}: {len(signed)} bytes signed for {fmap.name} at "
          f"0x{img.base:08X}, version {t.version}, key id {sign.key_id_text(sign.key_id(key))}, "
          f"image {t.image_len} bytes, CRC-32 0x{t.image_crc:08X}")
    return 0


def run_keygen(args) -> int:
    from ..image import sign
    key = sign.keygen(args.output, force=args.force)
    print(f"{os.path.basename(args.output)}: a new {len(key)}-byte key, key id "
          f"{sign.key_id_text(sign.key_id(key))} (mode 0600; whoever holds it can sign images)")
    return 0
