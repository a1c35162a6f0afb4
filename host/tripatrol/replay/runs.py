"""Which run a set of recordings is of.

Every file a recorder writes carries a "tripatrol.run" metadata record
(tripatrol.sim.record.run_metadata; `tripatrol log capture --run ID`):
an id of the run, and from the emulator the environment's name and
digest, the policy, the seed and the protocol hash.  A set of files is one
run when they all say the same id; files of two runs (or some saying one
and some none) are refused, as is an environment other than the run's.
"""
from __future__ import annotations

import os
from typing import Optional

from ..errors import TripatrolError
from ..logs.mcapio import iter_mcap
from ..logs.mcaplayout import RUN_METADATA

#: said (on stderr by the CLI) when no file says its run
NO_RUN = ("its files do not say which run they are of (recorded before tripatrol wrote run ids, "
          "or captured without --run): they are taken as one run")


def run_of(path: str) -> Optional[dict]:
    """The "tripatrol.run" metadata of a log file (None when it has none),
    read from the file's start: a recorder writes it before any record."""
    for kind, r in iter_mcap(path):
        if kind == "metadata" and r.name == RUN_METADATA:
            return dict(r.metadata)
        if kind in ("message", "truncated"):
            return None
    return None


def one_run(where: str, files: list, env=None, env_name: str = "") -> Optional[dict]:
    """The run the files are of (its metadata; None when none says one).
    TripatrolError, one line naming the runs and their files, when they
    say two runs; or naming both environments when `env` (an Env) is not
    the run's (by digest)."""
    runs = {f: run_of(f) for f in files}
    groups: dict = {}
    for f, r in runs.items():
        groups.setdefault(r.get("run") if r else None, []).append(os.path.basename(f))
    if len(groups) > 1:
        def one(rid, names):
            r = next(runs[f] for f in files if (runs[f] or {}).get("run") == rid) if rid else None
            what = f"run {rid[:12]} ({r.get('env') or '?'} {r.get('policy', '')} seed {r.get('seed', '?')})" \
                if rid else "no run id"
            shown = ", ".join(names[:2]) + (f", ... {len(names)} files" if len(names) > 2 else "")
            return f"{what}: {shown}"
        raise TripatrolError(f"{where} mixes the recordings of {len(groups)} runs: "
                             + "; ".join(one(k, v) for k, v in groups.items())
                             + ": replay one run's files (record each run into a directory of its own)")
    run = next(iter(runs.values())) if runs else None
    if env is not None and run is not None and run.get("env_digest") and run["env_digest"] != env.digest():
        raise TripatrolError(f"{where} was recorded on {run.get('env') or 'another environment'} "
                             f"({run.get('triangles', '?')} triangles, digest {run['env_digest']}), "
                             f"not on --env {env_name or env.name} ({env.n} triangles, digest {env.digest()}): "
                             "its refresh times would be measured against the wrong region")
    return run
