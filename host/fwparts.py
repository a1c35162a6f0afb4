"""The firmware parts list (mk/parts.mk), read for the Python build.

mk/parts.mk is a make fragment of plain `NAME := words` lines; this reads
those and nothing else (a line it does not understand is an error, so the
file cannot drift into make syntax this reader would get wrong).  Used by
build_core.py and setup.py; ROOT is a directory laid out as the repository.
"""
import os
import re

PARTS_MK = os.path.join("mk", "parts.mk")
_LINE = re.compile(r"([A-Z_][A-Z0-9_]*)\s*:=\s*(.*)")


def read(root: str) -> dict:
    """{NAME: [word, ...]} of ROOT/mk/parts.mk."""
    path = os.path.join(root, PARTS_MK)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise SystemExit(f"tripatrol build: cannot read the parts list {path}: {e.strerror}") from None
    out = {}
    for line in text.replace("\\\n", " ").splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        m = _LINE.fullmatch(line)
        if m is None or "$" in line:
            raise SystemExit(f"tripatrol build: {path}: not a `NAME := words` line: {line[:60]}")
        out[m.group(1)] = m.group(2).split()
    return out
