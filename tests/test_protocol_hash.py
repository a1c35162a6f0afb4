"""The protocol hash: made from protocol/*.json, compiled into C, carried by HELLO."""
import copy
import json
import os
import subprocess
import sys

from tripatrol import protocol
from tripatrol._core import lib
from tripatrol.protocol import canon

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_generated_header_is_not_stale():
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "gen_protohash.py"), "--check"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_compiled_constant_is_the_hash_of_the_json_files():
    p = protocol.get()
    assert lib.TP_PROTO_HASH == p.hash == canon.protocol_hash(canon.load_docs(protocol.protocol_dir()))
    assert lib.TP_PROTO_VERSION == p.version


def test_comments_examples_and_formatting_do_not_change_the_hash():
    docs = canon.load_docs(protocol.protocol_dir())
    d = copy.deepcopy(docs)
    rec = d["records.json"]
    rec["doc"] = "another comment"
    rec["messages"][0]["examples"] = []
    rec["messages"][1]["fields"][0]["doc"] = "changed"
    reparsed = {k: json.loads(json.dumps(v, indent=7)) for k, v in d.items()}
    assert canon.protocol_hash(reparsed) == canon.protocol_hash(docs)


def test_any_change_of_substance_changes_the_hash():
    docs = canon.load_docs(protocol.protocol_dir())
    base = canon.protocol_hash(docs)
    changes = [
        lambda r: r["messages"][1]["fields"][0].__setitem__("type", "u16"),
        lambda r: r["messages"][2].__setitem__("code", 9),
        lambda r: r["enums"]["level"].__setitem__("debug", 7),
        lambda r: r["can"]["id_fields"][0].__setitem__("shift", 22),
        lambda r: r.__setitem__("version", r["version"] + 1),
    ]
    for change in changes:
        d = copy.deepcopy(docs)
        change(d["records.json"])
        assert canon.protocol_hash(d) != base
    # a new file in protocol/ (e.g. the message table) enters the hash too
    d = copy.deepcopy(docs)
    d["zz.json"] = {"x": 1}
    assert canon.protocol_hash(d) != base


def test_hello_records_carry_the_hash():
    from tripatrol.logs.standin import StandinRobot
    bot = StandinRobot(robot=2)
    first = bot.step()[0]
    d = protocol.get().decode(first)
    assert d.name == "hello" and d.values["hash"] == protocol.get().hash
    assert d.values["version"] == protocol.get().version
