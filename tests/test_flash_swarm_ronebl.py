"""`tripatrol flash --swarm --via ronebl`: a swarm programmed by the r-one's
own loader over its radio, through the command line: from a simulated
r-one on a port with simulated robots behind its radio (rone-host
--swarm), and in the emulated swarm (--emulate); what ronebl's console
tells (tripatrol.reflash.ronebl.HostConsole) against what happened."""
from __future__ import annotations

import json

import pytest

from helpers.build_needs import make
from helpers.clirun import cli, one_line_error
from helpers.ronehost import RoneHost
from test_image import RONE, image_bytes
from tripatrol.reflash import ronebl


@pytest.fixture(scope="module")
def images(tmp_path_factory):
    d = tmp_path_factory.mktemp("img")
    old = bytearray(image_bytes(RONE, size=20000))
    for i in range(0x200, len(old), 3):
        old[i] ^= 0x5A
    new = image_bytes(RONE, size=30000)
    (d / "new.bin").write_bytes(new)
    return str(d / "new.bin"), bytes(old), new


def test_through_the_robot_on_the_cable(tmp_path, images):
    make("build/boot/rone-host-asan")
    new_path, old, new = images
    with RoneHost(str(tmp_path / "flash.bin"), "--swarm", "6", "--hello-ms", "300", flash=old) as robot:
        r = cli("flash", new_path, "--swarm", "--via", "ronebl", "--port", robot.url, "--ids", "1-6",
                "--json", timeout=120)
        assert r.returncode == 0, r.stderr
        res = json.loads(r.stdout)
        stages = [s["stage"] for s in res["stages"]]
        assert stages == ["listen", "command", "banner", "xmodem", "rebooted", "command", "banner",
                          "dialogue", "rebooting"]
        assert res["stages"][5]["sent"] == "bh"
        assert [p["robot"] for p in res["per_robot"]] == [1, 2, 3, 4, 5, 6]
        # what ronebl tells: robot 1 asked for the segments, the others listened in
        assert res["per_robot"][0]["outcome"] == "silent after replies"
        assert res["per_robot"][0]["segments"] == list(range(8))
        assert all(p["outcome"] == "never answered" for p in res["per_robot"][1:])
        assert "prints nothing when a robot finishes" in res["cannot_tell"]
        robot.wait_for("power cycle")
        assert "host subnet=1 ids=1-6" in robot.lines()
        # what happened: every robot holds the cable robot's program area
        assert [ln for ln in robot.lines() if ln.startswith("robot ")] == \
            [f"robot {i} finished matches=1" for i in range(1, 7)]


def _emulate(path: str, *extra: str):
    r = cli("flash", path, "--swarm", "--via", "ronebl", "--emulate", "--env", "hardware16", "--json", *extra)
    assert "Traceback" not in r.stderr, r.stderr
    return r, json.loads(r.stdout)


def test_emulated_sixteen_robots_without_loss(images):
    new_path, _, _ = images
    r, res = _emulate(new_path, "--robots", "1")
    assert r.returncode == 0, r.stderr
    assert res["robots"] == 17 and res["finished"] == 17 and res["truth"] == {"finished": 17}
    assert res["sent"]["program_time"] == 75 and res["sent"]["reboot"] == 50
    assert res["sent"]["crc_table"] == 50 * 9
    assert res["image_packets"] == res["segments_differ"] * 147
    assert res["sent"]["segments"] == res["image_packets"]   # each segment once: the others listen in
    assert all(p["told"] in ("silent after replies", "never answered") for p in res["per_robot"])


def test_emulated_thirty_percent_loss(images):
    new_path, _, _ = images
    r, res = _emulate(new_path, "--loss", "0.3", "--seed", "2")
    per = res["per_robot"]
    assert res["finished"] == sum(p["truth"] == "finished" for p in per)
    assert res["finished"] + sum(v for k, v in res["truth"].items() if k != "finished") == 17
    # a finished robot holds the host's program area; an unfinished one does not, stays in ronebl
    assert all(p["matches"] == (p["truth"] == "finished") for p in per)
    assert res["radio_per_image_packet"] > 1.5
    if res["finished"] == 17:
        assert r.returncode == 0
    else:
        assert r.returncode == 2 and "were not programmed" in r.stderr
    # ronebl's console said "timed out" exactly for robots it gave up
    assert {p["robot"] for p in per if p["told"] == "timed out"} <= {p["robot"] for p in per
                                                                   if p["truth"] != "finished"}


def test_bad_options(images, tmp_path):
    new_path, _, _ = images
    one_line_error(cli("flash", new_path, "--via", "ronebl", "--port", "loop://"), "go with --swarm")
    one_line_error(cli("flash", new_path, "--swarm", "--via", "ronebl", "--emulate", "--env", "hardware16",
                       "--ids", "9-3"), "end is below the start")
    one_line_error(cli("flash", new_path, "--swarm", "--via", "ronebl", "--emulate", "--env", "hardware16",
                       "--subnet", "4"), "0..3")
    one_line_error(cli("flash", new_path, "--swarm", "--ids", "1-3", "--emulate", "--env", "hardware16"),
                   "options of --via ronebl")
    one_line_error(cli("flash", new_path, "--swarm", "--via", "ronebl", "--port", "loop://", "--loss", "0.1"),
                   "not an option of --via ronebl")


def test_the_console_as_ronebl_prints_it(images):
    """The stand-in's own console text, parsed."""
    _, _, new = images
    chunks = []
    res = ronebl.run_swarm(new, 4, loss=0.0, seed=1, ids=(1, 5), on_text=chunks.append)
    c = ronebl.HostConsole()
    for ch in chunks:
        c.feed(ch)
    assert c.done and [e for e in c.events if e[0] == "phase"][0] == ("phase", "local_crc")
    assert [r["robot"] for r in c.per_robot()] == [1, 2, 3, 4, 5]
    assert c.per_robot()[4]["outcome"] == "never answered" and c.per_robot()[4]["queries"] == 7
    assert c.segments_sent * 147 == res["sent"]["segments"]
    assert res["sent"]["query"] == sum(r["queries"] for r in c.per_robot())
    assert ronebl.dialogue(2, (3, 9)) == "2\r3\r9\r" and ronebl.dialogue(None, None) == "\r\r\r"


@pytest.mark.parametrize("loss, seed", [(0.0, 1), (0.3, 1), (0.5, 0)])
def test_sixteen_robots_who_finished_who_timed_out(images, loss, seed):
    """16 robots: the truth of each against what ronebl's console said."""
    _, _, new = images
    res = ronebl.run_swarm(new, 16, loss=loss, seed=seed)
    truth = {p["robot"]: p["truth"] for p in res["per_robot"]}
    told = {p["robot"]: p["outcome"] for p in res["console"].per_robot()}
    assert sorted(told) == list(range(1, 17))
    finished = [i for i, t in truth.items() if t == "finished"]
    timed_out = [i for i, o in told.items() if o == "timed out"]
    if loss == 0.0:
        assert len(finished) == 16 and not timed_out
        assert res["sent"]["segments"] == res["image_packets"]
    if loss == 0.3:
        assert len(finished) >= 14 and not timed_out
    if loss == 0.5:
        assert timed_out, "at 50 % loss this seed has a robot ronebl gives up"
    # a robot ronebl gave up never finished, and one that finished was never given up
    assert all(truth[i] == "unfinished" for i in timed_out)
    # finished or not, a robot that answered then fell silent looks the same to the host
    silent = {told[i] for i in finished}
    assert silent <= {"silent after replies", "never answered"}
    assert res["radio_packets"] == sum(res["sent"].values())
