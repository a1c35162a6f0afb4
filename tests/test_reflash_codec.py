"""The re-flash codec in C (firmware/reflash, driven line by line through
build/ctest/reflash/rlnc_vectors under ASan/UBSan) against the pure-Python
reference tests/reflash/gf256_ref.py, which shares no code or tables with
it: the field on all pairs, the coefficients of seeds, coded packets of
full and short pages, and decoding each side's packets on the other.
Also the study that chose the scheme (tools/reflash_study.py --quick).
Built by `make ctest-reflash` (mk/reflash.mk)."""
from __future__ import annotations

import os
import random
import subprocess
import sys

import pytest

from helpers.build_needs import make

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "reflash"))

import gf256_ref as ref

VECTORS_TARGET = "build/ctest/reflash/rlnc_vectors"  # the make rule is relative to ROOT
VECTORS = os.path.join(ROOT, VECTORS_TARGET)


@pytest.fixture(scope="module")
def codec():
    make(VECTORS_TARGET)

    def run(lines: list[str]) -> list[str]:
        p = subprocess.run([VECTORS], input="".join(x + "\n" for x in lines), capture_output=True,
                           text=True, timeout=120)
        assert p.returncode == 0, p.stderr
        out = p.stdout.split("\n")[:-1]
        assert len(out) == len(lines)
        return out

    return run


@pytest.fixture(scope="module")
def limits(codec):
    """(TP_RLNC_K_MAX, TP_RLNC_PAYLOAD_MAX) as the program was built."""
    k_max, payload_max = map(int, codec(["limits"])[0].split())
    return k_max, payload_max


def test_field_on_all_pairs(codec):
    pairs = [(a, b) for a in range(256) for b in range(256)]
    got = codec([f"mul {a} {b}" for a, b in pairs])
    assert got == [f"{ref.gf_mul(a, b):02x}" for a, b in pairs]


def test_coefficients_of_seeds(codec, limits):
    k_max = limits[0]
    rng = random.Random(7)
    ks = sorted({1, 2, 5, 16, k_max - 1, k_max} - {0})
    cases = [(s, k) for k in ks for s in range(k)]
    cases += [(rng.randrange(k, 65536), k) for k in ks for _ in range(40)]
    cases += [(65535, k_max), (k_max, k_max), (1, 1)]
    got = codec([f"coef {s} {k}" for s, k in cases])
    assert got == [bytes(ref.coeffs(s, k)).hex() for s, k in cases]


def test_coded_packets_match(codec, limits):
    k_max, payload_max = limits
    rng = random.Random(11)
    cases = []
    for k in sorted({1, 3, 8, 16, k_max}):
        for payload in sorted({1, 9, payload_max}):
            for length in (k * payload, max(1, k * payload - rng.randrange(1, payload + 1)), 1):
                page = bytes(rng.randrange(256) for _ in range(length))
                for seed in (0, k - 1, k, rng.randrange(k, 65536), 65535):
                    cases.append((k, payload, seed, page))
    got = codec([f"enc {k} {n} {s} {page.hex()}" for k, n, s, page in cases])
    assert got == [ref.encode(page, k, n, s).hex() for k, n, s, page in cases]


def test_refused_calls_answer_bad(codec, limits):
    k_max, payload_max = limits
    assert codec(["enc 0 26 40 00", f"enc {k_max + 1} 26 40 00", f"enc 4 {payload_max + 1} 40 00",
                  "enc 1 2 5 000000", "coef 40 0", f"coef 40 {k_max + 1}", "dec 0 26",
                  "dec 4 4", "pkt 0 000000", "page"]) == ["bad"] * 7 + ["ok", "bad 0", "incomplete"]


def test_garbage_line_is_one_error_and_exit_2():
    make(VECTORS_TARGET)
    p = subprocess.run([VECTORS], input="mul 1 2\nfrobnicate\nmul 2 2\n", capture_output=True,
                       text=True, timeout=20)
    assert p.returncode == 2
    assert p.stdout == "02\nerror\n"


@pytest.mark.parametrize("k,payload,loss", [(1, None, 0.3), (7, 5, 0.5), (None, None, 0.3), (None, None, 0.0)])
def test_python_packets_decode_in_c(codec, limits, k, payload, loss):
    """None: the largest the decoder holds."""
    k = k or limits[0]
    payload = payload or limits[1]
    rng = random.Random(k * 100 + payload)
    length = k * payload - (payload // 2)
    page = bytes(rng.randrange(256) for _ in range(max(1, length)))
    padded = page + b"\xff" * (k * payload - len(page))
    lines, seed = [f"dec {k} {payload}"], 0
    while seed < 4 * k + 20:
        if rng.random() >= loss:
            lines.append(f"pkt {seed} {ref.encode(page, k, payload, seed).hex()}")
        seed += 1
    lines.append("page")
    out = codec(lines)
    assert out[0] == "ok"
    ranks = [int(x.split()[1]) for x in out[1:-1]]
    assert ranks == sorted(ranks) and ranks[-1] == k
    assert sum(x.startswith("innovative") for x in out[1:-1]) == k
    assert out[-1] == padded.hex()


def test_c_packets_decode_in_python(codec, limits):
    rng = random.Random(3)
    k, payload = min(16, limits[0]), limits[1]
    page = bytes(rng.randrange(256) for _ in range(k * payload))
    seeds = rng.sample(range(k, 65536), k + 2)  # coded only
    coded = codec([f"enc {k} {payload} {s} {page.hex()}" for s in seeds])
    got = ref.decode(k, [(ref.coeffs(s, k), bytes.fromhex(c)) for s, c in zip(seeds, coded)])
    assert got is not None and b"".join(got) == page


def test_study_quick_runs_and_chooses():
    p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "reflash_study.py"), "--quick"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "== (a) repair by resend" in p.stdout and "== choice" in p.stdout
    bad = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "reflash_study.py"), "--delay", "-3"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr
