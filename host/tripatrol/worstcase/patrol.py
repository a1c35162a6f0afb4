"""Patrol measurements on environments: cover time and the maximum
refresh time after the first cover, both through the kernel's run_graph
(so that ``tripatrol sim`` reproduces every number exactly)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import TripatrolError
from ..graph import Graph
from ..sim import run_graph

#: a cover that takes longer than this many steps is reported as not found
COVER_LIMIT = 1 << 26


def cover_time(graph: Graph, policy: str, starts: Sequence[int], limit: int = COVER_LIMIT,
               seed: int = 0, first_try: int | None = None) -> int | None:
    """The first t at which every vertex has been visited (the starts count
    at t = 0), or None if that takes more than `limit` steps."""
    n = graph.n
    seen = np.zeros(n, dtype=bool)
    seen[list(starts)] = True
    if seen.all():
        return 0
    steps = max(int(first_try or 16 * n), 64)
    while True:
        steps = min(steps, limit)
        seen[:] = False
        found = [None]

        def watch(t0, rows, seen=seen, found=found):
            if found[0] is not None:
                return
            flat = rows.ravel()
            fresh = ~seen[flat]
            if not fresh.any():
                return
            idx = np.flatnonzero(fresh)
            uniq, first = np.unique(flat[idx], return_index=True)
            new_v = uniq[~seen[uniq]]
            first_pos = idx[first][~seen[uniq]]
            seen[new_v] = True
            if seen.all():
                last = int(first_pos.max()) // rows.shape[1]
                found[0] = t0 + last

        run_graph(graph, policy, starts=list(starts), steps=steps, seed=seed, on_positions=watch)
        if found[0] is not None:
            return int(found[0])
        if steps >= limit:
            return None
        steps *= 4


@dataclass
class Score:
    policy: str
    starts: list[int]
    cover: int
    steps: int
    window: tuple[int, int]
    max_refresh: int
    mean_refresh: float | None

    def to_dict(self) -> dict:
        return {"policy": self.policy, "starts": self.starts, "cover_time": self.cover,
                "steps": self.steps, "window": list(self.window), "max_refresh": self.max_refresh}


def refresh_after_cover(graph: Graph, policy: str, starts: Sequence[int], window_len: int,
                        seed: int = 0, limit: int = COVER_LIMIT) -> Score:
    """Run to the first cover C, then measure over (C, C + window_len]."""
    starts = [int(s) for s in starts]
    c = cover_time(graph, policy, starts, limit=limit, seed=seed)
    if c is None:
        raise TripatrolError(f"{policy} did not cover the {graph.n} vertices within {limit:,} steps")
    steps = c + int(window_len)
    res = run_graph(graph, policy, starts=starts, steps=steps, window=(c, steps), seed=seed)
    return Score(policy=policy, starts=starts, cover=c, steps=steps, window=(c, steps),
                 max_refresh=res.max_refresh, mean_refresh=res.mean_refresh)


def default_window(n: int, d: int) -> int:
    """Window length after the cover: 8 n d steps (at least 64), long
    enough to see gaps of 2 n d, the Vertex-Ant-Walk bound, four times."""
    return max(64, 8 * n * max(d, 1))
