"""The skip mark of the tests that run the robot image under QEMU: the
tools they need, each with the Debian package that brings it (under CI,
tests/conftest.py turns a skip into a failure)."""
import shutil

import pytest

TOOLS = (("qemu-system-arm", "qemu-system-arm"), ("arm-none-eabi-gcc", "gcc-arm-none-eabi"))


def needs_qemu(what: str):
    missing = [(tool, pkg) for tool, pkg in TOOLS if shutil.which(tool) is None]
    return pytest.mark.skipif(bool(missing), reason=f"{what}: " + ", ".join(
        f"{t} missing (Debian package {p})" for t, p in missing))
