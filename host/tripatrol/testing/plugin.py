"""tripatrol's pytest plugin: software-in-the-loop swarm tests, no hardware.

pytest finds it through the ``pytest11`` entry point once tripatrol is
installed, so it is part of every pytest session of such a project.  It
therefore only declares things at start-up (an option, an ini setting, two
fixtures); the emulator, numpy and the C core are imported when a test
asks for a fixture or calls a check, never before.
"""
from __future__ import annotations

import itertools
import os

import pytest

from ..errors import TripatrolError
from .recorded import RecordedLogs

LOGS_OPTION = "--tripatrol-logs"
LOGS_INI = "tripatrol_logs"
# move_rounds not given: 2, unless the caller paces moves by speed= instead
_UNSET = object()


def pytest_addoption(parser):
    group = parser.getgroup("tripatrol", "tripatrol swarm tests (tripatrol.testing)")
    group.addoption(LOGS_OPTION, dest="tripatrol_logs", metavar="DIR", default=None,
                    help="a directory of recorded robot logs (.mcap) for the tripatrol_logs fixture "
                         f"(overrides the {LOGS_INI} ini setting)")
    parser.addini(LOGS_INI, "a directory of recorded robot logs (.mcap) for the tripatrol_logs "
                            "fixture, relative to the configuration file", default="")


def _logs_dir(config):
    """(the logs directory, how it was given), or (None, None).  The option
    is relative to where pytest was started, the ini setting to its file."""
    opt = config.getoption("tripatrol_logs", None)
    if opt:
        return (os.path.join(str(config.invocation_params.dir), os.path.expanduser(opt)),
                f"{LOGS_OPTION} {opt}")
    ini = config.getini(LOGS_INI)
    if ini:
        base = config.inipath.parent if config.inipath else config.rootpath
        return (os.path.join(str(base), os.path.expanduser(ini)),
                f"{LOGS_INI} = {ini} in {config.inipath.name if config.inipath else 'the configuration'}")
    return None, None


def pytest_report_header(config):
    where, how = _logs_dir(config)
    if where is not None:
        return f"tripatrol: recorded logs in {os.path.normpath(where)} ({how})"
    return None


@pytest.fixture(scope="session")
def tripatrol_logs(pytestconfig):
    """The recorded logs the lab points at, as a tripatrol.testing.RecordedLogs
    (``files``, ``robots``, ``replay()``, ``assert_identical()``): the
    directory of ``--tripatrol-logs DIR`` or of the ``tripatrol_logs`` ini
    setting.  Neither given: the test is skipped.  Given but missing or
    without .mcap files: the test errors (a CI whose logs vanished must not
    pass quietly)."""
    where, how = _logs_dir(pytestconfig)
    if where is None:
        pytest.skip(f"no recorded logs to check: give {LOGS_OPTION} DIR, or set {LOGS_INI} = DIR "
                    "in the pytest configuration")
    try:
        return RecordedLogs(where)
    except TripatrolError as e:
        pytest.fail(f"{how}: {e}", pytrace=False)


@pytest.fixture
def tripatrol_swarm(tmp_path):
    """A factory: ``run(env="hardware16", policy="lfv-e", robots=1,
    rounds=600, move_rounds=2, record=True, **kw)`` runs the emulated swarm
    (tripatrol.sim.emulator.run_emulated; ``kw`` goes to it unchanged, e.g.
    seed, loss, kill, record_robots, snap_period) and returns its EmuResult.

    env: a name or file (tripatrol.env.resolve) or an Env.  record=True
    records every robot (or record_robots) into a directory of the test's
    tmp_path, listed in the result's ``recorded``; record=DIR records there;
    record=False records nothing (and runs much faster)."""
    runs = itertools.count(1)

    def run(env="hardware16", policy="lfv-e", robots=1, rounds=600, move_rounds=_UNSET,
            record=True, **kw):
        from ..env import resolve
        from ..sim.emulator import run_emulated

        if move_rounds is _UNSET:
            move_rounds = None if kw.get("speed") is not None else 2
        if record is True:
            k = next(runs)
            record = tmp_path / ("tripatrol-logs" if k == 1 else f"tripatrol-logs-{k}")
        elif record is False:
            record = None
        if isinstance(env, (str, os.PathLike)):
            env = resolve(os.fspath(env))
        result = run_emulated(env, policy, robots=robots, rounds=rounds, move_rounds=move_rounds,
                              record=None if record is None else os.fspath(record), **kw)
        if result.recorded:
            # captured output: shown with a failing test, to find its logs
            print(f"tripatrol: {len(result.recorded)} robot logs in {record} "
                  f"(tripatrol replay {record})")
        return result

    return run
