"""Recording an emulated experiment as a lab records a real one.

``tripatrol sim --emulate --record DIR`` gives each recorded robot the
firmware's own logger with its black box on (INPUT, OUTPUT and SNAP
records next to the usual ones), and writes what that logger sends to
``DIR/robot-ID.mcap`` through the same capture path ``tripatrol log
capture`` uses for a serial port (framed, deframed, decoded, written): an
emulated experiment and a lab experiment leave the same kind of files, and
``tripatrol replay`` reads both.

Time in the files is emulated: round k of the world is at k * round_ms
after the start of the recording.
"""
from __future__ import annotations

import os
import time

from .._core import ffi
from ..errors import TripatrolError
from .world import ROLE_MAPPING, ROLE_PATROLLER


def parse_robot_ids(text: str) -> list[int]:
    """'3,5,7-9' -> [3, 5, 7, 8, 9] (robot ids)."""
    out: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi < lo or hi - lo > 100000:
                    raise ValueError
                out.extend(range(lo, hi + 1))
            else:
                out.append(int(part))
        except ValueError:
            raise TripatrolError(f"--record-robots: {part!r} is not a robot id or a range A-B") from None
    if not out:
        raise TripatrolError("--record-robots: no robot ids given")
    return sorted(set(out))


class Recorders:
    """The recorded robots of one emulated run (none when ``where`` is None)."""

    def __init__(self, world, where, robots=None, *, round_ms: float = 500.0, snap_period=None,
                 source: str = "", streamed=()):
        from ..logs.robotlog import RobotLogger
        from ..protocol import load

        self.world, self.live = world, []
        if where is None:
            return
        index = {int(rid): i for i, rid in enumerate(world.ids.tolist())}
        total = world.n_map + world.max_pat
        ids = list(robots) if robots is not None else [int(world.ids[i]) for i in range(total)]
        try:
            os.makedirs(where, exist_ok=True)
        except OSError as e:
            raise TripatrolError(f"--record: cannot make the directory {where}: {e.strerror or e}") from None
        self.proto = load()
        self.round_ns = int(float(round_ms) * 1e6)
        self.t0 = time.time_ns()
        try:
            for rid in ids:
                i = index.get(int(rid))
                if i is None or i >= total:
                    raise TripatrolError(f"--record-robots: no robot has id {rid} "
                                         f"(mapping robots are 0..{world.n_map - 1}, patrollers "
                                         f"{world.n_map}..{total - 1})")
                if int(rid) in streamed:
                    raise TripatrolError(f"robot {rid} is both streamed (--log-stream) and recorded "
                                         "(--record): its one logger can feed one of them")
                role = ROLE_PATROLLER if i >= world.n_map else ROLE_MAPPING
                lg = RobotLogger(int(rid), role, int(round_ms))
                if snap_period is not None:
                    lg.black_box(int(snap_period))
                else:
                    lg.black_box()
                world.attach_logger(i, lg)
                world.attach_black_box(i)
                lg.hello(world.w.nodes[i].now)
                self.live.append((int(rid), i, lg, self._writer(where, int(rid), source)))
            self.sent = {rid: 0 for rid, _, _, _ in self.live}
        except BaseException:
            self.close()
            raise

    def _writer(self, where, rid, source):
        from ..logs.capture import Capture
        from ..logs.mcapio import LogWriter
        path = os.path.join(where, f"robot-{rid}.mcap")
        writer = LogWriter(path, self.proto, f"emulator robot {rid}" + (f" ({source})" if source else ""),
                           extra={"robot": rid, "emulated": "yes"})
        return Capture(writer, self.proto)

    def __bool__(self) -> bool:
        return bool(self.live)

    def before_round(self) -> None:
        """Snapshots due, from each recorded robot's state before its step."""
        for _, i, lg, _ in self.live:
            if self.world.w.bots[i].alive:
                lg.snapshot_if_due(ffi.addressof(self.world.w.nodes[i]))

    def after_round(self) -> None:
        """Each recorded robot's records of the round go to its file."""
        from ..link.framing import encode_frame
        t = self.t0 + self.world.round * self.round_ns
        for rid, i, lg, cap in self.live:
            lg.end_round(ffi.addressof(self.world.w.nodes[i]))
            recs = lg.take()
            if recs:
                cap.feed_bytes(b"".join(encode_frame(r) for r in recs), t)
                self.sent[rid] += len(recs)
            if cap.writer.due():
                cap.writer.flush()

    def paths(self) -> dict[int, str]:
        return {rid: cap.writer.path for rid, _, _, cap in self.live}

    def close(self) -> None:
        """Each file ends as a stream that ended cleanly: the end marker
        (how many records were sent), then the file's summary."""
        from ..link.framing import encode_frame
        from ..logs.capture import END_CLOSED
        from ..logs.records import end_marker
        t = self.t0 + self.world.round * self.round_ns
        for rid, i, lg, cap in self.live:
            self.world.detach_logger(i)
            rest = lg.take()
            sent = self.sent.get(rid, 0) + len(rest)
            end = end_marker(self.proto, rid, int(self.world.w.nodes[i].now), int(lg.ptr.seq), sent)
            cap.feed_bytes(b"".join(encode_frame(r) for r in rest + [end]), t)
            cap.finish(END_CLOSED)
        self.live = []
