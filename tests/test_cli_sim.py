"""`tripatrol sim` as a user runs it: output, JSON, trace, and bad input."""
import json
import os
import subprocess
import sys

import pytest

from helpers.clirun import run_main
from spec_examples import CYCLE6_CHORD, PATH4
from tripatrol.cli import main


@pytest.fixture
def path4(tmp_path):
    p = tmp_path / "path4.json"
    p.write_text(json.dumps({"adjacency": PATH4}))
    return str(p)


@pytest.fixture
def cycle6(tmp_path):
    p = tmp_path / "cycle6.json"
    p.write_text(json.dumps({"adjacency": CYCLE6_CHORD}))
    return str(p)


def test_json_output_has_the_documented_keys(cycle6, capsys):
    assert main(["sim", "--graph", cycle6, "--policy", "lfv-v", "--starts", "0,3",
                 "--steps", "30", "--window", "10:30", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("max_refresh", "mean_refresh", "lower_bound", "n", "robots", "steps", "policy"):
        assert key in out
    assert out["max_refresh"] == 5 and out["n"] == 6 and out["robots"] == 2
    assert out["lower_bound"] == 3 and out["window"] == [10, 30]
    assert len(out["per_vertex_max_refresh"]) == 6


def test_table_output(path4, capsys):
    assert main(["sim", "--graph", path4, "--policy", "lfv-v", "--starts", "0", "--steps", "12"]) == 0
    out = capsys.readouterr().out
    assert "max refresh" in out and "lower bound" in out and "ratio" in out
    line = next(l for l in out.splitlines() if l.startswith("max refresh"))
    assert line.split()[-2:] == ["8", "steps"]


def test_robots_spread(cycle6, capsys):
    main(["sim", "--graph", cycle6, "--policy", "lrv-v", "--robots", "2", "--steps", "5", "--json"])
    assert json.loads(capsys.readouterr().out)["starts"] == [0, 3]


def test_trace_file(path4, tmp_path, capsys):
    trace = tmp_path / "trace.jsonl"
    main(["sim", "--graph", path4, "--policy", "lfv-v", "--starts", "0", "--steps", "12",
          "--trace", str(trace), "--json"])
    lines = [json.loads(l) for l in trace.read_text().splitlines()]
    assert [l["t"] for l in lines] == list(range(13))
    assert [l["positions"][0] for l in lines] == [0, 1, 2, 3, 2, 1, 0, 1, 0, 1, 2, 3, 2]


@pytest.mark.parametrize("argv,message", [
    (["--policy", "nope", "--starts", "0", "--steps", "5"], "unknown policy 'nope'"),
    (["--policy", "lrv-v", "--starts", "7", "--steps", "5"], "start vertex 7 is out of range"),
    (["--policy", "lrv-v", "--starts", "0", "--steps", "-3"], "must be at least 1"),
    (["--policy", "lrv-v", "--starts", "0", "--steps", "5", "--window", "3:9"], "outside the run"),
    (["--policy", "lrv-v", "--starts", "0,x", "--steps", "5"], "not a comma-separated list"),
    (["--policy", "lrv-v", "--starts", "0", "--steps", "5", "--window", "3"], "not a window"),
    (["--policy", "lrv-v", "--robots", "0", "--steps", "5"], "must be at least 1"),
    (["--policy", "lrv-v", "--steps", "5"], "one of the arguments --starts --robots is required"),
])
def test_bad_arguments_exit_2_with_one_line(path4, capsys, argv, message):
    code = run_main(["sim", "--graph", path4] + argv).code
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("adjacency,message", [
    ([[1], [0, 4]], "neighbour 4 is out of range"),
    ([[1], []], "asymmetric adjacency"),
    ([[0]], "self-loop"),
    ([[1, 1], [0]], "duplicate neighbour"),
    ([], "the graph is empty"),
])
def test_bad_graph_files_exit_2(tmp_path, capsys, adjacency, message):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"adjacency": adjacency}))
    assert run_main(["sim", "--graph", str(p), "--policy", "lrv-v", "--starts", "0", "--steps", "5"]).code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_no_traceback_from_the_installed_command(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text("{ not json")
    exe = os.path.join(os.path.dirname(sys.executable), "tripatrol")
    proc = subprocess.run([exe, "sim", "--graph", str(p),
                           "--policy", "lrv-v", "--starts", "0", "--steps", "5"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("tripatrol: error: ") and "not valid JSON" in proc.stderr


def test_compare_names_its_graph_plainly_and_demo_is_make_demo_only(capsys):
    """`tripatrol compare` (every policy on the built-in grid) is named apart
    from `make demo`, and says what its graph is instead of printing a name
    no option takes."""
    from tripatrol.cli import main
    assert main(["compare", "--steps", "400", "--robots", "1"]) == 0
    out = capsys.readouterr().out
    assert "10 x 10 grid" in out and "grid:" not in out
    for policy in ("lrv-v", "lfv-v", "lrv-e", "lfv-e"):
        assert policy in out
    try:
        rc = main(["demo"])
    except SystemExit as e:
        rc = e.code
    assert rc == 2
