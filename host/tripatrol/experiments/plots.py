"""The report's figures (PNG, matplotlib's Agg backend)."""
from __future__ import annotations

import math

import numpy as np

from ..figures import pyplot
from ..outputs import save_figure
from .claims import HW_TOLERANCE

COLORS = {"lrv-v": "tab:blue", "lfv-v": "tab:green", "lrv-e": "tab:purple", "lfv-e": "tab:red",
          "random": "tab:gray", "rotor": "tab:orange"}
DPI = 110
#: the baselines of Fig. 4d (not the paper's local policies)
BASELINES = ("random", "rotor")
#: per policy a marker and a line style, so that two policies with the same
#: numbers both show (one drawn open and large under the other)
STYLE = {"lrv-v": dict(marker="o", ms=7, mfc="none", lw=2.6, alpha=0.7),
         "lfv-v": dict(marker="s", ms=4, lw=1.2),
         "lrv-e": dict(marker="x", ms=5, lw=1.0, ls=(0, (4, 2))),
         "lfv-e": dict(marker="d", ms=4, lw=1.2)}


def _save(fig, path):
    plt = pyplot()
    try:
        save_figure(fig, path, dpi=DPI, bbox_inches="tight")
    finally:
        plt.close(fig)


def fig4c(d: dict, path: str) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.2))
    for p, v in d["policies"].items():
        y = np.asarray(v["series"], dtype=float)
        t = v["sample_every"] * np.arange(1, len(y) + 1)
        ax.plot(t, y, color=COLORS.get(p), lw=0.9, label=p.upper())
    for i, b in enumerate(d["baseline"]):
        ax.hlines(b["rounds"], b["a"], b["b"], color="black", lw=2,
                  label="baseline ceil(n/r) moves" if i == 0 else None)
        ax.text(b["a"] + 0.01 * d["rounds"], b["rounds"], f" r = {b['r']}", va="bottom", fontsize=8)
    for r, _ in d["additions"]:
        ax.axvline(r, color="0.6", ls=":", lw=1)
    ax.set_xlabel("round")
    ax.set_ylabel("maximum refresh time (worst idleness), rounds")
    ax.set_title(f"Fig. 4c re-run: {d['env']} ({d['n']} triangles), 1, +2, +6 patrollers")
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper right", fontsize=8)
    _save(fig, path)


def fig4d(d: dict, tour_len: int | None, path: str) -> None:
    plt = pyplot()
    rs = np.asarray(d["robots"], dtype=float)
    c1, n = d["rounds_per_move_1"], d["n"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.3))
    for k, ax in enumerate(axes):
        for p, rows in d["table"].items():
            m = np.asarray([rows[str(int(r))]["avg"]["mean"] for r in rs])
            lo = np.asarray([rows[str(int(r))]["avg"]["min"] for r in rs])
            hi = np.asarray([rows[str(int(r))]["avg"]["max"] for r in rs])
            ax.errorbar(rs, m, yerr=[m - lo, hi - m], color=COLORS.get(p), marker="o", ms=3, lw=1,
                        capsize=2, label=p.upper() if p not in ("random", "rotor") else p)
        kr = d.get("kernel")
        if k == 1 and kr:
            for p in ("lrv-v", "lfv-e"):
                ax.plot(rs, [kr["table"][p][str(int(r))]["mean"] for r in rs], color=COLORS[p], ls="--", lw=0.9,
                        label=f"{p.upper()} graph-level kernel")
        rr = np.linspace(rs.min(), rs.max(), 200)
        ax.plot(rr, n / rr * c1, color="black", lw=2, label="n/r (lower bound)")
        if tour_len:
            split = np.asarray([d["tour_split_moves"][str(int(r))] for r in rs]) * c1
            ax.plot(rs, split, color="black", ls="-.", lw=1, label=f"offline tour ({tour_len} moves) split")
        if d.get("best_single"):
            ax.axhline(d["best_single"]["avg"], color="black", ls=":", lw=1.2,
                       label=f"best single robot ({d['best_single']['policy']})")
        ax.set_xlabel("patrollers r")
        ax.set_ylabel("average maximum refresh time, rounds")
        if k == 1:
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title("log-log")
        else:
            ax.set_title(f"Fig. 4d re-run: {d['env']}, spread over {d['placements']} placement(s)")
            # scaled to the local policies (and the bounds); the baselines
            # (random, rotor) may leave the panel: their points above it
            # are marked at its top edge (the log-log panel shows them whole)
            local = [rows[str(int(r))]["avg"]["max"] for p, rows in d["table"].items()
                     if p not in BASELINES for r in rs]
            marks = [n / rs[0] * c1] + ([d["best_single"]["avg"]] if d.get("best_single") else [])
            top = 1.15 * max(local + marks) if local else None
            if top:
                ax.set_ylim(0, top)
                for p, rows in d["table"].items():
                    ys = np.asarray([rows[str(int(r))]["avg"]["mean"] for r in rs])
                    off = ys > top
                    if p in BASELINES and off.any():
                        ax.plot(rs[off], np.full(off.sum(), top), ls="none", marker="^", ms=7,
                                color=COLORS.get(p), clip_on=False, zorder=5,
                                label=f"{p} above the panel (at r = {', '.join(str(int(x)) for x in rs[off])})")
    axes[0].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, frameon=False)
    axes[1].legend([h for h in axes[1].get_lines() if "kernel" in str(h.get_label())],
                   [h.get_label() for h in axes[1].get_lines() if "kernel" in str(h.get_label())],
                   fontsize=7, loc="lower left")
    _save(fig, path)


def hardware(d: dict, paper: dict, path: str) -> None:
    """Three panels: the predictions at the fitted move time against the
    paper's four values; each figure against the move time, with the paper's
    values and the fitted move time; the worst idleness over time at the fit."""
    plt = pyplot()
    ft, preds = d["fit"], d["predictions"]
    c = d["curves"][ft["condition"]]
    fig, axes = plt.subplots(1, 3, figsize=(16.5, 4.3), gridspec_kw={"width_ratios": [1, 1.4, 1.4]})
    ax = axes[0]
    keys = list(preds)
    for i, k in enumerate(keys):
        x = preds[k]
        col = COLORS.get(x["policy"])
        ax.errorbar([i - 0.1], [x["mean"]], yerr=[[x["mean"] - x["min"]], [x["max"] - x["mean"]]], color=col,
                    marker="o", ms=6, capsize=4, mfc="white" if x["fit"] else col, ls="none",
                    label="prediction [min, max] over seeds" if i == 0 else None)
        ax.errorbar([i + 0.1], [x["paper"]], yerr=[HW_TOLERANCE * x["paper"]], marker="D", color="black",
                    ls="none", ms=5, capsize=3, elinewidth=0.8,
                    label=f"paper +- {HW_TOLERANCE:.0%} (the claims' tolerance)" if i == 0 else None)
    ax.set_xticks(range(len(keys)))
    ax.set_xticklabels([f"{preds[k]['policy'].upper()}\n{k.split('/')[1]} robot" + ("s" if k[-1] != "1" else "")
                        + ("\n(fit)" if preds[k]["fit"] else "") for k in keys], fontsize=8)
    ax.set_xlim(-0.6, len(keys) - 0.4)
    ax.set_ylim(bottom=0)
    ax.set_ylabel("average maximum refresh time, rounds")
    ax.set_title(f"at the fitted {ft['move_rounds']} rounds per move ({ft['speed_m_s']:.3f} m/s)", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    ax = axes[1]
    grid = np.asarray(d["grid"], dtype=float)
    for k in keys:
        x = preds[k]
        col, ls = COLORS.get(x["policy"]), "-" if x["phase"] == 1 else "--"
        y = np.asarray([c[x["policy"]][str(m)][f"phase{x['phase']}"]["mean"] for m in d["grid"]], dtype=float)
        sd = np.asarray([c[x["policy"]][str(m)][f"phase{x['phase']}"]["std"] for m in d["grid"]], dtype=float)
        lab = f"{x['policy'].upper()}, {k.split('/')[1]} robot" + ("s" if x["phase"] != 1 else "")
        ax.plot(grid, y, color=col, ls=ls, lw=1.3, label=lab + (" (fit)" if x["fit"] else ""))
        ax.fill_between(grid, y - sd, y + sd, color=col, alpha=0.15, lw=0)
        ax.axhline(x["paper"], color=col, ls=ls, lw=0.8, alpha=0.7)
        ax.text(grid[0], x["paper"], f" paper {x['paper']}", color=col, fontsize=7, va="bottom")
    ax.axvline(ft["move_rounds"], color="black", lw=1, ls=":", label=f"fitted: {ft['move_rounds']} rounds")
    ax.plot([ft["move_rounds"]], [ft["mean"]], marker="o", color="black", ms=5)
    ax.set_xlabel("rounds of motion per move")
    ax.set_ylabel("average maximum refresh time, rounds")
    ax.set_title(f"each figure against the move time ({ft['condition']}, mean +- sd)", fontsize=9)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, frameon=False)
    ax = axes[2]
    T, tail = d["phase_rounds"], d["tail_rounds"]
    to_min = d["round_s"] / 60.0
    for p, ys in d["series"].items():
        y = np.asarray(ys or [], dtype=float)
        t = d["sample_every"] * np.arange(1, len(y) + 1) * to_min
        ax.plot(t, y, color=COLORS.get(p), lw=0.7, alpha=0.8, label=f"{p.upper()} (seed 0)")
        for ph, b in ((1, T), (2, 2 * T)):
            x = preds[f"{p}/{1 if ph == 1 else 3}"]
            ax.hlines(x["paper"], (b - tail) * to_min, b * to_min, color=COLORS.get(p), lw=1.2, ls="--",
                      label=f"paper {p.upper()}" if ph == 1 else None)
    ax.axvline(T * to_min, color="0.6", ls=":")
    ax.set_xlabel("minutes (500 ms rounds)")
    ax.set_ylabel("maximum refresh time (worst idleness), rounds")
    ax.set_title(f"over time at the fit ({ft['condition']}); dashed: paper's averages", fontsize=9)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7, loc="upper right")
    _save(fig, path)


def _same_as(series: dict) -> dict:
    """policy -> the earlier policy whose series equals its own, if any."""
    out, seen = {}, []
    for p, ys in series.items():
        for q, zs in seen:
            if list(ys) == list(zs):
                out[p] = q
                break
        seen.append((p, ys))
    return out


def worstcases(w: dict, path: str) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    same = _same_as({p: [r["max_refresh"] for r in g["rows"]] for p, g in w["growth"].items()})
    same_c = _same_as({p: [r["cover_time"] for r in g["rows"]] for p, g in w["growth"].items()})
    for p, g in w["growth"].items():
        k = [r["k"] for r in g["rows"]]
        st = STYLE.get(p, {})
        ax.plot(k, [r["max_refresh"] for r in g["rows"]], color=COLORS.get(p), **st,
                label=f"{p.upper()} max refresh" + (f" (= {same[p].upper()})" if p in same else ""))
        ax.plot(k, [r["cover_time"] for r in g["rows"]], color=COLORS.get(p), ls="--", lw=0.8,
                marker=st.get("marker", "s"), ms=3, mfc="none",
                label=f"{p.upper()} cover" + (f" (= {same_c[p].upper()})" if p in same_c else ""))
    g0 = next(iter(w["growth"].values()))["rows"]
    ax.plot([r["k"] for r in g0], [2 * r["n"] * r["d"] for r in g0], color="black", lw=1, label="2 n d")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("K (chain4:K has n = 4K triangles)")
    ax.set_ylabel("steps")
    ax.set_title("chain of 4-cycles, one robot")
    ax.legend(fontsize=6, ncol=2)
    ax = axes[1]
    by_n = {p: {int(k): v for k, v in s["best_by_n"].items()} for p, s in w["search"].items()}
    same = _same_as({p: [b[x]["max_refresh"] for x in sorted(b)] for p, b in by_n.items()})
    for p, b in by_n.items():
        ns = sorted(b)
        ax.plot(ns, [b[x]["max_refresh"] for x in ns], color=COLORS.get(p),
                **STYLE.get(p, {"marker": "o", "ms": 3}),
                label=f"{p.upper()} worst found" + (f" (= {same[p].upper()})" if p in same else ""))
    s0 = by_n["lrv-v"]
    ns = sorted(s0)
    ax.plot(ns, [2 * x * s0[x]["d"] for x in ns], color="black", lw=1, label="2 n d (LRV-v's instances)")
    ax.set_yscale("log")
    ax.set_xlabel("triangles n")
    ax.set_ylabel("max refresh after cover, steps")
    ax.set_title(f"worst-case search, {w['search_params']['max_evals']} instances per policy")
    ax.legend(fontsize=7)
    _save(fig, path)


def _mesh(ax, env):
    from matplotlib.collections import LineCollection
    pts, tris = env.points, env.triangles
    segs = np.concatenate([pts[tris[:, [0, 1]]], pts[tris[:, [1, 2]]], pts[tris[:, [2, 0]]]])
    ax.add_collection(LineCollection(segs, colors="0.75", linewidths=0.5))
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xticks([])
    ax.set_yticks([])


def walk(env, cycle, path: str, title: str, jitter: float = 0.0) -> None:
    """A closed walk through triangle centroids, coloured by age (dark = recent);
    `jitter` (a fraction of the mean triangle size) offsets the passes so
    that a side crossed twice shows twice."""
    plt = pyplot()
    from matplotlib.collections import LineCollection
    cen = env.centroids()
    cycle = [int(v) for v in cycle]
    closed = len(cycle) > 1 and (cycle[0] == cycle[-1] or
                                 cycle[0] in set(int(u) for u in env.graph.neighbours(cycle[-1])))
    cyc = np.asarray(cycle + (cycle[:1] if closed and cycle[0] != cycle[-1] else []), dtype=np.int64)
    fig, ax = plt.subplots(figsize=(7.8, 4.8))
    _mesh(ax, env)
    xy = cen[cyc]
    # a little offset per step so that a side used twice shows both passes
    if jitter:
        size = math.sqrt(np.ptp(cen[:, 0]) * np.ptp(cen[:, 1]) / max(env.n, 1))
        ang = np.linspace(0, 2 * math.pi * len(xy) / 7.0, len(xy))
        xy = xy + jitter * size * np.c_[np.cos(ang), np.sin(ang)]
    segs = np.stack([xy[:-1], xy[1:]], axis=1)
    lc = LineCollection(segs, cmap="plasma_r", linewidths=1.3)
    moves = np.arange(1, len(segs) + 1)
    lc.set_array(moves)
    lc.set_clim(1 - 0.1 * len(segs), len(segs))  # the first moves light, not white
    ax.add_collection(lc)
    bar = fig.colorbar(lc, ax=ax, shrink=0.8, pad=0.02)
    bar.set_label("move of the walk (dark = recent)" if not closed else "move of the closed walk")
    bar.ax.set_ylim(1, len(segs))
    ax.set_title(title, fontsize=9)
    _save(fig, path)
