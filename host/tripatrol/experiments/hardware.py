"""The robot experiment, calibrated: hardware16, one patroller, two more after 22 minutes.

The paper's robots are r-ones (500 ms rounds) and the paper gives no
patroller speed, so the time a move takes is the one free parameter.  Every
move time of plan.hw_move_grid (rounds of motion per move; the emulator adds
its own handshake rounds, which every run measures) is run; the value whose
mean over seeds comes closest to the paper's figure plan.HW_FIT is the fit,
and the other three figures are predicted with it.  The paper gives the
first phase (22 minutes) and averages "in the last 10 minutes of
patrolling"; we run the second phase for 22 minutes too and average the worst
idleness over the last 10 minutes of each phase.  The fit and the predictions
are made under "robot-like" conditions (5% of messages lost, rounds not in
step, as on the r-one; several seeds); the "ideal" condition (lossless,
rounds in step, one run per move time) shows what those conditions change.
"""
from __future__ import annotations

from .plan import HARDWARE_POLICIES, HW_FIGURES, HW_FIT, PAPER, ROUND_S, Plan, move_distance
from .runs import RunOutcome, RunSpec
from .stats import spread, summary

ENV = "hardware16"
START = 0
CONDITIONS = ("ideal", "robot-like")
#: the condition the fit and the predictions are made in
FIT_CONDITION = "robot-like"


def seeds(plan: Plan, cond: str) -> int:
    return 1 if cond == "ideal" else plan.hw_seeds


def figure(p: str, phase: int) -> str:
    """A figure's key in the results: policy/patrollers, e.g. "lfv-e/1"."""
    return f"{p}/{1 if phase == 1 else 3}"


def specs(plan: Plan, env) -> list[RunSpec]:
    T = plan.hw_phase_rounds
    out = []
    for cond in CONDITIONS:
        for m in plan.hw_move_grid:
            for p in HARDWARE_POLICIES:
                for k in range(seeds(plan, cond)):
                    out.append(RunSpec(env=ENV, policy=p, rounds=2 * T, starts=(START,), additions=((T, 2),),
                                       move_rounds=m, seed=plan.seed + k, sample_every=plan.hw_sample,
                                       loss=plan.hw_loss if cond == "robot-like" else 0.0,
                                       async_rounds=cond == "robot-like", trace=True,
                                       tag=("hardware", cond, p, k, m)))
    return out


def measure(o: RunOutcome, T: int, tail: int) -> dict:
    """One run's averages over the last `tail` rounds of each phase, and the
    rounds per move measured there."""
    row = {}
    for ph, b in ((1, T), (2, 2 * T)):
        row[f"phase{ph}"] = summary(o.idleness_in(b - tail, b))["mean"]
        row[f"rpm{ph}"] = o.rounds_per_move(b - tail, b)
    return row


def fit(means: dict, target: float) -> dict:
    """The move time whose mean is closest to `target` (the smaller one on a
    tie).  `means`: move rounds -> mean figure.  Also: a continuous estimate
    by linear interpolation between the chosen value and the grid neighbour
    on the other side of the target (None when no neighbour brackets it), and
    whether the target lies outside every mean of the grid (the grid is too
    short: the fit is its end)."""
    grid = sorted(int(m) for m in means if means[m] is not None)
    if not grid:
        return {"move_rounds": None, "mean": None, "error": None, "interpolated": None, "at_edge": None}
    m = min(grid, key=lambda x: (abs(means[x] - target), x))
    y = means[m]
    i = grid.index(m)
    interp = float(m) if y == target else None
    for j in (i - 1, i + 1):
        if interp is None and 0 <= j < len(grid):
            yj = means[grid[j]]
            if yj != y and min(y, yj) <= target <= max(y, yj):
                interp = m + (target - y) / (yj - y) * (grid[j] - m)
    values = [means[x] for x in grid]
    beyond = not min(values) <= target <= max(values)
    return {"move_rounds": m, "mean": y, "error": y / target - 1, "interpolated": interp, "at_edge": bool(beyond)}


def curve(curves: dict, p: str, phase: int, stat: str = "mean") -> dict:
    """move rounds (int) -> the figure's `stat` over seeds, from analyse's curves."""
    return {int(m): v[f"phase{phase}"][stat] for m, v in curves[p].items()}


def analyse(plan: Plan, runs: dict, env) -> dict:
    T, tail = plan.hw_phase_rounds, plan.hw_tail_rounds
    grid = [int(m) for m in plan.hw_move_grid]
    dist = move_distance(env)
    curves = {}
    for cond in CONDITIONS:
        curves[cond] = {}
        for p in HARDWARE_POLICIES:
            curves[cond][p] = {}
            for m in grid:
                rows = [measure(runs[("hardware", cond, p, k, m)], T, tail) for k in range(seeds(plan, cond))]
                curves[cond][p][str(m)] = {x: spread([r[x] for r in rows]) for x in ("phase1", "phase2", "rpm1",
                                                                                      "rpm2")}
    rl = curves[FIT_CONDITION]
    fp, fph = HW_FIT
    target = PAPER["hardware"][fp][fph - 1]
    best = fit(curve(rl, fp, fph), target)
    m = best["move_rounds"]
    rpm = rl[fp][str(m)][f"rpm{fph}"]["mean"]
    best.update(figure=figure(fp, fph), policy=fp, phase=fph, paper=target, condition=FIT_CONDITION,
                speed_m_s=dist / (m * ROUND_S),
                speed_interpolated_m_s=dist / (best["interpolated"] * ROUND_S) if best["interpolated"] else None,
                rounds_per_move=rpm, speed_with_protocol_m_s=dist / (rpm * ROUND_S) if rpm else None)
    predictions, alone = {}, {}
    for p, ph in HW_FIGURES:
        key = figure(p, ph)
        paper = PAPER["hardware"][p][ph - 1]
        s = rl[p][str(m)]
        predictions[key] = dict(s[f"phase{ph}"], policy=p, phase=ph, paper=paper, fit=(p, ph) == HW_FIT,
                                rounds_per_move=s[f"rpm{ph}"]["mean"],
                                ideal=curves["ideal"][p][str(m)][f"phase{ph}"]["mean"])
        alone[key] = fit(curve(rl, p, ph), paper)
    speedup = {}
    for p in HARDWARE_POLICIES:
        a, b = predictions[figure(p, 1)]["mean"], predictions[figure(p, 2)]["mean"]
        pp1, pp2 = PAPER["hardware"][p]
        speedup[p] = {"predicted": a / b if a and b else None, "paper": pp1 / pp2}
    series = {}
    for p in HARDWARE_POLICIES:
        o = runs[("hardware", FIT_CONDITION, p, 0, m)]
        series[p] = o.idleness.tolist() if o.idleness is not None else None
    return {"env": ENV, "n": env.n, "mapping_robots": env.robots, "distance_m": dist, "round_s": ROUND_S,
            "phase_rounds": T, "tail_rounds": tail, "start": START, "loss": plan.hw_loss,
            "seeds": {c: seeds(plan, c) for c in CONDITIONS}, "grid": grid, "fit": best,
            "predictions": predictions, "speedup": speedup, "alone": alone, "curves": curves,
            "series": series, "sample_every": plan.hw_sample}
