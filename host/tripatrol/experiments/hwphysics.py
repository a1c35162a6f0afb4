"""The robot experiment predicted from physics: hardware16 on the floor.

The calibrated experiment (hardware.py) fits one move time.  Here the
patrollers drive (run_emulated(physics=...): the navigation over r-one
bodies, IR from the geometry), so a move takes as long as its geometry and
the protocol make it, and the one free parameter is the one the paper
leaves unknown: the patrollers' cruise speed.  It is fitted on the same
figure (plan.HW_FIT) from the grid plan.hw_cruise_grid, under the same
robot-like condition (5 % loss, rounds not in step, plan.hw_seeds seeds),
and the other three figures are predicted with it.

The paper does not give its 16-robot layout.  So the fitted speed is also
run on plan.hw_layouts sampled layouts (env hw16:SEED: 16 robots in rows
of a triangular lattice or a square grid, 0.4-0.6 m apart, jittered, every
angle at least 20 degrees), plan.hw_layout_seeds seeds each: the spread of
the four figures over layouts, and whether the paper's figures fall inside
it.  And each figure is split into what the policy makes of the layout
(the worst idleness in moves) and what a move costs (rounds a move): the
paper's figure over ours in moves is the move time the paper's robots
would have needed for it.  If one physical speed explained all four, those
four move times would agree.
"""
from __future__ import annotations

import numpy as np

from . import hardware
from .plan import HARDWARE_POLICIES, HW_FIGURES, HW_FIT, PAPER, Plan
from .runs import RunSpec, load_env
from .stats import spread

ENV = hardware.ENV
START = hardware.START
#: the goal: every held-out figure within this of the paper's
TOLERANCE = 0.15


def _spec(plan: Plan, env: str, policy: str, cruise: int, k: int, tag: tuple) -> RunSpec:
    T = plan.hw_phase_rounds
    return RunSpec(env=env, policy=policy, rounds=2 * T, starts=(START,), additions=((T, 2),),
                   cruise_mms=int(cruise), seed=plan.seed + k, sample_every=plan.hw_sample,
                   loss=plan.hw_loss, async_rounds=True, trace=True, tag=tag)


def fit_specs(plan: Plan) -> list[RunSpec]:
    """hardware16 at every cruise speed of the grid (the first batch)."""
    return [_spec(plan, ENV, p, c, k, ("hwphys", p, k, int(c)))
            for c in plan.hw_cruise_grid for p in HARDWARE_POLICIES for k in range(plan.hw_seeds)]


def layout_specs(plan: Plan, cruise: int) -> list[RunSpec]:
    """The sampled layouts at the fitted speed (the second batch)."""
    return [_spec(plan, f"hw16:{j}", p, cruise, k, ("hwlayout", p, k, j))
            for j in range(1, plan.hw_layouts + 1) for p in HARDWARE_POLICIES for k in range(plan.hw_layout_seeds)]


def _figures(plan: Plan, outcomes) -> dict:
    """figure key -> {"value": spread over the outcomes, "rpm": rounds a move}."""
    T, tail = plan.hw_phase_rounds, plan.hw_tail_rounds
    rows = {p: [hardware.measure(o, T, tail) for o in outcomes[p]] for p in HARDWARE_POLICIES}
    out = {}
    for p, ph in HW_FIGURES:
        key = hardware.figure(p, ph)
        vals = [r[f"phase{ph}"] for r in rows[p]]
        rpm = [r[f"rpm{ph}"] for r in rows[p]]
        out[key] = {"value": spread(vals), "rpm": spread(rpm), "policy": p, "phase": ph,
                    "paper": PAPER["hardware"][p][ph - 1]}
    return out


def fit(plan: Plan, runs: dict) -> dict:
    """The curves over the speed grid and the fitted speed (the grid value
    whose mean fits HW_FIT best, with the interpolated value beside it)."""
    grid = [int(c) for c in plan.hw_cruise_grid]
    curves = {}
    for c in grid:
        outs = {p: [runs[("hwphys", p, k, c)] for k in range(plan.hw_seeds)] for p in HARDWARE_POLICIES}
        curves[c] = _figures(plan, outs)
    fp, fph = HW_FIT
    key = hardware.figure(fp, fph)
    target = PAPER["hardware"][fp][fph - 1]
    # hardware.fit picks the grid value whose mean is closest (its argument
    # is a grid of "move rounds"; here the grid is of speeds)
    best = hardware.fit({c: curves[c][key]["value"]["mean"] for c in grid}, target)
    best = {"cruise_mms": best["move_rounds"], "mean": best["mean"], "error": best["error"],
            "interpolated_mms": best["interpolated"], "at_edge": best["at_edge"], "figure": key,
            "paper": target}
    return {"grid": grid, "curves": curves, "fit": best}


def analyse(plan: Plan, runs: dict, layout_runs: dict) -> dict:
    f = fit(plan, runs)
    c = f["fit"]["cruise_mms"]
    pred = f["curves"][c]
    predictions = {}
    for key, v in pred.items():
        mean = v["value"]["mean"]
        predictions[key] = dict(v, error=mean / v["paper"] - 1 if mean else None,
                                within=abs(mean / v["paper"] - 1) <= TOLERANCE if mean else False,
                                fit=(v["policy"], v["phase"]) == HW_FIT)
    held_out = [k for k, v in predictions.items() if not v["fit"]]
    # the layouts: each layout's mean over its seeds
    lay = {}
    for j in range(1, plan.hw_layouts + 1):
        outs = {p: [layout_runs[("hwlayout", p, k, j)] for k in range(plan.hw_layout_seeds)]
                for p in HARDWARE_POLICIES}
        lay[j] = _figures(plan, outs)
    layouts = {}
    for key in predictions:
        vals = np.array([lay[j][key]["value"]["mean"] for j in lay], dtype=float)
        paper = predictions[key]["paper"]
        layouts[key] = {"values": vals.tolist(), "mean": float(vals.mean()), "sd": float(vals.std(ddof=1))
                        if len(vals) > 1 else 0.0, "min": float(vals.min()), "max": float(vals.max()),
                        "p5": float(np.percentile(vals, 5)), "p95": float(np.percentile(vals, 95)),
                        "paper": paper, "paper_inside": bool(vals.min() <= paper <= vals.max()),
                        "paper_share_below": float((vals < paper).mean())}
    # how much of the residual the layout can explain: the default layout's
    # error against the spread the layouts give
    for key, v in layouts.items():
        d = predictions[key]["value"]["mean"]
        v["residual"] = predictions[key]["paper"] - d
        v["residual_in_sd"] = v["residual"] / v["sd"] if v["sd"] else None
    # the move time each paper figure implies: its value over ours in moves
    implied = {}
    for key, v in predictions.items():
        rpm = v["rpm"]["mean"]
        moves = v["value"]["mean"] / rpm if rpm else None
        implied[key] = {"idleness_moves": moves, "rounds_per_move": rpm,
                        "paper_rounds_per_move": v["paper"] / moves if moves else None}
    rpms = [v["paper_rounds_per_move"] for v in implied.values() if v["paper_rounds_per_move"]]
    verdict = {"held_out": held_out, "all_within": all(predictions[k]["within"] for k in held_out),
               "tolerance": TOLERANCE,
               "implied_rpm_range": [min(rpms), max(rpms)] if rpms else None,
               "layouts_cover": [k for k, v in layouts.items() if v["paper_inside"]],
               "layouts_miss": [k for k, v in layouts.items() if not v["paper_inside"]]}
    layout_facts = []
    for j in range(1, plan.hw_layouts + 1):
        e = load_env(f"hw16:{j}")
        fam = e.extra.get("family", {})
        layout_facts.append({"name": e.name, "triangles": e.n, "rows": fam.get("rows"),
                             "spacing_m": fam.get("spacing_m")})
    return {"env": ENV, "fit": f["fit"], "grid": f["grid"], "curves": f["curves"], "predictions": predictions,
            "layouts": layouts, "layout_facts": layout_facts, "implied": implied, "verdict": verdict,
            "seeds": plan.hw_seeds, "layout_seeds": plan.hw_layout_seeds, "loss": plan.hw_loss}
