"""Emulator section of `make bench`: mapping-robot-rounds per second.

Swarms of about 200, 2,000, 10,000, 20,000 and 100,000 mapping robots (open:N
halls), 4 patrollers, lossless synchronous rounds; every robot is a firmware
core, sends its beacon every round and hears 9 to 14 messages a round.

Three emulators run the same swarms in the same run, in turns, a short
stretch each, so that a machine shared with others slows them alike:

  today     the emulator as it was before its step was cut into threads
            (commit BASE_COMMIT): its sources exported from git and built
            into build/emu-base/, run in a process of its own;
  1 thread  this emulator, World(threads=1);
  N threads this emulator on every core (World(threads=os.cpu_count()),
            at least 2).

The figures are the best stretch of each (M robot-rounds/s) and their
ratios; every emulator must end each swarm with the same deliveries heard.
Beside them, right after, Kilombo with as many bots, each sending every
kilotick and hearing about as many messages (tools/bench_kilombo.py; skipped
with one line when it cannot be built).
The cost per robot-round of the 1-thread emulator from 200 to 100,000 robots
(neighbours are near each other in memory) is reported too.  Without git or
the sources of BASE_COMMIT the "today" column is skipped with one line.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time

SIZES = (400, 4000, 20000, 40000, 200000)  # triangles; about half as many robots
#: the emulator before the threaded step and the leaner receive path
BASE_COMMIT = "23d9d1cfb598429a09487848c01ba3e58bb1b1d2"
PATROLLERS = 4
STRETCH = 1.2e6   # robot-rounds a stretch (about a quarter of a second today)
REPEATS = 5       # stretches of each emulator per swarm (the best counts)
WARMUP_ROUNDS = 12
# goals, as ratios to today's emulator in the same run
GOAL_10K, GOAL_100K, GOAL_SCALING = 3.5, 3.0, 1.8

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASE_DIR = os.path.join(ROOT, "build", "emu-base", BASE_COMMIT[:12])
# what the old core's build and its World need from the repository
BASE_PATHS = ("firmware", "host/csrc", "host/cdefs", "host/build_core.py", "host/tripatrol",
              "protocol")


# ---- one emulator's swarm (runs here, or in the process of today's emulator) -------

class Swarm:
    """An open:N hall's World, warmed up, with its patrollers placed."""

    def __init__(self, triangles: int, threads: int | None):
        from tripatrol.env import build
        from tripatrol.sim.world import World

        env = build(f"open:{triangles}")
        t0 = time.perf_counter()
        kw = {} if threads is None else {"threads": threads}  # today's World has no threads
        self.w = World(env, "lfv-e", max_patrollers=PATROLLERS, move_rounds=3, **kw)
        self.setup = time.perf_counter() - t0
        self.robots, self.triangles = self.w.n_map, env.n
        self.w.run_rounds(WARMUP_ROUNDS)
        for k in range(PATROLLERS):
            self.w.add_patroller(k * env.n // PATROLLERS)
        self.w.run_rounds(5)  # warm the caches
        self.heard0 = self.w.counters()["heard"]

    def run(self, rounds: int) -> float:
        t0 = time.perf_counter()
        self.w.run_rounds(rounds)
        return time.perf_counter() - t0

    def heard(self) -> int:
        return self.w.counters()["heard"]


def serve() -> int:
    """The process of today's emulator: one JSON command a line on stdin,
    one JSON answer a line on stdout."""
    swarm = None
    for line in sys.stdin:
        cmd = json.loads(line)
        if cmd["cmd"] == "swarm":
            swarm = None  # let the last one go first (100,000 robots: 150 MB)
            swarm = Swarm(cmd["triangles"], None)
            out = {"robots": swarm.robots, "setup": swarm.setup}
        elif cmd["cmd"] == "run":
            out = {"s": swarm.run(cmd["rounds"])}
        elif cmd["cmd"] == "heard":
            out = {"heard": swarm.heard()}
        else:
            return 0
        print(json.dumps(out), flush=True)
    return 0


# ---- today's emulator ----------------------------------------------------------------

def _base_core() -> tuple[str | None, str]:
    """build/emu-base/COMMIT/host with today's core built in it, or None and why."""
    host = os.path.join(BASE_DIR, "host")
    built = os.path.join(host, "tripatrol", ".built")
    if os.path.exists(built):
        return host, ""
    if shutil.which("git") is None:
        return None, "git is not installed"
    try:
        archive = subprocess.run(["git", "-C", ROOT, "archive", BASE_COMMIT, *BASE_PATHS],
                                 capture_output=True, check=True).stdout
    except (subprocess.CalledProcessError, OSError) as e:
        err = getattr(e, "stderr", b"") or b""
        return None, f"git cannot export {BASE_COMMIT[:12]} ({err.decode(errors='replace').strip()[:80]})"
    shutil.rmtree(BASE_DIR, ignore_errors=True)
    os.makedirs(BASE_DIR)
    subprocess.run(["tar", "-x", "-C", BASE_DIR], input=archive, check=True)
    print(f"(building today's emulator, {BASE_COMMIT[:12]}, in {os.path.relpath(BASE_DIR, ROOT)})",
          flush=True)
    proc = subprocess.run([sys.executable, "build_core.py"], cwd=host, capture_output=True, text=True)
    if proc.returncode != 0:
        return None, f"its core did not build: {proc.stderr.strip().splitlines()[-1:]}"
    open(built, "w").close()
    return host, ""


class BaseProcess:
    """Today's emulator in a process of its own (its tripatrol package is
    the one built in build/emu-base)."""

    def __init__(self, host: str):
        env = dict(os.environ, PYTHONPATH=host)
        self.p = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--serve"], env=env,
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def _ask(self, **cmd) -> dict:
        self.p.stdin.write(json.dumps(cmd) + "\n")
        self.p.stdin.flush()
        line = self.p.stdout.readline()
        if not line:
            raise SystemExit("bench: today's emulator stopped answering")
        return json.loads(line)

    def swarm(self, triangles: int) -> dict:
        return self._ask(cmd="swarm", triangles=triangles)

    def run(self, rounds: int) -> float:
        return self._ask(cmd="run", rounds=rounds)["s"]

    def heard(self) -> int:
        return self._ask(cmd="heard")["heard"]

    def close(self) -> None:
        try:
            self._ask(cmd="quit")
        except (SystemExit, BrokenPipeError, json.JSONDecodeError):
            pass
        self.p.wait(10)


# ---- the section -----------------------------------------------------------------------

def cores() -> int:
    return max(2, os.cpu_count() or 1)


def _others(quick: bool):
    """Today's emulator (a BaseProcess or None) and whether Kilombo runs;
    one line for each that does not."""
    import bench_kilombo
    base = None
    if quick and not os.path.exists(os.path.join(BASE_DIR, "host", "tripatrol", ".built")):
        print("today's emulator: skipped in --quick (not built yet; `make bench` builds it)")
    else:
        host, why = _base_core()
        if host is None:
            print(f"today's emulator: skipped ({why})")
        else:
            base = BaseProcess(host)
    kilombo = bench_kilombo.available(build=not quick)
    if not kilombo:
        print(f"Kilombo: skipped ({bench_kilombo.why()})")
    return base, kilombo


def bench_emulator(quick: bool, sizes=None, repeats=None) -> list[dict]:
    import bench_kilombo
    sizes = sizes or (SIZES[:2] if quick else SIZES)
    repeats = repeats or (1 if quick else REPEATS)
    base, kilombo = _others(quick)
    print_header()
    rows = []
    try:
        for tri in sizes:
            one, many = Swarm(tri, 1), Swarm(tri, cores())
            if base is not None:
                b = base.swarm(tri)
                if b["robots"] != one.robots:
                    raise SystemExit(f"bench: open:{tri} has {b['robots']} robots today, {one.robots} now")
            rounds = max(5, int((STRETCH / 10 if quick else STRETCH) / one.robots))
            best = {"base": float("inf"), "one": float("inf"), "many": float("inf")}
            for _ in range(repeats):
                if base is not None:
                    best["base"] = min(best["base"], base.run(rounds))
                best["one"] = min(best["one"], one.run(rounds))
                best["many"] = min(best["many"], many.run(rounds))
            heard = {one.heard(), many.heard()} | ({base.heard()} if base is not None else set())
            if len(heard) != 1:
                raise SystemExit(f"bench: open:{tri}: the emulators heard different deliveries {heard}")
            rate = {k: rounds * one.robots / v for k, v in best.items() if v != float("inf")}
            row = dict(robots=one.robots, triangles=one.triangles, rounds=rounds, setup=one.setup,
                       threads=many.w.threads_used, base=rate.get("base"), one=rate["one"],
                       many=rate["many"],
                       heard=(one.heard() - one.heard0) / (repeats * rounds * one.robots),
                       kilombo=None, kilombo_heard=None)
            if kilombo:
                kb = bench_kilombo.measure(one.robots, 1 if quick else 2)
                if kb is None:
                    print(f"Kilombo: {bench_kilombo.why()}")
                else:
                    row["kilombo"], row["kilombo_heard"] = kb["bot_ticks_per_s"], kb["heard"]
            rows.append(row)
            _print_row(row, rows[0])
            del one, many
    finally:
        if base is not None:
            base.close()
    return rows


def print_header() -> None:
    print("emulator: mapping-robot-rounds per second (lfv-e, 4 patrollers, lossless, synchronous), "
          "best of the stretches each emulator ran in turns; Kilombo: bot-ticks per second")
    print(f"{'robots':>8} {'triangles':>9} {'rounds':>7} {'today M/s':>10} {'1 thread':>15} "
          f"{f'{cores()} threads (used)':>20} {'scaling':>8} {'cost vs 200':>12} {'heard/rr':>8} "
          f"{'Kilombo M/s':>11} {'heard':>6} {'vs Kilombo':>10} {'setup s':>8}")


def _ratio(x, base) -> str:
    return f"({x / base:4.2f}x)" if base else ""


def _print_row(r: dict, first: dict) -> None:
    today = f"{r['base'] / 1e6:10.2f}" if r["base"] else f"{'-':>10}"
    print(f"{r['robots']:>8} {r['triangles']:>9} {r['rounds']:>7} {today} "
          f"{r['one'] / 1e6:6.2f} {_ratio(r['one'], r['base']):>8} "
          f"{r['many'] / 1e6:6.2f} {_ratio(r['many'], r['base']):>8} ({r['threads']:>2}) "
          f"{r['many'] / r['one']:7.2f}x "
          f"{first['one'] / r['one']:12.2f} {r['heard']:8.1f} "
          + (f"{r['kilombo'] / 1e6:11.2f} {r['kilombo_heard']:6.1f} {r['many'] / r['kilombo']:9.2f}x"
             if r["kilombo"] else f"{'-':>11} {'-':>6} {'-':>10}")
          + f" {r['setup']:8.2f}", flush=True)


def print_summary(rows: list[dict]) -> None:
    worst = max(rows[0]["one"] / r["one"] for r in rows)
    near = lambda n: min(rows, key=lambda r: abs(r["robots"] - n))
    r10, r100 = near(10_000), near(100_000)
    print(f"\nemulator: cost per robot-round at most {worst:.2f}x the 200-robot swarm's (1 thread); "
          f"{r10['many'] / 1e6:.2f} M robot-rounds/s at {r10['robots']} robots on {r10['threads']} "
          f"threads, {r10['one'] / 1e6:.2f} M on 1")
    print(f"emulator: thread scaling at {r10['robots']} robots {r10['many'] / r10['one']:.2f}x from 1 "
          f"to {r10['threads']} threads (goal >= {GOAL_SCALING}x)")
    for r in rows:
        if r["kilombo"]:
            print(f"emulator: {r['many'] / r['kilombo']:.2f}x Kilombo's bot-ticks/s at {r['robots']} "
                  f"robots ({r['many'] / 1e6:.2f} against {r['kilombo'] / 1e6:.2f} M)")
    for r, goal in ((r10, GOAL_10K), (r100, GOAL_100K)):
        if r["base"]:
            print(f"emulator: at {r['robots']} robots {r['many'] / r['base']:.2f}x today's rate "
                  f"({r['many'] / 1e6:.2f} against {r['base'] / 1e6:.2f} M robot-rounds/s; goal >= "
                  f"{goal}x)")


def run_section(quick: bool, sizes=None, repeats=None) -> list[dict]:
    rows = bench_emulator(quick, sizes, repeats)
    print_summary(rows)
    return rows


if __name__ == "__main__":
    if sys.argv[1:] == ["--serve"]:
        sys.exit(serve())
    import argparse
    ap = argparse.ArgumentParser(description="the emulator section of make bench alone")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sizes", type=lambda t: [int(x) for x in t.split(",")], default=None,
                    metavar="T,T,...", help=f"triangles of the open:T halls (default {SIZES})")
    ap.add_argument("--repeats", type=int, default=None, metavar="K", help="stretches of each")
    a = ap.parse_args()
    run_section(a.quick, a.sizes, a.repeats)
