"""The emulator with a floor (run_emulated(physics=...), sim/physics.py,
host/csrc/physics.c): patrollers drive through the navigation controller,
and a move lasts as long as driving takes.

Correct before realistic: with one patroller, lossless and in step, the
triangles visited are the kernel's, move for move.  Then: durations follow
the geometry; faults (bumps, a corner silent for some rounds) at the rates
stated below leave every move ending and every patroller in the region;
the emulator's channels (loss, bursts, unsynchronised rounds, kills,
additions) work as without the floor; a recorded patroller replays
identical, moves given up included."""
import os

import numpy as np
import pytest

from tripatrol._core import ffi, lib
from tripatrol.env import build
from tripatrol.errors import TripatrolError
from tripatrol.logs.mcapio import read_log
from tripatrol.policies import EXACT_POLICIES
from tripatrol.replay import read_tape, replay
from tripatrol.sim import run_graph
from tripatrol.sim.emulator import run_emulated
from tripatrol.sim.physics import HOW, MOVE_DTYPE, SAMPLE_DTYPE, PhysicsConfig

THERE, ELSEWHERE, GAVE_UP = (int(lib.TP_MOVED_THERE), int(lib.TP_MOVED_ELSEWHERE), int(lib.TP_MOVED_GAVE_UP))
#: the fault rates under which no patroller may leave the region: per
#: patroller round while moving, a phantom bump 5 %, a corner of the move
#: silent for 3 rounds 5 %; 5 % of messages lost; rounds not in step
FAULTS = PhysicsConfig(p_bump=0.05, p_lose=0.05, lose_rounds=3)
FAULT_RUN = dict(loss=0.05, async_rounds=True)


def _entered(res, patroller=0):
    return [t for _, t in res.trajectories()[patroller]]


def test_the_c_layouts_are_the_numpy_ones():
    assert MOVE_DTYPE.itemsize == ffi.sizeof("tp_phys_move")
    assert SAMPLE_DTYPE.itemsize == ffi.sizeof("tp_phys_sample")
    for name, f in ffi.typeof("tp_phys_move").fields:
        assert MOVE_DTYPE.fields[name][1] == f.offset, name


@pytest.mark.parametrize("env_name,rounds", [("hardware16", 3500), ("paper193", 6000)])
@pytest.mark.parametrize("policy", EXACT_POLICIES)
def test_one_patroller_driving_follows_the_kernel_trajectory(env_name, rounds, policy):
    """Lossless, in step, one patroller on the floor: every move ends in
    the triangle asked for, and the triangles are the kernel's, for more
    than 300 moves.  With one patroller, timing cannot change a decision."""
    env = build(env_name)
    start = env.start[0] if env.start else 0
    res = run_emulated(env, policy, starts=[start], rounds=rounds, physics=True)
    seq = _entered(res)
    assert len(seq) > 300
    kernel = run_graph(env.graph, policy, [start], len(seq) - 1, trace=True).trace[:, 0]
    assert seq == kernel.tolist()
    s = res.physics.summary()
    assert s["ended"] == {"there": len(seq) - 1, "elsewhere": 0, "gave_up": 0}
    assert s["counters"]["mislocated"] == 0 and s["counters"]["outside_rounds"] == 0
    # the moves took as long as driving took, not a fixed number of rounds
    assert res.move_rounds is None and s["duration_rounds"]["std"] > 0.3


def _regression(d, x):
    """Least squares of d on [1, x...]: the coefficients and R^2."""
    a = np.column_stack([np.ones(len(d)), *x])
    coef, *_ = np.linalg.lstsq(a, d, rcond=None)
    fit = a @ coef
    return coef, 1 - ((d - fit) ** 2).sum() / ((d - d.mean()) ** 2).sum()


def test_durations_follow_the_geometry():
    """Longer crossings take longer, and so do sharper turns at the same
    distance: on paper193 (sides of 0.4 to 2 m) the duration is about
    23 rounds a metre plus 3 rounds a radian of turn (R^2 about 0.55);
    hardware16's triangles are all alike, so less varies."""
    res = run_emulated(build("paper193"), "lfv-e", starts=[0], rounds=4000, physics=True)
    m, d = res.physics.moves, res.physics.durations
    assert np.corrcoef(d, m["dist_mm"])[0, 1] > 0.5
    assert np.corrcoef(d, m["path_mm"])[0, 1] > 0.7
    coef, r2 = _regression(d, [m["dist_mm"] / 1000, m["turn_rad"]])
    assert coef[1] > 13  # rounds per metre: at most 150 mm/s, 75 mm a round
    assert coef[2] > 1   # rounds per radian of turn
    assert r2 > 0.4
    res = run_emulated(build("hardware16"), "lfv-e", starts=[0], rounds=3000, physics=True)
    m, d = res.physics.moves, res.physics.durations
    assert np.corrcoef(d, m["dist_mm"])[0, 1] > 0.3
    coef, _ = _regression(d, [m["dist_mm"] / 1000, m["turn_rad"]])
    assert coef[1] > 5 and coef[2] > 0


@pytest.mark.parametrize("env_name", ["hardware16", "paper193"])
def test_faults_moves_end_and_nobody_leaves_the_region(env_name):
    """Four patrollers, bumps and silent corners at the FAULTS rates, loss,
    rounds not in step: the moves end (nearly all where asked; the rest
    relocate and go on), every patroller keeps patrolling, and no body's
    centre is ever outside the triangulation."""
    env = build(env_name)
    res = run_emulated(env, "lfv-e", robots=4, rounds=2000, physics=FAULTS, **FAULT_RUN)
    s = res.physics.summary()
    c = s["counters"]
    assert c["phantom_bumps"] > 100 and c["lost_frames"] > 100  # the faults were there
    assert c["outside_rounds"] == 0 and c["mislocated"] == 0
    assert s["ended"]["there"] >= 0.98 * s["moves"]
    per = np.bincount(res.physics.moves["patroller"], minlength=4)
    assert per.min() > 0.5 * per.max()


def test_channels_and_events_keep_working_on_the_floor():
    """Loss with bursts, unsynchronised rounds, a mapping robot killed, a
    patroller killed, two added: as without the floor."""
    env = build("hardware16")
    res = run_emulated(env, "lrv-e", robots=2, rounds=1500, loss=0.2, burst=(0.05, 0.5, 0.8),
                       async_rounds=True, add=[(300, 2)], kill=[(600, "robot", 7), (900, "patroller", 0)],
                       physics=True)
    traj = res.trajectories()
    assert sorted(traj) == [0, 1, 2, 3]
    assert max(r for r, _ in traj[0]) <= 905  # the dead patroller stops
    for p in (1, 2, 3):
        assert max(r for r, _ in traj[p]) > 1300
    assert res.messages["lost"] > 0
    alive = ~np.isin(np.asarray(env.triangles), [7]).any(axis=1)
    late = res.arrivals[res.arrivals[:, 0] > 700]
    assert set(late[:, 2].tolist()) <= set(np.nonzero(alive)[0].tolist())  # none into a dead corner's
    assert res.physics.summary()["counters"]["outside_rounds"] == 0


def test_the_floor_hears_16_directions():
    """The mapping robots' links and the patrollers' bearings: the r-one's
    16 directions, not 8 sectors."""
    from tripatrol.sim.world import Channel, World
    env = build("paper193")
    w = World(env, "lfv-e", max_patrollers=1, channel=Channel(sectors=16), physics=PhysicsConfig())
    b = np.asarray(w._keep["link_bearing"])
    assert (b % 16 == 0).all() and (b % 32 == 16).any()
    res = run_emulated(env, "lfv-e", starts=[0], rounds=50, physics=True)
    assert res.physics is not None


def test_a_recorded_patroller_replays_identical_moves_given_up_included(tmp_path):
    """A time-out short enough to give moves up: the core relocates, the
    black box records how each move ended, and the replay agrees."""
    env = build("paper193")
    pid = 65534
    res = run_emulated(env, "lfv-e", starts=[0], rounds=400, record=str(tmp_path), record_robots=[pid],
                       physics=PhysicsConfig(nav={"max_rounds": 16}))
    s = res.physics.summary()
    assert s["ended"]["gave_up"] > 3 and s["ended"]["there"] > 3
    path = os.path.join(str(tmp_path), f"robot-{pid}.mcap")
    tape = read_tape(read_log(path), pid)
    assert {r.moved for r in tape.rounds} >= {0, THERE, GAVE_UP}
    v = replay(tape)
    assert v.identical and v.rounds == len(tape.rounds)
    # the patrol goes on after each give-up
    assert len(_entered(res)) > s["ended"]["gave_up"] + 3


def test_move_records_are_consistent():
    res = run_emulated(build("hardware16"), "lfv-e", starts=[3], rounds=400,
                       physics=PhysicsConfig(path_every=1))
    p = res.physics
    m = p.moves
    assert (m["end_slot"] > m["start_slot"]).all()
    assert (m["path_mm"] >= m["dist_mm"] - 1e-6).all()
    assert set(np.unique(m["how"]).tolist()) <= set(HOW)
    # arrivals after the start are the moves' ends, triangle for triangle
    arr = res.arrivals[1:]
    assert arr[:, 2].tolist() == m["ended"].tolist()
    # the samples: one per slot, and the bodies where the moves put them
    assert len(p.samples) >= 400 and np.ptp(p.samples["x"]) > 0.3
    assert res.to_dict()["physics"]["moves"] == len(m)


@pytest.mark.parametrize("cfg,message", [
    (PhysicsConfig(p_bump=1.5), "probability"),
    (PhysicsConfig(p_lose=-0.1), "probability"),
    (PhysicsConfig(lose_rounds=0), "1..255"),
    (PhysicsConfig(cruise_mms=0), "cruise speed"),
    (PhysicsConfig(nav={"warp": 9}), "no setting 'warp'"),
    (PhysicsConfig(nav={"max_rounds": 300}), "out of range"),
    (PhysicsConfig(path_every=-1), "path samples"),
    ("yes", "physics must be"),
])
def test_bad_physics_input(cfg, message):
    with pytest.raises(TripatrolError, match=message):
        run_emulated(build("hardware16"), "lfv-e", robots=1, rounds=10, physics=cfg)
