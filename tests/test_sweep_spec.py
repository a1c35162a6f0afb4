"""`tripatrol sweep`'s SPEC: the grid is the product of the axes, and every
bad spec is refused before any run, in one line that names the key."""
import os

import pytest

from helpers.clirun import cli, one_line_error
from tripatrol.cli import main
from tripatrol.errors import TripatrolError
from tripatrol.sweep import spec
from tripatrol.sweep.results import PARAMETERS


def test_the_grid_is_the_product_of_the_axes_seed_innermost():
    cells = spec.grid({"env": "paper193", "policy": ["lrv-v", "lfv-e"], "robots": [1, 2, 4],
                       "steps": [100, 200], "seeds": 3})
    assert len(cells) == 2 * 3 * 2 * 3
    assert [c["seed"] for c in cells[:4]] == [0, 1, 2, 0]
    assert [(c["policy"], c["robots"], c["steps"]) for c in cells[::3]][:3] == [
        ("lrv-v", 1, 100), ("lrv-v", 1, 200), ("lrv-v", 2, 100)]
    keys = {(c["policy"], c["robots"], c["steps"], c["seed"]) for c in cells}
    assert len(keys) == len(cells)
    # every cell has every parameter column, the emulator's unset for kernel cells
    for c in cells:
        assert set(c) == set(PARAMETERS) | {"cell"}
        assert c["mode"] == "kernel" and c["rounds"] is None and c["loss"] is None
        assert c["window"] == f"0:{c['steps']}"
    assert len({c["cell"] for c in cells}) == len(cells)


def test_cell_ids_are_stable_and_follow_the_parameters():
    a = spec.grid({"env": "paper193", "policy": "lrv-v", "robots": 2, "steps": 100, "seeds": [5]})
    b = spec.grid({"seeds": [5], "steps": 100, "robots": 2, "policy": "lrv-v", "env": "paper193"})
    assert a == b
    c = spec.grid({"env": "paper193", "policy": "lrv-v", "robots": 2, "steps": 100, "seeds": [6]})
    assert c[0]["cell"] != a[0]["cell"]
    # a window written out is the same cell as the default it spells
    d = spec.grid({"env": "paper193", "policy": "lrv-v", "robots": 2, "steps": 100, "seeds": [5],
                   "window": "0:100"})
    assert d[0]["cell"] == a[0]["cell"]


def test_modes_take_their_own_axes_and_defaults():
    cells = spec.grid({"mode": ["kernel", "emulate"], "env": "hardware16", "policy": "lrv-v", "robots": 1,
                       "steps": 1000, "rounds": [400, 800], "loss": [0, 0.1], "window": "half",
                       "seeds": [1, 2]})
    kernel = [c for c in cells if c["mode"] == "kernel"]
    emulate = [c for c in cells if c["mode"] == "emulate"]
    assert len(kernel) == 2 and len(emulate) == 2 * 2 * 2
    assert [c["seed"] for c in emulate[:4]] == [1, 2, 1, 2]  # innermost in every mode
    assert all(c["steps"] == 1000 and c["rounds"] is None and c["loss"] is None for c in kernel)
    assert all(c["window"] == "500:1000" for c in kernel)
    assert {(c["rounds"], c["loss"], c["window"]) for c in emulate} == {
        (400, 0.0, "200:400"), (800, 0.0, "400:800"), (400, 0.1, "200:400"), (800, 0.1, "400:800")}
    # no move time given: the speed `tripatrol sim --emulate` defaults to
    from tripatrol.sim.emulator import DEFAULT_SPEED
    assert all(c["speed"] == DEFAULT_SPEED and c["move_rounds"] is None and c["async"] is False
               for c in emulate)
    m = spec.grid({"mode": "emulate", "env": "hardware16", "policy": "lrv-v", "robots": 1, "rounds": 100,
                   "move_rounds": [1, 6], "add": "50:2", "burst": "0.1:0.5:0.9", "async": [False, True]})
    assert len(m) == 4 and all(c["speed"] is None and c["add"] == "50:2" for c in m)
    assert m[0]["burst"] == "0.1:0.5:0.9"


def _spec(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


BASE = 'env = "paper193"\npolicy = "lrv-v"\nrobots = 2\nsteps = 100\n'
EMU = 'mode = "emulate"\nenv = "hardware16"\npolicy = "lrv-v"\nrobots = 1\nrounds = 100\n'


@pytest.mark.parametrize("text, words", [
    (BASE + "seed = 3\n", ["unknown key 'seed'", "seeds"]),
    (BASE + "colour = 1\n", ["unknown key 'colour'"]),
    (BASE.replace('"lrv-v"', '["lrv-v", "nope"]'), ["policy = \"nope\"", "unknown policy"]),
    (BASE.replace('"paper193"', '"no-such-env"'), ["env = \"no-such-env\""]),
    (EMU + "steps = 100\n", ["steps", "mode = \"kernel\""]),
    (BASE + "rounds = 100\n", ["rounds", "mode = \"emulate\""]),
    (BASE + "loss = 0.1\n", ["loss", "mode = \"emulate\""]),
    (BASE.replace("robots = 2", "robots = 0"), ["robots = 0", "at least 1"]),
    (BASE.replace("robots = 2", 'robots = "2"'), ["robots = \"2\"", "integer"]),
    (BASE.replace("robots = 2", "robots = [2, 500]"), ["cell", "robots=500", "500 robots"]),
    (BASE.replace("robots = 2", "robots = [2, 2]"), ["robots", "twice"]),
    (BASE + 'window = "5:5"\n', ["'5:5' is empty"]),
    (BASE + 'window = "0:999"\n', ["window (0, 999]", "outside the run"]),
    (BASE + 'window = "soon"\n', ["window = \"soon\"", "A:B"]),
    (BASE + "seeds = 0\n", ["seeds = 0"]),
    (BASE.replace("steps = 100\n", ""), ["steps: missing"]),
    (EMU + "loss = 1.5\n", ["loss = 1.5", "probability"]),
    (EMU + "move_rounds = 2\nspeed = 0.1\n", ["move_rounds and speed"]),
    (EMU + 'add = "50:0"\n', ["add = \"50:0\""]),
    (EMU + "async = 1\n", ["async = 1", "true or false"]),
    (EMU.replace("rounds = 100", "rounds = 100000000000"), ["cell", "rounds"]),
    ("env = \n", ["not TOML"]),
    (BASE + "[emulator]\nloss = 0.1\n", ["unknown key 'emulator'", "top level"]),
])
def test_a_bad_spec_is_one_line_and_exit_2_and_nothing_is_written(tmp_path, capsys, text, words):
    path = _spec(tmp_path, text)
    out = tmp_path / "r.csv"
    assert main(["sweep", path, "-o", str(out), "--scheduler", "serial"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tripatrol: error: {path}: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, (w, err)
    assert os.listdir(tmp_path) == ["s.toml"]  # no RESULTS, no journal


@pytest.mark.parametrize("argv, words", [
    (["-o", "r.txt"], [".parquet or .csv"]),
    (["-o", "r.csv", "--scheduler", "lokal"], ["--scheduler", "'lokal' is not a scheduler"]),
    (["-o", "r.csv", "--scheduler", "local:0"], ["local:N", "N >= 1"]),
    (["-o", "r.csv", "--scheduler", "tcp://nohost"], ["tcp://HOST:PORT"]),
    (["-o", "r.csv", "--x", "robots"], ["--x", "sweep plot"]),
    ([], ["-o/--output"]),
])
def test_bad_arguments_are_one_line(tmp_path, argv, words):
    path = _spec(tmp_path, BASE)
    argv = [a if a not in ("r.txt", "r.csv") else str(tmp_path / a) for a in argv]
    one_line_error(cli("sweep", path, *argv), *words)


def test_a_missing_spec_is_one_line(tmp_path, capsys):
    assert main(["sweep", str(tmp_path / "none.toml"), "-o", str(tmp_path / "r.csv")]) == 2
    err = capsys.readouterr().err
    assert "cannot read the sweep spec" in err and err.count("\n") == 1


def test_the_example_spec_is_valid():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    sweep = spec.load(os.path.join(root, "docs", "sweep-example.toml"))
    assert len(sweep.cells) > 1


def test_help_explains_both_forms():
    r = cli("sweep", "--help")
    assert r.returncode == 0
    assert "tripatrol sweep SPEC -o RESULTS" in r.stdout and "tripatrol sweep plot RESULTS" in r.stdout
    assert "--scheduler" in r.stdout and "--resume" in r.stdout and "--hue" in r.stdout


def test_grid_errors_are_tripatrol_errors():
    with pytest.raises(TripatrolError, match="unknown key"):
        spec.grid({"nope": 1})
