# The build's two recipes, written once (the Makefile includes this file
# before the parts' fragments, which call them):
#
#   $(call arm_image,ID,ELF,SOURCES,CFLAGS,LDSCRIPT,STACK,DEPS)
#       a bare-metal Cortex-M3 image ELF (with ELF's .bin, .hex and .map
#       beside it): every source compiled with $(ARM_FLAGS)
#       $(ARM_STACK_INFO) -g CFLAGS into ID_OBJDIR (default: obj/ beside
#       ELF; the stack reports read its .su and .ci files), linked with
#       $(ARM_LDFLAGS) -T LDSCRIPT (found in firmware/boards/lm3s or by its
#       path) and a stack reserve of STACK bytes (__stack_size).  Objects
#       depend on DEPS (headers, the fragment), and the image's flags are
#       kept in a file beside it (.flags), so that a change of flags (make
#       BOARD_STACK=...) rebuilds it.  The link prints the flash and RAM
#       the image takes (or runs ID_LD_REPORT, if set before the call).
#       It defines ID_OBJS (a caller may add objects:
#       ID_OBJS += x.o, with x.o a prerequisite of ELF) and ID_FILES (the
#       elf, bin and hex).
#       Use: $(eval $(call arm_image,...)).
#
#   $(call host_ctest,PART,TESTS,SOURCES,CFLAGS,DEPS)
#       a host C test suite: each TESTS file (files of one folder,
#       tests/<dir>/test_x.c) linked
#       with SOURCES into build/ctest/PART/test_x under
#       $(HOST_TEST_CFLAGS) (ASan, UBSan) CFLAGS -Itests/c, rebuilt when
#       DEPS change; `make ctest-PART` builds and runs them in order and is
#       a step of `make test`.  A part may call it again for tests that
#       link other sources: ctest-PART then runs those too (a double-colon
#       rule).  A TESTS file that is not a test_*.c (a vector tool a
#       Python test drives) is built and not run.
#       Use: $(eval $(call host_ctest,...)).

.PHONY: arm-image-flags-force
arm-image-flags-force:

# what a link prints by default: the flash and RAM the image takes
arm_ld_report = $(ARM_SIZE) $@ | tail -1 | awk '{ printf "  LD  $@: flash %d bytes, RAM %d (.data %d + .bss %d) + stack $(1)\n", $$1 + $$2, $$2 + $$3, $$2, $$3 }'

define arm_image
$(1)_OBJDIR ?= $(dir $(2))obj
$(1)_LD_REPORT ?= $$(call arm_ld_report,$(6))
$(1)_OBJS := $$(patsubst %.c,$$($(1)_OBJDIR)/%.o,$(3))
$(1)_CFLAGS := $$(ARM_FLAGS) $$(ARM_STACK_INFO) -g $(4)
$(1)_LDFLAGS := $$(ARM_LDFLAGS) -Wl,--defsym=__stack_size=$(6) -T $(5)

$(2:.elf=.flags): arm-image-flags-force
	@mkdir -p $$(@D)
	@echo '$$($(1)_CFLAGS) $$($(1)_LDFLAGS)' | cmp -s - $$@ || echo '$$($(1)_CFLAGS) $$($(1)_LDFLAGS)' > $$@

$$($(1)_OBJDIR)/%.o: %.c $(7) $(2:.elf=.flags)
	@mkdir -p $$(@D)
	@$$(ARM_CC) $$($(1)_CFLAGS) -c -o $$@ $$<

$(2): $$($(1)_OBJS) $(2:.elf=.flags) $$(wildcard firmware/boards/lm3s/*.ld $(5))
	@$$(ARM_CC) $$($(1)_LDFLAGS) -Wl,-Map=$(2:.elf=.map) -o $$@ $$($(1)_OBJS)
	@$$($(1)_LD_REPORT)

$(2:.elf=.bin): $(2)
	@$$(ARM_OBJCOPY) -O binary $$< $$@

$(2:.elf=.hex): $(2)
	@$$(ARM_OBJCOPY) -O ihex $$< $$@

$(1)_FILES := $(2) $(2:.elf=.bin) $(2:.elf=.hex)
endef

define host_ctest
ctest_$(1)_BINS := $$(patsubst %.c,build/ctest/$(1)/%,$$(notdir $(2)))

$$(ctest_$(1)_BINS): build/ctest/$(1)/%: $$(dir $$(firstword $(2)))%.c $(3) $(5) tests/c/check.h
	@mkdir -p $$(@D)
	@echo "CC $$@"
	@$$(CC) $$(HOST_TEST_CFLAGS) $(4) -Itests/c -o $$@ $$< $(3) -lm -pthread

.PHONY: ctest-$(1)
ctest-$(1):: $$(ctest_$(1)_BINS)
	@set -e; for t in $$(filter build/ctest/$(1)/test_%,$$^); do echo "== $$$$t"; $$$$t; done

TEST_EXTRA += $$(filter-out $$(TEST_EXTRA),ctest-$(1))
endef

# `make -s print-VAR`: a variable of the build as make sees it (the tests
# compare the Python build's file lists with make's)
print-%:
	@echo $($*)
