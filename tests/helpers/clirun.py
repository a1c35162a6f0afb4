"""Running the `tripatrol` command line from a test, and the check every
bad input must pass: exit status 2, one line on stderr, no traceback."""
import subprocess
import sys

from . import ROOT


def cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "tripatrol", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def one_line_error(r, *words, status=2):
    """r failed as bad input must: status 2 (or the failure's own status),
    one stderr line naming `words`."""
    assert r.returncode == status, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith("tripatrol"), r.stderr
    for w in words:
        assert w in r.stderr, (w, r.stderr)
    return r.stderr
