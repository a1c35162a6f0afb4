"""`tripatrol flash IMAGE --swarm --emulate --env E`: re-flashing the
emulated swarm of an environment over a lossy radio, as a user runs it:
the --json keys and counts, the faults (a dead robot fails the run with
one line; late joiners, reboots and attacks do not), the second image,
and one line / exit 2 for every bad argument."""
from __future__ import annotations

import json
import os
import pty
import subprocess
import sys

import pytest

from helpers import keyed_hosts
from helpers.build_needs import make
from helpers.clirun import cli, one_line_error
from test_image import LM3S, RONE, image_bytes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = "strip:1"              # the smallest built-in environment: 4 mapping robots
MAPPING = 4
ROBOTS = MAPPING + 1         # and one patroller (--robots default 1)
#: counters that count transfers and signature checks, not refusals
TRANSFERS = ("started", "abandoned", "checks", "deferred")
KEYS = {"robots", "verified", "seconds", "radio_packets", "image_packets", "rounds", "refused",
        "counters", "scheme", "loss"}


@pytest.fixture(scope="module")
def image(tmp_path_factory):
    p = tmp_path_factory.mktemp("swarm") / "fw.bin"
    p.write_bytes(image_bytes(LM3S, size=6000))     # 8 pages of 32 x 26 bytes once signed
    return str(p)


def swarm(image, *extra, loss="0.3"):
    return cli("flash", image, "--swarm", "--emulate", "--env", ENV, "--image-version", "2",
               "--loss", loss, "--seed", "3", "--json", *extra)


def result(r) -> dict:
    assert "Traceback" not in r.stderr, r.stderr
    return json.loads(r.stdout)


def test_lossy_swarm_all_verified(image):
    r = swarm(image)
    assert r.returncode == 0, r.stderr
    d = result(r)
    assert KEYS <= set(d)
    assert d["robots"] == d["verified"] == ROBOTS
    assert d["mapping_robots"] == MAPPING and d["patrollers"] == 1 and d["gateway"] == 1
    assert d["scheme"] == "rlnc" and d["loss"] == 0.3 and d["refused"] == 0
    # at 30 % loss every image packet needs repairs on the air
    assert d["radio_packets"] > d["image_packets"] > 0
    assert d["rounds"] > 0 and d["throwaway_key"] is True
    assert d["counters"]["started"] == ROBOTS and refusals(d) == {}
    assert [r["version"] for r in d["per_robot"]] == [2] * ROBOTS


def refusals(d: dict) -> dict:
    return {k: v for k, v in d["counters"].items() if v and k not in TRANSFERS}


def test_resend_scheme_and_more_patrollers(image):
    d = result(r := swarm(image, "--scheme", "resend", "--robots", "2"))
    assert r.returncode == 0, r.stderr
    assert d["scheme"] == "resend" and d["robots"] == d["verified"] == MAPPING + 2


def test_bursts(image):
    d = result(r := swarm(image, "--burst", "0.05,0.3,0.8", loss="0.1"))
    assert r.returncode == 0, r.stderr
    assert d["robots"] == d["verified"] == ROBOTS and d["burst"] == [0.05, 0.3, 0.8]
    # the limit is that of the mean loss, bursts included: 0.1 * 6/7 + 0.8 * 1/7
    assert d["limit"] == pytest.approx(1 / (1 - (0.1 * 6 / 7 + 0.8 / 7)), abs=1e-4)


def test_text_output_names_the_throwaway_key(image):
    r = cli("flash", image, "--swarm", "--emulate", "--env", ENV, "--image-version", "2")
    assert r.returncode == 0, r.stderr
    assert f"verified       {ROBOTS} of {ROBOTS}" in r.stdout
    assert "throwaway key" in r.stdout


def test_off_a_terminal_a_line_per_tenth_verified(image):
    r = cli("flash", image, "--swarm", "--emulate", "--env", ENV, "--image-version", "2",
            "--loss", "0.3")
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("re-flash:")]
    # 5 robots: each one verified is another 20 %, at most one line a tenth
    assert 1 <= len(lines) <= 10 and "100% of 5 robots verified" in lines[-1], r.stderr


def test_live_table_on_a_terminal(image):
    """stderr a terminal: the table of states, redrawn in place, last drawn
    with every robot verified."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "tripatrol", "flash", image, "--swarm", "--emulate",
                             "--env", ENV, "--image-version", "2", "--loss", "0.3"],
                            stdout=subprocess.PIPE, stderr=slave, cwd=ROOT)
    os.close(slave)
    err = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:   # the child closed the terminal
            break
        if not chunk:
            break
        err += chunk
    out = proc.stdout.read().decode()
    assert proc.wait(timeout=60) == 0, err
    os.close(master)
    text = err.decode()
    assert "re-flash  round" in text and "re-flash:" not in text   # a table, not lines
    last = text.rsplit("re-flash  round", 1)[1]
    rows = {ln.split()[0]: int(ln.split()[1]) for ln in last.splitlines()[1:] if ln.strip()}
    assert rows == {"idle": 0, "receiving": 0, "verified": ROBOTS, "refused": 0, "dead": 0}, text
    assert f"verified       {ROBOTS} of {ROBOTS}" in out


def test_dead_robot_fails_with_one_line(image):
    r = swarm(image, "--fault", "die:2@3")
    err = one_line_error(r, "incomplete: 1 of 5 robots did not verify", "1 dead (robot 2)", "refusals counted",
                         status=4)
    d = json.loads(r.stdout)
    assert d["verified"] == ROBOTS - 1 and d["dead"] == 1 and not d["ok"] and not d["complete"], err
    assert [x["state"] for x in d["per_robot"]].count("dead") == 1 and d["per_robot"][2]["state"] == "dead"


def test_late_joiner_and_reboot_still_all_verified(image):
    r = swarm(image, "--fault", "late:1@5", "--fault", "reboot:3@4")
    assert r.returncode == 0, r.stderr
    d = result(r)
    assert d["robots"] == d["verified"] == ROBOTS


@pytest.mark.parametrize("attack,counter", [("forge", "forged"), ("junk", "bad_page"),
                                            ("tamper", "bad_page")])
def test_attacks_are_counted_and_all_verified(image, attack, counter):
    r = swarm(image, "--fault", f"{attack}@2")
    assert r.returncode == 0, r.stderr
    d = result(r)
    assert d["robots"] == d["verified"] == ROBOTS
    assert d["counters"][counter] > 0, d["counters"]


def test_second_image_wins(image):
    r = swarm(image, "--fault", "second@4")
    assert r.returncode == 0, r.stderr
    d = result(r)
    assert d["robots"] == d["verified"] == ROBOTS and d["final_version"] == 3
    assert [r["version"] for r in d["per_robot"]] == [3] * ROBOTS
    assert d["counters"]["abandoned"] > 0    # the second came mid-transfer


def test_key_file(image, tmp_path):
    from tripatrol.image import sign
    key = tmp_path / "lab.key"
    _, pub = sign.keygen(str(key))
    d = result(r := swarm(image, "--key", str(key), loss="0"))
    assert r.returncode == 0, r.stderr
    assert d["throwaway_key"] is False and d["key_id"] == sign.key_id_text(sign.key_id(pub))
    # signed already: sent as it is, to robots holding the public key given
    signed = tmp_path / "signed.bin"
    signed.write_bytes(_signed(image, sign.read_private(str(key))))
    d = result(r := swarm(str(signed), "--pubkey", str(key) + ".pub", loss="0"))
    assert r.returncode == 0, r.stderr
    assert d["throwaway_key"] is False and d["robots"] == d["verified"] == ROBOTS
    # ... and refused, before anything is sent, when they hold another key
    other = tmp_path / "other.key"
    sign.keygen(str(other))
    one_line_error(swarm(str(signed), "--pubkey", str(other) + ".pub", loss="0"),
                   "loaders would refuse it")
    one_line_error(swarm(str(signed), loss="0"), "signed already", "--pubkey")


# ---- bad arguments: one line, exit 2 -------------------------------------------------------------

@pytest.mark.parametrize("args,words", [
    (["--env", "no-such-env"], ["no-such-env"]),
    (["--env", ENV, "--loss", "1"], ["--loss", "[0, 1)"]),
    (["--env", ENV, "--loss", "-0.1"], ["--loss"]),
    (["--env", ENV, "--loss", "x"], ["--loss", "not a number"]),
    (["--env", ENV, "--fault", "die@3"], ["--fault", "die:ROBOT@ROUND"]),
    (["--env", ENV, "--fault", "forge:1@3"], ["--fault", "forge@ROUND"]),
    (["--env", ENV, "--fault", "melt:1@3"], ["--fault", "not a fault"]),
    (["--env", ENV, "--fault", "die:x@3"], ["--fault", "integers"]),
    (["--env", ENV, "--fault", "die:1@-3"], ["--fault", "negative"]),
    (["--env", ENV, "--fault", "die:99@3"], ["robot 99 does not exist"]),
    (["--env", ENV, "--fault", "second@3", "--fault", "second@5"], ["one second image at most"]),
    (["--env", ENV, "--key", "/nonexistent.key"], ["no such key file"]),
    (["--env", ENV, "--burst", "0.1,0.2"], ["--burst", "P_ENTER,P_LEAVE,LOSS_BAD"]),
    (["--env", ENV, "--burst", "0.1,0,0.5"], ["--burst", "never leave"]),
    (["--env", ENV, "--burst", "0.1,0.2,1"], ["--burst", "LOSS_BAD"]),
    (["--env", ENV, "--scheme", "fountain"], ["--scheme"]),
    (["--env", ENV, "--robots", "3"], ["--robots 3", "2 triangles"]),
    (["--env", ENV, "--protocol", "xmodem"], ["--protocol", "serial flash"]),
])
def test_bad_emulate_arguments(image, args, words):
    one_line_error(cli("flash", image, "--swarm", "--emulate", "--image-version", "2", *args), *words)


def test_swarm_needs_emulate_or_port(image):
    one_line_error(cli("flash", image, "--swarm", "--env", ENV), "--swarm needs --emulate")
    one_line_error(cli("flash", image, "--swarm", "--emulate"), "--env")
    one_line_error(cli("flash", image, "--emulate", "--env", ENV), "go with --swarm")
    one_line_error(cli("flash", image), "--port")


def test_image_for_a_loader_without_seal(tmp_path):
    p = tmp_path / "rone.bin"
    p.write_bytes(image_bytes(RONE, size=3000))
    one_line_error(cli("flash", str(p), "--swarm", "--emulate", "--env", ENV), "needs a tpboot map")


def test_version_not_above_the_robots(image):
    one_line_error(cli("flash", image, "--swarm", "--emulate", "--env", ENV, "--image-version", "2",
                       "--running-version", "2"), "not above", "--image-version")




# ---- through a gateway robot: build/boot/swarm-host, a simulated swarm behind a TCP port ----------

SWARM_HOST = keyed_hosts.SWARM_HOST


@pytest.fixture(scope="module")
def swarm_host():
    make("swarm-host")
    return SWARM_HOST


def _swarm_host(signed: bytes, pub: bytes, tmp_path, robots: int, loss: str = "0.3"):
    img = tmp_path / "signed.bin"
    img.write_bytes(signed)
    proc = keyed_hosts.start(img, [pub], "--robots", str(robots), "--listen", "0", "--loss", loss,
                           "--seed", "5", stderr=subprocess.PIPE)
    first = proc.stdout.readline()
    assert first.startswith("listening on "), (first, proc.stderr.read())
    return proc, f"socket://127.0.0.1:{int(first.split()[2])}"


def _signed(image, key) -> bytes:
    from tripatrol.flash import session
    return session.plan(image, image_version=2, key=key).payload


def test_port_every_robot_verified(image, tmp_path, swarm_host):
    from tripatrol.image import sign
    keyfile = str(tmp_path / "lab.key")
    key, pub = sign.keygen(keyfile)
    proc, url = _swarm_host(_signed(image, key), pub, tmp_path, 6)
    try:
        r = cli("flash", image, "--swarm", "--port", url, "--key", keyfile, "--image-version", "2",
                "--robots", "6", "--json")
    finally:
        out, _ = proc.communicate(timeout=60)
    assert r.returncode == 0, r.stderr
    d = result(r)
    assert KEYS <= set(d) and d["robots"] == d["verified"] == 6 and d["end"] == "done"
    assert d["radio_packets"] > d["image_packets"]
    # the swarm itself agrees: every robot holds the image, staged and verifying
    assert proc.returncode == 0 and "verified 6/6" in out, out


def test_port_robots_with_another_key_fail(image, tmp_path, swarm_host):
    from tripatrol.image import sign
    keyfile = str(tmp_path / "lab.key")
    key, _ = sign.keygen(keyfile)
    proc, url = _swarm_host(_signed(image, key), sign.public_of(bytes(range(32))), tmp_path, 3, loss="0")
    try:
        r = cli("flash", image, "--swarm", "--port", url, "--key", keyfile, "--image-version", "2")
    finally:
        proc.communicate(timeout=60)
    one_line_error(r, "incomplete: 3 of 3 robots did not verify", "3 idle", status=4)


def test_port_needs_a_key_and_an_answer(image, tmp_path):
    from tripatrol.image import sign
    one_line_error(cli("flash", image, "--swarm", "--port", "loop://", "--image-version", "2"), "--key")
    keyfile = str(tmp_path / "lab.key")
    sign.keygen(keyfile)
    # loop:// echoes what is sent: never a report window's end
    one_line_error(cli("flash", image, "--swarm", "--port", "loop://", "--key", keyfile,
                       "--image-version", "2", "--timeout", "0.5"), "did not end within 0.5 s")
    one_line_error(cli("flash", image, "--swarm", "--port", "loop://", "--key", keyfile,
                       "--fault", "forge@1"), "--fault", "--emulate")


def test_a_robot_whose_confirmation_was_lost_is_no_clean_verdict():
    """The verdict's words, its exit status and --json's ok agree: every
    robot holds the image, one robot's VERIFIED was never heard, the
    gateway's roll call ended without it: incomplete (exit 4), that robot
    named as holding the image all the same; never "every robot verified"."""
    import argparse

    from tripatrol.protocol import boot
    from tripatrol.reflash import session

    per = [{"robot": i, "state": "verified", "verified": True, "confirmed": i != 3, "page": 0,
            "version": 2} for i in range(5)]
    res = {"robots": 5, "verified": 5, "refused": 0, "rounds": 40, "seconds": 0.1, "radio_packets": 100,
           "image_packets": 80, "per_robot": per, "counters": {}, "end": "incomplete", "image": 1}
    args = argparse.Namespace(json=True, image="fw.bin", robots=1, loss=0.3, burst=None, scheme="rlnc",
                              seed=0, fault=[], running_version=1, key=None)
    prep = {"version": 2, "image": b"\0" * 64, "key_id": bytes(8),
            "plan": argparse.Namespace(fmap=boot.get().map("tpboot-lm3s8962"))}
    env = argparse.Namespace(name=ENV)
    outcome = session.report(args, env, MAPPING, prep, True, res)
    d, err = outcome.json, outcome.error
    assert outcome.status == session.EXIT_INCOMPLETE == 4
    assert d["ok"] is False and d["complete"] is False and d["verified"] == 4 and d["hold_image"] == 5
    assert "hold the image, but their VERIFIED was never heard (robot 3)" in err
    assert "every robot verified" not in err and "\n" not in err
