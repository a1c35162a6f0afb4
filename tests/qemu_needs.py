"""What the tests that run the robot image under QEMU share: their skip
mark (the tools they need, each with the Debian package that brings it;
under CI, tests/conftest.py turns a skip into a failure) and the image
fixture (import it into the test module)."""
import os
import shutil

import pytest

from build_needs import make

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TOOLS = (("qemu-system-arm", "qemu-system-arm"), ("arm-none-eabi-gcc", "gcc-arm-none-eabi"))


def needs_qemu(what: str):
    missing = [(tool, pkg) for tool, pkg in TOOLS if shutil.which(tool) is None]
    return pytest.mark.skipif(bool(missing), reason=f"{what}: " + ", ".join(
        f"{t} missing (Debian package {p})" for t, p in missing))


@pytest.fixture(scope="module")
def image():
    """The image, built (incrementally) by its make rule."""
    make("qemu-image")
    path = os.path.join(ROOT, "build", "firmware", "qemu-lm3s6965", "tripatrol.elf")
    assert os.path.isfile(path)
    return path
