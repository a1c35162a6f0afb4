"""Programming a swarm with the r-one's own loader, ronebl, over its radio.

Two things live here, both used by `tripatrol flash --swarm --via ronebl`:

- `HostConsole`: ronebl's HOST mode console read as it comes (boot.json
  "ronebl" "lines"): its phases, and per robot queried how often it was
  asked, what it asked for, and whether ronebl gave it up.  It is all a
  host can learn: ronebl prints nothing when a robot finishes, and a
  finished robot stops answering exactly as an absent or out-of-reach one
  does, so the outcome of a robot that answered and then fell silent is
  "finished, or lost" and of one that never answered "absent, already up
  to date, or out of reach".
- `run_swarm`: the emulated swarm (host/ronebl/rb_world.c): a host robot
  that holds the new image, as after an XMODEM, and robots whose flash
  holds an older one, in their application until they hear PROGRAM_TIME,
  over a radio with independent loss; it knows what the console cannot:
  which robots finished.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Callable, Optional

from ..errors import TripatrolError
from ..protocol import boot as bootdesc

#: how much simulated time one call of the world runs (between console reads)
SLICE_MS = 2000
#: the emulated host's id (the robots are 1..N)
HOST_ID = 0


class RoneblError(TripatrolError):
    """A ronebl swarm that cannot be set up as asked."""


# ---- the console ---------------------------------------------------------------------------------

@dataclass
class Queried:
    """One robot as ronebl's host console tells of it."""
    robot: int
    queries: int = 0
    table_requests: int = 0
    segments: list = field(default_factory=list)
    timed_out: bool = False
    over: bool = False

    @property
    def replies(self) -> int:
        return self.table_requests + len(self.segments)

    @property
    def outcome(self) -> str:
        if self.timed_out:
            return "timed out"
        if not self.over:
            return "being queried"
        return "silent after replies" if self.replies else "never answered"


#: what each outcome can mean (ronebl cannot tell the cases apart)
MEANING = {
    "silent after replies": "finished, or lost after it answered: ronebl cannot tell",
    "never answered": "absent, already up to date, not in ronebl, or out of reach",
    "timed out": "ronebl gave it up: it asked for one segment too often; it stays in ronebl until "
                 "power-off, and its erased segments will not boot",
    "being queried": "the host had not finished with it",
}


def _pattern(template: str) -> re.Pattern:
    return re.compile("^" + re.escape(template).replace(r"\{\}", r"(\d+)") + r"(\.*)$")


class HostConsole:
    """Feed it ronebl's console text as it arrives; `events` grows with
    ("phase", name), ("robot", Queried) when ronebl is done with a robot,
    ("segment", robot, segment), ("table", robot), ("done",)."""

    PHASES = ("local_crc", "program_time", "crc_table", "reboot", "rebooting")

    def __init__(self, rb: Optional[bootdesc.Ronebl] = None):
        rb = rb or bootdesc.get().ronebl
        self.lines = rb.lines
        self.re = {k: _pattern(v) for k, v in rb.lines.items()}
        self.phase = "dialogue"
        self.robots: dict = {}
        self.current: Optional[Queried] = None
        self.done = False
        self.segments_sent = 0
        self.tables_sent = 0
        self.text = []          # every complete line, for the record
        self._buf = ""
        self.events: list = []

    def feed(self, text: str) -> list:
        """The new events of this text."""
        start = len(self.events)
        self._buf += text.replace("\r", "")
        *complete, self._buf = self._buf.split("\n")
        for line in complete:
            self.text.append(line)
            self._line(line)
        return self.events[start:]

    def partial(self) -> str:
        """The line being printed (the dots of a query or a segment)."""
        return self._buf

    def _end_robot(self) -> None:
        if self.current is not None and not self.current.over:
            self.current.over = True
            self.events.append(("robot", self.current))

    def _line(self, line: str) -> None:
        if not line:
            return
        m = self.re["querying"].match(line)
        if m:
            self._end_robot()
            n = int(m.group(1))
            self.current = self.robots.setdefault(n, Queried(n))
            self.current.queries += len(m.group(2))
            if self.phase != "queries":
                self.phase = "queries"
                self.events.append(("phase", "queries"))
            return
        if set(line) == {"."} and self.current is not None:
            self.current.queries += len(line)
            return
        m = self.re["segment"].match(line)
        if m and self.current is not None:
            self.current.segments.append(int(m.group(1)))
            self.segments_sent += 1
            self.events.append(("segment", self.current.robot, int(m.group(1))))
            return
        m = self.re["timed_out"].match(line)
        if m:
            r = self.robots.setdefault(int(m.group(1)), Queried(int(m.group(1))))
            r.timed_out = True
            return
        if line == self.lines["crc_table"] and self.phase == "queries" and self.current is not None:
            self.current.table_requests += 1
            self.tables_sent += 1
            self.events.append(("table", self.current.robot))
            return
        for phase in self.PHASES:
            if line == self.lines[phase]:
                if phase == "reboot":
                    self._end_robot()
                self.phase = phase
                self.events.append(("phase", phase))
                if phase == "rebooting":
                    self.done = True
                    self.events.append(("done",))
                return

    def counts(self) -> dict:
        out = {k: 0 for k in MEANING}
        for r in self.robots.values():
            out[r.outcome] += 1
        return out

    def per_robot(self) -> list:
        return [{"robot": r.robot, "outcome": r.outcome, "queries": r.queries,
                 "table_requests": r.table_requests, "segments": list(r.segments)}
                for r in sorted(self.robots.values(), key=lambda q: q.robot)]


def robots(ids) -> str:
    """'robot 4', 'robots 1-3, 7'."""
    ids = sorted(set(ids))
    return f"robot{'s' if len(ids) > 1 else ''} {ranges(ids)}"


def ranges(ids) -> str:
    """1,2,3,7 -> '1-3, 7'."""
    ids = sorted(ids)
    out, i = [], 0
    while i < len(ids):
        j = i
        while j + 1 < len(ids) and ids[j + 1] == ids[j] + 1:
            j += 1
        out.append(str(ids[i]) if i == j else f"{ids[i]}-{ids[j]}")
        i = j + 1
    return ", ".join(out)


def dialogue(subnet: Optional[int], ids: Optional[tuple]) -> str:
    """What to type into ronebl's HOST dialogue: each field ended by CR
    alone (a CR LF pair would enter the next field empty, its default)."""
    lo, hi = ids if ids is not None else ("", "")
    return f"{'' if subnet is None else subnet}\r{lo}\r{hi}\r"


# ---- the emulated swarm ------------------------------------------------------------------------------

def older_image(image: bytes) -> bytes:
    """An older build of the same program, as far as ronebl sees it: as
    long, every byte different (builds that differ shift everything)."""
    return bytes((b ^ 0xA5) for b in image)


def run_swarm(image: bytes, robots: int, *, old_image: Optional[bytes] = None, loss: float = 0.0,
              seed: int = 0, subnet: Optional[int] = None, ids: Optional[tuple] = None,
              on_text: Optional[Callable[[str], None]] = None,
              boot: Optional[bootdesc.Boot] = None) -> dict:
    """The host robot (holding `image` from 0, over the old image, as an
    XMODEM leaves it) programs `robots` robots (ids 1..robots, their flash
    holding old_image) through ronebl's radio.  on_text: the host's console
    text as it comes.  Returns the console's view ("console", a
    HostConsole), the truth per robot, packets by type, time."""
    from .._core import ffi, lib
    boot = boot or bootdesc.get()
    rb = boot.ronebl
    program = rb.radio.segments * rb.radio.segment_size
    if not 1 <= robots <= 255 - 1:
        raise RoneblError(f"{robots} robots: ronebl tells robots apart by a one-byte id (1..254 besides the host)")
    if not 0.0 <= loss < 1.0:
        raise RoneblError(f"loss {loss}: must be in [0, 1)")
    old_image = older_image(image) if old_image is None else old_image
    for what, img in (("the image", image), ("the robots' old image", old_image)):
        if len(img) > program:
            raise RoneblError(f"{what} is {len(img)} bytes, more than ronebl's program area ({program})")
    ids = ids if ids is not None else (1, robots)
    keep = [ffi.from_buffer(image), ffi.from_buffer(old_image),
            ffi.new("char[]", dialogue(subnet, ids).encode())]
    cfg = ffi.new("rb_world_cfg *")
    cfg.robots, cfg.first_id, cfg.host_id = robots, 1, HOST_ID
    cfg.app_subnet = rb.console.app_subnet_default
    cfg.loss, cfg.seed = loss, seed
    cfg.image, cfg.image_len = keep[0], len(image)
    cfg.old_image, cfg.old_len = keep[1], len(old_image)
    cfg.dialogue = keep[2]
    size = lib.rb_world_mem_size(cfg)
    w_buf = ffi.new("uint64_t[]", lib.rb_world_sizeof() // 8 + 1)
    mem = ffi.new("uint64_t[]", size // 8 + 1)
    w = ffi.cast("rb_world *", w_buf)
    if lib.rb_world_init(w, cfg, mem, size) != 0:
        raise RoneblError("the ronebl swarm could not be set up (robots, ids or loss out of range)")
    console = HostConsole(rb)
    text = ffi.new("uint8_t[]", 1 << 20)
    n = ffi.new("uint32_t *")
    until = 0
    while True:
        until += SLICE_MS
        rc = lib.rb_world_run(w, until, text, len(text), n)
        chunk = bytes(ffi.buffer(text, n[0])).decode("ascii", "replace")
        console.feed(chunk)
        if on_text is not None:
            on_text(chunk)
        if rc < 0:
            raise RoneblError("the dialogue typed into the emulated host did not end it (ids or subnet out "
                              "of ronebl's range?)")
        if rc == 1:
            break
    t = ffi.new("rb_world_totals *")
    lib.rb_world_totals_of(w, t)
    info = ffi.new("rb_world_info *")
    per = []
    for i in range(robots):
        lib.rb_world_robot(w, i, info)
        per.append({"robot": info.id, "truth": _truth(info, lib),
                    "matches": bool(info.matches), "segments_missing": info.needed,
                    "heard": info.heard, "lost": info.lost, "replies": info.replies})
    s = t.sent
    sent = {"program_time": s.program_time, "crc_table": s.crc_table, "query": s.query,
            "segments": s.segments, "reboot": s.reboot, "replies": s.replies}
    return {"console": console, "per_robot": per, "sent": sent, "radio_packets": sum(sent.values()),
            "image_packets": t.image_packets, "segments_differ": t.segments_differ,
            "seconds": t.now_ms / 1000, "delivered": t.delivered, "lost": t.lost,
            "text_dropped": t.text_dropped}


def _truth(info, lib) -> str:
    """What happened to the robot, as only the emulation knows it."""
    if info.finished:
        return "finished"
    if info.where == lib.RB_W_APP:
        return "never joined"        # missed every PROGRAM_TIME: still runs its application
    if info.mode == lib.RB_M_LIMBO or info.where == lib.RB_W_REBOOTED:
        return "limbo"               # outside the id range: waited for REBOOT, not programmed
    return "unfinished"              # in ronebl for good: REBOOT ignored, its erased segments will not boot
