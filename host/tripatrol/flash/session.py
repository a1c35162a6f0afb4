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
import zlib
from typing import Callable, Optional

from ..image import sign as sign_mod
from ..protocol import boot as bootdesc
from . import port as port_mod, rone as rone_mod, stellaris, xmodem
from .hello import wait_hello
from .plan import FlashError, FlashFailed, plan

DEFAULT_BAUD = 230400
#: seconds for the loader's first answer and for the booted image's HELLO
DEFAULT_TIMEOUT = 10.0
#: --plain-xmodem: seconds of silence before the first block goes out unasked
PLAIN_UNPROMPTED_AFTER = 2.0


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
            raise FlashFailed(f"only {st.bytes} of {len(p.payload)} bytes were acknowledged")
        if verify:
            hello = wait_hello(port, timeout, engine.leftover())
            result["hello"] = {"robot": hello["robot"], "version": hello["version"],
                               "hash": f"0x{hello['hash']:08X}"}
            want = p.identity.proto_hash
            if hello["hash"] != want:
                raise FlashFailed(f"the device's HELLO carries protocol hash 0x{hello['hash']:08X}, the "
                                  f"image 0x{want:08X}: it does not run the image just flashed")
            result["verified"] = True
    return result
