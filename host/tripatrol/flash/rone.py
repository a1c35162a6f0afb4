"""`tripatrol flash IMAGE --target rone`: an r-one as a lab has it, through
its own boot loader, ronebl (boot.json "ronebl", docs/FLASHING.md).

The whole exchange a lab does by hand:

1. listen: ronebl already waiting in XMODEM NAKs every start_nak_ms; if
   it does not, the running application is told `bx` (its console
   command for XMODEM), which writes the state page and jumps to ronebl,
   and ronebl's banner and then its NAK must come;
2. XMODEM-1K in the sender's ronebl mode (xmodem.Sender): 1024-byte
   blocks only, no block sent again that ronebl may have taken;
3. ronebl writes NORMAL and the robot is power-cycled; with verify, the
   image it then runs must send a HELLO whose protocol hash is the
   image's and whose image_len/image_crc match the bytes sent (so a block
   ronebl wrote twice or at the wrong place is caught, not trusted).

Every stage is recorded in `stages` (the --json output); a failure is a
RoneError of one line whose exit_status says how far it got.
"""
from __future__ import annotations

import time
import zlib
from typing import Callable, Optional

from ..protocol import boot as bootdesc
from . import port as port_mod, xmodem
from .hello import wait_hello
from .plan import FlashError, FlashFailed, Plan

#: the flash map whose loader is ronebl
MAP = "rone"
#: how long to listen for ronebl's NAK before telling the application `bx`
#: (a little more than its NAK period)
LISTEN_MARGIN = 0.3

#: exit statuses of `tripatrol flash --target rone` (cli/flash.py --help),
#: besides bad input's 2 (an image refused before a byte was sent: FlashError)
EXIT_NOT_ENTERED = 3  # ronebl's XMODEM was not reached: nothing was written
EXIT_TRANSFER = 4     # the transfer failed after it started: the robot may hold part of the image
EXIT_VERIFY = 5       # the transfer ended, but the robot does not run the image sent

RECOVER = ("to recover: if the robot's application still starts and takes console commands, "
           "send bx again (tripatrol flash does) and flash again; ronebl itself, still waiting, "
           "would write a new transfer after the blocks it already took, so power-cycle the robot "
           "first; a robot whose application no longer starts can only be reached with JTAG")


class RoneError(FlashFailed):
    """A flash through ronebl that started and failed (a failure while
    running); exit_status: EXIT_*, how far it got."""

    def __init__(self, message: str, exit_status: int):
        super().__init__(message)
        self.exit_status = exit_status


def is_rone(p: Plan) -> bool:
    return p.fmap.name == MAP


def sent_bytes(payload: bytes, boot: bootdesc.Boot) -> bytes:
    """What ronebl writes from 0: the image padded to whole 1 KB blocks."""
    c = boot.xmodem
    return payload + bytes([c.pad]) * (-len(payload) % c.block_large)


def check_fits(p: Plan, boot: bootdesc.Boot) -> None:
    """ronebl has no bound on the address: an image that with its padding
    would reach ronebl itself is refused here, before a byte is sent."""
    end = p.image.base + len(sent_bytes(p.payload, boot))
    if end > boot.ronebl.base:
        raise FlashError(f"{p.image.name} ends at 0x{end:05X} with XMODEM's padding, past 0x{boot.ronebl.base:05X}"
                         f" where ronebl itself lies: ronebl does not stop there, it would overwrite itself")


class Stages:
    """What happened, in order, each with the seconds since the start."""

    def __init__(self):
        self.t0 = time.monotonic()
        self.items: list = []

    def add(self, stage: str, **what) -> None:
        self.items.append({"stage": stage, "at": round(time.monotonic() - self.t0, 3), **what})


def _command(rb: bootdesc.Ronebl, state: str) -> str:
    return next(cmd for cmd, st in rb.console.commands.items() if st == state)


def enter_xmodem(port: port_mod.Port, boot: bootdesc.Boot, timeout: float, stages: Stages) -> bytes:
    """Bring the robot into ronebl's XMODEM receiver; returns the bytes read
    past the banner (the sender's first NAK may be among them)."""
    rb = boot.ronebl
    nak = boot.xmodem.nak
    heard = port.read_until_quiet(rb.xmodem.start_nak_ms / 1000 + LISTEN_MARGIN,
                                  rb.xmodem.start_nak_ms / 1000 + LISTEN_MARGIN)
    if heard and heard[-1] == nak:
        # ronebl takes a block whenever it waits for one: this NAK starts the transfer
        stages.add("listen", found="ronebl waiting in XMODEM (its NAK)")
        return bytes([nak])
    stages.add("listen", found=_describe(heard))
    cmd = _command(rb, "xmodem")
    port.write(cmd.encode() + b"\r")
    stages.add("command", sent=cmd)
    banner = rb.console.banners["xmodem"].encode()
    seen = bytearray()
    deadline = time.monotonic() + timeout
    while banner not in seen:
        left = deadline - time.monotonic()
        if left <= 0:
            raise RoneError(_no_banner(port.url, cmd, timeout, bytes(seen), rb.console.banners["xmodem"]),
                            EXIT_NOT_ENTERED)
        seen += port.read(min(left, 0.25))
        for name in ("invalid", "xmodem_failed"):
            if rb.console.banners[name].encode() in seen:
                raise RoneError(f"ronebl answered {rb.console.banners[name]!r} instead of its XMODEM banner: "
                                "it blinks until the robot is power-cycled", EXIT_NOT_ENTERED)
    stages.add("banner", text=rb.console.banners["xmodem"])
    return bytes(seen[seen.index(banner) + len(banner):])


def _describe(heard: bytes) -> str:
    if not heard:
        return "silence"
    if b"\x00" in heard:
        return f"{len(heard)} bytes with frame ends (an application's log)"
    return f"{len(heard)} bytes"


def _no_banner(url: str, cmd: str, timeout: float, seen: bytes, banner: str) -> str:
    base = f"{url}: no {banner!r} within {timeout:g} s of {cmd!r}: the robot did not enter ronebl"
    if not seen:
        return (base + " (it is silent: is it on, at the baud rate? a robot whose application cannot "
                "take console commands, or a blank one, can only be reached with JTAG)")
    return base + f" ({len(seen)} other bytes came: does its application take the console command {cmd}?)"


def check_hello(hello: dict, p: Plan, sent: bytes) -> dict:
    """The verdict on the HELLO of the image the robot now runs, or RoneError."""
    want = p.identity.proto_hash
    if hello["hash"] != want:
        raise RoneError(f"the robot's HELLO carries protocol hash 0x{hello['hash']:08X}, the image "
                        f"0x{want:08X}: it does not run the image just flashed", EXIT_VERIFY)
    n, crc = hello.get("image_len"), hello.get("image_crc")
    if not n:
        return {"image_checked": False,
                "image_note": "the robot's HELLO gives no image length and CRC: only its protocol hash "
                              "was compared"}
    if n > len(sent):
        raise RoneError(f"the robot's image is {n} bytes, more than the {len(sent)} sent: ronebl wrote a "
                        "block twice (a block sent again is written again, one block further on) or "
                        "at a wrong address; flash again", EXIT_VERIFY)
    if crc != zlib.crc32(sent[:n]):
        raise RoneError(f"the robot reads CRC-32 0x{crc:08X} over its first {n} bytes of flash, the bytes "
                        f"sent give 0x{zlib.crc32(sent[:n]):08X}: a block was written twice or at a wrong "
                        "address, or not at all; flash again", EXIT_VERIFY)
    return {"image_checked": True, "image_len": n, "image_crc": f"0x{crc:08X}"}


def flash(p: Plan, url: str, *, baud: int, verify: bool, timeout: float, stages: Stages,
          progress: Optional[Callable[[int, int], None]] = None,
          boot: Optional[bootdesc.Boot] = None, keep_port: bool = False) -> dict:
    """The whole exchange; the result's keys as session.flash's, and
    "stages".  Raises RoneError (its exit_status) or a port error.
    keep_port: the port stays open, in the result as "_port" (with
    "_leftover", the bytes read past the last answer) for what follows."""
    boot = boot or bootdesc.get()
    check_fits(p, boot)
    sent = sent_bytes(p.payload, boot)
    res = {"bytes": 0, "blocks": 0, "retries": 0, "seconds": 0.0, "loader": "ronebl",
           "sent_crc32": f"0x{zlib.crc32(sent):08X}", "sent_bytes": len(sent)}
    port = port_mod.open_port(url, baud)
    try:
        leftover = _transfer(p, port, sent, res, verify=verify, timeout=timeout, stages=stages,
                             progress=progress, boot=boot)
    except BaseException:
        port.close()
        raise
    if keep_port:
        res["_port"], res["_leftover"] = port, leftover
    else:
        port.close()
    return res


def _transfer(p: Plan, port: port_mod.Port, sent: bytes, res: dict, *, verify: bool, timeout: float,
              stages: Stages, progress, boot: bootdesc.Boot) -> bytes:
    """Into XMODEM, the image, the HELLO if asked; the bytes read past the
    last answer (the rebooted application's first output)."""
    rest = enter_xmodem(port, boot, timeout, stages)
    engine = xmodem.Sender(port, boot, start_timeout=timeout, progress=progress, ronebl=True)
    engine.prime(rest)
    try:
        st = engine.send(p.payload)
    except xmodem.XmodemError as e:
        stages.add("xmodem", ok=False, blocks=engine.stats.blocks, naks=engine.stats.naks)
        if not e.partial and engine.stats.blocks == 0 and engine.stats.wire_bytes == 0:
            raise RoneError(f"{e} (nothing was written)", EXIT_NOT_ENTERED) from None
        raise RoneError(f"{e}; {RECOVER}", EXIT_TRANSFER) from None
    stages.add("xmodem", ok=True, blocks=st.blocks, naks=st.naks, retries=st.retries,
               seconds=round(st.seconds, 3))
    res.update(bytes=st.bytes, blocks=st.blocks, retries=st.retries, seconds=round(st.seconds, 3),
               wire_sent=st.wire_sent, wire_received=st.wire_received, start_wait=round(st.start_wait, 3))
    if verify:
        try:
            hello = wait_hello(port, timeout, engine.leftover())
        except FlashError as e:
            raise RoneError(f"{e}; ronebl ACKed every block", EXIT_VERIFY) from None
        stages.add("hello", robot=hello["robot"], hash=f"0x{hello['hash']:08X}",
                   image_len=hello.get("image_len"))
        res["hello"] = {"robot": hello["robot"], "version": hello["version"],
                        "hash": f"0x{hello['hash']:08X}"}
        res.update(check_hello(hello, p, sent))
        res["verified"] = True
        stages.add("verified")
        return b""
    return engine.leftover()


# ---- a swarm through ronebl's radio, from the robot on the cable ----------------------------------

#: after EOT: ronebl pauses post_eot_ms, writes NORMAL, the bottom board
#: power-cycles the robot; `bh` waits for the application's first bytes, at
#: most this long (an application that sends nothing is told then)
APP_BOOT_WAIT = 3.0
#: once the application spoke, a little more for its console to be ready
APP_SETTLE = 0.2


def _after_reboot(port: port_mod.Port, first: bytes, stages: Stages) -> None:
    """Wait for the power-cycled robot's application (bytes it sends), then
    a moment; `bh` must reach the application, not ronebl or nobody."""
    got = bytes(first)
    deadline = time.monotonic() + APP_BOOT_WAIT
    while not got and time.monotonic() < deadline:
        got += port.read(min(0.25, max(0.0, deadline - time.monotonic())))
    stages.add("rebooted", heard=f"{len(got)} bytes" if got else "nothing (told bh anyway)")
    time.sleep(APP_SETTLE)
    port.drain()


def _host_mode(port: port_mod.Port, boot: bootdesc.Boot, timeout: float, stages: Stages,
               dialogue: str) -> str:
    """bh, ronebl's HOST banner and subnet prompt, the dialogue typed;
    returns the console text so far."""
    rb = boot.ronebl
    cmd = _command(rb, "host")
    port.write(cmd.encode() + b"\r")
    stages.add("command", sent=cmd)
    prompt = rb.lines["subnet_input"].encode()
    seen = bytearray()
    deadline = time.monotonic() + timeout
    while prompt not in seen:
        left = deadline - time.monotonic()
        if left <= 0:
            raise RoneError(_no_banner(port.url, cmd, timeout, bytes(seen), rb.console.banners["host"]),
                            EXIT_NOT_ENTERED)
        seen += port.read(min(left, 0.25))
    stages.add("banner", text=rb.console.banners["host"])
    port.write(dialogue.encode())
    stages.add("dialogue", typed=dialogue.replace("\r", "<CR>"))
    return seen.decode("ascii", "replace")


def swarm(p: Plan, url: str, *, baud: int, timeout: float, dialogue: str, stages: Stages,
          on_text: Callable[[str], None], progress: Optional[Callable[[int, int], None]] = None,
          boot: Optional[bootdesc.Boot] = None) -> dict:
    """XMODEM the image to the robot on the cable, then have that robot
    broadcast it as ronebl's radio host: bh, the dialogue, then ronebl's
    console followed (on_text) until it reboots.  ronebl is silent for
    seconds at a time (3.75 s of PROGRAM_TIME, 2.5 s of CRC table
    broadcasts): silence longer than `timeout` (at least 10 s) fails."""
    boot = boot or bootdesc.get()
    res = flash(p, url, baud=baud, verify=False, timeout=timeout, stages=stages, progress=progress,
                boot=boot, keep_port=True)
    port = res.pop("_port")
    with port:
        _after_reboot(port, res.pop("_leftover"), stages)
        on_text(_host_mode(port, boot, timeout, stages, dialogue))
        quiet_max = max(timeout, 10.0)
        last = time.monotonic()
        done = boot.ronebl.lines["rebooting"].encode() + b"\n"
        tail = b""
        while done not in tail:
            chunk = port.read(0.25)
            if chunk:
                last = time.monotonic()
                tail = (tail + chunk)[-64:]
                on_text(chunk.decode("ascii", "replace"))
            elif time.monotonic() - last > quiet_max:
                raise RoneError(f"ronebl on {url} fell silent for {quiet_max:g} s before it rebooted (was the "
                                "robot reset, or unplugged?)", EXIT_TRANSFER)
        stages.add("rebooting")
    return res
