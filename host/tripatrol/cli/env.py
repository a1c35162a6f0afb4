"""`tripatrol env ...`: build, check, save, load and draw environments."""
from __future__ import annotations

import os

import numpy as np

from .. import argtypes, outputs
from ..env import Region, build_region_env, check_ownership, list_names, mesh, resolve, save_env
from ..env.draw import _check_path, draw_env, draw_growth
from ..errors import TripatrolError
from ..graph import _read_json
from ..policies import POLICIES
from ..worstcase.growth import MAX_K, MAX_KS, measure_growth, parse_ks
from ._output import add_force, print_fields, print_json, print_table


def register(sub) -> None:
    p = sub.add_parser("env", help="build, check, save and draw environments",
                       description="Environments: triangulated regions and their dual graphs.")
    esub = p.add_subparsers(dest="env_command", metavar="ACTION")
    esub.required = True

    q = esub.add_parser("list", help="the named environments")
    q.set_defaults(func=run_list)

    q = esub.add_parser("build", help="build a named environment or a region file, save it",
                        description="Build NAME (see `tripatrol env list`), triangulate a region file "
                                    '({"outer": [[x, y], ...], "holes": [...], "max_side": L}), or '
                                    "import a patrolling_sim .graph map; print a summary and save "
                                    "the environment file with -o.")
    q.add_argument("source", metavar="NAME|FILE")
    q.add_argument("-o", "--output", metavar="FILE.json", help="write the environment file")
    add_force(q, "FILE.json")
    q.add_argument("--max-side", type=argtypes.positive_float, metavar="L", help="maximum side length (region files)")
    q.add_argument("--min-angle", type=argtypes.positive_float, metavar="DEG",
                   help="minimum angle (region files; default 20)")
    q.set_defaults(func=run_build)

    q = esub.add_parser("info", help="counts, diameter, degrees and the ownership check")
    q.add_argument("source", metavar="NAME|FILE")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.set_defaults(func=run_info)

    q = esub.add_parser("show", help="draw an environment (PNG, SVG or PDF by extension)",
                        description="Draw the triangulation in black, mapping robots as dots, the dual "
                                    "graph in blue and the owners marked (red ticks from each triangle "
                                    "to its owner); --heat colours each triangle by its maximum refresh "
                                    "time from a `tripatrol sim --json` result.")
    q.add_argument("source", metavar="NAME|FILE")
    q.add_argument("-o", "--output", required=True, metavar="FILE.png")
    add_force(q, "FILE.png")
    q.add_argument("--heat", metavar="RESULT.json", help="a `tripatrol sim --json` result on this environment")
    q.add_argument("--dpi", type=argtypes.positive_int, default=150)
    q.set_defaults(func=run_show)

    q = esub.add_parser("growth", help="refresh and cover time against K along a family, with a fitted law",
                        description="Build FAMILY:K for each K, run the policy from the start hint to "
                                    "the first cover C and over (C, C + W], W = 8 n d (n triangles, "
                                    "d the dual diameter), and fit a*K^b and a*c^K to the maximum "
                                    "refresh time and the cover time.")
    q.add_argument("family", metavar="FAMILY", help="chain4 or strip")
    q.add_argument("--policy", required=True, metavar="P", help=f"patrol policy: {', '.join(POLICIES)}")
    q.add_argument("--k", required=True, metavar="A..B",
                   help=f"K values: A..B, A..B:x2 (doubling) or 1,2,4; at most {MAX_KS} values, "
                        f"K <= {MAX_K:,} (each K runs 8 n d steps, about K^2)")
    q.add_argument("--robots", type=argtypes.positive_int, default=1, help="robots (default 1, from the start hint)")
    q.add_argument("--window-factor", type=argtypes.positive_float, metavar="F",
                   help="window after the cover of F * n * d steps (default 8)")
    q.add_argument("-o", "--output", metavar="PLOT.png", help="also plot the measurements and fits")
    add_force(q, "PLOT.png")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.set_defaults(func=run_growth)


# --- actions ----------------------------------------------------------------------

def run_list(args) -> int:
    print_table(["name", "what"], list_names())
    return 0


def _load_region_file(path: str, obj, args):
    region_obj = obj.get("region", obj)
    region = Region.from_json_obj(region_obj, source=path)
    max_side = args.max_side if args.max_side is not None else obj.get("max_side")
    if max_side is None:
        raise TripatrolError(f"{path}: a region needs a maximum side length (\"max_side\" or --max-side)")
    if isinstance(max_side, bool) or not isinstance(max_side, (int, float)):
        raise TripatrolError(f"{path}: \"max_side\" must be a number")
    min_angle = args.min_angle if args.min_angle is not None else obj.get("min_angle", 20.0)
    if isinstance(min_angle, bool) or not isinstance(min_angle, (int, float)):
        raise TripatrolError(f"{path}: \"min_angle\" must be a number")
    name = obj.get("name") or os.path.splitext(os.path.basename(path))[0]
    try:
        return build_region_env(region, float(max_side), float(min_angle), name=str(name))
    except TripatrolError as e:
        raise TripatrolError(f"{path}: {e}") from None


def run_build(args) -> int:
    if args.output:
        outputs.check(args.output, args.force)
    src = args.source
    env = None
    if os.path.exists(src) and src.endswith(".json"):
        obj = _read_json(src)
        if isinstance(obj, dict) and "adjacency" not in obj and ("outer" in obj or "region" in obj):
            env = _load_region_file(src, obj, args)
    if env is None:
        if args.max_side is not None or args.min_angle is not None:
            raise TripatrolError("--max-side and --min-angle apply to region files only")
        env = resolve(src)
    _print_summary(env)
    if args.output:
        save_env(env, args.output)
        print(f"wrote {args.output}")
    return 0


def _print_summary(env) -> None:
    parts = [f"{env.name or 'environment'}: {env.n} triangles", f"{env.graph.m} dual edges"]
    if env.robots is not None:
        parts.insert(1, f"{env.robots} robots")
    print(", ".join(parts))


def env_info(env) -> dict:
    g = env.graph
    hist = np.bincount(g.degrees, minlength=1).tolist()
    info = {
        "name": env.name,
        "triangles": env.n,
        "robots": env.robots,
        "dual_edges": g.m,
        "connected": g.is_connected(),
        "dual_diameter": env.dual_diameter() if g.is_connected() else None,
        "degree_histogram": {str(d): c for d, c in enumerate(hist) if c},
        "max_degree": int(g.degrees.max()),
        "start": env.start,
    }
    if env.has_mesh:
        info["min_angle"] = float(mesh.angles_deg(env.points, env.triangles).min())
        info["longest_side"] = float(mesh.side_lengths(env.points, env.triangles).max())
        info["max_side"] = env.max_side
    if env.region is not None:
        info["holes"] = len(env.region.holes)
        info["area"] = env.region.area
    if env.owners is not None:
        info["ownership_violations"] = check_ownership(env)
    if "worstcase" in env.extra:
        info["worstcase"] = env.extra["worstcase"]
    if "ros" in env.extra:
        info["ros"] = env.extra["ros"]
    return info


def run_info(args) -> int:
    env = resolve(args.source)
    info = env_info(env)
    if args.json:
        print_json(info)
        return 0
    hist = ", ".join(f"{d}: {c}" for d, c in info["degree_histogram"].items())
    rows = [("environment", info["name"] or args.source), ("triangles", info["triangles"])]
    if info["robots"] is not None:
        rows.append(("robots", info["robots"]))
    rows += [("dual edges", info["dual_edges"]),
             ("dual diameter", info["dual_diameter"] if info["connected"] else "- (not connected)"),
             ("degree histogram", hist)]
    if "min_angle" in info:
        side = f"{info['longest_side']:.4g}"
        if info["max_side"] is not None:
            side += f" (bound {info['max_side']:.4g})"
        rows += [("min angle", f"{info['min_angle']:.2f} deg"), ("longest side", side)]
    if "holes" in info:
        rows.append(("holes", info["holes"]))
    if info["start"]:
        rows.append(("start", ",".join(map(str, info["start"]))))
    if "ownership_violations" in info:
        v = info["ownership_violations"]
        rows.append(("ownership", "ok (owners of adjacent triangles are equal or neighbours)" if not v
                     else f"{len(v)} violation(s): {v[0]}"))
    else:
        rows.append(("ownership", "not recorded"))
    if "worstcase" in info:
        w = info["worstcase"]
        rows.append(("worst case", f"{w.get('policy')} max refresh {w.get('max_refresh')} over "
                                   f"({w.get('window', ['?', '?'])[0]}, {w.get('window', ['?', '?'])[1]}]"))
    print_fields(rows)
    return 0


def _read_heat(path: str, n: int) -> np.ndarray:
    obj = _read_json(path)
    if not isinstance(obj, dict) or "per_vertex_max_refresh" not in obj:
        raise TripatrolError(f"{path}: not a `tripatrol sim --json` result (no \"per_vertex_max_refresh\")")
    vals = obj["per_vertex_max_refresh"]
    if not isinstance(vals, list) or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        raise TripatrolError(f"{path}: \"per_vertex_max_refresh\" must be a list of numbers")
    if len(vals) != n:
        raise TripatrolError(f"{path}: the result has {len(vals)} vertices but the environment has {n} triangles")
    return np.asarray(vals, dtype=np.float64)


def run_show(args) -> int:
    _check_path(args.output, args.dpi, args.force)
    env = resolve(args.source)
    heat = _read_heat(args.heat, env.n) if args.heat else None
    draw_env(env, args.output, heat=heat, dpi=args.dpi)
    print(f"wrote {args.output}")
    return 0


def run_growth(args) -> int:
    ks = parse_ks(args.k)
    if args.output:
        _check_path(args.output, force=args.force)
    if args.window_factor is not None and not args.window_factor > 0:
        raise TripatrolError("--window-factor must be positive")
    g = measure_growth(args.family, args.policy, ks, robots=args.robots, window_factor=args.window_factor)
    if args.output:
        draw_growth(g, args.output)
    if args.json:
        print_json(g.to_dict())
        return 0
    print(f"{args.family}, {args.policy}, {args.robots} robot(s): max refresh over (C, C + W] after "
          f"the first cover C, W = {args.window_factor or 8:g} n d\n")
    print_table(["K", "n", "d", "cover time", "max refresh", "max refresh / n"],
                [[r.k, r.n, r.d, r.cover, r.max_refresh, r.max_refresh / r.n] for r in g.rows])
    print()
    for metric, label in (("max_refresh", "max refresh"), ("cover_time", "cover time")):
        p, e, best = g.fits[metric]
        if best is None:
            print(f"{label}: too few points to fit")
            continue
        other = e if best is p else p
        print(f"{label}: {best.formula()}  ({best.law}; log-squared error {best.sse:.3g}, "
              f"{other.law} {other.formula()} has {other.sse:.3g})")
    if args.output:
        print(f"wrote {args.output}")
    return 0
