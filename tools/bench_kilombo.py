"""Kilombo beside the emulator in `make bench` (tools/bench_emulator.py).

Kilombo (JIC-CSB/kilombo) is the C swarm simulator that runs Kilobot code on
a PC.  Nothing of it is in this repository: its sources are taken from
$KILOMBO_SRC (a checkout), else build/kilombo/src, else cloned there; its
headless library is built with CMake in build/kilombo/build (GCC >= 10 needs
-fcommon for its code) and linked with tools/kilombo/benchbot.c, a bot that
sends a message every kilotick and reads every message it hears.  The bots
stand on a square grid 34 mm apart (Kilombo's 70 mm radio range then reaches
12 neighbours inside the grid, 11.3 on average at 2,076 bots: the messages
the emulator's robots hear per round), and bot 0 times Kilombo's main loop.

measure(n) -> dict(bot_ticks_per_s, heard, steps) or None; why() says why
Kilombo is not there (one line, naming what to install).
"""
from __future__ import annotations

import glob
import json
import math
import os
import re
import shutil
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KB_DIR = os.path.join(ROOT, "build", "kilombo")
KB_URL = "https://github.com/JIC-CSB/kilombo"
BOT_SRC = os.path.join(ROOT, "tools", "kilombo", "benchbot.c")
SPACING_MM = 34.0          # grid step: 12 neighbours within 70 mm
TIME_STEP = 0.0323         # a little over 1/31 s: one kilotick (or more) a step
HEADERS = ("kilolib.h", "message.h", "message_crc.h", "params.h", "skilobot.h")
WORK = 3e6                 # bot-ticks a run (about a second)

_why = None


def why() -> str | None:
    return _why


def _source() -> str | None:
    global _why
    src = os.environ.get("KILOMBO_SRC") or os.path.join(KB_DIR, "src")
    if os.path.isfile(os.path.join(src, "src", "runsim.c")):
        return src
    if os.environ.get("KILOMBO_SRC"):
        _why = f"KILOMBO_SRC={src} holds no Kilombo checkout"
        return None
    if shutil.which("git") is None:
        _why = "no Kilombo sources (set KILOMBO_SRC to a checkout of JIC-CSB/kilombo; git is not installed)"
        return None
    try:
        subprocess.run(["git", "clone", "-q", "--depth", "1", KB_URL, src], check=True,
                       capture_output=True, timeout=120)
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError):
        shutil.rmtree(src, ignore_errors=True)
        _why = (f"no Kilombo sources: cloning {KB_URL} failed (set KILOMBO_SRC to a checkout "
                "of JIC-CSB/kilombo)")
        return None
    return src


def _bot() -> str | None:
    """build/kilombo/benchbot, built if needed, or None (and _why)."""
    global _why
    exe = os.path.join(KB_DIR, "benchbot")
    if os.path.exists(exe) and os.path.getmtime(exe) >= os.path.getmtime(BOT_SRC):
        return exe
    for tool, pkg in (("cmake", "cmake"), ("cc", "build-essential")):
        if shutil.which(tool) is None:
            _why = f"{tool} is missing (install {pkg})"
            return None
    src = _source()
    if src is None:
        return None
    build = os.path.join(KB_DIR, "build")
    inc = os.path.join(KB_DIR, "include")
    steps = [["cmake", "-S", src, "-B", build, "-DCMAKE_C_FLAGS=-O2 -fcommon"],
             ["cmake", "--build", build, "--target", "headless"]]
    for cmd in steps:
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            missing = "jansson.h" in p.stdout + p.stderr
            _why = ("Kilombo needs libjansson-dev (install libjansson-dev)" if missing else
                    f"Kilombo did not build ({' '.join(cmd[:2])}: {(p.stderr or p.stdout).strip()[-120:]})")
            return None
    os.makedirs(os.path.join(inc, "kilombo"), exist_ok=True)
    shutil.copy(os.path.join(src, "src", "kilombo.h"), inc)
    for h in HEADERS:
        shutil.copy(os.path.join(src, "src", h), os.path.join(inc, "kilombo"))
    lib = glob.glob(os.path.join(build, "src", "libheadless.a"))
    p = subprocess.run(["cc", "-std=gnu99", "-O2", "-fcommon", "-I", inc, "-o", exe, BOT_SRC,
                        *lib, "-lm", "-ljansson"], capture_output=True, text=True)
    if p.returncode != 0:
        missing = "jansson" in p.stderr
        _why = ("Kilombo needs libjansson-dev (install libjansson-dev)" if missing else
                f"the bench bot did not build: {p.stderr.strip()[-120:]}")
        return None
    return exe


def available(build: bool = True) -> bool:
    global _why
    if not build and not os.path.exists(os.path.join(KB_DIR, "benchbot")):
        _why = "skipped in --quick (not built yet; `make bench` builds it)"
        return False
    return _bot() is not None


def measure(n: int, repeats: int = 2) -> dict | None:
    """Bot-ticks per second of n bots (the best of `repeats` runs)."""
    exe = _bot()
    if exe is None:
        return None
    side = math.ceil(math.sqrt(n))
    steps = max(10, min(3000, int(WORK / n))) + 16  # the bot times from the 17th step
    best = None
    with tempfile.TemporaryDirectory(prefix="tripatrol-kilombo-") as tmp:
        bots = [{"ID": i, "x_position": SPACING_MM * (i % side), "y_position": SPACING_MM * (i // side),
                 "direction": 0.0, "state": {}} for i in range(n)]
        with open(os.path.join(tmp, "bots.json"), "w") as f:
            json.dump({"bot_states": bots, "ticks": 0}, f)
        with open(os.path.join(tmp, "bench.json"), "w") as f:
            json.dump({"botName": "bench", "randSeed": 1, "nBots": n, "timeStep": TIME_STEP,
                       "simulationTime": (steps + 0.5) * TIME_STEP, "commsRadius": 70, "GUI": 0,
                       "useGrid": 1}, f)
        for _ in range(repeats):
            p = subprocess.run([exe, "-p", "bench.json", "-b", "bots.json"], cwd=tmp,
                               capture_output=True, text=True, timeout=600)
            m = re.search(r"kilombo-bench: loops (\d+) seconds ([\d.]+) heard (\d+)", p.stdout)
            if p.returncode != 0 or m is None:
                global _why
                _why = f"Kilombo failed at {n} bots (exit {p.returncode})"
                return None
            loops, secs, heard = int(m.group(1)), float(m.group(2)), int(m.group(3))
            # heard: in the loops' messaging phases, all but the last one's
            rate = (loops - 1) * n / secs
            if best is None or rate > best["bot_ticks_per_s"]:
                best = dict(bot_ticks_per_s=rate, heard=heard / ((loops - 1) * n), steps=loops)
    return best
