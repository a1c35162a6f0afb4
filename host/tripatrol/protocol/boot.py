"""protocol/boot.json as Python objects: the flashing description.

The host never restates a constant of the boot protocols, the identity
block, the trailer or the flash maps: everything comes from boot.json,
read from the same directory as the rest of the description
(``protocol_dir()``).  Numbers written as strings there are hexadecimal;
here they are ints.

    from tripatrol.protocol import boot
    b = boot.get()
    b.xmodem.nak, b.sflash.command("download"), b.sflash.status_of(0x43).doc
    m = b.map("tpboot-lm3s8962"); m.run.base, m.image_max
    b.trailer.field("image_len").offset
"""
from __future__ import annotations

import json
import os
import re
import struct
from dataclasses import dataclass
from typing import Optional

from ..errors import TripatrolError
from . import protocol_dir

FILE = "boot.json"
SCHEMA = "tripatrol-boot/1"


class BootDescriptionError(TripatrolError):
    """protocol/boot.json is missing or breaks its own rules."""


def _hex(v) -> int:
    return int(v, 16) if isinstance(v, str) else int(v)


def _bytes(v) -> bytes:
    return bytes(_hex(x) for x in v)


@dataclass(frozen=True)
class Region:
    name: str
    base: int
    size: int

    @property
    def end(self) -> int:
        return self.base + self.size

    def contains(self, addr: int) -> bool:
        return self.base <= addr < self.end

    def overlaps(self, base: int, end: int) -> bool:
        return base < self.end and self.base < end

    def span(self) -> str:
        return f"0x{self.base:08X}..0x{self.end:08X}"


@dataclass(frozen=True)
class FlashMap:
    name: str
    code: int
    loader: str
    protocols: tuple
    trailer: bool
    page: int
    run: Region
    stage: Optional[Region]
    reserved: tuple
    ram: Region
    key_block: Optional[int] = None  # where the map's loader holds its own key block
    bootapi: Optional[int] = None    # where it exports its table
    key_pages: tuple = ()            # its two key pages (none: it takes no key update)

    @property
    def tpboot(self) -> bool:
        """The project's loader: a staging slot whose last page holds the seal marks."""
        return self.stage is not None

    @property
    def image_max(self) -> int:
        """The largest image a transfer may write (with its trailer, for a
        tpboot map: slot size - page)."""
        return self.run.size - self.page if self.tpboot else self.run.size


@dataclass(frozen=True)
class XmodemConsts:
    soh: int
    stx: int
    eot: int
    ack: int
    nak: int
    can: int
    pad: int
    block_small: int
    block_large: int
    start_nak_ms: int
    block_timeout_ms: int
    max_tries: int


@dataclass(frozen=True)
class Status:
    name: str
    code: int
    doc: str


@dataclass(frozen=True)
class SflashConsts:
    ack: bytes
    nak: bytes
    autobaud: bytes
    max_packet: int
    data_max: int
    data_default: int
    data_multiple: int
    reply_timeout_ms: int
    download_timeout_ms: int
    max_tries: int
    commands: dict   # name -> code
    status: dict     # name -> Status

    def command(self, name: str) -> int:
        return self.commands[name]

    def status_of(self, code: int) -> Optional[Status]:
        return next((s for s in self.status.values() if s.code == code), None)


_TYPE = re.compile(r"^(u8|u16|u32|char)(?:\[(\d+)\])?$")
_WIDTH = {"u8": 1, "u16": 2, "u32": 4, "char": 1}
_FMT = {"u8": "B", "u16": "H", "u32": "I"}


@dataclass(frozen=True)
class Field:
    name: str
    type: str
    offset: int
    size: int
    doc: str

    @property
    def fmt(self) -> str:
        """struct format (little-endian) of the field alone"""
        m = _TYPE.match(self.type)
        if m.group(2) is not None or m.group(1) == "char":
            return f"<{self.size}s"
        return "<" + _FMT[m.group(1)]

    def get(self, block: bytes, at: int = 0):
        return struct.unpack_from(self.fmt, block, at + self.offset)[0]

    def put(self, block: bytearray, value, at: int = 0) -> None:
        struct.pack_into(self.fmt, block, at + self.offset, value)


@dataclass(frozen=True)
class Layout:
    """A little-endian block of fixed size (the identity block, the trailer)."""
    magic: int
    size: int
    fields: tuple
    format: Optional[int] = None
    length_vector_offset: Optional[int] = None

    @property
    def magic_bytes(self) -> bytes:
        return struct.pack("<I", self.magic)

    def field(self, name: str) -> Field:
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(name)

    def unpack(self, block: bytes, at: int = 0) -> dict:
        return {f.name: f.get(block, at) for f in self.fields}


def _layout(d: dict, where: str) -> Layout:
    fields = []
    for f in d["fields"]:
        m = _TYPE.match(f["type"])
        if not m:
            raise BootDescriptionError(f"{where}: field {f['name']}: unknown type {f['type']!r}")
        size = _WIDTH[m.group(1)] * (int(m.group(2)) if m.group(2) else 1)
        fields.append(Field(f["name"], f["type"], int(f["offset"]), size, f.get("doc", "")))
    lay = Layout(magic=_hex(d["magic"]), size=int(d["size"]), fields=tuple(fields),
                 format=d.get("format"), length_vector_offset=d.get("length_vector_offset"))
    for f in fields:
        if f.offset + f.size > lay.size:
            raise BootDescriptionError(f"{where}: field {f.name} runs past the {lay.size}-byte block")
    return lay


def _region(d: dict, name: str) -> Region:
    return Region(d.get("name", name), _hex(d["base"]), _hex(d["size"]))


def _map(name: str, d: dict) -> FlashMap:
    return FlashMap(
        name=name, code=int(d["code"]), loader=d.get("loader", ""),
        protocols=tuple(d["protocols"]), trailer=bool(d["trailer"]), page=int(d["page"]),
        run=_region(d["run"], "the run slot"),
        stage=_region(d["stage"], "the staging slot") if "stage" in d else None,
        reserved=tuple(_region(r, r.get("name", "reserved")) for r in d.get("reserved", ())),
        ram=_region(d["ram"], "RAM"), key_block=_hex(d["key_block"]) if "key_block" in d else None,
        bootapi=_hex(d["bootapi"]) if "bootapi" in d else None,
        key_pages=tuple(_hex(v) for v in d.get("key_pages", ())))


@dataclass(frozen=True)
class SigLayout:
    """boot.json's "signature": the block after a signed image's trailer
    (Ed25519: its key id and signature of the image and trailer)."""
    magic: int
    size: int
    alg: str
    flag_signed: int
    flag_keys: int
    key_id_len: int
    pub_len: int
    sig_len: int
    layout: Layout


@dataclass(frozen=True)
class RoneblConsole:
    baud: int
    line_max: int
    commands: dict        # "bx" -> "xmodem", ...
    app_subnet_default: int
    banners: dict         # "xmodem" -> "Bootloader XMODEM mode", ...


@dataclass(frozen=True)
class RoneblXmodem:
    start_nak_ms: int
    max_errors: int
    page: int
    post_eot_ms: int


@dataclass(frozen=True)
class RoneblRadio:
    subnet_shift: int
    type_mask: int
    accept_min_type: int
    types: dict           # "program_time" -> 0x3E, ...
    query_crc_table: int
    segments: int
    segment_size: int
    packet_data: int
    crc_table_chunks: int
    crc32_poly: int
    crc32_init: int
    crc32_reflected: bool
    crc32_xorout: int
    program_time_repeats: int
    program_time_gap_ms: int
    crc_table_repeats: int
    crc_table_gap_ms: int
    transition_ms: int
    query_attempts: int
    segment_request_timeout: int
    reboot_repeats: int
    reboot_gap_ms: int
    subnet_default: int
    id_range_default: tuple
    id_default: int
    query_wait_polls: int
    query_wait_ms: int       # the stand-ins' estimate of that wait
    packet_air_us: int       # the stand-ins' estimate of one packet's time
    dot_bytes: int


@dataclass(frozen=True)
class Ronebl:
    """The r-one's own boot loader, as an application and a host meet it."""
    base: int
    state_page: int
    state_page_size: int
    state_word: int
    subnet_word: int
    qemu_state_page: int
    states: dict          # "xmodem" -> 0xFFFFFF05, ...
    console: RoneblConsole
    xmodem: RoneblXmodem
    radio: RoneblRadio
    lines: dict           # "querying" -> "Querying robot {}", ... (no line end)

    def state_name(self, word: int) -> Optional[str]:
        return next((k for k, v in self.states.items() if v == word), None)


def _ronebl(d: dict) -> Ronebl:
    c, x, r = d["console"], d["xmodem"], d["radio"]
    crc = r["crc32"]
    ints = ("subnet_shift", "query_crc_table", "segments", "segment_size", "packet_data", "crc_table_chunks",
            "program_time_repeats", "program_time_gap_ms", "crc_table_repeats", "crc_table_gap_ms",
            "transition_ms", "query_attempts", "segment_request_timeout", "reboot_repeats", "reboot_gap_ms",
            "subnet_default", "id_default", "query_wait_polls", "query_wait_ms", "packet_air_us",
            "dot_bytes")
    return Ronebl(
        **{k: _hex(d[k]) for k in ("base", "state_page", "state_word", "subnet_word", "qemu_state_page")},
        state_page_size=int(d["state_page_size"]),
        states={k: _hex(v) for k, v in d["states"].items()},
        console=RoneblConsole(int(c["baud"]), int(c["line_max"]), dict(c["commands"]),
                              int(c["app_subnet_default"]), dict(c["banners"])),
        xmodem=RoneblXmodem(**{k: int(x[k]) for k in ("start_nak_ms", "max_errors", "page", "post_eot_ms")}),
        radio=RoneblRadio(**{k: int(r[k]) for k in ints},
                          type_mask=_hex(r["type_mask"]), accept_min_type=_hex(r["accept_min_type"]),
                          types={k: _hex(v) for k, v in r["types"].items()},
                          crc32_poly=_hex(crc["poly"]), crc32_init=_hex(crc["init"]),
                          crc32_reflected=bool(crc["reflected"]), crc32_xorout=_hex(crc["xorout"]),
                          id_range_default=tuple(int(v) for v in r["id_range_default"])),
        lines={k: str(v) for k, v in d["lines"].items() if k != "doc"})


class Boot:
    """The whole of boot.json."""

    def __init__(self, doc: dict, source: str = FILE):
        if doc.get("schema") != SCHEMA:
            raise BootDescriptionError(f"{source}: schema is {doc.get('schema')!r}, not {SCHEMA!r}")
        try:
            self.version = int(doc["version"])
            x = doc["xmodem"]
            self.xmodem = XmodemConsts(
                **{k: _hex(x[k]) for k in ("soh", "stx", "eot", "ack", "nak", "can", "pad")},
                **{k: int(x[k]) for k in ("block_small", "block_large", "start_nak_ms",
                                          "block_timeout_ms", "max_tries")})
            s = doc["sflash"]
            self.sflash = SflashConsts(
                ack=_bytes(s["ack"]), nak=_bytes(s["nak"]), autobaud=_bytes(s["autobaud"]),
                **{k: int(s[k]) for k in ("max_packet", "data_max", "data_default", "data_multiple",
                                          "reply_timeout_ms", "download_timeout_ms", "max_tries")},
                commands={k: _hex(v) for k, v in s["commands"].items()},
                status={k: Status(k, _hex(v["code"]), v.get("doc", "")) for k, v in s["status"].items()})
            self.image_id = _layout(doc["image_id"], f"{source}: image_id")
            self.trailer = _layout(doc["trailer"], f"{source}: trailer")
            g = doc["signature"]
            lay = _layout(g, f"{source}: signature")
            self.signature = SigLayout(lay.magic, lay.size, str(g["alg"]), int(g["flag_signed"]),
                                       int(g["flag_keys"]), int(g["key_id_len"]), int(g["pub_len"]),
                                       int(g["sig_len"]), lay)
            #: the re-flash announcement's signature, after the signature block
            self.reflash_block = _layout(doc["reflash_block"], f"{source}: reflash_block")
            #: the public keys a loader trusts, and how many at most
            self.key_block = _layout(doc["key_block"], f"{source}: key_block")
            self.keys_max = int(doc["key_block"]["keys_max"])
            #: a key update's body
            self.key_update = _layout(doc["key_update"], f"{source}: key_update")
            self.seal_staged = _hex(doc["seal"]["staged"])
            self.seal_installed = _hex(doc["seal"]["installed"])
            self.ronebl = _ronebl(doc["ronebl"])
            #: a swarm re-flash robot's state code -> its name
            self.reflash_states = {int(v): k for k, v in doc["reflash"]["states"].items()}
            self.maps = {k: _map(k, v) for k, v in doc["maps"].items() if isinstance(v, dict)}
        except (KeyError, TypeError, ValueError) as e:
            raise BootDescriptionError(f"{source}: malformed ({type(e).__name__}: {e})") from None

    def map(self, name: str) -> FlashMap:
        if name not in self.maps:
            raise TripatrolError(f"no flash map {name!r} (the maps: {', '.join(self.maps)})")
        return self.maps[name]

    def map_by_code(self, code: int) -> Optional[FlashMap]:
        return next((m for m in self.maps.values() if m.code == code), None)

    def maps_at(self, base: int) -> list:
        """The maps whose run slot starts at `base`."""
        return [m for m in self.maps.values() if m.run.base == base]


def load(directory: Optional[str] = None) -> Boot:
    directory = directory or protocol_dir()
    path = os.path.join(directory, FILE)
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        raise BootDescriptionError(f"cannot read the flashing description {path}: {e}") from None
    return Boot(doc, source=path)


_CACHE: dict = {}


def get() -> Boot:
    """boot.json of this source tree (or package), loaded once."""
    key = os.environ.get("TRIPATROL_PROTOCOL_DIR") or ""
    if key not in _CACHE:
        _CACHE[key] = load()
    return _CACHE[key]
