# The firmware core's extra build steps (see docs/FIRMWARE.md).
#
#   make fuzz-short       a few seconds of each libFuzzer target (in make test)
#   make fuzz-long        millions of inputs per target (FUZZ_RUNS), then
#   make fuzz-merge       shrink what was found into tests/fuzz/corpus
#   make firmware-size    (the Makefile's) + a linked Cortex-M3 image with a
#                         static tp_node: flash, RAM and worst-case stack
#   make firmware-qemu    run that image in QEMU (lm3s6965evb): measured stack,
#                         a patrol served on the Cortex-M3 (in make test when
#                         qemu-system-arm is installed)
#   make ctest-aarch64    the table tests through the NEON lookup, under
#                         qemu-aarch64 (in make test when the tools are there)
#   make bench-node       cost of one robot-round (in make bench)

FW_CORE_SRC := $(wildcard firmware/core/src/*.c)
FW_CORE     := $(basename $(notdir $(FW_CORE_SRC)))

# ---- fuzzing ------------------------------------------------------------
# libFuzzer targets (tests/fuzz/README.md), built with clang, ASan and UBSan.
# Without clang or its fuzzer runtime, fuzz-short says it is skipped; with
# CI=true (CI installs everything) that is a failure instead.
FUZZ_CC    ?= clang
FUZZ_FLAGS := $(HOST_CFLAGS) $(FW_INCS) -Ihost/csrc \
              -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
FUZZ_TIME  ?= 3
FUZZ_RUNS  ?= 5000000
FUZZ_TARGETS += wire node frame logrec logcan snapshot boot crypto ed25519 rlnc rone_ir
FUZZ_BINS   = $(patsubst %,build/fuzz/fuzz_%,$(FUZZ_TARGETS))
# Per target libFuzzer options of the runs (not of merges): inputs long
# enough for every path (the longest frame and an overlong one; logger,
# CAN and boot loader scripts; the largest snapshot, TP_SNAP_MAX = 801
# bytes, and longer; a few IR frames, each hundreds of ticks), short
# enough to keep the runs fast.
FUZZ_OPTS_frame    := -max_len=320
FUZZ_OPTS_logrec   := -max_len=384
FUZZ_OPTS_logcan   := -max_len=400
FUZZ_OPTS_snapshot := -max_len=900
FUZZ_OPTS_boot     := -max_len=512
FUZZ_OPTS_crypto   := -max_len=600
FUZZ_OPTS_ed25519  := -max_len=600
FUZZ_OPTS_rlnc     := -max_len=2048
FUZZ_OPTS_rone_ir  := -max_len=512
fuzz_rp := )
FUZZ_OPTS_CASE = case $$t in $(foreach t,$(FUZZ_TARGETS),$(t)$(fuzz_rp) opts='$(FUZZ_OPTS_$(t))';;) esac
FUZZ_LOG_SRC := $(wildcard firmware/log/src/*.c)
FUZZ_HOST_H  := $(wildcard host/csrc/*.h)

build/fuzz/fuzz_wire: tests/fuzz/fuzz_wire.c firmware/core/src/wire.c $(FW_HEADERS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ tests/fuzz/fuzz_wire.c firmware/core/src/wire.c

build/fuzz/fuzz_node: tests/fuzz/fuzz_node.c $(FW_CORE_SRC) $(FW_HEADERS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ tests/fuzz/fuzz_node.c $(FW_CORE_SRC)

build/fuzz/fuzz_frame: tests/fuzz/fuzz_frame.c firmware/log/src/frame.c $(FW_HEADERS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ tests/fuzz/fuzz_frame.c firmware/log/src/frame.c

# the logger's ROUND and DROPS records come from a node: the core is linked in
build/fuzz/fuzz_logrec: tests/fuzz/fuzz_logrec.c $(FUZZ_LOG_SRC) \
                        host/csrc/logcan_reasm.c $(FW_CORE_SRC) $(FW_HEADERS) $(FUZZ_HOST_H)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ tests/fuzz/fuzz_logrec.c $(FUZZ_LOG_SRC) \
	    host/csrc/logcan_reasm.c $(FW_CORE_SRC)

build/fuzz/fuzz_logcan: tests/fuzz/fuzz_logcan.c firmware/log/src/logcan.c host/csrc/logcan_reasm.c \
                        $(FW_HEADERS) $(FUZZ_HOST_H)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ tests/fuzz/fuzz_logcan.c firmware/log/src/logcan.c \
	    host/csrc/logcan_reasm.c

# the snapshot decoder (host) against the encoder (robot); a decoded node is stepped
build/fuzz/fuzz_snapshot: tests/fuzz/fuzz_snapshot.c firmware/log/src/snapshot.c host/csrc/snapdec.c \
                          $(FW_CORE_SRC) $(FW_HEADERS) $(FUZZ_HOST_H)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ tests/fuzz/fuzz_snapshot.c firmware/log/src/snapshot.c \
	    host/csrc/snapdec.c $(FW_CORE_SRC)

.PHONY: fuzz-short fuzz-short-run fuzz-long fuzz-merge fuzz-seeds
# Can $(FUZZ_CC) link a libFuzzer target with the sanitizers?
FUZZ_PROBE = printf 'int LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n)\n{ (void)d; (void)n; return 0; }\n' \
    | $(FUZZ_CC) -x c -fsanitize=fuzzer,address,undefined -o build/fuzz/probe - > build/fuzz/probe.log 2>&1

fuzz-short:
	@mkdir -p build/fuzz; \
	if ! { $(FUZZ_PROBE); }; then \
	    if [ "$$CI" = true ]; then \
	        cat build/fuzz/probe.log; \
	        echo "fuzz-short: $(FUZZ_CC) or its fuzzer runtime is missing (CI=true: install clang libclang-rt-14-dev)"; \
	        exit 1; \
	    fi; \
	    echo "skipped: fuzz-short (install clang libclang-rt-14-dev)"; \
	    exit 0; \
	fi; \
	$(MAKE) --no-print-directory fuzz-short-run

# New inputs go to build/fuzz/short-*/ (the committed corpus is only read).
# (fuzz-short-run, fuzz-long and fuzz-merge build FUZZ_BINS: the Makefile
# names them once every fragment has added to FUZZ_TARGETS)
fuzz-short-run:
	@set -e; for t in $(FUZZ_TARGETS); do \
	    $(FUZZ_OPTS_CASE); \
	    mkdir -p build/fuzz/short-$$t; \
	    if ! build/fuzz/fuzz_$$t $$opts -max_total_time=$(FUZZ_TIME) -print_final_stats=1 \
	        -artifact_prefix=build/fuzz/ build/fuzz/short-$$t tests/fuzz/corpus/$$t \
	        > build/fuzz/short-$$t.log 2>&1; then \
	        tail -40 build/fuzz/short-$$t.log; echo "fuzz-short: fuzz_$$t failed"; exit 1; fi; \
	    echo "fuzz_$$t: $$(sed -n 's/^stat::number_of_executed_units: *//p' build/fuzz/short-$$t.log | tail -1) inputs in $(FUZZ_TIME) s, no failure"; \
	done

# A failure stops the loop and fails (its input is build/fuzz/crash-*).
fuzz-long:
	@set -e; for t in $(FUZZ_TARGETS); do \
	    $(FUZZ_OPTS_CASE); \
	    mkdir -p build/fuzz/work-$$t; \
	    start=$$(date +%s); \
	    if ! build/fuzz/fuzz_$$t $$opts -runs=$(FUZZ_RUNS) -print_final_stats=1 \
	        -artifact_prefix=build/fuzz/ build/fuzz/work-$$t tests/fuzz/corpus/$$t \
	        > build/fuzz/long-$$t.log 2>&1; then \
	        tail -40 build/fuzz/long-$$t.log; echo "fuzz-long: fuzz_$$t failed"; exit 1; fi; \
	    tail -8 build/fuzz/long-$$t.log; \
	    echo "fuzz_$$t: $$(sed -n 's/^stat::number_of_executed_units: *//p' build/fuzz/long-$$t.log | tail -1) inputs in $$(( $$(date +%s) - start )) s, no failure"; \
	done

# Keep the committed corpus small: the seeds plus a minimal set covering the
# same edges (-use_counters=0: edge coverage only, not hit counts).
fuzz-merge:
	@set -e; for t in $(FUZZ_TARGETS); do \
	    rm -rf build/fuzz/merged-$$t; mkdir -p build/fuzz/merged-$$t build/fuzz/work-$$t; \
	    build/fuzz/fuzz_$$t -merge=1 -use_counters=0 build/fuzz/merged-$$t tests/fuzz/corpus/$$t \
	        build/fuzz/work-$$t > build/fuzz/merge-$$t.log 2>&1; \
	    find tests/fuzz/corpus/$$t -type f ! -name 'seed-*' -delete; \
	    for f in build/fuzz/merged-$$t/*; do \
	        dup=0; for s in tests/fuzz/corpus/$$t/seed-*; do cmp -s $$f $$s && dup=1; done; \
	        [ $$dup = 1 ] || cp $$f tests/fuzz/corpus/$$t/; \
	    done; \
	    echo "corpus/$$t: $$(ls tests/fuzz/corpus/$$t | wc -l) files, $$(du -sk tests/fuzz/corpus/$$t | cut -f1) KB"; \
	done

# (the snapshot seeds are real snapshots of an emulated run: the package)
fuzz-seeds: $(STAMP)
	$(PY) tests/fuzz/seeds.py

TEST_EXTRA += fuzz-short

# ---- Cortex-M3: a linked image, its sizes and its stack ---------------------
ARM_PROBE     := build/arm-probe
ARM_CORE_OBJS := $(patsubst %,$(ARM_PROBE)/%.o,$(FW_CORE))

$(ARM_PROBE)/%.o: firmware/core/src/%.c $(C_HEADERS)
	@mkdir -p $(@D)
	@cd $(@D) && $(ARM_CC) $(patsubst -I%,-I$(CURDIR)/%,$(ARM_FLAGS)) $(ARM_STACK_INFO) \
	    -c -o $(notdir $@) $(CURDIR)/$<

$(ARM_PROBE)/probe.o: tests/arm/probe.c tests/arm/m3rig.h $(C_HEADERS)
	@mkdir -p $(@D)
	@$(ARM_CC) $(ARM_FLAGS) -Itests/arm -c -o $@ $<

$(ARM_PROBE)/probe.elf: $(ARM_PROBE)/probe.o $(ARM_CORE_OBJS) tests/arm/lm3s.ld
	@$(ARM_CC) $(ARM_TEST_LINK) -o $@ $(ARM_PROBE)/probe.o $(ARM_CORE_OBJS)

.PHONY: firmware-report firmware-qemu bench-node
ifeq ($(call HAVE,$(ARM_CC)),yes)
firmware-report: $(ARM_PROBE)/probe.elf
	@echo "== firmware core on the Cortex-M3, -Os:"
	@$(ARM_SIZE) -t $(ARM_CORE_OBJS) | tail -1 | \
	    awk '{ printf "   core objects: text %d, data %d, bss %d bytes (no globals)\n", $$1, $$2, $$3 }'
	@$(ARM_SIZE) $< | tail -1 | \
	    awk '{ printf "   probe image (core + 2 robots + newlib memset/memcpy): flash %d, RAM %d bytes\n", $$1 + $$2, $$2 + $$3 }'
	@arm-none-eabi-nm -S --radix=d $< | awk '$$4 == "probe_owner" { printf "   one robot: sizeof(tp_node) = %d bytes in .bss\n", $$2 + 0 }'
	@$(PYTHON) tests/arm/stack_usage.py tp_node_step $(ARM_PROBE)/*.ci | sed 's/^/   /'
else
firmware-report:
	$(call SKIP,the Cortex-M3 build of the core,gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif

firmware-size: firmware-report

QEMU_ARM ?= qemu-system-arm
ifeq ($(call HAVE,$(QEMU_ARM))$(call HAVE,$(ARM_CC)),yesyes)
firmware-qemu: $(ARM_PROBE)/probe.elf
	@rc=0; timeout 60 $(QEMU_ARM) -M lm3s6965evb -nographic -monitor none -serial stdio \
	    -semihosting-config enable=on,target=native -kernel $< > $(ARM_PROBE)/qemu.log 2>&1 || rc=$$?; \
	    grep -v 'Timer with period zero' $(ARM_PROBE)/qemu.log | tr -d '\r'; \
	    if [ $$rc -ne 0 ]; then echo "firmware-qemu: the probe failed ($$rc)"; exit 1; fi
else
firmware-qemu:
	$(call SKIP,the core's probe image under QEMU,qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif
TEST_EXTRA += firmware-qemu

# ---- the lookups' NEON path, on 64-bit ARM under QEMU ------------------------
# tripatrol/idmatch.h compares ids with SSE2 on x86 hosts, NEON on 64-bit ARM
# hosts and plain C on the robot.  `make ctest` covers the host's own path
# and the plain one; on an x86 machine with the aarch64 cross compiler and
# qemu-user this runs the table tests through the NEON path too.
A64_CC   ?= aarch64-linux-gnu-gcc
QEMU_A64 ?= qemu-aarch64
A64_TESTS := $(patsubst %,build/a64/%,test_neighbours test_neighbours_portable \
                                      test_triangles test_triangles_portable)

build/a64/%: tests/c/%.c $(FW_CORE_SRC) $(FW_HEADERS) tests/c/check.h
	@mkdir -p $(@D)
	$(A64_CC) $(C_STRICT) -O2 -static $(FW_INCS) $(HOST_FAST) -Itests/c \
	    -o $@ $< $(FW_CORE_SRC)

.PHONY: ctest-aarch64
ifeq ($(call HAVE,$(A64_CC))$(call HAVE,$(QEMU_A64)),yesyes)
ctest-aarch64: $(A64_TESTS)
	@set -e; for t in $(A64_TESTS); do echo "== $$t (aarch64, qemu)"; $(QEMU_A64) $$t; done
else
ctest-aarch64:
	$(call SKIP,the NEON lookups under qemu-aarch64,gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user)
endif
# (an aarch64 machine runs the NEON path natively in `make ctest`)
ifeq ($(shell uname -m),x86_64)
TEST_EXTRA += ctest-aarch64
endif

# ---- the cost of a robot-round ---------------------------------------------
build/bench/bench_node: tests/c/bench_node.c $(FW_CORE_SRC) $(FW_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(C_STRICT) -O3 -flto $(FW_INCS) $(HOST_FAST) -o $@ tests/c/bench_node.c $(FW_CORE_SRC)

bench-node: build/bench/bench_node
	@build/bench/bench_node 14 14 4000
	@build/bench/bench_node 100 100 200
	@build/bench/bench_node 316 316 40

BENCH_EXTRA += bench-node

# ---- the robot part without a CAN sink -----------------------------------
# tests/c/test_robot_nocan.c (in `make ctest`): test_robot.c against
# robot.c built with TP_ROBOT_CAN=0, as the tpboot robot image builds it;
# every other object is `make ctest`'s (this rule, not the Makefile's
# pattern rule: an explicit rule wins).
CTEST_NOCAN_OBJS := $(filter-out build/ctest/obj/firmware/robot/src/robot.o,$(CTEST_OBJS))

build/ctest/test_robot_nocan: tests/c/test_robot_nocan.c tests/c/test_robot.c firmware/robot/src/robot.c \
                              $(CTEST_NOCAN_OBJS) $(C_HEADERS) $(wildcard tests/c/*.h)
	@mkdir -p $(@D)
	@echo "CC $@ (TP_ROBOT_CAN=0)"
	@$(CC) $(CTEST_FLAGS) $(SANITIZE) -DTP_ROBOT_CAN=0 -o $@ $< firmware/robot/src/robot.c \
	    $(CTEST_NOCAN_OBJS) -lm -pthread
