"""The worst-case search: a short run, its saved instance re-run exactly."""
import json

import pytest

from tripatrol.cli import main
from tripatrol.env import check_ownership, load_env_file, mesh
from tripatrol.worstcase.search import connected_subsets, is_region, kite_grid, search


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TRIPATROL_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def test_subsets_are_regions():
    pts, tris = kite_grid(2, 1)
    sizes = {}
    for size, idx in connected_subsets(tris, len(pts), 8):
        sizes[size] = sizes.get(size, 0) + 1
        assert is_region(tris[list(idx)], len(pts))
    assert sizes[8] == 1  # the whole template
    # S of square 0 and S of square 1 meet only at a robot: not a region
    assert len(set(tris[1]) & set(tris[5])) == 1
    assert not is_region(tris[[1, 5]], len(pts))
    # a fan around a robot, with one triangle missing, is a region; two
    # opposite triangles of the fan joined through the rest are too
    assert is_region(tris[[0, 1, 3]], len(pts))


def test_search_is_deterministic_and_reproducible(tmp_path, capsys):
    out = tmp_path / "wc.json"
    argv = ["worstcase", "--policy", "lfv-v", "--triangles", "10", "--budget", "60",
            "--max-evals", "600", "--seed", "3", "-o", str(out), "--json"]
    assert main(argv) == 0
    first = json.loads(capsys.readouterr().out)
    saved = out.read_text()
    assert main(argv) == 2  # the saved instance is not overwritten without --force
    capsys.readouterr()
    assert main(argv + ["--force"]) == 0
    second = json.loads(capsys.readouterr().out)
    for k in ("max_refresh", "starts", "steps", "window", "n", "evaluations"):
        assert first[k] == second[k]
    assert json.loads(out.read_text())["adjacency"] == json.loads(saved)["adjacency"]

    env = load_env_file(out)
    w = env.extra["worstcase"]
    assert w["policy"] == "lfv-v" and w["max_refresh"] == first["max_refresh"]
    assert env.n <= 10 and check_ownership(env) == []
    assert mesh.angles_deg(env.points, env.triangles).min() >= 20 - 1e-6
    assert int(env.graph.degrees.max()) <= 3 and env.graph.is_connected()
    a, b = w["window"]
    assert main(["sim", "--env", str(out), "--policy", w["policy"],
                 "--starts", ",".join(map(str, w["starts"])), "--steps", str(w["steps"]),
                 "--window", f"{a}:{b}", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["max_refresh"] == w["max_refresh"]
    # the window starts at the first cover
    assert a == w["cover_time"]


def test_lrv_v_stays_within_the_vertex_ant_walk_bound():
    res = search("lrv-v", 12, budget=60, max_evals=800, seed=1)
    for n, b in res.searched["best_by_n"].items():
        assert b["max_refresh"] <= 2 * int(n) * b["d"], (n, b)
    assert res.searched["exhaustive"]["complete_up_to"] >= 4


def test_printed_report(tmp_path, capsys):
    out = tmp_path / "w.json"
    assert main(["worstcase", "--policy", "lrv-e", "--triangles", "6", "--budget", "30",
                 "--max-evals", "150", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "max refresh / (n*d)" in text and "reproduce with: tripatrol sim --env" in text


@pytest.mark.parametrize("argv,message", [
    (["worstcase", "--policy", "lrv-v", "--triangles", "1"], "at least 2"),
    (["worstcase", "--policy", "nope", "--triangles", "5"], "unknown policy"),
    (["worstcase", "--policy", "lrv-v", "--triangles", "5", "--budget", "0"], "must be positive"),
])
def test_errors(argv, message, capsys):
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse's own check of the option
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_triangles_n_gives_an_instance_of_n_triangles(tmp_path, capsys):
    """The README's example, on a fixed number of scored instances: the
    normalised objective favours small graphs, so a search over every size
    ends on 2 triangles; `--triangles 20` asks for 20."""
    out = tmp_path / "worst.json"
    assert main(["worstcase", "--policy", "lrv-v", "--triangles", "20", "--budget", "60",
                 "--max-evals", "300", "-o", str(out), "--json"]) == 0
    w = json.loads(capsys.readouterr().out)
    assert w["n"] == 20
    env = load_env_file(out)
    assert env.n == 20 and check_ownership(env) == []
    assert mesh.angles_deg(env.points, env.triangles).min() >= 20 - 1e-6
    assert w["max_refresh"] > 2 * w["dual_diameter"]  # more than a walk there and back
    a, b = w["window"]
    assert main(["sim", "--env", str(out), "--policy", "lrv-v", "--starts", ",".join(map(str, w["starts"])),
                 "--steps", str(w["steps"]), "--window", f"{a}:{b}", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["max_refresh"] == w["max_refresh"]


def test_up_to_lists_every_size_and_saves_the_asked_one(tmp_path, capsys):
    out = tmp_path / "upto.json"
    assert main(["worstcase", "--policy", "lrv-v", "--triangles", "7", "--up-to", "--budget", "60",
                 "--max-evals", "300", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "the best of each size" in text
    assert load_env_file(out).n == 7
