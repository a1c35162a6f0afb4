"""The HELLO a freshly flashed image sends: how a flash is verified."""
from __future__ import annotations

import time

from .. import protocol
from ..link.framing import FrameDecoder
from . import port as port_mod
from .plan import FlashFailed


def wait_hello(port: port_mod.Port, timeout: float, first: bytes = b"") -> dict:
    """The first well-formed HELLO record the port delivers within timeout
    (`first`: bytes the protocol already read past its last answer)."""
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
            raise FlashFailed(f"the device sent no HELLO within {timeout:g} s after the transfer: "
                              "not verified (did it boot the image?)")
        chunk = port.read(min(left, 0.25))
