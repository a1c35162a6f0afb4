"""`tripatrol sim --emulate --physics` as a user runs it: the summary, the
JSON, the pictures of the driven paths and the animation, and bad input
(one line, exit 2)."""
import json
import shutil

import numpy as np
import pytest
from PIL import Image

from helpers.clirun import run_main
from tripatrol.sim.pictures import idleness_at

BASE = ["sim", "--env", "hardware16", "--emulate", "--policy", "lfv-e"]


def test_summary_pictures_and_animation(tmp_path, capsys):
    png, gif = tmp_path / "run.png", tmp_path / "run.gif"
    assert run_main(BASE + ["--robots", "2", "--rounds", "120", "--physics", "-o", str(png),
                            "--animate", str(gif)]).code == 0
    out = capsys.readouterr().out
    for field in ("moves driven", "move time", "time ~ geometry", "contacts", "paths", "animation"):
        assert field in out
    with Image.open(png) as im:
        assert im.size[0] > 500 and im.size[1] > 400
        px = np.asarray(im.convert("RGB"), dtype=int)
        coloured = (np.abs(px[..., 0] - px[..., 2]) > 60).sum()  # the paths: tab10 blue, orange
        assert coloured > 1000
    with Image.open(gif) as im:
        assert im.n_frames == 121


def test_json_carries_the_moves(capsys):
    assert run_main(BASE + ["--robots", "1", "--rounds", "100", "--physics", "--cruise", "250",
                            "--faults", "0.1:0.1:2", "--json"]).code == 0
    d = json.loads(capsys.readouterr().out)
    p = d["physics"]
    assert p["cruise_mms"] == 250 and p["moves"] > 5
    assert p["counters"]["phantom_bumps"] > 0
    assert d["move_rounds"] is None


def test_faster_cruise_shorter_moves(capsys):
    times = {}
    for v in (100, 280):
        assert run_main(BASE + ["--robots", "1", "--rounds", "300", "--physics", "--cruise", str(v),
                                "--json"]).code == 0
        times[v] = json.loads(capsys.readouterr().out)["physics"]["duration_rounds"]["mean"]
    assert times[280] < 0.8 * times[100]


def test_idleness_counts_from_the_last_visit():
    arr = np.array([[0, 0, 1], [3, 0, 2], [5, 0, 1]])
    idle = idleness_at(arr, 3, np.array([0, 4, 6]))
    assert idle.tolist() == [[0, 0, 0], [4, 4, 1], [6, 1, 3]]


@pytest.mark.parametrize("extra,message", [
    (["-o", "x.png"], "--output goes with --physics"),
    (["--animate", "x.gif"], "--animate goes with --physics"),
    (["--cruise", "100"], "--cruise goes with --physics"),
    (["--physics", "--move-rounds", "3"], "drop --move-rounds"),
    (["--physics", "-o", "x.bmp"], "unknown picture format"),
    (["--physics", "--animate", "x.avi"], "unknown animation format"),
    (["--physics", "--animate", "/no/such/dir/x.gif"], "no such directory"),
    (["--physics", "--faults", "0.1"], "not BUMP:LOSE"),
    (["--physics", "--faults", "0.1:2"], "probability"),
    (["--physics", "--faults", "0.1:0.1:0"], "1..255"),
    (["--physics", "--cruise", "0"], "--cruise"),
])
def test_bad_physics_arguments(tmp_path, capsys, monkeypatch, extra, message):
    monkeypatch.chdir(tmp_path)
    code = run_main(BASE + ["--robots", "1", "--rounds", "20"] + extra).code
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1


def test_mp4_where_ffmpeg_is_else_one_line(tmp_path, capsys):
    mp4 = tmp_path / "x.mp4"
    code = run_main(BASE + ["--robots", "1", "--rounds", "20", "--physics", "--animate", str(mp4)]).code
    if shutil.which("ffmpeg"):
        assert code == 0 and mp4.stat().st_size > 1000
    else:
        assert code == 2 and "needs ffmpeg" in capsys.readouterr().err


def test_physics_without_emulate(capsys):
    code = run_main(["sim", "--env", "hardware16", "--policy", "lfv-e", "--robots", "1", "--steps", "5",
                     "--physics"]).code
    assert code == 2 and "add --emulate" in capsys.readouterr().err
