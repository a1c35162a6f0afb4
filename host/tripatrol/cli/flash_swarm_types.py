"""The argument types of `tripatrol flash --swarm` (argparse types: each
gives its value or one line saying what is wrong)."""
from __future__ import annotations

import argparse

from .. import argtypes

#: faults that name a robot (KIND:ROBOT@ROUND) and those that do not (KIND@ROUND)
ROBOT_FAULTS = ("die", "reboot", "late")
SWARM_FAULTS = ("forge", "junk", "tamper", "second")


def loss(text: str) -> float:
    """A loss probability in [0, 1): at 1 nothing ever arrives."""
    v = argtypes.probability(text)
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
    enter, leave, bad = (argtypes.probability(x) for x in parts)
    if enter > 0 and leave == 0:
        raise argparse.ArgumentTypeError(f"{text!r}: P_LEAVE 0 would never leave the bad state")
    if bad >= 1.0:
        raise argparse.ArgumentTypeError(f"{text!r}: LOSS_BAD must be below 1")
    return enter, leave, bad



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
    out = {"kind": kind, "round": argtypes.c_int("int32_t", 0)(str(r))}
    if i is not None:
        out["robot"] = argtypes.c_int("int32_t", 0)(str(i))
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
