"""Software-in-the-loop checks of our patrol, run in CI without hardware.

The fixtures (tripatrol_swarm, tripatrol_logs) come from tripatrol's
pytest plugin, which pytest finds once tripatrol is installed.
"""
from tripatrol.testing import assert_all_visited_within, assert_max_refresh_below, assert_replay_identical


def test_recorded_run_replays_identically(tripatrol_swarm):
    # one patroller on the 16-robot lattice; every robot's black box recorded
    run = tripatrol_swarm(env="hardware16", policy="lfv-e", robots=1, rounds=200, move_rounds=2)
    assert_replay_identical(run)          # each robot re-runs exactly as logged
    assert_all_visited_within(run, 160)   # no triangle waits more than 160 rounds


def test_two_patrollers_keep_every_triangle_fresh(tripatrol_swarm):
    run = tripatrol_swarm(env="hardware16", policy="lfv-e", robots=2, rounds=600, move_rounds=2,
                          record=False)
    assert_all_visited_within(run, 120, after=100)
    assert_max_refresh_below(run, 120)


def test_lab_recordings_replay_identically(tripatrol_logs):
    # the robots' own logs (--tripatrol-logs DIR); skipped when none are given
    tripatrol_logs.assert_identical()
