"""Every enum of error codes in the C (negative values, 0 for success; not
the verdicts that mix refusals with positive outcomes, e.g. TP_RF_ANN_*)
has one tp_<module>_strerror beside it: "ok" for 0, words of its own for each
code, NULL for a code it does not know.  The codes are read from the
headers' enums, so a code added without its words fails here."""
import glob
import os
import re

import pytest

from helpers import ROOT
from tripatrol._core import ffi, lib
from tripatrol.cnames import strerror

#: the headers the C of the robots and of the host declares its codes in
HEADERS = sorted(glob.glob(os.path.join(ROOT, "firmware", "**", "*.h"), recursive=True)
                 + glob.glob(os.path.join(ROOT, "host", "csrc", "*.h")))
#: enums of negative codes that have no words, and why
WORDLESS = {
    "TP_BOOTMAP_EUNKNOWN": "one code: its caller names the map it did not find",
    "TP_LM3S_FLASH_EREFUSED": "a driver's codes for tp_flash_ops, which staging turns into TP_STAGE_EFLASH",
}

_ENUM = re.compile(r"enum\s*\w*\s*\{([^}]*)\}", re.S)
_MEMBER = re.compile(r"\b(TP_[A-Z0-9_]+)\s*=\s*(-?\d+)")


def _error_enums():
    """(header, [(name, value), ...]) of each enum of error codes: a
    negative member, none positive."""
    out = []
    for h in HEADERS:
        text = open(h).read()
        for m in _ENUM.finditer(text):
            members = [(n, int(v)) for n, v in _MEMBER.findall(m.group(1))]
            if any(v < 0 for _, v in members) and not any(v > 0 for _, v in members):
                out.append((os.path.relpath(h, ROOT), members))
    return out


ENUMS = _error_enums()


def _words_of(header: str):
    """The strerror the header declares (its name), or None."""
    m = re.search(r"const char \*(tp_\w+_strerror)\(int rc\);", open(os.path.join(ROOT, header)).read())
    return m.group(1) if m else None


def test_the_enums_are_found():
    names = {n for _, members in ENUMS for n, _ in members}
    for n in ("TP_LOG_EFIELD", "TP_NODE_EROLE", "TP_SNAP_ERANGE", "TP_TETHER_ERANGE", "TP_KERNEL_EBADARG",
              "TP_WORLD_EEXT", "TP_STAGE_EVERIFY"):
        assert n in names
    assert set(WORDLESS) <= names  # an allowance for a code that went goes too


@pytest.mark.parametrize("header,members", ENUMS, ids=[h for h, _ in ENUMS])
def test_each_enum_of_errors_has_its_strerror(header, members):
    wordless = [n for n, _ in members if n in WORDLESS]
    if wordless:
        return
    assert _words_of(header), f"{header}: an enum of error codes without a tp_<module>_strerror"


@pytest.mark.parametrize("header,members",
                         [(h, m) for h, m in ENUMS if _words_of(h) and hasattr(lib, _words_of(h))],
                         ids=[h for h, _ in ENUMS if _words_of(h) and hasattr(lib, _words_of(h))])
def test_each_code_in_its_own_words(header, members):
    fn = getattr(lib, _words_of(header))
    codes = [int(getattr(lib, n)) for n, _ in members]   # the values the C compiled
    assert [c for _, c in members] == codes
    words = [ffi.string(fn(c)).decode() if fn(c) != ffi.NULL else None for c in codes]
    assert None not in words and "" not in words, dict(zip(codes, words))
    assert len(set(words)) == len(words)
    if 0 in codes:
        assert words[codes.index(0)] == "ok"
    for unknown in (min(codes) - 1, max(codes) + 1):
        assert fn(unknown) == ffi.NULL
        assert strerror(fn, unknown) == f"code {unknown}"


def test_the_host_reaches_the_ones_it_reports():
    for name in ("tp_log_strerror", "tp_snap_strerror", "tp_tether_strerror", "tp_node_strerror",
                 "tp_kernel_strerror", "tp_world_strerror"):
        assert hasattr(lib, name)
