"""Starting the host programs whose loaders hold public keys (build/boot/
swarm-host, tpboot-host) from a test: the keys' raw bytes, 32 each, on
their standard input (--pubkeys-stdin), as whoever starts them gives them
(they read no key file: key files have one reader, the host's)."""
from __future__ import annotations

import os
import subprocess

from . import ROOT

SWARM_HOST = os.path.join(ROOT, "build", "boot", "swarm-host")


def key_pipe(data: bytes) -> int:
    """The read end of a pipe holding `data` and then its end (keys fit a
    pipe's buffer); the caller's Popen takes it as stdin, then closes it."""
    r, w = os.pipe()
    os.write(w, data)
    os.close(w)
    return r


def popen_with_keys(argv: list, pubkeys: list, **popen) -> subprocess.Popen:
    fd = key_pipe(b"".join(pubkeys))
    try:
        return subprocess.Popen(argv, stdin=fd, **popen)
    finally:
        os.close(fd)


def start(image_path, pubkeys: list, *args: str, **popen) -> subprocess.Popen:
    """swarm-host --image IMAGE --pubkeys-stdin ARGS...; stdout a text pipe
    unless `popen` says otherwise."""
    popen.setdefault("stdout", subprocess.PIPE)
    popen.setdefault("text", True)
    return popen_with_keys([SWARM_HOST, "--image", str(image_path), "--pubkeys-stdin", *args], pubkeys,
                           **popen)
