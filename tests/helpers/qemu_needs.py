"""What the tests that run the robot image under QEMU share: their skip
mark (the tools they need, each with the Debian package that brings it;
under CI, tests/conftest.py turns a skip into a failure), the image they
run (qemu_image_path; the `image` fixture of tests/conftest.py builds it)
and a board whose UART0 is a TCP port (QemuBoard)."""
import os
import shutil
import socket
import subprocess
import tempfile
import time

import pytest

from . import ROOT
from .build_needs import make

TOOLS = (("qemu-system-arm", "qemu-system-arm"), ("arm-none-eabi-gcc", "gcc-arm-none-eabi"))


def needs_qemu(what: str):
    missing = [(tool, pkg) for tool, pkg in TOOLS if shutil.which(tool) is None]
    return pytest.mark.skipif(bool(missing), reason=f"{what}: " + ", ".join(
        f"{t} missing (Debian package {p})" for t, p in missing))


def qemu_image_path() -> str:
    """The QEMU robot image, built (incrementally) by its make rule."""
    make("qemu-image")
    path = os.path.join(ROOT, "build", "firmware", "qemu-lm3s6965", "tripatrol.elf")
    assert os.path.isfile(path)
    return path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class QemuBoard:
    """qemu-system-arm -M lm3s6965evb running `kernel`, ELF files in
    `extra` loaded beside it (a stand-in for the r-one's loader at
    0x3A000), UART0 on a TCP port (the guest starts when a client
    connects: `url` for tripatrol, `connect()` for a test) and, with
    monitor=True, the monitor on a socket to read guest memory (words)."""

    def __init__(self, kernel: str, extra=(), monitor: bool = False):
        self.port = free_port()
        self.dir = tempfile.mkdtemp(prefix="tripatrol-qemu-board-")
        self.mon_path = os.path.join(self.dir, "monitor") if monitor else None
        cmd = ["qemu-system-arm", "-M", "lm3s6965evb", "-display", "none",
               "-serial", f"tcp:127.0.0.1:{self.port},server=on,wait=on,nodelay=on",
               "-monitor", f"unix:{self.mon_path},server=on,wait=off" if monitor else "none",
               "-kernel", kernel]
        for e in extra:
            cmd += ["-device", f"loader,file={e}"]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        self.url = f"socket://127.0.0.1:{self.port}"

    def connect(self) -> socket.socket:
        deadline = time.monotonic() + 10
        while True:
            try:
                s = socket.create_connection(("127.0.0.1", self.port), timeout=1)
                s.settimeout(0.1)
                return s
            except OSError:
                assert time.monotonic() < deadline and self.proc.poll() is None, "QEMU did not start"
                time.sleep(0.1)

    def words(self, addr: int, n: int) -> list:
        """n 32-bit words of guest memory, through the monitor (xp)."""
        assert self.mon_path is not None, "QemuBoard(..., monitor=True)"
        mon = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        mon.connect(self.mon_path)
        mon.settimeout(0.2)
        mon.sendall(f"xp /{n}wx 0x{addr:08x}\n".encode())
        got, deadline = "", time.monotonic() + 5
        try:
            while time.monotonic() < deadline:
                try:
                    got += mon.recv(4096).decode("ascii", "replace")
                except socket.timeout:
                    pass
                # the answer's line: "000000002000fff8: 0x00000001 0xffffff05"
                for ln in got.split("\n"):
                    head, _, words = ln.partition(": ")
                    if words and head.strip().isalnum() and int(head.strip(), 16) == addr:
                        return [int(w, 16) for w in words.split()[:n]]
        finally:
            mon.close()
        raise AssertionError(f"the monitor gave no memory: {got[-200:]!r}")

    def close(self):
        self.proc.kill()
        self.proc.wait(timeout=5)
        shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
