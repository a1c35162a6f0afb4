"""The names the C gives its codes, read through cffi.

The protocol's enums have name tables generated with their values
(tools/gen_protocol.py: ``tp_drop_name``, ``tp_reply_status_name``, ...);
the C modules' own reasons have hand-written ones beside their enums
(``tp_ignore_name``, ``tp_frame_drop_name``, ``tp_can_drop_name``), and each
module's errors one ``tp_<module>_strerror``.  Python takes its names and
its words for an error code from there and never restates them.
"""
from __future__ import annotations

from typing import Callable

from ._core import ffi


def names(name_of: Callable, count: int) -> tuple[str, ...]:
    """(name of 0, name of 1, ...) for the codes 0..count-1 of a C name
    table; a code the table does not name is a build error."""
    out = []
    for code in range(int(count)):
        p = name_of(code)
        if p == ffi.NULL:
            raise RuntimeError(f"the C names no code {code} ({name_of.__name__})")
        out.append(ffi.string(p).decode())
    return tuple(out)


def strerror(words_of: Callable, rc: int) -> str:
    """A C module's error code in its words (``tp_<module>_strerror``), or
    "code N" for a code it does not know."""
    p = words_of(int(rc))
    return ffi.string(p).decode() if p != ffi.NULL else f"code {int(rc)}"
