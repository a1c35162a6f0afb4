"""Growth laws: how a policy's refresh and cover times grow along a family.

``measure_growth(family, policy, ks)`` builds each member (``chain4:K``,
...), runs the policy from the member's start hint (or vertex 0) to the
first cover C and on over (C, C + W], W = 8 n d by default, and fits both a
power law y = a K^b and an exponential y = a c^K by least squares on log y;
the better fit (smaller squared error in log y) is the reported law.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..env.families import FAMILIES
from ..errors import TripatrolError
from ..policies import policy_id
from ..sim import spread_starts
from .patrol import default_window, refresh_after_cover

#: the largest K measured: a member's window is 8 n d steps, which grows
#: as K^2 (strip:10000 is 3 * 10^9 steps, minutes; K = 10^5 would be hours)
MAX_K = 10_000
#: the most K values of one measurement
MAX_KS = 100


def _check_ks(ks: list[int], text: str) -> list[int]:
    if len(ks) > MAX_KS:
        raise TripatrolError(f"--k {text}: {len(ks):,} values; at most {MAX_KS} "
                             "(use A..B:x2 for a doubling range)")
    if ks and max(ks) > MAX_K:
        raise TripatrolError(f"--k {text}: K <= {MAX_K:,} (each K runs 8 n d steps, "
                             f"about K^2; got {max(ks):,})")
    return ks


def parse_ks(text: str) -> list[int]:
    """'1..8' -> 1..8; '2,4,8,16' -> those; '1..64:x2' -> 1,2,4,...,64."""
    text = str(text).strip()
    m = re.fullmatch(r"(\d+)\.\.(\d+)(?::x(\d+))?", text)
    if m:
        a, b = int(m.group(1)), int(m.group(2))
        if a < 1 or b < a:
            raise TripatrolError(f"--k {text}: need 1 <= A <= B in A..B")
        if b > MAX_K:
            _check_ks([b], text)
        if m.group(3):
            f = int(m.group(3))
            if f < 2:
                raise TripatrolError(f"--k {text}: the factor after :x must be at least 2")
            out, k = [], a
            while k <= b:
                out.append(k)
                k *= f
            return _check_ks(out, text)
        if b - a + 1 > MAX_KS:
            _check_ks(range(a, b + 1), text)
        return list(range(a, b + 1))
    try:
        ks = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise TripatrolError(f"--k {text!r}: expected A..B, A..B:xF or a list like 1,2,4") from None
    if not ks or min(ks) < 1:
        raise TripatrolError(f"--k {text!r}: values must be at least 1")
    return _check_ks(sorted(set(ks)), text)


@dataclass
class Fit:
    law: str  # "power" or "exponential"
    a: float
    b: float  # exponent (power) or base c (exponential)
    sse: float  # squared error of log y

    def formula(self, var: str = "K") -> str:
        if self.law == "power":
            return f"{self.a:.3g} * {var}^{self.b:.3f}"
        return f"{self.a:.3g} * {self.b:.4f}^{var}"

    def __call__(self, k):
        k = np.asarray(k, dtype=np.float64)
        return self.a * k ** self.b if self.law == "power" else self.a * self.b ** k

    def to_dict(self) -> dict:
        return {"law": self.law, "a": self.a, ("b" if self.law == "power" else "c"): self.b,
                "sse_log": self.sse, "formula": self.formula()}


def fit_growth(ks, ys) -> tuple[Fit | None, Fit | None, Fit | None]:
    """(power, exponential, better) fits of y against K (y > 0 only)."""
    ks = np.asarray(ks, dtype=np.float64)
    ys = np.asarray(ys, dtype=np.float64)
    ok = ys > 0
    ks, ys = ks[ok], ys[ok]
    if len(ks) < 2 or len(set(ks.tolist())) < 2:
        return None, None, None
    ly = np.log(ys)
    bp, ap = np.polyfit(np.log(ks), ly, 1)
    power = Fit("power", float(math.exp(ap)), float(bp),
                float(((ap + bp * np.log(ks) - ly) ** 2).sum()))
    be, ae = np.polyfit(ks, ly, 1)
    expo = Fit("exponential", float(math.exp(ae)), float(math.exp(be)),
               float(((ae + be * ks - ly) ** 2).sum()))
    better = power if power.sse <= expo.sse else expo
    return power, expo, better


@dataclass
class GrowthRow:
    k: int
    n: int
    d: int
    cover: int
    max_refresh: int
    window: tuple[int, int]

    def to_dict(self) -> dict:
        return {"k": self.k, "n": self.n, "d": self.d, "cover_time": self.cover,
                "max_refresh": self.max_refresh, "window": list(self.window)}


@dataclass
class Growth:
    family: str
    policy: str
    robots: int
    rows: list[GrowthRow] = field(default_factory=list)
    fits: dict = field(default_factory=dict)  # metric -> (power, expo, better)

    def to_dict(self) -> dict:
        out = {"family": self.family, "policy": self.policy, "robots": self.robots,
               "rows": [r.to_dict() for r in self.rows], "fits": {}}
        for metric, (p, e, best) in self.fits.items():
            out["fits"][metric] = None if best is None else {
                "best": best.law, "power": p.to_dict(), "exponential": e.to_dict()}
        return out


def measure_growth(family: str, policy: str, ks, robots: int = 1,
                   window_factor: float | None = None) -> Growth:
    if family not in FAMILIES:
        raise TripatrolError(f"unknown family {family!r} (choose from {', '.join(FAMILIES)})")
    policy_id(policy)
    builder = FAMILIES[family][0]
    ks = [int(k) for k in ks]
    _check_ks(ks, ",".join(map(str, ks[:3])) + (",..." if len(ks) > 3 else ""))
    out = Growth(family=family, policy=policy, robots=robots)
    for k in ks:
        env = builder(int(k))
        d = env.dual_diameter()
        if robots == 1:
            starts = env.start[:1] if env.start else [0]
        else:
            starts = spread_starts(env.n, robots)
        w = default_window(env.n, d) if window_factor is None else max(64, int(window_factor * env.n * max(d, 1)))
        s = refresh_after_cover(env.graph, policy, starts, w)
        out.rows.append(GrowthRow(k=int(k), n=env.n, d=d, cover=s.cover, max_refresh=s.max_refresh,
                                  window=s.window))
    ks_ = [r.k for r in out.rows]
    out.fits["max_refresh"] = fit_growth(ks_, [r.max_refresh for r in out.rows])
    out.fits["cover_time"] = fit_growth(ks_, [r.cover for r in out.rows])
    return out
