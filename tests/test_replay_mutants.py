"""The replay corpus catches what it must: a core with one small mistake
(a tie broken the other way, a timeout one round longer, the round
counter's arithmetic one off) replays the corpus with a divergence, at the
round stated here.

Each mutant is the repository's C core with one line changed, built by the
package's own build script into a module of another name (at -O0, to
build fast), and the corpus is replayed with it in a fresh interpreter in
which that module stands in for tripatrol._core.
"""
import json
import os
import shutil
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CORPUS = os.path.join(HERE, "replay")

# (file, old text, new text): one line of the core each
MUTANTS = {
    "tie-break": ("firmware/core/src/policy.c",
                  "const int better = key < c->best;",
                  "const int better = key <= c->best;"),  # ties go to the last candidate offered
    "timeout": ("firmware/core/src/neighbours.c",
                "due |= (uint32_t)(tp_age16(now, t->e[i].last) >= timeout) << i;",
                "due |= (uint32_t)(tp_age16(now, t->e[i].last) > timeout) << i;"),  # lost a round later
    "round-counter": ("firmware/core/include/tripatrol/types.h",
                      "return (uint16_t)(now - then);",
                      "return (uint16_t)(now - then + 1u);"),  # every age one round too old
}

# where each mutant first diverges: corpus file -> round (the robot's own
# round numbers; re-recording the corpus moves them: update them with it)
EXPECTED = {
    # an owner with two candidates of equal key picks the other one
    "tie-break": {"hardware16-lfv-e/robot-2.mcap": 14, "hardware16-lfv-e/robot-3.mcap": 34,
                  "paper193-lrv-v-loss-async/robot-90.mcap": 39219},
    # a robot that fell silent is kept one round longer (robot 5 is
    # silenced at round 92 of the world in hardware16-random-kill)
    "timeout": {"hardware16-random-kill/robot-4.mcap": 95, "hardware16-lfv-e/robot-65534.mcap": 8,
                "hardware16-lfv-e/robot-2.mcap": None},
    "round-counter": {"hardware16-lfv-e/robot-2.mcap": 14, "hardware16-lfv-e/robot-65534.mcap": 7,
                      "hardware16-random-kill/robot-4.mcap": 94},
}

REPLAY_ALL = r"""
import importlib.util, json, os, sys
spec = importlib.util.spec_from_file_location("mutant_core", sys.argv[1])
mod = importlib.util.module_from_spec(spec); spec.loader.exec_module(mod)
sys.modules["tripatrol._core"] = mod          # before anything of tripatrol is imported
from tripatrol.logs.mcapio import read_log
from tripatrol.replay import read_tape, replay, robots_in
out = {}
for rel in sys.argv[3:]:
    log = read_log(os.path.join(sys.argv[2], rel))
    for rid in robots_in(log):
        v = replay(read_tape(log, rid))
        out[rel] = None if v.identical else v.first_divergence.round
        break
print(json.dumps(out))
"""


def _build(tmp, name, mutation):
    src = os.path.join(tmp, name)
    # the C core's sources: firmware/, protocol/ and host/'s C (not its
    # package, nor its packaging, which setuptools would read)
    shutil.copytree(os.path.join(ROOT, "firmware"), os.path.join(src, "firmware"))
    shutil.copytree(os.path.join(ROOT, "protocol"), os.path.join(src, "protocol"))
    # the parts list build_core.py reads (mk/parts.mk)
    os.makedirs(os.path.join(src, "mk"))
    shutil.copyfile(os.path.join(ROOT, "mk", "parts.mk"), os.path.join(src, "mk", "parts.mk"))
    shutil.copytree(os.path.join(ROOT, "host"), os.path.join(src, "host"),
                    ignore=shutil.ignore_patterns("tripatrol", "build", "dist", "*.egg-info", "__pycache__",
                                                  "*.so", "pyproject.toml", "setup.py", "MANIFEST.in"))
    rel, old, new = mutation
    path = os.path.join(src, rel)
    text = open(path, encoding="utf-8").read()
    assert text.count(old) == 1, f"{rel}: the line to mutate is not there once"
    open(path, "w", encoding="utf-8").write(text.replace(old, new))
    script = open(os.path.join(ROOT, "host", "build_core.py"), encoding="utf-8").read()
    script = script.replace('"tripatrol._core"', '"mutant_core"').replace('"-O3"', '"-O0"')
    with open(os.path.join(src, "host", "build_core.py"), "w", encoding="utf-8") as f:
        f.write(script)
    # compiled in host/ itself: build_core.py names the separately compiled
    # parts relative to it (setuptools refuses absolute source paths)
    code = ("import sys; sys.argv = ['build_core.py']; ns = {'__file__': sys.argv[0]};"
            "exec(open('build_core.py').read(), ns); print(ns['ffibuilder'].compile(tmpdir='.'))")
    r = subprocess.run([sys.executable, "-c", code], cwd=os.path.join(src, "host"),
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout.strip().splitlines()[-1]


@pytest.fixture(scope="module")
def mutants(tmp_path_factory):
    tmp = str(tmp_path_factory.mktemp("mutants"))
    files = sorted({f for exp in EXPECTED.values() for f in exp})
    out = {}
    for name, mutation in MUTANTS.items():
        so = _build(tmp, name, mutation)
        r = subprocess.run([sys.executable, "-c", REPLAY_ALL, so, CORPUS, *files],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr[-2000:]
        out[name] = json.loads(r.stdout.strip().splitlines()[-1])
    return out


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_a_mutated_core_diverges_where_stated(mutants, name):
    got = mutants[name]
    for rel, round_ in EXPECTED[name].items():
        assert got[rel] == round_, f"{name}: {rel} diverges at {got[rel]}, expected round {round_}"
