#!/usr/bin/env python3
"""Re-flashing a swarm over the radio: which repair scheme, which page size.

A gateway robot holds a 32 KB image and broadcasts it over the nRF24L01 to
N robots (16, 100, 1000), each losing packets independently (Bernoulli p in
{0, 0.1, 0.3, 0.5}, or a Gilbert-Elliott burst channel).  A radio message
is at most 30 bytes (TP_RADIO_PAYLOAD_MAX, read from the firmware's
tripatrol/proto_core.h, which make protocol writes from
protocol/messages.json; protocol/radio-link.md); the proposed data message
spends 4 of them on a header:

    byte 0     message type (one code for re-flash data)
    byte 1     page index (32 KB / (k * 26) <= 158 pages for k >= 8)
    bytes 2-3  coefficient seed, 16 bits little-endian: seed < k is the
               uncoded (systematic) packet `seed` of the page, seed >= k a
               coded packet whose GF(2^8) coefficients are drawn from the
               seed (firmware/reflash/include/tripatrol/rlnc.h)
    bytes 4-29 26 payload bytes  -> 1261 packets for 32,768 bytes

Schemes (transmissions per image packet; the limit of any scheme is
1/(1-p) for the robot that hears least on average):

  resend   each round the gateway resends exactly the packets some robot
           still lacks (perfect requests).  Costs E[max over N robots of a
           geometric] per packet.
  rlnc     per page of k packets: k systematic packets then coded repairs;
           a robot completes a page from any k independent packets, so one
           repair serves every robot missing anything.  The gateway sends a
           batch, then waits R packet-times for the reports (perfect, but
           one round late) and sizes the next batch from the deficits
           (k - rank) of all robots:
             exact   the largest deficit (fewest transmissions, most rounds)
             p50/p90 the smallest batch that completes every robot with
                     probability >= 0.5 / 0.9 under Binomial(n, 1-p) with
                     the gateway's long-run loss estimate (fewer rounds)
           A coded packet reaching a robot of rank r is innovative with
           probability 1 - 256^(r-k) (uniform coefficients over GF(256));
           the simulation draws these failures.
  rlnc-ns  the same, every packet coded (no systematic packets).

"slots" counts the air time including the R idle packet-times per round
spent waiting for reports (stop-and-wait); the transmissions are what the
brief's goal is about, the slots what the delay costs.  With two pages in
flight (two decoders per robot) the waits could carry the next page.

Usage: tools/reflash_study.py [--quick] [--seed S] [--delay R]
"""
from __future__ import annotations

import argparse
import math
import os
import re
import sys
import time

import numpy as np


def _radio_max() -> int:
    """TP_RADIO_PAYLOAD_MAX, as the firmware defines it."""
    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        "firmware", "core", "include", "tripatrol", "proto_core.h")
    try:
        with open(path, encoding="utf-8") as f:
            m = re.search(r"#define\s+TP_RADIO_PAYLOAD_MAX\s+(\d+)", f.read())
    except OSError:
        m = None
    if m is None:
        sys.exit(f"reflash_study: no TP_RADIO_PAYLOAD_MAX in {path}")
    return int(m.group(1))


IMAGE = 32 * 1024
RADIO_MAX = _radio_max()
HEADER = 4
PAYLOAD = RADIO_MAX - HEADER
PACKETS = -(-IMAGE // PAYLOAD)
Q = 256
# the robot's re-flash state takes the place of the patrol's (tp_robot,
# 2,952 B on the Cortex-M3) in the image's 8 KB, which leave 504 B more
RAM_BUDGET = 2952 + 504
M3_CYCLES_PER_OP = 16  # the row operation's loop at -Os on the Cortex-M3: 10 instructions

# Gilbert-Elliott: good state loses 5 %, bad state 90 %, bursts of 10
# packets on average, 29 % of the time bad: average loss 0.30.
GE_LOSS_GOOD, GE_LOSS_BAD, GE_BG = 0.05, 0.90, 0.10
GE_GB = GE_BG * (0.30 - GE_LOSS_GOOD) / (GE_LOSS_BAD - 0.30)


class Bernoulli:
    def __init__(self, p: float):
        self.p = p
        self.mean_loss = p
        self.name = f"p={p:g}"

    def start(self, shape, rng):
        self.rng = rng

    def send(self, n, nmax):
        """Receptions (pages, robots, nmax); positions >= n[page] False."""
        shape = self.shape_of(n, nmax)
        rx = self.rng.random(shape) >= self.p
        return rx & (np.arange(nmax) < n[:, None])[:, None, :]

    def shape_of(self, n, nmax):
        return (n.shape[0], self.robots, nmax)

    def idle(self, m):
        pass


class GilbertElliott(Bernoulli):
    def __init__(self):
        self.pi_bad = GE_GB / (GE_GB + GE_BG)
        self.mean_loss = GE_LOSS_GOOD * (1 - self.pi_bad) + GE_LOSS_BAD * self.pi_bad
        self.name = f"GE({self.mean_loss:.2f})"

    def start(self, shape, rng):
        self.rng = rng
        self.bad = rng.random(shape) < self.pi_bad

    def send(self, n, nmax):
        pages = n.shape[0]
        rx = np.zeros((pages, self.robots, nmax), dtype=bool)
        u = self.rng.random((2, pages, self.robots, nmax))
        for t in range(nmax):
            live = (t < n)[:, None]
            loss = u[0, :, :, t] < np.where(self.bad, GE_LOSS_BAD, GE_LOSS_GOOD)
            rx[:, :, t] = live & ~loss
            flip = u[1, :, :, t] < np.where(self.bad, GE_BG, GE_GB)
            self.bad = np.where(live & flip, ~self.bad, self.bad)
        return rx

    def idle(self, m):
        # m slots of silence: the chain moves on (closed form of 2 states)
        lam = (1 - GE_GB - GE_BG) ** m
        p_bad = self.pi_bad + (self.bad.astype(float) - self.pi_bad) * lam
        self.bad = self.rng.random(self.bad.shape) < p_bad


# ---- repair by resend ------------------------------------------------------
def resend(ch, robots, delay, rng, trials):
    tx = slots = rounds = 0
    for _ in range(trials):
        ch.robots = robots
        ch.start((1, robots), rng)
        lacking = np.ones((robots, PACKETS), dtype=bool)
        while True:
            want = np.flatnonzero(lacking.any(axis=0))
            if want.size == 0:
                break
            rx = ch.send(np.array([want.size]), want.size)[0]
            lacking[:, want] &= ~rx
            tx += want.size
            slots += want.size + delay
            rounds += 1
            ch.idle(delay)
    return tx / (trials * PACKETS), slots / (trials * PACKETS), rounds / trials


def resend_expected(p, robots):
    """E[max of `robots` geometric(1-p) transmission counts]."""
    if p == 0:
        return 1.0
    t = np.arange(0, 400)
    return float(np.sum(1 - (1 - p ** t) ** robots))


# ---- RLNC per page ---------------------------------------------------------
def binom_tail_table(nmax, kmax, q):
    """T[n, d] = P(Binomial(n, q) >= d)."""
    pmf = np.zeros((nmax + 1, nmax + 2))
    pmf[0, 0] = 1.0
    for n in range(1, nmax + 1):
        pmf[n, 1:] = pmf[n - 1, :-1] * q
        pmf[n, :] += pmf[n - 1, :] * (1 - q)
    tail = np.cumsum(pmf[:, ::-1], axis=1)[:, ::-1]
    return tail[:, : kmax + 1]


class Policy:
    def __init__(self, name, target, loss, kmax):
        self.name = name
        self.target = target
        self.nmax = 12 * kmax + 64
        if target is not None:
            tail = binom_tail_table(self.nmax, kmax, 1 - loss)
            self.logtail = np.log(np.maximum(tail, 1e-300))

    def batch(self, deficits, kmax):
        """Packets to send next for each page, from its robots' deficits."""
        dmax = deficits.max(axis=1)
        if self.target is None:
            return dmax
        counts = np.stack([(deficits == d).sum(axis=1) for d in range(1, kmax + 1)], axis=1)
        logp = counts @ self.logtail[:, 1:].T  # (pages, n)
        ok = (logp >= math.log(self.target)) & (np.arange(self.nmax + 1)[None, :] >= dmax[:, None])
        n = np.where(ok.any(axis=1), ok.argmax(axis=1), self.nmax)
        return np.where(dmax > 0, n, 0)


def noninnovative_draws(rng, shape, levels=3):
    """Failures before the innovative packet at deficits 1..levels."""
    return np.stack([rng.geometric(1 - float(Q) ** -i, size=shape) - 1 for i in range(1, levels + 1)], axis=-1)


def rlnc(ch, robots, k, policy, systematic, delay, rng, max_rounds=200):
    pages = -(-PACKETS // k)
    kp = np.full(pages, k)
    kp[-1] = PACKETS - k * (pages - 1)
    ch.robots = robots
    ch.start((pages, robots), rng)
    fails = noninnovative_draws(rng, (pages, robots))
    lvl = np.arange(1, fails.shape[-1] + 1)
    s = np.zeros((pages, robots), dtype=np.int64)
    c = np.zeros((pages, robots), dtype=np.int64)
    need = None
    deficits = np.repeat(kp[:, None], robots, axis=1)
    tx = np.zeros(pages, dtype=np.int64)
    rounds = np.zeros(pages, dtype=np.int64)
    first = True
    while True:
        n = policy.batch(deficits, k)
        if first and policy.target is None:
            n = kp.copy()
        live = n > 0
        if not live.any() or rounds.max() >= max_rounds:
            break
        nmax = int(n.max())
        rx = ch.send(n, nmax)
        if first:
            if systematic:
                sysmask = (np.arange(nmax)[None, :] < kp[:, None])[:, None, :]
                s += (rx & sysmask).sum(axis=2)
                c += (rx & ~sysmask).sum(axis=2)
                d0 = kp[:, None] - s
            else:
                c += rx.sum(axis=2)
                d0 = np.repeat(kp[:, None], robots, axis=1)
            need = d0 + (fails * (lvl <= d0[..., None])).sum(axis=-1)
            first = False
        else:
            c += rx.sum(axis=2)
        tx += n
        rounds += live
        ch.idle(delay)
        done = c >= need
        rank = np.where(done, kp[:, None], np.minimum(s + c, kp[:, None] - 1))
        deficits = kp[:, None] - rank
    return tx.sum() / PACKETS, (tx.sum() + rounds.sum() * delay) / PACKETS, rounds.mean()


def decoder_ram(k, payload=PAYLOAD):
    """sizeof(tp_rlnc_dec) for TP_RLNC_K_MAX = k: 5 bytes and the pivot
    flags, 3 counters, the rows, the packet being eliminated."""
    head = -(-(5 + k) // 4) * 4 + 12
    return -(-(head + k * k + k * payload + k + payload) // 4) * 4


def decoder_ops(k, p, payload=PAYLOAD, systematic=True):
    """GF(256) multiply-adds per received packet, averaged over a page,
    and for the worst (last) packet.  A row operation touches k + payload
    bytes; the i-th innovative coded packet meets about i rows going in
    (elimination) and the coded rows already there going out (keeping the
    rows reduced).  Systematic packets cost a copy."""
    row = k + payload
    if not systematic or p >= 1:
        avg = k * row  # sum_r 2r rows over k packets
    else:
        coded = k * p
        avg = coded * (k * (1 - p) + coded) * row / k
    worst = 2 * (k - 1) * row if (not systematic or p > 0) else 0
    return avg, worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer cases and trials (a few seconds)")
    ap.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    ap.add_argument("--delay", type=int, default=16, metavar="R",
                    help="packet-times the gateway waits for the reports of a round (default 16)")
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return 2 if e.code else 0
    if args.delay < 0:
        print("reflash_study: --delay must be >= 0", file=sys.stderr)
        return 2
    rng = np.random.default_rng(args.seed)
    t0 = time.time()
    robots_list = [16, 100] if args.quick else [16, 100, 1000]
    ks = [16, 32] if args.quick else [8, 16, 32, 40, 48, 64]
    channels = [Bernoulli(0.0), Bernoulli(0.1), Bernoulli(0.3), Bernoulli(0.5), GilbertElliott()]
    trials = 1 if args.quick else 3

    print(f"image {IMAGE} bytes, header {HEADER} + payload {PAYLOAD} bytes per packet: "
          f"{PACKETS} packets; report delay R = {args.delay} packet-times per round; seed {args.seed}")
    print()
    print("== (a) repair by resend, perfect requests: transmissions per image packet")
    print(f"{'N':>5} {'channel':>9} {'limit':>6} {'E[max]':>7} {'tx/pkt':>7} {'ratio':>6} {'rounds':>6} {'slots/pkt':>9}")
    resend_res = {}
    for robots in robots_list:
        for ch in channels:
            lim = 1 / (1 - ch.mean_loss)
            tr = 1 if robots == 1000 else trials
            txp, slp, rds = resend(ch, robots, args.delay, rng, tr)
            exp = resend_expected(ch.p, robots) if isinstance(ch, Bernoulli) and not isinstance(ch, GilbertElliott) else float("nan")
            resend_res[(robots, ch.name)] = txp
            print(f"{robots:>5} {ch.name:>9} {lim:6.3f} {exp:7.3f} {txp:7.3f} {txp / lim:6.2f} {rds:6.1f} {slp:9.3f}")
    print()

    print("== (b) RLNC per page, systematic: transmissions per image packet / limit (slots/pkt incl. waits), rounds per page")
    res = {}
    for robots in robots_list:
        print(f"-- N = {robots}")
        print(f"{'k':>3} {'channel':>9} {'limit':>6} | " + " | ".join(f"{name:>23}" for name in ("exact", "p50", "p90")))
        for k in ks:
            for ch in channels:
                lim = 1 / (1 - ch.mean_loss)
                cells = []
                for name, target in (("exact", None), ("p50", 0.5), ("p90", 0.9)):
                    pol = Policy(name, target, ch.mean_loss, k)
                    txs = []
                    for _ in range(1 if robots == 1000 else trials):
                        txs.append(rlnc(ch, robots, k, pol, True, args.delay, rng))
                    txp, slp, rds = np.mean(txs, axis=0)
                    res[(robots, k, ch.name, name)] = (txp, slp, rds)
                    cells.append(f"{txp:5.3f} {txp / lim:4.2f} ({slp:5.2f}) {rds:4.1f}")
                print(f"{k:>3} {ch.name:>9} {lim:6.3f} | " + " | ".join(f"{x:>23}" for x in cells))
    print()

    print("== (c) every packet coded vs systematic (N = 100, p90): transmissions per image packet")
    print(f"{'k':>3} {'channel':>9} {'systematic':>10} {'all coded':>10}")
    for k in ks:
        for ch in channels[2:4]:
            pol = Policy("p90", 0.9, ch.mean_loss, k)
            ns = np.mean([rlnc(ch, 100, k, pol, False, args.delay, rng)[0] for _ in range(trials)])
            sy = res[(100, k, ch.name, "p90")][0]
            print(f"{k:>3} {ch.name:>9} {sy:10.3f} {ns:10.3f}")
    print()

    print("== (d) the cost of the report delay (N = 100, k = 32, p = 0.3): transmissions and slots per image packet")
    print(f"{'R':>4} | " + " | ".join(f"{name:>19}" for name in ("exact", "p50", "p90")))
    ch = channels[2]
    for delay in ((0, 16) if args.quick else (0, 4, 16, 64)):
        cells = []
        for name, target in (("exact", None), ("p50", 0.5), ("p90", 0.9)):
            pol = Policy(name, target, ch.mean_loss, 32)
            txp, slp, rds = np.mean([rlnc(ch, 100, 32, pol, True, delay, rng) for _ in range(trials)], axis=0)
            cells.append(f"{txp:5.3f} {slp:6.3f} {rds:4.1f}")
        print(f"{delay:>4} | " + " | ".join(f"{c:>19}" for c in cells))
    print("(each cell: transmissions, slots including R idle packet-times per round, rounds per page)")
    print()

    print(f"== decoder on the robot (payload {PAYLOAD}): RAM and GF(256) multiply-adds per received packet")
    print(f"{'k':>3} {'RAM':>6} {'fits 3K':>7} {'page B':>6} {'pages':>5} | {'avg p=0':>7} {'avg 0.1':>7} {'avg 0.3':>7} {'avg 0.5':>7} {'worst':>6} {'all coded':>9} | {'worst ms':>8}")
    for k in (8, 16, 24, 32, 40, 48, 64):
        ram = decoder_ram(k)
        avgs = [decoder_ops(k, p)[0] for p in (0, 0.1, 0.3, 0.5)]
        worst = decoder_ops(k, 0.3)[1]
        ns = decoder_ops(k, 0.3, systematic=False)[0]
        print(f"{k:>3} {ram:>6} {'yes' if ram <= RAM_BUDGET else 'no':>7} {k * PAYLOAD:>6} {-(-PACKETS // k):>5} | "
              + " ".join(f"{a:7.0f}" for a in avgs) + f" {worst:6.0f} {ns:9.0f} | {worst * M3_CYCLES_PER_OP / 50e3:8.2f}")
    print(f"(worst ms: the last coded packet of a page at {M3_CYCLES_PER_OP} cycles per multiply-add, 50 MHz; "
          "an upper bound: `make bench-reflash` measures the decoder on the Cortex-M3 under QEMU)")
    print()

    # ---- the choice ---------------------------------------------------------
    print("== N = 100: transmissions per image packet (ratio to the limit 1/(1-p))")
    cols = [(k, pol) for k in ks for pol in ("exact", "p90")]
    print(f"{'channel':>9} {'limit':>6} {'resend':>13} " + " ".join(f"{'k=' + str(k) + ' ' + pol:>13}" for k, pol in cols))
    for ch in channels:
        lim = 1 / (1 - ch.mean_loss)
        r = resend_res[(100, ch.name)]
        line = f"{ch.name:>9} {lim:6.3f} {r:6.3f} ({r / lim:4.2f}) "
        line += " ".join(f"{res[(100, k, ch.name, pol)][0]:6.3f} ({res[(100, k, ch.name, pol)][0] / lim:4.2f})" for k, pol in cols)
        print(line)
    print()
    if 32 in ks and 16 in ks and 100 in robots_list:
        p3, ge = channels[2].name, channels[4].name
        lim = 1 / (1 - 0.3)
        r = lambda k, pol, ch=p3, i=0: res[(100, k, ch, pol)][i]
        print(SUMMARY.format(
            payload=PAYLOAD, ram32=decoder_ram(32), ram44=decoder_ram(44), ram48=decoder_ram(48), ram64=decoder_ram(64),
            budget=RAM_BUDGET,
            rs=resend_res[(100, p3)], rs_r=resend_res[(100, p3)] / lim,
            k32e=r(32, "exact"), k32e_r=r(32, "exact") / lim, k32p=r(32, "p90"), k32p_r=r(32, "p90") / lim,
            k16e_r=r(16, "exact") / lim, k16p_r=r(16, "p90") / lim,
            p90_more=100 * (r(32, "p90") / r(32, "exact") - 1), k32e_s=r(32, "exact", i=1), k32p_s=r(32, "p90", i=1),
            k32ge=r(32, "exact", ge) / (1 / (1 - channels[4].mean_loss)),
            rsge=resend_res[(100, ge)] / (1 / (1 - channels[4].mean_loss))))
    print(f"(study ran in {time.time() - t0:.1f} s)")
    return 0


SUMMARY = """\
== choice
Scheme: RLNC over GF(2^8) per page, systematic (the k packets of a page go
out uncoded first, then coded repairs) of {payload}-byte packets, repair
batches sized for a 90 % chance of completing every robot (p90) when air
time matters, the largest deficit (exact) when transmissions do.  This
study models the coding alone; the page size was then set in the
simulated world, where the protocol's own messages count too: k = 44
(docs/FLASHING.md), the largest page whose decoder fits the budget.
- Resend pays for the unluckiest robot packet by packet: at N = 100,
  p = 0.3 {rs:.2f} transmissions per packet, {rs_r:.2f}x the limit; RLNC
  pays per page, where the robots' bad luck averages out, and one coded
  repair serves every robot lacking anything in the page: k = 32 costs
  {k32e:.2f} (exact, {k32e_r:.2f}x) or {k32p:.2f} (p90, {k32p_r:.2f}x) in this
  model, before any control message or report.
- The overhead of RLNC falls as k grows (the maximum over robots of a
  negative binomial, relative to k), but the decoder RAM grows as
  k^2 + k * payload: k = 32 needs {ram32} bytes, k = 44 {ram44} bytes,
  within the {budget}-byte budget with the rest of the re-flash state;
  k = 48 ({ram48} B) and 64 ({ram64} B) do not fit; k = 16 ({k16e_r:.2f}x exact, {k16p_r:.2f}x p90) misses the goal
  with p90 and falls further behind at N = 1000.
- Systematic costs nothing in transmissions (table c: a non-innovative
  coded packet is 1 in 256 at a robot's last packet either way) and makes
  decoding nearly free for robots that lose little: uncoded packets are
  copies, only the coded repairs are eliminated (work about
  p * k * (k + payload) per packet instead of k * (k + payload)).
- The report delay costs air time, not transmissions: exact batches need
  the fewest transmissions but about 5 rounds per page, each followed by
  R idle packet-times; p90 batches cost {p90_more:.0f} % more transmissions and
  finish most pages in one round (k = 32, p = 0.3, R = 16: {k32e_s:.2f} vs
  {k32p_s:.2f} slots per packet).  Two pages in flight would fill the waits
  but need two decoders (2 x RAM: k <= 16).
- Bursts (Gilbert-Elliott, mean loss 0.3, bursts of 10) are the weak
  spot: a burst takes a large bite of one 32-packet page, and the maximum
  over robots grows: {k32ge:.2f}x the limit with k = 32 (exact), still
  better than resend ({rsge:.2f}x).  Longer pages are the remedy and RAM the
  bound; a decoder keeping received uncoded rows in flash (memory-mapped,
  readable in place) would hold only the deficit rows in RAM.
"""


if __name__ == "__main__":
    try:
        rc = main()
    except BrokenPipeError:  # the reader stopped (| head): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        rc = 0
    sys.exit(rc)
