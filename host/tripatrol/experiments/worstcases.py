"""Worst cases (graph level, the C kernel through tripatrol.env).

- growth on the chain of 4-cycles ``chain4:K`` per policy: one robot from
  the start hint, cover time C and the maximum refresh time over
  (C, C + 8 n d], with the better of a power and an exponential law;
- the worst-case search per policy (``tripatrol worstcase``) with a fixed
  number of scored instances, so the result does not depend on the machine;
  the worst instance is saved beside the report and can be re-run.

Both are graph-level by nature (they need thousands of instances), so they
use the kernel, whose trajectories the emulator reproduces.
"""
from __future__ import annotations

import os

from ..env import save_env
from ..worstcase.growth import fit_growth, measure_growth
from ..worstcase.search import result_env, search
from .plan import WORST_POLICIES, Plan

SEARCH_BUDGET_S = 3600.0  # far above what max_evals needs: the evaluation count binds


#: LFV-v's refresh after the cover grows with the window (docs/ENVIRONMENTS.md):
#: its growth is also measured with this much longer window (x n d)
LONG_WINDOW = 64


def growth_task(policy: str, ks: tuple, window_factor: float | None = None) -> dict:
    return measure_growth("chain4", policy, list(ks), window_factor=window_factor).to_dict()


def search_task(policy: str, triangles: int, evals: int, seed: int, objective: str):
    return search(policy, triangles, budget=SEARCH_BUDGET_S, seed=seed, objective=objective,
                  max_evals=evals)


def analyse(plan: Plan, growth: dict, searches: dict, outdir: str, long_growth: dict | None = None) -> dict:


    out = {"growth": {}, "search": {}, "ks": list(plan.growth_ks),
           "search_params": {"triangles": plan.search_triangles, "max_evals": plan.search_evals,
                             "objective": plan.search_objective, "seed": plan.seed}}
    for p in WORST_POLICIES:
        g = growth[p]
        rows = g["rows"]
        ratio = [r["max_refresh"] / (r["n"] * max(r["d"], 1)) for r in rows]
        out["growth"][p] = {"rows": rows, "fits": g["fits"],
                            "max_per_nd": max(ratio), "max_per_2nd": max(ratio) / 2,
                            "per_nd_trend": _trend([r["n"] for r in rows], ratio)}
    if long_growth:
        out["growth_long_window"] = {"factor": LONG_WINDOW, "policy": "lfv-v", "rows": long_growth["rows"],
                                     "fits": long_growth["fits"]}
    for p in WORST_POLICIES:
        res = searches[p]
        env = result_env(res)
        path = os.path.join(outdir, f"worstcase-{p}.json")
        save_env(env, path)
        w = env.extra["worstcase"]
        by_n = res.searched["best_by_n"]
        ns = sorted(int(k) for k in by_n)
        ys = [by_n[str(k)]["max_refresh"] for k in ns]
        power, expo, better = fit_growth(ns, ys)
        per_2nd = [by_n[str(k)]["max_refresh"] / (2 * k * max(by_n[str(k)]["d"], 1)) for k in ns]
        out["search"][p] = {
            "file": os.path.basename(path), "n": w["n"], "d": w["dual_diameter"], "max_refresh": w["max_refresh"],
            "cover_time": w["cover_time"], "per_n": w["per_n"], "per_nd": w["per_nd"],
            "per_2nd": w["max_refresh"] / w["vaw_bound_2nd"], "starts": w["starts"], "steps": w["steps"],
            "window": w["window"], "evaluations": w["evaluations"], "origin": w["origin"],
            "complete_up_to": res.searched["exhaustive"]["complete_up_to"],
            "best_by_n": {k: by_n[str(k)] for k in ns}, "max_per_2nd": max(per_2nd) if per_2nd else None,
            "max_per_nd": 2 * max(per_2nd) if per_2nd else None,
            "fit_by_n": None if better is None else {
                "best": better.law, "formula": better.formula("n"), "power": power.to_dict(),
                "exponential": expo.to_dict()}}
    return out


def _trend(ns, ys) -> float | None:
    """Exponent b of ys ~ ns^b (log-log slope): > 0 means growing with n."""
    import numpy as np
    ns, ys = np.asarray(ns, float), np.asarray(ys, float)
    ok = ys > 0
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(ns[ok]), np.log(ys[ok]), 1)[0])
