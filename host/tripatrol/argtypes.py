"""Parsers for the small argument languages the subcommands share.

Numbers are checked against the C type they end up in (an int64_t step
count, a uint64_t seed, an int32_t move time, the uint16_t round length of
the firmware's logger), with the limits read from the C through cffi, and
floats must be finite: a value out of range is one line and exit 2, never
an OverflowError deep inside.
"""
from __future__ import annotations

import argparse
import math
from functools import lru_cache
from typing import Callable, Optional

from ._core import ffi, lib
from .engine import parse_scheduler
from .errors import TripatrolError


def int_list(text: str) -> list[int]:
    """'0,37,74' -> [0, 37, 74]"""
    try:
        values = [int(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of integers") from None
    if not values:
        raise argparse.ArgumentTypeError("the list is empty")
    return [integer(str(v)) for v in values]


def window(text: str) -> tuple[int, int]:
    """'A:B' -> (A, B), the window (A, B]: 0 <= A < B (an empty or reversed
    window measures nothing, whichever command takes it)."""
    a, sep, b = text.partition(":")
    try:
        if not sep:
            raise ValueError
        a_, b_ = int(a), int(b)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a window A:B (two integers)") from None
    a_, b_ = integer(str(a_)), integer(str(b_))
    if a_ < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: the window (A, B] starts at A >= 0")
    if b_ <= a_:
        raise argparse.ArgumentTypeError(f"{text!r} is {'empty' if a_ == b_ else 'reversed'}: measure "
                                         "over (A, B] with A < B")
    return a_, b_


@lru_cache(maxsize=None)
def c_limits(ctype: str) -> tuple[int, int]:
    """(smallest, largest) value of the C integer type `ctype`, from cffi."""
    bits = 8 * ffi.sizeof(ctype)
    signed = int(ffi.cast(ctype, -1)) < 0
    return (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def c_int(ctype: str, low: Optional[int] = None, high: Optional[int] = None) -> Callable[[str], int]:
    """An argument type: an integer that fits the C type `ctype` (and is at
    least `low`, at most `high` when given)."""
    def parse(text: str) -> int:
        v = _int(text)
        lo, hi = c_limits(ctype)
        lo = lo if low is None else max(lo, low)
        hi = hi if high is None else min(hi, high)
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{v} is out of range: need {lo} <= N <= {hi}")
        return v
    parse.__name__ = f"c_int({ctype})"
    return parse


def uint32(bad: str, out_of_range: str) -> Callable[[str], int]:
    """An argument type: a 32-bit unsigned value, decimal or 0x...  `bad`
    and `out_of_range` finish the error lines ("'x' {bad}", "5e9 {out_of_range}")."""
    def parse(text: str) -> int:
        try:
            v = int(text, 0)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} {bad}") from None
        if not 0 <= v <= 0xFFFFFFFF:
            raise argparse.ArgumentTypeError(f"{text} {out_of_range}")
        return v
    return parse


def positive_int(text: str) -> int:
    """1 .. the largest int64_t (the C kernel's counts)."""
    v = _int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 (got {v})")
    return c_int("int64_t", 1)(text)


def nonnegative_int(text: str) -> int:
    return c_int("int64_t", 0)(text)


def integer(text: str) -> int:
    """An int64_t, negative allowed (so that the library can name the problem)."""
    return c_int("int64_t")(text)


def _float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return v


def positive_float(text: str) -> float:
    v = _float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be positive (got {text})")
    return v


def nonnegative_float(text: str) -> float:
    v = _float(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must not be negative (got {text})")
    return v


def round_ms(text: str) -> float:
    """A round length in milliseconds: positive, and at most what the
    firmware's logger keeps (tp_logger_init's round_ms, a uint16_t)."""
    v = positive_float(text)
    ctype = ffi.typeof(lib.tp_logger_init).args[3].cname
    hi = c_limits(ctype)[1]
    if not 1 <= v <= hi:
        raise argparse.ArgumentTypeError(f"{text} ms is out of range: need 1 <= MS <= {hi}")
    return v


def probability(text: str) -> float:
    v = _float(text)
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"must be a probability in [0, 1] (got {text})")
    return v


def burst(text: str) -> tuple[float, float, float]:
    """'ENTER:LEAVE:LOSS' -> three probabilities"""
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"{text!r} is not ENTER:LEAVE:LOSS (three probabilities)")
    return tuple(probability(x) for x in parts)  # type: ignore[return-value]


def faults(text: str) -> tuple[float, float, int]:
    """'BUMP:LOSE[:ROUNDS]' -> two probabilities and the rounds a lost
    corner stays silent (default 3)"""
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f"{text!r} is not BUMP:LOSE or BUMP:LOSE:ROUNDS")
    rounds = 3
    if len(parts) == 3:
        try:
            rounds = int(parts[2])
        except ValueError:
            raise argparse.ArgumentTypeError(f"{parts[2]!r} is not a whole number of rounds") from None
        if not 1 <= rounds <= 255:
            raise argparse.ArgumentTypeError(f"a lost corner stays silent 1..255 rounds (got {rounds})")
    return probability(parts[0]), probability(parts[1]), rounds


def add_event(text: str) -> tuple[int, int]:
    """'ROUND:COUNT' -> (round, count)"""
    r, sep, c = text.partition(":")
    try:
        if not sep:
            raise ValueError
        r_, c_ = int(r), int(c)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not ROUND:COUNT (two integers)") from None
    if r_ < 0 or c_ < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: need ROUND >= 0 and COUNT >= 1")
    return nonnegative_int(str(r_)), c_int("int32_t", 1)(str(c_))


def kill_event(text: str) -> tuple[int, str, int]:
    """'ROUND:robot=ID' or 'ROUND:patroller=ID' -> (round, what, id)"""
    r, sep, rest = text.partition(":")
    what, eq, ident = rest.partition("=")
    try:
        if not sep or not eq or what not in ("robot", "patroller"):
            raise ValueError
        r_, i_ = int(r), int(ident)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not ROUND:robot=ID or ROUND:patroller=ID") from None
    if r_ < 0 or i_ < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: ROUND and ID must not be negative")
    return nonnegative_int(str(r_)), what, c_int("int32_t", 0)(str(i_))



def seed(text: str) -> int:
    """A seed: the C's uint64_t (tp_kernel_init, tp_world_init_robot),
    0 .. 2^64 - 1."""
    return c_int(ffi.typeof(lib.tp_kernel_init).args[-1].cname)(text)


def scheduler(text: str):
    """Where tasks run (--scheduler): tripatrol.engine's Scheduler."""
    try:
        return parse_scheduler(text)
    except TripatrolError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
