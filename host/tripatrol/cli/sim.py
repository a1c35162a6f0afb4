"""`tripatrol sim`: run a patrol policy and report refresh times, with the
graph-level kernel (default) or the swarm emulator (`--emulate`)."""
from __future__ import annotations

import json
import sys

from .. import argtypes
from .._core import lib
from ..env import resolve
from ..errors import TripatrolError
from ..graph import load_graph
from ..link.can import check_between_processes
from ..logs.stream import parse_log_stream
from ..outputs import check, open_stream
from ..policies import POLICIES
from ..progress import ProgressBar
from ..sim import emulator, run_graph
from ..sim.emulator import run_emulated
from ..sim.physics import PhysicsConfig
from ..sim.pictures import animate, check_outputs, draw_paths
from ..sim.record import claim_dir, parse_robot_ids
from ._output import print_fields, print_json, print_table

#: progress on stderr once a run has lasted PROGRESS_DELAY seconds: a bar on
#: a terminal, elsewhere a line every PROGRESS_EVERY seconds
PROGRESS_DELAY, PROGRESS_EVERY = 2.0, 60.0


def register(sub) -> None:
    p = sub.add_parser("sim", help="run a patrol policy and measure refresh times",
                       description="Run a patrol policy on a graph with the C kernel, or with "
                                   "--emulate on a whole emulated swarm of firmware cores, and "
                                   "report the refresh times of the window (A, B].")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--graph", metavar="FILE", help='JSON graph file ({"adjacency": [[...], ...]})')
    src.add_argument("--env", metavar="NAME|FILE",
                     help="environment: a name from `tripatrol env list` or an environment file")
    p.add_argument("--policy", required=True, metavar="P",
                   help=f"patrol policy: {', '.join(POLICIES)}")
    who = p.add_mutually_exclusive_group(required=True)
    who.add_argument("--starts", type=argtypes.int_list, metavar="V,V,...",
                     help="start vertex of each robot, e.g. 0,37,74")
    who.add_argument("--robots", type=argtypes.positive_int, metavar="R",
                     help="R robots spread over the vertex ids: robot i starts on floor(i*n/R) "
                          "(at most one robot per vertex: R <= n)")
    p.add_argument("--steps", type=argtypes.positive_int, metavar="N",
                   help="steps to run (kernel; one move a step; at most 4e12 robot steps, "
                        "steps x robots, refused beyond with the largest N that fits)")
    p.add_argument("--rounds", type=argtypes.positive_int, metavar="N",
                   help="rounds to run (--emulate; refused beyond what the arrival log and "
                        "the running time allow, with the largest N that fits)")
    p.add_argument("--window", type=argtypes.window, metavar="A:B",
                   help="measure over the window (A, B] (default 0:N)")
    p.add_argument("--seed", type=argtypes.seed, default=0, help="seed of the random policy (default 0)")
    p.add_argument("--sample-every", type=argtypes.positive_int, metavar="K",
                   help="also record the worst idleness every K steps")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--trace", metavar="FILE",
                   help='kernel: every robot\'s position at every step, JSON lines {"t": T, "positions": [...]}; '
                        'emulator: per patroller the triangles it entered, '
                        '{"patroller": P, "entered": [[ROUND, TRI], ...]}')
    p.add_argument("--force", action="store_true",
                   help="replace the --trace FILE if it exists, and the recordings a --record DIR holds "
                        "(deleted first); without it either is refused")
    emu = p.add_argument_group("emulator (--emulate)")
    emu.add_argument("--emulate", action="store_true",
                     help="run the full swarm emulator (every robot a firmware core) on --env")
    emu.add_argument("--move-rounds", type=emulator.move_rounds, metavar="K",
                     help="rounds a move between triangles takes (default: distance / --speed)")
    emu.add_argument("--speed", type=argtypes.positive_float, default=emulator.DEFAULT_SPEED, metavar="M",
                     help=f"patroller speed in metres per round (default {emulator.DEFAULT_SPEED}: "
                          "10 cm/s at the r-one's 500 ms rounds)")
    emu.add_argument("--loss", type=argtypes.probability, default=0.0, metavar="P",
                     help="independent loss probability of every message at every receiver")
    emu.add_argument("--burst", type=argtypes.burst, metavar="ENTER:LEAVE:LOSS",
                     help="burst loss: per receiver, a bad state entered and left with these "
                          "per-round probabilities, losing LOSS of the messages while in it")
    emu.add_argument("--async", dest="async_rounds", action="store_true",
                     help="unsynchronised rounds: own phase, jittered period and clock per robot")
    emu.add_argument("--add", type=argtypes.add_event, action="append", default=[], metavar="ROUND:COUNT",
                     help="add COUNT patrollers at ROUND (repeatable)")
    emu.add_argument("--kill", type=argtypes.kill_event, action="append", default=[],
                     metavar="ROUND:robot=ID|patroller=ID", help="silence a robot at ROUND (repeatable)")
    emu.add_argument("--log-stream", action="append", default=[], metavar="ROBOT=TARGET",
                     help="serve robot ROBOT's firmware log stream on TARGET: tcp:HOST:PORT (waits "
                          "for a client, see --log-wait), pty (prints its path) or "
                          "can:INTERFACE:CHANNEL (repeatable); read it with `tripatrol log capture`")
    emu.add_argument("--log-wait", type=argtypes.positive_float, default=emulator.LOG_WAIT_SECONDS, metavar="S",
                     help=f"seconds to wait for the readers of every --log-stream before giving up "
                          f"(default {emulator.LOG_WAIT_SECONDS:g})")
    emu.add_argument("--realtime", action="store_true",
                     help="pace the rounds at the r-one's 500 ms (or --round-ms)")
    emu.add_argument("--round-ms", type=argtypes.round_ms, default=500.0, metavar="MS",
                     help="round length for --realtime and the log records (default 500)")
    emu.add_argument("--qemu", action="append", default=[], metavar="ROBOT[,ROBOT...]",
                     help="run these robots (ids as in the environment, or pN for patroller N) "
                          "as the real robot image under QEMU (qemu-system-arm -M lm3s6965evb), "
                          "in lockstep with the world; build the image with `make qemu-image` "
                          "(docs/QEMU.md)")
    emu.add_argument("--qemu-timeout", type=argtypes.positive_float, default=None, metavar="S",
                     help="seconds a QEMU robot may take to answer a round (default 10)")
    emu.add_argument("--physics", action="store_true",
                     help="a floor: the patrollers drive, as r-ones (the navigation controller over the "
                          "r-one's drive train, bump sensors and IR from the geometry); a move lasts as "
                          "long as driving takes (no --move-rounds, no --speed)")
    emu.add_argument("--cruise", type=argtypes.c_int("int16_t", 1), metavar="MM_S",
                     help="with --physics: the patrollers' cruise speed in mm/s (default 150)")
    emu.add_argument("--faults", type=argtypes.faults, metavar="BUMP:LOSE[:ROUNDS]",
                     help="with --physics: per patroller round while moving, the probability of a phantom "
                          "bump and of a corner of the move falling silent for ROUNDS rounds (default 3)")
    emu.add_argument("-o", "--output", metavar="FILE",
                     help="with --physics: draw the driven paths over the triangulation (.png, .svg, .pdf)")
    emu.add_argument("--animate", metavar="FILE",
                     help="with --physics: the patrol over time, triangles coloured by idleness (.gif; "
                          ".mp4 where ffmpeg is installed)")
    emu.add_argument("--record", metavar="DIR",
                     help="record each robot as a lab does: its firmware logger with the black box "
                          "on writes DIR/robot-ID.mcap, each file saying which run it is of (re-run "
                          "it with `tripatrol replay DIR`); a DIR that holds recordings already is "
                          "refused without --force")
    emu.add_argument("--record-robots", metavar="IDS",
                     help="the robots --record records: ids and ranges, e.g. 0,3,10-12 "
                          "(default: every robot, patrollers included)")
    emu.add_argument("--snap-period", type=argtypes.c_int("uint8_t"), default=None, metavar="ROUNDS",
                     help="rounds between the black box's snapshots (default "
                          f"{_snap_period_default()}; 0: only at the start)")
    emu.add_argument("--threads", type=argtypes.c_int("int32_t", 1), default=None, metavar="N",
                     help="threads of the world's step (default: every core; 1: one); the "
                          "results do not depend on it")
    p.set_defaults(func=run)


def _snap_period_default() -> int:
    return int(lib.TP_LOG_DEFAULT_SNAP_PERIOD)


def _open_trace(path: str, force: bool):
    return open_stream(path, force=force, binary=False)


def run(args) -> int:
    if args.emulate:
        return run_emulate(args)
    for flag in ("rounds", "move_rounds", "burst", "threads"):
        if getattr(args, flag) is not None:
            raise TripatrolError(f"--{flag.replace('_', '-')} is for the emulator: add --emulate")
    if args.add or args.kill or args.loss or args.async_rounds or args.log_stream or args.realtime \
            or args.qemu or args.record or args.record_robots or args.physics:
        raise TripatrolError("--add, --kill, --loss, --async, --log-stream, --realtime, --qemu, "
                             "--record and --physics are for the emulator: add --emulate")
    if args.steps is None:
        raise TripatrolError("--steps N is required (or --emulate with --rounds N)")
    if args.env is not None:
        graph = resolve(args.env).graph
    else:
        graph = load_graph(args.graph)
    graph.require_connected()
    if args.robots is not None and args.robots > graph.n:
        raise TripatrolError(f"--robots {args.robots}: the graph has {graph.n} vertices; at most "
                             f"one robot per vertex ({graph.n})")
    trace_file = _open_trace(args.trace, args.force) if args.trace else None
    bar = ProgressBar(args.steps, f"{graph.name or 'graph'} {args.policy}", unit="steps",
                      delay=PROGRESS_DELAY, every=PROGRESS_EVERY)

    def write_rows(t0, rows):
        lines = [json.dumps({"t": t0 + i, "positions": row}) for i, row in enumerate(rows.tolist())]
        trace_file.write("\n".join(lines) + "\n")

    try:
        result = run_graph(graph, args.policy, starts=args.starts, robots=args.robots,
                           steps=args.steps, window=args.window, seed=args.seed,
                           sample_every=args.sample_every,
                           on_positions=write_rows if trace_file else None,
                           progress=bar.update)
    finally:
        bar.close()
        if trace_file:
            trace_file.close()
    if args.json:
        print_json(result.to_dict())
    else:
        a, b = result.window
        print_fields([
            ("graph", graph.name or args.graph or args.env),
            ("policy", result.policy),
            ("n", result.n),
            ("robots", result.robots),
            ("steps", result.steps),
            ("window", f"({a}, {b}]"),
            ("max refresh", f"{result.max_refresh} steps"),
            ("mean refresh", "-" if result.mean_refresh is None else f"{result.mean_refresh:.2f} steps"),
            ("lower bound", f"{result.lower_bound} steps (ceil(n/r), one move a step)"),
            ("ratio", result.ratio),
        ])
    return 0


def run_emulate(args) -> int:

    if args.env is None:
        raise TripatrolError("--emulate needs --env NAME|FILE (robot positions, triangles, owners)")
    if args.rounds is None:
        raise TripatrolError("--emulate needs --rounds N")
    env = resolve(args.env)
    for spec in args.log_stream:  # a CAN stream must reach the capture's process
        _, target = parse_log_stream(spec)
        if target.kind == "can":
            check_between_processes(f"{target.interface}:{target.channel}", "--log-stream")
    if (args.record_robots or args.snap_period is not None) and not args.record:
        raise TripatrolError("--record-robots and --snap-period go with --record DIR")
    physics = _physics(args)
    record_robots = None
    if args.record_robots:
        record_robots = parse_robot_ids(args.record_robots)
    if args.record:
        claim_dir(args.record, args.force)  # before anything runs
    if args.trace:
        check(args.trace, args.force, "--trace")
    bar = ProgressBar(args.rounds, f"{env.name} {args.policy}", unit="rounds", delay=PROGRESS_DELAY,
                      every=PROGRESS_EVERY)
    try:
        result = run_emulated(env, args.policy, starts=args.starts, robots=args.robots,
                              rounds=args.rounds, seed=args.seed, move_rounds=args.move_rounds,
                              speed=args.speed if args.move_rounds is None and not physics else None,
                              loss=args.loss, burst=args.burst, async_rounds=args.async_rounds,
                              threads=args.threads,
                              add=args.add, kill=args.kill, window=args.window,
                              sample_every=args.sample_every, progress=bar.update,
                              log_streams=args.log_stream, realtime=args.realtime,
                              round_ms=args.round_ms, wait_timeout=args.log_wait,
                              announce=lambda text: print(text, file=sys.stderr, flush=True),
                              qemu=args.qemu, qemu_timeout=args.qemu_timeout,
                              record=args.record, record_robots=record_robots,
                              snap_period=args.snap_period, record_force=args.force,
                              physics=physics or False)
    finally:
        bar.close()
    if args.output:
        draw_paths(env, result, args.output)
    if args.animate:
        animate(env, result, args.animate)
    if args.trace:
        with _open_trace(args.trace, args.force) as trace_file:
            for p, entered in sorted(result.trajectories().items()):
                trace_file.write(json.dumps({"patroller": p, "entered": entered}) + "\n")
    if args.json:
        print_json(result.to_dict())
        return 0
    a, b = result.window
    m = result.messages
    rpm = result.rounds_per_move

    def both(rounds, moves, digits=0):
        if rounds is None:
            return "-"
        text = f"{rounds:.{digits}f} rounds"
        return text + (f" = {moves:.1f} moves" if moves is not None else "")

    print_fields([
        ("environment", env.name),
        ("mode", "emulated swarm" + (", unsynchronised rounds" if args.async_rounds else "")),
        ("policy", result.policy),
        ("triangles", result.n),
        ("mapping robots", result.mapping_robots),
        ("patrollers", result.robots),
        ("rounds", result.rounds),
        ("window", f"({a}, {b}]"),
        ("max refresh", both(result.max_refresh, result.max_refresh_moves)),
        ("mean refresh", both(result.mean_refresh, result.mean_refresh_moves, 1)),
        ("lower bound", f"{result.lower_bound} moves (ceil(n/r))"
                        + (f" = {result.lower_bound_rounds:.0f} rounds" if rpm else "")),
        ("pace", f"{rpm:.2f} rounds per move (measured)" if rpm else "no patroller moved twice"),
        ("ratio", f"{result.ratio:.2f} (max refresh / lower bound, in moves)" if result.ratio else "-"),
        ("moves", m["moves"]),
        ("messages sent", f"{m['sent_ir']} IR, {m['sent_radio']} radio"),
        ("deliveries", f"{m['heard']} heard, {m['lost']} lost, {m['inbox_full']} inbox full"),
        ("dropped", ", ".join(f"{k} {v}" for k, v in m["dropped"].items() if v) or "none"),
    ] + ([("QEMU robots", _qemu_summary(result.qemu))] if result.qemu else [])
      + (_physics_fields(result.physics.summary()) if result.physics is not None else [])
      + ([("paths", args.output)] if args.output else []) + ([("animation", args.animate)] if args.animate else [])
      + ([("recorded", f"{len(result.recorded)} robots in {args.record} (tripatrol replay {args.record})")]
         if result.recorded else []))
    if len(result.phases) > 1:
        print()
        print_table(["from round", "to round", "patrollers", "triangles", "max refresh (rounds)",
                     "mean refresh (rounds)", "ceil(n/r) (moves)", "rounds/move", "ceil(n/r) (rounds)"],
                    [[p.start, p.end, p.patrollers, p.triangles, p.max_refresh_rounds,
                      p.mean_refresh_rounds, p.lower_bound_moves, p.rounds_per_move,
                      p.lower_bound_rounds] for p in result.phases])
    return 0


def _physics(args):
    """The floor's configuration from the command line, or None."""
    if not args.physics:
        for flag in ("cruise", "faults", "output", "animate"):
            if getattr(args, flag) is not None:
                raise TripatrolError(f"--{flag} goes with --physics (the patrollers drive)")
        return None
    if args.move_rounds is not None:
        raise TripatrolError("--physics: a move lasts as long as driving takes; drop --move-rounds")
    check_outputs(args.output, args.animate, args.force)
    bump, lose, rounds = args.faults or (0.0, 0.0, 3)
    return PhysicsConfig(cruise_mms=args.cruise, p_bump=bump, p_lose=lose, lose_rounds=rounds,
                         path_every=1 if (args.output or args.animate) else 0)


def _physics_fields(s: dict) -> list:
    e, d, c = s["ended"], s["duration_rounds"], s["counters"]
    corr = s["correlation_with_duration"]
    return [
        ("moves driven", f"{s['moves']}: {e['there']} there, {e['elsewhere']} elsewhere, {e['gave_up']} given up"
                         f" (cruise {s['cruise_mms']} mm/s)"),
        ("move time", "-" if d is None else f"{d['mean']:.1f} rounds (min {d['min']:.1f}, max {d['max']:.1f})"),
        ("path", "-" if s["path_mm"] is None else f"{s['path_mm']['mean']:.0f} mm a move"),
        ("time ~ geometry", ", ".join(f"r = {v:.2f} with {k}" for k, v in corr.items()) or "-"),
        ("contacts", f"{c['bumps']} periods bumped ({c['phantom_bumps']} phantom), {c['lost_frames']} frames "
                     f"of silent corners, {c['outside_rounds']} rounds outside the region"),
    ]


def _qemu_summary(q: dict) -> str:
    """One line: the QEMU robots, their rounds and their largest round."""
    parts = []
    for rid, v in sorted(q.items()):
        ins = v.get("instructions")
        worst = f", <= {int(ins.max())} instructions a round" if ins is not None and len(ins) else ""
        parts.append(f"{rid} ({v['rounds']} rounds{worst})")
    return "; ".join(parts) + " - every round identical to the emulated twin"
