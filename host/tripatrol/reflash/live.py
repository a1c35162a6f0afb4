"""The live table of a swarm re-flash: the robots' states as they change."""
from __future__ import annotations

import sys
import time

#: the states a robot is shown in
STATES = ("idle", "receiving", "verified", "refused", "dead")


class LiveTable:
    """On a terminal, a table of the robots' states redrawn in place at
    most ten times a second; elsewhere, one line each time another tenth
    of the robots has verified (nothing at all when `quiet`)."""

    BAR = 30

    def __init__(self, robots: int, stream=None, quiet: bool = False):
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.quiet = quiet and not self.tty
        self.robots = max(int(robots), 1)
        self.t0 = time.monotonic()
        self._last = 0.0
        self._drawn = 0
        self._tenth = 0  # tenths of the robots verified so far (lines printed)
        self._latest = None
        self._dirty = False  # a state came in that the terminal does not show yet

    def update(self, rnd: int, counts: dict, progress: dict, force: bool = False) -> None:
        if not isinstance(progress, dict):  # the engine's mean progress 0..1
            progress = {} if progress is None else {"progress": float(progress)}
        self._latest = (rnd, dict(counts), dict(progress))
        self._dirty = True
        if self.quiet:
            return
        if self.tty:
            now = time.monotonic()
            if force or now - self._last >= 0.1:
                self._last = now
                self._draw(*self._latest)
            return
        tenth = (10 * int(counts.get("verified", 0))) // self.robots
        if tenth > self._tenth:
            self._tenth = tenth
            self.stream.write(f"re-flash: {10 * tenth}% of {self.robots} robots verified "
                              f"({counts.get('verified', 0)}) at round {rnd}, {self._radio(progress)}\n")
            self.stream.flush()

    @staticmethod
    def _radio(progress: dict) -> str:
        radio, image = progress.get("radio_packets"), progress.get("image_packets")
        if radio is None:
            done = progress.get("progress")
            return "" if done is None else f"mean progress {100 * done:.0f}%"
        ratio = f" = {radio / image:.2f} x the {image:,} image packets" if image else ""
        return f"{radio:,} radio packets{ratio}"

    def _lines(self, rnd: int, counts: dict, progress: dict) -> list:
        page, pages = progress.get("page"), progress.get("pages")
        serving = "" if page is None else (f"  page {page}/{pages}" if pages else f"  page {page}")
        head = (f"re-flash  round {rnd}{serving}  {self._radio(progress)}  "
                f"{time.monotonic() - self.t0:.1f} s")
        rows = [head]
        for s in STATES + (("absent",) if counts.get("absent") else ()):
            c = int(counts.get(s, 0))
            filled = round(self.BAR * c / self.robots)
            rows.append(f"  {s:<10} {c:>7}  [{'#' * filled:<{self.BAR}}]")
        return rows

    def _draw(self, rnd: int, counts: dict, progress: dict) -> None:
        lines = self._lines(rnd, counts, progress)
        up = f"\x1b[{self._drawn}F" if self._drawn else ""
        self.stream.write(up + "".join(f"{ln}\x1b[K\n" for ln in lines))
        self.stream.flush()
        self._drawn = len(lines)
        self._dirty = False

    def close(self) -> None:
        """The last state drawn for good (a terminal keeps the table)."""
        if self.tty and self._dirty:
            self._draw(*self._latest)
