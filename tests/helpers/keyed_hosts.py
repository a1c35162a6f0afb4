"""Starting the host programs that take the lab key (build/boot/swarm-host,
tpboot-host) from a test: the key's bytes on their standard input
(--key-stdin), never in their arguments, where `ps` would show them."""
from __future__ import annotations

import os
import subprocess

from . import ROOT

SWARM_HOST = os.path.join(ROOT, "build", "boot", "swarm-host")


def key_pipe(key: bytes) -> int:
    """The read end of a pipe holding `key` and then its end (a key fits a
    pipe's buffer); the caller's Popen takes it as stdin, then closes it."""
    r, w = os.pipe()
    os.write(w, key)
    os.close(w)
    return r


def popen_with_key(argv: list, key: bytes, **popen) -> subprocess.Popen:
    fd = key_pipe(key)
    try:
        return subprocess.Popen(argv, stdin=fd, **popen)
    finally:
        os.close(fd)


def start(image_path, key: bytes, *args: str, **popen) -> subprocess.Popen:
    """swarm-host --image IMAGE --key-stdin ARGS...; stdout a text pipe
    unless `popen` says otherwise."""
    popen.setdefault("stdout", subprocess.PIPE)
    popen.setdefault("text", True)
    return popen_with_key([SWARM_HOST, "--image", str(image_path), "--key-stdin", *args], key, **popen)
