"""The files made from protocol/*.json (tools/gen_protocol.py) are fresh:
regenerated into a temporary directory, each is byte for byte the one
committed; and a change to a description shows in what it generates."""
import filecmp
import importlib.util
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOL = os.path.join(ROOT, "tools", "gen_protocol.py")


def _gen():
    spec = importlib.util.spec_from_file_location("gen_protocol", TOOL)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _generated():
    return sorted(_gen().outputs())


def test_the_generator_writes_every_protocol_file():
    files = _generated()
    for want in ("firmware/boot/include/tripatrol/bootproto.h", "firmware/core/include/tripatrol/proto_core.h",
                 "firmware/log/include/tripatrol/proto_records.h",
                 "firmware/tether/include/tripatrol/proto_tether.h",
                 "firmware/log/include/tripatrol/protohash.h", "host/cdefs/02-proto-records.cdef"):
        assert want in files


@pytest.mark.parametrize("rel", _generated())
def test_a_generated_file_is_fresh(tmp_path, rel):
    r = subprocess.run([sys.executable, TOOL, "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert filecmp.cmp(tmp_path / rel, os.path.join(ROOT, rel), shallow=False), \
        f"{rel} is stale: run `make protocol`"


def test_generated_files_say_so_in_their_first_lines():
    for rel in _generated():
        with open(os.path.join(ROOT, rel), encoding="utf-8") as f:
            head = f.read(200)
        assert "GENERATED" in head, rel


def test_check_passes_on_the_committed_files():
    r = subprocess.run([sys.executable, TOOL, "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def _docs():
    out = {}
    for name in ("messages", "records", "tether"):
        with open(os.path.join(ROOT, "protocol", name + ".json"), encoding="utf-8") as f:
            out[name] = json.load(f)
    return out


def test_a_changed_description_changes_the_c():
    gen, d = _gen(), _docs()
    h, _ = gen.records_header(d["records"])
    assert "#define TP_LOG_ACK_LEN 9\n" in h
    ack = next(m for m in d["records"]["messages"] if m["name"] == "ack")
    ack["fields"].append({"name": "extra", "type": "u16"})
    h, cdef = gen.records_header(d["records"])
    assert "#define TP_LOG_ACK_LEN 11\n" in h and "uint16_t extra;" in h and "uint16_t extra;" in cdef
    d["records"]["enums"]["drop_reason"]["new_reason"] = 9
    h, _ = gen.core_header(d["messages"], d["records"], d["tether"])
    assert "TP_DROP_NEW_REASON = 9" in h and "TP_DROP_COUNT = 10" in h and 'case 9: return "new_reason";' in h


def test_an_enum_given_twice_must_agree():
    gen, d = _gen(), _docs()
    d["tether"]["enums"]["role"]["patroller"] = 2
    with pytest.raises(SystemExit):
        gen.core_header(d["messages"], d["records"], d["tether"])


def test_hand_written_cdefs_restate_no_number():
    """A size or value the C has is read from it (cffi's `...`), never copied:
    no array length and no #define value written as a number in the
    hand-written host/cdefs (the generated ones take theirs from the JSON)."""
    import glob
    import re
    generated = set(_generated())
    literal = re.compile(r"\[\s*\d+\s*\]|^\s*#define\s+\w+\s+-?\d", re.M)
    found = []
    for path in sorted(glob.glob(os.path.join(ROOT, "host", "cdefs", "*.cdef"))):
        rel = os.path.relpath(path, ROOT)
        if rel in generated:
            continue
        with open(path, encoding="utf-8") as f:
            text = re.sub(r"/\*.*?\*/", "", f.read(), flags=re.S)
        found += [f"{rel}: {m.group(0).strip()}" for m in literal.finditer(text)]
    assert not found, found
