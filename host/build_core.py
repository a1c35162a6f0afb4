"""cffi (API mode) builder for tripatrol._core.

The extension is one translation unit that includes every C file of the
firmware (firmware/<part>/src) and of the host-only C (host/csrc): the same
sources the robot is built from, and the compiler can inline the policy
functions into the kernel's inner loop.  Declarations Python may use live in
host/cdefs/*.cdef, one file per C module, concatenated in name order, so a
new C module adds its own cdef file instead of editing this script.

Everything is read under ROOT, a directory laid out as the repository: the
repository itself, or in an sdist the copy of its sources that setup.py's
sdist puts in repo/ (the same rule as setup.py's ROOT).
"""
import glob
import os
import sys

from cffi import FFI

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "repo") if os.path.isdir(os.path.join(HERE, "repo")) \
    else os.path.dirname(HERE)
# the parts list (mk/parts.mk), read by its reader beside this script
sys.path.insert(0, HERE)
import fwparts

PARTS = fwparts.read(ROOT)
# the firmware parts in the one translation unit (boards and drivers are
# for the robot only, but for the drivers' portable files the host links)
FIRMWARE_PARTS = PARTS["PARTS_ROBOT"] + PARTS["PARTS_NAV"]
DRIVER_FILES = PARTS["HOST_DRIVER_SRC"]
DRIVER_INC = sorted({os.path.join(ROOT, os.path.dirname(f)) for f in DRIVER_FILES})
# parts compiled as translation units of their own: the boot loader logic,
# SHA-256, SHA-512 and Ed25519 and the swarm re-flash, for the re-flash world
SEPARATE_PARTS = PARTS["PARTS_FLASH"]
FIRMWARE_SRC = [os.path.join(ROOT, "firmware", p, "src") for p in FIRMWARE_PARTS]
FIRMWARE_INC = [os.path.join(ROOT, "firmware", p, "include")
                for p in FIRMWARE_PARTS + SEPARATE_PARTS]
HOST_UNIT = [os.path.join(ROOT, d) for d in PARTS["HOST_UNIT_DIRS"]]
# the stand-in for the r-one's own loader and its simulated swarm, its own
# translation units too (host/ronebl/rb_*.c; its host programs are not)
HOST_SEPARATE = [os.path.join(ROOT, d) for d in PARTS["HOST_SEPARATE_DIRS"]]
HOST_SEPARATE_GLOB = PARTS["HOST_SEPARATE_PREFIX"][0] + "*.c"
HOST_CDEFS = os.path.join(ROOT, "host", "cdefs")
# the host's fast id lookups: the header (of the host's C) that the core's
# idmatch.h includes by the name TP_IDMATCH_SIMD gives
SIMD_LOOKUP = '-DTP_IDMATCH_SIMD="%s"' % PARTS["HOST_SIMD_HEADER"][0]


def _c_files():
    files = []
    for src in FIRMWARE_SRC:
        files += sorted(glob.glob(os.path.join(src, "*.c")))
    files += [os.path.join(ROOT, f) for f in DRIVER_FILES]
    for d in HOST_UNIT:
        files += sorted(glob.glob(os.path.join(d, "*.c")))
    if not files:
        raise SystemExit(f"tripatrol build: no C sources under {ROOT}")
    return files


def _separate_files():
    files = []
    for p in SEPARATE_PARTS:
        files += sorted(glob.glob(os.path.join(ROOT, "firmware", p, "src", "*.c")))
    for d in HOST_SEPARATE:
        files += sorted(glob.glob(os.path.join(d, HOST_SEPARATE_GLOB)))
    # setuptools wants them relative to setup.py's directory
    return [os.path.relpath(f, HERE).replace(os.sep, "/") for f in files]


def _cdefs():
    parts = []
    for path in sorted(glob.glob(os.path.join(HOST_CDEFS, "*.cdef"))):
        with open(path, encoding="utf-8") as f:
            parts.append(f.read())
    if not parts:
        raise SystemExit(f"tripatrol build: no cdef files in {HOST_CDEFS}")
    return "\n".join(parts)


ffibuilder = FFI()
ffibuilder.cdef(_cdefs())
ffibuilder.set_source(
    "tripatrol._core",
    "\n".join([f'#include "{os.path.relpath(p, ROOT)}"' for p in _c_files()]
              # what the separately compiled parts give Python
              + ['#include "host/ronebl/rb_world.h"']),
    sources=_separate_files(),
    include_dirs=[ROOT, *FIRMWARE_INC, *DRIVER_INC, *HOST_UNIT, *HOST_SEPARATE],
    # -fno-semantic-interposition: without it, -fPIC forbids inlining the
    # policy functions into the kernel loop (they could be interposed), which
    # costs a factor of three in robot-steps per second.
    extra_compile_args=["-O3", "-std=gnu99", "-Wall", "-Wno-unused-function",
                        "-fno-semantic-interposition",
                        SIMD_LOOKUP, "-pthread"],
    # the emulator's world steps on POSIX threads (libc has them since glibc 2.34)
    extra_link_args=["-pthread"],
)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
