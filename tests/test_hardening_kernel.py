"""The kernel answers Ctrl-C within about half a second however long the
run, and reports its progress between its (short) C calls."""
import signal
import subprocess
import sys
import time

from tripatrol.graph import grid_dual
from tripatrol.sim import run_graph

TRIPATROL = [sys.executable, "-m", "tripatrol"]


def test_ctrl_c_stops_a_long_kernel_run():
    proc = subprocess.Popen(TRIPATROL + ["sim", "--env", "paper193", "--policy", "lrv-v", "--robots", "1",
                                         "--steps", "1000000000000"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(3.0)  # well into the C
        assert proc.poll() is None
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:  # it did not stop: leave no run behind
            proc.kill()
            proc.wait()
    assert time.monotonic() - t0 < 1.0
    assert proc.returncode == 130
    assert err.strip().splitlines() == ["tripatrol: interrupted"]


def test_progress_between_calls_and_the_same_result():
    g = grid_dual(8, 8)
    seen = []
    a = run_graph(g, "lrv-v", robots=2, steps=300000, progress=lambda done, total: seen.append((done, total)))
    b = run_graph(g, "lrv-v", robots=2, steps=300000)
    assert seen and seen[-1] == (300000, 300000)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert (a.max_refresh, a.final_positions, a.visits.tolist()) == \
           (b.max_refresh, b.final_positions, b.visits.tolist())


def test_the_library_refuses_what_the_cli_refuses():
    # the checks live where the run starts, so a script calling run_graph
    # gets the same one-line errors as the command line
    import pytest

    from tripatrol.errors import TripatrolError
    from tripatrol.graph import Graph
    g = grid_dual(3, 3)
    with pytest.raises(TripatrolError, match="at most one robot per vertex"):
        run_graph(g, "lrv-v", robots=g.n + 1, steps=10)
    with pytest.raises(TripatrolError, match="at most one robot per vertex"):
        run_graph(g, "lrv-v", robots=99999999999999, steps=10)  # at once, no list of that size
    two = Graph.from_adjacency([[1], [0], [3], [2]])
    with pytest.raises(TripatrolError, match="not connected"):
        run_graph(two, "lrv-v", starts=[0, 2], steps=10)
    # stacking robots on purpose stays possible: give the starts
    assert run_graph(g, "lrv-v", starts=[0] * (g.n + 2), steps=10).robots == g.n + 2
