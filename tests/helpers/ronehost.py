"""Running build/boot/rone-host (a simulated r-one behind a TCP port,
host/ronebl/rone_host.c) from a test: its flash file, its event lines."""
from __future__ import annotations

import os
import queue
import subprocess
import threading
import time

from . import ROOT

BIN = os.path.join(ROOT, "build", "boot", "rone-host-asan")
FLASH_SIZE = 0x40000


class RoneHost:
    """rone-host --flash FLASH --listen 0 ARGS, as a context manager.
    With `flash` bytes given, the file starts with them (erased after)."""

    def __init__(self, path: str, *args: str, flash: bytes | None = None):
        if flash is not None:
            with open(path, "wb") as f:
                f.write(flash + b"\xff" * (FLASH_SIZE - len(flash)))
        self.path = path
        self.proc = subprocess.Popen([BIN, "--flash", path, "--listen", "0", *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        first = self.proc.stdout.readline()
        assert first.startswith("listening on "), (first, self.proc.stderr.read())
        self.port = int(first.split()[-1])
        self.url = f"socket://127.0.0.1:{self.port}"
        self._lines: list = []
        self._q: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self._lines.append(line.rstrip("\n"))
            self._q.put(line.rstrip("\n"))

    def lines(self) -> list:
        return list(self._lines)

    def wait_for(self, prefix: str, timeout: float = 10.0) -> str:
        """The first event line (so far or to come) that starts with prefix."""
        deadline = time.monotonic() + timeout
        for ln in self.lines():
            if ln.startswith(prefix):
                return ln
        while True:
            left = deadline - time.monotonic()
            assert left > 0, f"no {prefix!r} from rone-host: {self.lines()}"
            try:
                ln = self._q.get(timeout=left)
            except queue.Empty:
                continue
            if ln.startswith(prefix):
                return ln

    def flash(self) -> bytes:
        with open(self.path, "rb") as f:
            return f.read()

    def close(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        err = self.proc.stderr.read()
        assert "ERROR: AddressSanitizer" not in err and "runtime error" not in err, err

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
