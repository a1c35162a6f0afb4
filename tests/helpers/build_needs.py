"""Building what a test needs with the project's own make rules.

The suite runs on every core (pytest-xdist), and several test files build
the same targets (the robot images, the boot loader, the host programs):
two makes writing the same object at once could leave it torn. `make()`
runs one make at a time across the workers (a file lock in build/), each
incremental, so the second caller finds the work done."""
import fcntl
import os
import subprocess

from . import ROOT

LOCK = os.path.join(ROOT, "build", ".tests-make.lock")


def make(*targets: str, timeout: float = 600, jobs: int = 2) -> None:
    """`make -s -jJOBS TARGETS` in the repository; a failure fails the test
    with make's output."""
    os.makedirs(os.path.dirname(LOCK), exist_ok=True)
    with open(LOCK, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        r = subprocess.run(["make", "-s", f"-j{jobs}", *targets], cwd=ROOT, capture_output=True,
                           text=True, timeout=timeout)
    assert r.returncode == 0, f"make {' '.join(targets)} failed:\n{r.stdout}{r.stderr}"


def _toolchain_missing() -> str:
    import shutil
    if shutil.which("arm-none-eabi-gcc") is None:
        return "arm-none-eabi-gcc missing (Debian packages gcc-arm-none-eabi libnewlib-arm-none-eabi)"
    return ""


def needs_toolchain(what: str):
    """Skip mark for a test that needs the robot images (under CI a skip fails)."""
    import pytest
    why = _toolchain_missing()
    return pytest.mark.skipif(bool(why), reason=f"{what}: {why}")


def firmware_images() -> str:
    """`make firmware-images` (incremental); the build/firmware directory."""
    make("firmware-images")
    return os.path.join(ROOT, "build", "firmware")
