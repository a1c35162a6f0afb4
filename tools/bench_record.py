"""`make bench`, logs section: recording emulated robots
(`run_emulated(record=DIR)`, `tripatrol sim --emulate --record DIR`)
against the same run without recording, in the same process.

Two runs, each best of REPEATS (recorded and plain runs interleaved):
- paper193 (117 mapping robots, 3 patrollers, lfv-e, move_rounds 1),
  100 of its 120 robots recorded (mapping robots 0-96 and the
  patrollers), ROUNDS rounds;
- an open:2000 hall (about 1,000 mapping robots, 4 patrollers), 100
  mapping robots recorded.
Wall time of the whole `run_emulated` call (set-up, files closed
included) and the CPU time of the process (the writer thread included).

For paper193 also, in the same run:
- the recorder's C side alone: the same world with the same 100 loggers
  attached (black box on) and emptied each round by the recorder into
  chunks that are then thrown away: what the firmware's logger and the
  recorder cost before any compression or file;
- the capture path the recorder used before (each round's records framed,
  deframed, decoded and written with their decoded copies, `Capture` on a
  `LogWriter`), timed on one recorded robot's rounds and scaled to 100
  robots: what recording cost before.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import time

ROUNDS, QUICK_ROUNDS = 3600, 300
REPEATS = 3
RECORDED = 100
TARGET_RATIO = 2.0
CAPTURE_ROUNDS = 200  # rounds of one robot timed through the capture path


def _timed(fn) -> tuple[float, float]:
    c0, t0 = time.process_time(), time.perf_counter()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def _pair(env, robots: int, rounds: int, ids: list, repeats: int) -> dict:
    from tripatrol.sim.emulator import run_emulated
    tmp = tempfile.mkdtemp(prefix="tripatrol-bench-record-")
    out = os.path.join(tmp, "run")

    def plain():
        run_emulated(env, "lfv-e", robots=robots, rounds=rounds, move_rounds=1)

    def recorded():
        run_emulated(env, "lfv-e", robots=robots, rounds=rounds, move_rounds=1, record=out,
                     record_robots=ids, record_force=True)

    try:
        plain(), recorded()  # warm: imports, the environment's caches
        best = {"plain": (float("inf"), 0.0), "recorded": (float("inf"), 0.0)}
        for _ in range(repeats):
            for name, fn in (("plain", plain), ("recorded", recorded)):
                wall, cpu = _timed(fn)
                if wall < best[name][0]:
                    best[name] = (wall, cpu)
        size = sum(os.path.getsize(os.path.join(out, f)) for f in os.listdir(out))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dict(plain_s=best["plain"][0], plain_cpu=best["plain"][1], rec_s=best["recorded"][0],
                rec_cpu=best["recorded"][1], bytes=size, files=len(ids))


def _c_side(env, robots: int, rounds: int, ids: list, repeats: int) -> float:
    """Seconds of the world's rounds with the loggers and the recorder on,
    chunks thrown away when full (no compression, no file)."""
    from tripatrol._core import ffi, lib
    from tripatrol.logs.robotlog import RobotLogger
    from tripatrol.sim.kernel import spread_starts
    from tripatrol.sim.world import ROLE_MAPPING, ROLE_PATROLLER, World
    best = float("inf")
    for _ in range(repeats):
        w = World(env, "lfv-e", max_patrollers=robots, move_rounds=1)
        w.run_rounds(12)  # the emulator's warm-up
        for s in spread_starts(env.n, robots):
            w.add_patroller(s)
        index = {int(r): i for i, r in enumerate(w.ids.tolist())}
        n, full = len(ids), 64 * 1024
        cap = full + int(lib.TP_REC_ROOM)
        bots, flags, keep = ffi.new("tp_rec_bot[]", n), ffi.new("uint8_t[]", n), []
        for k, rid in enumerate(ids):
            i = index[rid]
            lg = RobotLogger(rid, ROLE_PATROLLER if i >= w.n_map else ROLE_MAPPING, 500)
            lg.black_box()
            w.attach_logger(i, lg)
            w.attach_black_box(i)
            chunk, idx = ffi.new("uint8_t[]", cap), ffi.new("uint8_t[]", lib.tp_rec_index_cap(cap))
            lib.tp_rec_bot_init(bots + k, lg.ptr, ffi.addressof(w.w.nodes[i]), ffi.addressof(w.w.bots[i], "alive"),
                                1, chunk, cap, idx, len(idx))
            keep += [lg, chunk, idx]
        t0 = time.perf_counter()
        for r in range(rounds):
            if lib.tp_rec_before(bots, n, r, flags):
                for k in range(n):
                    if flags[k]:
                        lib.tp_rec_clear(bots + k)
                        lib.tp_rec_before(bots + k, 1, r, flags + k)
            w.run_rounds(1)
            if lib.tp_rec_after(bots, n, r, full, flags):
                for k in range(n):
                    if flags[k]:
                        lib.tp_rec_clear(bots + k)
                        lib.tp_rec_take(bots + k, r)
        best = min(best, time.perf_counter() - t0)
    return best


def _capture_path(env, robots: int) -> float:
    """Seconds per robot-round of the capture path the recorder used before
    (framed, deframed, decoded, written with the decoded copies), on the
    rounds of one recorded robot (mapping robot 90: 12 neighbours)."""
    from tripatrol import protocol
    from tripatrol.link.framing import encode_frame
    from tripatrol.logs.capture import END_CLOSED, Capture
    from tripatrol.logs.mcapio import LogWriter, read_raw
    from tripatrol.sim.emulator import run_emulated
    tmp = tempfile.mkdtemp(prefix="tripatrol-bench-capture-")
    try:
        run_emulated(env, "lfv-e", robots=robots, rounds=CAPTURE_ROUNDS, move_rounds=1,
                     record=os.path.join(tmp, "run"), record_robots=[90])
        records = read_raw(os.path.join(tmp, "run", "robot-90.mcap")).records
        rounds: dict[int, list] = {}
        for t, raw in records:
            rounds.setdefault(t, []).append(bytes(raw))
        proto = protocol.get()
        t0 = time.process_time()
        cap = Capture(LogWriter(os.path.join(tmp, "capture.mcap"), proto, "bench"), proto)
        for t, recs in rounds.items():
            cap.feed_bytes(b"".join(encode_frame(r) for r in recs), t)
        cap.finish(END_CLOSED)
        return (time.process_time() - t0) / len(rounds)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def bench_record(quick: bool) -> list[dict]:
    from tripatrol.env import build, resolve
    rounds, repeats = (QUICK_ROUNDS, 1) if quick else (ROUNDS, REPEATS)
    rows = []
    env = resolve("paper193")
    ids = list(range(RECORDED - 3)) + [65532, 65533, 65534]  # the 3 patrollers' ids
    row = dict(what="paper193: 100 of 120 robots", rounds=rounds, **_pair(env, 3, rounds, ids, repeats))
    row["c_side_s"] = _c_side(env, 3, rounds, ids, repeats)
    row["capture_rr_s"] = _capture_path(env, 3)
    rows.append(row)
    _print_row(row)
    hall = build("open:2000")
    rows.append(dict(what="open:2000 hall: 100 of ~1,000 robots", rounds=rounds,
                     **_pair(hall, 4, rounds, list(range(0, 10 * RECORDED, 10)), repeats)))
    _print_row(rows[-1])
    return rows


def print_header() -> None:
    print(f"{'run':<38} {'rounds':>6} {'plain s':>8} {'recorded s':>10} {'x plain':>8} "
          f"{'CPU x':>6} {'MB':>6} {'us/robot-round':>15}")


def _print_row(r: dict) -> None:
    per = (r["rec_s"] - r["plain_s"]) / (r["files"] * r["rounds"]) * 1e6
    print(f"{r['what']:<38} {r['rounds']:>6} {r['plain_s']:8.3f} {r['rec_s']:10.3f} "
          f"{r['rec_s'] / r['plain_s']:7.2f}x {r['rec_cpu'] / r['plain_cpu']:5.2f}x "
          f"{r['bytes'] / 1e6:6.1f} {per:15.2f}", flush=True)


def summary(rows: list[dict]) -> str:
    a, b = rows
    lines = []
    floor = a["plain_s"] + a["c_side_s"]
    before = a["plain_s"] + a["capture_rr_s"] * a["files"] * a["rounds"]
    lines.append(f"paper193, the recorder's C side alone (loggers and recorder, no file): "
                 f"{a['c_side_s']:.3f} s on top of the plain run, {floor / a['plain_s']:.2f}x it "
                 "(what the firmware's logger and the recorder cost)")
    lines.append(f"paper193, the capture path the recorder used before: {a['capture_rr_s'] * 1e6:,.0f} us "
                 f"per robot-round, so about {before:,.0f} s for this run ({before / a['plain_s']:,.0f}x "
                 f"plain; now {a['rec_s'] / a['plain_s']:.2f}x, {before / a['rec_s']:,.0f}x faster)")
    for r in rows:
        ok = "met" if r["rec_s"] / r["plain_s"] <= TARGET_RATIO else "NOT met"
        lines.append(f"recording {r['what']}: {r['rec_s'] / r['plain_s']:.2f}x the run without recording "
                     f"(target <= {TARGET_RATIO:g}x: {ok})")
    return "\n".join(lines)
