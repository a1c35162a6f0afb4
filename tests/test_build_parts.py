"""The parts list is read the same way by make and by the Python build.

mk/parts.mk is the one list of firmware parts; the Makefile includes it and
host/build_core.py reads it through host/fwparts.py.  These tests compare
what both make of it, so that the two builds cannot compile different
files, and check the reader refuses what it does not understand."""
import importlib.metadata
import importlib.util
import os
import subprocess

import pytest

import tripatrol
from helpers import ROOT

HOST = os.path.join(ROOT, "host")


def host_module(name: str, file: str):
    """A module of host/ that is no module of the package (the build's own)."""
    spec = importlib.util.spec_from_file_location(name, os.path.join(HOST, file))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


fwparts = host_module("tp_fwparts", "fwparts.py")


def make_var(name: str) -> list:
    r = subprocess.run(["make", "-s", "--no-print-directory", f"print-{name}"], cwd=ROOT,
                       capture_output=True, text=True, timeout=60, check=True)
    return r.stdout.split()


def build_core():
    return host_module("tp_build_core", "build_core.py")


def test_every_listed_part_is_a_part_folder():
    parts = fwparts.read(ROOT)
    names = parts["PARTS_ROBOT"] + parts["PARTS_NAV"] + parts["PARTS_FLASH"]
    assert len(names) == len(set(names)), names
    for p in names:
        assert os.path.isdir(os.path.join(ROOT, "firmware", p, "include", "tripatrol")), p
        assert any(f.endswith(".c") for f in os.listdir(os.path.join(ROOT, "firmware", p, "src"))), p
    for f in parts["HOST_DRIVER_SRC"]:
        assert os.path.isfile(os.path.join(ROOT, f)), f


def test_make_and_the_python_build_compile_the_same_files():
    bc = build_core()
    py = {os.path.relpath(f, ROOT) for f in bc._c_files()}
    py |= {os.path.relpath(os.path.join(HOST, f), ROOT) for f in bc._separate_files()}
    # the r-one loader's stand-in is the Python core's alone (make builds it in mk/ronebl.mk)
    separate = tuple(os.path.join(d, "") for d in fwparts.read(ROOT)["HOST_SEPARATE_DIRS"])
    standin = {f for f in py if f.startswith(separate)}
    assert standin, "no host/ronebl files in the Python core"
    assert py - standin == set(make_var("C_SOURCES"))


def test_make_part_lists_are_the_file_s():
    parts = fwparts.read(ROOT)
    assert make_var("FW_PARTS") == parts["PARTS_ROBOT"]
    assert make_var("FW_FLASH_PARTS") == parts["PARTS_FLASH"]


def test_make_and_the_python_build_name_the_same_fast_lookups():
    simd = make_var("SIMD_LOOKUP")
    assert simd == [build_core().SIMD_LOOKUP]
    header = fwparts.read(ROOT)["HOST_SIMD_HEADER"]
    assert simd == [f'-DTP_IDMATCH_SIMD="{header[0]}"']
    assert any(os.path.isfile(os.path.join(ROOT, d, header[0])) for d in make_var("HOST_UNIT_DIRS"))


def test_the_fuzz_runs_build_every_fuzz_target():
    # fragments read after mk/firmware.mk add targets too (mk/replay.mk: tape)
    r = subprocess.run(["make", "-n", "-B", "--no-print-directory", "fuzz-short-run"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120, check=True)
    targets = make_var("FUZZ_TARGETS")
    assert "tape" in targets
    for t in targets:
        assert f"-o build/fuzz/fuzz_{t} " in r.stdout, t


def test_make_test_runs_every_step_the_fragments_add():
    # make's database (-p, nothing run: -q) holds the test rule's prerequisites
    # as make expanded them where it read the rule
    r = subprocess.run(["make", "-pq", "--no-print-directory", "test"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    rules = [line for line in r.stdout.splitlines() if line.startswith("test: ")]
    assert len(rules) == 1, rules
    steps = make_var("TEST_EXTRA")
    assert "firmware-size" in steps and "fuzz-short" in steps
    assert set(steps) <= set(rules[0].split()[1:])


@pytest.mark.parametrize("line", ["PARTS_ROBOT := $(wildcard firmware/*)",
                                  "PARTS_ROBOT += core",
                                  "ifeq ($(X),y)"])
def test_the_reader_refuses_make_syntax(tmp_path, line):
    (tmp_path / "mk").mkdir()
    (tmp_path / "mk" / "parts.mk").write_text(f"# a comment\nPARTS_NAV := nav\n{line}\n")
    with pytest.raises(SystemExit, match="not a `NAME := words` line"):
        fwparts.read(str(tmp_path))


def test_the_reader_joins_continued_lines(tmp_path):
    (tmp_path / "mk").mkdir()
    (tmp_path / "mk" / "parts.mk").write_text("A := x \\\n     y\nB :=\n")
    assert fwparts.read(str(tmp_path)) == {"A": ["x", "y"], "B": []}


def test_a_missing_list_is_one_line(tmp_path):
    with pytest.raises(SystemExit, match="cannot read the parts list"):
        fwparts.read(str(tmp_path))


def test_the_version_is_written_once():
    # pyproject.toml reads it from tripatrol/__init__.py
    assert importlib.metadata.version("tripatrol") == tripatrol.__version__
