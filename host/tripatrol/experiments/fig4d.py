"""Figure 4d: the average maximum refresh time against the number of patrollers.

paper193, r = 1..15, six policies, several start placements (placement 0
spreads the patrollers over the triangle ids like the kernel's
spread_starts; the others draw r distinct triangles from the seed).  The
figure of a run is the time average of its worst idleness over the settled
half of the run; its spread over placements is reported.  Baselines: the
paper's n / r hyperbola, the best single-robot figure (dotted) and the
offline tour split among r robots (yardstick.py), both at the single
patroller's measured rounds per move.
"""
from __future__ import annotations

import numpy as np

from ..sim import run_graph, spread_starts
from .plan import FIG4D_POLICIES, PAPER193_MOVE_ROUNDS, Plan
from .runs import RunSpec, starts_of
from .stats import settled, speedup_fit, spread, summary
from .yardstick import split_max_refresh

ENV = "paper193"


def placement(plan: Plan, n: int, r: int, k: int) -> tuple:
    if k == 0:
        return ()
    rng = np.random.default_rng([plan.seed, r, k])
    return tuple(int(x) for x in rng.choice(n, size=r, replace=False))


def specs(plan: Plan, n: int) -> list[RunSpec]:
    out = []
    for p in FIG4D_POLICIES:
        for r in plan.fig4d_robots:
            for k in range(plan.fig4d_seeds):
                out.append(RunSpec(env=ENV, policy=p, rounds=plan.fig4d_rounds, starts=placement(plan, n, r, k),
                                   robots=r, move_rounds=PAPER193_MOVE_ROUNDS, seed=plan.seed + k,
                                   window=settled(0, plan.fig4d_rounds), sample_every=plan.fig4d_sample,
                                   trace=True, tag=("fig4d", p, r, k)))
    return out


def analyse(plan: Plan, runs: dict, env, tour: dict | None) -> dict:
    n = env.n
    a, b = settled(0, plan.fig4d_rounds)
    table = {}
    for p in FIG4D_POLICIES:
        table[p] = {}
        for r in plan.fig4d_robots:
            per = []
            for k in range(plan.fig4d_seeds):
                o = runs[("fig4d", p, r, k)]
                s = summary(o.idleness_in(a, b))
                per.append({"avg": s["mean"], "std_time": s["std"], "max_refresh": o.max_refresh,
                            "mean_refresh": o.mean_refresh, "rounds_per_move": o.rounds_per_move(a, b),
                            "cover_round": o.cover_round(starts_of(o.spec, n)),
                            "placement": k, "backend": o.backend})
            uncovered = sum(1 for x in per if x["cover_round"] is None or x["cover_round"] > a)
            table[p][str(r)] = {"runs": per, "avg": spread([x["avg"] for x in per]), "uncovered": uncovered,
                           "max_refresh": spread([x["max_refresh"] for x in per]),
                           "rounds_per_move": spread([x["rounds_per_move"] for x in per])}
    ones = [table[p]["1"]["rounds_per_move"]["mean"] for p in FIG4D_POLICIES if "1" in table[p]]
    c1 = min(ones) if ones else float(PAPER193_MOVE_ROUNDS)
    fits = {p: speedup_fit(list(plan.fig4d_robots), [table[p][str(r)]["avg"]["mean"] for r in plan.fig4d_robots])
            for p in FIG4D_POLICIES}
    best1 = None
    if 1 in plan.fig4d_robots:
        best1 = min(((table[p]["1"]["avg"]["mean"], p) for p in FIG4D_POLICIES))
    tour_split = {str(r): split_max_refresh(tour["walk"], n, r) for r in plan.fig4d_robots} if tour else {}
    return {"env": ENV, "n": n, "rounds": plan.fig4d_rounds, "kernel": kernel_reference(plan, env, c1),
            "window": [a, b], "robots": list(plan.fig4d_robots),
            "placements": plan.fig4d_seeds, "table": table, "rounds_per_move_1": c1, "fits": fits,
            "best_single": None if best1 is None else {"avg": best1[0], "policy": best1[1]},
            "tour_split_moves": tour_split}


def kernel_reference(plan: Plan, env, c1: float) -> dict:
    """Graph-level reference (not the emulator): the C kernel from the same
    placements for the same number of moves (rounds / c1), averaged over the
    same settled half, in rounds (moves x c1).  In the kernel the patrollers
    act one after another on fresh counters; in the swarm they act in
    parallel on what the owners last heard."""
    steps = max(2, int(plan.fig4d_rounds / c1))
    k = max(1, int(round(plan.fig4d_sample / c1)))
    table = {}
    for p in FIG4D_POLICIES:
        table[p] = {}
        for r in plan.fig4d_robots:
            vals = []
            for j in range(plan.fig4d_seeds):
                st = list(placement(plan, env.n, r, j)) or spread_starts(env.n, r)
                res = run_graph(env.graph, p, starts=st, steps=steps, seed=plan.seed + j, sample_every=k)
                t = k * np.arange(1, len(res.idleness) + 1)
                vals.append(float(res.idleness[t > steps // 2].mean()) * c1)
            table[p][str(r)] = spread(vals)
    fits = {p: speedup_fit(list(plan.fig4d_robots), [table[p][str(r)]["mean"] for r in plan.fig4d_robots])
            for p in FIG4D_POLICIES}
    return {"steps": steps, "sample_every": k, "rounds_per_move": c1, "table": table, "fits": fits}

