# tripatrol: `make demo` and `make test` each set up everything they need
# (a .venv in the repository with the package and its C core built in).

PYTHON   ?= python3
CC       ?= cc
VENV     := .venv
PY       := $(VENV)/bin/python
STAMP    := $(VENV)/.tripatrol-installed

# The firmware is cut into parts, each a folder with include/tripatrol/*.h
# and src/*.c, listed once in mk/parts.mk (the Python build reads the same
# list: host/fwparts.py).  Boards, drivers and applications
# (firmware/boards, firmware/drivers, firmware/apps) are built by
# mk/boards.mk for the targets only.
include mk/parts.mk
part_incs = $(patsubst %,-Ifirmware/%/include,$(1))
part_srcs = $(wildcard $(patsubst %,firmware/%/src/*.c,$(1)))
part_hdrs = $(wildcard $(patsubst %,firmware/%/include/tripatrol/*.h,$(1)))
FW_PARTS   := $(PARTS_ROBOT)
# (boot's include dir too: its generated bootproto.h holds protocol facts
# the robot part reads, e.g. the r-one loader's console commands; and
# crypto's, which boot's headers name for the verifier the loader exports)
FW_INCS    := $(call part_incs,$(FW_PARTS) boot crypto)
FW_SOURCES := $(call part_srcs,$(FW_PARTS))
FW_HEADERS := $(call part_hdrs,$(FW_PARTS))
# Parts a robot image links only where a board asks for them (the boot
# loader, the crypto, the swarm re-flash), but the host's C core always.
FW_FLASH_PARTS   := $(PARTS_FLASH)
FW_FLASH_INCS    := $(call part_incs,$(FW_FLASH_PARTS))
FW_FLASH_SOURCES := $(call part_srcs,$(FW_FLASH_PARTS))
FW_FLASH_HEADERS := $(call part_hdrs,$(FW_FLASH_PARTS))
# The patroller's navigation (mk/nav.mk) and the portable arithmetic of the
# r-one drivers it and the emulator's physics use: the host's C core and
# the C tests link them; a robot image only where its board asks for them.
HOST_DRIVER_DIRS := $(patsubst %/,%,$(sort $(dir $(HOST_DRIVER_SRC))))
NAV_INCS     := $(call part_incs,$(PARTS_NAV)) $(addprefix -I,$(HOST_DRIVER_DIRS))
NAV_HOST_SRC := $(call part_srcs,$(PARTS_NAV)) $(HOST_DRIVER_SRC)
NAV_HOST_HDR := $(call part_hdrs,$(PARTS_NAV)) $(wildcard $(HOST_DRIVER_SRC:.c=.h))
HOST_UNIT_SRC := $(wildcard $(addsuffix /*.c,$(HOST_UNIT_DIRS)))
HOST_UNIT_HDR := $(wildcard $(addsuffix /*.h,$(HOST_UNIT_DIRS)))
C_SOURCES := $(FW_SOURCES) $(FW_FLASH_SOURCES) $(NAV_HOST_SRC) $(HOST_UNIT_SRC)
C_HEADERS := $(FW_HEADERS) $(FW_FLASH_HEADERS) $(NAV_HOST_HDR) $(HOST_UNIT_HDR)
CDEFS     := $(wildcard host/cdefs/*.cdef)

# ---- compiler flags, written once ------------------------------------------
# Every C file of the project is C99 with every warning an error.
C_STRICT    := -std=c99 -Wall -Wextra -Werror
# A host program of the tests: debug info, light optimisation; with
# AddressSanitizer and UndefinedBehaviorSanitizer: HOST_TEST_CFLAGS.
SANITIZE    := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
HOST_CFLAGS := $(C_STRICT) -g -O1
HOST_TEST_CFLAGS := $(HOST_CFLAGS) $(SANITIZE)
# The host's builds of the core take the host's fast id lookups
# (HOST_SIMD_HEADER of the parts list, in host/csrc); the robot's keep the
# plain C.
SIMD_LOOKUP := -DTP_IDMATCH_SIMD='"$(HOST_SIMD_HEADER)"'
HOST_FAST   := $(SIMD_LOOKUP) $(addprefix -I,$(HOST_UNIT_DIRS))

# C unit tests of the core: every tests/c/test_*.c, linked with the whole
# C core, under the sanitizers.
CTEST_FLAGS := $(HOST_CFLAGS) $(FW_INCS) $(FW_FLASH_INCS) $(NAV_INCS) $(HOST_FAST) -Itests/c
C_TESTS     := $(patsubst tests/c/%.c,build/ctest/%,$(wildcard tests/c/test_*.c))
CTEST_OBJS  := $(patsubst %.c,build/ctest/obj/%.o,$(C_SOURCES))
.SECONDARY: $(CTEST_OBJS)

# Cortex-M3 cross builds (r-one: LM3S8962).  ARM_FLAGS: an object of a
# part (-Os, sections for --gc-sections); ARM_STACK_INFO: the .su and .ci
# files the stack reports read; ARM_LDFLAGS: a bare-metal image over the
# LM3S linker scripts (firmware/boards/lm3s); ARM_TEST_LINK: a test
# program on QEMU's lm3s6965evb (tests/arm: its memory map, semihosting).
ARM_CC      ?= arm-none-eabi-gcc
ARM_SIZE    ?= arm-none-eabi-size
ARM_OBJCOPY ?= arm-none-eabi-objcopy
ARM_NM      ?= arm-none-eabi-nm
ARM_CPU     := -mcpu=cortex-m3 -mthumb
ARM_FLAGS   := $(ARM_CPU) -Os $(C_STRICT) -ffunction-sections -fdata-sections $(FW_INCS)
ARM_STACK_INFO := -fstack-usage -fcallgraph-info=su
ARM_LDFLAGS := $(ARM_CPU) -nostartfiles --specs=nano.specs -Wl,--gc-sections \
               -Wl,--no-warn-rwx-segments -Lfirmware/boards/lm3s
ARM_TEST_LINK := $(ARM_CPU) -nostartfiles -T tests/arm/lm3s.ld -Wl,--gc-sections \
                 --specs=nano.specs --specs=nosys.specs
# the cross compiler with newlib, as an image needs
ARM_TOOLCHAIN := $(and $(shell command -v $(ARM_CC) 2>/dev/null),$(filter /%,$(shell $(ARM_CC) --specs=nano.specs -print-file-name=libc_nano.a 2>/dev/null)))

# A step of `make test` that needs a tool this machine lacks prints one line
# naming the Debian packages that would enable it, and is skipped.  Under CI
# (CI=true), whose .ci/run installs everything, a skip is a failure.
#   $(call SKIP,what is skipped,packages)      in a recipe
HAVE = $(shell command -v $(1) >/dev/null 2>&1 && echo yes)
SKIP = @echo "skipped: $(1) (install $(2))"; \
       if [ "$$CI" = true ]; then echo "CI must skip nothing: $(1)"; exit 1; fi

# Later parts of the build add their own rules and test steps in mk/*.mk
# (TEST_EXTRA collects extra steps of `make test`, BENCH_EXTRA of `make bench`,
# FUZZ_TARGETS the libFuzzer targets the fuzz runs of mk/firmware.mk run).
TEST_EXTRA   :=
BENCH_EXTRA  :=
FUZZ_TARGETS :=
# The build's own rules first (an ARM image, a host C test suite), then
# every part's fragment.
include mk/rules.mk
-include $(filter-out mk/parts.mk mk/rules.mk,$(wildcard mk/*.mk))
# (a rule's prerequisites are expanded as make reads it: the fuzz runs'
# programs are named here, once every fragment has added its targets)
fuzz-short-run fuzz-long fuzz-merge: $(FUZZ_BINS)

# The robot images (mk/boards.mk) and what they cost: `make firmware-size`
# reports the core alone (mk/firmware.mk) and every image, and fails when an
# image is over its budget (docs/BOARDS.md).  Part of `make test`
# (added to TEST_EXTRA before the test rule below takes it).
firmware: firmware-images
firmware-size: firmware-images-size
TEST_EXTRA += firmware-size

.PHONY: all setup demo test check check-py ctest pytest bench firmware firmware-size clean

all: setup

setup: $(STAMP)

$(STAMP): host/pyproject.toml host/setup.py host/build_core.py host/fwparts.py mk/parts.mk \
          $(C_SOURCES) $(C_HEADERS) $(CDEFS)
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
# files' fixtures (recorded runs, servers, QEMU robots) stay shared.  Two
# workers a core: the QEMU robots in the loop answer round by round and
# leave a core mostly idle while they wait for each other, so a second
# worker's tests use it.
NPROC          := $(shell nproc 2>/dev/null || echo 2)
PYTEST_WORKERS ?= $(shell expr 2 \* $(NPROC))
pytest: $(STAMP)
	$(PY) -m pytest -q -n $(PYTEST_WORKERS) --dist loadfile tests

# ---- make check: the fast tier, run on every change --------------------------
# The C format check, the core's C unit tests (ASan, UBSan), ruff (make
# lint's) and the Python tests not marked slow (tests/conftest.py: no QEMU, no cross build, no
# package install).  It installs nothing: it needs the .venv of make setup
# and says so without it, or when the C changed since the package's C core
# was built (make setup rebuilds it; make test does so itself).
check: lint-c ctest check-py

check-py:
	@test -x $(PY) || { echo "make check: no $(VENV) here: run make setup once (it installs the package)"; exit 2; }
	@test -z "$$(find $(C_SOURCES) $(C_HEADERS) $(CDEFS) mk/parts.mk host/build_core.py -newer $(STAMP) 2>/dev/null | head -1)" -a -f $(STAMP) || \
	    { echo "make check: the C changed since the package's C core was built: run make setup (or make test)"; exit 2; }
	$(RUFF_CHECK)
	$(PY) -m pytest -q -n $(NPROC) --dist loadfile -m "not slow" tests

bench: $(STAMP) $(BENCH_EXTRA)
	$(PY) tools/bench.py

clean:
	rm -rf build host/build host/dist host/*.egg-info host/tripatrol/_core*.so .pytest_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV) out
