"""The paper's claims about its experiments, judged on what the run measured.

``evaluate(M)`` takes the measurements of a run (the dict the report is
written from, also saved as results.json) and returns one row per claim:
the claim, where the paper makes it, what the paper says, what was
measured, the criterion and the verdict.  Verdicts are computed from the
measured numbers only, with the thresholds below:

- "reproduces": the measurement meets the criterion;
- "partly": a named part of it does;
- "does not reproduce": it does not (a finding, not a failure);
- "consistent": an upper bound that no measurement contradicts (a finite
  experiment cannot prove an O(.) bound);
- "not measured": the run holds no data for it.
"""
from __future__ import annotations

import math

from .plan import PAPER

#: nearly Hamiltonian: the settled single-robot cycle is at most this many times n
HAMILTONIAN_SLACK = 1.25
#: linear speedup: y ~ r^-beta with beta in this range and R^2 (log-log) at least
SPEEDUP_BETA = (0.8, 1.2)
SPEEDUP_R2 = 0.9
#: "a small number of weak robots" beat one robot on the offline tour: at most this many
SMALL_TEAM = 3
#: hardware averages: a prediction within this relative distance of the paper's value
HW_TOLERANCE = 0.25
#: how the hardware verdicts move with the fitted move time: shown for it +- this many rounds
HW_SENSITIVITY = 4
#: exponential growth: an exponential law fits better, with at least this base
EXP_BASE = 1.1
#: quadratic: a power law fits better, with its exponent in this range
QUADRATIC = (1.7, 2.4)
#: a refresh time that grows by more than this factor when the window after the
#: cover is made 8x longer is the window's, not a function of n
WINDOW_SHIFT = 1.25
#: O(n d): max refresh / (n d) at most this, and not growing with n (log-log slope at most)
ND_CONSTANT = 2.0
ND_TREND = 0.15


def _f(x, digits: int = 0) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and (math.isnan(x) or math.isinf(x)):
        return "-"
    if digits == 0:
        return f"{x:,.0f}"
    return f"{x:,.{digits}f}"


def _row(cid, claim, source, paper, measured, criterion, verdict):
    return {"id": cid, "claim": claim, "source": source, "paper": paper, "measured": measured,
            "criterion": criterion, "verdict": verdict}


def _both(a: bool, b: bool) -> str:
    return "reproduces" if a and b else ("partly" if a or b else "does not reproduce")


# --- the claims ------------------------------------------------------------------------

def hamiltonian(M):
    n = M["fig4c"]["n"]
    per = M["fig4c"]["policies"]["lfv-e"]["period"]
    L = (M.get("tour") or {}).get("length")
    crit = f"settled walk periodic, covering all n = {n} triangles in at most {HAMILTONIAN_SLACK} n moves"
    if not per["found"]:
        meas = "no period in the settled half of phase 1"
        return _row("hamiltonian", "LFV-e with one robot settles into a closed path resembling a Hamiltonian cycle",
                    "Sec. V, Fig. 4b", "nearly Hamiltonian cycle", meas, crit, "does not reproduce")
    p = per["moves"]
    meas = (f"period {p} moves = {p / n:.2f} n, {per['distinct']} distinct triangles, a triangle up to "
            f"{per['max_visits']}x per period" + (f"; offline tour {L} moves = {L / n:.2f} n" if L else ""))
    ok = per.get("covers_all") and p <= HAMILTONIAN_SLACK * n
    return _row("hamiltonian", "LFV-e with one robot settles into a closed path resembling a Hamiltonian cycle",
                "Sec. V, Fig. 4b", "nearly Hamiltonian cycle", meas, crit,
                "reproduces" if ok else "does not reproduce")


def speedup(M):
    fits = M["fig4d"]["fits"]
    parts, oks = [], []
    for p in ("lrv-v", "lfv-e"):
        f = fits[p]
        if f["beta"] is None:
            return _row("speedup", "LRV-v and LFV-e show a linear speedup in r", "Sec. V, Fig. 4d", "linear speedup",
                        "too few r", "", "not measured")
        kf = (M["fig4d"].get("kernel") or {}).get("fits", {}).get(p)
        parts.append(f"{p}: y ~ r^-{f['beta']:.2f} (R^2 {f['r2_loglog']:.3f}), y = {f['a']:.0f}/r + {f['b']:.0f} "
                     f"(R^2 {f['r2_inverse']:.3f})"
                     + (f" [graph-level kernel: r^-{kf['beta']:.2f}, R^2 {kf['r2_loglog']:.3f}]"
                        if kf and kf["beta"] else ""))
        oks.append(SPEEDUP_BETA[0] <= f["beta"] <= SPEEDUP_BETA[1] and f["r2_loglog"] >= SPEEDUP_R2)
    crit = (f"average max refresh y(r) fits r^-beta with beta in [{SPEEDUP_BETA[0]}, {SPEEDUP_BETA[1]}] and "
            f"R^2 >= {SPEEDUP_R2} (log-log), for each policy")
    return _row("speedup", "LRV-v and LFV-e show a linear speedup in r", "Sec. V, Fig. 4d, Conclusion",
                "clearly evident linear speedup", "; ".join(parts), crit, _both(*oks))


def more_robots(M):
    parts, oks = [], []
    for p in ("lrv-v", "lfv-e"):
        means = [ph["mean"] for ph in M["fig4c"]["policies"][p]["phases"]]
        parts.append(f"{p}: " + " -> ".join(_f(x) for x in means))
        oks.append(all(x is not None for x in means) and all(b < a for a, b in zip(means, means[1:])))
    rs = [ph["r"] for ph in M["fig4c"]["policies"]["lrv-v"]["phases"]]
    return _row("more-robots", "adding patrollers lowers the maximum refresh time", "Sec. III-A, Fig. 4c",
                "decreases as robots are deployed",
                "settled mean worst idleness (rounds) with r = " + ", ".join(map(str, rs)) + ": " + "; ".join(parts),
                "settled mean strictly decreasing from phase to phase, for each policy", _both(*oks))


def startup(M):
    pol = M["fig4c"]["policies"]
    a, b = pol["lfv-e"]["cover_round"], pol["lrv-v"]["cover_round"]
    meas = f"first cover: LFV-e round {_f(a)}, LRV-v round {_f(b)} (Fig. 4c run)"
    t = M["fig4d"]["table"]
    covers = {}
    if 1 in M["fig4d"]["robots"]:
        for p in ("lrv-v", "lfv-v", "lrv-e", "lfv-e"):
            cs = [x["cover_round"] for x in t[p]["1"]["runs"] if x["cover_round"] is not None]
            covers[p] = sum(cs) / len(cs) if cs else None
        known = {p: c for p, c in covers.items() if c is not None}
        if known:
            meas += "; Fig. 4d r = 1, mean over placements: " + ", ".join(f"{p} {_f(c)}" for p, c in known.items())

    def later(x, y):  # x covers later than y (never covering is latest)
        if x is None and y is None:
            return None
        return x is None or (y is not None and x > y)

    first = later(a, b)
    second = later(covers.get("lfv-e"), covers.get("lrv-v")) if covers else None
    votes = [v for v in (first, second) if v is not None]
    if not votes:
        v = "not measured"
    elif all(votes):
        v = "reproduces"
    elif any(votes):
        v = "partly"
    else:
        v = "does not reproduce"
    return _row("startup", "LFV-e has the longest start-up before it has discovered every triangle",
                "Sec. V, Fig. 4c", "longest initialization (of the two plotted: LFV-e, LRV-v)", meas,
                "LFV-e's first cover later than LRV-v's in the Fig. 4c run and on average over the Fig. 4d "
                "placements at r = 1 (one of the two: partly)", v)


def variance(M):
    pol = M["fig4c"]["policies"]
    last = {p: pol[p]["phases"][-1] for p in ("lrv-v", "lfv-e")}
    first = {p: pol[p]["phases"][0] for p in ("lrv-v", "lfv-e")}
    meas = (f"std of the settled worst idleness, last phase (r = {last['lfv-e']['r']}): LFV-e "
            f"{_f(last['lfv-e']['std'], 1)}, LRV-v {_f(last['lrv-v']['std'], 1)} rounds; one robot: LFV-e "
            f"{_f(first['lfv-e']['std'], 1)}, LRV-v {_f(first['lrv-v']['std'], 1)}")
    a, b = last["lfv-e"]["std"], last["lrv-v"]["std"]
    v = "not measured" if a is None or b is None else ("reproduces" if a < b else "does not reproduce")
    return _row("variance", "once settled, LFV-e's maximum refresh time varies least", "Sec. V, Fig. 4c",
                "smallest variance once settled", meas, "LFV-e's std < LRV-v's in the settled last phase", v)


def perturbed(M):
    ph = M["fig4c"]["policies"]["lfv-e"]["phases"]
    if len(ph) < 2:
        return _row("perturbed", "adding robots perturbs LFV-e's cycle: its variance rises", "Sec. V, Fig. 4c",
                    "variance increases after 10K", "one phase only", "", "not measured")
    c1, c2 = ph[0]["cv"], ph[1]["cv"]
    meas = (f"LFV-e coefficient of variation of the settled worst idleness: {_f(c1, 3)} with r = {ph[0]['r']}, "
            f"{_f(c2, 3)} with r = {ph[1]['r']} (std {_f(ph[0]['std'], 1)} -> {_f(ph[1]['std'], 1)} rounds)")
    v = "not measured" if c1 is None or c2 is None else ("reproduces" if c2 > c1 else "does not reproduce")
    return _row("perturbed", "adding robots perturbs LFV-e's cycle: the variance of its max refresh rises",
                "Sec. V, Fig. 4c", "variance increases (red line after 10K)", meas,
                "coefficient of variation higher in phase 2 than in phase 1", v)


def lfve_better(M):
    last = {p: M["fig4c"]["policies"][p]["phases"][-1]["mean"] for p in ("lrv-v", "lfv-e")}
    t, rs = M["fig4d"]["table"], M["fig4d"]["robots"]
    wins = [r for r in rs if t["lfv-e"][str(r)]["avg"]["mean"] < t["lrv-v"][str(r)]["avg"]["mean"]]
    ok1 = last["lfv-e"] is not None and last["lrv-v"] is not None and last["lfv-e"] < last["lrv-v"]
    ok2 = len(wins) * 2 > len(rs)
    meas = (f"Fig. 4c last phase: LFV-e {_f(last['lfv-e'])}, LRV-v {_f(last['lrv-v'])} rounds; Fig. 4d: LFV-e "
            f"lower at {len(wins)} of {len(rs)} r" + (f" ({', '.join(map(str, wins))})" if wins else ""))
    return _row("lfve-better", "eventually LFV-e yields superior results (lower max refresh than LRV-v)",
                "Sec. V, Fig. 4c/4d", "LFV-e superior once settled", meas,
                "LFV-e lower in Fig. 4c's last phase, and at a majority of r in Fig. 4d", _both(ok1, ok2))


def beats_single(M):
    d = M["fig4d"]
    L = (M.get("tour") or {}).get("length")
    if not L:
        return _row("beats-single", "a few weak robots outperform one robot with full information",
                    "Abstract, Conclusion", "greatly outperform", "no offline tour", "", "not measured")
    c1 = d["rounds_per_move_1"]
    single = L * c1
    parts, oks = [], []
    for p in ("lrv-v", "lfv-e"):
        rs = [r for r in d["robots"] if d["table"][p][str(r)]["avg"]["mean"] < single]
        rstar = min(rs) if rs else None
        top = max(d["robots"])
        f = single / d["table"][p][str(top)]["avg"]["mean"]
        parts.append(f"{p} below it from r = {_f(rstar)}, {f:.1f}x better at r = {top}")
        oks.append(rstar is not None and rstar <= SMALL_TEAM)
    meas = f"one robot on the offline tour: {L} moves = {single:.0f} rounds; " + "; ".join(parts)
    return _row("beats-single", "a few weak robots with local policies outperform one robot with full information",
                "Abstract, Conclusion", "even a small number of weak robots greatly outperform", meas,
                f"average max refresh below the single-robot offline tour with at most {SMALL_TEAM} robots, "
                "for each policy", _both(*oks))


def hw_close(x, paper) -> bool:
    """A hardware average within HW_TOLERANCE of the paper's."""
    return x is not None and abs(x / paper - 1) <= HW_TOLERANCE


def _runs_of(grid, ok) -> list:
    """The stretches of the grid (neighbours in it) where ok holds, as [first, last]:
    grid 1..5, 9 with ok at 1, 2, 3, 5, 9 -> [[1, 3], [5, 9]]."""
    out, prev = [], False
    for m, o in zip(grid, ok):
        if o and prev:
            out[-1][1] = m
        elif o:
            out.append([m, m])
        prev = o
    return out


def hardware_sensitivity(h: dict, k: int = HW_SENSITIVITY) -> dict:
    """How the hardware verdicts move with the move time: per grid value within
    k rounds of the fitted one, each figure's prediction (mean, sd over seeds)
    and whether it is within the tolerance; and per figure the move times of
    the whole grid at which it is (as [first, last] stretches of the grid)."""
    c = h["curves"][h["fit"]["condition"]]
    m0 = h["fit"]["move_rounds"]
    rows = []
    for m in h["grid"]:
        if abs(m - m0) > k:
            continue
        figs = {}
        for key, pr in h["predictions"].items():
            v = c[pr["policy"]][str(m)][f"phase{pr['phase']}"]
            figs[key] = {"mean": v["mean"], "std": v["std"], "close": hw_close(v["mean"], pr["paper"])}
        rows.append({"move_rounds": m, "speed_m_s": h["distance_m"] / (m * h["round_s"]), "figures": figs})
    ranges = {}
    for key, pr in h["predictions"].items():
        ok = [hw_close(c[pr["policy"]][str(m)][f"phase{pr['phase']}"]["mean"], pr["paper"]) for m in h["grid"]]
        ranges[key] = _runs_of(h["grid"], ok)
    return {"rows": rows, "ranges": ranges, "k": k}


def hw_ranges_text(rs) -> str:
    return ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in rs) if rs else "none of the grid"


def hw_label(key: str) -> str:
    """"lfv-e/3" -> "LFV-e, 3 robots"."""
    p, r = key.split("/")
    return f"{p[:3].upper()}{p[3:]}, {r} robot" + ("s" if r != "1" else "")


def _fit_text(h) -> str:
    ft = h["fit"]
    return (f"move time fitted on {hw_label(ft['figure'])} ({ft['paper']}): "
            f"{ft['move_rounds']} rounds of motion per move ({ft['speed_m_s']:.3f} m/s)")


def _fit_failed(h) -> str | None:
    ft = h["fit"]
    if ft["move_rounds"] is None:
        return "no move time measured"
    if ft["at_edge"] or not hw_close(ft["mean"], ft["paper"]):
        return (f"the fit figure is not matched on the grid of move times {h['grid'][0]}..{h['grid'][-1]} "
                f"(best {ft['move_rounds']}: {_f(ft['mean'])} against {ft['paper']})")
    return None


def _hw(M, p):
    h = M["hardware"]
    pp1, pp2 = PAPER["hardware"][p]
    sens = hardware_sensitivity(h)
    preds = [h["predictions"][k] for k in (f"{p}/1", f"{p}/3")]
    parts, oks = [], []
    for pr, r in zip(preds, (1, 3)):
        txt = f"{r} robot{'s' if r > 1 else ''}: {_f(pr['mean'])} +- {_f(pr['std'])} (paper {pr['paper']})"
        if pr["fit"]:
            txt += " [used for the fit]"
        else:
            oks.append(hw_close(pr["mean"], pr["paper"]))
            txt += f", within {HW_TOLERANCE:.0%} for move times {hw_ranges_text(sens['ranges'][f'{p}/{r}'])}"
        parts.append(txt)
    sp = h["speedup"][p]
    meas = (f"{_fit_text(h)}; predicted (robot-like, sd over {h['seeds'][h['fit']['condition']]} seeds): "
            + "; ".join(parts) + f"; speedup {_f(sp['predicted'], 2)} (paper {sp['paper']:.2f})")
    failed = _fit_failed(h)
    if failed:
        v, meas = "not measured", failed
    elif len(oks) == 2:
        v = _both(*oks)
    else:
        v = "reproduces" if oks[0] else "does not reproduce"
    judged = ", ".join(f"{r} robot{'s' if r > 1 else ''}" for pr, r in zip(preds, (1, 3)) if not pr["fit"])
    crit = (f"{'each' if len(oks) == 2 else 'the'} predicted average ({judged}) within {HW_TOLERANCE:.0%} of the "
            "paper's at the fitted move time"
            + (": both, reproduces; one, partly" if len(oks) == 2 else "")
            + ("; the other figure was used for the fit, not judged" if len(oks) < 2 else ""))
    return _row(f"hardware-{p}", f"robot experiment, {p.upper()}: average max refresh {pp1} then {pp2} robot rounds",
                "Sec. V, Fig. 4e", f"{pp1} (1 robot), {pp2} (3 robots)", meas, crit, v)


def hardware_lrvv(M):
    return _hw(M, "lrv-v")


def hardware_lfve(M):
    return _hw(M, "lfv-e")


def hardware_order(M):
    h = M["hardware"]
    pr = {k: v["mean"] for k, v in h["predictions"].items()}
    a1, b1, a2, b2 = pr["lfv-e/1"], pr["lrv-v/1"], pr["lfv-e/3"], pr["lrv-v/3"]
    ok1 = a1 is not None and b1 is not None and a1 < b1
    ok2 = a2 is not None and b2 is not None and b2 < a2
    meas = (f"{_fit_text(h)}; 1 robot: LFV-e {_f(a1)}, LRV-v {_f(b1)}; 3 robots: LRV-v {_f(b2)}, LFV-e {_f(a2)} "
            "rounds (robot-like)")
    failed = _fit_failed(h)
    return _row("hardware-order", "robot experiment: LFV-e better with one robot, LRV-v better with three",
                "Sec. V, Fig. 4e", "750 < 984 (1 robot); 365 < 485 (3 robots)", failed or meas,
                "the same order in both phases, at the fitted move time",
                "not measured" if failed else _both(ok1, ok2))


def lrvv_exponential(M):
    w = M["worst"]
    g = w["growth"]["lrv-v"]["fits"]["max_refresh"]
    s = w["search"]["lrv-v"]
    fit = s["fit_by_n"]
    meas = (f"chain4:K max refresh after cover {g['best']} law " +
            (g[g['best']]["formula"] if g else "-") +
            f"; search (n <= {w['search_params']['triangles']}, {s['evaluations']} instances): worst per n "
            f"{fit['best'] if fit else '-'} law {fit['formula'] if fit else '-'}; worst found {s['max_refresh']} at "
            f"n = {s['n']} (= {s['per_2nd']:.2f} x 2nd)")
    exp = False
    for f in (g, fit):
        if f and f["best"] == "exponential" and f["exponential"]["c"] >= EXP_BASE:
            exp = True
    return _row("lrv-v-exp", "LRV-v: duals of triangulations (max degree 3) with exponential refresh time",
                "Theorem 1", "T_n >= 26 (2^n - 1)", meas,
                f"an exponential law (base >= {EXP_BASE}) fits chain4 or the search's worst per n better than "
                "a power law", "reproduces" if exp else "does not reproduce")


def vaw_bound(M):
    w = M["worst"]
    vals = {"search": w["search"]["lrv-v"]["max_per_2nd"], "chain4": w["growth"]["lrv-v"]["max_per_2nd"]}
    f4 = M["fig4c"]
    c1 = f4["rounds_per_move_1"]
    ph = f4["policies"]["lrv-v"]["phases"][0]
    d = M.get("paper193_diameter")
    if ph["max"] is not None and d:
        vals["paper193"] = ph["max"] / c1 / (2 * f4["n"] * d)
    worst = max(v for v in vals.values() if v is not None)
    meas = "max refresh / (2 n d): " + ", ".join(f"{k} {v:.3f}" for k, v in vals.items() if v is not None)
    return _row("vaw", "LRV-v (one robot) never exceeds the Vertex-Ant-Walk bound 2 n d",
                "Wagner, Lindenbaum, Bruckstein (not the paper)", "<= 2 n d on every graph", meas,
                "every measured ratio <= 1", "consistent" if worst <= 1 else "does not reproduce")


def _quadratic(M, p, cid, claim, source, paper):
    g = M["worst"]["growth"][p]["fits"]
    mr, ct = g["max_refresh"], g["cover_time"]

    def quad(f):
        return bool(f) and f["best"] == "power" and QUADRATIC[0] <= f["power"]["b"] <= QUADRATIC[1]

    meas = (f"chain4:K (K = {', '.join(map(str, M['worst']['ks']))}): max refresh after cover "
            f"{mr[mr['best']]['formula'] if mr else '-'}, cover time {ct[ct['best']]['formula'] if ct else '-'}")
    extra = M["worst"].get("growth_long_window")
    window_bound = False
    if extra and extra.get("policy") == p and extra["fits"]["max_refresh"] and mr:
        e = extra["fits"]["max_refresh"]
        meas += f"; with a {extra['factor']} n d window: {e[e['best']]['formula']}"
        short, long_ = M["worst"]["growth"][p]["rows"][-1]["max_refresh"], extra["rows"][-1]["max_refresh"]
        window_bound = long_ > WINDOW_SHIFT * short
        meas += f"; at K = {extra['rows'][-1]['k']}: {short:,} -> {long_:,}"
        if window_bound:
            meas += " (it grows with the window)"
    if quad(mr) and not window_bound:
        v = "reproduces"
    elif quad(mr) or quad(ct):
        v = "partly"
    else:
        v = "does not reproduce"
    crit = (f"max refresh grows as K^b, b in [{QUADRATIC[0]}, {QUADRATIC[1]}]: reproduces; only the cover time "
            "(start-up) does")
    if extra and extra.get("policy") == p:
        crit += (f", or the largest K's value grows more than {WINDOW_SHIFT}x with a {extra['factor']} n d "
                 "window")
    return _row(cid, claim, source, paper, meas, crit + ": partly", v)


def lrve_quadratic(M):
    return _quadratic(M, "lrv-e", "lrv-e-quad", "LRV-e: quadratic refresh time on the chain of 4-cycles",
                      "Theorem 2", "quadratic in n")


def lfvv_quadratic(M):
    return _quadratic(M, "lfv-v", "lfv-v-quad", "LFV-v: refresh time Theta(n^2) on the chain of 4-cycles",
                      "Theorem 5 (LFVe-lb, proof on LFV-v)", "Theta(n^2)")


def lfve_nd(M):
    w = M["worst"]
    g = w["growth"]["lfv-e"]
    s = w["search"]["lfv-e"]
    worst = max(x for x in (g["max_per_nd"], s["max_per_nd"]) if x is not None)
    trend = g["per_nd_trend"]
    meas = (f"max refresh / (n d): chain4 up to {g['max_per_nd']:.3f} (log-log slope against n "
            f"{_f(trend, 2)}), search up to {_f(s['max_per_nd'], 3)}")
    ok = worst <= ND_CONSTANT and (trend is None or trend <= ND_TREND)
    return _row("lfv-e-nd", "LFV-e: latency at most O(n d)", "Corollary 1 (after Cooper et al.)", "O(n d)",
                meas, f"ratio <= {ND_CONSTANT} everywhere and not growing with n on chain4 (slope <= {ND_TREND})",
                "consistent" if ok else "does not reproduce")


CLAIMS = (hamiltonian, speedup, more_robots, startup, variance, perturbed, lfve_better, beats_single,
          hardware_lrvv, hardware_lfve, hardware_order, lrvv_exponential, vaw_bound, lrve_quadratic,
          lfvv_quadratic, lfve_nd)


def evaluate(M: dict) -> list[dict]:
    rows = []
    for fn in CLAIMS:
        try:
            rows.append(fn(M))
        except (KeyError, TypeError, ValueError, ZeroDivisionError) as e:
            rows.append(_row(fn.__name__, fn.__name__, "", "", f"missing data ({type(e).__name__}: {e})", "",
                             "not measured"))
    return rows
