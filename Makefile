# tripatrol: `make demo` and `make test` each set up everything they need
# (a .venv in the repository with the package and its C core built in).

PYTHON   ?= python3
CC       ?= cc
VENV     := .venv
PY       := $(VENV)/bin/python
STAMP    := $(VENV)/.tripatrol-installed

# The firmware is cut into parts, each a folder with include/tripatrol/*.h
# and src/*.c: core (the patrol, hardware-free), log (the robot's logger),
# port (what a platform supplies), robot (the round loop over the port),
# tether (a QEMU robot's link to the emulator, linked by both ends).
# Boards and drivers (firmware/boards, firmware/drivers) are built by
# mk/firmware.mk for the targets only.
FW_PARTS   := core log port robot tether
# (boot's include dir too: its generated bootproto.h holds protocol facts
# the robot part reads, e.g. the r-one loader's console commands; and
# crypto's, which boot's headers name for the verifier the loader exports)
FW_INCS    := $(patsubst %,-Ifirmware/%/include,$(FW_PARTS)) -Ifirmware/boot/include \
              -Ifirmware/crypto/include
FW_SOURCES := $(wildcard $(patsubst %,firmware/%/src/*.c,$(FW_PARTS)))
FW_HEADERS := $(wildcard $(patsubst %,firmware/%/include/tripatrol/*.h,$(FW_PARTS)))
# Parts a robot image links only where a board asks for them (the boot
# loader, the crypto, the swarm re-flash), but the host's C core always
# (host/build_core.py: the emulated swarm re-flash runs them).
FW_FLASH_PARTS   := boot crypto reflash
FW_FLASH_INCS    := $(patsubst %,-Ifirmware/%/include,$(FW_FLASH_PARTS))
FW_FLASH_SOURCES := $(wildcard $(patsubst %,firmware/%/src/*.c,$(FW_FLASH_PARTS)))
FW_FLASH_HEADERS := $(wildcard $(patsubst %,firmware/%/include/tripatrol/*.h,$(FW_FLASH_PARTS)))
# The patroller's navigation (firmware/nav, mk/nav.mk) and the portable
# arithmetic of the r-one drivers it and the emulator's physics use: the
# host's C core and the C tests link them (host/build_core.py: the same
# files); a robot image only where its board asks for them.
NAV_INCS     := -Ifirmware/nav/include -Ifirmware/drivers/rone_motor -Ifirmware/drivers/rone_ir
NAV_HOST_SRC := $(wildcard firmware/nav/src/*.c) firmware/drivers/rone_motor/rone_motion.c \
                firmware/drivers/rone_motor/rone_odom.c firmware/drivers/rone_ir/rone_ir.c
NAV_HOST_HDR := $(wildcard firmware/nav/include/tripatrol/*.h) firmware/drivers/rone_motor/rone_motion.h \
                firmware/drivers/rone_ir/rone_ir.h
C_SOURCES := $(FW_SOURCES) $(FW_FLASH_SOURCES) $(NAV_HOST_SRC) $(wildcard host/csrc/*.c)
C_HEADERS := $(FW_HEADERS) $(FW_FLASH_HEADERS) $(NAV_HOST_HDR) $(wildcard host/csrc/*.h)
CDEFS     := $(wildcard host/cdefs/*.cdef)

# C unit tests: every tests/c/test_*.c, linked with the whole C core,
# under AddressSanitizer and UndefinedBehaviorSanitizer.
SANITIZE    := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
# The host's builds of the core take the host's fast id lookups
# (host/csrc/idmatch_simd.h); the robot's keep the plain C.
SIMD_LOOKUP := -DTP_IDMATCH_SIMD='"idmatch_simd.h"'
HOST_FAST   := $(SIMD_LOOKUP) -Ihost/csrc
CTEST_FLAGS := -std=c99 -Wall -Wextra -Werror -g -O1 $(FW_INCS) $(FW_FLASH_INCS) $(NAV_INCS) $(HOST_FAST) -Itests/c
C_TESTS     := $(patsubst tests/c/%.c,build/ctest/%,$(wildcard tests/c/test_*.c))
CTEST_OBJS  := $(patsubst %.c,build/ctest/obj/%.o,$(C_SOURCES))
.SECONDARY: $(CTEST_OBJS)

# Cortex-M3 cross build of the firmware core (r-one: LM3S8962).
ARM_CC     ?= arm-none-eabi-gcc
ARM_SIZE   ?= arm-none-eabi-size
ARM_FLAGS  := -mcpu=cortex-m3 -mthumb -Os -std=c99 -Wall -Wextra -Werror \
              -ffunction-sections -fdata-sections $(FW_INCS)

# A step of `make test` that needs a tool this machine lacks prints one line
# naming the Debian packages that would enable it, and is skipped.  Under CI
# (CI=true), whose .ci/run installs everything, a skip is a failure.
#   $(call SKIP,what is skipped,packages)      in a recipe
HAVE = $(shell command -v $(1) >/dev/null 2>&1 && echo yes)
SKIP = @echo "skipped: $(1) (install $(2))"; \
       if [ "$$CI" = true ]; then echo "CI must skip nothing: $(1)"; exit 1; fi

# Later parts of the build add their own rules and test steps in mk/*.mk
# (TEST_EXTRA collects extra steps of `make test`, BENCH_EXTRA of `make bench`).
TEST_EXTRA  :=
BENCH_EXTRA :=
-include $(wildcard mk/*.mk)

.PHONY: all setup demo test ctest pytest bench firmware firmware-size clean

all: setup

setup: $(STAMP)

$(STAMP): host/pyproject.toml host/setup.py host/build_core.py $(C_SOURCES) $(C_HEADERS) $(CDEFS)
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e 'host[test]'
	@touch $@

demo: $(STAMP)
	$(VENV)/bin/tripatrol experiment paper --scheduler local:2 --force

test: ctest pytest $(TEST_EXTRA)

ctest: $(C_TESTS)
	@set -e; for t in $(C_TESTS); do echo "== $$t"; $$t; done

# The sources are compiled once and every test links them.
build/ctest/obj/%.o: %.c $(C_HEADERS)
	@mkdir -p $(@D)
	@$(CC) $(CTEST_FLAGS) $(SANITIZE) -c -o $@ $<

build/ctest/%: tests/c/%.c $(CTEST_OBJS) $(C_HEADERS) $(wildcard tests/c/*.h)
	@mkdir -p $(@D)
	@echo "CC $@"
	@$(CC) $(CTEST_FLAGS) $(SANITIZE) -o $@ $< $(CTEST_OBJS) -lm -pthread

# On every core (pytest-xdist), the tests of one file in one worker: the
# files' fixtures (recorded runs, servers, QEMU robots) stay shared.
pytest: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadfile tests

bench: $(STAMP) $(BENCH_EXTRA)
	$(PY) tools/bench.py

# The robot images (mk/boards.mk) and what they cost: `make firmware-size`
# reports the core alone (mk/firmware.mk) and every image, and fails when an
# image is over its budget (docs/BOARDS.md).  Part of `make test`.
firmware: firmware-images
firmware-size: firmware-images-size
TEST_EXTRA += firmware-size

clean:
	rm -rf build host/build host/dist host/*.egg-info host/tripatrol/_core*.so .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV) out
