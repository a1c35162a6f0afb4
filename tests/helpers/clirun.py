"""Running the `tripatrol` command line from a test, in a process of its
own (cli) or in this one (run_main), and the check every bad input must
pass: exit status 2, one line on stderr, no traceback."""
import subprocess
import sys
from typing import NamedTuple

from tripatrol.cli import main

from . import ROOT


class Ran(NamedTuple):
    """What `tripatrol ARGV` did in this process."""
    code: int
    out: str
    err: str


def run_main(argv, capsys=None) -> Ran:
    """`tripatrol ARGV` in this process (tripatrol.cli.main): its exit
    status, argparse's own exit (a bad option) counted as its code, and,
    given pytest's capsys, what it printed (read, so the next call starts
    afresh)."""
    try:
        code = main(list(argv))
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr() if capsys is not None else ("", "")
    return Ran(code, out, err)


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
