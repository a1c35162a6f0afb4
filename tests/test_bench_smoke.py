"""`make bench` must keep working; this runs its quick mode (no timing asserted)."""
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_bench_quick_prints_ratios():
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "bench.py"), "--quick"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "kernel/reference ratio" in out
    # one row per graph x robots x policy
    rows = [l for l in out.splitlines() if l.strip().split()[:1] in (["200"], ["20000"])]
    assert len(rows) == 2 * 2 * 6
    assert "emulator: cost per robot-round at most" in out
    assert "flash: a 32 KB image at 230400 baud takes at most" in out
    assert "reflash: at 30 % loss with 100 robots:" in out
    assert "ronebl: at 30 % loss with 16 robots:" in out
    assert "cells/s on local:2 against" in out and "overhead" in out
