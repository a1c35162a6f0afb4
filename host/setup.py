# The metadata lives in pyproject.toml; setup.py exists because cffi hooks
# its extension into setuptools through the cffi_modules keyword, and for two
# build steps that make the package independent of the repository:
#
# - build_py puts the protocol description (protocol/*.json of the
#   repository, the one source of truth) into the package, as
#   tripatrol/protocol/data/*.json, where tripatrol.protocol reads it.  An
#   editable install gets no copy: it reads the repository's protocol/.
# - sdist adds the repository's sources the build needs to the archive,
#   under repo/ in the repository's own layout (the firmware parts and host
#   C that the parts list mk/parts.mk names, the list itself, host/cdefs,
#   protocol/*.json), so an sdist builds without the repository around it
#   and every relative #include means what it means there.
#
# Neither writes into the source tree.  ROOT, the directory laid out as the
# repository, is found by the same rule in build_core.py.
import glob
import os
import shutil
import sys

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

HERE = os.path.dirname(os.path.abspath(__file__))
# an sdist carries its copy of the sources in repo/; else this is host/ of the repository
SDIST_TREE = "repo"
ROOT = os.path.join(HERE, SDIST_TREE) if os.path.isdir(os.path.join(HERE, SDIST_TREE)) \
    else os.path.dirname(HERE)

# the parts list (mk/parts.mk), read by its reader beside this script
sys.path.insert(0, HERE)
import fwparts


def tree_dirs():
    """What the build reads, relative to ROOT: the directories the parts
    list names (the parts, the folders of the drivers' files the host
    links, the host's C), copied whole, and the cdefs."""
    parts = fwparts.read(ROOT)
    dirs = [os.path.join("firmware", p) for p in parts["PARTS_ROBOT"] + parts["PARTS_NAV"]
            + parts["PARTS_FLASH"]]
    dirs += sorted({os.path.dirname(f) for f in parts["HOST_DRIVER_SRC"]})
    dirs += parts["HOST_UNIT_DIRS"] + parts["HOST_SEPARATE_DIRS"] + [os.path.join("host", "cdefs")]
    return [os.path.normpath(d) for d in dirs]


PROTOCOL_GLOB = os.path.join("protocol", "*.json")
# where the package keeps its copy of the protocol description
PACKAGE_DATA_DIR = os.path.join("tripatrol", "protocol", "data")


def protocol_files():
    files = sorted(glob.glob(os.path.join(ROOT, PROTOCOL_GLOB)))
    if not files:
        raise SystemExit(f"tripatrol build: no protocol description ({PROTOCOL_GLOB}) under {ROOT}")
    return files


class BuildPy(build_py):
    """build_py, plus the protocol JSON files as package data."""

    def run(self):
        super().run()
        self._protocol_outputs = []
        if getattr(self, "editable_mode", False):
            return  # the package reads the repository's protocol/
        dest = os.path.join(self.build_lib, PACKAGE_DATA_DIR)
        # a clean copy: a file removed from protocol/ must not linger in the package
        if os.path.isdir(dest):
            shutil.rmtree(dest)
        os.makedirs(dest)
        for src in protocol_files():
            out = os.path.join(dest, os.path.basename(src))
            shutil.copyfile(src, out)
            self._protocol_outputs.append(out)

    def get_outputs(self, include_bytecode=1):
        return super().get_outputs(include_bytecode) + getattr(self, "_protocol_outputs", [])


class Sdist(sdist):
    """sdist, plus repo/: the repository's sources the C core is built from."""

    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        tree = os.path.join(base_dir, SDIST_TREE)
        for d in tree_dirs():
            src = os.path.join(ROOT, d)
            if not os.path.isdir(src):
                raise SystemExit(f"tripatrol sdist: {src} is missing")
            shutil.copytree(src, os.path.join(tree, d),
                            ignore=shutil.ignore_patterns("__pycache__", "*.o", "*.so"))
        os.makedirs(os.path.join(tree, os.path.dirname(fwparts.PARTS_MK)))
        shutil.copyfile(os.path.join(ROOT, fwparts.PARTS_MK), os.path.join(tree, fwparts.PARTS_MK))
        os.makedirs(os.path.join(tree, "protocol"))
        for src in protocol_files():
            shutil.copyfile(src, os.path.join(tree, "protocol", os.path.basename(src)))


setup(cffi_modules=["build_core.py:ffibuilder"],
      cmdclass={"build_py": BuildPy, "sdist": Sdist})
