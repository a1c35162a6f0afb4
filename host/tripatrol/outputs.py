"""Writing the files a command makes, without losing one it was not told
to replace.

Every command that writes a file refuses one that exists unless given
``--force`` (``check``, called before any work, so a long run is not
wasted on a name that is taken), and then writes it:

- ``write``: all at once, atomically: the bytes go to a new file beside
  the target (opened O_EXCL | O_NOFOLLOW), which is then renamed over it.
  A reader never sees half a file, a killed write leaves the old file, and
  a symbolic link at the target is replaced itself, never followed to
  overwrite what it points at.  Without ``force`` the rename is a hard
  link, which fails if the name was taken meanwhile.
- ``open_stream``: for a file written as it goes (a capture, which must
  keep what it has when killed; an export): created O_EXCL | O_NOFOLLOW,
  after removing the old file (or link) when ``force``.
- ``save_figure``: a matplotlib figure rendered in memory, then ``write``.
"""
from __future__ import annotations

import io
import os
import secrets
from typing import Optional

from .errors import TripatrolError

_NEW = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)


class OutputExists(TripatrolError):
    """An output file that exists, and no --force."""


def _why(e: OSError) -> str:
    return e.strerror or str(e)


def check(path, force: bool = False, what: str = "") -> None:
    """Refuse `path` as an output unless it is free (or `force`): it must
    not be a directory, its directory must exist, and it must not exist
    unless `force` (a dangling symbolic link counts as existing)."""
    path = os.fspath(path)
    label = f"{what} {path}" if what else path
    if os.path.isdir(path) and not os.path.islink(path):
        raise TripatrolError(f"{label}: is a directory; give a file name")
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise TripatrolError(f"cannot write {label}: no such directory {parent}")
    if os.path.lexists(path) and not force:
        raise OutputExists(f"{label} exists: refusing to overwrite it (give --force to replace it)")


def write(path, data: bytes, *, force: bool = True, mode: int = 0o644) -> None:
    """`data` as the whole of `path`, atomically (see the module docstring)."""
    path = os.fspath(path)
    check(path, force)
    parent = os.path.dirname(os.path.abspath(path))
    tmp = os.path.join(parent, f".{os.path.basename(path)}.{secrets.token_hex(6)}.tmp")
    try:
        fd = os.open(tmp, _NEW, mode)
    except OSError as e:
        raise TripatrolError(f"cannot write {path}: {_why(e)}") from None
    try:
        try:
            os.fchmod(fd, mode)  # whatever the umask left
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            os.fsync(fd)
        finally:
            os.close(fd)
        if force:
            os.replace(tmp, path)  # a link at `path` is replaced, not followed
        else:
            try:
                os.link(tmp, path)  # fails if the name was taken since check()
            except FileExistsError:
                raise OutputExists(f"{path} exists: refusing to overwrite it "
                                   "(give --force to replace it)") from None
            except OSError:  # no hard links here (some file systems): a rename, checked first
                if os.path.lexists(path):
                    raise OutputExists(f"{path} exists: refusing to overwrite it "
                                       "(give --force to replace it)") from None
                os.rename(tmp, path)
    except OSError as e:
        raise TripatrolError(f"cannot write {path}: {_why(e)}") from None
    finally:
        if os.path.lexists(tmp):
            os.unlink(tmp)


def open_stream(path, *, force: bool = False, binary: bool = True, mode: int = 0o644):
    """`path` opened for writing as it goes, a new file (see the module
    docstring); a file object."""
    path = os.fspath(path)
    check(path, force)
    try:
        if force and os.path.lexists(path):
            os.unlink(path)
        fd = os.open(path, _NEW, mode)
    except FileExistsError:
        raise OutputExists(f"{path} exists: refusing to overwrite it (give --force to replace it)") from None
    except OSError as e:
        raise TripatrolError(f"cannot write {path}: {_why(e)}") from None
    return os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8", newline="")


def save_figure(fig, path, *, force: bool = True, fmt: Optional[str] = None, **kw) -> None:
    """A matplotlib figure written to `path` (its format from the extension)."""
    buf = io.BytesIO()
    fmt = fmt or os.path.splitext(os.fspath(path))[1].lstrip(".").lower() or "png"
    fig.savefig(buf, format=fmt, **kw)
    write(path, buf.getvalue(), force=force)

