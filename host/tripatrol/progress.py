"""One progress display for long runs, on stderr.

On a terminal it is one line rewritten in place, at most ten times a
second, optionally only once a run has lasted `delay` seconds.  Elsewhere
(logs, pipes, CI) it is silent, unless the caller asks for `lines`: then
every finished step is a line of its own, so a log shows what finished
when; with `line_every` (a fraction of the total, e.g. 0.1) only the step
that crosses each such fraction is, for runs of many short steps."""
from __future__ import annotations

import sys
import time

WIDTH = 110


class ProgressBar:
    def __init__(self, total: int, title: str, stream=None, enabled: bool | None = None,
                 delay: float = 2.0, unit: str = "", lines: bool = False, line_every: float = 0.0):
        self.stream = stream or sys.stderr
        tty = self.stream.isatty()
        self.enabled = tty if enabled is None else enabled
        # a line per step instead of a bar: only off a terminal, only if asked
        self.lines = bool(lines) and enabled is not False and not tty
        if self.lines:
            self.enabled = True
        self.total, self.title, self.delay, self.unit = max(int(total), 1), title, delay, unit
        self.line_every = float(line_every)
        self.t0 = time.monotonic()
        self.done = 0
        self.shown = False
        self._last = 0.0

    def update(self, done: int, total: int | None = None, label: str = "") -> None:
        """`done` of `total` (default: the total given at the start)."""
        self.done = int(done)
        if total:
            self.total = max(int(total), 1)
        if not self.enabled:
            return
        now = time.monotonic()
        finished = self.done >= self.total
        if now - self.t0 < self.delay or (now - self._last < 0.1 and not finished):
            return
        self._last = now
        frac = min(max(self.done / self.total, 0.0), 1.0)
        eta = (now - self.t0) * (1 - frac) / frac if frac > 0 else 0.0
        unit = f" {self.unit}" if self.unit else ""
        line = (f"{self.title} [{'#' * int(30 * frac):<30}] {100 * frac:5.1f}%  "
                f"{self.done}/{self.total}{unit}  {now - self.t0:5.1f} s, eta {eta:4.0f} s  {label}")
        self.stream.write("\r" + line[:WIDTH].ljust(WIDTH))
        self.stream.flush()
        self.shown = True

    def step(self, label: str = "", seconds: float | None = None) -> None:
        """One more of `total` done (`seconds`: what that step took)."""
        if self.lines:
            self.done += 1
            if self.line_every > 0 and self.done < self.total:
                per = self.total * self.line_every
                if int(self.done / per) == int((self.done - 1) / per):
                    return  # not a new fraction yet
            unit = f" {self.unit}" if self.unit else ""
            took = f" ({seconds:.1f} s)" if seconds is not None else ""
            self.stream.write(f"{self.title}: {self.done}/{self.total}{unit} at "
                              f"{time.monotonic() - self.t0:.0f} s: {label}{took}\n")
            self.stream.flush()
            return
        self.update(self.done + 1, label=label)

    def close(self) -> None:
        if self.shown and not self.lines:
            self.stream.write("\r" + " " * WIDTH + "\r")
            self.stream.flush()
