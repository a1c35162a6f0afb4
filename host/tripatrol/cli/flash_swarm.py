"""`tripatrol flash IMAGE --swarm`: re-flash a whole swarm over the radio.

The image is prepared as `tripatrol flash --key` would send it (loaded,
checked against its flash map, sealed, signed; an image signed already is
sent as it is); then one gateway broadcasts it to every robot, which
reports what it still lacks.  The gateway holds no key: the image's
reflash block carries its announcement's signature.

--emulate --env E: the swarm is the emulated world of E, every mapping
robot (one per vertex of the triangulation, as the emulator places them)
and --robots patrollers, each with the robots' own re-flash engine and
staging slot, over a lossy radio (tripatrol.reflash.world.run_swarm); the
gateway is one robot more that holds the image.

--port URL: the host runs the gateway engine (tripatrol.reflash.Gateway)
and a gateway robot on URL puts its messages on the air, framed as log
records are (COBS + CRC-16), answering each POLL with the reports it
heard and a frame of the POLL code alone.  build/boot/swarm-host is such
a robot with a simulated swarm behind it.

What the words mean: a robot has *verified* the image when its own
VERIFIED report for this image was heard in the gateway's roll call (the
one thing a lab can know of a robot it cannot touch); the re-flash is
*complete* when every robot has verified and the transfer ended.  Exit 0
only when complete; 4 when the transfer ran but is incomplete (one line
naming the robots that did not verify, and why; with --emulate also those
of them that hold the image all the same, their confirmation lost); 2 on
bad input, before anything was sent.  --json's "ok" is "complete".
"""
from __future__ import annotations

import argparse
import hashlib
import os
import sys
import time
from typing import Optional

from ..errors import TripatrolError
from . import _args
from ._output import print_fields, print_json

STATES = ("idle", "receiving", "verified", "refused", "dead")
#: the exit status of a transfer that ran and is incomplete (2 is bad input)
EXIT_INCOMPLETE = 4
EPILOG = ("verified: the robot's own VERIFIED report for this image, heard in the gateway's roll call; "
          "complete: every robot verified and the transfer ended. Exit status: 0 complete; 2 bad input "
          "(nothing sent); 4 incomplete (the robots that did not verify are named, and why). --json: "
          "\"ok\" is \"complete\".")
SCHEMES = ("rlnc", "resend")
#: faults that name a robot (KIND:ROBOT@ROUND) and those that do not (KIND@ROUND)
ROBOT_FAULTS = ("die", "reboot", "late")
SWARM_FAULTS = ("forge", "junk", "tamper", "second")
#: the gateway's loss estimate through a gateway robot, unless --loss says otherwise
PORT_LOSS_HINT = 0.1
#: robots a swarm re-flash tells apart (the u16 robot id of a report)
MAX_ROBOTS = 65535
#: counters of run_swarm that count transfers and signature checks, not refusals
NOT_REFUSALS = ("started", "abandoned", "checks", "deferred")
#: the CLI's fault names -> run_swarm's
ENGINE_FAULT = {"late": "join", "tamper": "corrupt", "second": "image2"}
#: the options of the serial flash that mean nothing to a radio re-flash
SERIAL_ONLY = (("protocol", "--protocol"), ("verify", "--verify"), ("no_run", "--no-run"),
               ("data_size", "--data-size"), ("autobaud", "--autobaud"))


# ---- argument types ------------------------------------------------------------------------------

def loss(text: str) -> float:
    """A loss probability in [0, 1): at 1 nothing ever arrives."""
    v = _args.probability(text)
    if v >= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1): at loss {text} nothing arrives")
    return v


def burst(text: str) -> tuple:
    """'P_ENTER,P_LEAVE,LOSS_BAD': a Gilbert-Elliott channel that enters its
    bad state with P_ENTER a packet, leaves it with P_LEAVE and loses
    LOSS_BAD of the packets while in it."""
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"{text!r} is not P_ENTER,P_LEAVE,LOSS_BAD (three probabilities)")
    enter, leave, bad = (_args.probability(x) for x in parts)
    if enter > 0 and leave == 0:
        raise argparse.ArgumentTypeError(f"{text!r}: P_LEAVE 0 would never leave the bad state")
    if bad >= 1.0:
        raise argparse.ArgumentTypeError(f"{text!r}: LOSS_BAD must be below 1")
    return enter, leave, bad


def mean_loss(p: float, burst_: Optional[tuple]) -> float:
    """The channel's long-run loss: bursts weigh in by the time spent in
    the bad state, P_ENTER / (P_ENTER + P_LEAVE)."""
    if not burst_ or burst_[0] + burst_[1] <= 0:
        return p
    enter, leave, bad = burst_
    frac = enter / (enter + leave)
    return p * (1 - frac) + bad * frac


def fault(text: str) -> dict:
    """'die:ROBOT@ROUND' (also reboot, late) or 'forge@ROUND' (also junk,
    tamper, second) -> {"kind", "round"[, "robot"]}."""
    what, at, rnd = text.partition("@")
    kind, colon, robot = what.partition(":")
    kinds = ", ".join([f"{k}:ROBOT@ROUND" for k in ROBOT_FAULTS] + [f"{k}@ROUND" for k in SWARM_FAULTS])
    if not at or kind not in ROBOT_FAULTS + SWARM_FAULTS:
        raise argparse.ArgumentTypeError(f"{text!r} is not a fault ({kinds})")
    if (kind in ROBOT_FAULTS) != bool(colon):
        form = f"{kind}:ROBOT@ROUND" if kind in ROBOT_FAULTS else f"{kind}@ROUND"
        raise argparse.ArgumentTypeError(f"{text!r}: write {form}")
    try:
        r = int(rnd)
        i = int(robot) if colon else None
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: ROBOT and ROUND must be integers") from None
    if r < 0 or (i is not None and i < 0):
        raise argparse.ArgumentTypeError(f"{text!r}: ROBOT and ROUND must not be negative")
    out = {"kind": kind, "round": _args.c_int("int32_t", 0)(str(r))}
    if i is not None:
        out["robot"] = _args.c_int("int32_t", 0)(str(i))
    return out


def id_range(text: str) -> tuple:
    """'A-B' (or one id 'A'): robot ids, bytes as ronebl keeps them, A <= B."""
    lo, dash, hi = text.partition("-")
    try:
        a, b = int(lo), int(hi) if dash else int(lo)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not A-B (two robot ids)") from None
    if not (0 <= a <= 255 and 0 <= b <= 255):
        raise argparse.ArgumentTypeError(f"{text!r}: ronebl's ids are 0..255")
    if b < a:
        raise argparse.ArgumentTypeError(f"{text!r}: the end is below the start (ronebl refuses it)")
    return a, b


def add_options(p) -> None:
    """The --swarm options of `tripatrol flash` (--key only if the serial
    flash has not defined it already: both paths sign with it)."""
    g = p.add_argument_group("swarm re-flash over the radio (--swarm)")
    g.add_argument("--swarm", action="store_true",
                   help="re-flash every robot of a swarm over the radio from one gateway "
                        "(with --emulate --env E, or --port URL: a gateway robot on serial)")
    g.add_argument("--emulate", action="store_true",
                   help="--swarm: the swarm is the emulated world of --env")
    g.add_argument("--env", metavar="NAME|FILE",
                   help="--emulate: its mapping robots (one per vertex) and --robots patrollers receive")
    g.add_argument("--robots", type=_args.positive_int, metavar="R",
                   help="--emulate: patrollers besides the mapping robots (default 1); --port: the "
                        "robots expected to answer (default: any)")
    g.add_argument("--loss", type=loss, metavar="P",
                   help="--emulate: probability that a robot misses a packet, in [0, 1) (default 0); "
                        f"--port: the gateway's loss estimate (default {PORT_LOSS_HINT:g})")
    g.add_argument("--burst", type=burst, metavar="P_ENTER,P_LEAVE,LOSS_BAD",
                   help="--emulate: Gilbert-Elliott bursts per robot: each packet it enters the bad "
                        "state with P_ENTER, leaves it with P_LEAVE; it loses --loss while good, "
                        "LOSS_BAD while bad")
    g.add_argument("--seed", type=_args.seed, default=0, help="seed of the radio and faults (default 0)")
    g.add_argument("--scheme", choices=SCHEMES, default="rlnc",
                   help="rlnc: coded repairs (the robots' engine, default); resend: repair by "
                        "resending each lost packet with perfect requests (the baseline)")
    g.add_argument("--fault", type=fault, action="append", default=[], metavar="FAULT",
                   help="repeatable: die:ROBOT@ROUND, reboot:ROBOT@ROUND, late:ROBOT@ROUND (joins "
                        "then), forge@ROUND (forged announces), junk@ROUND (random data), "
                        "tamper@ROUND (a data packet with changed bytes), second@ROUND (a newer "
                        "image announced then); robots are numbered mapping robots first, then patrollers")
    g.add_argument("--running-version", type=_args.c_int("uint32_t"), default=0, metavar="N",
                   help="--emulate: the image version the robots run (default 0)")
    g.add_argument("--via", choices=("gateway", "ronebl"), default="gateway",
                   help="gateway: tripatrol's coded re-flash (default); ronebl: the r-one's own loader's "
                        "radio programming, from the robot on --port (XMODEMed first) or, with "
                        "--emulate, in an emulated swarm")
    g.add_argument("--subnet", type=_args.c_int("uint8_t"), metavar="S",
                   help="--via ronebl: the radio subnet (0..3) typed into ronebl's dialogue (default: "
                        "its own default, the robot's subnet)")
    g.add_argument("--ids", type=id_range, metavar="A-B",
                   help="--via ronebl: the robot ids ronebl queries (default: ronebl's 1-255 through "
                        "--port, the swarm's ids with --emulate)")
    g.add_argument("--old", metavar="IMAGE",
                   help="--via ronebl --emulate: what the robots' flash holds (default: an older build "
                        "of IMAGE, every byte different)")
    if "--key" not in p._option_string_actions:
        g.add_argument("--key", metavar="KEYFILE",
                       help="sign the image with this private key (--swarm --emulate without it and an "
                            "unsigned image: a throwaway key)")
    if "--pubkey" not in p._option_string_actions:
        g.add_argument("--pubkey", metavar="FILE[,FILE]",
                       help="--emulate: the public keys the robots' loaders hold (default: the signer's)")


def check_args(args) -> None:
    """One line for every combination that cannot work."""
    ronebl_only = [o for o, v in (("--subnet", args.subnet is not None), ("--ids", args.ids),
                                  ("--old", args.old)) if v]
    if not args.swarm:
        given = [o for o, v in (("--emulate", args.emulate), ("--env", args.env),
                                ("--via ronebl", args.via == "ronebl")) if v] + ronebl_only
        if given:
            raise TripatrolError(f"{' and '.join(given)} go with --swarm")
        return
    if args.via != "ronebl" and ronebl_only:
        raise TripatrolError(f"{', '.join(ronebl_only)}: options of --via ronebl")
    if args.subnet is not None and args.subnet > 3:
        raise TripatrolError(f"--subnet {args.subnet}: ronebl's subnets are 0..3")
    if args.via == "ronebl" and args.old and not args.emulate:
        raise TripatrolError("--old: the emulated robots' image (--emulate); robots on the air hold their own")
    bad = [opt for name, opt in SERIAL_ONLY if getattr(args, name, None)]
    if bad:
        raise TripatrolError(f"{', '.join(bad)}: an option of the serial flash, not of --swarm")
    if args.emulate and args.port:
        raise TripatrolError("--swarm takes --emulate or --port URL, not both")
    if not args.emulate and not args.port:
        raise TripatrolError("--swarm needs --emulate --env E (an emulated swarm) or --port URL "
                             "(a gateway robot on serial)")
    if args.emulate and args.env is None:
        raise TripatrolError("--swarm --emulate needs --env NAME|FILE")


# ---- the image -----------------------------------------------------------------------------------

def _signer():
    try:
        from ..image import sign
    except ImportError:
        raise TripatrolError("image signing (tripatrol.image.sign) is not available in this "
                             "installation") from None
    return sign


def load_key(path: Optional[str]) -> Optional[bytes]:
    """The private key (its seed) of KEYFILE, or None."""
    return _signer().read_private(path) if path is not None else None


def signed_already(args) -> bool:
    """The image is signed already: it is sent as it is."""
    from ..image import load as image_load, trailer
    img = image_load.load(args.image, address=args.address, target=args.target)
    t = trailer.parse(img.data)
    return t is not None and t.ok and t.signed()


def prepare(args, key: Optional[bytes]) -> dict:
    """The signed image as `tripatrol flash --key` would send it, and what
    it is: signed now with key (its seed), or signed already (key None)."""
    from ..flash import session
    from ..image import fit, load as image_load, trailer
    img = image_load.load(args.image, address=args.address, target=args.target)
    fmap = fit.pick_map(img, args.target)
    if not fmap.trailer:
        raise TripatrolError(f"{fmap.name}'s loader ({fmap.loader}) takes no sealed, signed image: a "
                             "swarm re-flash needs a tpboot map (give --target)")
    version = args.image_version
    if version is None and trailer.parse(img.data) is None:
        # sealed here: one version above what the robots run, which they take
        version = (getattr(args, "running_version", None) or 0) + 1
    p = session.plan(args.image, target=args.target, address=args.address,
                     image_version=version, key=key)
    if p.key_id is None:
        raise TripatrolError(f"{args.image} is not signed: give --key KEYFILE (the lab's private key) "
                             "to sign it")
    return {"plan": p, "image": p.payload, "version": p.version, "key_id": p.key_id}


def second_image(prep: dict, key: Optional[bytes]) -> bytes:
    """The image a `second@ROUND` fault announces: the same body one
    version newer, signed with the same key."""
    if key is None:
        raise TripatrolError("second@ROUND signs a newer image: it needs --key KEYFILE")
    if prep["version"] >= 0xFFFFFFFF:
        raise TripatrolError("second@ROUND needs a version above the image's, which is the largest")
    return _signer().sign(prep["image"], key, version=prep["version"] + 1)


# ---- the display ---------------------------------------------------------------------------------

class LiveTable:
    """On a terminal, a table of the robots' states redrawn in place at
    most ten times a second; elsewhere, one line each time another tenth
    of the robots has verified (nothing at all when `quiet`)."""

    BAR = 30

    def __init__(self, robots: int, stream=None, quiet: bool = False):
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.quiet = quiet and not self.tty
        self.robots = max(int(robots), 1)
        self.t0 = time.monotonic()
        self._last = 0.0
        self._drawn = 0
        self._tenth = 0  # tenths of the robots verified so far (lines printed)
        self._latest = None
        self._dirty = False  # a state came in that the terminal does not show yet

    def update(self, rnd: int, counts: dict, progress: dict, force: bool = False) -> None:
        if not isinstance(progress, dict):  # the engine's mean progress 0..1
            progress = {} if progress is None else {"progress": float(progress)}
        self._latest = (rnd, dict(counts), dict(progress))
        self._dirty = True
        if self.quiet:
            return
        if self.tty:
            now = time.monotonic()
            if force or now - self._last >= 0.1:
                self._last = now
                self._draw(*self._latest)
            return
        tenth = (10 * int(counts.get("verified", 0))) // self.robots
        if tenth > self._tenth:
            self._tenth = tenth
            self.stream.write(f"re-flash: {10 * tenth}% of {self.robots} robots verified "
                              f"({counts.get('verified', 0)}) at round {rnd}, {self._radio(progress)}\n")
            self.stream.flush()

    @staticmethod
    def _radio(progress: dict) -> str:
        radio, image = progress.get("radio_packets"), progress.get("image_packets")
        if radio is None:
            done = progress.get("progress")
            return "" if done is None else f"mean progress {100 * done:.0f}%"
        ratio = f" = {radio / image:.2f} x the {image:,} image packets" if image else ""
        return f"{radio:,} radio packets{ratio}"

    def _lines(self, rnd: int, counts: dict, progress: dict) -> list:
        page, pages = progress.get("page"), progress.get("pages")
        serving = "" if page is None else (f"  page {page}/{pages}" if pages else f"  page {page}")
        head = (f"re-flash  round {rnd}{serving}  {self._radio(progress)}  "
                f"{time.monotonic() - self.t0:.1f} s")
        rows = [head]
        for s in STATES + (("absent",) if counts.get("absent") else ()):
            c = int(counts.get(s, 0))
            filled = round(self.BAR * c / self.robots)
            rows.append(f"  {s:<10} {c:>7}  [{'#' * filled:<{self.BAR}}]")
        return rows

    def _draw(self, rnd: int, counts: dict, progress: dict) -> None:
        lines = self._lines(rnd, counts, progress)
        up = f"\x1b[{self._drawn}F" if self._drawn else ""
        self.stream.write(up + "".join(f"{ln}\x1b[K\n" for ln in lines))
        self.stream.flush()
        self._drawn = len(lines)
        self._dirty = False

    def close(self) -> None:
        """The last state drawn for good (a terminal keeps the table)."""
        if self.tty and self._dirty:
            self._draw(*self._latest)


# ---- the run -------------------------------------------------------------------------------------

def _counts(per_robot: list) -> dict:
    c = {s: 0 for s in STATES}
    for r in per_robot:
        c[r["state"]] = c.get(r["state"], 0) + 1
    return c


def _why(res: dict, failed: list, stale: list, want_version: int, tail: Optional[str] = None) -> str:
    """Why the run failed, in one line: the robots that did not verify by
    state (with their numbers), those left with another version, how the
    transfer ended, and the refusal counters."""
    by = {}
    for r in failed:
        if r.get("holds_image"):
            state = "hold the image, but their VERIFIED was never heard"
        elif r["state"] == "verified":
            # the robot says so, but its slot does not hold the image byte for byte
            state = "verified, but the slot does not verify"
        else:
            state = r["state"]
        by.setdefault(state, []).append(r["robot"])
    for r in stale:
        by.setdefault(f"left with version {r['version']}", []).append(r["robot"])
    parts = []
    for state, ids in sorted(by.items()):
        names = ", ".join(map(str, ids[:8])) + (", ..." if len(ids) > 8 else "")
        parts.append(f"{len(ids)} {state} (robot{'s' if len(ids) > 1 else ''} {names})")
    n = len(failed) + len(stale)
    what = (f"incomplete: {n} of {res['robots']} robots did not verify the new image (version "
            f"{want_version}): " + "; ".join(parts)) if n else \
        f"incomplete: every robot verified, but the transfer did not end"
    end = res.get("end", "done")
    if end != "done":
        what += f"; the transfer ended after {res['rounds']} rounds: {end}"
    if tail is not None:
        return f"{what}; {tail}"
    c = res["counters"]
    refusals = ", ".join(f"{k} {v}" for k, v in sorted(c.items()) if v and k not in NOT_REFUSALS)
    return (what + f"; refusals counted: {refusals or 'none'} (transfers started {c.get('started', 0)}, "
            f"abandoned {c.get('abandoned', 0)})")


def run(args) -> int:
    check_args(args)
    if args.via == "ronebl":
        from . import flash_ronebl
        return flash_ronebl.run(args)
    if args.port:
        return run_port(args)
    return run_emulated(args)


# ---- through a gateway robot on serial -----------------------------------------------------------

def _reflash_doc() -> dict:
    """protocol/boot.json "reflash": message codes, layouts and states."""
    import json

    from ..protocol import boot as bootdesc, protocol_dir
    path = os.path.join(protocol_dir(), bootdesc.FILE)
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)["reflash"]
    except (OSError, ValueError, KeyError) as e:
        raise TripatrolError(f"cannot read the re-flash description from {path}: {e}") from None


def message_layout(message: dict) -> dict:
    """name -> (offset, struct format) of a re-flash message's fields, from
    its "fields" in boot.json (little-endian); "_size" is its length."""
    import re
    fmts = {"u8": ("<B", 1), "u16": ("<H", 2), "u32": ("<I", 4)}
    out, at = {}, 0
    for f in message["fields"]:
        if f["type"] in fmts:
            fmt, n = fmts[f["type"]]
        else:
            fmt, n = None, int(re.fullmatch(r"u8\[(\d+)\]", f["type"]).group(1))
        out[f["name"]] = (at, fmt)
        at += n
    out["_size"] = (at, None)
    return out


def _field(msg: bytes, lay: dict, name: str) -> int:
    import struct
    at, fmt = lay[name]
    return struct.unpack_from(fmt, msg, at)[0]


def run_port(args) -> int:
    """The host's gateway engine, its radio messages framed (COBS + CRC-16)
    to a gateway robot on URL; after each POLL the reports it heard come
    back framed, then a frame of the POLL code alone (the window is over)."""
    import math

    from .._core import lib
    from ..flash.port import open_port
    from ..image import sign
    from ..link.framing import FrameDecoder, encode_frame
    from ..reflash.gateway import Gateway
    given = [o for o, v in (("--env", args.env), ("--fault", args.fault), ("--burst", args.burst),
                            ("--scheme resend", args.scheme == "resend"),
                            ("--running-version", args.running_version)) if v]
    if given:
        raise TripatrolError(f"{', '.join(given)}: only the emulated swarm (--emulate) has that")
    key = load_key(args.key)
    if key is None and not signed_already(args):
        raise TripatrolError("--swarm --port sends a signed image: give one signed already (tripatrol "
                             "image sign) or --key KEYFILE to sign it")
    prep = prepare(args, key)
    if args.pubkey:
        ok, why = sign.verify(prep["image"], sign.read_publics(args.pubkey))
        if not ok:
            raise TripatrolError(f"{args.image}: robots whose loaders hold the public keys given would "
                                 f"refuse it: {why}")
    doc = _reflash_doc()
    codes = {k: int(v["code"], 16) for k, v in doc["messages"].items()}
    report_lay = message_layout(doc["messages"]["report"])
    poll_lay = message_layout(doc["messages"]["poll"])
    state_names = {int(v): k for k, v in doc["states"].items()}
    loss = PORT_LOSS_HINT if args.loss is None else args.loss
    expected = args.robots
    gw = Gateway(prep["image"], swarm=expected or 1, loss=loss)
    sent = len(sign.announcement(prep["image"])[0])
    pages = lib.tp_reflash_pages(sent)
    # the image in payload-sized packets (as the emulated swarm counts it)
    image_packets = math.ceil(sent / int(doc["payload"]))
    heard: dict = {}          # robot id -> its last report: (state, page, version)
    radio = rounds = reports = other = 0
    dec = FrameDecoder()
    table = LiveTable(expected or 1, quiet=args.json)
    t0 = time.monotonic()
    try:
        with open_port(args.port, args.baud) as port:
            while gw.status == "running":
                batch = gw.batch()
                port.write(b"".join(encode_frame(m) for m in batch))
                radio += len(batch)
                page = None
                if batch and batch[-1][0] == codes["poll"]:
                    page = _field(batch[-1], poll_lay, "page")
                    deadline = time.monotonic() + args.timeout
                    over = False
                    while not over:
                        left = deadline - time.monotonic()
                        if left <= 0:
                            raise TripatrolError(f"{args.port}: the report window did not end within "
                                                 f"{args.timeout:g} s (is it a gateway robot?)")
                        for rec in dec.feed(port.read(min(left, 0.25))):
                            if rec == bytes([codes["poll"]]):
                                over = True
                            elif rec[:1] == bytes([codes["report"]]) and len(rec) == report_lay["_size"][0]:
                                gw.report(rec)
                                radio += 1
                                reports += 1
                                heard[_field(rec, report_lay, "robot")] = (
                                    state_names.get(_field(rec, report_lay, "state"), "refused"),
                                    _field(rec, report_lay, "page"), _field(rec, report_lay, "version"))
                            else:
                                other += 1
                gw.end_window()
                rounds += 1
                counts = _counts([{"state": st} for st, _, _ in heard.values()])
                table.robots = max(len(heard), expected or 1)
                table.update(rounds, counts, {"page": page, "pages": pages, "radio_packets": radio,
                                              "image_packets": image_packets})
    finally:
        table.close()
    seconds = time.monotonic() - t0
    want = prep["version"]
    # "verified" is what the gateway's roll call confirmed: a robot that
    # answered VERIFIED for this session and version
    confirmed = set(gw.confirmed)
    per = []
    for i in sorted(set(heard) | confirmed):
        st, _, v = heard.get(i, ("verified", 0, want))
        ok_i = i in confirmed
        per.append({"robot": i, "state": "verified" if ok_i else st, "verified": ok_i,
                    "version": want if ok_i else v, "last_report": st})
    verified = sum(r["verified"] for r in per)
    failed = [r for r in per if not r["verified"]]
    fs = dec.stats
    counters = {"reports_heard": reports, "other_frames": other, "bad_frames": fs.bad_frames}
    res = {"robots": len(per), "verified": verified, "refused": sum(r["state"] == "refused" for r in per),
           "rounds": rounds, "radio_packets": radio, "image_packets": image_packets,
           "seconds": seconds, "per_robot": per, "counters": counters,
           "end": gw.status if gw.status != "running" else "done"}
    short = expected is not None and len(per) < expected
    ok = bool(per) and not failed and res["end"] == "done" and not short  # complete
    out = {
        "ok": ok, "complete": ok, "file": args.image, "port": args.port, "robots": len(per),
        "expected": expected,
        "verified": verified, "refused": res["refused"], "rounds": rounds, "end": res["end"],
        "seconds": round(seconds, 3), "radio_packets": radio, "image_packets": image_packets,
        "scheme": "rlnc", "loss": loss, "counters": counters, "per_robot": per,
        "target": prep["plan"].fmap.name, "bytes": len(prep["image"]), "image_version": want,
        "sha256": hashlib.sha256(prep["image"]).hexdigest(), "key_id": sign.key_id_text(prep["key_id"]),
    }
    if args.json:
        print_json(out)
    else:
        print_fields([
            ("re-flashed", f"{args.image} -> the robots behind {args.port}: {len(per)} answered"
                           + (f" of {expected} expected" if expected else "")),
            ("image", f"{len(prep['image']):,} bytes signed for {prep['plan'].fmap.name}, version {want}, "
                      f"key id {sign.key_id_text(prep['key_id'])}"),
            ("verified", f"{verified} of {len(per)} that answered (confirmed by the gateway's roll call)"),
            ("rounds", f"{rounds} ({res['end']})"),
            ("radio packets", f"{radio:,} (sent, and reports heard) for {image_packets:,} image packets"),
            ("seconds", f"{seconds:.2f}"),
        ])
        sys.stdout.flush()
    if ok:
        return 0
    if not per:
        why = f"no robot behind {args.port} answered (the gateway {res['end']} after {rounds} rounds)"
    elif short:
        why = f"only {len(per)} of the {expected} robots expected answered"
    else:
        why = _why(res, failed, [], want, f"their last reports; {reports} reports heard, "
                                           f"{other} other frames, {fs.bad_frames} bad frames")
    print(f"tripatrol: error: {why}", file=sys.stderr)
    return EXIT_INCOMPLETE


def run_emulated(args) -> int:
    from ..env import resolve
    # the emulated swarm's defaults (through a port the same options mean other things)
    args.robots = 1 if args.robots is None else args.robots
    args.loss = 0.0 if args.loss is None else args.loss
    env = resolve(args.env)
    if env.points is None:
        raise TripatrolError(f"{env.name or args.env}: the emulated swarm needs robot positions "
                             "(an adjacency-only file has none)")
    n_map = len(env.points)
    if args.robots > env.n:
        raise TripatrolError(f"--robots {args.robots}: {env.name} has {env.n} triangles; at most "
                             "one patroller per triangle")
    robots = n_map + args.robots
    if robots > MAX_ROBOTS:
        raise TripatrolError(f"{env.name}: {n_map} mapping robots and {args.robots} patrollers; a swarm "
                             f"re-flash takes at most {MAX_ROBOTS} robots (a report's 16-bit robot id)")
    for f in args.fault:
        if "robot" in f and f["robot"] >= robots:
            raise TripatrolError(f"--fault {f['kind']}:{f['robot']}@{f['round']}: robot {f['robot']} "
                                 f"does not exist (0..{robots - 1}: {n_map} mapping robots, "
                                 f"then {args.robots} patroller{'s' if args.robots > 1 else ''})")
    if sum(f["kind"] == "second" for f in args.fault) > 1:
        raise TripatrolError("--fault second@ROUND: one second image at most")
    sign = _signer()
    key = load_key(args.key)
    throwaway = False
    if key is None and not signed_already(args):
        key, throwaway = sign.generate(), True
    prep = prepare(args, key)
    # the robots' loaders: the keys given, else the signer's
    if args.pubkey:
        pubkeys = sign.read_publics(args.pubkey)
    elif key is not None:
        pubkeys = [sign.public_of(key)]
    else:
        raise TripatrolError(f"{args.image} is signed already: give --pubkey FILE[,FILE], the public keys "
                             "the emulated robots' loaders hold")
    ok, why = sign.verify(prep["image"], pubkeys)
    if not ok:
        raise TripatrolError(f"{args.image}: the emulated robots' loaders would refuse it: {why}")
    from ..image import trailer
    if not sign.is_key_update(trailer.parse(prep["image"])) and prep["version"] <= args.running_version:
        raise TripatrolError(f"the image's version {prep['version']} is not above the "
                             f"{args.running_version} the robots run: they would refuse it "
                             "(seal it with --image-version N)")
    faults = []
    for f in args.fault:
        f = dict(f, kind=ENGINE_FAULT.get(f["kind"], f["kind"]))
        if f["kind"] == "image2":
            f["image"] = second_image(prep, key)
        faults.append(f)

    from ..reflash.world import run_swarm
    table = LiveTable(robots, quiet=args.json)
    try:
        res = run_swarm(prep["image"], robots, loss=args.loss, burst=args.burst, seed=args.seed,
                        pubkeys=pubkeys, scheme=args.scheme, running_version=args.running_version,
                        faults=faults, on_round=table.update)
    finally:
        table.close()
    return report(args, env, n_map, prep, throwaway, res)


def report(args, env, n_map: int, prep: dict, throwaway: bool, res: dict) -> int:
    # verified: the robot's own VERIFIED, heard in the gateway's roll call
    # (what a lab knows); holds_image: the emulator's ground truth, the
    # robot's state says verified and its slot holds the image, staged
    # robot's state says verified and its slot holds the image, staged.  The
    # resend baseline has no roll call: its requests are perfect, so the
    # gateway knows what the robots hold.
    perfect = args.scheme == "resend"
    per = [dict(r, holds_image=bool(r["verified"]),
                verified=bool(r["verified"] and (r["confirmed"] or perfect)))
           for r in res["per_robot"]]
    counts = _counts(per)
    failed = [r for r in per if not r["verified"]]
    want_version = prep["version"] + 1 if res.get("image") == 2 else prep["version"]
    stale = [r for r in per if r["verified"] and r["version"] != want_version]
    ok = not failed and not stale and res.get("end", "done") == "done"  # complete
    limit = 1.0 / (1.0 - mean_loss(args.loss, args.burst))
    ratio = res["radio_packets"] / res["image_packets"] if res["image_packets"] else None
    out = {
        "ok": ok, "complete": ok, "file": args.image, "env": env.name, "mapping_robots": n_map,
        "patrollers": args.robots, "gateway": 1, "robots": res["robots"],
        "verified": sum(r["verified"] for r in per), "hold_image": sum(r["holds_image"] for r in per),
        "refused": res["refused"], "dead": counts.get("dead", 0), "states": counts,
        "rounds": res["rounds"], "end": res.get("end"), "seconds": round(res["seconds"], 3),
        "radio_packets": res["radio_packets"], "image_packets": res["image_packets"],
        "radio_per_image_packet": None if ratio is None else round(ratio, 4),
        "limit": round(limit, 4), "scheme": args.scheme, "loss": args.loss,
        "burst": list(args.burst) if args.burst else None, "seed": args.seed,
        "counters": res["counters"], "faults": args.fault,
        "gateway_packets": res.get("gateway_packets"), "reports": res.get("reports"),
        "attack_packets": res.get("attack_packets"),
        "per_robot": [{k: r[k] for k in ("robot", "state", "verified", "holds_image", "version")}
                      for r in per],
        "target": prep["plan"].fmap.name, "bytes": len(prep["image"]),
        "image_version": prep["version"], "final_version": want_version,
        "running_version": args.running_version, "sha256": hashlib.sha256(prep["image"]).hexdigest(),
        "key_id": _signer().key_id_text(prep["key_id"]), "throwaway_key": throwaway,
    }
    if args.json:
        print_json(out)
    else:
        key = (_signer().key_id_text(prep["key_id"])
               + (" (a throwaway key generated for this run: no --key)" if throwaway
                  else f" ({os.path.basename(args.key)})" if args.key else " (signed already)"))
        rat = "-" if ratio is None else f"{ratio:.3f} x, the limit 1/(1-p) {limit:.3f} x (p the mean loss)"
        c = res["counters"]
        refusals = {k: v for k, v in c.items() if v and k not in NOT_REFUSALS}
        print_fields([
            ("re-flashed", f"{args.image} -> {res['robots']} robots of {env.name} ({n_map} mapping robots, "
                           f"{args.robots} patroller{'s' if args.robots > 1 else ''}) from 1 gateway"),
            ("image", f"{len(prep['image']):,} bytes signed for {prep['plan'].fmap.name}, version "
                      f"{prep['version']} (robots ran {args.running_version})"),
            ("key", key),
            ("radio", f"{args.scheme}, loss {args.loss:g}"
                      + (f", bursts {','.join(f'{x:g}' for x in args.burst)}" if args.burst else "")
                      + f", seed {args.seed}"),
            ("verified", f"{out['verified']} of {res['robots']} (their own word, heard in the roll call)"
                         + (f" (version {want_version})" if want_version != prep["version"] else "")
                         + (f"; {out['hold_image']} hold the image" if out["hold_image"] != out["verified"]
                            else "")),
            ("complete", "yes" if ok else "no"),
            ("states", ", ".join(f"{s} {v}" for s, v in counts.items() if v or s in STATES)),
            ("rounds", f"{res['rounds']} ({res.get('end', 'done')})"),
            ("radio packets", f"{res['radio_packets']:,} for {res['image_packets']:,} image packets: {rat}"),
            ("transfers", f"{c.get('started', 0)} started, {c.get('abandoned', 0)} abandoned for a "
                          "newer image"),
            ("refusals", ", ".join(f"{k} {v}" for k, v in sorted(refusals.items())) or "none"),
            ("seconds", f"{res['seconds']:.2f}"),
        ])
        sys.stdout.flush()
    if ok:
        return 0
    print(f"tripatrol: error: {_why(res, failed, stale, want_version)}", file=sys.stderr)
    return EXIT_INCOMPLETE
