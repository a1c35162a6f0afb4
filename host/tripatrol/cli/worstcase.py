"""`tripatrol worstcase`: search for duals of triangulations that a policy
patrols badly, and save the worst found as an environment file."""
from __future__ import annotations

from .. import argtypes
from ..env import save_env
from ..errors import TripatrolError
from ..outputs import check
from ..policies import POLICIES
from ..worstcase.search import best_of_size, result_env, search
from ._output import add_force, print_fields, print_json, print_table


def register(sub) -> None:
    p = sub.add_parser("worstcase", help="search for bad instances of a policy",
                       description="Search duals of triangulations of N triangles (exhaustively "
                                   "over sub-triangulations of small templates, then by local search: "
                                   "perturb robots, flip sides, swap a triangle for another, move the "
                                   "start) for the largest maximum refresh time after the first cover "
                                   "C, measured over (C, C + 8 n d]. Prints the worst found, normalised "
                                   "by n and by n*d, and saves it with -o; `tripatrol sim --env FILE "
                                   "--policy P --starts S --steps T --window A:B` with the saved "
                                   "values reproduces the score. With --up-to, every size from 2 to N "
                                   "is searched and the best of each size is listed (the normalised "
                                   "objectives favour the smallest sizes).")
    p.add_argument("--policy", required=True, metavar="P", help=f"patrol policy: {', '.join(POLICIES)}")
    p.add_argument("--triangles", required=True, type=argtypes.positive_int, metavar="N",
                   help="triangles of the instances searched (with --up-to: the largest)")
    p.add_argument("--up-to", action="store_true",
                   help="search every size from 2 to N triangles; list the best of each size and "
                        "save the best of size N")
    p.add_argument("--budget", type=argtypes.positive_float, default=10.0, metavar="SECONDS",
                   help="time budget (default 10)")
    p.add_argument("--seed", type=argtypes.seed, default=0, help="seed of the search (default 0)")
    p.add_argument("--objective", choices=("nd", "n", "raw"), default="nd",
                   help="maximise max refresh / (n*d) (default), / n, or the raw value")
    p.add_argument("--robots", type=argtypes.positive_int, default=1, help="patrolling robots (default 1)")
    p.add_argument("--max-evals", type=argtypes.positive_int, metavar="E",
                   help="also stop after E scored instances (a budget that does not depend on speed)")
    p.add_argument("-o", "--output", metavar="FILE.json", help="save the worst instance as an environment file")
    add_force(p, "FILE.json")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    if not args.budget > 0:
        raise TripatrolError(f"--budget must be positive (got {args.budget})")
    if args.output:
        check(args.output, args.force)
    res = search(args.policy, args.triangles, budget=args.budget, seed=args.seed,
                 objective=args.objective, robots=args.robots, max_evals=args.max_evals,
                 exact=not args.up_to)
    if args.up_to:
        res = best_of_size(res, args.triangles)
    env = result_env(res)
    w = env.extra["worstcase"]
    if args.output:
        save_env(env, args.output)
    if args.json:
        out = dict(w)
        out["file"] = args.output
        print_json(out)
        return 0
    a, b = w["window"]
    print_fields([
        ("policy", w["policy"]),
        ("worst found", f"max refresh {w['max_refresh']} over ({a}, {b}] after cover at {w['cover_time']}"),
        ("instance", f"{w['n']} triangles, dual diameter {w['dual_diameter']} ({w['origin']})"),
        ("max refresh / n", w["per_n"]),
        ("max refresh / (n*d)", w["per_nd"]),
        ("2*n*d (VAW bound)", w["vaw_bound_2nd"]),
        ("starts", ",".join(map(str, w["starts"]))),
        ("searched", f"{w['evaluations']} instances in {w['searched']['elapsed']} s; " + _exhaustive(w)),
    ])
    if args.up_to:
        print()
        print(f"the best of each size (by the objective, {args.objective}):")
        print_table(["triangles", "dual diameter", "max refresh", "max refresh / n", "max refresh / (n*d)"],
                    [[int(k), v["d"], v["max_refresh"], v["max_refresh"] / int(k), v["per_nd"]]
                     for k, v in w["searched"]["best_by_size"].items()])
    if args.output:
        print(f"wrote {args.output}; reproduce with: tripatrol sim --env {args.output} --policy {w['policy']} "
              f"--starts {','.join(map(str, w['starts']))} --steps {w['steps']} --window {a}:{b}")
    return 0


def _exhaustive(w: dict) -> str:
    s = w["searched"]
    ex = s["exhaustive"]
    if not s.get("exact"):
        return f"exhaustive complete up to {ex['complete_up_to']} triangles"
    n = s["max_triangles"]
    fit = [k for k, t in ex["templates"].items() if t["triangles"] >= n]
    if not fit:
        return f"local search only (no small template holds {n} triangles)"
    done = ex["complete_up_to"] >= n
    return f"every {n}-triangle sub-region of {', '.join(fit)} " + \
        ("scored" if done else "not all scored (budget)")
