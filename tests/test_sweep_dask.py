"""The same sweep in this process, on a LocalCluster of two workers, and on
a dask scheduler and two workers started as separate processes over TCP:
the same table, row for row (only `seconds` differs)."""
import json
import os
import signal
import socket
import subprocess
import sys
import time

import pandas as pd
import pytest

from tripatrol import engine
from tripatrol.cli import main
from tripatrol.sweep import results

GRID = """\
mode = ["kernel", "emulate"]
env = "hardware16"
policy = ["lfv-e", "random"]
robots = [1, 3]
steps = 800
rounds = 400
loss = 0.1
async = [false, true]
move_rounds = 2
seeds = 2
"""
DASK = os.path.join(os.path.dirname(sys.executable), "dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(argv, log):
    # a session of its own, so the fixture ends the process and its children (a nanny's worker)
    return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=15)


@pytest.fixture(scope="module")
def tcp_cluster(tmp_path_factory):
    """A `dask scheduler` and two `dask worker`s, separate processes, on local TCP."""
    d = tmp_path_factory.mktemp("dask")
    info = d / "scheduler.json"
    log = open(d / "dask.log", "w")
    # every port on loopback: --no-dashboard alone still serves HTTP on 0.0.0.0
    procs = [_start([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(info)], log)]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        address = json.loads(info.read_text())["address"]
        for _ in range(2):
            procs.append(_start([DASK, "worker", address, "--nthreads", "1", "--no-dashboard",
                                 "--dashboard-address", "127.0.0.1:0", "--host", "127.0.0.1"], log))
        from distributed import Client
        with Client(address, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            _stop(p)
        log.close()


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("spec") / "grid.toml"
    p.write_text(GRID)
    return str(p)


def _run(spec, out, scheduler):
    assert main(["sweep", spec, "-o", str(out), "--scheduler", scheduler]) == 0
    return results.read(str(out))


@pytest.fixture(scope="module")
def serial(spec_file, tmp_path_factory):
    return _run(spec_file, tmp_path_factory.mktemp("serial") / "r.parquet", "serial")


def _same(a, b):
    assert len(a) == 2 * 2 * 2 + 2 * 2 * 2 * 2
    pd.testing.assert_frame_equal(a.drop(columns="seconds"), b.drop(columns="seconds"))


def test_a_local_cluster_of_two_workers_gives_the_serial_table_quietly(spec_file, serial, tmp_path, capfd):
    out = tmp_path / "r.csv"
    _same(serial, _run(spec_file, out, "local:2"))
    # off a terminal: a line per tenth of the cells, and nothing from dask
    # (whose worker processes write to this stderr too)
    o, e = capfd.readouterr()
    lines = e.splitlines()
    assert 1 <= len(lines) <= 10 and all(line.startswith("sweep: ") for line in lines), e
    assert lines[-1].startswith("sweep: 24/24 cells at ") and "0 failed, 0 running" in lines[-1]
    assert o.startswith(f"{out}: 24 cells (24 run now, 0 already there), 0 failed, ")
    assert o.rstrip().endswith("on local:2")


def test_a_scheduler_and_workers_over_tcp_give_the_serial_table(spec_file, serial, tmp_path, tcp_cluster):
    _same(serial, _run(spec_file, tmp_path / "r.parquet", tcp_cluster))


def test_the_engine_reports_the_workers_and_a_task_that_raised(tcp_cluster):
    tasks = [engine.Task(i, divmod, (10, i), cost=i, label=f"t{i}") for i in range(4)]
    with engine.open_pool(tcp_cluster) as pool:
        assert pool.workers == 2
        outs = {o.task.key: o for o in pool.run(tasks)}
        assert outs[0].error is not None and isinstance(outs[0].error, ZeroDivisionError)
        assert {k: o.value for k, o in outs.items() if k} == {1: (10, 0), 2: (5, 0), 3: (3, 1)}
        with pytest.raises(ZeroDivisionError):
            engine.run_tasks(pool, tasks)


def test_an_unreachable_scheduler_is_one_line_and_exit_2(spec_file, tmp_path, capsys):
    port = _free_port()  # nothing listens there
    out = tmp_path / "r.csv"
    assert main(["sweep", spec_file, "-o", str(out), "--scheduler", f"tcp://127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tripatrol: error: cannot reach the dask scheduler at tcp://127.0.0.1:{port} within ")
    assert err.count("\n") == 1
    assert os.listdir(tmp_path) == []  # no RESULTS, no journal
