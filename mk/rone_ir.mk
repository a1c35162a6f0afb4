# The r-one's IR driver (firmware/drivers/rone_ir: the portable frame,
# check, schedule and receiver in rone_ir.c, the LM3S8962 registers in
# rone_ir_hw.c) and its tests against a pin-level model of several robots
# through a geometric medium (tests/drivers/rone_ir_model.c).
#
#   make ctest-rone-ir     the driver on the host, its registers in the
#                          model, under ASan/UBSan (in make test)
#   make arm-rone-ir       the driver cross-compiled for the Cortex-M3 with
#                          -Werror: its sizes and the tick's worst-case
#                          stack (in make test when arm-none-eabi-gcc is
#                          installed)
#   make bench-rone-ir-m3  the tick on the Cortex-M3 under QEMU: instructions
#                          of an idle tick, a sampling tick, a shifting tick
#                          and the tick that decodes a frame (in make bench
#                          when qemu-system-arm is installed)
#
# The fuzz target tests/fuzz/fuzz_rone_ir.c (FUZZ_TARGETS in mk/firmware.mk)
# is built here.

RONE_IR_DIR   := firmware/drivers/rone_ir
RONE_IR_SRC   := $(RONE_IR_DIR)/rone_ir.c $(RONE_IR_DIR)/rone_ir_hw.c
RONE_IR_HDR   := $(RONE_IR_DIR)/rone_ir.h $(RONE_IR_DIR)/rone_ir_hw.h
RONE_IR_FWH   := firmware/core/include/tripatrol/types.h
RONE_IR_MODEL := tests/drivers/rone_ir_model.c tests/drivers/rone_ir_model.h host/csrc/rone_irgeom.c \
                 host/csrc/rone_irgeom.h

# The driver's register accesses and its pre-emption points go to the
# model: TP_RONE_IR_MODEL_HOOKS with the model's header included first.
$(eval $(call host_ctest,rone-ir,tests/drivers/test_rone_ir.c,tests/drivers/rone_ir_model.c \
    host/csrc/rone_irgeom.c $(RONE_IR_SRC),$(FW_INCS) -I$(RONE_IR_DIR) -Itests/drivers -Ihost/csrc \
    -DTP_RONE_IR_MODEL_HOOKS -include tests/drivers/rone_ir_model.h,$(RONE_IR_MODEL) $(RONE_IR_HDR) \
    $(RONE_IR_FWH) mk/rone_ir.mk))

.PHONY: arm-rone-ir bench-rone-ir-m3

RONE_IR_ARM     := build/arm-drivers/rone_ir
RONE_IR_ARM_OBJ := $(RONE_IR_ARM)/rone_ir.o $(RONE_IR_ARM)/rone_ir_hw.o

$(RONE_IR_ARM)/%.o: $(RONE_IR_DIR)/%.c $(RONE_IR_HDR) $(RONE_IR_FWH) mk/rone_ir.mk
	@mkdir -p $(@D)
	@$(ARM_CC) $(ARM_FLAGS) -I$(RONE_IR_DIR) $(ARM_STACK_INFO) -c -o $@ $<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-rone-ir: $(RONE_IR_ARM_OBJ)
	@$(ARM_SIZE) $(RONE_IR_ARM)/rone_ir.o | tail -1 | \
	    awk '{ printf "rone_ir (portable) on the Cortex-M3, -Os: text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@$(ARM_SIZE) $(RONE_IR_ARM)/rone_ir_hw.o | tail -1 | \
	    awk '{ printf "rone_ir_hw (registers) on the Cortex-M3, -Os: text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@out=$$($(PYTHON) tests/arm/stack_usage.py tp_rone_ir_hw_isr $(RONE_IR_ARM_OBJ:.o=.ci)) || { echo "$$out"; exit 1; }; \
	    echo "$$out" | sed -n '1s/^/   /p'
else
arm-rone-ir:
	$(call SKIP,the Cortex-M3 build of the IR driver,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-rone-ir

# the fuzz target (tests/fuzz/fuzz_rone_ir.c)
build/fuzz/fuzz_rone_ir: tests/fuzz/fuzz_rone_ir.c $(RONE_IR_DIR)/rone_ir.c $(RONE_IR_HDR) $(RONE_IR_FWH)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) -I$(RONE_IR_DIR) -o $@ tests/fuzz/fuzz_rone_ir.c $(RONE_IR_DIR)/rone_ir.c

# ---- the tick on the Cortex-M3 under QEMU: instructions -----------------------
RONE_IR_M3      := $(RONE_IR_ARM)/m3_rone_ir.elf
RONE_IR_M3_LINK := $(ARM_TEST_LINK) -Wl,--entry=m3_reset

$(RONE_IR_M3): tests/drivers/m3_rone_ir.c tests/arm/m3rig.h $(RONE_IR_SRC) $(RONE_IR_HDR) tests/arm/lm3s.ld mk/rone_ir.mk
	@mkdir -p $(@D)
	@$(ARM_CC) $(ARM_FLAGS) -I$(RONE_IR_DIR) -Itests/arm $(RONE_IR_M3_LINK) -o $@ tests/drivers/m3_rone_ir.c

ifeq ($(call HAVE,$(QEMU_ARM))$(call HAVE,$(ARM_CC)),yesyes)
bench-rone-ir-m3: $(RONE_IR_M3)
	@rc=0; timeout 60 $(QEMU_ARM) -M lm3s6965evb -icount shift=0 -nographic -monitor none \
	    -serial stdio -semihosting-config enable=on,target=native -kernel $< \
	    > $(RONE_IR_ARM)/qemu.log 2>&1 || rc=$$?; \
	    grep -v 'Timer with period zero' $(RONE_IR_ARM)/qemu.log | tr -d '\r'; \
	    if [ $$rc -ne 0 ]; then echo "bench-rone-ir-m3: failed ($$rc)"; exit 1; fi
else
bench-rone-ir-m3:
	$(call SKIP,the IR tick on the Cortex-M3 under QEMU,qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif
BENCH_EXTRA += bench-rone-ir-m3
