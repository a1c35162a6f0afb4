# The re-flash codec (firmware/reflash): random linear network coding over
# GF(2^8) per page of packets (tripatrol/rlnc.h; the choice of scheme and
# page size: tools/reflash_study.py).
#
#   make ctest-reflash   tests/reflash/test_rlnc.c, ASan + UBSan, and the
#                        line-driven codec build/ctest/reflash/rlnc_vectors
#                        that tests/test_reflash_codec.py compares with the
#                        Python reference; tests/reflash/test_reflash.c: the
#                        robot's and the gateway's engines (reflash_rx.c,
#                        reflash_tx.c) in the simulated swarm
#                        (host/csrc/reflash_world.c, its gateway the host's
#                        host/csrc/reflash_gateway.c) over the boot loader's
#                        staging calls and the tests' Ed25519 signer (in make test);
#                        tests/reflash/test_reflash_bridge.c: the gateway
#                        robot's serial-to-radio bridge under a fake clock
#   make arm-reflash     the codec, the engines, the robot's node and the bridge
#                        cross-compiled for the Cortex-M3, -Os -Werror: text/data/bss,
#                        sizeof(tp_rlnc_dec), sizeof(tp_reflash_rx) and
#                        the worst-case stacks (in make test when
#                        arm-none-eabi-gcc is installed)
#   make bench-reflash   decoding cost per packet on this host (-O2), and
#                        instructions per packet on the Cortex-M3 under
#                        qemu-system-arm -icount (in make bench)
#   build/fuzz/fuzz_rlnc the libFuzzer target tests/fuzz/fuzz_rlnc.c
#
# The page size the decoder holds: TP_RLNC_K_MAX (default 44) and
# TP_RLNC_PAYLOAD_MAX (default 26) in tripatrol/rlnc.h.

RFL_SRC   := firmware/reflash/src/gf256.c firmware/reflash/src/rlnc.c
RFL_HDR   := firmware/reflash/include/tripatrol/rlnc.h
RFL_INC   := -Ifirmware/reflash/include
RFL_CTEST := build/ctest/reflash
RFL_ARM   := build/arm-reflash
RFL_ARM_OBJ := $(RFL_ARM)/gf256.o $(RFL_ARM)/rlnc.o
# the engines: over the codec, the boot loader's staging calls, and SHA-256
# and the Ed25519 verifier through a tp_bootapi (a robot: the loader's table)
RFL_ENG_SRC := firmware/reflash/src/reflash_rx.c firmware/reflash/src/reflash_tx.c \
               firmware/reflash/src/reflash_ann.c firmware/reflash/src/reflash_chain.c
RFL_ENG_HDR := firmware/reflash/include/tripatrol/reflash.h
RFL_ENG_INC := $(RFL_INC) -Ifirmware/boot/include -Ifirmware/crypto/include
# the host's gateway (what `flash --swarm --port` runs) and the simulated world around it
RFL_GATEWAY := host/csrc/reflash_gateway.c
RFL_WORLD   := host/csrc/reflash_world.c $(RFL_GATEWAY)
RFL_ENG_DEPS := $(RFL_SRC) $(RFL_ENG_SRC) $(RFL_HDR) $(RFL_ENG_HDR) $(RFL_WORLD) host/csrc/reflash_world.h \
                host/csrc/reflash_gateway.h \
                $(wildcard firmware/boot/src/*.c firmware/boot/include/tripatrol/*.h) \
                $(wildcard firmware/crypto/src/*.c firmware/crypto/include/tripatrol/*.h)
RFL_ENG_ARM_OBJ := $(RFL_ARM)/reflash_rx.o $(RFL_ARM)/reflash_tx.o $(RFL_ARM)/reflash_ann.o $(RFL_ARM)/reflash_chain.o \
                   $(RFL_ARM)/reflash_node.o $(RFL_ARM)/reflash_bridge.o $(RFL_ARM)/frame.o
# the robot's engine with a radio's timing (what a robot image links)
RFL_NODE_SRC := firmware/reflash/src/reflash_node.c
RFL_NODE_HDR := firmware/reflash/include/tripatrol/reflash_node.h
# the gateway robot's serial-to-radio bridge (over the log part's frames)
RFL_BRIDGE_SRC := firmware/reflash/src/reflash_bridge.c firmware/log/src/frame.c
RFL_BRIDGE_HDR := firmware/reflash/include/tripatrol/reflash_bridge.h firmware/log/include/tripatrol/frame.h

# the codec's tests, and the line-driven codec a Python test drives
$(eval $(call host_ctest,reflash,tests/reflash/test_rlnc.c tests/reflash/rlnc_vectors.c,$(RFL_SRC),$(RFL_INC),\
    $(RFL_HDR) mk/reflash.mk))
RFL_BOOT_SRC := $(wildcard firmware/boot/src/*.c) $(wildcard firmware/crypto/src/*.c)
# (signed images: the tests' Ed25519 signer, tests/crypto/ed25519_sign.c)
RFL_SIGN_SRC := tests/crypto/ed25519_sign.c
$(eval $(call host_ctest,reflash,tests/reflash/test_reflash.c,$(RFL_SRC) $(RFL_ENG_SRC) $(RFL_WORLD) $(RFL_BOOT_SRC) \
    $(RFL_SIGN_SRC),$(RFL_ENG_INC) -Ihost/csrc -Itests/boot -Itests/crypto,$(RFL_ENG_DEPS) tests/boot/imgmake.h \
    mk/reflash.mk))
$(eval $(call host_ctest,reflash,tests/reflash/test_reflash_node.c,$(RFL_SRC) $(RFL_ENG_SRC) $(RFL_NODE_SRC) \
    $(RFL_WORLD) $(RFL_BOOT_SRC) $(RFL_SIGN_SRC),$(RFL_ENG_INC) -Ihost/csrc -Itests/boot -Itests/crypto,\
    $(RFL_NODE_HDR) $(RFL_ENG_DEPS) tests/boot/imgmake.h mk/reflash.mk))
$(eval $(call host_ctest,reflash,tests/reflash/test_reflash_bridge.c,$(RFL_BRIDGE_SRC),$(RFL_ENG_INC) \
    -Ifirmware/log/include,$(RFL_BRIDGE_HDR) $(RFL_NODE_HDR) $(RFL_ENG_HDR) mk/reflash.mk))

.PHONY: arm-reflash bench-reflash

# each object in its own directory: GCC names the .su/.ci files after it
$(RFL_ARM)/%.o: firmware/reflash/src/%.c $(RFL_HDR) mk/reflash.mk
	@mkdir -p $(@D)
	@cd $(@D) && $(ARM_CC) $(patsubst -I%,-I$(CURDIR)/%,$(ARM_FLAGS) $(RFL_INC)) $(ARM_STACK_INFO) \
	    -c -o $(notdir $@) $(CURDIR)/$<

$(RFL_ARM)/reflash_%.o: firmware/reflash/src/reflash_%.c $(RFL_HDR) $(RFL_ENG_HDR) $(RFL_NODE_HDR) \
                        $(RFL_BRIDGE_HDR) mk/reflash.mk
	@mkdir -p $(@D)
	@cd $(@D) && $(ARM_CC) $(patsubst -I%,-I$(CURDIR)/%,$(ARM_FLAGS) $(RFL_ENG_INC) -Ifirmware/log/include) $(ARM_STACK_INFO) \
	    -c -o $(notdir $@) $(CURDIR)/$<

# the bridge's frames (the log part's frame.c), so that its stacks count them
$(RFL_ARM)/frame.o: firmware/log/src/frame.c firmware/log/include/tripatrol/frame.h mk/reflash.mk
	@mkdir -p $(@D)
	@cd $(@D) && $(ARM_CC) $(patsubst -I%,-I$(CURDIR)/%,$(ARM_FLAGS) -Ifirmware/log/include) $(ARM_STACK_INFO) \
	    -c -o $(notdir $@) $(CURDIR)/$<

# sizeof(tp_reflash_rx), sizeof(tp_reflash_tx) on the Cortex-M3, read back from an object's symbols
$(RFL_ARM)/rfl_sizes.o: mk/reflash.mk $(RFL_HDR) $(RFL_ENG_HDR) $(RFL_NODE_HDR) $(RFL_BRIDGE_HDR)
	@mkdir -p $(@D)
	@printf '#include "tripatrol/reflash_bridge.h"\nchar rfl_rx[sizeof(tp_reflash_rx)];\nchar rfl_tx[sizeof(tp_reflash_tx)];\nchar rfl_node[sizeof(tp_reflash_node)];\nchar rfl_bridge[sizeof(tp_reflash_bridge)];\n' | \
	    $(ARM_CC) $(ARM_FLAGS) $(RFL_ENG_INC) -Ifirmware/log/include -fcommon -x c -c -o $@ -

# a bare-metal program for QEMU's lm3s6965evb (the memory map of tests/arm)
RFL_M3_FLAGS := $(ARM_FLAGS) $(RFL_INC) -Itests/arm
$(RFL_ARM)/m3_rlnc.elf: tests/reflash/m3_rlnc.c tests/arm/m3rig.h $(RFL_SRC) $(RFL_HDR) tests/arm/lm3s.ld mk/reflash.mk
	@mkdir -p $(@D)
	@$(ARM_CC) $(RFL_M3_FLAGS) $(ARM_TEST_LINK) -Wl,-e,m3_reset -o $@ tests/reflash/m3_rlnc.c $(RFL_SRC)

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-reflash: $(RFL_ARM_OBJ) $(RFL_ENG_ARM_OBJ) $(RFL_ARM)/rfl_sizes.o $(RFL_ARM)/m3_rlnc.elf $(BOOT_ARM_OBJ) \
             $(CRYPTO_ARM_OBJ)
	@$(ARM_SIZE) -t $(RFL_ARM_OBJ) | tail -1 | \
	    awk '{ printf "re-flash codec (GF(256), RLNC) on the Cortex-M3, -Os: text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@$(ARM_SIZE) -t $(RFL_ARM)/reflash_rx.o $(RFL_ARM)/reflash_ann.o $(RFL_ARM)/reflash_chain.o | tail -1 | \
	    awk '{ printf "robot engine (reflash_rx + the announcement + the page chain): text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@$(ARM_SIZE) -t $(RFL_ARM)/reflash_tx.o | tail -1 | \
	    awk '{ printf "gateway engine (reflash_tx): text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@$(ARM_SIZE) -t $(RFL_ARM)/reflash_node.o | tail -1 | \
	    awk '{ printf "robot node (reflash_node: report slots, the offer while patrolling): text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@$(ARM_SIZE) -t $(RFL_ARM)/reflash_bridge.o | tail -1 | \
	    awk '{ printf "gateway robot bridge (reflash_bridge: serial to radio, the report window): text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@arm-none-eabi-nm -S --radix=d $(RFL_ARM)/rfl_sizes.o | \
	    awk '$$4 == "rfl_rx" { printf "   robot state: sizeof(tp_reflash_rx) = %d bytes (the decoder included)\n", $$2 + 0 } \
	         $$4 == "rfl_tx" { printf "   gateway state: sizeof(tp_reflash_tx) = %d bytes\n", $$2 + 0 } \
	         $$4 == "rfl_node" { printf "   robot node: sizeof(tp_reflash_node) = %d bytes (the engine included)\n", $$2 + 0 } \
	         $$4 == "rfl_bridge" { printf "   bridge: sizeof(tp_reflash_bridge) = %d bytes (the frame decoder included)\n", $$2 + 0 }'
	@set -e; for f in tp_reflash_rx_hear tp_reflash_tx_next tp_reflash_tx_init tp_reflash_node_hear \
	                  tp_reflash_node_poll tp_reflash_offer_hear; do \
	    $(PYTHON) tests/arm/stack_usage.py $$f $(RFL_ARM)/*.ci $(BOOT_ARM_OBJ:.o=.ci) $(CRYPTO_ARM_OBJ:.o=.ci) | \
	        sed -n 1p | sed -e 's/^/   /' -e 's/$$/ (the flash and read callbacks and the loader table calls not included)/'; done
	@set -e; for f in tp_reflash_bridge_host tp_reflash_bridge_hear tp_reflash_bridge_poll; do \
	    $(PYTHON) tests/arm/stack_usage.py $$f $(RFL_ARM)/*.ci | \
	        sed -n 1p | sed -e 's/^/   /' -e 's/$$/ (frames included; the radio and host callbacks not)/'; done
	@arm-none-eabi-nm -S --radix=d $(RFL_ARM)/m3_rlnc.elf | \
	    awk '$$4 == "m3_dec" { printf "   decoder state: sizeof(tp_rlnc_dec) = %d bytes (TP_RLNC_K_MAX packets of TP_RLNC_PAYLOAD_MAX bytes)\n", $$2 + 0 }'
	@$(PYTHON) tests/arm/stack_usage.py tp_rlnc_dec_add $(RFL_ARM)/*.ci | sed 's/^/   /'
	@$(PYTHON) tests/arm/stack_usage.py tp_rlnc_encode $(RFL_ARM)/*.ci | sed -n 1p | sed 's/^/   /'
else
arm-reflash:
	$(call SKIP,the Cortex-M3 build of the re-flash codec,gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif

TEST_EXTRA += arm-reflash

# ---- benchmarks --------------------------------------------------------------
build/bench/bench_rlnc: tests/reflash/bench_rlnc.c $(RFL_SRC) $(RFL_HDR)
	@mkdir -p $(@D)
	$(CC) $(C_STRICT) -O2 $(RFL_INC) -o $@ tests/reflash/bench_rlnc.c $(RFL_SRC)

QEMU_ARM ?= qemu-system-arm
bench-reflash: build/bench/bench_rlnc
	@build/bench/bench_rlnc
ifeq ($(call HAVE,$(QEMU_ARM))$(call HAVE,$(ARM_CC)),yesyes)
	@$(MAKE) --no-print-directory $(RFL_ARM)/m3_rlnc.elf
	@rc=0; timeout 120 $(QEMU_ARM) -M lm3s6965evb -nographic -monitor none -serial stdio -icount shift=0 \
	    -semihosting-config enable=on,target=native -kernel $(RFL_ARM)/m3_rlnc.elf > $(RFL_ARM)/qemu.log 2>&1 || rc=$$?; \
	    grep -v 'Timer with period zero' $(RFL_ARM)/qemu.log | tr -d '\r'; \
	    if [ $$rc -ne 0 ]; then echo "bench-reflash: the Cortex-M3 program failed ($$rc)"; exit 1; fi
else
	$(call SKIP,instructions per packet on the Cortex-M3 under QEMU,qemu-system-arm gcc-arm-none-eabi)
endif
BENCH_EXTRA += bench-reflash

# ---- the fuzz target (tests/fuzz/fuzz_rlnc.c) ----------------------------------
build/fuzz/fuzz_rlnc: tests/fuzz/fuzz_rlnc.c $(RFL_SRC) $(RFL_HDR)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(RFL_INC) -o $@ tests/fuzz/fuzz_rlnc.c $(RFL_SRC)

# ---- swarm-host: the simulated swarm behind a TCP port (host/bootsim/swarm_main.c) ----
# A host's gateway engine (tripatrol.reflash.Gateway) drives it as it would
# drive real robots through a bridge robot: radio messages framed (COBS +
# CRC-16, firmware/log frame.c) one way, the reports heard the other.
#   make swarm-host      build/boot/swarm-host (ASan + UBSan)
SWARM_HOST := build/boot/swarm-host
$(SWARM_HOST): host/bootsim/swarm_main.c host/bootsim/keyin.h $(RFL_BRIDGE_SRC) $(RFL_BRIDGE_HDR) $(RFL_NODE_HDR) $(RFL_ENG_DEPS) mk/reflash.mk
	@mkdir -p $(@D)
	@echo "CC $@"
	@$(CC) $(HOST_TEST_CFLAGS) -D_POSIX_C_SOURCE=200809L -D_ISOC11_SOURCE \
	    $(RFL_ENG_INC) -Ifirmware/log/include -Ihost/csrc -o $@ $< $(RFL_BRIDGE_SRC) \
	    $(RFL_SRC) $(RFL_ENG_SRC) $(RFL_WORLD) $(RFL_BOOT_SRC)

.PHONY: swarm-host
swarm-host: $(SWARM_HOST)
