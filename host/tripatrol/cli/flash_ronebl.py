"""`tripatrol flash IMAGE --swarm --via ronebl`: a swarm programmed by the
r-one's own loader over its radio (docs/FLASHING.md).

--port URL: the image goes by XMODEM to the robot on the cable (as
`flash --target rone`), which is then told `bh`; ronebl's dialogue is
answered (--subnet, --ids) and its console followed into a live table (a
terminal) or a line per event, then a report per robot queried.  ronebl
says nothing when a robot finishes: a finished robot stops answering
exactly as an absent one does, and the report says so.

--emulate --env E: the same in the emulated swarm (tripatrol.reflash.
ronebl.run_swarm): every robot of E receives; the report adds what only an
emulation knows, who finished, and the radio packets of each type.

The engines are tripatrol.flash.rone.swarm and tripatrol.reflash.ronebl;
this module only reads the options and prints.
"""
from __future__ import annotations

import sys
import time
from typing import Optional

from ..env import resolve
from ..errors import TripatrolError
from ..flash import plan as flash_plan, rone
from ..image import load as image_load
from ..progress import ProgressBar
from ..reflash import ronebl
from ..reflash.ronebl import MEANING, ranges, robots
from ._output import print_fields, print_json

#: the options that mean nothing to a ronebl swarm, by where it runs
PORT_ONLY_NOT = (("--env", "env"), ("--fault", "fault"), ("--burst", "burst"), ("--old", "old"),
                 ("--running-version", "running_version"), ("--loss", "loss"), ("--key", "key"),
                 ("--pubkey", "pubkey"), ("--robots", "robots"), ("--image-version", "image_version"))
EMULATE_NOT = (("--fault", "fault"), ("--burst", "burst"), ("--running-version", "running_version"),
               ("--key", "key"), ("--pubkey", "pubkey"), ("--image-version", "image_version"))


def _refuse(args, pairs, where: str) -> None:
    given = [opt for opt, name in pairs if getattr(args, name, None)]
    if args.scheme != "rlnc":
        given.append("--scheme")
    if given:
        raise TripatrolError(f"{', '.join(given)}: not an option of --via ronebl {where}")


class Display:
    """ronebl's console as it comes: on a terminal a table redrawn in place
    (at most ten times a second), elsewhere a line per event; nothing at
    all when quiet (--json) off a terminal."""

    def __init__(self, console, stream=None, quiet: bool = False):
        self.console = console
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.quiet = quiet and not self.tty
        self.t0 = time.monotonic()
        self._last = 0.0
        self._drawn = 0

    def text(self, chunk: str) -> None:
        events = self.console.feed(chunk)
        if self.quiet:
            return
        if self.tty:
            now = time.monotonic()
            if now - self._last >= 0.1 or any(e[0] == "done" for e in events):
                self._last = now
                self._draw()
            return
        for e in events:
            line = self._event(e)
            if line:
                self.stream.write(line + "\n")
        self.stream.flush()

    @staticmethod
    def _event(e: tuple) -> Optional[str]:
        if e[0] == "phase":
            return f"ronebl: {e[1].replace('_', ' ')}"
        if e[0] == "robot":
            r = e[1]
            what = f"{r.replies} repl{'y' if r.replies == 1 else 'ies'}"
            if r.segments:
                what += f", segments {ranges(r.segments)}"
            return f"ronebl: robot {r.robot}: {r.outcome} ({what}, {r.queries} queries)"
        return None

    def _draw(self) -> None:
        c = self.console
        cur = c.current
        head = (f"ronebl  {c.phase.replace('_', ' ')}"
                + (f"  robot {cur.robot}" if cur is not None and not cur.over else "")
                + f"  {c.segments_sent} segments, {c.tables_sent} tables sent"
                + f"  {time.monotonic() - self.t0:.1f} s")
        rows = [head] + [f"  {k:<22} {v:>4}" for k, v in c.counts().items()]
        up = f"\x1b[{self._drawn}F" if self._drawn else ""
        self.stream.write(up + "".join(f"{ln}\x1b[K\n" for ln in rows))
        self.stream.flush()
        self._drawn = len(rows)

    def close(self) -> None:
        if self.tty and not self.quiet:
            self._draw()


def run(args) -> int:
    if args.emulate:
        return run_emulated(args)
    return run_port(args)


def _plan(args):
    p = flash_plan.plan(args.image, target=args.target or rone.MAP, address=args.address)
    if not rone.is_rone(p):
        raise TripatrolError(f"--via ronebl: {args.image} is for {p.fmap.name}, not the r-one's own map "
                             f"({rone.MAP}): ronebl sends its program area from 0")
    return p


def _told(console) -> list:
    return [dict(r, meaning=MEANING[r["outcome"]]) for r in console.per_robot()]


def run_port(args) -> int:
    _refuse(args, PORT_ONLY_NOT, "--port")
    p = _plan(args)
    stages = rone.Stages()
    console = ronebl.HostConsole()
    shown = Display(console, quiet=args.json)
    bar = ProgressBar(1, "xmodem", delay=0.5, unit="bytes")
    try:
        res = rone.swarm(p, args.port, baud=args.baud, timeout=args.timeout,
                         dialogue=ronebl.dialogue(args.subnet, args.ids), stages=stages,
                         on_text=shown.text, progress=lambda done, total: bar.update(done, total))
    except TripatrolError as e:
        if args.json:
            print_json({"ok": False, "error": str(e), "exit_status": int(e.exit_status),
                        "via": "ronebl", "stages": stages.items, "per_robot": _told(console)})
        raise
    finally:
        bar.close()
        shown.close()
    per = _told(console)
    counts = console.counts()
    timed_out = [r["robot"] for r in per if r["outcome"] == "timed out"]
    ok = console.done and not timed_out
    out = {"ok": ok, "via": "ronebl", "file": args.image, "port": args.port, "bytes": res["bytes"],
           "blocks": res["blocks"], "stages": stages.items, "per_robot": per, "counts": counts,
           "segments_sent": console.segments_sent, "tables_sent": console.tables_sent,
           "cannot_tell": "ronebl prints nothing when a robot finishes: a finished robot and an absent "
                          "or lost one both just stop answering"}
    if args.json:
        print_json(out)
    else:
        _print_told(args, per, counts, console, res)
    if ok:
        return 0
    why = (f"ronebl gave up {len(timed_out)} robot{'s' if len(timed_out) > 1 else ''} "
           f"({ronebl.robots(timed_out)}): each stays in ronebl until power-off, its erased segments "
           "will not boot; flash those again") if timed_out else "ronebl did not reboot"
    print(f"tripatrol: error: {why}", file=sys.stderr)
    return 2


def _print_told(args, per: list, counts: dict, console, res: dict) -> None:
    by = {}
    for r in per:
        by.setdefault(r["outcome"], []).append(r["robot"])
    rows = [("flashed", f"{args.image} -> the robot on {args.port} ({res['bytes']} bytes, {res['blocks']} "
                        "blocks), then broadcast by its ronebl"),
            ("sent", f"{console.segments_sent} segments, {console.tables_sent} CRC tables on request")]
    for outcome, ids in by.items():
        rows.append((outcome, f"{len(ids)}: {robots(ids)} ({MEANING[outcome]})"))
    rows.append(("note", "ronebl cannot report which robots finished: check each one (its HELLO, "
                         "or `tripatrol flash --target rone --verify`)"))
    print_fields(rows)
    sys.stdout.flush()


def run_emulated(args) -> int:
    _refuse(args, EMULATE_NOT, "--emulate")
    if args.env is None:
        raise TripatrolError("--swarm --via ronebl --emulate needs --env NAME|FILE")
    env = resolve(args.env)
    if env.points is None:
        raise TripatrolError(f"{env.name or args.env}: the emulated swarm needs robot positions")
    patrollers = 1 if args.robots is None else args.robots
    robots = len(env.points) + patrollers
    p = _plan(args)
    old = image_load.load(args.old, target="rone").data if args.old else None
    console = ronebl.HostConsole()
    shown = Display(console, quiet=args.json)
    try:
        res = ronebl.run_swarm(p.payload, robots, old_image=old, loss=args.loss or 0.0, seed=args.seed,
                               subnet=args.subnet, ids=args.ids, on_text=shown.text)
    finally:
        shown.close()
    per = res["per_robot"]
    told = {r["robot"]: r for r in _told(console)}
    for r in per:
        t = told.get(r["robot"])
        r["told"] = t["outcome"] if t else "not queried"
    truth = {}
    for r in per:
        truth.setdefault(r["truth"], []).append(r["robot"])
    ok = set(truth) == {"finished"}
    ratio = res["radio_packets"] / res["image_packets"] if res["image_packets"] else None
    out = {"ok": ok, "via": "ronebl", "file": args.image, "env": env.name, "robots": robots,
           "loss": args.loss or 0.0, "seed": args.seed,
           "finished": len(truth.get("finished", [])), "truth": {k: len(v) for k, v in truth.items()},
           "told": console.counts(), "radio_packets": res["radio_packets"], "sent": res["sent"],
           "image_packets": res["image_packets"], "segments_differ": res["segments_differ"],
           "radio_per_image_packet": None if ratio is None else round(ratio, 4),
           "seconds": round(res["seconds"], 3), "per_robot": per}
    if args.json:
        print_json(out)
    else:
        rows = [("programmed", f"{args.image} -> {robots} robots of {env.name} by ronebl's radio, loss "
                               f"{args.loss or 0:g}, seed {args.seed}"),
                ("image packets", f"{res['image_packets']:,} (28 bytes of each of the {res['segments_differ']} "
                                  "segments that differ)")]
        for k in ("finished", "unfinished", "never joined", "limbo"):
            if truth.get(k):
                rows.append((k, f"{len(truth[k])}: {ronebl.robots(truth[k])}"))
        rows.append(("radio packets", f"{res['radio_packets']:,}"
                     + ("" if ratio is None else f" = {ratio:.2f} x the image packets") + ": "
                     + ", ".join(f"{k.replace('_', ' ')} {v:,}" for k, v in res["sent"].items())))
        rows.append(("ronebl told", ", ".join(f"{k} {v}" for k, v in console.counts().items() if v)
                     + " (it cannot tell finished from absent)"))
        rows.append(("seconds", f"{res['seconds']:.1f} (emulated)"))
        print_fields(rows)
        sys.stdout.flush()
    if ok:
        return 0
    failed = {k: v for k, v in truth.items() if k != "finished"}
    why = "; ".join(f"{len(v)} {k} ({ronebl.robots(v)})" for k, v in failed.items())
    print(f"tripatrol: error: {sum(map(len, failed.values()))} of {robots} robots were not programmed: "
          f"{why}", file=sys.stderr)
    return 2
