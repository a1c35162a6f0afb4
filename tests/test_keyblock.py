"""The loader holds public keys only: tools/gen_key_c.py writes the key
block protocol/boot.json describes, the loaders' linker scripts put it,
the exported table and the key pages where the maps say, the robot image
for the loader holds neither a key nor a verifier of its own (it calls the
loader's table), and no private key is anywhere in what the build writes:
every .elf, .bin and .hex is scanned for the private key's bytes, with the
loaders built holding its public key."""
import fcntl
import hashlib
import json
import os
import re
import subprocess
import sys

import pytest

from helpers.build_needs import LOCK, ROOT, firmware_images, make, needs_toolchain

with open(os.path.join(ROOT, "protocol", "boot.json"), encoding="utf-8") as f:
    BOOT = json.load(f)
KB = BOOT["key_block"]
OFF = {f["name"]: f["offset"] for f in KB["fields"]}
API = BOOT["bootapi"]
SEED = bytes(range(0x40, 0x60))  # a test's private key (anyone may read it)


def pub_of(seed: bytes) -> bytes:
    from tripatrol.image import sign
    return sign.public_of(seed)


def pub_file(tmp_path, seed: bytes = SEED, name: str = "lab.key.pub") -> str:
    from tripatrol.image import keyfile
    p = tmp_path / name
    p.write_bytes(keyfile.public_text(pub_of(seed)))
    return str(p)


def generated(tmp_path, *files) -> bytes:
    """The bytes of the block in the C that gen_key_c.py writes."""
    out = tmp_path / "key.c"
    args = [sys.executable, os.path.join(ROOT, "tools", "gen_key_c.py"), str(out)]
    if files:
        args.append(",".join(files))
    r = subprocess.run(args, capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    text = out.read_text()
    assert '__attribute__((section(".tp_key")' in text
    body = text[text.index("{") + 1:text.rindex("}")]
    return bytes(int(x, 16) for x in re.findall(r"0x([0-9a-f]{2})", body))


def test_the_block_is_the_described_one(tmp_path):
    a, b = pub_file(tmp_path), pub_file(tmp_path, bytes(32), "b.pub")
    blk = generated(tmp_path, a, b)
    assert len(blk) == KB["size"] == 144 and KB["keys_max"] == 4
    assert blk[OFF["magic"]:OFF["magic"] + 4] == int(KB["magic"], 16).to_bytes(4, "little") == b"TPKY"
    assert int.from_bytes(blk[OFF["count"]:OFF["count"] + 4], "little") == 2
    assert int.from_bytes(blk[OFF["seq"]:OFF["seq"] + 4], "little") == 0
    assert blk[OFF["keys"]:OFF["keys"] + 64] == pub_of(SEED) + pub_of(bytes(32))
    assert blk[OFF["keys"] + 64:] == bytes(KB["size"] - OFF["keys"] - 64)
    none = generated(tmp_path)
    assert none[:4] == b"TPKY" and none[4:] == bytes(KB["size"] - 4)  # count 0: no key


def _elf(path: str) -> dict:
    from elftools.elf.elffile import ELFFile
    with open(path, "rb") as f:
        elf = ELFFile(f)
        tab = elf.get_section_by_name(".symtab")
        syms = {s.name: s["st_value"] for s in tab.iter_symbols()}
        sections = {s.name: (s["sh_addr"], s.data()) for s in elf.iter_sections()}
    return {"symbols": syms, "sections": sections}


@needs_toolchain("the boot loaders")
@pytest.mark.parametrize("name", ["tpboot-lm3s8962", "tpboot-qemu"])
def test_loaders_hold_it_where_the_map_says(name):
    make("tpboot-images")
    elf = _elf(os.path.join(ROOT, "build", "firmware", name, "tpboot.elf"))
    m = BOOT["maps"][name]
    at, api = int(m["key_block"], 16), int(m["bootapi"], 16)
    assert elf["symbols"]["tpboot_key_block"] == at and elf["symbols"]["tpboot_api"] == api
    addr, data = elf["sections"][".tp_key"]
    assert addr == at and len(data) == KB["size"] and data[:4] == b"TPKY"
    # the table: magic, version, size, then Thumb addresses of functions in the loader
    addr, data = elf["sections"][".tp_bootapi"]
    assert addr == api and len(data) == API["size"]
    words = [int.from_bytes(data[i:i + 4], "little") for i in range(0, len(data), 4)]
    assert words[:3] == [int(API["magic"], 16), API["version"], API["size"]]
    text_addr, text = elf["sections"][".text"]
    names = {v: k for k, v in elf["symbols"].items()}
    for f, w in zip(API["fields"][3:], words[3:]):
        assert w & 1 and text_addr <= (w & ~1) < text_addr + len(text), f["name"]
        assert names.get(w & ~1, names.get(w)) in (f"tp_{f['name']}", "tpboot_keys"), f["name"]
    # inside the loader's 16 KB, clear of its code; the key pages (LM3S8962 only) erased
    assert text_addr + len(text) <= at and at + KB["size"] <= api and api + API["size"] <= 0x3800
    pages = [int(p, 16) for p in m.get("key_pages", ())]
    if pages:
        addr, data = elf["sections"][".tp_keypages"]
        assert addr == pages[0] == 0x3800 and pages[1] == 0x3C00 and data == b"\xff" * 0x800
    else:
        assert ".tp_keypages" not in elf["sections"]


@needs_toolchain("the robot images")
def test_the_robot_image_holds_no_key_and_no_verifier():
    elf = _elf(os.path.join(firmware_images(), "lm3s8962-tpboot", "tripatrol.elf"))
    assert ".tp_key" not in elf["sections"] and ".tp_bootapi" not in elf["sections"]
    syms = elf["symbols"]
    assert not [s for s in syms if "key_block" in s or s.startswith("tpboot_")]
    # no verifier, no hash, no HMAC of its own: the loader's, through its table
    assert not [s for s in syms if s.startswith(("tp_ed25519", "tp_sha256", "tp_sha512", "tp_hmac"))]
    assert "tp_bootapi_at" in syms and "tp_reflash_offer_hear" in syms


# ---- no private key in anything built -------------------------------------------------------------

def secrets_of(seed: bytes) -> dict:
    """What of a private key a build might leak: the seed itself, and the
    two halves of SHA-512(seed), the clamped scalar and the nonce prefix
    (RFC 8032 5.1.5)."""
    h = hashlib.sha512(seed).digest()
    a = bytearray(h[:32])
    a[0] &= 248
    a[31] &= 127
    a[31] |= 64
    return {"seed": seed, "scalar": bytes(a), "prefix": h[32:]}


def built_files(root: str) -> list:
    """Every .elf, .bin and .hex under root."""
    out = []
    for d, _dirs, names in os.walk(root):
        out += [os.path.join(d, n) for n in names if n.endswith((".elf", ".bin", ".hex"))]
    return sorted(out)


def contents(path: str) -> bytes:
    """The bytes a file puts into flash: an Intel HEX file's data, decoded;
    anything else as it is."""
    if path.endswith(".hex"):
        from intelhex import IntelHex
        ih = IntelHex(path)
        return ih.tobinstr() if ih.minaddr() is not None else b""
    with open(path, "rb") as f:
        return f.read()


def leaks(path: str, needles: dict) -> list:
    data = contents(path)
    return [name for name, n in needles.items() if n in data]


@needs_toolchain("the robot images and the boot loaders")
def test_no_build_output_holds_the_private_key(tmp_path):
    """The loaders built with TPBOOT_PUBKEYS holding the public key of
    SEED, then the robot images: no .elf, .bin or .hex anywhere under
    build/ holds the seed, the scalar or the nonce prefix; the public key
    is found in the loaders (so the scan does see key material), and a file
    with the seed planted in it is caught."""
    pub = pub_file(tmp_path)
    # into a build directory of its own: the other tests' QEMU loaders keep
    # reading build/firmware, where a keyed loader would refuse their images
    out = tmp_path / "build" / "firmware"
    os.makedirs(os.path.dirname(LOCK), exist_ok=True)
    with open(LOCK, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # no other test's make meanwhile
        r = subprocess.run(["make", "-s", "-j2", "tpboot-images", "firmware-images", f"TPBOOT_PUBKEYS={pub}",
                            f"TPB_OUT={out}", f"BOARD_OUT={out}"], cwd=ROOT, capture_output=True, text=True,
                           timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    copies = tmp_path / "build"
    key_c = out / "tpboot-lm3s8962" / "key.c"
    scanned = built_files(str(copies))
    assert len(scanned) >= 10 and any(p.endswith("tpboot.bin") for p in scanned)
    found = {p: leaks(p, secrets_of(SEED)) for p in scanned}
    assert not {p: v for p, v in found.items() if v}
    loaders = [p for p in scanned if os.path.basename(p).startswith("tpboot.")]
    assert len(loaders) >= 4 and all(leaks(p, {"pub": pub_of(SEED)}) == ["pub"] for p in loaders)
    text = key_c.read_text()
    body = bytes(int(x, 16) for x in re.findall(r"0x([0-9a-f]{2})", text[text.index("{"):]))
    assert pub_of(SEED) in body and not [n for n in secrets_of(SEED).values() if n in body]
    # the scan can fail: the seed planted in a copy of an image, raw and as Intel HEX
    planted = tmp_path / "planted.bin"
    planted.write_bytes(contents(loaders[0]) + SEED)
    assert leaks(str(planted), secrets_of(SEED)) == ["seed"]
    from intelhex import IntelHex
    ih = IntelHex()
    ih.frombytes(b"\x00" * 100 + secrets_of(SEED)["scalar"], offset=0x4000)
    ih.write_hex_file(str(tmp_path / "planted.hex"))
    assert leaks(str(tmp_path / "planted.hex"), secrets_of(SEED)) == ["scalar"]
