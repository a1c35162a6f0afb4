"""The black box fits the r-one's log links (tools/bbox_bandwidth.py; docs/LOGS.md,
"The black box: bandwidth"): byte and bit counts of a short recorded run and of
the theoretical full-inbox round, not timings."""
import importlib.util
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _tool():
    spec = importlib.util.spec_from_file_location("bbox_bandwidth",
                                                  os.path.join(ROOT, "tools", "bbox_bandwidth.py"))
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bbox_bandwidth", mod)  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


bb = _tool()
CAP = bb.capacity(500)


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """Robot 90 (12 neighbours) and a patroller, 120 rounds, a snapshot every 50."""
    where = str(tmp_path_factory.mktemp("bbox"))
    paths = bb.record_run(where, rounds=120, snap_period=50)
    assert sorted(paths) == [90, 65532]
    return {rid: bb.measure(p) for rid, p in paths.items()}


def test_link_constants():
    assert CAP == {"uart_bytes": 11520.0, "can_bits": 500000.0}
    assert bb.can_frame_bits(8) == 160 and bb.can_frame_bits(0) == 80
    assert bb.inbox_max() == 32


def test_record_costs_follow_the_c_encoders():
    for n in (7, 11, 12, 16, 17, 100, 250):
        c = bb.record_cost(bytes([7]) + bytes(n - 1))
        assert c.uart == n + 4  # record + CRC + COBS code + delimiter, up to 250 bytes
        assert c.can_frames == (1 if n <= 11 else 1 + -(-(n - 10) // 8))
        assert c.ring == n + 1


def test_measured_run(measured):
    m90 = measured[90]
    assert m90.n_nbr_max == 12 and m90.lost == 0
    for m in measured.values():
        assert m.rounds >= 120
        s = m.snap_rounds  # world rounds; a patroller starts later, its node at round 0
        assert len(s) >= 2 and all(b - a == 50 for a, b in zip(s, s[1:]))
        assert {"input", "output", "snap", "round", "hello"} <= set(m.per_type)
        i, worst = m.worst(None, "uart")
        assert i in m.snap_rounds
        # the requirement: the worst round, ordinary records included, under half the UART
        assert worst.uart < 0.5 * CAP["uart_bytes"]
        assert m.worst(None, "can_bits")[1].can_bits < 0.5 * CAP["can_bits"]
        assert m.mean(bb.BBOX).uart < 0.05 * CAP["uart_bytes"]


def test_theoretical_full_inbox_fits_a_round():
    th = bb.theoretical_costs()
    assert th["input"].records == 5 and th["input"].raw == 4 * (7 + 7 * 33) + 7 + 4 * 33
    assert th["snap"].records == 4 and th["snap"].raw == 801 + 4 * 11
    total = bb.Cost()
    for c in th.values():
        total.add(c)
    assert total.uart < CAP["uart_bytes"] and total.can_bits < CAP["can_bits"]
    assert total.uart < 0.5 * CAP["uart_bytes"]


def test_full_inbox_input_from_the_c_logger():
    kept, lost = bb.full_inbox_input()
    lens = bb.input_lengths(32, 31)
    assert [len(r) for r in kept] == lens[:len(kept)]
    assert all(r[0] == 7 for r in kept) and [(r[6] >> 3) & 7 for r in kept] == list(range(len(kept)))
    assert sum(1 + n for n in lens) > 1024 and lost == len(lens) - len(kept)  # the ring, not the link
