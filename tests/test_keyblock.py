"""The lab key lives in the boot loader only: tools/gen_key_c.py writes the
key block protocol/boot.json describes, the loaders' linker scripts put it
at their map's key_block address (where a robot image that re-flashes over
the radio reads it), and the robot image itself holds no key, since a swarm
re-flash broadcasts that image to anyone listening."""
import json
import os
import re
import subprocess
import sys

import pytest

from helpers.build_needs import ROOT, firmware_images, make, needs_toolchain

with open(os.path.join(ROOT, "protocol", "boot.json"), encoding="utf-8") as f:
    BOOT = json.load(f)
KB = BOOT["key_block"]
OFF = {f["name"]: f["offset"] for f in KB["fields"]}
KEY = bytes(range(0x40, 0x60))  # 32 bytes


def generated(tmp_path, key) -> bytes:
    """The bytes of the block in the C that gen_key_c.py writes."""
    out = tmp_path / "key.c"
    args = [sys.executable, os.path.join(ROOT, "tools", "gen_key_c.py"), str(out)]
    if key is not None:
        (tmp_path / "lab.key").write_text(key.hex() + "\n")
        args.append(str(tmp_path / "lab.key"))
    r = subprocess.run(args, capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    text = out.read_text()
    assert '__attribute__((section(".tp_key")' in text
    body = text[text.index("{") + 1:text.rindex("}")]
    return bytes(int(x, 16) for x in re.findall(r"0x([0-9a-f]{2})", body))


def test_the_block_is_the_described_one(tmp_path):
    with_key = generated(tmp_path, KEY)
    assert len(with_key) == KB["size"]
    assert with_key[OFF["magic"]:OFF["magic"] + 4] == int(KB["magic"], 16).to_bytes(4, "little") == b"TPKY"
    assert int.from_bytes(with_key[OFF["key_len"]:OFF["key_len"] + 4], "little") == len(KEY)
    assert with_key[OFF["key"]:OFF["key"] + len(KEY)] == KEY
    assert with_key[OFF["key"] + len(KEY):] == bytes(KB["size"] - OFF["key"] - len(KEY))
    none = generated(tmp_path, None)
    assert none[:4] == b"TPKY" and none[4:] == bytes(KB["size"] - 4)  # key_len 0: no key


def _elf_symbols(path: str) -> dict:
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
    elf = _elf_symbols(os.path.join(ROOT, "build", "firmware", name, "tpboot.elf"))
    at = int(BOOT["maps"][name]["key_block"], 16)
    assert elf["symbols"]["tpboot_key_block"] == at
    addr, data = elf["sections"][".tp_key"]
    assert addr == at and len(data) == KB["size"] and data[:4] == b"TPKY"
    # inside the loader's 16 KB, clear of its code
    text_addr, text = elf["sections"][".text"]
    assert text_addr + len(text) <= at and at + KB["size"] <= 0x4000


@needs_toolchain("the robot images")
def test_the_robot_image_holds_no_key():
    elf = _elf_symbols(os.path.join(firmware_images(), "lm3s8962-tpboot", "tripatrol.elf"))
    assert ".tp_key" not in elf["sections"]
    assert not [s for s in elf["symbols"] if "key_block" in s or s.startswith("tpboot_key")]
    # it does carry the re-flash path that reads the loader's block
    assert "tp_bootmap_key_from_block" in elf["symbols"]
