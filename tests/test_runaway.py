"""Work that could grow without bound is refused up front, counted from
what was asked, never by doing it: a sweep's grid (from its axes'
lengths, before any value is parsed or any cell made), a local cluster's
workers (by the machine), a kernel run and its trace (by robot steps, as
the emulator is bounded).  A long run shows that it runs, also off a
terminal.  Ctrl-C during a run on a local cluster prints no dask error and
leaves no child behind."""
from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time

import pytest

from tripatrol import engine
from tripatrol.cli import main
from tripatrol.errors import TripatrolError
from tripatrol.sweep import spec


def _one_line(capsys, argv, *words):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and err.startswith("tripatrol: error: "), err
    for w in words:
        assert w in err, (w, err)


# ---- a sweep's grid -----------------------------------------------------------------------------
@pytest.fixture
def no_cells(monkeypatch):
    """Fail the test if a value is parsed or a cell is made."""
    def boom(*a, **k):
        raise AssertionError("the grid was built to be counted")
    monkeypatch.setattr(spec, "_axis", boom)
    monkeypatch.setattr(spec, "_check_cell", boom)


@pytest.mark.parametrize("data, cells", [
    ({"env": "paper193", "policy": ["lrv-v", "lfv-v"], "robots": list(range(1, 11)), "steps": 1000,
      "seeds": 10 ** 9}, 2 * 10 * 10 ** 9),
    ({"env": "paper193", "policy": "lfv-e", "robots": 1, "steps": 100, "seeds": list(range(2_000_000))},
     2_000_000),
    ({"mode": ["kernel", "emulate"], "env": ["a", "b"], "policy": "x", "robots": [1, 2, 3], "steps": [1, 2],
      "rounds": 5, "loss": [0.0, 0.1, 0.2, 0.3], "seeds": 30_000}, 2 * 3 * 30_000 * (2 + 4)),
])
def test_a_huge_grid_is_refused_before_it_is_built(no_cells, data, cells):
    assert spec.count(data) == cells
    with pytest.raises(TripatrolError, match=f"the grid has {cells:,} cells .*at most {spec.MAX_CELLS:,}"):
        spec.grid(data, "s.toml")


def test_the_limit_itself_is_allowed(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(spec, "MAX_CELLS", 6)
    p = tmp_path / "s.toml"
    p.write_text('env = "hardware16"\npolicy = "lfv-e"\nrobots = [1, 2]\nsteps = 50\nseeds = 3\n')
    assert len(spec.load(str(p)).cells) == 6
    p.write_text('env = "hardware16"\npolicy = "lfv-e"\nrobots = [1, 2]\nsteps = 50\nseeds = 4\n')
    _one_line(capsys, ["sweep", str(p), "-o", str(tmp_path / "r.csv")], "8 cells", "robots 2 x seeds 4", "at most 6")
    assert not (tmp_path / "r.csv").exists()


def test_duplicates_are_found_in_one_pass(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('env = "hardware16"\npolicy = "lfv-e"\nrobots = 1\nsteps = 50\nseeds = ['
                 + ", ".join(map(str, range(50_000))) + ", 7]\n")
    with pytest.raises(TripatrolError, match="seed: 7 is given twice"):
        spec.load(str(p))


# ---- a local cluster ----------------------------------------------------------------------------
def test_local_workers_are_bounded_by_the_machine(monkeypatch):
    most, why = engine.max_workers()
    assert engine.parse_scheduler(f"local:{most}").workers == most
    with pytest.raises(TripatrolError, match=rf"'local:10000': at most local:{most} on this machine \({why}"):
        engine.parse_scheduler("local:10000")
    import resource
    monkeypatch.setattr(resource, "getrlimit", lambda what: (300, 300))
    most, why = engine.max_workers()
    assert most == max(1, (300 - engine.FILES_KEPT) // engine.FILES_PER_WORKER) and "ulimit -n" in why


def test_local_10000_is_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        main(["sweep", "x.toml", "-o", "r.csv", "--scheduler", "local:10000"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and "at most local:" in err and "Too many" not in err


# ---- the kernel ---------------------------------------------------------------------------------
def test_a_kernel_run_out_of_proportion_is_refused_before_it_starts(monkeypatch, capsys):
    from tripatrol.env import resolve
    from tripatrol.sim import kernel
    g = resolve("paper193").graph

    def boom(*a, **k):
        raise AssertionError("the kernel was started")
    monkeypatch.setattr(kernel, "_Kernel", boom)
    with pytest.raises(TripatrolError, match="10,000,000,000,000 robot steps; at most 4,000,000,000,000.*"
                                             "run at most 4,000,000,000,000 steps"):
        kernel.run_graph(g, "lfv-e", robots=1, steps=10 ** 13)
    with pytest.raises(TripatrolError, match="run at most 1,333,333,333,333 steps"):
        kernel.run_graph(g, "lfv-e", robots=3, steps=kernel.MAX_ROBOT_STEPS // 3 + 1)
    with pytest.raises(TripatrolError, match="a trace of .* positions; at most"):
        kernel.run_graph(g, "lfv-e", robots=10, steps=10 ** 9, on_positions=lambda t, rows: None)
    _one_line(capsys, ["sim", "--env", "paper193", "--policy", "lfv-e", "--robots", "3", "--steps",
                       str(10 ** 13)], "robot steps", "run at most")


def test_a_sweep_of_a_kernel_cell_out_of_proportion(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text(f'env = "paper193"\npolicy = "lfv-e"\nrobots = [1, 2]\nsteps = {10 ** 13}\n')
    _one_line(capsys, ["sweep", str(p), "-o", str(tmp_path / "r.csv")], "cell", "robot steps", "at most")


def test_too_many_robots_names_its_places(capsys):
    from tripatrol.env import resolve
    from tripatrol.sim import run_graph
    with pytest.raises(TripatrolError, match="cannot be spread over 193 start vertices"):
        run_graph(resolve("paper193").graph, "lfv-e", robots=400, steps=10)


# ---- progress -----------------------------------------------------------------------------------
class _Pipe(io.StringIO):
    def isatty(self):
        return False


def test_progress_off_a_terminal_every_so_often(monkeypatch):
    from tripatrol import progress
    now = [100.0]
    monkeypatch.setattr(progress.time, "monotonic", lambda: now[0])
    out = _Pipe()
    bar = progress.ProgressBar(1000, "run", stream=out, unit="steps", every=60)
    for k in range(1, 200):
        now[0] += 1
        bar.update(k * 5)
    lines = out.getvalue().splitlines()
    assert len(lines) == 3 and lines[0].startswith("run: 300/1000 steps (30.0%) at 60 s, eta 140 s")
    # off a terminal, without `every`, nothing
    quiet = _Pipe()
    progress.ProgressBar(10, "q", stream=quiet).update(5)
    assert quiet.getvalue() == ""


def test_keepalive_shows_a_run_while_nothing_finishes():
    from tripatrol.progress import ProgressBar
    out = _Pipe()
    bar = ProgressBar(4, "sweep", stream=out, delay=0.0, unit="cells", lines=True)
    with bar.keepalive(0.05, lambda: "0 failed, 2 running"):
        time.sleep(0.4)
    lines = out.getvalue().splitlines()
    assert lines and all(x.startswith("sweep: 0/4 cells (0.0%) at ") and x.endswith("2 running") for x in lines)


def test_sim_off_a_terminal_shows_progress_on_a_long_run(capsys, monkeypatch):
    import tripatrol.cli.sim as sim
    monkeypatch.setattr(sim, "PROGRESS_DELAY", 0.0)
    monkeypatch.setattr(sim, "PROGRESS_EVERY", 0.2)
    assert main(["sim", "--env", "paper193", "--policy", "lfv-e", "--robots", "3", "--steps", "60000000",
                 "--json"]) == 0
    out, err = capsys.readouterr()
    assert '"max_refresh"' in out
    lines = err.splitlines()
    assert lines and all(x.startswith("paper193 lfv-e: ") and " steps (" in x for x in lines), err


# ---- Ctrl-C -------------------------------------------------------------------------------------
def _children(pid: int) -> list:
    r = subprocess.run(["ps", "-o", "pid=,stat=", "--ppid", str(pid)], capture_output=True, text=True)
    return [line.split() for line in r.stdout.splitlines()]


def test_ctrl_c_during_experiment_paper(tmp_path):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) once
    tasks run on a local cluster: exit 130, no dask line, and once tripatrol
    says it was interrupted no child of it is left, defunct or running."""
    p = subprocess.Popen([sys.executable, "-m", "tripatrol", "experiment", "paper", "--quick", "-o",
                          str(tmp_path / "p"), "--scheduler", "local:2"], stderr=subprocess.PIPE,
                         stdout=subprocess.DEVNULL, text=True, start_new_session=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines, left = [], None
    try:
        for line in p.stderr:
            lines.append(line.rstrip("\n"))
            if line.startswith("experiment paper --quick: 3/"):
                os.killpg(p.pid, signal.SIGINT)
            if line.startswith("tripatrol: interrupted"):
                time.sleep(0.05)
                left = _children(p.pid)
        rc = p.wait(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert rc == 130, lines
    other = [x for x in lines if not x.startswith("experiment paper --quick: ")]
    assert other == ["tripatrol: interrupted"], lines
    assert left is not None and not [c for c in left if "Z" in c[1]], left
    deadline = time.monotonic() + 10  # (multiprocessing's resource tracker ends after its parent)
    while subprocess.run(["pgrep", "-g", str(p.pid)], capture_output=True).stdout and time.monotonic() < deadline:
        time.sleep(0.05)
    assert subprocess.run(["pgrep", "-g", str(p.pid)], capture_output=True).stdout == b""


def _nap(s: float) -> float:
    time.sleep(s)
    return s


def test_a_pool_left_early_silences_dask_and_collects_its_workers():
    """What Ctrl-C does inside a run on a local cluster, deterministically:
    the run is left with tasks pending; dask's logging is then silenced
    (its "Couldn't gather keys" of a cancelled task is no news) and, once
    the pool is closed, no worker process of it is left to collect."""
    import logging
    import multiprocessing
    logging.getLogger("distributed").setLevel(logging.ERROR)
    tasks = [engine.Task(key=i, fn=_nap, args=(0.5,)) for i in range(6)]
    with pytest.raises(KeyboardInterrupt):
        with engine.open_pool("local:1") as pool:
            for _ in pool.run(tasks):
                raise KeyboardInterrupt
    assert logging.getLogger("distributed").level > logging.CRITICAL
    assert multiprocessing.active_children() == []
    logging.getLogger("distributed").setLevel(logging.ERROR)


def test_the_help_states_the_bounds_the_code_has(capsys):
    from tripatrol.sim.kernel import MAX_ROBOT_STEPS
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert f"more than {spec.MAX_CELLS:,} cells is refused" in out
    with pytest.raises(SystemExit):
        main(["sim", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert f"at most {MAX_ROBOT_STEPS:.0e}".replace("+", "").replace("e0", "e") in out


def test_log_synth_bulk_is_bounded_by_the_ring(capsys):
    from tripatrol._core import lib
    with pytest.raises(SystemExit) as e:
        main(["log", "synth", "3=pty", "--bulk", str(10 ** 8)])
    err = capsys.readouterr().err
    assert e.value.code == 2 and f"need 0 <= N <= {int(lib.TP_LOG_RING)}" in err and err.count("\n") == 1
