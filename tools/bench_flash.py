"""`make bench`, flash section: flashing a 32 KB image at 230400 baud,
against the time its bytes need on the wire.

The device is the host build of tripatrol's boot loader (build/boot/
tpboot-host) on a pty, pacing both directions as a 230400-baud UART would
(10 bits a byte).  The host is `tripatrol flash` itself (tripatrol.flash.
session.flash).  The baseline is the protocol's own bytes, both directions
(blocks or packets with their framing, the answers, the start NAK, EOT or
GET_STATUS), at 10 bits a byte: both protocols are stop-and-wait, so the
two directions never overlap.  What the ratio adds on top is the turnaround
of every block: the host's and the loader's latency, not the line.  The
simulated flash takes no time: a real LM3S flash's erase and program times
come on top (docs/FLASHING.md).
"""
from __future__ import annotations

import os
import random
import shutil
import struct
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TPBOOT_HOST = os.path.join(ROOT, "build", "boot", "tpboot-host")
BAUD = 230400
IMAGE_BYTES = 32768     # the sealed image, trailer included
TARGET_RATIO = 1.15
CASES = (("xmodem", None), ("stellaris", 252), ("stellaris", 76))


def _image(path: str, fmap) -> None:
    """A 32 KB sealed image for the map: a vector table and random bytes."""
    from tripatrol.protocol import boot as bootdesc
    body = bytearray(random.Random(14).randbytes(IMAGE_BYTES - bootdesc.get().trailer.size))
    body[0:8] = struct.pack("<II", fmap.ram.base + fmap.ram.size, fmap.run.base + 0x101)
    body[0x1C:0x20] = bytes(4)
    with open(path, "wb") as f:
        f.write(body)


def _device(tmp: str, name: str):
    link = os.path.join(tmp, f"tty-{name}")
    proc = subprocess.Popen([TPBOOT_HOST, "--flash", os.path.join(tmp, f"flash-{name}.bin"),
                             "--pty", link, "--baud", str(BAUD)],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    deadline = time.monotonic() + 10
    while not os.path.exists(link):
        if proc.poll() is not None or time.monotonic() > deadline:
            raise SystemExit("bench: tpboot-host did not open its pty")
        time.sleep(0.02)
    return proc, link


def bench_flash(quick: bool) -> list[dict]:
    from tripatrol.flash.session import flash
    from tripatrol.protocol import boot as bootdesc
    if subprocess.run(["make", "-s", "tpboot-host"], cwd=ROOT).returncode != 0:
        raise SystemExit("bench: cannot build build/boot/tpboot-host")
    fmap = bootdesc.get().maps["tpboot-lm3s8962"]
    repeats = 1 if quick else 3
    rows = []
    tmp = tempfile.mkdtemp(prefix="tripatrol-bench-flash-")
    try:
        path = os.path.join(tmp, "image32k.bin")
        _image(path, fmap)
        for proto, data_size in CASES:
            best = None
            for rep in range(repeats):
                proc, link = _device(tmp, f"{proto}{data_size}-{rep}")
                try:
                    res = flash(path, link, protocol=proto, target=fmap.name, baud=BAUD,
                                data_size=data_size)
                finally:
                    proc.kill()
                    proc.wait(timeout=5)
                if best is None or res["seconds"] < best["seconds"]:
                    best = res
            wire = best["wire_sent"] + best["wire_received"]
            base = 10 * wire / BAUD
            rows.append(dict(protocol=proto, data_size=data_size, seconds=best["seconds"],
                             wire=wire, baseline=base, ratio=best["seconds"] / base,
                             overhead=wire / IMAGE_BYTES - 1, blocks=best["blocks"]))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return rows


def print_flash(rows: list[dict]) -> None:
    print(f"{'protocol':<16} {'blocks':>6} {'wire bytes':>10} {'overhead':>9} {'baseline s':>10} "
          f"{'measured s':>10} {'ratio':>7}")
    for r in rows:
        name = r["protocol"] + (f" {r['data_size']}" if r["data_size"] else "")
        print(f"{name:<16} {r['blocks']:6d} {r['wire']:10,d} {100 * r['overhead']:8.1f}% "
              f"{r['baseline']:10.3f} {r['seconds']:10.3f} {r['ratio']:6.3f}x")
    worst = max(r["ratio"] for r in rows)
    print(f"\nflash: a {IMAGE_BYTES // 1024} KB image at {BAUD} baud takes at most {worst:.3f}x the "
          f"time its protocol's bytes need on the wire (target <= {TARGET_RATIO:.2f}x)")
