"""Emulator section of `make bench`: mapping-robot-rounds per second.

Swarms of about 200, 2,000, 10,000, 20,000 and 100,000 mapping robots (open:N
halls), 4 patrollers, lossless synchronous rounds, best of 3 runs after a
warm-up.  The baseline is the 200-robot swarm of the same run: the cost per
robot-round must stay within 2x of it as the swarm grows (neighbours are
near each other in memory).
"""
from __future__ import annotations

import time

from tripatrol.env import build
from tripatrol.sim.world import World

SIZES = (400, 4000, 20000, 40000, 200000)  # triangles; about half as many robots
TARGET_10K = 5.5e6
REPEATS = 3


def bench_emulator(quick: bool) -> list[dict]:
    rows = []
    sizes = SIZES[:2] if quick else SIZES
    for tri in sizes:
        env = build(f"open:{tri}")
        t0 = time.perf_counter()
        w = World(env, "lfv-e", max_patrollers=4, move_rounds=3)
        setup = time.perf_counter() - t0
        w.run_rounds(12)
        for k in range(4):
            w.add_patroller(k * env.n // 4)
        rounds = max(20, int((3e5 if quick else 6e6) / w.n_map))
        w.run_rounds(5)  # warm the caches
        heard0, dt = w.counters()["heard"], float("inf")
        for _ in range(1 if quick else REPEATS):  # best of: these machines are shared
            t0 = time.perf_counter()
            w.run_rounds(rounds)
            dt = min(dt, time.perf_counter() - t0)
        runs = 1 if quick else REPEATS
        rate = rounds * w.n_map / dt
        rows.append(dict(robots=w.n_map, triangles=env.n, rounds=rounds, rate=rate, setup=setup,
                         heard=(w.counters()["heard"] - heard0) / (runs * rounds * w.n_map)))
        base = rows[0]["rate"]
        print(f"{w.n_map:>8} {env.n:>9} {rounds:>7} {rate / 1e6:10.2f} {base / rate:12.2f} "
              f"{rows[-1]['heard']:8.1f} {setup:8.2f}", flush=True)
    return rows


def print_header() -> None:
    print("emulator: mapping-robot-rounds per second (lfv-e, 4 patrollers, lossless, synchronous)")
    print(f"{'robots':>8} {'triangles':>9} {'rounds':>7} {'M/s':>10} {'cost vs 200':>12} "
          f"{'heard/rr':>8} {'setup s':>8}")
