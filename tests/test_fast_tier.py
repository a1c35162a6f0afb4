"""make check's fast tier leaves out what builds or boots QEMU: a test file
that takes its builds or QEMU boards from the tests' helpers is marked slow
by tests/conftest.py, and one that takes neither is not."""
import importlib

import conftest


def test_a_file_that_builds_or_boots_qemu_is_slow():
    # test_crypto_vectors builds its C programs (helpers.build_needs.make),
    # test_qemu_physics boots QEMU robots (helpers.qemu_needs)
    for name in ("test_crypto_vectors", "test_qemu_physics"):
        assert conftest._is_slow(importlib.import_module(name)), name


def test_a_file_of_python_alone_is_fast():
    assert not conftest._is_slow(importlib.import_module("test_build_parts"))
