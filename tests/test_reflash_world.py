"""The swarm re-flash in the simulated world, through run_swarm
(tripatrol.reflash), the robots' loaders holding public keys only: every
robot ends verified with the image at 30 % loss, within 1.5 x the limit
1/(1-p) in every packet on the air (the signed announcement included); a
key update goes the same way; resend with
perfect requests costs more in the same world; each fault leaves its
count and never a staged image other than the real one; the end is a
roll call that every robot not yet confirmed answers (CONFIRM quiets the
confirmed), "done" only when every robot confirmed VERIFIED, else
"incomplete"; bad arguments give one clear error."""
from __future__ import annotations

import json
import os
import random
import struct
import sys

import pytest

from helpers import keyed_hosts
from tripatrol.image import sign
from tripatrol.protocol import boot
from tripatrol.reflash import ReflashError, run_swarm

B = boot.get()
MAP = B.map("tpboot-lm3s8962")
KEY = bytes(range(0x20, 0x40))   # the lab's private key (a test's)
OTHER = bytes(range(0x60, 0x80))  # another lab's
PUB, OTHER_PUB = sign.public_of(KEY), sign.public_of(OTHER)


def image(size: int = 32768, version: int = 5, seed: int = 1, key: bytes = KEY) -> bytes:
    """A signed image for the lm3s8962 tpboot map, `size` bytes in all with
    its signature block (the reflash block after them)."""
    tail = B.trailer.size + sign.layout(B).size
    body = bytearray(random.Random(seed).randbytes(size - tail))
    struct.pack_into("<II", body, 0, MAP.ram.base + MAP.ram.size, MAP.run.base + 0x41)
    for i in range(2, 7):
        struct.pack_into("<I", body, 4 * i, MAP.run.base + 0x43)
    struct.pack_into("<I", body, B.trailer.length_vector_offset, 0)
    out = sign.sign(bytes(body), key, MAP, MAP.run.base, version)
    assert len(out) == size + B.reflash_block.size
    return out


IMG = image()
SMALL = image(6000)
with open(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "protocol", "boot.json"),
          encoding="utf-8") as _f:
    REFLASH = json.load(_f)["reflash"]


def test_100_robots_at_30_percent_loss():
    rounds = []
    r = run_swarm(IMG, 100, loss=0.3, seed=1, pubkeys=[PUB], running_version=4,
                  on_round=lambda n, states, progress: rounds.append((n, states, progress)))
    assert r["end"] == "done"
    assert r["verified"] == 100 and all(p["verified"] for p in r["per_robot"])
    assert r["confirmed"] == 100 and all(p["confirmed"] for p in r["per_robot"])
    # the image (the bytes sent: no reflash block) in 26-byte packets: the
    # chain's hashes are overhead
    assert r["image_packets"] == -(-(len(IMG) - B.reflash_block.size) // REFLASH["payload"])
    limit = 1 / (1 - 0.3)
    # every message on the air, control messages, the announcement's
    # signature, CONFIRMs and the roll calls' answers included, within 1.5 x
    # the limit
    assert r["radio_packets"] / r["image_packets"] <= 1.5 * limit
    # CONFIRMs: at most 4 copies of one per range of 200 ids, after a window that heard a word
    assert r["roll_calls"] >= 2 and 1 <= r["confirms"] <= 4 * r["roll_calls"]
    # a confirmed robot answers no more roll calls: the reports of the whole
    # run stay below one per robot per roll call
    assert r["reports"] < r["roll_calls"] * 100
    assert r["radio_packets"] == r["gateway_packets"] + r["reports"]
    assert r["rounds"] == len(rounds) and rounds[-1][1]["verified"] == 100
    assert [n for n, _, _ in rounds] == list(range(1, len(rounds) + 1))
    assert rounds[-1][2] == pytest.approx(1.0)
    assert all(a[2] <= b[2] + 1e-9 for a, b in zip(rounds, rounds[1:]))
    # resend, same world and seed: every robot too, at a higher cost
    s = run_swarm(IMG, 100, loss=0.3, seed=1, pubkeys=[PUB], running_version=4, scheme="resend")
    assert s["verified"] == 100
    assert s["radio_packets"] > 1.5 * r["radio_packets"]


def test_1000_robots_lossy_every_robot_verified():
    """Every robot of 1,000 at 30 % loss verified and confirmed; the roll
    call's answers relay each other's words (TALLY), so the reports of the
    whole run stay within 1.15 per robot (the transfer's included)."""
    r = run_swarm(IMG, 1000, loss=0.3, seed=4, pubkeys=[PUB], running_version=4)
    assert r["end"] == "done"
    assert r["verified"] == 1000 and r["confirmed"] == 1000
    assert all(p["verified"] and p["confirmed"] for p in r["per_robot"])
    assert r["reports"] <= 1.15 * 1000
    assert r["radio_packets"] / r["image_packets"] <= 2.3 * (1 / (1 - 0.3))


def test_1000_robots_one_that_did_not_verify_is_named():
    """A robot whose loader trusts another key never takes the announcement
    (no key of its id): it answers the roll calls IDLE, the gateway never
    confirms it, the run ends incomplete and the CLI's line names it, and
    it alone."""
    from tripatrol.reflash.session import _why
    r = run_swarm(IMG, 1000, loss=0.3, seed=5, pubkeys=[PUB], running_version=4,
                  faults=[{"kind": "wrong_key", "robot": 617}])
    assert r["end"] == "incomplete"
    assert r["confirmed"] == 999 and r["verified"] == 999
    bad = [p for p in r["per_robot"] if not p["confirmed"]]
    assert [(p["robot"], p["state"], p["verified"]) for p in bad] == [(617, "idle", False)]
    assert r["counters"]["forged"] >= 1  # what it made of the announcement
    line = _why(r, [dict(bad[0], holds_image=False)], [], 5)
    assert "1 of 1000 robots did not verify" in line and "1 idle (robot 617)" in line


def test_bursts_complete():
    r = run_swarm(SMALL, 30, loss=0.05, burst=(0.03, 0.1, 0.9), seed=2, pubkeys=[PUB])
    assert r["verified"] == 30


def test_die_reboot_join():
    r = run_swarm(SMALL, 12, loss=0.3, seed=3, pubkeys=[PUB],
                  faults=[{"kind": "die", "robot": 0, "round": 2},
                          {"kind": "reboot", "robot": 1, "round": 3},
                          {"kind": "join", "robot": 2, "round": 8}])
    states = [p["state"] for p in r["per_robot"]]
    assert states[0] == "dead" and not r["per_robot"][0]["verified"]
    assert r["verified"] == 11
    # the dead robot never confirms: the roll calls run out, well before the round cap
    assert r["end"] == "incomplete" and r["confirmed"] == 11
    assert [p["confirmed"] for p in r["per_robot"]] == [False] + [True] * 11
    assert r["rounds"] < 2000 and r["roll_calls"] <= 64 + 8


def test_quiet_period_alone_no_longer_ends_a_robot_short():
    """At 50 % loss seed 3 a quiet period once ended "done" with robot 13
    still receiving page 39; the roll call finds it and serves it."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools"))
    from bench_reflash import PUB as BENCH_PUB, signed_image
    r = run_swarm(signed_image(), 16, loss=0.5, seed=3, pubkeys=[BENCH_PUB])
    assert r["end"] == "done"
    assert r["verified"] == 16 and r["confirmed"] == 16
    assert all(p["verified"] and p["confirmed"] for p in r["per_robot"])
    # the CONFIRMs are gateway packets: the count still adds up
    assert r["confirms"] >= 1
    assert r["radio_packets"] == r["gateway_packets"] + r["reports"]


def test_roll_call_answers_are_not_suppressed():
    # without loss one roll call hears every robot: none keeps quiet for another
    r = run_swarm(SMALL, 20, loss=0.0, seed=8, pubkeys=[PUB])
    assert r["end"] == "done" and r["roll_calls"] == 1 and r["confirmed"] == 20
    assert r["confirms"] == 0  # done at once: nobody left to tell
    assert r["reports"] >= 20 and r["radio_packets"] == r["gateway_packets"] + r["reports"]


def test_attacks_never_reach_a_staged_image():
    r = run_swarm(SMALL, 12, loss=0.2, seed=4, pubkeys=[PUB],
                  faults=[{"kind": "forge", "round": 1}, {"kind": "junk", "round": 2, "count": 30},
                          {"kind": "corrupt", "round": 3, "byte": 12}, {"kind": "forge", "round": 6}])
    assert r["verified"] == 12  # byte for byte, STAGED, verifying
    assert r["counters"]["forged"] > 0 and r["counters"]["bad_page"] > 0
    assert r["attack_packets"] >= 2 * 4 + 30  # two forged announcements of 4 messages, the junk
    assert r["counters"]["bad_image"] == 0
    # a forged announcement cost each robot that heard it whole one
    # verification, no more: the genuine one's and the forgeries'
    assert r["counters"]["checks"] <= r["counters"]["started"] + r["counters"]["forged"]
    assert all(p["counters"]["checks"] <= 3 for p in r["per_robot"])


def test_wrong_key_and_old_version_refuse():
    r = run_swarm(SMALL, 6, loss=0.1, seed=5, pubkeys=[PUB],
                  faults=[{"kind": "wrong_key", "robot": 1}, {"kind": "running", "robot": 2, "version": 9}])
    p = r["per_robot"]
    assert not p[1]["verified"] and p[1]["counters"]["forged"] > 0
    assert p[2]["state"] == "refused" and p[2]["counters"]["old_version"] == 1
    assert r["verified"] == 4 and r["refused"] == 1
    assert r["end"] == "incomplete" and r["confirmed"] == 4


def test_second_image_wins():
    newer = image(7000, version=6, seed=9)
    r = run_swarm(SMALL, 10, loss=0.3, seed=6, pubkeys=[PUB],
                  faults=[{"kind": "image2", "round": 3, "image": newer}])
    assert r["image"] == 2 and r["verified"] == 10
    assert all(p["version"] == 6 for p in r["per_robot"])
    assert r["counters"]["abandoned"] > 0


def test_counters_are_totals():
    r = run_swarm(SMALL, 5, loss=0.2, seed=7, pubkeys=[PUB], faults=[{"kind": "junk", "round": 1, "count": 40}])
    for name, total in r["counters"].items():
        assert total == sum(p["counters"][name] for p in r["per_robot"])


@pytest.mark.parametrize("kwargs, words", [
    ({"robots": 0}, "robots"),
    ({"loss": 1.0}, "loss"),
    ({"scheme": "flood"}, "scheme"),
    ({"pubkeys": [b"short"]}, "pubkeys"),
    ({"pubkeys": []}, "pubkeys"),
    ({"pubkeys": [OTHER_PUB]}, "key id"),
    ({"faults": [{"kind": "melt"}]}, "kind"),
    ({"faults": [{"kind": "die", "robot": 99}]}, "robot"),
    ({"burst": (0.1,)}, "burst"),
])
def test_bad_arguments(kwargs, words):
    args = {"robots": 4, "pubkeys": [PUB]}
    args.update(kwargs)
    robots = args.pop("robots")
    with pytest.raises(ReflashError, match=words):
        run_swarm(SMALL, robots, **args)


def test_unsigned_image_refused():
    with pytest.raises(ReflashError, match="signed|sealed"):
        run_swarm(b"\0" * 1000, 4, pubkeys=[PUB])


# ---- the host's gateway engine over build/boot/swarm-host --------------------------
def test_gateway_through_swarm_host(tmp_path):
    import os
    import socket
    import subprocess

    from tripatrol.link.framing import FrameDecoder, encode_frame
    from tripatrol.reflash import Gateway

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(root, "protocol", "boot.json"), encoding="utf-8") as f:
        window_over = bytes([int(json.load(f)["reflash"]["messages"]["poll"]["code"], 16)])
    r = subprocess.run(["make", "-s", "swarm-host"], cwd=root, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    path = tmp_path / "img.bin"
    path.write_bytes(SMALL)
    p = keyed_hosts.start(path, [PUB], "--robots", "8", "--loss", "0.3", "--seed", "3", "--running", "4",
                          "--listen", "0")
    try:
        port = int(p.stdout.readline().split()[-1])
        s = socket.create_connection(("127.0.0.1", port), timeout=10)
        g, dec, rounds = Gateway(SMALL, swarm=8, loss=0.3), FrameDecoder(), 0
        while g.status == "running" and rounds < 500:
            s.sendall(b"".join(encode_frame(m) for m in g.batch()))
            pending, over = [], False
            while not over:
                for rec in dec.feed(s.recv(4096)):
                    if rec == window_over:  # swarm-host: the window is over
                        over = True
                    else:
                        pending.append(rec)
            for rec in pending:
                g.report(rec)
            g.end_window()
            rounds += 1
        s.close()
        out = p.stdout.read()
        assert p.wait(timeout=20) == 0, out
    finally:
        if p.poll() is None:
            p.kill()
    assert g.status == "done"
    assert g.confirmed == list(range(8)) and g.confirmed_count == 8
    assert "verified 8/8" in out


def test_a_key_update_over_the_air():
    """A key update A signed ({A, B}, seq 2) reaches every robot as an
    image would, its version held against the list's seq (0), not the
    image the robots run; an update not newer than the list is refused."""
    upd = sign.key_update([PUB, OTHER_PUB], 2, KEY, MAP)
    r = run_swarm(upd, 10, loss=0.3, seed=11, pubkeys=[PUB], running_version=70)
    assert r["end"] == "done" and r["verified"] == 10
    old = sign.key_update([OTHER_PUB], 0, KEY, MAP)
    r = run_swarm(old, 4, loss=0.0, seed=12, pubkeys=[PUB])
    assert r["verified"] == 0 and r["refused"] == 4
