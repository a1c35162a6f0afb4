"""Shared test setup: hypothesis profiles, the fixtures several test files
use, and CI's rule that nothing is skipped."""
import os

import pytest
from hypothesis import HealthCheck, settings

from helpers.qemu_needs import qemu_image_path

settings.register_profile("default", deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", parent=settings.get_profile("default"), max_examples=300)
settings.load_profile("ci" if os.environ.get("CI") else "default")


@pytest.fixture(scope="module")
def image():
    """The QEMU robot image (tests/helpers/qemu_needs.py), built by its make rule."""
    return qemu_image_path()


# CI installs every tool the suite uses (.ci/run), so a test skipped there
# for a missing tool hides a broken install step: under CI=true a skip fails
# the run, with the reasons listed.
def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if os.environ.get("CI") != "true":
        return
    skipped = terminalreporter.stats.get("skipped", [])
    if skipped:
        terminalreporter.write_line(f"CI must skip nothing: {len(skipped)} skipped test(s):", red=True)
        for rep in skipped:
            reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
            terminalreporter.write_line(f"  {rep.nodeid}: {reason}")


def pytest_sessionfinish(session, exitstatus):
    if os.environ.get("CI") != "true":
        return
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None and reporter.stats.get("skipped") and session.exitstatus == 0:
        session.exitstatus = 1


# ---- the fast tier (make check: pytest -m "not slow") -----------------------
# A test file is slow when it builds with the project's make rules or runs
# QEMU (it uses build_needs or qemu_needs: robot images, the boot loader,
# host programs), or when it is named in SLOW_FILES below: what measured
# longest otherwise (installing packages, long emulated runs, the replay
# corpus).  make check leaves them out; make test runs everything.
SLOW_HELPERS = ("helpers.build_needs", "helpers.qemu_needs")
# (each took 12 s or more on two loaded cores, or compiles a C core)
SLOW_FILES = frozenset({
    "test_package_install.py", "test_replay_mutants.py", "test_replay_verdicts.py",
    "test_experiment_paper.py", "test_sweep_plot.py", "test_runaway.py", "test_physics_cli.py",
    "test_emulator.py", "test_bench_smoke.py", "test_record_chunks.py",
    "test_hardening_sim_emulator.py", "test_sweep_dask.py", "test_protocol_c.py",
    "test_hardening_mcap.py", "test_log_capture.py", "test_flash_xmodem.py", "test_replay.py",
    "test_robot_command.py", "test_outputs.py", "test_worstcase.py", "test_log_bench_smoke.py",
    "test_env_cli.py", "test_replay_speed_smoke.py", "test_firmware_protocol.py",
})


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: left out of make check (builds, QEMU, installs, "
                                       "long runs); make test runs it")


def _is_slow(module) -> bool:
    name = os.path.basename(module.__file__)
    if name in SLOW_FILES:
        return True
    return any(getattr(v, "__module__", None) in SLOW_HELPERS or
               getattr(v, "__name__", None) in SLOW_HELPERS for v in vars(module).values())


def pytest_collection_modifyitems(config, items):
    import pytest
    seen = {}
    for item in items:
        mod = getattr(item, "module", None)
        if mod is None:
            continue
        if mod not in seen:
            seen[mod] = _is_slow(mod)
        if seen[mod]:
            item.add_marker(pytest.mark.slow)
