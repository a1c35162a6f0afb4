"""Physics section of `make bench`: the emulator with and without the floor.

The same open hall of about 10,000 mapping robots (open:20000), 4
patrollers, lossless synchronous rounds: mapping-robot-rounds per second
without the physics (moves of a fixed 3 rounds, as the emulator section
runs) and with it (the patrollers drive: host/csrc/physics.c), measured in
turn, best of 3, in one run.  The physics must stay within 3x the rate
without it; only the 4 patrollers move, so its cost should be near their
share.  (With the floor a move takes longer than 3 rounds, so fewer
requests and replies go round: the rates compare whole runs as a user
would run them.)  Also the floor's own cost per patroller-round: the same
4 patrollers on hardware16, whose 16 mapping robots cost next to nothing,
with and without it.
"""
from __future__ import annotations

import time

from tripatrol.env import build
from tripatrol.sim.physics import SECTORS, PhysicsConfig
from tripatrol.sim.world import Channel, World

ENV = "open:20000"
QUICK_ENV = "open:2000"
SMALL_ENV = "hardware16"
PATROLLERS = 4
TARGET_RATIO = 3.0
REPEATS = 3


def _world(env, physics: bool) -> World:
    if physics:
        w = World(env, "lfv-e", max_patrollers=PATROLLERS, channel=Channel(sectors=SECTORS),
                  physics=PhysicsConfig())
    else:
        w = World(env, "lfv-e", max_patrollers=PATROLLERS, move_rounds=3)
    w.run_rounds(12)
    for k in range(PATROLLERS):
        w.add_patroller(k * env.n // PATROLLERS)
    w.run_rounds(40)  # under way, and the caches warm
    return w


def _best(worlds: dict, rounds: int, repeats: int) -> dict:
    best = {k: float("inf") for k in worlds}
    for _ in range(repeats):  # in turn: these machines are shared
        for k, w in worlds.items():
            t0 = time.perf_counter()
            w.run_rounds(rounds)
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


def bench_physics(quick: bool) -> dict:
    env = build(QUICK_ENV if quick else ENV)
    worlds = {False: _world(env, False), True: _world(env, True)}
    rounds = max(20, int((2e5 if quick else 4e6) / worlds[False].n_map))
    best = _best(worlds, rounds, 1 if quick else REPEATS)
    n_map = worlds[False].n_map
    rate = {k: rounds * n_map / v for k, v in best.items()}
    ph = worlds[True].physics
    moves = len(ph.move_log())
    small = build(SMALL_ENV)
    sworlds = {False: _world(small, False), True: _world(small, True)}
    srounds = 500 if quick else 5000
    sbest = _best(sworlds, srounds, 1 if quick else REPEATS)
    floor_us = max(sbest[True] - sbest[False], 0.0) / (srounds * PATROLLERS) * 1e6
    return {"env": env.name, "robots": n_map, "rounds": rounds, "rate": rate[False], "rate_physics": rate[True],
            "ratio": rate[False] / rate[True], "moves": moves, "floor_us": floor_us,
            "floor_share": floor_us * PATROLLERS * rounds / 1e6 / best[True], "counters": ph.counters()}


def print_physics(res: dict) -> None:
    print(f"{res['env']}: {res['robots']} robots, {PATROLLERS} patrollers, {res['rounds']} rounds each way")
    print(f"  without physics (3-round moves): {res['rate'] / 1e6:8.2f} M robot-rounds/s")
    print(f"  with physics (driven moves):     {res['rate_physics'] / 1e6:8.2f} M robot-rounds/s "
          f"({res['moves']} moves driven)")
    print(f"  the floor alone ({SMALL_ENV}, {PATROLLERS} patrollers): {res['floor_us']:.1f} us per "
          f"patroller-round, {100 * res['floor_share']:.2f} % of the run above")
    print(f"\nphysics: {res['ratio']:.2f}x the time without it (target <= {TARGET_RATIO:.0f}x)")
