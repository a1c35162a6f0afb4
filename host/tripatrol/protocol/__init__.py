"""The protocol description (protocol/*.json) and what Python makes of it.

``get()`` loads protocol/records.json once: the construct Structs that
decode and encode log records and host commands are built from it here, at
import time, so Python follows the description by construction.  The C side
is checked against the same file by tests (tests/helpers/protocol_check.py).

The description is protocol/*.json of the repository.  An installed package
carries a copy made at build time (tripatrol/protocol/data, see setup.py);
an editable install reads the repository's files (``protocol_dir()``).

    from tripatrol import protocol
    p = protocol.get()
    d = p.decode(record_bytes)        # never raises: d.error says what is wrong
    d.name, d.robot, d.round, d.seq, d.values
    p.encode("ping", {"robot": 4, "token": 9})
    p.hash, p.version                 # what HELLO records carry
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from importlib import resources
from typing import Any, Optional

import construct as cs

from . import build, canon
from .schema import Description, Message, ProtocolError, parse

__all__ = ["Protocol", "Decoded", "ProtocolError", "get", "load", "protocol_dir"]

# realpath: a link tree of the package (setuptools' strict editable mode)
# still finds the repository it links to
_HERE = os.path.dirname(os.path.realpath(__file__))
# the copy an installed package carries (written by setup.py's build_py)
_PACKAGE_DATA = "data"
# protocol/ of the repository, for an editable install (host/tripatrol/protocol/../../../protocol)
_SOURCE_TREE = os.path.normpath(os.path.join(_HERE, "..", "..", "..", "protocol"))


def _package_data_dir() -> Optional[str]:
    d = resources.files(__name__) / _PACKAGE_DATA
    # a package with a compiled extension is never imported from a zip: the
    # resource is a directory of the file system
    if isinstance(d, os.PathLike) and d.is_dir():
        return os.fspath(d)
    return None


def protocol_dir() -> str:
    """The directory the protocol description is read from:
    TRIPATROL_PROTOCOL_DIR if set, else the copy in the installed package,
    else protocol/ of the repository (an editable install)."""
    env = os.environ.get("TRIPATROL_PROTOCOL_DIR")
    if env:
        return env
    return _package_data_dir() or _SOURCE_TREE


@dataclass
class Decoded:
    """One record (or command) as decoded.  ``error`` is None when it is
    well formed; else ``unknown_type`` (kept raw: a type this host does not
    know), ``short``, ``long`` or ``field`` (a value breaks a rule)."""
    code: int
    name: Optional[str]
    raw: bytes
    header: dict = field(default_factory=dict)
    values: dict = field(default_factory=dict)
    error: Optional[str] = None
    detail: str = ""

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def robot(self) -> Optional[int]:
        return self.header.get("robot")

    @property
    def round(self) -> Optional[int]:
        return self.header.get("round")

    @property
    def seq(self) -> Optional[int]:
        return self.header.get("seq")


def _error_kind(e: Exception) -> str:
    if isinstance(e, cs.TerminatedError):
        return "long"
    if isinstance(e, cs.StreamError):
        return "short"
    return "field"


class Protocol:
    """The records description with its Structs.  ``docs`` maps file names
    to parsed JSON (every protocol/*.json: all of them enter the hash)."""

    def __init__(self, docs: dict, source: str = "protocol/", name: str = "records.json"):
        if name not in docs:
            raise ProtocolError(f"{source}: no {name}")
        self.docs = docs
        self.file = name
        self.desc: Description = parse(docs[name], f"{source}{name}")
        self.version = self.desc.version
        self.hash = canon.protocol_hash(docs)
        self.messages = self.desc.messages
        self._by_code = {(m.channel, m.code): m for m in self.messages}
        # the header of each channel (for messages of codes this host does not know)
        self._channel_header: dict[str, str] = {}
        for m in self.messages:
            self._channel_header.setdefault(m.channel, m.header)
        self._by_name = {m.name: m for m in self.messages}
        self.structs = {m.name: build.message_struct(self.desc, m) for m in self.messages}
        self.headers = {h: build.header_struct(self.desc, h) for h in self.desc.headers}
        self.header_len = {h: g.size for h, g in self.desc.headers.items()}

    # ---- lookup -----------------------------------------------------------
    def message(self, key) -> Message:
        """A message by name or by (log) type code."""
        if isinstance(key, str):
            m = self._by_name.get(key)
        else:
            m = self._by_code.get(("log", key)) or \
                next((v for (_, code), v in self._by_code.items() if code == key), None)
        if m is None:
            raise ProtocolError(f"no message {key!r} in the protocol")
        return m

    def names(self, channel: str = "log") -> list[str]:
        return [m.name for m in self.messages if m.channel == channel]

    def code_name(self, code: int, channel: str = "log") -> Optional[str]:
        m = self._by_code.get((channel, code))
        return m.name if m else None

    # ---- decoding and encoding -----------------------------------------------
    def decode(self, raw: bytes, channel: str = "log") -> Decoded:
        raw = bytes(raw)
        header_name = self._channel_header.get(channel) or next(iter(self.desc.headers))
        if not raw:
            return Decoded(code=-1, name=None, raw=raw, error="short", detail="empty record")
        code = raw[0]
        m = self._by_code.get((channel, code))
        if m is None:
            d = Decoded(code=code, name=None, raw=raw, error="unknown_type",
                        detail=f"type {code} is not in this host's protocol")
            if len(raw) >= self.header_len[header_name]:
                d.header = build.plain(self.headers[header_name].parse(raw))
            return d
        try:
            obj = build.plain(self.structs[m.name].parse(raw))
        except cs.ConstructError as e:
            d = Decoded(code=code, name=m.name, raw=raw, error=_error_kind(e),
                        detail=str(e).splitlines()[0] if str(e) else type(e).__name__)
            if len(raw) >= self.header_len[m.header]:
                try:
                    d.header = build.plain(self.headers[m.header].parse(raw))
                except cs.ConstructError:
                    pass
            return d
        hnames = [f.name for f in self.desc.headers[m.header].fields]
        return Decoded(code=code, name=m.name, raw=raw,
                       header={k: obj[k] for k in hnames},
                       values={k: v for k, v in obj.items() if k not in hnames})

    def encode(self, name: str, values: dict[str, Any]) -> bytes:
        """Build a message from its values (``type`` may be left out)."""
        m = self.message(name)
        v = dict(values)
        v.setdefault("type", m.code)
        # bit fields may be given nested ({"flags": {"role": ...}}) or flat
        # ({"role": ...}, as the C structs have them)
        for f in self.desc.headers[m.header].fields + m.fields:
            if f.type == "bits" and f.name not in v:
                v[f.name] = {b.name: v.pop(b.name, 0) for b in f.bits}
        try:
            return self.structs[m.name].build(v)
        except (cs.ConstructError, KeyError, TypeError, ValueError) as e:
            raise ProtocolError(f"cannot encode {name}: {e}") from None

    # ---- JSON schemas of decoded values --------------------------------------
    def json_schema(self, name: str) -> dict:
        m = self.message(name)
        props = {"robot": {"type": "integer"}, "round": {"type": "integer"},
                 "round16": {"type": "integer"}, "seq": {"type": "integer"},
                 "type": {"type": "string"}}
        props.update(build._json_group(build.Group(m.name, m.fields), self.desc.enums)["properties"])
        return {"title": f"tripatrol.{m.name}", "type": "object", "properties": props}

    def canonical(self) -> str:
        return canon.canonical_text(self.docs)

    def records_json(self) -> bytes:
        """This description as stored (records.json is embedded in log files)."""
        return json.dumps(self.docs[self.file], sort_keys=True).encode("utf-8")


def load(directory: Optional[str] = None, docs: Optional[dict] = None,
         name: str = "records.json") -> Protocol:
    """Load protocol/*.json (or already parsed ``docs``) and build the
    structs of the description ``name`` (records.json; messages.json or any
    other file of schema tripatrol-protocol/1 works the same way).  The hash
    covers every file."""
    if docs is None:
        directory = directory or protocol_dir()
        if not os.path.isdir(directory):
            raise ProtocolError(f"protocol description not found: {directory} (an installed "
                                "package carries it in tripatrol/protocol/data; or set "
                                "TRIPATROL_PROTOCOL_DIR)")
        try:
            docs = canon.load_docs(directory)
        except (OSError, ValueError) as e:
            raise ProtocolError(f"cannot read the protocol description in {directory}: {e}") from None
        return Protocol(docs, source=directory.rstrip("/") + "/", name=name)
    return Protocol(docs, name=name)


_CACHE: dict[str, Protocol] = {}


def get(name: str = "records.json") -> Protocol:
    """A description of this source tree (records.json by default), loaded once."""
    if name not in _CACHE:
        _CACHE[name] = load(name=name)
    return _CACHE[name]
