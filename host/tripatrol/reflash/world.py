"""run_swarm: a swarm re-flashed over a lossy radio, in the C world.

    from tripatrol.reflash import run_swarm
    r = run_swarm(signed_image, 100, loss=0.3, seed=1, pubkeys=[pub])
    r["verified"], r["radio_packets"] / r["image_packets"]

The image must be signed (tripatrol.image.sign, with its reflash block)
by a key of `pubkeys`, the public keys every robot's loader trusts; its
trailer names the flash map (a tpboot map), the version and the kind (a
program, or a key update).  Robots run `running_version` and hold their
own staging slot; each round the gateway sends a batch and listens for
reports (protocol/boot.json "reflash").  A robot counts as verified when
it holds the image STAGED and its loader would take it (the signature
checked under its keys).
scheme "resend" is the baseline in the same world: uncoded packets, each
round those some robot lacks (perfect requests).

Faults, each a dict with "kind" and "round" (default 0):
    {"kind": "die", "robot": i, "round": r}       the robot stops
    {"kind": "reboot", "robot": i, "round": r}    RAM lost, starts again
    {"kind": "join", "robot": i, "round": r}      absent until round r
    {"kind": "forge", "round": r}                 a forged announcement (its signature random)
    {"kind": "junk", "round": r, "count": n}      n random DATA packets
    {"kind": "corrupt", "round": r, "byte": b}    the round's first DATA with byte b changed
    {"kind": "image2", "round": r, "image": img}  a newer signed image announced
    {"kind": "wrong_key", "robot": i}             the robot's loader trusts another key
    {"kind": "running", "robot": i, "version": v} the robot runs version v
"""
from __future__ import annotations

import time
from typing import Callable, Optional

from .._core import ffi, lib
from ..errors import TripatrolError
from ..image import sign as sign_mod, trailer as trailer_mod
from ..protocol import boot as bootdesc

FAULT_KINDS = {
    "die": lib.TP_RW_DIE, "reboot": lib.TP_RW_REBOOT, "join": lib.TP_RW_JOIN,
    "forge": lib.TP_RW_FORGE, "junk": lib.TP_RW_JUNK, "corrupt": lib.TP_RW_CORRUPT,
    "image2": lib.TP_RW_IMAGE2, "wrong_key": lib.TP_RW_WRONG_KEY, "running": lib.TP_RW_RUNNING,
}
_ROBOT_FAULTS = ("die", "reboot", "join", "wrong_key", "running")
COUNTERS = ("forged", "old_version", "conflict", "wrong_session", "malformed", "bad_page",
            "bad_image", "flash", "abandoned", "started", "checks", "deferred")
# "incomplete": the roll calls ended with some robot never confirmed (dead, refused, deaf)
_DONE = {1: "done", 2: "gave up", 3: "round cap", 4: "incomplete"}


class ReflashError(TripatrolError):
    """A swarm re-flash that cannot be set up as asked."""


def _signed(image: bytes, pubkeys: list, what: str, boot) -> tuple:
    """(the bytes a re-flash sends, the announcement's key id and
    signature, the trailer), or ReflashError."""
    if not isinstance(image, (bytes, bytearray, memoryview)):
        raise ReflashError(f"{what}: an image is bytes, not {type(image).__name__}")
    image = bytes(image)
    ok, why = sign_mod.verify(image, pubkeys, boot)
    if not ok:
        raise ReflashError(f"{what}: {why}")
    try:
        sent, sig = sign_mod.announcement(image, boot)
    except sign_mod.SignError as e:
        raise ReflashError(f"{what}: {e}") from None
    return sent, sig, trailer_mod.parse(image, boot)


def _kind(t, boot) -> int:
    return lib.TP_RF_KIND_KEYS if sign_mod.is_key_update(t, boot) else lib.TP_RF_KIND_IMAGE


def pubkeys_ok(pubkeys, boot) -> list:
    """The public keys as bytes, 1..keys_max of 32 bytes, or ReflashError."""
    if not isinstance(pubkeys, (list, tuple)) or not pubkeys:
        raise ReflashError("pubkeys: a list of 1..4 public keys (bytes)")
    width = sign_mod.layout(boot).pub_len
    keys = [bytes(k) for k in pubkeys if isinstance(k, (bytes, bytearray))]
    if len(keys) != len(pubkeys) or any(len(k) != width for k in keys) or len(keys) > boot.keys_max:
        raise ReflashError(f"pubkeys: 1..{boot.keys_max} public keys of {width} bytes each")
    return keys


def _int(d: dict, name: str, default: Optional[int] = None) -> int:
    v = d.get(name, default)
    if isinstance(v, bool) or not isinstance(v, int):
        raise ReflashError(f"fault {d!r}: {name} must be an integer")
    return v


def _faults(faults, robots: int, pubkeys: list, boot) -> tuple:
    rows, image2 = [], None
    for d in faults or ():
        if not isinstance(d, dict) or d.get("kind") not in FAULT_KINDS:
            raise ReflashError(f"fault {d!r}: kind must be one of {', '.join(FAULT_KINDS)}")
        kind = d["kind"]
        rnd = _int(d, "round", 0)
        if rnd < 0:
            raise ReflashError(f"fault {d!r}: round must be >= 0")
        robot = arg = 0
        if kind in _ROBOT_FAULTS:
            robot = _int(d, "robot")
            if not 0 <= robot < robots:
                raise ReflashError(f"fault {d!r}: robot must be 0..{robots - 1}")
        if kind == "junk":
            arg = _int(d, "count", 1)
        elif kind == "corrupt":
            arg = _int(d, "byte", 10)
        elif kind == "running":
            arg = _int(d, "version")
            if not 0 <= arg <= 0xFFFFFFFF:
                raise ReflashError(f"fault {d!r}: version must fit 32 bits")
        elif kind == "image2":
            if image2 is not None:
                raise ReflashError("one image2 fault at most")
            image2 = _signed(d.get("image"), pubkeys, "the second image", boot)
        rows.append((rnd, FAULT_KINDS[kind], robot, arg))
    return rows, image2


def _counts(c) -> dict:
    return {name: int(getattr(c, name)) for name in COUNTERS}


def run_swarm(image: bytes, robots: int, *, loss: float = 0.0, burst=None, seed: int = 0,
              pubkeys: list, scheme: str = "rlnc", running_version: int = 0, faults=None,
              on_round: Optional[Callable] = None, max_rounds: int = 0) -> dict:
    """Re-flash `robots` simulated robots with the signed `image` (see the
    module's doc); returns robots, verified, refused, rounds, radio_packets
    (every message the gateway sent, and the reports, the roll call's
    included), image_packets (the image in payload-sized packets), seconds (wall), per_robot,
    counters (refusals, totalled), confirmed (robots the gateway's roll
    call confirmed VERIFIED; resend: those verified, its requests being
    perfect), and data_packets, gateway_packets, reports, reports_heard,
    attack_packets, roll_calls, confirms (CONFIRM messages, in
    gateway_packets: a confirmed robot answers no more roll calls), scheme,
    end ("done" only when every robot confirmed; "incomplete" when the
    roll calls ran out without)."""
    boot = bootdesc.get()
    if isinstance(robots, bool) or not isinstance(robots, int) or not 1 <= robots <= 65535:
        raise ReflashError("robots must be 1..65535")
    pubkeys = pubkeys_ok(pubkeys, boot)
    if scheme not in ("rlnc", "resend"):
        raise ReflashError(f"scheme must be 'rlnc' or 'resend', not {scheme!r}")
    if not 0.0 <= float(loss) < 1.0:
        raise ReflashError("loss must be 0 <= loss < 1")
    if burst is not None:
        try:
            p_enter, p_leave, loss_bad = (float(x) for x in burst)
        except (TypeError, ValueError):
            raise ReflashError("burst must be (p_enter, p_leave, loss_bad)") from None
        if not (0 <= p_enter <= 1 and 0 <= p_leave <= 1 and 0 <= loss_bad < 1):
            raise ReflashError("burst: p_enter and p_leave in 0..1, loss_bad in 0..1 (not 1)")
    if not 0 <= running_version <= 0xFFFFFFFF:
        raise ReflashError("running_version must fit 32 bits")
    img, sig, t = _signed(image, pubkeys, "the image", boot)
    fmap = boot.map_by_code(t.target)
    if fmap is None or not fmap.tpboot:
        raise ReflashError(f"the image is sealed for target {t.target}, not a tpboot map")
    rows, image2 = _faults(faults, robots, pubkeys, boot)
    names = boot.reflash_states

    cfg = ffi.new("tp_rw_cfg *")
    cfg.robots = robots
    cfg.scheme = lib.TP_RW_RESEND if scheme == "resend" else lib.TP_RW_RLNC
    cfg.map_code = fmap.code
    cfg.loss = float(loss)
    if burst is not None:
        cfg.burst, cfg.p_enter, cfg.p_leave, cfg.loss_bad = 1, p_enter, p_leave, loss_bad
    cfg.seed = int(seed) & 0xFFFFFFFFFFFFFFFF
    keys = sign_mod.key_block(pubkeys, 0, boot)
    keep = [ffi.from_buffer(keys), ffi.from_buffer(img), ffi.from_buffer(sig)]
    cfg.keys = keep[0]
    cfg.image, cfg.image_size, cfg.version = keep[1], len(img), t.version
    cfg.image_sig, cfg.kind = keep[2], _kind(t, boot)
    if image2 is not None:
        keep += [ffi.from_buffer(image2[0]), ffi.from_buffer(image2[1])]
        cfg.image2, cfg.image2_size, cfg.version2 = keep[-2], len(image2[0]), image2[2].version
        cfg.image2_sig, cfg.kind2 = keep[-1], _kind(image2[2], boot)
    cfg.running = running_version
    fl = ffi.new("tp_rw_fault[]", max(1, len(rows)))
    for i, (rnd, kind, robot, arg) in enumerate(rows):
        fl[i].round, fl[i].kind, fl[i].robot, fl[i].arg = rnd, kind, robot, arg
    cfg.faults, cfg.n_faults = fl, len(rows)
    cfg.max_rounds = int(max_rounds)
    size = lib.tp_rw_mem_size(cfg)
    if size == 0:
        raise ReflashError("the world cannot hold this image")
    mem = ffi.new("uint64_t[]", (size + 7) // 8)
    # tp_rw is opaque to cffi: 8-aligned room of its size (alive while w is used)
    wbuf = ffi.new("uint64_t[]", (lib.tp_rw_sizeof() + 7) // 8)
    w = ffi.cast("tp_rw *", wbuf)
    if lib.tp_rw_init(w, cfg, mem, size) < 0:
        raise ReflashError("the re-flash world refused its configuration (an image too large "
                           "for the map, or more pages than a session carries)")
    counts = ffi.new("int32_t[6]")
    t0 = time.perf_counter()
    while True:
        going = lib.tp_rw_round(w)
        if on_round is not None:
            progress = lib.tp_rw_states(w, counts)
            states = {names.get(i, str(i)): int(counts[i]) for i in range(4)}
            states["absent"], states["dead"] = int(counts[4]), int(counts[5])
            on_round(_totals(w)[1], states, float(progress))
        if not going:
            break
    seconds = time.perf_counter() - t0
    tot, rounds, done, image_no = _totals(w)
    info = ffi.new("tp_rw_info *")
    per_robot, totals = [], dict.fromkeys(COUNTERS, 0)
    verified = refused = 0
    for i in range(robots):
        lib.tp_rw_robot_info(w, i, info)
        state = {-1: "absent", -2: "dead"}.get(info.state, names.get(info.state, str(info.state)))
        c = _counts(info.count)
        for k, v in c.items():
            totals[k] += v
        ok = state == names.get(2) and bool(info.staged_ok)
        verified += ok
        refused += state == names.get(3)
        per_robot.append({"robot": i, "state": state, "verified": ok, "page": int(info.page),
                          "pages": int(info.pages), "rank": int(info.rank),
                          "version": int(info.version), "confirmed": bool(info.confirmed),
                          "counters": c})
    del keep, mem, wbuf  # what the world pointed into, kept until here
    return {"robots": robots, "verified": verified, "refused": refused, "rounds": rounds,
            "radio_packets": int(tot.radio_packets), "image_packets": int(tot.image_packets),
            "seconds": seconds, "per_robot": per_robot, "counters": totals,
            "data_packets": int(tot.data_packets), "gateway_packets": int(tot.gateway_packets),
            "reports": int(tot.reports), "reports_heard": int(tot.reports_heard),
            "attack_packets": int(tot.attack_packets), "confirmed": int(tot.confirmed),
            "roll_calls": int(tot.roll_calls), "confirms": int(tot.confirms), "scheme": scheme,
            "image": image_no, "end": _DONE.get(done, "running")}


def _totals(w):
    tot = ffi.new("tp_rw_totals *")
    rounds, done, image_no = ffi.new("int32_t *"), ffi.new("int32_t *"), ffi.new("int32_t *")
    lib.tp_rw_totals_of(w, tot, rounds, done, image_no)
    return tot, int(rounds[0]), int(done[0]), int(image_no[0])
