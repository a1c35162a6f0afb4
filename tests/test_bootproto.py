"""protocol/boot.json, described once: the C header made from it is fresh,
and it stays out of the robot protocol's hash (a robot's HELLO names what
its firmware speaks, not how it was flashed)."""
import json
import os
import subprocess
import sys

from tripatrol import protocol
from tripatrol.protocol import canon

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_c_header_is_made_from_boot_json():
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "gen_bootproto.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_a_change_to_boot_json_makes_the_header_stale(tmp_path):
    spec_path = os.path.join(ROOT, "tools", "gen_bootproto.py")
    import importlib.util
    spec = importlib.util.spec_from_file_location("gen_bootproto", spec_path)
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    with open(os.path.join(ROOT, "protocol", "boot.json"), encoding="utf-8") as f:
        doc = json.load(f)
    with open(gen.HEADER, encoding="utf-8") as f:
        header = f.read()
    assert gen.header_text(doc) == header
    doc["sflash"]["commands"]["ping"] = "2F"
    assert "TP_SF_CMD_PING 0x2Fu" in gen.header_text(doc)
    doc["maps"]["tpboot-qemu"]["run"]["base"] = "20003000"
    assert "TP_MAP_TPBOOT_QEMU_RUN_BASE 0x20003000u" in gen.header_text(doc)


def test_boot_json_is_not_part_of_the_robot_protocol_hash():
    docs = canon.load_docs(protocol.protocol_dir())
    assert "boot.json" not in docs
    assert {"messages.json", "records.json", "tether.json"} <= set(docs)
