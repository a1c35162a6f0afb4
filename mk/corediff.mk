# The firmware core against the core of a base commit, side by side
# (tests/corediff): a change that is meant to make the core faster and
# nothing else must leave every robot's bytes as they were.
#
#   make ctest-corediff   swarms with loss, unsynchronised clocks, deaths
#                         and hostile input on both cores, every robot's
#                         bytes compared every tick, ASan + UBSan (in make test)
#   make fuzz-corediff    libFuzzer: both cores fed the same hostile inbox
#                         (the fuzz_node corpus as seeds), FUZZ_TIME seconds
#                         (in make test with clang)
#
# CORE_BASE is the commit whose core the tree's is compared with: the core
# before its receive path was made faster.  Its sources come from git (git
# archive) into build/corediff/base; its functions are renamed base_tp_*
# (objcopy) so that both cores link into one program.  Without git or that
# commit the steps are skipped with one line.

CORE_BASE ?= aac5410893276e4436948a0f719c6711c0150d61
CD_DIR    := build/corediff
CD_BASE   := $(CD_DIR)/base
CD_SRC    := tests/corediff
CD_HDRS   := $(CD_SRC)/corediff.h tests/c/tpworld.h
# the base's own headers and SIMD lookups, before this tree's
CD_BASE_INCS := -I$(CD_BASE)/firmware/core/include $(SIMD_LOOKUP) -I$(CD_BASE)/host/csrc \
                -Ihost/csrc -Itests/c -I$(CD_SRC)
CD_NEW_INCS  := $(FW_INCS) $(HOST_FAST) -Itests/c -I$(CD_SRC)
CD_CFLAGS    := $(HOST_TEST_CFLAGS)
CD_OK     = $(shell git cat-file -e $(CORE_BASE)^{commit} 2>/dev/null && echo yes)

# The base's core sources, exported once.
$(CD_BASE)/.exported:
	@rm -rf $(CD_BASE) && mkdir -p $(CD_BASE)
	@git archive $(CORE_BASE) firmware/core host/csrc/idmatch_simd.h | tar -x -C $(CD_BASE)
	@touch $@

# $(call CD_RENAMED,compiler,flags,out): the base's core in one object, its
# functions renamed base_tp_*, and the header that renames their callers
define CD_RENAMED
	@rm -rf $(3).d && mkdir -p $(3).d
	@for f in $(CD_BASE)/firmware/core/src/*.c; do \
	    $(1) $(2) -I$(CD_BASE)/firmware/core/include $(SIMD_LOOKUP) -I$(CD_BASE)/host/csrc \
	        -c -o $(3).d/$$(basename $$f .c).o $$f || exit 1; done
	@ld -r -o $(3).all $(3).d/*.o
	@nm -g --defined-only $(3).all | awk '$$3 ~ /^tp_/ { print $$3, "base_" $$3 }' > $(3).syms
	@objcopy --redefine-syms=$(3).syms $(3).all $(3)
	@awk '{ print "#define " $$1 " " $$2 }' $(3).syms > $(3).h
endef

$(CD_DIR)/base_core.o: $(CD_BASE)/.exported mk/corediff.mk
	$(call CD_RENAMED,$(CC),$(CD_CFLAGS),$@)

$(CD_DIR)/cd_world_base.o: $(CD_SRC)/cd_world.c $(CD_HDRS) $(CD_DIR)/base_core.o
	@$(CC) $(CD_CFLAGS) $(CD_BASE_INCS) -include $(CD_DIR)/base_core.o.h -DCD_SIDE=cd_side_base \
	    -c -o $@ $<

$(CD_DIR)/cd_world_new.o: $(CD_SRC)/cd_world.c $(CD_HDRS) $(FW_HEADERS)
	@mkdir -p $(@D)
	@$(CC) $(CD_CFLAGS) $(CD_NEW_INCS) -DCD_SIDE=cd_side_new -c -o $@ $<

# (mk/firmware.mk, read after this file, names them FW_CORE_SRC)
CD_CORE_SRC := $(wildcard firmware/core/src/*.c)
CD_NEW_CORE := $(patsubst %.c,build/ctest/obj/%.o,$(CD_CORE_SRC))

$(CD_DIR)/corediff: $(CD_SRC)/corediff.c $(CD_DIR)/cd_world_new.o $(CD_DIR)/cd_world_base.o \
                    $(CD_NEW_CORE) $(CD_DIR)/base_core.o $(CD_HDRS) $(FW_HEADERS)
	@echo "CC $@"
	@$(CC) $(CD_CFLAGS) $(CD_NEW_INCS) -o $@ $< $(CD_DIR)/cd_world_new.o $(CD_DIR)/cd_world_base.o \
	    $(CD_NEW_CORE) $(CD_DIR)/base_core.o -lm

# ---- the fuzz target: the same, built by clang with libFuzzer -----------------
CD_FUZZ_FLAGS := $(HOST_CFLAGS) -fsanitize=fuzzer-no-link,address,undefined \
                 -fno-sanitize-recover=all

$(CD_DIR)/fuzz_base_core.o: $(CD_BASE)/.exported mk/corediff.mk
	$(call CD_RENAMED,$(FUZZ_CC),$(CD_FUZZ_FLAGS),$@)

$(CD_DIR)/fuzz_corediff: $(CD_SRC)/fuzz_corediff.c $(CD_SRC)/cd_world.c $(CD_HDRS) $(CD_CORE_SRC) \
                         $(FW_HEADERS) $(CD_DIR)/fuzz_base_core.o
	@$(FUZZ_CC) $(CD_FUZZ_FLAGS) $(CD_BASE_INCS) -include $(CD_DIR)/fuzz_base_core.o.h \
	    -DCD_SIDE=cd_side_base -c -o $(CD_DIR)/fuzz_cd_world_base.o $(CD_SRC)/cd_world.c
	@$(FUZZ_CC) $(CD_FUZZ_FLAGS) $(CD_NEW_INCS) -DCD_SIDE=cd_side_new \
	    -c -o $(CD_DIR)/fuzz_cd_world_new.o $(CD_SRC)/cd_world.c
	$(FUZZ_CC) $(CD_FUZZ_FLAGS) -fsanitize=fuzzer $(CD_NEW_INCS) -o $@ $(CD_SRC)/fuzz_corediff.c \
	    $(CD_DIR)/fuzz_cd_world_new.o $(CD_DIR)/fuzz_cd_world_base.o $(CD_CORE_SRC) \
	    $(CD_DIR)/fuzz_base_core.o -lm

.PHONY: ctest-corediff fuzz-corediff
ifeq ($(call HAVE,git)$(CD_OK),yesyes)
ctest-corediff: $(CD_DIR)/corediff
	@echo "== $<"
	@$<

fuzz-corediff:
	@mkdir -p build/fuzz; \
	if ! { $(FUZZ_PROBE); }; then \
	    if [ "$$CI" = true ]; then echo "fuzz-corediff: $(FUZZ_CC) or its fuzzer runtime is missing"; exit 1; fi; \
	    echo "skipped: fuzz-corediff (install clang libclang-rt-14-dev)"; exit 0; \
	fi; \
	$(MAKE) --no-print-directory $(CD_DIR)/fuzz_corediff && \
	mkdir -p $(CD_DIR)/fuzz-work && \
	if ! $(CD_DIR)/fuzz_corediff -max_len=2048 -max_total_time=$(FUZZ_TIME) -print_final_stats=1 \
	    -artifact_prefix=$(CD_DIR)/ $(CD_DIR)/fuzz-work tests/fuzz/corpus/node \
	    > $(CD_DIR)/fuzz.log 2>&1; then \
	    tail -30 $(CD_DIR)/fuzz.log; echo "fuzz-corediff: the cores parted (input: $(CD_DIR)/crash-*)"; exit 1; fi; \
	echo "fuzz_corediff: $$(sed -n 's/^stat::number_of_executed_units: *//p' $(CD_DIR)/fuzz.log | tail -1) inputs in $(FUZZ_TIME) s, the same bytes"
else
ctest-corediff fuzz-corediff:
	@echo "skipped: $@ (needs git and commit $(CORE_BASE) in the history: the base core)"; \
	if [ "$$CI" = true ]; then echo "CI must skip nothing: $@"; exit 1; fi
endif

TEST_EXTRA += ctest-corediff fuzz-corediff
