"""`tripatrol replay LOG|DIR`: re-run what a recorded robot experienced
through the same C core, and say whether it does the same (exit 0), where
it first does not (exit 1), or that it does the same as far as a log that
is not whole goes (exit 3: no verdict on the whole recording)."""
from __future__ import annotations

import os
import re
import sys

from .. import argtypes
from ..engine import SCHEDULERS
from ..env import resolve
from ..env.draw import _check_path, draw_env
from ..errors import TripatrolError
from ..policies import POLICIES
from ..replay.batch import replay_files
from ..replay.experiment import reconstruct
from ..replay.run import SETTABLE
from ..replay.runs import NO_RUN, one_run
from ._output import add_force, print_json, print_table

#: exit statuses (2 is bad input, as everywhere)
EXIT_IDENTICAL, EXIT_DIVERGES, EXIT_INCOMPLETE = 0, 1, 3
EPILOG = ("exit status: 0 every robot replayed identical over its whole log; 1 a robot diverges (with "
          "--policy or --set: decides differently); 3 identical as far as the logs go, but a log is not "
          "whole (cut, damaged, records lost, no end of stream, or the replay stopped at a round whose "
          "records were lost): the verdict covers only what the log holds, said on stderr and in --json "
          "(\"complete\": false, \"incomplete\": [why]); 2 bad input (a directory mixing two runs' "
          "recordings, --env of another environment than the recording's, --from past the end, ...).")


def register(sub) -> None:
    p = sub.add_parser("replay", help="re-run a recorded robot through the C core, to the first divergence",
                       epilog=EPILOG,
                       description="Rebuild a recorded robot from its black box's snapshot, feed it the "
                                   "messages it heard, round by round, through the same C core the robot "
                                   "runs, and compare everything it sends and reports with the recording. "
                                   "LOG is one robot's log file (tripatrol log capture, tripatrol sim "
                                   "--emulate --record); DIR replays every file in it, the recordings "
                                   "of one run (refused when they say they are of two).")
    p.add_argument("log", metavar="LOG|DIR", help="a log file, or a directory of them")
    p.add_argument("--robot", type=argtypes.c_int("uint16_t", high=65534), metavar="ID",
                   help="the robot to replay (needed when a file holds several)")
    p.add_argument("--from", dest="start", type=argtypes.nonnegative_int, metavar="ROUND",
                   help="start at this round (from the last snapshot at or before it)")
    p.add_argument("--to", dest="stop", type=argtypes.nonnegative_int, metavar="ROUND",
                   help="stop after this round")
    p.add_argument("--policy", choices=POLICIES, metavar="P",
                   help=f"what-if: the robot decides by policy P instead ({', '.join(POLICIES)}); "
                        "reports where it would have decided differently")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="settings",
                   help="what-if: change a setting of the robot's configuration, e.g. nbr_timeout=6 "
                        f"(repeatable; KEY: {', '.join(SETTABLE)})")
    p.add_argument("--env", metavar="NAME|FILE",
                   help="DIR: the experiment's environment: its refresh times are then over all its "
                        "triangles, and -o can draw it")
    p.add_argument("--window", type=argtypes.window, metavar="A:B",
                   help="DIR: measure refresh times over rounds (A, B] (default: the whole run)")
    p.add_argument("-o", "--output", metavar="FILE.png",
                   help="DIR: a heat map of the region, each triangle coloured by its maximum "
                        "refresh time as reconstructed from the logs (needs --env)")
    add_force(p, "FILE.png")
    p.add_argument("--scheduler", type=argtypes.scheduler, metavar="S",
                   help=f"DIR: where the files are replayed, one task a file: {SCHEDULERS}, as for "
                        "`tripatrol sweep` (dask); by default a process of this machine per CPU, without "
                        "dask")
    p.add_argument("--json", action="store_true", help="print the verdict(s) as JSON")
    p.set_defaults(func=run)


def _natural(name: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def _files(path: str) -> list[str]:
    if os.path.isdir(path):
        files = [os.path.join(path, f) for f in sorted(os.listdir(path), key=_natural) if f.endswith(".mcap")]
        if not files:
            raise TripatrolError(f"{path}: no .mcap log files in it")
        return files
    if not os.path.exists(path):
        raise TripatrolError(f"{path}: no such file or directory")
    return [path]


def _one_run(where: str, files: list, env, env_name):
    """replay.runs.one_run, its warning on stderr."""
    run = one_run(where, files, env, env_name)
    if run is None:
        print(f"tripatrol: warning: {where}: {NO_RUN}", file=sys.stderr)
    return run


def _settings(items) -> dict:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out[key.strip()] = int(value, 0)
        except ValueError:
            raise TripatrolError(f"--set {item}: give KEY=VALUE with an integer value") from None
    return out


def run(args) -> int:
    is_dir = os.path.isdir(args.log)
    if not is_dir and (args.env or args.output or args.window):
        raise TripatrolError("--env, --window and -o are for a directory of an experiment's logs")
    if args.output and not args.env:
        raise TripatrolError("-o draws the region: give its environment with --env")
    env = None
    if args.env:
        env = resolve(args.env)
    if args.output:
        _check_path(args.output, force=args.force)
    files = _files(args.log)
    run = _one_run(args.log, files, env, args.env) if is_dir else None
    replayed = replay_files(files, robot=args.robot, start=args.start, stop=args.stop, policy=args.policy,
                            settings=_settings(args.settings), scheduler=args.scheduler)
    verdicts = [r.verdict for r in replayed]
    for v in verdicts:
        if not v.complete:
            print(f"tripatrol: warning: {v.path}: robot {v.robot}'s log is incomplete ("
                  + "; ".join(v.incomplete) + "): the verdict covers only the rounds it holds", file=sys.stderr)
    ex = None
    if is_dir:
        try:
            ex = reconstruct([r.trace for r in replayed if r.trace is not None],
                             n=env.n if env is not None else None, window=args.window)
        except TripatrolError as e:
            if args.output or args.env or args.window:
                raise
            ex = str(e)
        cut = sorted(r.verdict.robot for r in replayed if not r.tape_complete)
        if cut and not isinstance(ex, str):
            ex.notes.append(f"rebuilt from incomplete logs (robot{'s' if len(cut) > 1 else ''} "
                            f"{', '.join(map(str, cut))}): the trajectories and refresh times may miss "
                            "what those logs lost")
    if args.output and ex is not None and not isinstance(ex, str):
        draw_env(env, args.output, heat=ex.per_triangle_max_refresh,
                 title=f"from the logs: max refresh in ({ex.window[0]}, {ex.window[1]}]")
    status = (EXIT_DIVERGES if not all(v.identical for v in verdicts)
              else EXIT_INCOMPLETE if not all(v.complete for v in verdicts) else EXIT_IDENTICAL)
    verdict = {EXIT_DIVERGES: "diverges", EXIT_INCOMPLETE: "incomplete", EXIT_IDENTICAL: "identical"}[status]
    if args.json:
        if not is_dir:
            print_json(verdicts[0].to_dict())
        else:
            d = {"robots": [v.to_dict() for v in verdicts], "verdict": verdict,
                 "identical": status == EXIT_IDENTICAL, "complete": all(v.complete for v in verdicts),
                 "run": run}
            d["experiment"] = ex.to_dict() if ex is not None and not isinstance(ex, str) else None
            print_json(d)
    else:
        for v in verdicts:
            _print(v)
        if len(verdicts) > 1:
            print("\n" + _final_line(verdicts))
        if isinstance(ex, str):
            print(f"experiment: not reconstructed: {ex}")
        elif ex is not None:
            _print_experiment(ex, args.output)
    return status


def _final_line(verdicts) -> str:
    """The directory's verdict, which reads as a clean one only when it is."""
    n = len(verdicts)
    same = sum(v.identical for v in verdicts)
    cut = [v.robot for v in verdicts if not v.complete]
    line = f"{same} of {n} robots identical"
    if cut:
        line += (f" as far as their logs go; {len(cut)} log{'s' if len(cut) > 1 else ''} "
                 f"INCOMPLETE (robot{'s' if len(cut) > 1 else ''} {', '.join(map(str, cut[:10]))}"
                 f"{', ...' if len(cut) > 10 else ''}): no verdict on the whole recording")
    return line


def _print_experiment(ex, picture) -> None:
    a, b = ex.window
    mean = "-" if ex.mean_refresh is None else f"{ex.mean_refresh:.1f} rounds"
    k = len(ex.patrollers)
    print(f"\nthe experiment, from the logs: {k} patroller{'s' if k != 1 else ''}, {ex.rounds} rounds, "
          f"{int(ex.visits.sum())} visits of {ex.n} triangles")
    print(f"  max refresh {ex.max_refresh} rounds, mean {mean}, over ({a}, {b}]")
    for rid, tr in sorted(ex.patrollers.items()):
        path = " ".join(str(t) for _, t in tr[:12]) + (" ..." if len(tr) > 12 else "")
        print(f"  patroller {rid}: {len(tr)} triangles entered: {path}")
    for note in ex.notes:
        print(f"  ({note})")
    if picture:
        print(f"  heat map: {picture}")


def _print(v) -> None:
    what = f"robot {v.robot}"
    if v.whatif:
        label = ", ".join(f"policy {x}" if k == "policy" else f"{k}={x}" for k, x in v.whatif.items())
        if v.identical:
            cut = "" if v.complete else f"; the log is INCOMPLETE: {'; '.join(v.incomplete)}"
            print(f"what-if {label}: robot {v.robot} decides the same in all "
                  f"{v.rounds} rounds ({v.first_round}..{v.last_round}){cut}")
            return
        print(f"what-if {label}: robot {v.robot} goes differently in "
              f"{v.differing_rounds} of {v.rounds} rounds, first at round {v.first_divergence.round} "
              "(its inputs stay the recorded ones)")
        if v.decisions:
            print_table(["round", "recorded", "with " + label],
                        [[r, "; ".join(e) or "-", "; ".join(g) or "-"] for r, e, g in v.decisions[:20]])
            if len(v.decisions) > 20:
                print(f"... and {len(v.decisions) - 20} more rounds with other decisions")
        return
    if v.identical:
        tail = f" ({v.first_round}..{v.last_round})" if v.rounds else ""
        if v.complete:
            print(f"replayed {v.rounds} rounds of {what}: identical{tail}")
        else:
            print(f"replayed {v.rounds} rounds of {what}: identical{tail} as far as the log goes; "
                  f"the log is INCOMPLETE: {'; '.join(v.incomplete)}")
        return
    d = v.first_divergence
    print(f"replayed {v.rounds} rounds of {what}: diverges at round {d.round}", file=sys.stdout)
    for line in d.what:
        print(f"  {line}")
    if d.context:
        print("  the rounds before, as recorded:")
        for c in d.context:
            ev = f"; events: {', '.join(c['events'])}" if c["events"] else ""
            print(f"    round {c['round']}: heard {c['messages']}; sent {c['output']}{ev}")
