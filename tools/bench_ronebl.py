"""`make bench`, ronebl section: the r-one's own loader programming a swarm
over its radio (the stand-in of host/ronebl in the emulated swarm,
tripatrol.reflash.ronebl.run_swarm), beside tripatrol's coded re-flash
(tools/bench_reflash.py): the same 32 KB image, the same losses.

The image goes from 0 (ronebl sends its program area from there) over an
older build in every robot's flash, every byte different, so the 8
segments of 4 KB the image covers differ.  "image
packet": 28 bytes of a segment that differs (147 packets a segment), the
unit ronebl sends; radio packets: everything on the air, the host's
broadcasts (PROGRAM_TIME, CRC table, queries, segments, REBOOT) and the
robots' replies.  The limit 1/(1-p) is the same as the reflash table's.
"finished": robots whose whole program area matched in the end; the
others are left in ronebl (given up, or lost after they answered), which
a lab must find and flash again, as the console cannot tell them.
Simulated time: ronebl's gaps and waits, boot.json's estimates of a
packet's air time and the reply wait.
"""
from __future__ import annotations

import time

ROBOTS = (16, 100)
LOSSES = (0.0, 0.1, 0.3, 0.5)
QUICK_ROBOTS = (16,)
QUICK_LOSSES = (0.0, 0.3)
SEEDS = 3
GOAL_ROBOTS, GOAL_LOSS = 100, 0.3


def bench_ronebl(quick: bool) -> list[dict]:
    import bench_reflash
    from tripatrol.reflash import ronebl
    image = bench_reflash.signed_image()
    seeds = range(1, 2 if quick else 1 + SEEDS)
    rows = []
    for n in QUICK_ROBOTS if quick else ROBOTS:
        for p in QUICK_LOSSES if quick else LOSSES:
            t0 = time.perf_counter()
            runs = [ronebl.run_swarm(image, n, loss=p, seed=s) for s in seeds]
            wall = (time.perf_counter() - t0) / len(runs)
            image_packets = runs[0]["image_packets"]
            radio = sum(r["radio_packets"] for r in runs) / len(runs)
            finished = [sum(x["truth"] == "finished" for x in r["per_robot"]) for r in runs]
            timed_out = [r["console"].counts()["timed out"] for r in runs]
            row = dict(robots=n, loss=p, radio=radio, image=image_packets, per=radio / image_packets,
                       limit=1.0 / (1.0 - p), finished=sum(finished) / len(runs), finished_min=min(finished),
                       timed_out=sum(timed_out) / len(runs),
                       segments=sum(r["sent"]["segments"] for r in runs) / len(runs) / image_packets,
                       sim_s=sum(r["seconds"] for r in runs) / len(runs), seconds=wall, seeds=len(runs))
            rows.append(row)
            print_row(row)
    return rows


def print_header() -> None:
    print(f"{'robots':>6} {'loss':>5} {'radio pkts':>10} {'per image pkt':>13} {'x limit':>8} "
          f"{'segment pkts':>12} {'finished':>9} {'min':>4} {'timed out':>9} {'sim s':>6} {'wall s':>7}")


def print_row(r: dict) -> None:
    print(f"{r['robots']:6d} {100 * r['loss']:4.0f}% {r['radio']:10,.0f} {r['per']:13.3f} "
          f"{r['per'] / r['limit']:7.3f}x {r['segments']:12.3f} {r['finished']:9.1f} {r['finished_min']:4d} "
          f"{r['timed_out']:9.1f} {r['sim_s']:6.1f} {r['seconds']:7.2f}", flush=True)


def summary(rows: list[dict]) -> str:
    r = next((x for x in rows if x["robots"] == GOAL_ROBOTS and x["loss"] == GOAL_LOSS), rows[-1])
    return (f"ronebl: at {100 * r['loss']:.0f} % loss with {r['robots']} robots: {r['per']:.2f} radio packets "
            f"per image packet ({r['per'] / r['limit']:.2f} x the limit), {r['finished']:.1f} of "
            f"{r['robots']} finished (fewest {r['finished_min']}), {r['sim_s']:.0f} s simulated")
