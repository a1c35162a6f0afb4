"""`tripatrol sweep` runs: a row per cell with the run's own metrics, CSV
and Parquet alike; failed cells recorded; resume; and a sweep killed with
SIGKILL at any moment loses only the cells that were running."""
import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from helpers.clirun import ROOT
from tripatrol.cli import main
from tripatrol.sweep import results, spec
from tripatrol.sweep.results import COLUMNS, DTYPES

MIXED = """\
mode = ["kernel", "emulate"]
env = "hardware16"
policy = ["lrv-v", "random"]
robots = [1, 2]
steps = 600
rounds = 300
loss = 0.05
move_rounds = 2
window = "half"
seeds = 2
"""


def _spec(tmp_path, text=MIXED, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _same(a, b):
    pd.testing.assert_frame_equal(a.drop(columns="seconds"), b.drop(columns="seconds"))


def _row(series):
    return {c: (None if pd.isna(v) else v.item() if hasattr(v, "item") else v) for c, v in series.items()}


def _sweep(capsys, *argv):
    rc = main(["sweep", *map(str, argv)])
    return rc, capsys.readouterr()


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    """The mixed sweep, run serially once into CSV and once into Parquet."""
    d = tmp_path_factory.mktemp("mixed")
    path = _spec(d)
    rcs = [main(["sweep", path, "-o", str(d / f"r.{ext}"), "--scheduler", "serial"]) for ext in ("csv", "parquet")]
    return {"dir": d, "spec": path, "rc": rcs, "csv": results.read(str(d / "r.csv")),
            "parquet": results.read(str(d / "r.parquet")), "cells": spec.load(path).cells}


def test_a_row_per_cell_with_the_runs_own_metrics(mixed):
    from tripatrol.env import resolve
    from tripatrol.sim import run_graph
    from tripatrol.sim.emulator import run_emulated
    assert mixed["rc"] == [0, 0]
    df = mixed["csv"]
    assert list(df.columns) == list(COLUMNS) and len(df) == len(mixed["cells"]) == 2 * 2 * 2 + 2 * 2 * 2
    assert {c: str(t) for c, t in df.dtypes.items()} == DTYPES
    assert list(df["cell"]) == [c["cell"] for c in mixed["cells"]]  # grid order
    assert df["error"].isna().all() and (df["seconds"] > 0).all()
    env = resolve("hardware16")
    k = df[df["mode"] == "kernel"]
    assert k["rounds"].isna().all() and k["loss"].isna().all() and k["mapping_robots"].isna().all()
    for _, row in k.iterrows():
        r = run_graph(env.graph, row["policy"], robots=int(row["robots"]), steps=600, window=(300, 600),
                      seed=int(row["seed"]))
        assert (row["max_refresh"], row["refresh_count"], row["lower_bound"]) == (
            r.max_refresh, r.refresh_count, r.lower_bound)
        assert row["mean_refresh"] == r.mean_refresh and row["max_refresh_moves"] == r.max_refresh
    e = df[df["mode"] == "emulate"]
    assert e["steps"].isna().all() and (e["loss"] == 0.05).all() and (e["move_rounds"] == 2).all()
    row = e.iloc[-1]
    r = run_emulated(env, row["policy"], robots=int(row["robots"]), rounds=300, seed=int(row["seed"]),
                     move_rounds=2, loss=0.05, window=(150, 300))
    assert (row["max_refresh"], row["mapping_robots"], row["moves"], row["lost"]) == (
        r.max_refresh, r.mapping_robots, r.messages["moves"], r.messages["lost"])
    assert row["rounds_per_move"] == r.rounds_per_move and row["ratio"] == r.ratio
    # the seed is the random policy's and the channel's: seeds differ
    rnd = df[(df["policy"] == "random") & (df["mode"] == "kernel") & (df["robots"] == 1)]
    assert rnd["mean_refresh"].nunique() == 2


def test_csv_and_parquet_hold_the_same_table(mixed):
    _same(mixed["csv"], mixed["parquet"])
    assert not os.path.exists(str(mixed["dir"] / "r.csv.journal"))


def test_an_existing_table_is_refused_without_resume(mixed, capsys):
    out = mixed["dir"] / "r.csv"
    before = out.read_bytes()
    rc, cap = _sweep(capsys, mixed["spec"], "-o", out, "--scheduler", "serial")
    assert rc == 2 and cap.err.count("\n") == 1
    assert "r.csv exists" in cap.err and "--resume" in cap.err
    assert out.read_bytes() == before
    # with --resume and nothing missing, nothing runs and the table stays
    rc, cap = _sweep(capsys, mixed["spec"], "-o", out, "--scheduler", "serial", "--resume")
    assert rc == 0 and "(0 run now, 16 already there)" in cap.out
    _same(results.read(str(out)), mixed["csv"])


def test_resume_after_a_partial_table_and_a_torn_journal(mixed, tmp_path, capsys):
    full = mixed["csv"]
    out = tmp_path / "r.csv"
    full.iloc[:5].to_csv(out, index=False)
    # two more finished cells in the journal, and the torn start of a third
    journal = results.journal_path(str(out))
    lines = [json.dumps(_row(full.iloc[i])) for i in (9, 11)]
    with open(journal, "w") as f:
        f.write("\n".join(lines) + '\n{"cell": "12')
    partial = results.read(str(out))
    assert len(partial) == 7 and set(partial["cell"]) == set(full["cell"].iloc[[0, 1, 2, 3, 4, 9, 11]])
    rc, cap = _sweep(capsys, mixed["spec"], "-o", out, "--scheduler", "serial", "--resume")
    assert rc == 0 and "(9 run now, 7 already there)" in cap.out, cap.out
    _same(results.read(str(out)), full)
    assert not os.path.exists(journal)


def test_a_failed_cell_is_recorded_and_run_again_on_resume(tmp_path, capsys, monkeypatch):
    from tripatrol.sweep import cell
    path = _spec(tmp_path, 'env = "paper193"\npolicy = "lrv-v"\nrobots = [1, 2, 3]\nsteps = 200\n')
    kernel = cell._kernel

    def broken(p):
        if p["robots"] == 2:
            raise RuntimeError("the C said no\nin two lines")
        return kernel(p)

    monkeypatch.setattr(cell, "_kernel", broken)
    out = tmp_path / "r.parquet"
    rc, cap = _sweep(capsys, path, "-o", out, "--scheduler", "serial")
    assert rc == 1
    assert cap.err.strip().splitlines()[-1] == "tripatrol: 1 of 3 cells failed: their error column says why"
    df = results.read(str(out))
    assert list(df["error"].fillna("")) == ["", "RuntimeError: the C said no in two lines", ""]
    assert df["max_refresh"].isna().tolist() == [False, True, False]
    monkeypatch.setattr(cell, "_kernel", kernel)
    rc, cap = _sweep(capsys, path, "-o", out, "--scheduler", "serial", "--resume")
    assert rc == 0 and "(1 run now, 2 already there)" in cap.out
    assert results.read(str(out))["error"].isna().all()


def test_the_table_goes_into_new_directories_but_not_into_a_file(tmp_path, capsys):
    path = _spec(tmp_path, 'env = "paper193"\npolicy = "lrv-v"\nrobots = 1\nsteps = 200\n')
    rc, cap = _sweep(capsys, path, "-o", tmp_path / "a" / "b" / "r.csv", "--scheduler", "serial")
    assert rc == 0 and len(results.read(str(tmp_path / "a" / "b" / "r.csv"))) == 1
    (tmp_path / "f").write_text("")
    rc, cap = _sweep(capsys, path, "-o", tmp_path / "f" / "r.csv", "--scheduler", "serial")
    assert rc == 2 and cap.err.startswith("tripatrol: error: cannot write ") and cap.err.count("\n") == 1


def test_a_bad_results_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "r.parquet"
    bad.write_text("not parquet")
    path = _spec(tmp_path, 'env = "paper193"\npolicy = "lrv-v"\nrobots = 1\nsteps = 200\n')
    rc, cap = _sweep(capsys, path, "-o", bad, "--scheduler", "serial", "--resume")
    assert rc == 2 and "not a readable parquet results table" in cap.err and cap.err.count("\n") == 1
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    with pytest.raises(Exception, match="not a tripatrol sweep results table"):
        results.read(str(other))


def test_sweep_plot_reads_the_table_and_calls_plot(mixed, tmp_path, capsys, monkeypatch):
    import tripatrol.sweep.plot as plot_mod
    seen = {}
    monkeypatch.setattr(plot_mod, "plot", lambda df, **kw: seen.update(df=df, **kw))
    png = tmp_path / "f.png"
    assert main(["sweep", "plot", str(mixed["dir"] / "r.parquet"), "--x", "robots", "--y", "max_refresh",
                 "--hue", "policy", "--facet", "mode", "--where", "seed=0", "-o", str(png)]) == 0
    _same(seen.pop("df"), mixed["parquet"])
    assert seen == {"x": "robots", "y": "max_refresh", "hue": "policy", "facet": "mode", "out": str(png),
                    "where": ["seed=0"]}
    for argv, words in ((["plot", "--x", "robots", "--y", "n", "-o", str(png)], ["name the results table"]),
                        (["plot", str(mixed["dir"] / "r.csv"), "--y", "n", "-o", str(png)], ["--x"]),
                        (["plot", str(tmp_path / "none.csv"), "--x", "a", "--y", "n", "-o", str(png)],
                         ["no such file"]),
                        (["plot", str(mixed["dir"] / "r.csv"), "--x", "robots", "--y", "n", "--resume",
                          "-o", str(png)], ["--resume"])):
        rc, cap = _sweep(capsys, *argv)
        assert rc == 2 and cap.err.count("\n") == 1 and all(w in cap.err for w in words), cap.err


KILL = """\
mode = "emulate"
env = "hardware16"
policy = ["lrv-v", "lfv-e", "random"]
robots = [1, 2, 3]
rounds = 2000
move_rounds = 1
loss = 0.05
seeds = 3
"""


def test_sigkill_then_resume_gives_the_uninterrupted_table(tmp_path, capsys):
    path = _spec(tmp_path, KILL)
    ref = tmp_path / "ref.parquet"
    assert main(["sweep", path, "-o", str(ref), "--scheduler", "serial"]) == 0
    capsys.readouterr()
    full = results.read(str(ref))
    out = tmp_path / "r.parquet"
    journal = results.journal_path(str(out))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [os.path.join(ROOT, "tests"),
                                                                     os.environ.get("PYTHONPATH")])))
    # folding every 0.05 s, so that the kill may also land in a fold; each
    # cell 0.05 s longer (outside its measured seconds), so that the cells
    # left after the 8th (a second or more) outlast this loop's read and kill
    proc = subprocess.Popen([sys.executable, "-c", "import tripatrol.sweep.results as r; r.FOLD_SECONDS = 0.05; "
                             "import time, tripatrol.sweep.cell as c; f = c.run_cell; "
                             "c.run_cell = lambda p: (time.sleep(0.05), f(p))[1]; "
                             "import sys; from tripatrol.cli import main; sys.exit(main(sys.argv[1:]))",
                             "sweep", path, "-o", str(out), "--scheduler", "serial"],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if (out.exists() or os.path.exists(journal)) and len(results.read(str(out))) >= 8:
                break
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert out.exists()  # folded at least once before the kill
    partial = results.read(str(out))
    assert 8 <= len(partial) < len(full)
    got = full.set_index("cell").loc[partial["cell"]].reset_index()
    _same(partial.reset_index(drop=True)[list(COLUMNS)], got[list(COLUMNS)])
    rc, cap = _sweep(capsys, path, "-o", out, "--scheduler", "serial", "--resume")
    assert rc == 0 and f"{len(full) - len(partial)} run now" in cap.out
    _same(results.read(str(out)), full)


def test_off_a_terminal_the_progress_is_a_line_per_tenth():
    import io
    import re

    from tripatrol.progress import ProgressBar
    buf = io.StringIO()
    bar = ProgressBar(45, "sweep", stream=buf, delay=0.0, unit="cells", lines=True, line_every=0.1)
    for i in range(45):
        bar.step(f"{i} failed, 2 running")
    bar.close()
    lines = buf.getvalue().splitlines()
    assert [int(re.match(r"sweep: (\d+)/45 cells at \d+ s: ", x).group(1)) for x in lines] == [
        5, 9, 14, 18, 23, 27, 32, 36, 41, 45]
    assert lines[-1].endswith(": 44 failed, 2 running")


def test_two_sweeps_never_write_one_table(tmp_path, capsys):
    path = _spec(tmp_path, 'env = "paper193"\npolicy = "lrv-v"\nrobots = 1\nsteps = 200\n')
    out = tmp_path / "r.csv"
    running = results.Writer(str(out))
    running.add({"cell": "0123456789abcdef", "mode": "kernel"})  # a sweep at work
    rc, cap = _sweep(capsys, path, "-o", out, "--scheduler", "serial", "--resume")
    assert rc == 2 and "another sweep is writing" in cap.err and cap.err.count("\n") == 1
    running.close()
    rc, cap = _sweep(capsys, path, "-o", out, "--scheduler", "serial", "--resume")
    assert rc == 0 and len(results.read(str(out))) == 2
