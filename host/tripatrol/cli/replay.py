"""`tripatrol replay LOG|DIR`: re-run what a recorded robot experienced
through the same C core, and say whether it does the same (exit 0) or
where it first does not (exit 1)."""
from __future__ import annotations

import os
import sys

from . import _args
from ._output import print_json, print_table
from ..errors import TripatrolError


def register(sub) -> None:
    from ..policies import POLICIES
    p = sub.add_parser("replay", help="re-run a recorded robot through the C core, to the first divergence",
                       description="Rebuild a recorded robot from its black box's snapshot, feed it the "
                                   "messages it heard, round by round, through the same C core the robot "
                                   "runs, and compare everything it sends and reports with the recording. "
                                   "LOG is one robot's log file (tripatrol log capture, tripatrol sim "
                                   "--emulate --record); DIR replays every file in it. Exit status 0: "
                                   "identical; 1: a divergence (or, with --policy, a different decision); "
                                   "2: an error.")
    p.add_argument("log", metavar="LOG|DIR", help="a log file, or a directory of them")
    p.add_argument("--robot", type=_args.c_int("uint16_t", high=65534), metavar="ID",
                   help="the robot to replay (needed when a file holds several)")
    p.add_argument("--from", dest="start", type=_args.nonnegative_int, metavar="ROUND",
                   help="start at this round (from the last snapshot at or before it)")
    p.add_argument("--to", dest="stop", type=_args.nonnegative_int, metavar="ROUND",
                   help="stop after this round")
    p.add_argument("--policy", choices=POLICIES, metavar="P",
                   help=f"what-if: the robot decides by policy P instead ({', '.join(POLICIES)}); "
                        "reports where it would have decided differently")
    p.add_argument("--json", action="store_true", help="print the verdict(s) as JSON")
    p.set_defaults(func=run)


def _files(path: str) -> list[str]:
    if os.path.isdir(path):
        files = sorted(os.path.join(path, f) for f in os.listdir(path) if f.endswith(".mcap"))
        if not files:
            raise TripatrolError(f"{path}: no .mcap log files in it")
        return files
    if not os.path.exists(path):
        raise TripatrolError(f"{path}: no such file or directory")
    return [path]


def _replay_file(path, args, proto):
    from ..logs.mcapio import read_log
    from ..replay.run import replay
    from ..replay.tape import read_tape, robots_in
    log = read_log(path)
    robots = [args.robot] if args.robot is not None else robots_in(log)
    if args.robot is None and not robots:
        read_tape(log)  # raises the one-line reason
    out = []
    for rid in robots:
        tape = read_tape(log, rid)
        out.append(replay(tape, start=args.start, stop=args.stop, policy=args.policy, proto=proto))
    return out


def run(args) -> int:
    from ..protocol import load
    proto = load()
    verdicts = []
    for path in _files(args.log):
        verdicts.extend(_replay_file(path, args, proto))
    if args.json:
        print_json(verdicts[0].to_dict() if len(verdicts) == 1 and not os.path.isdir(args.log)
                   else {"robots": [v.to_dict() for v in verdicts],
                         "identical": all(v.identical for v in verdicts)})
    else:
        for v in verdicts:
            _print(v)
        if len(verdicts) > 1:
            same = sum(v.identical for v in verdicts)
            print(f"\n{same} of {len(verdicts)} robots identical")
    return 0 if all(v.identical for v in verdicts) else 1


def _print(v) -> None:
    what = f"robot {v.robot}"
    if v.whatif:
        if v.identical:
            print(f"what-if policy {v.whatif['policy']}: robot {v.robot} decides the same in all "
                  f"{v.rounds} rounds ({v.first_round}..{v.last_round})")
            return
        print(f"what-if policy {v.whatif['policy']}: robot {v.robot} goes differently in "
              f"{v.differing_rounds} of {v.rounds} rounds, first at round {v.first_divergence.round} "
              "(its inputs stay the recorded ones)")
        if v.decisions:
            print_table(["round", "recorded", "with " + v.whatif["policy"]],
                        [[r, "; ".join(e) or "-", "; ".join(g) or "-"] for r, e, g in v.decisions[:20]])
            if len(v.decisions) > 20:
                print(f"... and {len(v.decisions) - 20} more rounds with other decisions")
        return
    if v.identical:
        tail = f" ({v.first_round}..{v.last_round})" if v.rounds else ""
        cut = f"; stopped at a round whose records were lost" if v.skipped else ""
        print(f"replayed {v.rounds} rounds of {what}: identical{tail}{cut}")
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
