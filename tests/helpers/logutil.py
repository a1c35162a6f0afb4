"""Helpers of the log tests: stand-in streams, servers in threads, damage."""
import time

from tripatrol.link.framing import encode_frame
from tripatrol.logs.standin import StandinRobot
from tripatrol.logs.stream import LogStream

from .threadserver import ThreadServer


def standin_rounds(robot=3, n=40, seed=1, **kw):
    """(rounds, records): n rounds of a stand-in robot and every record, in order."""
    bot = StandinRobot(robot, seed=seed, **kw)
    rounds = [bot.step() for _ in range(n)]
    return rounds, list(bot.produced)


def wire(records):
    return b"".join(encode_frame(r) for r in records)


class Server(ThreadServer):
    """A LogStream serving `rounds` (or raw `data`) from a thread, started
    at once; `where` is where it listens."""

    def __init__(self, target, rounds=None, data=None, hold=0.0, **kw):
        super().__init__()
        self.stream = LogStream(target, **kw)
        self.where = self.stream.open()
        self.rounds, self.data, self.hold = rounds or [], data, hold
        self.start()

    def serve(self):
        self.stream.wait_ready(10)
        if self.data is not None:
            self.stream.send_bytes(self.data)
        for recs in self.rounds:
            self.stream.send_round(recs)
        if self.hold:
            time.sleep(self.hold)

    def finish(self):
        self.stream.close()


def damage(records, rng, every=4):
    """Frames of `records` with every `every`-th one damaged (a byte flipped,
    dropped, or a nonzero byte inserted, never at the delimiter).  Returns
    (wire bytes, indexes of the damaged records)."""
    out, damaged = bytearray(), []
    for i, r in enumerate(records):
        f = bytearray(encode_frame(r))
        if i % every == every - 1:
            damaged.append(i)
            at = rng.randrange(len(f) - 1)
            kind = ("flip", "drop", "insert")[len(damaged) % 3]
            if kind == "flip":
                f[at] = (f[at] ^ (1 << rng.randrange(8))) or 0x5A
            elif kind == "drop":
                del f[at]
            else:
                f.insert(at, rng.randrange(1, 256))
        out += f
    return bytes(out), damaged
