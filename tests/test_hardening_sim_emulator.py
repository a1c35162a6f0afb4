"""Hardening of `tripatrol sim` and the emulator: memory the C points at,
the wait for log readers, bounds on what a typo can cost, silent nonsense,
constants taken from the C, and units on every time."""
import inspect
import json
import resource
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from helpers.clirun import run_main
from tripatrol._core import ffi, lib
from tripatrol.env import build
from tripatrol.errors import EXIT_RUN_FAILURE, RunFailure, TripatrolError
from tripatrol.graph import Graph
from tripatrol.sim import emulator, world as world_mod
from tripatrol.sim.emulator import run_emulated
from tripatrol.sim.world import Channel, World


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _limit_memory():  # a child that would grab gigabytes fails instead
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


def _tripatrol(args, timeout=60, **kw):
    """`tripatrol ARGS` in a child process: (returncode, stdout, stderr)."""
    try:
        p = subprocess.run([sys.executable, "-m", "tripatrol", *args], capture_output=True,
                           text=True, timeout=timeout, preexec_fn=_limit_memory, **kw)
    except subprocess.TimeoutExpired:
        pytest.fail(f"tripatrol {' '.join(args)} still ran after {timeout} s")
    return p.returncode, p.stdout, p.stderr


def _one_line_error(rc, err, *words, status=2):
    assert rc == status, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tripatrol"), err
    for w in words:
        assert w in lines[0], lines[0]


EMU = ["sim", "--env", "hardware16", "--emulate", "--policy", "lfv-e"]


# ---- 1. a log reader goes away during --realtime ------------------------------------

def test_a_reader_that_leaves_does_not_crash_the_run():
    port = _free_port()
    sim = subprocess.Popen([sys.executable, "-m", "tripatrol", *EMU, "--robots", "1",
                            "--rounds", "400", "--move-rounds", "2", "--realtime", "--round-ms", "5",
                            "--json", "--log-stream", f"3=tcp:127.0.0.1:{port}"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert "log stream on" in sim.stderr.readline()
        with socket.create_connection(("127.0.0.1", port), timeout=10) as c:
            c.recv(256)  # a few records, then the reader is gone
            time.sleep(0.3)
        out, err = sim.communicate(timeout=60)
    finally:
        sim.kill()
    assert sim.returncode == 0, err  # was -11 (SIGSEGV): the node wrote into a freed logger
    assert "the run goes on" in err
    assert json.loads(out)["rounds"] == 400


def test_a_node_never_points_at_a_logger_python_let_go():
    from tripatrol.logs.robotlog import RobotLogger
    world = World(build("hardware16"), "lfv-e", max_patrollers=1, move_rounds=1)
    lg = RobotLogger(3)
    world.attach_logger(3, lg)
    assert world.w.nodes[3].cfg.events.ctx == lg.ctx
    snap = world.snapshot()
    world.detach_logger(3)
    del lg
    assert world.w.nodes[3].cfg.events.ctx == ffi.NULL
    world.restore(snap)  # the snapshot's node bytes name the logger let go
    assert world.w.nodes[3].cfg.events.ctx == ffi.NULL
    assert world.w.nodes[3].cfg.events.event == ffi.NULL
    world.run_rounds(5)


def test_restore_keeps_the_worlds_own_arrays():
    env = build("hardware16")
    a = World(env, "lfv-e", max_patrollers=1, move_rounds=1)
    b = World(env, "lfv-e", max_patrollers=1, move_rounds=1)
    snap = b.snapshot()
    del b
    a.restore(snap)  # b's addresses are in snap's bytes; b is gone
    assert a.w.nodes == ffi.cast("struct tp_node *", a._nodes)
    assert a.w.link_to == ffi.from_buffer("int32_t[]", a._keep["link_to"])
    a.add_patroller(0)
    a.run_rounds(20)


# ---- 2. the wait for a log reader ends ----------------------------------------------------

def test_no_reader_the_run_gives_up_after_the_stated_time():
    assert inspect.signature(run_emulated).parameters["wait_timeout"].default == 30
    t0 = time.monotonic()
    with pytest.raises(RunFailure, match=r"no reader came to tcp:127\.0\.0\.1:\d+ within 0\.5 s"):
        run_emulated(build("hardware16"), "lrv-v", robots=1, rounds=10, move_rounds=1,
                     log_streams=[f"3=tcp:127.0.0.1:{_free_port()}"], announce=lambda t: None,
                     wait_timeout=0.5)
    assert time.monotonic() - t0 < 10


def test_cli_log_wait(capsys):
    rc, out, err = run_main(EMU + ["--robots", "1", "--rounds", "10", "--move-rounds", "1",
                                   "--log-stream", f"3=tcp:127.0.0.1:{_free_port()}", "--log-wait", "0.3"],
                            capsys)
    err_lines = [l for l in err.strip().splitlines() if "log stream on" not in l]
    # nobody came to read: a failure while running, not bad input
    _one_line_error(rc, "\n".join(err_lines), "within 0.3 s", "--log-wait", status=EXIT_RUN_FAILURE)
    rc, out, _ = run_main(["sim", "--help"], capsys)
    assert "--log-wait" in out and "default 30" in " ".join(out.split())


# ---- 3. bounds ---------------------------------------------------------------------------

@pytest.mark.parametrize("args,words", [
    (EMU + ["--robots", "1000000000", "--rounds", "10"], ["19 triangles", "at most one patroller"]),
    (EMU + ["--robots", "99999999999999", "--rounds", "10"], ["at most one patroller"]),
    (EMU + ["--robots", "1", "--rounds", "99999999999999"], ["run at most"]),
    (EMU + ["--robots", "1", "--rounds", "99999999999999999999999"], ["out of range"]),
    (EMU + ["--robots", "19", "--rounds", "10", "--add", "5:1"], ["20 patrollers", "at most one"]),
    (["sim", "--env", "hardware16", "--policy", "lfv-e", "--robots", "99999999999999", "--steps", "10"],
     ["19 vertices", "at most one robot per vertex"]),
    (["env", "growth", "strip", "--policy", "lrv-v", "--k", "1..100000000"], ["K <= ", "100000000"]),
    (["env", "growth", "strip", "--policy", "lrv-v", "--k", "1..5000"], ["values", "at most"]),
])
def test_what_cannot_be_meant_is_refused_at_once(args, words):
    t0 = time.monotonic()
    rc, _, err = _tripatrol(args, timeout=30)
    _one_line_error(rc, err, *words)
    assert time.monotonic() - t0 < 25


def test_the_largest_run_the_bound_names_is_accepted():
    env = build("hardware16")
    with pytest.raises(TripatrolError, match=r"run at most ([\d,]+) rounds") as e:
        run_emulated(env, "lfv-e", robots=1, rounds=10**14, move_rounds=2)
    most = int(e.value.args[0].split("run at most ")[1].split(" rounds")[0].replace(",", ""))
    emulator._check_budget(env, most, 1, 1, 2, None)  # no error


# ---- 4. silent nonsense ------------------------------------------------------------------

def test_empty_runs_are_refused(capsys, tmp_path):
    g = {"adjacency": [[1], [0, 2], [1]]}
    rc, _, err = run_main(["sim", "--graph", _write(tmp_path, g), "--policy", "lrv-v", "--robots", "1",
                           "--steps", "0"], capsys)
    _one_line_error(rc, err, "at least 1")
    rc, _, err = run_main(EMU + ["--robots", "1", "--rounds", "0", "--move-rounds", "1"], capsys)
    _one_line_error(rc, err, "at least 1")
    with pytest.raises(TripatrolError, match="at least 1"):
        run_emulated(build("hardware16"), "lrv-v", robots=1, rounds=0, move_rounds=1)
    with pytest.raises(TripatrolError, match="empty"):
        run_emulated(build("hardware16"), "lrv-v", robots=1, rounds=10, window=(4, 4), move_rounds=1)


def _write(tmp_path, obj):
    path = tmp_path / "g.json"
    path.write_text(json.dumps(obj))
    return str(path)


def test_a_disconnected_graph_is_refused(capsys, tmp_path):
    g = {"adjacency": [[1], [0], [3], [2]]}  # two separate edges
    rc, out, err = run_main(["sim", "--graph", _write(tmp_path, g), "--policy", "lrv-v", "--starts", "0",
                             "--steps", "50"], capsys)
    _one_line_error(rc, err, "not connected", "vertex 2")
    with pytest.raises(TripatrolError, match="not connected"):
        Graph.from_adjacency(g["adjacency"]).require_connected()


def test_a_speed_too_small_to_move_is_refused(capsys):
    rc, _, err = run_main(EMU + ["--robots", "1", "--rounds", "400", "--speed", "1e-300"], capsys)
    _one_line_error(rc, err, "nothing would move")


def test_the_world_saturates_a_move_time_that_overflows():
    """In C: ceil(d / speed) beyond int64_t was undefined behaviour (on x86
    INT64_MIN: the move ended at once, as at infinite speed)."""
    world = World(build("hardware16"), "lfv-e", max_patrollers=1, speed=1e-300)
    world.run_rounds(12)
    world.add_patroller(0)
    world.run_rounds(200)
    log = world.arrival_log()
    assert len(log) == 1  # the placement; the move under way never ends
    pt = world.w.pats[0]
    if pt.target >= 0:
        assert pt.arrive_slot - pt.depart_slot == lib.TP_WORLD_MOVE_SLOTS_MAX


def test_a_robot_dies_once():
    env = build("hardware16")
    with pytest.raises(TripatrolError, match="patroller 0 is killed twice"):
        run_emulated(env, "lfv-e", robots=3, rounds=2000, move_rounds=2,
                     kill=[(1000, "patroller", 0), (1500, "patroller", 0)])
    with pytest.raises(TripatrolError, match="robot 4 is killed twice"):
        run_emulated(env, "lfv-e", robots=3, rounds=2000, move_rounds=2,
                     kill=[(1000, "robot", 4), (1500, "robot", 4)])
    with pytest.raises(TripatrolError, match="by round 100 there are 1 patrollers"):
        run_emulated(env, "lfv-e", robots=1, rounds=2000, move_rounds=2,
                     add=[(500, 1)], kill=[(100, "patroller", 1)])
    res = run_emulated(env, "lfv-e", robots=3, rounds=2000, move_rounds=2,
                       kill=[(1000, "patroller", 0), (1500, "patroller", 1)])
    assert res.robots == 1 and [p.patrollers for p in res.phases] == [3, 2, 1]
    world = World(env, "lfv-e", max_patrollers=1, move_rounds=1)
    world.add_patroller(0)
    assert world.kill_patroller(0) is True and world.kill_patroller(0) is False
    assert world.kill_robot(2) is True and world.kill_robot(2) is False


# ---- 5. the C's logic and constants, not copies ------------------------------------------

@pytest.mark.parametrize("sectors", [0, 5, 6, 8, 12])
def test_link_bearings_are_the_worlds_own(sectors):
    env = build("paper193")
    world = World(env, "lfv-e", max_patrollers=1, move_rounds=1, seed=3,
                  channel=Channel(sectors=sectors))
    off, to, bear = (world._keep[k] for k in ("link_off", "link_to", "link_bearing"))
    pts = np.asarray(env.points, dtype=np.float64)
    for i in range(world.n_map):
        h = world._bots[i].heading
        for q in range(off[i], off[i + 1]):
            j = int(to[q])
            assert bear[q] == lib.tp_world_bearing(pts[i, 0], pts[i, 1], h, pts[j, 0], pts[j, 1],
                                                   sectors), (i, j)


def test_constants_come_from_the_c():
    DROP_REASONS = world_mod.DROP_REASONS
    assert world_mod.MAX_ROBOT_ID == lib.TP_ROBOT_NONE - 1
    assert len(DROP_REASONS) == lib.TP_DROP_COUNT
    for k, name in enumerate(DROP_REASONS):
        assert getattr(lib, "TP_DROP_" + name.upper()) == k
    assert not hasattr(emulator, "DROP_REASONS") or emulator.DROP_REASONS is DROP_REASONS


# ---- 6. units ----------------------------------------------------------------------------

def test_every_time_says_its_unit(capsys):
    rc, out, _ = run_main(EMU + ["--robots", "2", "--rounds", "2000", "--move-rounds", "3",
                                 "--add", "1000:1", "--json"], capsys)
    assert rc == 0
    d = json.loads(out)
    for key in ("max_refresh", "mean_refresh", "lower_bound"):
        assert key not in d
    rpm = d["rounds_per_move"]
    assert 3 <= rpm < 10
    assert d["lower_bound_rounds"] == pytest.approx(d["lower_bound_moves"] * rpm)
    assert d["max_refresh_moves"] == pytest.approx(d["max_refresh_rounds"] / rpm)
    assert d["ratio"] == pytest.approx(d["max_refresh_moves"] / d["lower_bound_moves"])
    for ph in d["phases"]:
        assert {"start_round", "end_round", "max_refresh_rounds", "mean_refresh_rounds",
                "lower_bound_moves", "lower_bound_rounds", "rounds_per_move"} <= set(ph)
        assert "max_refresh" not in ph and "lower_bound" not in ph
        assert ph["lower_bound_rounds"] == pytest.approx(ph["lower_bound_moves"] * ph["rounds_per_move"])
    rc, out, _ = run_main(EMU + ["--robots", "2", "--rounds", "2000", "--move-rounds", "3",
                                 "--add", "1000:1"], capsys)
    assert "max refresh (rounds)" in out and "ceil(n/r) (moves)" in out and "ceil(n/r) (rounds)" in out
    line = next(l for l in out.splitlines() if l.startswith("max refresh"))
    assert "rounds" in line and "moves" in line
