#!/usr/bin/env python3
"""`make bench`: speed of tripatrol's C paths against baselines in the same run.

Absolute figures on these shared machines are noisy; each section therefore
prints a ratio against a baseline measured a moment earlier in the same
process, and that ratio is what docs/BENCHMARKS.md tracks.

Sections:
  kernel   graph-level kernel vs the pure-Python reference of the spec
           (tests/reference.py), robot-steps per second.
  emulator mapping-robot-rounds per second of the swarm emulator at about
           200, 2,000, 10,000, 20,000 and 100,000 robots, on 1 thread and
           on every core, against the emulator before its threaded step
           (built from git) in the same run (tools/bench_emulator.py).
  flash    flashing a 32 KB image at 230400 baud into the host build of the
           boot loader over a pty, against the time the protocol's own
           bytes need on the wire (tools/bench_flash.py).
  logs     log capture: decoding and writing a saturated
           230400-baud stream and a 1 Mbit/s CAN bus (8,000 frames/s) to an
           MCAP file, as the fraction of one core it takes per second of
           stream (CPU time / stream time), against writing the same raw
           bytes to a plain file; and recording 100 emulated robots
           against the same run without recording (tools/bench_record.py).
  reflash  re-flashing 16, 100 and 1000 robots over a lossy radio with a
           32 KB signed image: radio packets per image packet against the
           limit 1/(1-p), coded repairs (RLNC) against repair-by-resend
           with perfect requests (tools/bench_reflash.py).
  ronebl   the r-one's own loader programming 16 and 100 robots over its
           radio with the same image and losses as reflash: radio packets
           per image packet, robots finished (tools/bench_ronebl.py); also
           printed by the reflash section, beside it.
  sweep    1,000 short kernel cells run as `tripatrol sweep` runs them
           (batched): cells per second and the scheduling overhead per
           cell on a dask LocalCluster of 2 workers, against the engine's
           serial path; two plain processes and one dask task per cell
           for comparison (tools/bench_sweep.py).
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "tests"))
sys.path.insert(0, HERE)

import reference  # tests/reference.py
from tripatrol.graph import grid_dual
from tripatrol.policies import POLICIES
from tripatrol.sim import run_graph, spread_starts

REFERENCE_POLICIES = ("lrv-v", "lfv-v", "lrv-e", "lfv-e", "rotor")
KERNEL_TARGET = 75e6  # robot-steps/s, lfv-e with 15 robots
RATIO_TARGET = 100.0


def best_rate(fn, robot_steps: int, repeats: int) -> float:
    """Robot-steps per second of the fastest of `repeats` runs."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return robot_steps / best


def bench_kernel(quick: bool) -> list[dict]:
    graphs = [grid_dual(10, 10), grid_dual(100, 100)]  # 200 and 20,000 triangles
    kernel_work = 2_000_000 if quick else 30_000_000  # robot-steps per kernel run
    ref_work = 20_000 if quick else 300_000
    rows = []
    for g in graphs:
        adjacency = g.adjacency
        for r in (1, 15):
            starts = spread_starts(g.n, r)
            for policy in POLICIES:
                steps = kernel_work // r
                k_rate = best_rate(lambda g=g, policy=policy, starts=starts, steps=steps:
                                   run_graph(g, policy, starts, steps), steps * r,
                                   1 if quick else 3)
                ref_rate = None
                if policy in REFERENCE_POLICIES:
                    rsteps = ref_work // r
                    ref_rate = best_rate(lambda adjacency=adjacency, policy=policy, starts=starts, rsteps=rsteps:
                                         reference.run(adjacency, policy, starts, rsteps),
                                         rsteps * r, 1)
                rows.append(dict(n=g.n, robots=r, policy=policy, kernel=k_rate, reference=ref_rate))
                ratio = f"{k_rate / ref_rate:8.0f}x" if ref_rate else "        -"
                ref = f"{ref_rate / 1e6:9.3f}" if ref_rate else "        -"
                print(f"{g.n:>6} {r:>6} {policy:>7} {k_rate / 1e6:10.1f} {ref} {ratio}", flush=True)
    return rows


# ---- logs ---------------------------------------------------------------------------

UART_BYTES_PER_S = 230400 // 10   # 8N1: 10 bits a byte
CAN_FRAMES_PER_S = 8000           # 1 Mbit/s, extended frames of 8 bytes


def _cpu(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def _standin_stream(seconds: float):
    """A saturated serial stream: stand-in robots' real records (C encoder),
    as many as 230400 baud carries in `seconds`."""
    from tripatrol.link.framing import encode_frame
    from tripatrol.logs.standin import StandinRobot
    bots = [StandinRobot(r, seed=r, events=(3, 10)) for r in range(1, 9)]  # event-heavy: many small records
    want = int(UART_BYTES_PER_S * seconds)
    records, size = [], 0
    while size < want:
        for b in bots:
            for rec in b.step():
                records.append(rec)
                size += len(encode_frame(rec))
    return records


def bench_logs(quick: bool) -> dict:
    import tempfile

    from tripatrol import protocol
    from tripatrol.link.can import to_messages
    from tripatrol.link.framing import FrameDecoder, encode_frame
    from tripatrol.logs.capture import Capture
    from tripatrol.logs.mcapio import LogWriter

    proto = protocol.get()
    seconds = 3.0 if quick else 20.0
    tmp = tempfile.mkdtemp(prefix="tripatrol-bench-")
    out = {}

    # serial: reads of 1/20 s of stream, a flush every 0.5 s of stream
    records = _standin_stream(seconds)
    data = b"".join(encode_frame(r) for r in records)
    stream_s = len(data) / UART_BYTES_PER_S
    step = UART_BYTES_PER_S // 20
    chunks = [data[i:i + step] for i in range(0, len(data), step)]

    def raw_file():
        with open(os.path.join(tmp, "raw.bin"), "wb") as f:
            for i, c in enumerate(chunks):
                f.write(c)
                if i % 10 == 9:
                    f.flush()

    def decode_only():
        d = FrameDecoder()
        for c in chunks:
            for r in d.feed(c):
                proto.decode(r)

    def capture(compression):
        def run():
            w = LogWriter(os.path.join(tmp, f"serial-{compression}.mcap"), proto, "bench",
                          flush_every=1e9, compression=compression, force=True)  # a scratch file, again each repeat
            cap = Capture(w, proto)
            for i, c in enumerate(chunks):
                cap.feed_bytes(c)
                if i % 10 == 9:
                    w.status(time.time_ns(), cap.stats())
                    w.flush()
            cap.finish()
            assert cap.records == len(records) and cap.bad_frames == 0
        return run

    rows = [("raw file write (baseline)", raw_file), ("frame + decode, no file", decode_only),
            ("capture to MCAP, zstd", capture("zstd")), ("capture to MCAP, no compression", capture("none"))]
    print(f"serial: {len(data)} bytes = {stream_s:.1f} s of a saturated 230400-baud stream, "
          f"{len(records)} records ({len(records) / stream_s:.0f}/s)")
    print(f"{'what':<34} {'CPU s':>7} {'core fraction':>14} {'x baseline':>11}")
    base = None
    for name, fn in rows:
        cpu = min(_cpu(fn) for _ in range(1 if quick else 3))
        base = base or cpu
        out[f"serial {name}"] = cpu / stream_s
        print(f"{name:<34} {cpu:7.4f} {cpu / stream_s:14.4f} {cpu / base:10.0f}x", flush=True)

    # CAN: 8,000 frames/s, as python-can Messages the bus would deliver
    n_frames = int(CAN_FRAMES_PER_S * seconds)
    msgs = []
    i = 0
    while len(msgs) < n_frames:
        for m in to_messages(records[i % len(records)], timestamp=time.time()):
            msgs.append(m)
        i += 1
    msgs = msgs[:n_frames]
    can_s = len(msgs) / CAN_FRAMES_PER_S
    import struct
    packer = struct.Struct(">IB8s")

    def can_raw_file():
        with open(os.path.join(tmp, "raw-can.bin"), "wb") as f:
            for k, m in enumerate(msgs):
                f.write(packer.pack(m.arbitration_id, m.dlc, bytes(m.data)))
                if k % 4000 == 3999:
                    f.flush()

    def can_capture():
        w = LogWriter(os.path.join(tmp, "can.mcap"), proto, "bench", flush_every=1e9, force=True)
        cap = Capture(w, proto)
        for k, m in enumerate(msgs):
            cap.feed_can(m)
            if k % 4000 == 3999:
                w.status(time.time_ns(), cap.stats())
                w.flush()
        cap.finish()

    def can_virtual_bus():
        import can
        a = can.Bus(interface="virtual", channel="tripatrol-bench")
        b = can.Bus(interface="virtual", channel="tripatrol-bench")
        t0 = time.process_time()
        for k in range(0, len(msgs), 1000):
            for m in msgs[k:k + 1000]:
                a.send(m)
            while b.recv(0) is not None:
                pass
        cpu = time.process_time() - t0
        a.shutdown()
        b.shutdown()
        return cpu

    print(f"\ncan: {len(msgs)} frames = {can_s:.1f} s of a 1 Mbit/s bus at {CAN_FRAMES_PER_S} frames/s")
    print(f"{'what':<34} {'CPU s':>7} {'core fraction':>14} {'x baseline':>11}")
    base = None
    for name, fn in [("raw file write (baseline)", can_raw_file), ("capture to MCAP, zstd", can_capture)]:
        cpu = min(_cpu(fn) for _ in range(1 if quick else 3))
        base = base or cpu
        out[f"can {name}"] = cpu / can_s
        print(f"{name:<34} {cpu:7.4f} {cpu / can_s:14.4f} {cpu / base:10.0f}x", flush=True)
    cpu = can_virtual_bus()
    out["can virtual bus send+recv"] = cpu / can_s
    print(f"{'(python-can virtual bus, for scale)':<34} {cpu:7.4f} {cpu / can_s:14.4f} {cpu / base:10.0f}x")
    import shutil
    shutil.rmtree(tmp, ignore_errors=True)
    return out


# ---- replay ---------------------------------------------------------------------------

REPLAY_ENV, REPLAY_ROBOT, REPLAY_PATROLLERS = "paper193", 90, 3
REPLAY_ROUNDS = 7200          # one hour of 500 ms rounds
REPLAY_TARGET_S = 1.0         # one robot's hour replays well under this
#: the 100-robot hour: mapping robots 0-96 and the 3 patrollers, replayed by the command
REPLAY_DIR_ROBOTS = "0-96,65532-65534"
REPLAY_DIR_TARGET_S = 3.0
#: that hour before the tape moved to C (docs/BENCHMARKS.md, one idle core)
REPLAY_DIR_BEFORE_S = (9.0, 10.0)


def bench_replay(quick: bool, rounds: int | None = None) -> dict:
    """Record 100 robots' hour once (untimed), then: one robot's rounds
    replayed per second (best of 3) against the emulator's robot-rounds per
    second on the same environment, and against the replay loop as it was
    (tests/replay_reference.py) on the same tape; and the 100 robots'
    files replayed by the command (`tripatrol replay DIR`, start-up
    included), on its default process pool and on one process."""
    import shutil
    import subprocess
    import tempfile

    import replay_reference  # tests/replay_reference.py
    from tripatrol import protocol
    from tripatrol.env import resolve
    from tripatrol.logs.mcapio import read_log
    from tripatrol.replay.run import replay
    from tripatrol.replay.tape import read_records, read_tape, robots_in
    from tripatrol.sim.emulator import run_emulated
    from tripatrol.sim.kernel import spread_starts
    from tripatrol.sim.record import parse_robot_ids
    from tripatrol.sim.world import World

    rounds = rounds or (300 if quick else REPLAY_ROUNDS)
    repeats = 1 if quick else 3
    env = resolve(REPLAY_ENV)
    proto = protocol.get()  # loaded once, as `tripatrol replay` does
    tmp = tempfile.mkdtemp(prefix="tripatrol-bench-replay-")
    try:
        t0 = time.perf_counter()
        run_emulated(env, "lfv-e", robots=REPLAY_PATROLLERS, rounds=rounds, move_rounds=1, record=tmp,
                     record_robots=parse_robot_ids(REPLAY_DIR_ROBOTS))
        record_s = time.perf_counter() - t0
        path = os.path.join(tmp, f"robot-{REPLAY_ROBOT}.mcap")
        size = os.path.getsize(path)
        dir_size = sum(os.path.getsize(os.path.join(tmp, f)) for f in os.listdir(tmp))

        whole = loop = float("inf")
        verdict = None
        for _ in range(repeats):
            t0 = time.perf_counter()
            log = read_records(path)
            tape = read_tape(log, robots_in(log)[0])
            t1 = time.perf_counter()
            verdict = replay(tape, proto=proto)
            t2 = time.perf_counter()
            whole, loop = min(whole, t2 - t0), min(loop, t2 - t1)
        if not verdict.identical:
            raise SystemExit(f"bench: the replay of its own recording diverges at round "
                             f"{verdict.first_divergence.round}")
        replayed = verdict.rounds
        # the loop as it was, one C call a round from Python, on read_log's tape
        slow_tape = read_tape(read_log(path), REPLAY_ROBOT)
        old_loop = float("inf")
        for _ in range(repeats):
            t0 = time.perf_counter()
            old = replay_reference.replay(slow_tape, proto=proto)
            old_loop = min(old_loop, time.perf_counter() - t0)
        if old.to_dict() != verdict.to_dict():
            raise SystemExit("bench: the replay loop and the reference loop disagree")

        # the command on the whole directory
        cmd = [sys.executable, "-m", "tripatrol", "replay", tmp, "--env", REPLAY_ENV]
        dir_s = {}
        for name, extra in (("default", []), ("serial", ["--scheduler", "serial"])):
            best = float("inf")
            for _ in range(repeats):
                t0 = time.perf_counter()
                r = subprocess.run(cmd + extra, capture_output=True, text=True)
                best = min(best, time.perf_counter() - t0)
                if r.returncode != 0:
                    raise SystemExit(f"bench: tripatrol replay DIR exited {r.returncode}: {r.stderr.strip()}")
            dir_s[name] = best
        files = len(os.listdir(tmp))

        # the emulator on the same environment: lfv-e, the same patrollers, move_rounds 1
        w = World(env, "lfv-e", max_patrollers=REPLAY_PATROLLERS, move_rounds=1)
        for s in spread_starts(env.n, REPLAY_PATROLLERS):
            w.add_patroller(s)
        emu_rounds = max(50, int((2e5 if quick else 6e6) / w.n_map))
        w.run_rounds(5)
        dt = float("inf")
        for _ in range(repeats):
            t0 = time.perf_counter()
            w.run_rounds(emu_rounds)
            dt = min(dt, time.perf_counter() - t0)
        emu_rate = emu_rounds * w.n_map / dt
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    from tripatrol.engine import default_workers
    return dict(rounds=replayed, size=size, record_s=record_s, whole_s=whole, loop_s=loop,
                whole_rate=replayed / whole, loop_rate=replayed / loop, emu_rate=emu_rate,
                emu_robots=w.n_map, old_loop_s=old_loop, files=files, dir_bytes=dir_size,
                dir_default_s=dir_s["default"], dir_serial_s=dir_s["serial"], workers=default_workers(),
                hour=rounds == REPLAY_ROUNDS)


def print_replay(res: dict) -> None:
    print(f"recorded {res['files']} robots of {REPLAY_ENV} ({REPLAY_PATROLLERS} patrollers, lfv-e) for "
          f"{res['rounds']} rounds, {res['dir_bytes'] / 1e6:.1f} MB, in {res['record_s']:.1f} s (untimed); "
          f"robot {REPLAY_ROBOT}'s file {res['size'] / 1e6:.2f} MB")
    print(f"{'what':<34} {'s':>8} {'rounds/s':>12} {'vs emulator':>12}")
    emu = res["emu_rate"]
    for name, s, rate in (("replay, file to verdict", res["whole_s"], res["whole_rate"]),
                          ("replay loop alone", res["loop_s"], res["loop_rate"]),
                          ("the loop as it was (Python)", res["old_loop_s"], res["rounds"] / res["old_loop_s"])):
        print(f"{name:<34} {s:8.3f} {rate:12,.0f} {rate / emu:11.3f}x")
    print(f"{'emulator (' + str(res['emu_robots']) + ' mapping robots)':<34} {'':>8} {emu:12,.0f} "
          f"{'1.000x':>12}  robot-rounds/s")
    hour = REPLAY_ROUNDS / res["whole_rate"]
    print(f"\nreplay speed: {res['whole_rate']:,.0f} rounds/s from the file ({res['loop_rate']:,.0f} in the "
          f"loop, {res['old_loop_s'] / res['loop_s']:.1f}x the loop as it was), {res['whole_rate'] / emu:.3f}x the "
          f"emulator's {emu:,.0f} robot-rounds/s; at this rate a robot's hour ({REPLAY_ROUNDS} rounds) takes "
          f"{hour:.3f} s (target < {REPLAY_TARGET_S:.0f} s)")
    lo, hi = REPLAY_DIR_BEFORE_S
    what, before = "hour", (f"; before: {lo:.0f}-{hi:.0f} s on an idle core, {lo / res['dir_default_s']:.0f}-"
                            f"{hi / res['dir_default_s']:.0f}x")
    if not res["hour"]:
        what, before = f"{res['rounds']} rounds", ""
    print(f"tripatrol replay DIR, {res['files']} robots' {what}, the command with its start-up: "
          f"{res['dir_default_s']:.2f} s on its process pool ({res['workers']} workers), "
          f"{res['dir_serial_s']:.2f} s on one process (target < {REPLAY_DIR_TARGET_S:.0f} s for the hour{before})")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small runs (a smoke test, not a measurement)")
    ap.add_argument("--section", default="all",
                    choices=("all", "kernel", "emulator", "physics", "logs", "replay", "flash", "reflash",
                             "ronebl", "sweep"))
    ap.add_argument("--replay-rounds", type=int, default=None, metavar="N",
                    help="replay section: rounds to record (default 7200, 300 with --quick)")
    args = ap.parse_args()
    print(f"tripatrol bench on {platform.machine()}, Python {platform.python_version()}, "
          f"{os.cpu_count()} cores{' (quick)' if args.quick else ''}\n")
    if args.section in ("all", "kernel"):
        print("kernel: robot-steps per second, C kernel vs pure-Python reference (same graph, same run)")
        print(f"{'n':>6} {'robots':>6} {'policy':>7} {'kernel M/s':>10} {'ref M/s':>9} {'ratio':>9}")
        rows = bench_kernel(args.quick)
        ratios = [r["kernel"] / r["reference"] for r in rows if r["reference"]]
        target = [r for r in rows if r["policy"] == "lfv-e" and r["robots"] == 15]
        print(f"\nkernel/reference ratio: min {min(ratios):.0f}x, max {max(ratios):.0f}x "
              f"(target >= {RATIO_TARGET:.0f}x)")
        for r in target:
            print(f"lfv-e, 15 robots, n={r['n']}: {r['kernel'] / 1e6:.1f} M robot-steps/s "
                  f"(target >= {KERNEL_TARGET / 1e6:.0f} M)")
    if args.section in ("all", "emulator"):
        import bench_emulator
        print()
        bench_emulator.run_section(args.quick)
    if args.section in ("all", "physics"):
        import bench_physics
        print("\nphysics: the emulator with the patrollers driving, against the same swarm without "
              f"(best of {1 if args.quick else bench_physics.REPEATS}, in turn)")
        bench_physics.print_physics(bench_physics.bench_physics(args.quick))
    if args.section in ("all", "logs"):
        print("\nlogs: capture CPU time per second of stream (1.0 = one whole core)")
        res = bench_logs(args.quick)
        print(f"\nlog capture: serial {res['serial capture to MCAP, zstd']:.3f} of a core, "
              f"CAN {res['can capture to MCAP, zstd']:.3f} of a core (target < 1)")
        import bench_record
        print(f"\nrecording emulated robots (run_emulated(record=...)): wall time of the run against the same "
              f"run without recording, best of {1 if args.quick else bench_record.REPEATS}")
        bench_record.print_header()
        print("\n" + bench_record.summary(bench_record.bench_record(args.quick)))
    if args.section in ("all", "replay"):
        print("\nreplay: one robot's recorded rounds replayed per second (best of "
              f"{1 if args.quick else 3}), against the emulator on the same environment; a 100-robot "
              "directory replayed by the command")
        print_replay(bench_replay(args.quick, args.replay_rounds))
    if args.section in ("all", "flash"):
        import bench_flash
        print(f"\nflash: a {bench_flash.IMAGE_BYTES // 1024} KB image into the boot loader's host build at "
              f"{bench_flash.BAUD} baud over a pty (best of {1 if args.quick else 3})")
        bench_flash.print_flash(bench_flash.bench_flash(args.quick))
    if args.section in ("all", "reflash"):
        import bench_reflash
        print(f"\nreflash: a {bench_reflash.IMAGE_BYTES // 1024} KB signed image to a swarm over a lossy "
              "radio, radio packets (gateway + reports) per image packet, RLNC vs resend")
        bench_reflash.print_header()
        print("\n" + bench_reflash.summary(bench_reflash.bench_reflash(args.quick)))
    if args.section in ("all", "reflash", "ronebl"):
        # in the reflash section too: the r-one's own loader is the anchor a
        # lab compares tripatrol's coded re-flash with
        import bench_ronebl
        print("\nronebl: the same image to a swarm by the r-one's own loader over its radio, radio packets "
              "(host and replies) per image packet (28 bytes of a segment that differs)")
        bench_ronebl.print_header()
        print("\n" + bench_ronebl.summary(bench_ronebl.bench_ronebl(args.quick)))
    if args.section in ("all", "sweep"):
        import bench_sweep
        bench_sweep.print_header(args.quick)
        bench_sweep.print_sweep(bench_sweep.bench_sweep(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
