"""`tripatrol flash` as one call: load the image, pick its flash map, check
that it fits, seal it when the map's loader wants a trailer (and, given the
lab's private key, sign it when it is not signed yet; given the loader's
public keys, check that the image verifies under one of them), send it with
the map's protocol, and optionally verify that the device then runs it
(its HELLO record carries the protocol hash the image's identity block
names).

Every failure is a TripatrolError of one line; the result says success
only when every block or packet was acknowledged and the final status was
success.
"""
from __future__ import annotations

import hashlib
import time
import zlib
from dataclasses import dataclass
from typing import Callable, Optional

from ..errors import TripatrolError
from ..image import fit, ident, load as image_load, sign as sign_mod, trailer as trailer_mod
from ..protocol import boot as bootdesc
from . import port as port_mod, stellaris, xmodem

DEFAULT_BAUD = 230400
#: seconds for the loader's first answer and for the booted image's HELLO
DEFAULT_TIMEOUT = 10.0
#: --plain-xmodem: seconds of silence before the first block goes out unasked
PLAIN_UNPROMPTED_AFTER = 2.0


class FlashError(TripatrolError):
    """A flash that cannot start or did not complete."""


@dataclass
class Plan:
    """What will be sent, where, how: everything checked before the port opens."""
    image: image_load.Image
    fmap: bootdesc.FlashMap
    protocol: str
    payload: bytes
    sealed: bool
    version: Optional[int]
    identity: Optional[ident.Identity]
    key_id: Optional[bytes] = None    # of the signature the payload carries
    signed_now: bool = False          # signed here with the key given


def plan(path: str, *, protocol: Optional[str] = None, target: Optional[str] = None,
         address: Optional[int] = None, image_version: Optional[int] = None,
         no_run: bool = False, verify: bool = False, tail_small: bool = True,
         key: Optional[bytes] = None, pubkeys: Optional[list] = None,
         boot: Optional[bootdesc.Boot] = None) -> Plan:
    """key: the lab's private key (its seed), to sign an image not signed
    yet; pubkeys: the public keys the loader holds, which the payload must
    verify under (checked before a byte is sent)."""
    boot = boot or bootdesc.get()
    img = image_load.load(path, address=address, target=target, boot=boot)
    fmap = fit.pick_map(img, target, boot)
    proto = protocol or fmap.protocols[0]
    if proto not in fmap.protocols:
        raise FlashError(f"{fmap.name} ({fmap.loader}) speaks {', '.join(fmap.protocols)}, not {proto}")
    if no_run and proto == "xmodem":
        raise FlashError("--no-run: XMODEM cannot tell a loader not to run the image; "
                         "use --protocol stellaris")
    if verify and no_run:
        raise FlashError("--verify needs the image to run: it cannot go with --no-run")
    fit.check(img, fmap, boot)
    t = trailer_mod.parse(img.data, boot)
    signed_now = False
    if fmap.trailer:
        if key is not None:
            payload, signed_now = _signed_payload(img, fmap, t, key, image_version, boot)
        else:
            payload = trailer_mod.seal(img.data, fmap, img.base, image_version, boot)
        sealed = True
        if len(payload) > fmap.image_max:
            raise FlashError(f"{img.name} is {len(payload)} bytes signed, more than the "
                             f"{fmap.image_max} bytes {fmap.name}'s run slot takes")
    else:
        if image_version is not None:
            raise FlashError(f"--image-version: {fmap.name}'s loader takes no trailer to carry it")
        if key is not None or pubkeys is not None:
            raise FlashError(f"--key, --pubkey: {fmap.name}'s loader ({fmap.loader}) checks no signature")
        payload, sealed = img.data, t is not None
    sealed_t = trailer_mod.parse(payload, boot) if sealed else None
    version = sealed_t.version if sealed_t is not None else None
    body = payload[:t.offset] if t is not None else img.data
    identity, why = ident.identify(body, img.base, boot)
    if verify and identity is None:
        raise FlashError(f"--verify compares the device's HELLO with the image's identity block: {why}")
    if proto == "xmodem" and fmap.tpboot:
        padded = xmodem.padded_size(len(payload), boot.xmodem, tail_small)
        if padded > fmap.image_max:
            raise FlashError(f"with XMODEM's padding the image is {padded} bytes, more than the "
                             f"{fmap.image_max} bytes {fmap.name}'s slot takes: use --protocol stellaris")
    blk = sign_mod.block(payload, boot) if sealed else None
    if pubkeys is not None:
        ok, why = sign_mod.verify(payload, pubkeys, boot)
        if not ok:
            raise FlashError(f"{img.name}: a loader holding the public keys given refuses it: {why}")
    return Plan(img, fmap, proto, payload, sealed, version, identity,
                blk.key_id if blk is not None else None, signed_now)


def _signed_payload(img, fmap, t, key: bytes, image_version: Optional[int], boot) -> tuple:
    """(payload, signed here): an image signed already must be signed with
    this key and verify under it (it is then kept, or signed again for a new
    version); any other is signed now."""
    if t is not None and t.ok and t.signed(boot):
        ok, why = sign_mod.verify(img.data, [sign_mod.public_of(key)], boot)
        if not ok:
            raise FlashError(f"{img.name} is signed, but not for --key: {why}")
        if image_version is None or image_version == t.version:
            return trailer_mod.seal(img.data, fmap, img.base, None, boot), False
    try:
        return sign_mod.sign(img.data, key, fmap, img.base, image_version, boot), True
    except sign_mod.SignError as e:
        raise FlashError(str(e)) from None


def wait_hello(port: port_mod.Port, timeout: float, first: bytes = b"") -> dict:
    """The first well-formed HELLO record the port delivers within timeout
    (`first`: bytes the protocol already read past its last answer)."""
    from .. import protocol
    from ..link.framing import FrameDecoder
    dec = FrameDecoder()
    proto = protocol.get()
    deadline = time.monotonic() + timeout
    chunk = first
    while True:
        for raw in dec.feed(chunk):
            d = proto.decode(raw)
            if d.ok and d.name == "hello":
                # image_len/image_crc: the running image as the robot reads it (0: unknown)
                return {"robot": d.robot, "version": d.values["version"], "hash": d.values["hash"],
                        "image_len": d.values.get("image_len"), "image_crc": d.values.get("image_crc")}
        left = deadline - time.monotonic()
        if left <= 0:
            raise FlashError(f"the device sent no HELLO within {timeout:g} s after the transfer: "
                             "not verified (did it boot the image?)")
        chunk = port.read(min(left, 0.25))


def flash(path: str, url: str, *, protocol: Optional[str] = None, baud: int = DEFAULT_BAUD,
          verify: bool = False, no_run: bool = False, target: Optional[str] = None,
          address: Optional[int] = None, data_size: Optional[int] = None,
          timeout: float = DEFAULT_TIMEOUT, image_version: Optional[int] = None,
          autobaud: bool = False, tail_small: bool = True,
          progress: Optional[Callable[[int, int], None]] = None,
          key: Optional[bytes] = None, pubkeys: Optional[list] = None,
          boot: Optional[bootdesc.Boot] = None, stages=None, plain: bool = False) -> dict:
    """One flash; for the r-one's own loader, `stages` (a rone.Stages)
    records each step, also when it raises.  An image for the r-one's own
    map always goes the way its loader needs (flash/rone.py), whether the
    map was named or inferred: the plain XMODEM of other receivers (128-byte
    tail blocks, a block sent again on silence) would leave an r-one with a
    broken image that only JTAG reaches.  plain: a receiver that is no
    boot loader of the r-one's (lrzsz's rx, a terminal program)."""
    from . import rone as rone_mod
    boot = boot or bootdesc.get()
    p = plan(path, protocol=protocol, target=target, address=address, image_version=image_version,
             no_run=no_run, verify=verify, tail_small=tail_small, key=key, pubkeys=pubkeys, boot=boot)
    if data_size is not None:
        if p.protocol != "stellaris":
            raise FlashError("--data-size is the Stellaris protocol's packet size (use --protocol stellaris)")
        stellaris.check_data_size(data_size, boot.sflash)
    result = {
        "file": path, "port": url, "protocol": p.protocol, "target": p.fmap.name,
        "address": f"0x{p.image.base:08X}", "sealed": p.sealed, "image_version": p.version,
        "signed": p.key_id is not None,
        "key_id": sign_mod.key_id_text(p.key_id) if p.key_id is not None else None,
        "signed_now": p.signed_now,
        "sha256": hashlib.sha256(p.payload).hexdigest(), "crc32": f"0x{zlib.crc32(p.payload):08X}",
        "bytes": 0, "blocks": 0, "retries": 0, "seconds": 0.0, "ran": not no_run, "verified": None,
    }
    if plain and p.protocol != "xmodem":
        raise FlashError("--plain-xmodem goes with the XMODEM protocol, not Stellaris")
    if p.fmap.name == rone_mod.MAP and p.protocol == "xmodem" and not plain:
        result["stages"] = stages if stages is not None else rone_mod.Stages()
        result.update(rone_mod.flash(p, url, baud=baud, verify=verify, timeout=timeout,
                                     stages=result["stages"], progress=progress, boot=boot))
        result["stages"] = result["stages"].items
        return result
    with port_mod.open_port(url, baud) as port:
        if p.protocol == "xmodem":
            engine = xmodem.Sender(port, boot, start_timeout=timeout, tail_small=tail_small,
                                   progress=progress,
                                   unprompted_after=PLAIN_UNPROMPTED_AFTER if plain else None)
            st = engine.send(p.payload)
        else:
            engine = stellaris.Host(port, boot, data_size=data_size, progress=progress)
            engine.reply_timeout = min(engine.reply_timeout, timeout)
            st = engine.flash(p.image.base, p.payload, run=not no_run, autobaud=autobaud)
        result.update(bytes=st.bytes, blocks=st.blocks, retries=st.retries,
                      seconds=round(st.seconds, 3), wire_sent=st.wire_sent,
                      wire_received=st.wire_received)
        if p.protocol == "xmodem":
            result["start_wait"] = round(st.start_wait, 3)
        if st.bytes != len(p.payload):  # never claim a partial transfer
            raise FlashError(f"only {st.bytes} of {len(p.payload)} bytes were acknowledged")
        if verify:
            hello = wait_hello(port, timeout, engine.leftover())
            result["hello"] = {"robot": hello["robot"], "version": hello["version"],
                               "hash": f"0x{hello['hash']:08X}"}
            want = p.identity.proto_hash
            if hello["hash"] != want:
                raise FlashError(f"the device's HELLO carries protocol hash 0x{hello['hash']:08X}, the "
                                 f"image 0x{want:08X}: it does not run the image just flashed")
            result["verified"] = True
    return result
