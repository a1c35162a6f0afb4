"""A directory of recorded logs, as the ``tripatrol_logs`` fixture gives it.

Like the rest of tripatrol.testing it imports the library (numpy, the C
core) only when a test uses it: pytest imports this package at the start of
every session of a project that has tripatrol installed.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

from ..errors import TripatrolError
from . import logs
from .assertions import assert_replay_identical


class RecordedLogs:
    """The .mcap logs of a directory: ``files``, ``robots`` (per file, the
    robots it holds black-box records of), ``replay()`` and
    ``assert_identical()``.  Each file is read once (the reading is the
    slow part)."""

    def __init__(self, where):
        self.dir = Path(where)
        if not self.dir.is_dir():
            raise TripatrolError(f"{self.dir}: no such directory")
        self.files = [Path(p) for p in logs.log_files(self.dir)]
        self._read: dict = {}

    def __repr__(self) -> str:
        return f"RecordedLogs({str(self.dir)!r}, {len(self.files)} files)"

    def __len__(self) -> int:
        return len(self.files)

    def __iter__(self):
        return iter(self.files)

    def log(self, path):
        """A file read (tripatrol.logs.mcapio.read_log), kept for later."""
        key = os.fspath(path)
        if key not in self._read:
            from ..logs.mcapio import read_log
            self._read[key] = read_log(key)
        return self._read[key]

    @property
    def robots(self) -> dict[Path, list[int]]:
        from ..replay import robots_in
        return {p: robots_in(self.log(p)) for p in self.files}

    def replay(self, robot: Optional[int] = None, *, start=None, stop=None, policy=None) -> list:
        """Every robot's Verdict (tripatrol.replay.Verdict), or `robot`'s;
        `policy`: a what-if replay."""
        return logs.replay_files(self.files, robot, start=start, stop=stop, policy=policy, read=self.log)

    def assert_identical(self, robot: Optional[int] = None, *, start=None, stop=None) -> list:
        """assert_replay_identical over this directory."""
        __tracebackhide__ = True
        return assert_replay_identical(self, robot, start=start, stop=stop)
