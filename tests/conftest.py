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
