"""`tripatrol image ...`: what a firmware image is, sealing and signing it,
making the lab's signing key pair, and the signed key updates that give
loaders a new key list."""
from __future__ import annotations

import argparse
import os

from .. import argtypes, outputs
from ..errors import TripatrolError
from ._output import add_force, print_fields, print_json

#: an address of the 32-bit space: 0x4000, 16384
address = argtypes.uint32("is not an address (0x4000 or 16384)", "is outside the 32-bit address space")
#: the trailer's 32-bit version (decimal or 0x...)
version = argtypes.uint32("is not an integer", "does not fit the trailer's 32-bit version")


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
    q.add_argument("--pubkey", metavar="FILE[,FILE]",
                   help="also check the signature under these public keys (exit 2 when it does not "
                        "verify under one of them)")
    q.add_argument("--json", action="store_true", help="one JSON object")
    q.set_defaults(func=run_info)

    q = isub.add_parser("seal", help="write the image sealed for a tpboot map",
                        description="Pad the image to 4 bytes, write its length into vector-table word 7 "
                                    "and append the trailer (protocol/boot.json). OUT ending in .hex is "
                                    "written as Intel HEX, anything else as a raw .bin.")
    q.add_argument("file", metavar="FILE")
    _sealing_args(q)
    q.set_defaults(func=run_seal)

    q = isub.add_parser("sign", help="write the image sealed and signed with the lab's private key",
                        description="Seal the image (as `image seal`) with trailer flags bit 0 set and "
                                    "append the signature block (Ed25519, RFC 8032, of the image and its "
                                    "trailer, with the key's id) and the reflash block (the signature of "
                                    "its swarm re-flash announcement): protocol/boot.json \"signature\". "
                                    "A loader holding the public key runs it. OUT ending in .hex is "
                                    "written as Intel HEX, anything else as a raw .bin.")
    q.add_argument("file", metavar="IMAGE")
    q.add_argument("--key", required=True, metavar="KEYFILE",
                   help="the private key file (as keygen writes it)")
    _sealing_args(q)
    q.set_defaults(func=run_sign)

    q = isub.add_parser("keygen", help="make a new signing key pair for the lab",
                        description="Write a new Ed25519 private key to FILE (PEM, mode 0600) and its "
                                    "public key to FILE.pub, and print the key id (the first 8 bytes of "
                                    "SHA-256 of the public key). Each is written beside its name and "
                                    "renamed over it: a symbolic link there is replaced, never followed. "
                                    "Loaders hold the public key (make tpboot-images "
                                    "TPBOOT_PUBKEYS=FILE.pub); whoever holds FILE can sign images they "
                                    "run: keep it secret, off every robot.")
    q.add_argument("-o", "--output", required=True, metavar="FILE")
    q.add_argument("--force", action="store_true", help="overwrite FILE and FILE.pub if they exist")
    q.set_defaults(func=run_keygen)

    q = isub.add_parser("keylist", help="write a signed key update: a new key list for the loaders",
                        description="Make a key update (protocol/boot.json \"key_update\"): the public "
                                    "keys PUB[,PUB...] (1..4) as the loaders' new list, seq N, signed "
                                    "with KEYFILE, which the loaders must trust now. Flash it as an image "
                                    "(tripatrol flash, or --swarm): a loader takes it only from a key it "
                                    "trusts and only with a seq above its list's, and from then on runs "
                                    "only images the new list's keys signed.")
    q.add_argument("pubkeys", metavar="PUB[,PUB...]", help="the new list's public key files")
    q.add_argument("--key", required=True, metavar="KEYFILE",
                   help="the private key that signs it (one the loaders trust now)")
    q.add_argument("--seq", required=True, type=version, metavar="N",
                   help="the list's sequence number, above the one the loaders hold (their own: 0)")
    q.add_argument("--target", type=target_name, default="tpboot-lm3s8962", metavar="T",
                   help="the loaders' flash map (default tpboot-lm3s8962)")
    q.add_argument("-o", "--output", required=True, metavar="OUT")
    add_force(q, "OUT")
    q.set_defaults(func=run_keylist)


def run_info(args) -> int:
    from ..image import info, load, sign
    pubs = sign.read_publics(args.pubkey) if args.pubkey else None
    img = load.load(args.file, address=args.address, target=args.target)
    d = info.describe(img, args.target, pubs=pubs)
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
        raise TripatrolError(f"{img.name}: a loader with those keys refuses it: {'; '.join(sig)}")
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
    seed = sign.read_private(args.key)
    img = load.load(args.file, address=args.address, target=args.target)
    fmap = fit.pick_map(img, args.target)
    if not fmap.trailer:
        raise TripatrolError(f"{fmap.name} ({fmap.loader}) takes no trailer and checks no signature: "
                             "nothing to sign (give --target for a tpboot map)")
    fit.check(img, fmap)
    signed = sign.sign(img.data, seed, fmap, img.base, args.image_version)
    if len(signed) > fmap.image_max:
        raise TripatrolError(f"{img.name} signed is {len(signed)} bytes, more than the {fmap.image_max} "
                             f"bytes {fmap.name}'s run slot takes")
    t = trailer.parse(signed)
    _write(args.output, signed, img.base, args.force)
    print(f"{os.path.basename(args.output)}: {len(signed)} bytes signed for {fmap.name} at "
          f"0x{img.base:08X}, version {t.version}, ed25519 key id "
          f"{sign.key_id_text(sign.key_id(sign.public_of(seed)))}, image {t.image_len} bytes, "
          f"CRC-32 0x{t.image_crc:08X}")
    return 0


def run_keygen(args) -> int:
    from ..image import sign
    _seed, pub = sign.keygen(args.output, force=args.force)
    print(f"{os.path.basename(args.output)}: a new Ed25519 private key, key id "
          f"{sign.key_id_text(sign.key_id(pub))} (mode 0600: whoever holds it can sign images); its "
          f"public key {os.path.basename(sign.pub_path(args.output))} (for the loaders: make tpboot-images "
          f"TPBOOT_PUBKEYS={sign.pub_path(args.output)})")
    return 0


def run_keylist(args) -> int:
    from ..image import sign
    from ..protocol import boot
    outputs.check(args.output, args.force)
    pubs = sign.read_publics(args.pubkeys)
    seed = sign.read_private(args.key)
    fmap = boot.get().map(args.target)
    data = sign.key_update(pubs, args.seq, seed, fmap)
    _write(args.output, data, fmap.run.base, args.force)
    print(f"{os.path.basename(args.output)}: a key update for {fmap.name}'s loaders, seq {args.seq}, "
          f"{len(pubs)} key{'s' if len(pubs) > 1 else ''} ("
          + ", ".join(sign.key_id_text(sign.key_id(k)) for k in pubs)
          + f"), signed by key id {sign.key_id_text(sign.key_id(sign.public_of(seed)))}: a loader takes "
          f"it only if it trusts that key and holds a list older than seq {args.seq}")
    return 0
