"""The session engine of `tripatrol flash IMAGE --swarm`: a whole swarm
re-flashed over the radio.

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

import hashlib
import math
import os
import time
from dataclasses import dataclass
from typing import Optional

from .._core import lib
from ..errors import TripatrolError
from ..flash.port import open_port
from ..image import sign, trailer
from ..link.framing import FrameDecoder, encode_frame
from ..protocol import boot as bootdesc
from .gateway import Gateway
from .live import STATES, LiveTable
from .prepare import load_key, prepare, second_image, signed_already
from .world import run_swarm

#: the exit status of a transfer that ran and is incomplete (2 is bad input)
EXIT_INCOMPLETE = 4
#: the gateway's loss estimate through a gateway robot, unless --loss says otherwise
PORT_LOSS_HINT = 0.1
#: robots a swarm re-flash tells apart (the u16 robot id of a report)
MAX_ROBOTS = 65535
#: counters of run_swarm that count transfers and signature checks, not refusals
NOT_REFUSALS = ("started", "abandoned", "checks", "deferred")
#: the CLI's fault names -> run_swarm's
ENGINE_FAULT = {"late": "join", "tamper": "corrupt", "second": "image2"}


@dataclass
class Outcome:
    """What a swarm re-flash ended with, for the command line to print:
    the --json object, the text report's (name, value) lines, and the one
    line that says why it is incomplete (None when complete)."""
    json: dict
    fields: list
    error: Optional[str]

    @property
    def status(self) -> int:
        return 0 if self.error is None else EXIT_INCOMPLETE


def mean_loss(p: float, burst_: Optional[tuple]) -> float:
    """The channel's long-run loss: bursts weigh in by the time spent in
    the bad state, P_ENTER / (P_ENTER + P_LEAVE)."""
    if not burst_ or burst_[0] + burst_[1] <= 0:
        return p
    enter, leave, bad = burst_
    frac = enter / (enter + leave)
    return p * (1 - frac) + bad * frac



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
        "incomplete: every robot verified, but the transfer did not end"
    end = res.get("end", "done")
    if end != "done":
        what += f"; the transfer ended after {res['rounds']} rounds: {end}"
    if tail is not None:
        return f"{what}; {tail}"
    c = res["counters"]
    refusals = ", ".join(f"{k} {v}" for k, v in sorted(c.items()) if v and k not in NOT_REFUSALS)
    return (what + f"; refusals counted: {refusals or 'none'} (transfers started {c.get('started', 0)}, "
            f"abandoned {c.get('abandoned', 0)})")



# ---- through a gateway robot on serial -----------------------------------------------------------

def answer(rec: bytes, state_names: dict, pages: int) -> Optional[tuple]:
    """A robot's answer heard in a window, by the C's message layouts:
    (robot, state, page, version) of a REPORT, or of a TALLY's sender
    (VERIFIED, every page in; the words it relays the gateway counts), else
    None (another frame)."""
    if rec[:1] == bytes([lib.TP_RF_MSG_REPORT]) and len(rec) == lib.TP_RF_REPORT_SIZE:
        return (_u16(rec, lib.TP_RF_REPORT_OFF_ROBOT),
                state_names.get(rec[lib.TP_RF_REPORT_OFF_STATE], "refused"),
                rec[lib.TP_RF_REPORT_OFF_PAGE], _u32(rec, lib.TP_RF_REPORT_OFF_VERSION))
    if rec[:1] == bytes([lib.TP_RF_MSG_TALLY]) and len(rec) == lib.TP_RF_TALLY_SIZE:
        return (_u16(rec, lib.TP_RF_TALLY_OFF_ROBOT), state_names.get(lib.TP_RF_STATE_VERIFIED, "verified"),
                pages, _u32(rec, lib.TP_RF_TALLY_OFF_VERSION))
    return None


def _u16(b: bytes, at: int) -> int:
    return int.from_bytes(b[at:at + 2], "little")


def _u32(b: bytes, at: int) -> int:
    return int.from_bytes(b[at:at + 4], "little")


def run_port(args) -> Outcome:
    """The host's gateway engine, its radio messages framed (COBS + CRC-16)
    to a gateway robot on URL; after each POLL the reports it heard come
    back framed, then a frame of the POLL code alone (the window is over)."""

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
    state_names = bootdesc.get().reflash_states
    loss = PORT_LOSS_HINT if args.loss is None else args.loss
    expected = args.robots
    gw = Gateway(prep["image"], swarm=expected or 1, loss=loss)
    sent = len(sign.announcement(prep["image"])[0])
    pages = lib.tp_reflash_pages(sent)
    # the image in payload-sized packets (as the emulated swarm counts it)
    image_packets = math.ceil(sent / lib.TP_RF_PAYLOAD)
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
                if batch and batch[-1][0] == lib.TP_RF_MSG_POLL:
                    page = batch[-1][lib.TP_RF_POLL_OFF_PAGE]
                    deadline = time.monotonic() + args.timeout
                    over = False
                    while not over:
                        left = deadline - time.monotonic()
                        if left <= 0:
                            raise TripatrolError(f"{args.port}: the report window did not end within "
                                                 f"{args.timeout:g} s (is it a gateway robot?)")
                        for rec in dec.feed(port.read(min(left, 0.25))):
                            if rec == bytes([lib.TP_RF_MSG_POLL]):
                                over = True
                            elif (said := answer(rec, state_names, pages)) is not None:
                                gw.report(rec)
                                radio += 1
                                reports += 1
                                heard[said[0]] = said[1:]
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
    fields = [
        ("re-flashed", f"{args.image} -> the robots behind {args.port}: {len(per)} answered"
                       + (f" of {expected} expected" if expected else "")),
        ("image", f"{len(prep['image']):,} bytes signed for {prep['plan'].fmap.name}, version {want}, "
                  f"key id {sign.key_id_text(prep['key_id'])}"),
        ("verified", f"{verified} of {len(per)} that answered (confirmed by the gateway's roll call)"),
        ("rounds", f"{rounds} ({res['end']})"),
        ("radio packets", f"{radio:,} (sent, and reports heard) for {image_packets:,} image packets"),
        ("seconds", f"{seconds:.2f}"),
    ]
    if ok:
        return Outcome(out, fields, None)
    if not per:
        why = f"no robot behind {args.port} answered (the gateway {res['end']} after {rounds} rounds)"
    elif short:
        why = f"only {len(per)} of the {expected} robots expected answered"
    else:
        why = _why(res, failed, [], want, f"their last reports; {reports} reports heard, "
                                           f"{other} other frames, {fs.bad_frames} bad frames")
    return Outcome(out, fields, why)



def run_emulated(args, env) -> Outcome:
    """The swarm of env (a tripatrol.env Environment, resolved by the
    command line from --env) re-flashed in the emulated world."""
    # the emulated swarm's defaults (through a port the same options mean other things)
    args.robots = 1 if args.robots is None else args.robots
    args.loss = 0.0 if args.loss is None else args.loss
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

    table = LiveTable(robots, quiet=args.json)
    try:
        res = run_swarm(prep["image"], robots, loss=args.loss, burst=args.burst, seed=args.seed,
                        pubkeys=pubkeys, scheme=args.scheme, running_version=args.running_version,
                        faults=faults, on_round=table.update)
    finally:
        table.close()
    return report(args, env, n_map, prep, throwaway, res)


def report(args, env, n_map: int, prep: dict, throwaway: bool, res: dict) -> Outcome:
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
        "key_id": sign.key_id_text(prep["key_id"]), "throwaway_key": throwaway,
    }
    key = (sign.key_id_text(prep["key_id"])
           + (" (a throwaway key generated for this run: no --key)" if throwaway
              else f" ({os.path.basename(args.key)})" if args.key else " (signed already)"))
    rat = "-" if ratio is None else f"{ratio:.3f} x, the limit 1/(1-p) {limit:.3f} x (p the mean loss)"
    c = res["counters"]
    refusals = {k: v for k, v in c.items() if v and k not in NOT_REFUSALS}
    fields = [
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
    ]
    return Outcome(out, fields, None if ok else _why(res, failed, stale, want_version))
