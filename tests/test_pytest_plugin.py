"""tripatrol's pytest plugin as a lab's CI uses it (docs/LAB_CI.md).

pytester runs the worked example (host/tripatrol/testing/lab_example.py,
which the doc shows verbatim) in a fresh project without a conftest, so the
fixtures can only come from the plugin the installed package registers
through its pytest11 entry point.  The checks' verdicts are compared with
an independent brute-force count of each triangle's waits.
"""
import importlib.metadata
import re
from pathlib import Path

import numpy as np
import pytest

import tripatrol
import tripatrol.testing
from tripatrol.env import resolve
from tripatrol.replay import Divergence, Verdict
from tripatrol.sim.emulator import run_emulated
from tripatrol.testing import RecordedLogs, assert_all_visited_within, assert_max_refresh_below, assert_replay_identical

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = Path(tripatrol.testing.__file__).with_name("lab_example.py")
DOC = ROOT / "docs" / "LAB_CI.md"
# the failing example: the messages a researcher gets
FAILING = '''
from tripatrol.testing import assert_all_visited_within, assert_max_refresh_below

def test_impossible_bound(tripatrol_swarm):
    assert_max_refresh_below(tripatrol_swarm(rounds=300, record=False), 10)

def test_too_slow(tripatrol_swarm):
    assert_all_visited_within(tripatrol_swarm(rounds=300, record=False), 100, after=20)
'''


@pytest.fixture(scope="module")
def hardware16():
    return resolve("hardware16")


@pytest.fixture(scope="module")
def run300(hardware16):
    """The run of FAILING, made here too: what its messages must say."""
    return run_emulated(hardware16, "lfv-e", robots=1, rounds=300, move_rounds=2)


def _longest_waits(result, after):
    """Brute force: per triangle, the longest wait in rounds s - (its last
    visit before s, or `after`) over the rounds s in (after, end], a visit
    at s ending the wait (visits before `after` do not count)."""
    end, n = result.rounds, result.n
    visited = np.zeros((end + 1, n), dtype=bool)
    for r, _, t in result.arrivals.tolist():
        if after <= r <= end:
            visited[r, t] = True
    worst, last = np.zeros(n, dtype=np.int64), np.full(n, after)
    for s in range(after + 1, end + 1):
        worst = np.maximum(worst, s - last)
        last = np.where(visited[s], s, last)
    return worst


def test_the_entry_point_names_the_plugin():
    eps = importlib.metadata.entry_points()
    eps = eps.select(group="pytest11") if hasattr(eps, "select") else eps.get("pytest11", [])  # Python 3.9
    assert [ep.value for ep in eps if ep.name == "tripatrol"] == ["tripatrol.testing.plugin"]


def test_the_doc_shows_the_example_verbatim():
    doc = DOC.read_text()
    m = re.search(r"<!-- begin host/tripatrol/testing/lab_example.py -->\n```python\n(.*?)```\n"
                  r"<!-- end host/tripatrol/testing/lab_example.py -->", doc, re.S)
    assert m, f"{DOC.name} lost the marked copy of lab_example.py"
    assert m.group(1) == EXAMPLE.read_text(), f"{DOC.name}: the example differs from {EXAMPLE.name}"


def test_the_example_passes_in_a_fresh_project(pytester):
    # a new process: the plugin comes from the installed entry point alone
    pytester.makepyfile(test_swarm=EXAMPLE.read_text())
    res = pytester.runpytest_subprocess("-rs", "-p", "no:cacheprovider")
    res.assert_outcomes(passed=2, skipped=1)
    res.stdout.fnmatch_lines([f"plugins:*tripatrol-{tripatrol.__version__}*",
                              "SKIPPED*no recorded logs to check: give --tripatrol-logs DIR, or set "
                              "tripatrol_logs = DIR in the pytest configuration"])


def test_a_failing_check_names_the_triangle_and_the_rounds(pytester, run300):
    pytester.makepyfile(test_fail=FAILING)
    res = pytester.runpytest("-p", "no:cacheprovider")
    res.assert_outcomes(failed=2)
    per = run300.per_vertex_max_refresh
    worst = int(np.argmax(per))
    res.stdout.fnmatch_lines([f"E*AssertionError: max refresh {run300.max_refresh} rounds is not below 10: "
                              f"the worst triangle is {worst} ({per[worst]} rounds between visits)*"])
    waits = _longest_waits(run300, 20)
    first = int(np.lexsort((np.arange(len(waits)), -waits))[0])
    res.stdout.fnmatch_lines([f"E*AssertionError: {int((waits > 100).sum())} of {run300.n} triangles wait "
                              "more than 100 rounds for a visit in rounds 20..300*",
                              f"E*triangle {first}: {waits[first]} rounds, between its visits at rounds *"])


def _record(where, rounds=60):
    """A lab's recordings: two mapping robots' black boxes."""
    return run_emulated(resolve("hardware16"), "lfv-e", robots=1, rounds=rounds, move_rounds=2,
                        record=str(where), record_robots=[0, 3])


def test_tripatrol_logs_from_the_option_the_ini_setting_or_neither(pytester, monkeypatch):
    pytester.makepyfile(test_swarm=EXAMPLE.read_text())
    _record(pytester.path / "lab-logs")
    only = ["-p", "no:cacheprovider", "-k", "lab_recordings", "-rs"]

    res = pytester.runpytest("--tripatrol-logs", "lab-logs", *only)
    res.assert_outcomes(passed=1, deselected=2)
    res.stdout.fnmatch_lines(["tripatrol: recorded logs in *lab-logs (--tripatrol-logs lab-logs)"])

    # given but missing: an error, not a quiet skip
    res = pytester.runpytest("--tripatrol-logs", "no-such-dir", *only)
    res.assert_outcomes(errors=1, deselected=2)
    res.stdout.fnmatch_lines(["*--tripatrol-logs no-such-dir: *no-such-dir: no such directory*"])

    # the ini setting is relative to its file, wherever pytest starts
    pytester.makeini("[pytest]\ntripatrol_logs = lab-logs\n")
    (pytester.path / "elsewhere").mkdir()
    monkeypatch.chdir(pytester.path / "elsewhere")
    res = pytester.runpytest(str(pytester.path / "test_swarm.py"), *only)
    res.assert_outcomes(passed=1, deselected=2)
    res.stdout.fnmatch_lines(["tripatrol: recorded logs in *lab-logs (tripatrol_logs = lab-logs in tox.ini)"])


def test_recorded_logs_list_files_and_robots(tmp_path):
    _record(tmp_path, rounds=30)
    logs = RecordedLogs(tmp_path)
    assert [p.name for p in logs] == ["robot-0.mcap", "robot-3.mcap"]
    assert list(logs.robots.values()) == [[0], [3]]
    assert [v.robot for v in logs.replay()] == [0, 3]
    assert [v.robot for v in logs.assert_identical(robot=3)] == [3]
    with pytest.raises(AssertionError, match="none of the 2 log files holds black-box records of robot 7"):
        logs.assert_identical(robot=7)


def test_a_divergence_is_told_by_robot_round_and_difference(monkeypatch, tmp_path):
    same = Verdict(robot=3, path="logs/robot-3.mcap", first_round=0, last_round=99, rounds=100,
                   identical=True)
    off = Verdict(robot=5, path="logs/robot-5.mcap", first_round=0, last_round=41, rounds=42,
                  identical=False, first_divergence=Divergence(
                      round=41, what=["move: expected a move to triangle 7, got no move"],
                      expected={}, got={},
                      context=[{"round": 40, "messages": 3, "output": "beacon 12 B, 1 radio, 0 events",
                                "events": []}]))
    monkeypatch.setattr("tripatrol.testing.logs.replay_files", lambda files, *a, **k: [same, off])
    (tmp_path / "robot-3.mcap").write_bytes(b"")
    with pytest.raises(AssertionError) as e:
        assert_replay_identical(tmp_path)
    assert str(e.value).splitlines() == [
        "robot 5 does not replay as recorded: it diverges at round 41 (replayed rounds 0..41 of "
        "logs/robot-5.mcap)",
        "  move: expected a move to triangle 7, got no move",
        "  the rounds before, as recorded:",
        "    round 40: heard 3; sent beacon 12 B, 1 radio, 0 events",
        "  (see it with: tripatrol replay logs/robot-5.mcap --robot 5)",
        "1 of 2 robots diverge: robot 5 at round 41"]


@pytest.mark.parametrize("after", [0, 20, 150])
def test_visited_within_is_exactly_the_longest_wait(run300, after):
    longest = int(_longest_waits(run300, after).max())
    assert_all_visited_within(run300, longest, after=after)
    with pytest.raises(AssertionError, match=f"more than {longest - 1} rounds for a visit"):
        assert_all_visited_within(run300, longest - 1, after=after)


def test_visited_within_counts_only_the_triangles_that_remain(hardware16):
    run = run_emulated(hardware16, "lfv-e", robots=2, rounds=400, move_rounds=2, kill=[(100, "robot", 5)])
    gone = np.asarray(hardware16.triangles) == 5
    live = ~gone.any(axis=1)
    waits = _longest_waits(run, 0)
    assert_all_visited_within(run, int(waits[live].max()))
    assert_all_visited_within(run, int(waits[live].max()), triangles=np.flatnonzero(live))
    with pytest.raises(AssertionError):
        assert_all_visited_within(run, int(waits[live].max()) - 1, triangles=live)


def test_max_refresh_below_is_strict(run300):
    assert_max_refresh_below(run300, run300.max_refresh + 1)
    with pytest.raises(AssertionError, match=f"max refresh {run300.max_refresh} rounds is not below"):
        assert_max_refresh_below(run300, run300.max_refresh)
