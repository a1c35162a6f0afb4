"""The Python side is made from the description: decoding, encoding, errors,
and a description change followed without any code change."""
import copy

import pytest

from tripatrol import protocol
from tripatrol.protocol import ProtocolError, canon


@pytest.fixture(scope="module")
def p():
    return protocol.get()


def test_decode_and_encode_round_trip(p):
    ex = p.message("event").examples[0]
    raw = bytes.fromhex(ex["hex"])
    d = p.decode(raw)
    assert d.ok and d.name == "event" and d.robot == 3 and d.round == 0x1234 and d.seq == 17
    assert d.values["kind"] == "decision" and d.values["tri2"] == 0xFFFFFF
    assert p.encode("event", {**d.header, **d.values}) == raw


def test_unknown_enum_values_still_decode_as_numbers(p):
    raw = bytearray.fromhex(p.message("event").examples[0]["hex"])
    raw[6] = 99  # an event kind this host does not know
    d = p.decode(bytes(raw))
    assert d.ok and d.values["kind"] == 99


@pytest.mark.parametrize("raw,error", [
    (b"", "short"),
    (bytes.fromhex("0100070000"), "short"),                        # a cut header
    (bytes.fromhex("02000312341101020028123456ffffff")[:-1], "short"),
    (bytes.fromhex("02000312341101020028123456ffffff00"), "long"),
    (bytes.fromhex("02ffff12341101020028123456ffffff"), "field"),  # robot 65535
    (bytes.fromhex("030009000c03a8011170001900"), "field"),        # n_nbr 25
    (bytes.fromhex("030009000c03a9011170000000"), "field"),        # reserved bit
    (bytes.fromhex("3f000100020300"), "unknown_type"),
])
def test_bad_records_are_reported_not_raised(p, raw, error):
    d = p.decode(raw)
    assert d.error == error, d.detail


def test_unknown_type_keeps_its_header(p):
    d = p.decode(bytes.fromhex("3f00070102030405"))
    assert d.error == "unknown_type" and d.robot == 7 and d.round == 0x0102 and d.seq == 3
    assert d.raw == bytes.fromhex("3f00070102030405")


def test_commands_decode_on_their_channel(p):
    raw = p.encode("set_log", {"robot": 5, "token": 1, "mask": {"event": 1, "round": 1, "drops": 0,
                                                                 "text": 0, "bbox": 0, "reserved": 0},
                               "round_period": 2, "drops_period": 0, "hello_period": 0})
    assert p.decode(raw, "command").values["round_period"] == 2
    assert p.decode(raw).error == "unknown_type"  # not a record type


def test_encoding_checks_the_rules(p):
    with pytest.raises(ProtocolError):
        p.encode("text", {"robot": 1, "round": 0, "seq": 0, "level": "info", "text": "x" * 244})
    with pytest.raises(ProtocolError):
        p.encode("drops", {"robot": 1, "round": 0, "seq": 0, "lost": 0, "n": 17, "count": [0] * 17})


def test_a_new_record_type_needs_no_python_code():
    docs = canon.load_docs(protocol.protocol_dir())
    d = copy.deepcopy(docs)
    d["records.json"]["messages"].append({
        "name": "battery", "code": 15, "channel": "log", "header": "record",
        "fields": [{"name": "millivolts", "type": "u16"}, {"name": "temp", "type": "i16"}]})
    q = protocol.load(docs=d)
    raw = q.encode("battery", {"robot": 4, "round": 9, "seq": 1, "millivolts": 3700, "temp": -5})
    assert raw.hex() == "0f00040009010e74fffb"
    assert q.decode(raw).values == {"millivolts": 3700, "temp": -5}
    assert protocol.get().decode(raw).error == "unknown_type"


@pytest.mark.parametrize("change,words", [
    (lambda r: r.__setitem__("schema", "other"), "schema"),
    (lambda r: r["messages"][0].__setitem__("code", 2), "used twice"),
    (lambda r: r["messages"][0]["fields"][0].__setitem__("type", "u12"), "unknown type"),
    (lambda r: r["messages"][2]["fields"][0]["bits"][0].__setitem__("bits", 2), "not 8"),
    (lambda r: r["messages"][2]["fields"][4].__setitem__("count", "nothing"), "earlier integer"),
    (lambda r: r["messages"][1]["fields"][0].__setitem__("enum", "nope"), "unknown enum"),
    (lambda r: r["messages"][4]["fields"].append({"name": "x", "type": "u8"}), "last field"),
])
def test_a_broken_description_is_refused_with_a_reason(change, words):
    docs = canon.load_docs(protocol.protocol_dir())
    d = copy.deepcopy(docs)
    change(d["records.json"])
    with pytest.raises(ProtocolError, match=words):
        protocol.load(docs=d)


def _descriptions():
    docs = canon.load_docs(protocol.protocol_dir())
    return sorted(n for n, d in docs.items() if isinstance(d, dict) and d.get("schema") == "tripatrol-protocol/1")


@pytest.mark.parametrize("name", _descriptions())
def test_every_description_builds_and_its_golden_vectors_round_trip(name):
    """The same builder serves every protocol/*.json of this schema
    (records.json, and the neighbour messages' messages.json)."""
    from helpers import protocol_check as check
    p = protocol.load(name=name)
    assert check.python_matches_examples(p) == []
