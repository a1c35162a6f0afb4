"""`make bench`, reflash section: re-flashing a swarm over the radio with a
32 KB signed image, coded repairs (RLNC) against repair-by-resend.

The world is tripatrol.reflash.world.run_swarm: every robot runs the
firmware's re-flash engine with its own simulated staging slot, the radio
loses each packet for each robot independently with probability p, and
the reports come back over the same lossy radio.  Both schemes run in the
same process on the same image, seeds and losses:

  rlnc     the gateway engine of the firmware: k systematic packets a page,
           then coded repairs sized from the reports;
  resend   the baseline: the gateway knows exactly which uncoded packets
           each robot lacks (perfect requests) and resends each lost one
           until every robot has it.

The figure is radio packets (every message the gateway sent, plus the
reports) per image packet (pages * k), and its ratio to the limit
1/(1-p) that no scheme beats for a robot losing a fraction p ("gateway
only" leaves the reports out: resend's perfect requests cost nothing);
then the rounds until the transfer ended (the mean and the largest over
the seeds), and the robots a run ended without ("unverified": a run that
did not re-flash every robot is a failure, not a figure).  Simulated time only: no radio's
air time or flash times.
"""
from __future__ import annotations

import random
import struct
import time

IMAGE_BYTES = 32768          # the bytes sent: body, trailer and signature block
ROBOTS = (16, 100, 1000)
LOSSES = (0.0, 0.1, 0.3, 0.5)
QUICK_ROBOTS = (16, 100)
QUICK_LOSSES = (0.0, 0.3)
SCHEMES = ("rlnc", "resend")
SEEDS = 3                    # runs per row (1 with --quick); the rows show their mean
GOAL_ROBOTS, GOAL_LOSS, GOAL_RATIO = 100, 0.3, 1.5
KEY = bytes(range(32))       # a fixed lab key (its private seed): the same image every run


def _pub() -> bytes:
    from tripatrol.image import sign
    return sign.public_of(KEY)


PUB = _pub()                 # what the robots' loaders hold


def signed_image(fmap_name: str = "tpboot-lm3s8962") -> bytes:
    """A signed image for the map sending 32 KB (a vector table and random
    bytes, sealed as version 1, signed with KEY; the reflash block after)."""
    from tripatrol.image import sign, trailer
    from tripatrol.protocol import boot as bootdesc
    boot = bootdesc.get()
    fmap = boot.maps[fmap_name]
    extra = boot.trailer.size + sign.layout(boot).size  # what the signer adds to the body
    body = bytearray(random.Random(14).randbytes(IMAGE_BYTES - extra))
    body[0:8] = struct.pack("<II", fmap.ram.base + fmap.ram.size, fmap.run.base + 0x101)
    body[0x1C:0x20] = bytes(4)
    image = sign.sign(trailer.seal(bytes(body), fmap, fmap.run.base, 1), KEY)
    assert len(sign.announcement(image)[0]) == IMAGE_BYTES, len(image)
    return image


def bench_reflash(quick: bool) -> list[dict]:
    """One row per robots x loss x scheme: the mean over SEEDS runs (one
    with --quick) of the same image."""
    from tripatrol.reflash.world import run_swarm
    image = signed_image()
    seeds = range(1, 2 if quick else 1 + SEEDS)
    rows = []
    for n in QUICK_ROBOTS if quick else ROBOTS:
        for p in QUICK_LOSSES if quick else LOSSES:
            for scheme in SCHEMES:
                runs = []
                t0 = time.perf_counter()
                for seed in seeds:
                    runs.append(run_swarm(image, n, loss=p, seed=seed, pubkeys=[PUB], scheme=scheme))
                wall = (time.perf_counter() - t0) / len(runs)
                image_packets = runs[0]["image_packets"]
                radio = sum(r["radio_packets"] for r in runs) / len(runs)
                gateway = sum(r["gateway_packets"] for r in runs) / len(runs)
                limit = 1.0 / (1.0 - p)
                row = dict(robots=n, loss=p, scheme=scheme, radio=radio, image=image_packets,
                           per=radio / image_packets, gateway=gateway / image_packets, limit=limit,
                           ratio=radio / image_packets / limit,
                           rounds=sum(r["rounds"] for r in runs) / len(runs),
                           rounds_max=max(r["rounds"] for r in runs), seconds=wall, seeds=len(runs),
                           # robots a run ended without: a figure for a run that did not finish
                           unverified=sum(n - r["verified"] for r in runs))
                rows.append(row)
                print_row(row)
    return rows


def print_header() -> None:
    print(f"{'robots':>6} {'loss':>5} {'scheme':<7} {'radio pkts':>10} {'per image pkt':>13} "
          f"{'gateway only':>12} {'x limit':>8} {'rounds':>7} {'max':>5} {'wall s':>7}  unverified")


def print_row(r: dict) -> None:
    print(f"{r['robots']:6d} {100 * r['loss']:4.0f}% {r['scheme']:<7} {r['radio']:10,.0f} "
          f"{r['per']:13.3f} {r['gateway']:12.3f} {r['ratio']:7.3f}x {r['rounds']:7.1f} "
          f"{r['rounds_max']:5d} {r['seconds']:7.2f}  {r['unverified'] or '-':>10}", flush=True)
def summary(rows: list[dict]) -> str:
    def pick(scheme):
        return next(r for r in rows if r["robots"] == GOAL_ROBOTS and r["loss"] == GOAL_LOSS
                    and r["scheme"] == scheme)
    rl, rs = pick("rlnc"), pick("resend")
    bad = sum(r["unverified"] for r in rows)
    return (f"reflash: at {100 * GOAL_LOSS:.0f} % loss with {GOAL_ROBOTS} robots: {rl['ratio']:.2f} x the "
            f"limit (goal <= {GOAL_RATIO} x); resend with perfect requests {rs['ratio']:.2f} x; "
            f"rounds {rl['rounds']:.0f} (rlnc) and {rs['rounds']:.0f} (resend)"
            + (f"; {bad} robot-runs of the table ended unverified" if bad else "; every robot verified"))
