"""One progress display for long runs, on stderr.

On a terminal it is one line rewritten in place, at most ten times a
second, optionally only once a run has lasted `delay` seconds.  Elsewhere
(logs, pipes, CI) it is silent, unless the caller asks for `lines`: then
every finished step is a line of its own, so a log shows what finished
when; with `line_every` (a fraction of the total, e.g. 0.1) only the step
that crosses each such fraction is, for runs of many short steps.

A long run shows that it runs, also off a terminal: with `every` (seconds)
``update`` writes a line there at most that often once the run has lasted
`delay`, and ``keepalive(seconds)`` redraws the bar (or writes such a
line) from a thread while the caller waits for work done elsewhere (a
sweep's cells on dask workers), so the time and the running count move on
even when nothing finishes for hours."""
from __future__ import annotations

import contextlib
import sys
import threading
import time

WIDTH = 110


class ProgressBar:
    def __init__(self, total: int, title: str, stream=None, enabled: bool | None = None,
                 delay: float = 2.0, unit: str = "", lines: bool = False, line_every: float = 0.0,
                 every: float = 0.0):
        self.stream = stream or sys.stderr
        tty = self.stream.isatty()
        self.enabled = tty if enabled is None else enabled
        # off a terminal, a line at most every `every` seconds (long runs)
        self.every = float(every) if not tty and enabled is not False else 0.0
        if self.every:
            self.enabled = True
        self._lock = threading.Lock()
        self._label = ""
        # a line per step instead of a bar: only off a terminal, only if asked
        self.lines = bool(lines) and enabled is not False and not tty
        if self.lines:
            self.enabled = True
        self.total, self.title, self.delay, self.unit = max(int(total), 1), title, delay, unit
        self.line_every = float(line_every)
        self.t0 = time.monotonic()
        self.done = 0
        self.shown = False
        self._last = self.t0 if self.every else 0.0  # off a terminal, the first line after `every`

    def update(self, done: int, total: int | None = None, label: str = "") -> None:
        """`done` of `total` (default: the total given at the start)."""
        self.done = int(done)
        if total:
            self.total = max(int(total), 1)
        self._label = label
        if not self.enabled:
            return
        self._show(force=False)

    def _line(self, now: float) -> None:
        """A line of its own (off a terminal): where the run is."""
        frac = min(max(self.done / self.total, 0.0), 1.0)
        eta = f", eta {(now - self.t0) * (1 - frac) / frac:.0f} s" if 0 < frac < 1 else ""
        unit = f" {self.unit}" if self.unit else ""
        self._last = now
        self.stream.write(f"{self.title}: {self.done}/{self.total}{unit} ({100 * frac:.1f}%) at "
                          f"{now - self.t0:.0f} s{eta}  {self._label}".rstrip() + "\n")
        self.stream.flush()
        self.shown = True

    def _show(self, force: bool) -> None:
        with self._lock:
            now = time.monotonic()
            if now - self.t0 < self.delay:
                return
            if self.every:  # off a terminal: a line now and then
                if force or now - self._last >= self.every:
                    self._line(now)
                return
            if not force and now - self._last < 0.1 and self.done < self.total:
                return
            self._last = now
            frac = min(max(self.done / self.total, 0.0), 1.0)
            eta = (now - self.t0) * (1 - frac) / frac if frac > 0 else 0.0
            unit = f" {self.unit}" if self.unit else ""
            line = (f"{self.title} [{'#' * int(30 * frac):<30}] {100 * frac:5.1f}%  "
                    f"{self.done}/{self.total}{unit}  {now - self.t0:5.1f} s, eta {eta:4.0f} s  {self._label}")
            self.stream.write("\r" + line[:WIDTH].ljust(WIDTH))
            self.stream.flush()
            self.shown = True

    @contextlib.contextmanager
    def keepalive(self, seconds: float, label=None):
        """While the caller waits, every `seconds` from a thread: the bar
        redrawn on a terminal; off one (with `lines` or `every`) a line,
        when none was written for `seconds`.  label(): the text shown."""
        stop = threading.Event()

        def beat():
            while not stop.wait(seconds):
                if not self.enabled:
                    continue
                if label is not None:
                    self._label = label()
                if self.lines or self.every:
                    with self._lock:
                        now = time.monotonic()
                        if now - self._last >= seconds and now - self.t0 >= self.delay:
                            self._line(now)
                else:
                    self._show(force=True)

        t = threading.Thread(target=beat, daemon=True)
        t.start()
        try:
            yield self
        finally:
            stop.set()
            t.join()

    def step(self, label: str = "", seconds: float | None = None) -> None:
        """One more of `total` done (`seconds`: what that step took)."""
        if self.lines:
            self._label = label
            self.done += 1
            if self.line_every > 0 and self.done < self.total:
                per = self.total * self.line_every
                if int(self.done / per) == int((self.done - 1) / per):
                    return  # not a new fraction yet
            unit = f" {self.unit}" if self.unit else ""
            took = f" ({seconds:.1f} s)" if seconds is not None else ""
            with self._lock:
                self._last = time.monotonic()
                self.stream.write(f"{self.title}: {self.done}/{self.total}{unit} at "
                                  f"{time.monotonic() - self.t0:.0f} s: {label}{took}\n")
                self.stream.flush()
            return
        self.update(self.done + 1, label=label)

    def close(self) -> None:
        if self.shown and not self.lines and not self.every:
            self.stream.write("\r" + " " * WIDTH + "\r")
            self.stream.flush()
