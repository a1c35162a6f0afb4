"""Host commands to a robot (protocol/records.json, channel "command") and
their ACK, over a serial port or a CAN bus: what `tripatrol robot` sends.

A command goes to one robot or to all (65535); each robot it is for answers
with an ACK record naming the command and its token.  ENTER_LOADER hands
the robot over to its boot loader: the ACK comes first, then (on a serial
port) the loader's own text, e.g. "Bootloader XMODEM mode".
"""
from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field
from typing import Optional

from .. import protocol
from .._core import lib
from ..errors import RunFailure
from .can import CanDecoder, to_messages
from .framing import FrameDecoder, command_frame

BROADCAST = int(lib.TP_ROBOT_NONE)  # the C takes a command for robot 65535 as for every robot
_tokens = itertools.count(1)


class CommandError(RunFailure):
    """A command that got no answer, or an answer that refuses it (the
    command line tells a refusal apart: exit 1)."""


@dataclass
class Answer:
    robot: int
    status: str               # ack_status: ok, unknown, bad, unsupported
    text: str = ""            # what the link carried that is no frame (a loader's banner)
    records: list = field(default_factory=list)   # other records heard meanwhile


def encode(name: str, robot: int, token: int, **values) -> bytes:
    return protocol.get().encode(name, {"robot": robot, "token": token, **values})


def _acks(proto, records, code: int, token: int):
    for raw in records:
        d = proto.decode(raw)
        if d.ok and d.name == "ack" and d.values["cmd"] == code and d.values["token"] == token:
            yield d


def send_serial(port, name: str, robot: int = BROADCAST, timeout: float = 2.0, linger: float = 0.0,
                **values) -> list[Answer]:
    """Send one command on an open pyserial port and collect the ACKs for it
    (one robot: until it answers; all: for `timeout`).  `linger`: seconds
    to read on after the ACK, keeping the text that is not frames."""
    proto = protocol.get()
    token = next(_tokens) & 0xFF
    code = proto.message(name).code
    port.write(command_frame(encode(name, robot, token, **values)))
    dec = FrameDecoder()
    answers: dict[int, Answer] = {}
    text = bytearray()
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        chunk = port.read(4096)
        if not chunk:
            continue
        # bytes outside frames (a loader's banner) are kept as text
        for piece in chunk.split(b"\x00"):
            if piece and all(32 <= b < 127 or b in (9, 10, 13) for b in piece):
                text += piece
        for d in _acks(proto, dec.feed(chunk), code, token):
            answers[d.robot] = Answer(d.robot, d.values["status"])
        if robot != BROADCAST and robot in answers:
            if linger > 0 and deadline - time.monotonic() > linger:
                deadline = time.monotonic() + linger
            elif linger <= 0:
                break
    for a in answers.values():
        a.text = text.decode("ascii", "replace")
    return list(answers.values())


def send_can(bus, name: str, robot: int = BROADCAST, timeout: float = 2.0, **values) -> list[Answer]:
    """The same on a python-can bus (no text there)."""
    proto = protocol.get()
    token = next(_tokens) & 0xFF
    code = proto.message(name).code
    for msg in to_messages(encode(name, robot, token, **values)):
        bus.send(msg)
    dec = CanDecoder()
    answers: dict[int, Answer] = {}
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        msg = bus.recv(timeout=min(0.1, max(0.0, deadline - time.monotonic())))
        if msg is None:
            continue
        rec = dec.feed(msg)
        if rec is None:
            continue
        for d in _acks(proto, [rec], code, token):
            answers[d.robot] = Answer(d.robot, d.values["status"])
        if robot != BROADCAST and robot in answers:
            break
    return list(answers.values())


def check_one(answers: list[Answer], robot: int, what: str, timeout: float) -> Answer:
    """The answer of one robot, or a CommandError saying why there is none
    or why it refused."""
    a = next((a for a in answers if a.robot == robot), None)
    if a is None:
        raise CommandError(f"robot {robot} did not answer {what} within {timeout:g} s "
                           "(not running tripatrol's image? another robot id? the wrong port?)")
    if a.status != "ok":
        why = {"unsupported": "it cannot (no boot loader to hand over to in this image)",
               "bad": "it found the command malformed", "unknown": "its firmware does not know the command"}
        raise CommandError(f"robot {robot} refused {what}: {why.get(a.status, a.status)}")
    return a


def known_robot(values: Optional[int]) -> int:
    return BROADCAST if values is None else values
