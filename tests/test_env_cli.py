"""`tripatrol env ...` and `tripatrol sim --env`: output, files, pictures, errors."""
import json
import os
import struct
import subprocess

import pytest

from tripatrol.cli import main
from tripatrol.env import build

DATA = os.path.join(os.path.dirname(__file__), "data")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, ".venv", "bin", "tripatrol")


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TRIPATROL_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def png_size(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "a PNG file"
    assert data[12:16] == b"IHDR"
    w, h = struct.unpack(">II", data[16:24])
    return len(data), w, h


def err_line(capsys):
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_list(capsys):
    assert main(["env", "list"]) == 0
    out = capsys.readouterr().out
    for name in ("paper193", "hardware16", "rooms", "corridor", "open:N", "random:SEED:N", "chain4:K"):
        assert name in out


def test_info_paper193(capsys):
    assert main(["env", "info", "paper193"]) == 0
    out = capsys.readouterr().out
    assert "triangles         193" in out
    assert "dual diameter" in out and "degree histogram" in out
    assert "ownership         ok" in out
    assert main(["env", "info", "hardware16", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["robots"] == 16 and info["max_degree"] <= 3 and info["ownership_violations"] == []
    assert sum(info["degree_histogram"].values()) == info["triangles"]


def test_build_and_info_file(tmp_path, capsys):
    path = tmp_path / "rooms.json"
    assert main(["env", "build", "rooms", "-o", str(path)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert main(["env", "info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["triangles"] == build("rooms").n


def test_build_region_file(tmp_path, capsys):
    out = tmp_path / "l.json"
    assert main(["env", "build", os.path.join(DATA, "region_l.json"), "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["env", "info", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["name"] == "l-shape" and info["holes"] == 1
    assert info["longest_side"] <= 0.7 * (1 + 1e-9)
    assert info["min_angle"] >= 20 - 1e-6
    assert info["ownership_violations"] == []


def test_build_ros_graph(tmp_path, capsys):
    out = tmp_path / "tiny.json"
    assert main(["env", "build", os.path.join(DATA, "tiny.graph"), "-o", str(out)]) == 0
    obj = json.loads(out.read_text())
    assert obj["arc_costs"][0] == [20, 30]
    assert main(["sim", "--env", os.path.join(DATA, "tiny.graph"), "--policy", "lrv-v",
                 "--starts", "0", "--steps", "20", "--json"]) == 0
    capsys.readouterr()


def test_sim_env_name_and_file(tmp_path, capsys):
    assert main(["sim", "--env", "chain4:3", "--policy", "lrv-v", "--starts", "0", "--steps", "500", "--json"]) == 0
    a = json.loads(capsys.readouterr().out)
    path = tmp_path / "c.json"
    assert main(["env", "build", "chain4:3", "-o", str(path)]) == 0
    capsys.readouterr()
    assert main(["sim", "--env", str(path), "--policy", "lrv-v", "--starts", "0", "--steps", "500", "--json"]) == 0
    b = json.loads(capsys.readouterr().out)
    assert a == b
    assert len(a["per_vertex_max_refresh"]) == 12
    # --graph still works, and is exclusive with --env
    assert main(["sim", "--graph", str(path), "--policy", "lrv-v", "--starts", "0", "--steps", "500", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == a
    with pytest.raises(SystemExit) as e:
        main(["sim", "--graph", str(path), "--env", "rooms", "--policy", "lrv-v", "--robots", "1", "--steps", "5"])
    assert e.value.code == 2


def test_show_and_heat(tmp_path, capsys):
    png = tmp_path / "env.png"
    assert main(["env", "show", "paper193", "-o", str(png)]) == 0
    size, w, h = png_size(png)
    assert size > 20000 and w > 300 and h > 300
    capsys.readouterr()
    res = tmp_path / "res.json"
    assert main(["sim", "--env", "paper193", "--policy", "lfv-e", "--robots", "2", "--steps", "4000", "--json"]) == 0
    res.write_text(capsys.readouterr().out)
    heat = tmp_path / "heat.png"
    assert main(["env", "show", "paper193", "-o", str(heat), "--heat", str(res)]) == 0
    size2, w2, h2 = png_size(heat)
    assert size2 > 20000 and w2 > 300
    assert heat.read_bytes() != png.read_bytes()
    # an adjacency-only environment and a .graph map are drawn from a layout / positions
    g = tmp_path / "g.json"
    g.write_text(json.dumps({"adjacency": [[1, 2], [0, 2], [0, 1, 3], [2]]}))
    for src in (str(g), os.path.join(DATA, "tiny.graph")):
        out = tmp_path / "g.png"
        assert main(["env", "show", src, "-o", str(out), "--force"]) == 0
        assert png_size(out)[0] > 2000
    capsys.readouterr()
    # a heat file of the wrong size
    assert main(["env", "show", "rooms", "-o", str(tmp_path / "x.png"), "--heat", str(res)]) == 2
    assert "vertices but the environment has" in err_line(capsys)


@pytest.mark.parametrize("argv,message", [
    (["env", "info", "nowhere"], "unknown environment 'nowhere'"),
    (["env", "info", "open:abc"], "must be an integer"),
    (["env", "info", "missing.json"], "no such file"),
    (["env", "show", "rooms", "-o", "out.bmp"], "unknown picture format"),
    (["env", "growth", "nosuch", "--policy", "lrv-v", "--k", "1..3"], "unknown family"),
    (["env", "growth", "chain4", "--policy", "lrv-v", "--k", "3..1"], "A <= B"),
    (["env", "growth", "chain4", "--policy", "zzz", "--k", "1..3"], "unknown policy"),
    (["sim", "--env", "nowhere", "--policy", "lrv-v", "--robots", "1", "--steps", "5"], "unknown environment"),
])
def test_errors(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    line = err_line(capsys)
    assert line.startswith("tripatrol: error: ") and message in line


BAD_REGIONS = [
    ({"outer": [[0, 0], [2, 2], [2, 0], [0, 2]], "max_side": 1}, "the outline intersects itself"),
    ({"outer": [[0, 0], [4, 0], [4, 4], [0, 4]], "holes": [[[5, 5], [6, 5], [6, 6]]], "max_side": 1},
     "hole 0 lies outside the region"),
    ({"outer": [[0, 0], [4, 0], [4, 4], [0, 4]],
      "holes": [[[1, 1], [2, 1], [2, 2], [1, 2]], [[1.5, 1.5], [3, 1.5], [3, 3]]], "max_side": 1},
     "hole 1 overlaps hole 0"),
    ({"outer": [[0, 0], [1, 1], [2, 2]], "max_side": 1}, "degenerate"),
    ({"outer": [[0, 0], [100, 0], [100, 100], [0, 100]], "max_side": 0.01}, "cannot be met"),
    ({"outer": [[0, 0], [4, 0], [4, 4], [0, 4]]}, "maximum side length"),
    ({"outer": "square", "max_side": 1}, "expected a list of [x, y] corners"),
]


@pytest.mark.parametrize("obj,message", BAD_REGIONS)
def test_bad_region_files(obj, message, tmp_path, capsys):
    p = tmp_path / "r.json"
    p.write_text(json.dumps(obj))
    assert main(["env", "build", str(p)]) == 2
    line = err_line(capsys)
    assert message in line and str(p) in line


def test_malformed_env_file(tmp_path, capsys):
    p = tmp_path / "e.json"
    p.write_text(json.dumps({"format": "tripatrol-env/1", "adjacency": [[1], [0]], "owners": [0, 0]}))
    assert main(["env", "info", str(p)]) == 2
    assert "\"owners\" given without \"triangles\"" in err_line(capsys)
    p.write_text("[1, 2")
    assert main(["env", "info", str(p)]) == 2
    assert "not valid JSON" in err_line(capsys)


@pytest.mark.parametrize("argv,message", [
    (["env", "info", "nowhere"], "unknown environment"),
    (["env", "build", os.path.join(DATA, "bad_region.json")], "intersects itself"),
])
def test_no_traceback_through_the_command(argv, message, tmp_path):
    (tmp_path / "dummy").write_text("")
    if not os.path.exists(EXE):
        pytest.skip("the .venv command is not built")
    p = subprocess.run([EXE, *argv], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "TRIPATROL_CACHE": str(tmp_path)})
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]
