"""The package as a user installs it, away from the repository.

An sdist is built from (a copy of) this working tree, a wheel is built from
that sdist, unpacked where no repository is around it (what `python -m
build` does), and the wheel is installed into a fresh venv.  From an empty
directory the installed `tripatrol` then runs the simulator (the C kernel,
and the emulated swarm with a robot's log stream captured into an MCAP file)
and `tripatrol log stats` on the capture.  The outputs must equal those of
the package under test here (the source tree's).

Building the C core once and installing the dependencies from the package
index take most of the time (about a minute).
"""
import json
import os
import shutil
import socket
import subprocess
import sys
import tarfile
import zipfile

import pytest

from tripatrol import protocol
from tripatrol.protocol import canon

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# what a build of the package may read: host/ and the repository's sources
SOURCES = ("host", "firmware", "protocol")
# and the firmware parts list (mk/parts.mk) that setup.py and build_core.py read
SOURCE_FILES = (os.path.join("mk", "parts.mk"),)
IGNORE = shutil.ignore_patterns(".venv", "build", "dist", "*.egg-info", "__pycache__",
                                "*.so", "*.o", "*.pyc", ".pytest_cache", ".hypothesis")
# the build front end (the backend and its requirements: pyproject.toml)
FRONT_END = "build>=1.0"
SIM = ["sim", "--env", "hardware16", "--policy", "lfv-e", "--robots", "1"]


def _run(cmd, cwd, env, timeout=300):
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def _clean_env():
    """The environment without anything that points into this repository
    or this venv."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "PYTHONSTARTUP")
           and not k.startswith("TRIPATROL_")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    env["MPLBACKEND"] = "Agg"
    return env


def _requirements():
    """What the build needs (build-system.requires) and what the package
    needs (project.dependencies), from host/pyproject.toml."""
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        pytest.skip("needs tomllib (Python 3.11) to read host/pyproject.toml")
    with open(os.path.join(ROOT, "host", "pyproject.toml"), "rb") as f:
        t = tomllib.load(f)
    return [*t["build-system"]["requires"], *t["project"]["dependencies"]]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv bin directory, an empty working directory, environment, sdist, wheel)."""
    top = tmp_path_factory.mktemp("install")
    src = top / "src"
    for d in SOURCES:
        shutil.copytree(os.path.join(ROOT, d), src / d, ignore=IGNORE)
    for f in SOURCE_FILES:
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(os.path.join(ROOT, f), src / f)
    env = _clean_env()
    venv = top / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], top, env)
    bin_ = venv / "bin"
    py = str(bin_ / "python")
    # one pip run for the build's and the package's requirements, so the
    # build needs no isolated environment of its own (build checks that the
    # backend's requirements are met)
    _run([py, "-m", "pip", "install", "-q", FRONT_END, *_requirements()], top, env, timeout=600)
    dist = top / "dist"
    # sdist from the tree, then the wheel from the unpacked sdist
    _run([py, "-m", "build", "--no-isolation", "-o", str(dist), str(src / "host")], top, env, timeout=600)
    sdists, wheels = list(dist.glob("*.tar.gz")), list(dist.glob("*.whl"))
    assert len(sdists) == 1 and len(wheels) == 1, os.listdir(dist)
    _run([py, "-m", "pip", "install", "-q", "--no-deps", str(wheels[0])], top, env)
    work = top / "work"
    work.mkdir()
    return bin_, work, env, sdists[0], wheels[0]


def _repo_protocol():
    return sorted(os.path.basename(p) for p in canon.protocol_files(os.path.join(ROOT, "protocol")))


def test_the_sdist_carries_the_sources_and_no_test_code(installed):
    sdist = installed[3]
    with tarfile.open(sdist) as t:
        names = {n.split("/", 1)[1] for n in t.getnames() if "/" in n}
    for f in _repo_protocol():
        assert f"repo/protocol/{f}" in names
    assert "repo/firmware/core/src/node.c" in names
    assert "repo/firmware/log/include/tripatrol/protohash.h" in names
    assert {"setup.py", "build_core.py", "pyproject.toml"} <= names
    assert any(n.startswith("repo/host/cdefs/") and n.endswith(".cdef") for n in names)
    assert not any(n.endswith("protocol/check.py") for n in names)
    assert not any(n.endswith(".so") for n in names)


def test_the_wheel_carries_the_protocol_and_no_test_code(installed):
    wheel = installed[4]
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        data = sorted(n.rsplit("/", 1)[1] for n in names if n.startswith("tripatrol/protocol/data/"))
        assert data == _repo_protocol()
        for f in data:
            with open(os.path.join(ROOT, "protocol", f), "rb") as g:
                assert z.read(f"tripatrol/protocol/data/{f}") == g.read()
    assert "tripatrol/protocol/check.py" not in names
    assert any(n.startswith("tripatrol/_core") and n.endswith(".so") for n in names)


def test_the_installed_package_reads_its_own_protocol(installed):
    bin_, work, env = installed[:3]
    out = _run([str(bin_ / "python"), "-c",
                "import json, tripatrol, tripatrol.protocol as p; from tripatrol._core import lib; "
                "print(json.dumps([tripatrol.__file__, p.protocol_dir(), p.get().hash, lib.TP_PROTO_HASH]))"],
               work, env)
    where, pdir, h, c_hash = json.loads(out.stdout)
    site = str(bin_.parent)
    assert where.startswith(site) and pdir.startswith(site)
    assert h == c_hash == protocol.get().hash


def test_sim_kernel_as_installed_equals_the_source_tree(installed):
    bin_, work, env = installed[:3]
    args = [*SIM, "--steps", "200"]
    got = json.loads(_run([str(bin_ / "tripatrol"), *args, "--json"], work, env).stdout)
    want = json.loads(_run([sys.executable, "-m", "tripatrol", *args, "--json"], ROOT,
                           dict(os.environ, MPLBACKEND="Agg")).stdout)
    assert got == want and got["steps"] == 200 and got["n"] == 19
    table = _run([str(bin_ / "tripatrol"), *args], work, env).stdout
    assert "hardware16" in table and f"max refresh   {got['max_refresh']}" in table


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_emulated_log_stream_captured_and_counted_as_installed(installed):
    """`tripatrol sim --emulate --log-stream` and `tripatrol log capture`, as
    two commands, then `tripatrol log stats` on the file."""
    bin_, work, env = installed[:3]
    exe = str(bin_ / "tripatrol")
    port = _free_port()
    args = [*SIM, "--emulate", "--rounds", "200"]
    sim = subprocess.Popen([exe, *args, "--json", "--log-stream", f"3=tcp:127.0.0.1:{port}"],
                           cwd=work, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert f"log stream on tcp:127.0.0.1:{port}" in sim.stderr.readline()
        cap = _run([exe, "log", "capture", "--port", f"socket://127.0.0.1:{port}",
                    "-o", "r3.mcap", "--quiet"], work, env, timeout=60)
        out, err = sim.communicate(timeout=60)
    finally:
        sim.kill()
    assert sim.returncode == 0, err
    assert cap.returncode == 0
    emulated = json.loads(out)
    assert emulated["mode"] == "emulate" and emulated["rounds"] == 200
    # the same run without the stream, by the source tree's package
    want = json.loads(_run([sys.executable, "-m", "tripatrol", *args, "--json"], ROOT,
                           dict(os.environ, MPLBACKEND="Agg")).stdout)
    assert emulated == want
    stats = json.loads(_run([exe, "log", "stats", "r3.mcap", "--json"], work, env).stdout)
    assert stats["robots"] == [3] and stats["bad_frames"] == 0 and stats["records"] > 200
    assert stats["complete"] is True
    assert stats["protocol_hash"] == f"0x{protocol.get().hash:08X}" and stats["protocol_differs"] == []
    table = _run([exe, "log", "stats", "r3.mcap"], work, env).stdout
    assert "robot ids      3" in table
