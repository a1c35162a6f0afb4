"""Re-record the replay regression corpus on purpose (`make replay-bless`).

Each entry of tests/replay/corpus.json is an emulated experiment; it is
recorded anew into tests/replay/NAME/ with the current core, and
tests/replay/SUMMARY.txt is rewritten: per file and robot, the rounds it
holds, a digest of everything the robot sent and reported (its OUTPUT
and EVENT records) and the run the file says it is of (its environment and
protocol; not its id, new at each recording).  Commit the files with the
summary: its diff shows what the change to the core changed.  An entry
with `--qemu` runs that robot's real image under QEMU (`make qemu-image`
first; `make replay-bless` does).
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(os.path.dirname(HERE), "tests", "replay")


def summary_lines(root: str = CORPUS) -> list[str]:
    """One line per recorded robot of every .mcap file under root."""
    from tripatrol.logs.mcapio import read_log
    from tripatrol.replay import read_tape, robots_in
    lines = []
    for dirpath, _, files in sorted(os.walk(root)):
        for f in sorted(files, key=_natural):
            if not f.endswith(".mcap"):
                continue
            path = os.path.join(dirpath, f)
            log = read_log(path)
            run = log.metadata.get("tripatrol.run")
            said = (f"; run of {run.get('env')} (digest {run.get('env_digest')}), protocol "
                    f"{run.get('protocol_hash')}" if run else "; says no run")
            for rid in robots_in(log):
                tape = read_tape(log, rid)
                h = hashlib.sha256()
                for r in tape.rounds:
                    for raw in r.events + [r.output or b""]:
                        h.update(raw)
                rel = os.path.relpath(path, root)
                first = tape.rounds[0].round if tape.rounds else None
                last = tape.rounds[-1].round if tape.rounds else None
                lines.append(f"{rel} robot {rid}: {len(tape.rounds)} rounds ({first}..{last}), "
                             f"{len(tape.snapshots)} snapshots, outputs {h.hexdigest()[:16]}{said}")
    return lines


def _natural(name: str):
    import re
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def bless(root: str = CORPUS) -> None:
    import contextlib
    import io
    import tempfile

    from tripatrol.cli import main
    with open(os.path.join(root, "corpus.json"), encoding="utf-8") as f:
        corpus = json.load(f)
    for e in corpus["entries"]:
        out = os.path.join(root, e["name"])
        argv = ["sim", "--emulate", "--record-robots", e["robots"], *e["args"]]
        print("tripatrol " + " ".join(argv[:2] + ["--record", os.path.relpath(out)] + argv[2:]), flush=True)
        with tempfile.TemporaryDirectory() as tmp:
            fresh = os.path.join(tmp, e["name"])
            with contextlib.redirect_stdout(io.StringIO()):
                rc = main(argv[:2] + ["--record", fresh] + argv[2:])
            if rc != 0:
                raise SystemExit(f"replay-bless: {e['name']} failed")
            # a file whose robot does the same is kept as it was (the new one
            # differs only in its times), so the corpus changes where the core did
            same = os.path.isdir(out) and summary_lines(fresh) == summary_lines(out) and \
                sorted(os.listdir(fresh)) == sorted(os.listdir(out))
            if same:
                print(f"  unchanged: {e['name']}")
            else:
                shutil.rmtree(out, ignore_errors=True)
                shutil.copytree(fresh, out)
                print(f"  re-recorded: {e['name']}")
    with open(os.path.join(root, "SUMMARY.txt"), "w", encoding="utf-8") as f:
        f.write("# what the replay corpus holds (tools/replay_bless.py); a re-bless that changes a\n"
                "# line changed what that robot does\n")
        f.write("\n".join(summary_lines(root)) + "\n")
    print(f"replay-bless: {os.path.relpath(os.path.join(root, 'SUMMARY.txt'))} rewritten")


if __name__ == "__main__":
    sys.exit(bless())
