"""The C records (firmware/log/src/logcodec.c, logcan.c) against protocol/records.json:
sizes, offsets, codes, enums, CAN layout, golden vectors both ways. A change
to one side that the other does not follow fails here."""
import copy

import pytest

from helpers import protocol_check as check
from tripatrol import protocol
from tripatrol.protocol import canon


@pytest.fixture(scope="module")
def docs():
    return canon.load_docs(protocol.protocol_dir())


def test_c_agrees_with_the_description():
    assert check.check_c(protocol.get(), random_cases=60) == []


def test_python_agrees_with_the_golden_vectors():
    assert check.python_matches_examples(protocol.get()) == []


def test_every_message_has_a_golden_vector():
    for m in protocol.get().messages:
        assert m.examples, m.name


def _msg(doc, name):
    return next(m for m in doc["messages"] if m["name"] == name)


def _swap(lst, i, j):
    lst[i], lst[j] = lst[j], lst[i]


MUTATIONS = {
    "two fields swapped": lambda d: _swap(_msg(d, "event")["fields"], 1, 2),
    "a field widened": lambda d: _msg(d, "event")["fields"][2].__setitem__("type", "u32"),
    "a field narrowed": lambda d: _msg(d, "hello")["fields"][1].__setitem__("type", "u16"),
    "a field renamed": lambda d: _msg(d, "hello")["fields"][0].__setitem__("name", "ver"),
    "a field added": lambda d: _msg(d, "ack")["fields"].append({"name": "extra", "type": "u8"}),
    "a type code changed": lambda d: _msg(d, "text").__setitem__("code", 12),
    "an enum value changed": lambda d: d["enums"]["event_kind"].__setitem__("decision", 12),
    "an enum value missing": lambda d: d["enums"]["drop_reason"].pop("conflict"),
    "a count's maximum raised": lambda d: (_msg(d, "round")["fields"][3].__setitem__("range", [0, 25]),
                                           _msg(d, "round")["fields"][4].__setitem__("max", 25)),
    "a range dropped": lambda d: _msg(d, "set_log")["fields"][0]["bits"][-1].pop("range"),
    "bit fields reordered": lambda d: _swap(_msg(d, "round")["fields"][0]["bits"], 2, 3),
    "an array shortened": lambda d: _msg(d, "round")["fields"][6]["of"]["fields"][-1].__setitem__("count", 2),
    "a golden vector changed": lambda d: _msg(d, "ack")["examples"][0].__setitem__("hex", "060005004d0122c801"),
    "the CAN layout changed": lambda d: d["can"]["id_fields"][0].__setitem__("shift", 24),
    "the framing changed": lambda d: d["framing"].__setitem__("max_record", 240),
    "the CRC changed": lambda d: d["framing"]["crc"].__setitem__("xorout", 0),
    "the version changed": lambda d: d.__setitem__("version", 2),
}


@pytest.mark.parametrize("what", sorted(MUTATIONS))
def test_a_description_that_c_does_not_follow_fails(docs, what):
    d = copy.deepcopy(docs)
    MUTATIONS[what](d["records.json"])
    problems = check.check_c(protocol.load(docs=d), random_cases=10)
    assert problems, f"{what}: not detected"


def test_a_changed_hash_alone_is_detected(docs):
    d = copy.deepcopy(docs)
    d["records.json"]["messages"][0]["doc"] = "comments do not count"
    assert check.check_c(protocol.load(docs=d), random_cases=2) == []
    d["extra.json"] = {"something": "new"}
    problems = check.check_c(protocol.load(docs=d), random_cases=2)
    assert len(problems) == 1 and problems[0].startswith("hash")


def test_c_enums_are_read_from_the_headers():
    assert check.c_enum("proto_core.h", "tp_event_kind", "TP_EV_")["decision"] == 1
    assert "none" not in check.c_enum("proto_core.h", "tp_drop", "TP_DROP_", ("NONE", "COUNT"))
