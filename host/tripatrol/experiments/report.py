"""report.md: every section's tables and figures, the claims, and how to re-run.

Every number written here comes from the measurements of the run (the
dict also saved as results.json), except the paper's own figures, which
are always labelled "paper".
"""
from __future__ import annotations

import datetime
import math
import os
import platform
import subprocess
import sys

import tripatrol

from .. import __version__
from ..outputs import write as write_file
from . import claims
from .claims import HW_TOLERANCE, hardware_sensitivity, hw_close, hw_label, hw_ranges_text
from .plan import PAPER, PAPER193_MOVE_ROUNDS


def _git() -> str:
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        head = subprocess.run(["git", "-C", here, "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=5)
        if head.returncode != 0:
            return "not a git checkout"
        dirty = subprocess.run(["git", "-C", here, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5)
        return head.stdout.strip() + (" (with uncommitted changes)" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "git not available"


def source(module) -> str:
    """Where a module's source is, as the repository names it (from the
    root of the checkout the package runs from; from the package's parent
    when it is installed elsewhere): computed from the module, never typed in."""
    package_dir = os.path.dirname(os.path.abspath(tripatrol.__file__))
    base = os.path.dirname(package_dir)
    checkout = os.path.dirname(base)
    if os.path.isdir(os.path.join(checkout, ".git")) or os.path.isfile(os.path.join(checkout, "Makefile")):
        base = checkout
    return os.path.relpath(os.path.abspath(module.__file__), base).replace(os.sep, "/")


def meta(command: str, plan, jobs: int, elapsed: float, backend) -> dict:
    import matplotlib
    import networkx
    import numpy
    return {
        "command": command, "seed": plan.seed, "mode": "quick" if plan.quick else "full",
        "tripatrol": __version__, "git": _git(),
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "platform": platform.platform(), "machine": platform.machine(),
        "cpus": os.cpu_count(), "jobs": jobs,
        "libraries": f"numpy {numpy.__version__}, networkx {networkx.__version__}, "
                     f"matplotlib {matplotlib.__version__}",
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S"),
        "elapsed_s": round(elapsed, 1), "backend": list(backend), "executable": sys.executable,
    }


def f(x, digits: int = 0) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and (math.isnan(x) or math.isinf(x)):
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int) and digits == 0:
        return f"{x:,}"
    return f"{x:,.{digits}f}"


def table(headers, rows) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c).replace("|", "/") for c in r) + " |")
    return "\n".join(out) + "\n"


def write(path: str, M: dict, claims: list, figs: dict) -> None:
    parts = [_head(M), _units(M), _fig4c(M, figs), _fig4d(M, figs), _hardware(M, figs), _hardware_physics(M),
             _worst(M, figs),
             _tour(M, figs), _claims(claims), _files(M, figs)]
    write_file(path, "\n".join(parts).encode("utf-8"))


def _head(M) -> str:
    m = M["meta"]
    s = ["# The seed paper's experiments, re-run by tripatrol\n",
         'Paper: "Local Policies for Efficiently Patrolling a Triangulated Region by a Robot Swarm" '
         "(Maftuleac, Lee, Fekete, Akash, López-Ortiz, McLurkin). Its figures' images are lost; their "
         "captions and the text are what is reproduced here. Numbers marked *paper* are the paper's own; "
         "every other number was computed by the run described below.\n"]
    s.append("Every patrol run below went through the emulator: every mapping robot and patroller is the "
                 "real firmware core (`firmware/core`) stepped round by round by the world model "
                 "(`host/csrc/world.c`). The worst-case section is graph-level (the C kernel) by nature.\n")
    s.append("## How this report was made\n")
    s.append(table(["", ""], [
        ["command", f"`{m['command']}`"], ["mode", m["mode"]], ["seed", m["seed"]],
        ["tripatrol", f"{m['tripatrol']}, commit {m['git']}"], ["python", f"{m['python']} ({m['executable']})"],
        ["platform", f"{m['platform']}, {m['cpus']} CPUs, {m['jobs']} worker process(es)"],
        ["libraries", m["libraries"]], ["patrol backend", ", ".join(m["backend"])],
        ["patrol runs", f"{M['runs']['patrol_runs']} runs, {M['runs']['robot_rounds']:,} robot-rounds "
                        f"(mapping robots + patrollers), {M['runs']['run_seconds']:.1f} s of run time"],
        ["elapsed", f"{m['elapsed_s']} s (all tasks: {M['runs']['wall_seconds_tasks']:.1f} s), finished "
                    f"{m['date_utc']} UTC"],
    ]))
    envs = []
    for key in ("paper193", "hardware16"):
        e = M[key]
        envs.append([f"`{key}`", e["triangles"], e["mapping_robots"], e["dual_edges"], e["dual_diameter"],
                     e.get("holes", "-"), f(e.get("longest_side_m"), 2), f(e.get("min_angle_deg"), 1),
                     " x ".join(f(x, 1) for x in e.get("extent_m", []))])
    s.append("\nEnvironments (`docs/ENVIRONMENTS.md`; units are metres):\n")
    s.append(table(["env", "triangles n", "mapping robots", "dual edges", "dual diameter d", "holes",
                    "longest side", "min angle", "extent"], envs))
    return "\n".join(s)


def _units(M) -> str:
    hw = M["hardware"]
    c4 = M["fig4c"]["rounds_per_move_1"]
    cd = M["fig4d"]["rounds_per_move_1"]
    ft = hw["fit"]
    return "\n".join([
        "## Time, moves and what is measured\n",
        "- **Round**: the robots' step (500 ms on the r-one). All times below are rounds unless marked *moves*.",
        f"- **paper193 (the paper's simulation)**: the paper counts *iterations* (one move of each patroller) "
        f"and has no robot speed. We give a move the shortest motion time, {PAPER193_MOVE_ROUNDS} round, so "
        f"that a move costs the protocol's own decision cycle (locate, ask the owner, hear the reply, move). "
        f"Measured with one patroller: {f(c4, 2)} rounds per move (Fig. 4c run), {f(cd, 2)} (Fig. 4d, r = 1). "
        "Baselines in moves are drawn at that single patroller's rounds per move (written c1 below). Times "
        "stay in rounds (the paper's 10,000 and 20,000 iterations are taken as rounds); the additions of Fig. 4c, "
        "at rounds " + " and ".join(f"{r:,}" for r, _ in M["fig4c"]["additions"]) + ", come after about "
        + " and ".join(f(r / c4) for r, _ in M["fig4c"]["additions"]) + " moves." if c4 else "",
        f"- **hardware16 (the robot experiment)**: adjacent triangles' centroids are {hw['distance_m']:.3f} m "
        f"apart (computed from the geometry). The paper gives no speed, so the time of a move is fitted on one "
        f"of its four figures (section 3): **{ft['move_rounds']} rounds of motion per move**, i.e. a patroller "
        f"driving at {ft['speed_m_s']:.3f} m/s ({hw['round_s']} s rounds); with the protocol's rounds a move "
        f"measured {f(ft['rounds_per_move'], 2)} rounds ({f(ft['speed_with_protocol_m_s'], 3)} m/s on average).",
        "- **Maximum refresh time at round t** (the curves of Fig. 4c/4e): the worst idleness "
        "max over triangles of (t - last visit), sampled every k rounds; its maximum over a stretch is the "
        "spec's maximum refresh time over that stretch (up to the sampling). **Average maximum refresh "
        "time** (Fig. 4d, the robot averages): its time average over the stated stretch.",
        "- **Settled**: the second half of a phase (Fig. 4c) or of the run (Fig. 4d).\n",
    ])


def _fig4c(M, figs) -> str:
    d = M["fig4c"]
    add = ", ".join(f"{c} at round {r:,}" for r, c in d["additions"])
    s = [f"## 1. Figure 4c: maximum refresh time over time ({d['env']})\n",
         f"One patroller from triangle {d['start']}, then {add}, to round {d['rounds']:,}; LRV-v and LFV-e. "
         "*Paper* (caption): \"we put two and six additional robots at 10000 and 20000 iterations\"; the text "
         "says \"two more robots at 10k iterations, and then another 5 at 20k\": we follow the caption. Solid "
         "black: the baseline ceil(n/r) moves x c1 for each phase.\n",
         f"![Fig. 4c]({figs['fig4c']})\n"]
    rows = []
    for p, v in d["policies"].items():
        for ph, b in zip(v["phases"], d["baseline"]):
            rows.append([p.upper(), ph["r"], f"({ph['a']:,}, {ph['b']:,}]", f"({ph['settled'][0]:,}, {ph['b']:,}]",
                         f(ph["mean"], 1), f(ph["std"], 1), f(ph["cv"], 3), f(ph["peak"]),
                         f(ph["rounds_per_move"], 2), f(b["rounds"], 0),
                         f(ph["mean"] / b["rounds"], 2) if ph["mean"] else "-"])
    s.append(table(["policy", "r", "phase", "settled", "mean", "std", "CV", "peak (whole phase)",
                    "rounds/move", "baseline", "mean / baseline"], rows))
    s.append("")
    for p, v in d["policies"].items():
        per = v["period"]
        txt = (f"period {per['moves']} moves ({per['per_n']:.2f} n; {per['distinct']} distinct triangles, a "
               f"triangle up to {per['max_visits']} times per period)") if per["found"] else "no period found"
        s.append(f"- {p.upper()}, one robot: every triangle visited by round {f(v['cover_round'])} "
                 f"({f(v['cover_moves'])} moves); settled walk: {txt}.")
    s.append("\nFig. 4b analogue, the settled single-robot LFV-e walk (dark = recent):\n\n"
             f"![Fig. 4b]({figs['fig4b']})\n")
    return "\n".join(s)


def _fig4d(M, figs) -> str:
    d = M["fig4d"]
    c1, n = d["rounds_per_move_1"], d["n"]
    pols = list(d["table"])
    s = [f"## 2. Figure 4d: average maximum refresh time against r ({d['env']})\n",
         f"r = {', '.join(map(str, d['robots']))}; {d['placements']} start placement(s) per point (placement 0: "
         "spread over the triangle ids; others: r distinct triangles drawn from the seed); "
         f"{d['rounds']:,} rounds per run, averaged over the settled ({d['window'][0]:,}, {d['window'][1]:,}]. "
         "Each cell: mean over placements [min, max], in rounds. *Paper*: \"one to fifteen patrolling robots, 8% "
         "of the number of triangles\"; the black hyperbola n/r; the dotted line the best single robot.\n",
         f"![Fig. 4d]({figs['fig4d']})\n"]
    rows = []
    for r in d["robots"]:
        row = [r, f(n / r * c1, 0), f(d["tour_split_moves"].get(str(r), 0) * c1, 0) if d["tour_split_moves"] else "-"]
        for p in pols:
            a = d["table"][p][str(r)]["avg"]
            mark = " (!)" if d["table"][p][str(r)].get("uncovered") else ""
            row.append(f"{f(a['mean'])} [{f(a['min'])}, {f(a['max'])}]{mark}")
        rows.append(row)
    s.append(table(["r", "n/r x c1", "offline tour split x c1"] + [p.upper() if "-" in p else p for p in pols], rows))
    s.append("\n(!): in at least one placement some triangle was first visited only inside the averaging "
             "window (or never): that figure includes start-up, not only the settled patrol.\n")
    if d.get("best_single"):
        s.append(f"\nBest single robot (dotted line): {d['best_single']['policy']} with "
                 f"{f(d['best_single']['avg'])} rounds = {d['best_single']['avg'] / c1 / n:.2f} n moves.\n")
    rows = []
    for p in pols:
        ft = d["fits"][p]
        rows.append([p, f(ft["beta"], 3), f(ft["r2_loglog"], 4), f(ft["a"], 0), f(ft["b"], 1),
                     f(ft["r2_inverse"], 4), f(ft["a"] / (n * c1), 2) if ft["a"] is not None else "-"])
    s.append("Speedup fits of the mean against r: y = A r^-beta (log-log) and y = a/r + b; a/(n c1) is the "
             "slope in units of the n/r hyperbola.\n")
    s.append(table(["policy", "beta", "R^2 (log-log)", "a", "b", "R^2 (a/r + b)", "a / (n c1)"], rows))
    kr = d.get("kernel")
    if kr:
        s.append(f"\nGraph-level reference (the C kernel, not the swarm): the same placements for "
                 f"{kr['steps']:,} moves (= {d['rounds']:,} rounds / c1), averaged over the second half, in "
                 "rounds (moves x c1); in brackets the swarm's figure divided by the kernel's. The kernel moves "
                 "patrollers one after another on up-to-date counters; in the swarm they act in parallel on "
                 "what the owners have heard.\n")
        rows = []
        for r in d["robots"]:
            row = [r]
            for p in pols:
                k = kr["table"][p][str(r)]["mean"]
                e = d["table"][p][str(r)]["avg"]["mean"]
                row.append(f"{f(k)} ({f(e / k, 2) if k else '-'})")
            rows.append(row)
        s.append(table(["r"] + [p.upper() if "-" in p else p for p in pols], rows))
        s.append("\nKernel speedup exponents beta (log-log): " + ", ".join(
            f"{p} {f(kr['fits'][p]['beta'], 3)} (R^2 {f(kr['fits'][p]['r2_loglog'], 3)})" for p in pols) + ".\n")
    rpm = [[p] + [f(d["table"][p][str(r)]["rounds_per_move"]["mean"], 2) for r in d["robots"]] for p in pols]
    s.append("\nMeasured rounds per move (mean over placements), by r:\n")
    s.append(table(["policy"] + [str(r) for r in d["robots"]], rpm))
    return "\n".join(s)


def _hardware_physics(M) -> str:
    """Section 3b: the robot experiment on the floor (hwphysics.py)."""
    h = M.get("hardware_physics")
    if not h:
        return ""
    ft, preds, lay, imp, v = h["fit"], h["predictions"], h["layouts"], h["implied"], h["verdict"]
    s = ["## 3b. The robot experiment predicted from physics\n",
         "The same experiment with the patrollers driving (`run_emulated(physics=...)`: the navigation "
         "controller over r-one bodies, IR from the geometry, docs/EMULATOR.md \"The floor\"): a move "
         "takes what its geometry and the protocol make it. The one free parameter is the patrollers' "
         f"**cruise speed**, tried at {', '.join(str(c) for c in h['grid'])} mm/s ({h['seeds']} seeds each, "
         f"{h['loss']:.0%} loss, rounds not in step) and **fitted on {hw_label(ft['figure'])} "
         f"({ft['paper']} rounds, *paper*): {ft['cruise_mms']} mm/s** ({f(ft['mean'])} rounds, "
         f"{ft['error']:+.1%})"
         + (f"; the curve crosses the paper's value at {ft['interpolated_mms']:.1f} mm/s"
            if ft["interpolated_mms"] is not None else "")
         + (" **(at the end of the grid: widen plan.hw_cruise_grid)**" if ft["at_edge"] else "") + ".\n"]
    rows = []
    cal = M.get("hardware", {}).get("predictions", {})
    for key, x in preds.items():
        val = x["value"]
        err = "(fit)" if x["fit"] else f"{x['error']:+.0%}" + (" ok" if x["within"] else " out")
        L = lay[key]
        rows.append([hw_label(key), f"{x['paper']}", f"{f(val['mean'])} +- {f(val['std'])} [{f(val['min'])}, "
                     f"{f(val['max'])}]", err, f(cal.get(key, {}).get("mean")),
                     f"{f(L['min'])} .. {f(L['max'])} (mean {f(L['mean'])}, sd {f(L['sd'])})",
                     "yes" if L["paper_inside"] else "no", f(imp[key]["rounds_per_move"], 1),
                     f(imp[key]["paper_rounds_per_move"], 1)])
    s.append(f"Predictions at {ft['cruise_mms']} mm/s on hardware16 (mean +- sd [min, max] over seeds; "
             f"*ok*: within {v['tolerance']:.0%} of the paper's), beside the calibrated move time's (section 3), "
             f"and over {len(h['layout_facts'])} sampled layouts of 16 robots at the same speed "
             f"({h['layout_seeds']} seeds each; rows of a triangular lattice or a square grid, 0.4-0.6 m apart, "
             "jittered: env hw16:SEED). The last two columns split each figure: the rounds a move took on the "
             "floor, and the rounds a move would have had to take for the paper's figure, given the worst "
             "idleness in moves the policy made here.\n")
    s.append(table(["figure", "*paper*", "physics, hardware16", "vs paper", "calibrated (sec. 3)",
                    "over layouts", "paper inside", "rounds/move here", "rounds/move the paper needs"], rows))
    held = v["held_out"]
    rng = v["implied_rpm_range"]
    n_ok = sum(bool(preds[k]["within"]) for k in held)
    verdict = ("\n**Verdict.** " + (
        f"All three held-out figures are within {v['tolerance']:.0%} on the default layout."
        if v["all_within"] else
        f"Not reproduced: {n_ok} of the three held-out figures "
        + (f"({', '.join(hw_label(k) for k in held if preds[k]['within'])}) " if n_ok else "")
        + f"within {v['tolerance']:.0%} on the default layout."))
    if rng is not None and not v["all_within"]:
        r = {k: imp[k]["paper_rounds_per_move"] for k in imp}
        here = {k: imp[k]["rounds_per_move"] for k in imp}

        def ratio(d, a, b):
            return f(d[a] / d[b], 2) if d.get(a) and d.get(b) else "-"
        verdict += (
            f" A single speed cannot do it: the paper's four figures need moves of {f(rng[0], 1)} to "
            f"{f(rng[1], 1)} rounds (last column), where one speed gives one move time per layout and phase "
            "(the column before). What would have to differ is what sets a move's time figure by figure: "
            f"LRV-v's single patroller would need moves {ratio(r, 'lrv-v/1', 'lfv-e/1')} x as long as "
            f"LFV-e's (here {ratio(here, 'lrv-v/1', 'lfv-e/1')} x), and with three patrollers the moves would "
            f"have to take {ratio(r, 'lfv-e/3', 'lfv-e/1')} x (LFV-e) and {ratio(r, 'lrv-v/3', 'lrv-v/1')} x "
            f"(LRV-v) their one-patroller time (here {ratio(here, 'lfv-e/3', 'lfv-e/1')} x and "
            f"{ratio(here, 'lrv-v/3', 'lrv-v/1')} x): a cost per move that depends on the policy and on "
            "crowding (waiting, contacts, retries, the paper's robots' own protocol) which the floor does not "
            "give, not a speed.")
    verdict += (" The layouts explain part of it: the paper's figure falls inside the layouts' range for "
                f"{', '.join(hw_label(k) for k in v['layouts_cover']) or 'no figure'}"
                + (f" and outside it for {', '.join(hw_label(k) for k in v['layouts_miss'])}"
                   if v["layouts_miss"] else "")
                + "; the default layout's residual, in the layouts' standard deviations: "
                + ", ".join(f"{hw_label(k)} {f(x['residual_in_sd'], 1)}" for k, x in lay.items()
                            if x["residual_in_sd"] is not None) + ".\n")
    s.append(verdict)
    return "\n".join(s) + "\n"


def _hardware(M, figs) -> str:
    h = M["hardware"]
    T, tail = h["phase_rounds"], h["tail_rounds"]
    ft, preds = h["fit"], h["predictions"]
    cond = ft["condition"]
    s = ["## 3. The robot experiment (hardware16), calibrated\n",
         f"{h['n']} triangles on {h['mapping_robots']} mapping robots (*paper*: 16 triangulation robots, layout "
         f"not given). One patroller from triangle {h['start']}; two more added at round {T:,} "
         f"({T * h['round_s'] / 60:g} minutes, *paper*: 22; the *paper* puts them in the start triangle and "
         "the one to its left, the emulator spreads added patrollers over the triangles); the second phase also "
         f"lasts {T:,} rounds (the paper does not say). Averages over the last {tail:,} rounds "
         f"({tail * h['round_s'] / 60:g} minutes, *paper*: 10) of each phase. Conditions: *robot-like* "
         f"({h['loss']:.0%} of messages lost, rounds not in step, {h['seeds']['robot-like']} seeds) and *ideal* "
         "(lossless, rounds in step, 1 run).\n",
         "**The one free parameter** is the time a move takes: the paper gives no speed. Every move time of "
         f"{h['grid'][0]}..{h['grid'][-1]} rounds of motion ({len(h['grid'])} values; the emulator takes whole "
         "rounds and adds the protocol's own rounds) was run in both conditions. The move time is **fitted on "
         f"{hw_label(ft['figure'])} ({ft['paper']} rounds, *paper*)**, {cond}: with one patroller no other "
         "patroller's visits interfere, and LFV-e's single walk settles into a fixed closed walk (section 1), "
         "so that figure is a fixed number of moves times the move time, the most direct measure of it. "
         f"Fit: the grid value whose mean over seeds is closest, **{ft['move_rounds']} rounds of motion per "
         f"move** ({f(ft['mean'])} rounds, {ft['error']:+.1%})"
         + (f"; between its grid neighbours the curve crosses the paper's value at {ft['interpolated']:.2f} "
            "(linear interpolation; the runs use the whole value)" if ft["interpolated"] is not None else "")
         + (" **at the end of the grid: the paper's value is outside the curve, widen plan.hw_move_grid**"
            if ft["at_edge"] else "")
         + f". Implied patroller speed: {h['distance_m']:.3f} m / ({ft['move_rounds']} x {h['round_s']} s) = "
         f"**{ft['speed_m_s']:.3f} m/s** while driving; {f(ft['speed_with_protocol_m_s'], 3)} m/s on average "
         f"with the protocol's rounds ({f(ft['rounds_per_move'], 2)} rounds per move measured). The other three "
         "figures are predictions.\n",
         f"![robot experiment]({figs['hardware']})\n"]
    rows = []
    for p in dict.fromkeys(x["policy"] for x in preds.values()):
        a, b = preds[f"{p}/1"], preds[f"{p}/3"]
        pp = PAPER["hardware"][p]

        def cell(x):
            return (f"{f(x['mean'])} +- {f(x['std'])} [{f(x['min'])}, {f(x['max'])}]"
                    + (" (fit)" if x["fit"] else f" ({x['mean'] / x['paper'] - 1:+.0%})" if x["mean"] else ""))
        rows.append([p[:3].upper() + p[3:], cell(a), cell(b), f"{pp[0]} / {pp[1]}", f(h["speedup"][p]["predicted"], 2),
                     f(h["speedup"][p]["paper"], 2), f"{f(a['ideal'])} / {f(b['ideal'])}",
                     f"{f(a['rounds_per_move'], 1)} / {f(b['rounds_per_move'], 1)}"])
    s.append(f"Predictions at {ft['move_rounds']} rounds of motion per move ({cond}; mean +- sd [min, max] over "
             "seeds, and the relative difference from the paper's):\n")
    s.append(table(["policy", "1 robot", "3 robots", "*paper* 1 / 3", "speedup 1->3", "*paper* speedup",
                    "ideal 1 / 3", "rounds/move 1 / 3"], rows))
    sens = hardware_sensitivity(h)
    keys = list(preds)
    s.append(f"\nHow the verdicts move with the move time: each figure at the fitted value +- {sens['k']} rounds "
             f"(mean +- sd over seeds; *ok*: within {HW_TOLERANCE:.0%} of the paper's, the claims' tolerance). "
             "Below it, the move times of the whole grid at which each figure is within it.\n")
    rows = []
    for r in sens["rows"]:
        row = [f"{r['move_rounds']}" + (" (fit)" if r["move_rounds"] == ft["move_rounds"] else ""),
               f(r["speed_m_s"], 3)]
        for k in keys:
            x = r["figures"][k]
            row.append(f"{f(x['mean'])} +- {f(x['std'])} " + ("ok" if x["close"] else "out"))
        rows.append(row)
    s.append(table(["move rounds", "speed m/s"] + [f"{hw_label(k)} (*paper* {preds[k]['paper']})"
                                                   + (" [fit]" if preds[k]["fit"] else "") for k in keys], rows))
    s.append("\nWithin the tolerance at move times: " + "; ".join(
        f"{hw_label(k)} {hw_ranges_text(sens['ranges'][k])}" for k in keys) + ".\n")
    rows = []
    for k in keys:
        a = h["alone"][k]
        rows.append([hw_label(k), preds[k]["paper"], a["move_rounds"], f(a["interpolated"], 2),
                     f(h["distance_m"] / (a["move_rounds"] * h["round_s"]), 3) if a["move_rounds"] else "-",
                     f"{a['error']:+.1%}" if a["error"] is not None else "-",
                     "yes" if a["at_edge"] else "no"])
    s.append("\nThe move time each figure alone would give (the same fit on each): if the emulator's patrol "
             "were the robots', the four would agree.\n")
    s.append(table(["figure", "*paper*", "move rounds", "interpolated", "speed m/s", "mean vs paper",
                    "outside the grid"], rows))
    close = [k for k in keys if not preds[k]["fit"] and hw_close(preds[k]["mean"], preds[k]["paper"])]
    s.append(f"\nPredictions within {HW_TOLERANCE:.0%} of the paper's: {len(close)} of the "
             f"{sum(1 for k in keys if not preds[k]['fit'])} predicted figures"
             + (f" ({', '.join(hw_label(k) for k in close)})" if close else "") + ".\n")
    return "\n".join(s)


def _worst(M, figs) -> str:
    w = M["worst"]
    sp = w["search_params"]
    s = ["## 4. Worst cases (graph level)\n",
         "These need thousands of instances, so they run on the graph-level kernel (the same C policy code; "
         "the emulator reproduces its trajectories). Score: one robot, cover time C, then the maximum refresh "
         "time over (C, C + 8 n d] (`docs/ENVIRONMENTS.md`). Times in steps (moves).\n",
         f"![worst cases]({figs['worst']})\n",
         f"### The chain of 4-cycles `chain4:K` (K = {', '.join(map(str, w['ks']))}; n = 4K)\n"]
    pols = list(w["growth"])
    rows = []
    for i, k in enumerate(w["ks"]):
        r0 = w["growth"][pols[0]]["rows"][i]
        row = [k, r0["n"], r0["d"], 2 * r0["n"] * r0["d"]]
        for p in pols:
            r = w["growth"][p]["rows"][i]
            row.append(f"{r['cover_time']:,} / {r['max_refresh']:,}")
        rows.append(row)
    s.append(table(["K", "n", "d", "2 n d"] + [f"{p.upper()} cover / max refresh" for p in pols], rows))
    rows = []
    for p in pols:
        g = w["growth"][p]["fits"]
        mr, ct = g["max_refresh"], g["cover_time"]
        rows.append([p.upper(), f"{mr['best']}: {mr[mr['best']]['formula']}" if mr else "-",
                     f"{ct['best']}: {ct[ct['best']]['formula']}" if ct else "-",
                     f(w["growth"][p]["max_per_nd"], 3), f(w["growth"][p]["per_nd_trend"], 2)])
    s.append("\nFitted laws (the better of a power and an exponential law in log-squared error):\n")
    s.append(table(["policy", "max refresh after cover", "cover time", "max of max refresh / (n d)",
                    "slope of that ratio against n (log-log)"], rows))
    lw = w.get("growth_long_window")
    if lw and lw["fits"]["max_refresh"]:
        e = lw["fits"]["max_refresh"]
        s.append(f"\nLFV-v with a {lw['factor']} n d window instead of 8 n d: max refresh after cover "
                 f"{e['best']}: {e[e['best']]['formula']} (its refresh grows with the window: "
                 "`docs/ENVIRONMENTS.md`).\n")
    s.append(f"\n### The worst-case search (`tripatrol worstcase`)\n\nPer policy: up to {sp['triangles']} triangles, "
             f"{sp['max_evals']:,} scored instances (deterministic), objective max refresh / {sp['objective']}, "
             f"seed {sp['seed']}. The worst instance of each is saved beside this report.\n")
    rows = []
    for p, x in w["search"].items():
        fit = x["fit_by_n"]
        rows.append([p.upper(), x["n"], x["d"], f"{x['max_refresh']:,}", f(x["per_n"], 2), f(x["per_nd"], 3),
                     f(x["per_2nd"], 3), f(x["max_per_2nd"], 3), f"{fit['best']}: {fit['formula']}" if fit else "-",
                     x["complete_up_to"], f"`{x['file']}`"])
    s.append(table(["policy", "n", "d", "worst max refresh", "/ n", "/ (n d)", "/ (2 n d)",
                    "largest / (2 n d) over all n", "worst per n, fitted", "exhaustive up to n", "file"], rows))
    s.append("\nRe-run a saved instance exactly: " + "; ".join(
        f"`tripatrol sim --env {x['file']} --policy {p} --starts {','.join(map(str, x['starts']))} "
        f"--steps {x['steps']} --window {x['window'][0]}:{x['window'][1]}`" for p, x in list(w["search"].items())[:1])
        + " (and likewise for the others).\n")
    s.append("*Paper*: LRV-v exponential on duals of max degree 3 (Theorem 1, T_n >= 26 (2^n - 1)); LRV-e "
             "quadratic (Theorem 2) and LFV-v Theta(n^2) (Theorem 5) on the chain of 4-cycles; LFV-e at most "
             "O(n d) (Corollary 1). Not the paper's: with one robot LRV-v is the Vertex-Ant-Walk rule, whose "
             "refresh time is at most 2 n d on every connected graph (Wagner, Lindenbaum, Bruckstein).\n")
    return "\n".join(s)


def _tour(M, figs) -> str:
    t, d = M["tour"], M["fig4d"]
    n, c1 = t["n"], d["rounds_per_move_1"]
    s = ["## 5. An offline yardstick: one good closed walk, shared by r robots\n",
         f"A closed walk through all {n} triangles of paper193, computed offline: Christofides on the dual's "
         f"shortest-path metric ({t['christofides']} moves), then 2-opt and Or-opt with {t['kicks']} "
         f"double-bridge kicks (seed {t['seed']}): **{t['length']} moves** ({t['length'] / n:.3f} n; lower bound "
         f"{t['lower_bound']}: n plus the triangles next to a dead end; Hamiltonian cycle found: "
         f"{f(t['hamiltonian'])}). r robots evenly spaced along it give each triangle the exact maximum refresh "
         "below (moves). The best local policy's Fig. 4d average is converted to moves with c1.\n",
         f"![offline tour]({figs['tour']})\n"]
    rows = []
    for r in d["robots"]:
        best = min((d["table"][p][str(r)]["avg"]["mean"], p) for p in d["table"])
        split = d["tour_split_moves"][str(r)]
        rows.append([r, split, math.ceil(t["length"] / r), math.ceil(n / r), f"{best[1]}: {f(best[0] / c1, 1)}",
                     f(best[0] / c1 / split, 2)])
    s.append(table(["r", "tour split, max refresh", "ceil(L/r)", "ceil(n/r)", "best local policy (avg, moves)",
                    "local / tour"], rows))
    return "\n".join(s)


def _claims(rows) -> str:
    s = ["## 6. Claims\n",
         "Each claim the paper makes about these experiments, what this run measured, the criterion the "
         f"verdict is computed with (`{source(claims)}`) and the verdict. A claim that does not reproduce "
         "is a finding.\n"]
    s.append(table(["#", "claim", "source", "*paper*", "measured", "criterion", "verdict"],
                   [[i + 1, r["claim"], r["source"], r["paper"], r["measured"], r["criterion"], f"**{r['verdict']}**"]
                    for i, r in enumerate(rows)]))
    counts = {}
    for r in rows:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    s.append("\nVerdicts: " + ", ".join(f"{v} {k}" for k, v in counts.items()) + ".\n")
    return "\n".join(s)


def _files(M, figs) -> str:
    s = ["## Files\n", "- `report.md` (this), `results.json` (every measured number, the claims)"]
    s += [f"- `{v}`" for v in figs.values()]
    s += [f"- `{x['file']}`: the worst instance found for {p.upper()}" for p, x in M["worst"]["search"].items()]
    return "\n".join(s) + "\n"
