"""`tripatrol experiment paper`: every experiment of the seed paper, re-run.

Builds the task list of every section (patrol runs through
runs.patrol_run, the graph-level worst-case growth and searches, the
offline tour), runs it through tripatrol.engine (in this process, on
a dask LocalCluster or on a dask scheduler), analyses each section, judges
the claims and writes DIR/report.md with its figures and DIR/results.json.
"""
from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass

from .. import outputs
from .._json import numpy_default
from ..engine import Task, open_pool, parse_scheduler, run_tasks
from ..env import mesh
from ..errors import TripatrolError
from ..progress import ProgressBar
from . import claims as claims_mod, fig4c, fig4d, hardware, hwphysics, plots, report, worstcases
from .plan import PAPER, WORST_POLICIES, Plan, make_plan
from .runs import load_env, patrol_run
from .yardstick import best_tour

#: expected emulator speed, mapping-robot rounds per second per core (for ordering tasks)
ROBOT_ROUNDS_PER_S = 5e6


@dataclass
class PaperResult:
    outdir: str
    report: str
    results: str
    claims: list
    measurements: dict
    elapsed: float


def Progress(total: int, title: str, stream=None, enabled: bool | None = None):
    """The experiment's progress: a bar on a terminal, shown at once;
    elsewhere a line per finished task with what it took."""
    return ProgressBar(total, title, stream=stream, enabled=enabled, delay=0.0, unit="tasks", lines=True)


def tour_task(env_name: str, kicks: int, seed: int) -> dict:
    return best_tour(load_env(env_name).graph, kicks=kicks, seed=seed)


def _run_label(spec) -> str:
    t = spec.tag
    if t[0] == "fig4d":
        return f"Fig. 4d {t[1]} r={t[2]} placement {t[3]}"
    if t[0] == "fig4c":
        return f"Fig. 4c {t[1]}"
    if t[0] == "hwphys":
        return f"robot experiment on the floor {t[1]} {t[3]} mm/s seed {t[2]}"
    if t[0] == "hwlayout":
        return f"robot experiment, layout hw16:{t[3]} {t[1]} seed {t[2]}"
    return f"robot experiment {t[2]} {t[1]} move {t[4]} seed {t[3]}"


def _patrol_tasks(specs) -> list[Task]:
    tasks = []
    for s in specs:
        env = load_env(s.env)
        cost = s.rounds * ((env.robots or env.n) + s.patrollers_at(s.rounds)) / ROBOT_ROUNDS_PER_S
        if s.cruise_mms is not None:  # the floor: about 6 us a patroller-round more
            cost += s.rounds * s.patrollers_at(s.rounds) * 6e-6
        tasks.append(Task(s.tag, patrol_run, (s,), cost, _run_label(s)))
    return tasks


def build_tasks(plan: Plan) -> list[Task]:
    p193, hw = load_env("paper193"), load_env("hardware16")
    specs = (fig4c.specs(plan) + fig4d.specs(plan, p193.n) + hardware.specs(plan, hw)
             + hwphysics.fit_specs(plan))
    tasks = _patrol_tasks(specs)
    for p in WORST_POLICIES:
        tasks.append(Task(("growth", p), worstcases.growth_task, (p, tuple(plan.growth_ks)), 0.05, f"growth {p}"))
        tasks.append(Task(("search", p), worstcases.search_task,
                          (p, plan.search_triangles, plan.search_evals, plan.seed, plan.search_objective),
                          plan.search_evals * 1e-3, f"worst-case search {p}"))
    tasks.append(Task(("growth-long", "lfv-v"), worstcases.growth_task,
                      ("lfv-v", tuple(plan.growth_ks), worstcases.LONG_WINDOW), 0.2, "growth lfv-v, long window"))
    tasks.append(Task(("tour",), tour_task, ("paper193", plan.tsp_kicks, plan.seed), plan.tsp_kicks * 7e-3,
                      "offline tour"))
    return tasks


def env_facts(env) -> dict:
    out = {"name": env.name, "triangles": env.n, "mapping_robots": env.robots, "dual_edges": env.graph.m,
           "dual_diameter": env.dual_diameter()}
    if env.has_mesh:
        out["longest_side_m"] = float(mesh.side_lengths(env.points, env.triangles).max())
        out["min_angle_deg"] = float(mesh.angles_deg(env.points, env.triangles).min())
        ext = env.points.max(axis=0) - env.points.min(axis=0)
        out["extent_m"] = [float(ext[0]), float(ext[1])]
    if env.region is not None:
        out["holes"] = len(getattr(env.region, "holes", []) or [])
    return out


#: what a run writes into its directory that says a report is there
PRODUCTS = ("report.md", "results.json")


def run_paper(outdir: str = "out/paper", quick: bool = False, scheduler="local", seed: int = 0,
              command: str | None = None, progress: bool | None = None, force: bool = False) -> PaperResult:
    """scheduler: where the tasks run (tripatrol.engine: "serial", "local",
    "local:N", "tcp://HOST:PORT", or a Scheduler).  A directory that holds
    a report already is refused (before anything runs) unless `force`."""
    t0 = time.monotonic()
    plan = make_plan(quick=quick, seed=seed)
    sched = parse_scheduler(scheduler) if isinstance(scheduler, str) else scheduler
    if command is None:
        command = "tripatrol experiment paper -o " + outdir + (" --quick" if quick else "") + \
                  f" --scheduler {sched} --seed {seed}"
    if not force and os.path.isdir(outdir):
        for name in PRODUCTS:
            outputs.check(os.path.join(outdir, name), what="the report's")
    try:
        os.makedirs(outdir, exist_ok=True)
        probe = os.path.join(outdir, ".tripatrol-write-test")
        open(probe, "w").close()
        os.remove(probe)
    except OSError as e:
        raise TripatrolError(f"cannot write to the output directory {outdir}: {e.strerror or e}") from None
    tasks = build_tasks(plan)  # builds (and caches) the environments before any worker starts
    # the robot experiment's sampled layouts run after the rest, at the speed
    # the first batch fits; their number is known now (the bar counts both)
    n_layout = len(hwphysics.layout_specs(plan, plan.hw_cruise_grid[0]))
    bar = Progress(len(tasks) + n_layout, "experiment paper" + (" --quick" if quick else ""), enabled=progress)
    try:
        with open_pool(sched) as pool:
            jobs = pool.workers
            res = run_tasks(pool, tasks, bar)
            cruise = hwphysics.fit(plan, res)["fit"]["cruise_mms"]
            lay = run_tasks(pool, _patrol_tasks(hwphysics.layout_specs(plan, cruise)), bar)
    finally:
        bar.close()
    run_time = time.monotonic() - t0

    p193, hw = load_env("paper193"), load_env("hardware16")
    tour = res[("tour",)]
    M = {"paper193": env_facts(p193), "hardware16": env_facts(hw)}
    M["paper193_diameter"] = M["paper193"]["dual_diameter"]
    M["tour"] = {k: v for k, v in tour.items()}
    M["fig4c"] = fig4c.analyse(plan, res, p193)
    M["fig4d"] = fig4d.analyse(plan, res, p193, tour)
    M["hardware"] = hardware.analyse(plan, res, hw)
    M["hardware_physics"] = hwphysics.analyse(plan, res, lay)
    M["worst"] = worstcases.analyse(plan, {p: res[("growth", p)] for p in WORST_POLICIES},
                                    {p: res[("search", p)] for p in WORST_POLICIES}, outdir,
                                    long_growth=res[("growth-long", "lfv-v")])
    outcomes = [v for k, v in list(res.items()) + list(lay.items())
                if k[0] in ("fig4c", "fig4d", "hardware", "hwphys", "hwlayout")]
    M["backend"] = sorted({o.backend for o in outcomes})
    M["runs"] = {"patrol_runs": len(outcomes), "robot_rounds": int(sum(
        o.spec.rounds * ((load_env(o.spec.env).robots or 0) + o.spec.patrollers_at(o.spec.rounds))
        for o in outcomes)), "run_seconds": float(sum(o.elapsed for o in outcomes)),
        "tasks": len(tasks) + n_layout, "wall_seconds_tasks": run_time}
    M["plan"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in plan.__dict__.items()}
    M["paper"] = PAPER
    rows = claims_mod.evaluate(M)

    figs = {"fig4c": "fig4c.png", "fig4b": "fig4b-trace.png", "fig4d": "fig4d.png", "hardware": "hardware.png",
            "worst": "worstcases.png", "tour": "tour.png"}
    path = lambda k: os.path.join(outdir, figs[k])
    plots.fig4c(M["fig4c"], path("fig4c"))
    per = M["fig4c"]["policies"]["lfv-e"]["period"]
    walk = per.get("cycle") or res[("fig4c", "lfv-e")].walk(0, 0, plan.fig4c_additions[0][0])[-p193.n:].tolist()
    plots.walk(p193, walk, path("fig4b"),
               f"Fig. 4b re-run: LFV-e, one robot, the settled walk ({len(walk)} moves"
               + (", one period)" if per.get("cycle") else ", no period found: the last n moves)"), jitter=0.08)
    plots.fig4d(M["fig4d"], tour["length"], path("fig4d"))
    plots.hardware(M["hardware"], PAPER["hardware"], path("hardware"))
    plots.worstcases(M["worst"], path("worst"))
    plots.walk(p193, tour["walk"], path("tour"),
               f"offline tour: a closed walk of {tour['length']} moves through all {p193.n} triangles")
    elapsed = time.monotonic() - t0
    meta = report.meta(command=command, plan=plan, jobs=jobs, elapsed=elapsed, backend=M["backend"])
    M["meta"] = meta
    rep = os.path.join(outdir, "report.md")
    report.write(rep, M, rows, figs)
    out_json = os.path.join(outdir, "results.json")
    outputs.write(out_json, json.dumps({"measurements": M, "claims": rows}, default=numpy_default,
                                       indent=1).encode("utf-8"))
    return PaperResult(outdir=outdir, report=rep, results=out_json, claims=rows, measurements=M,
                       elapsed=elapsed)
