# The LM3S8962 CAN log sink (firmware/drivers/lm3s_can) and its test
# against a register model of the controller (tests/drivers/lm3s_can_model.c).
#
#   make ctest-lm3s-can    the driver on the host, its registers in the model,
#                          under ASan/UBSan (in make test)
#   make arm-lm3s-can      the same driver cross-compiled for the Cortex-M3
#                          with -Werror, and its size (in make test when
#                          arm-none-eabi-gcc is installed)

LM3S_CAN_DIR  := firmware/drivers/lm3s_can
LM3S_CAN_SRC  := $(LM3S_CAN_DIR)/lm3s_can.c
LM3S_CAN_HDR  := $(LM3S_CAN_DIR)/lm3s_can.h
# the headers the driver reads (not all of FW_HEADERS: building these
# targets never regenerates a generated header)
LM3S_CAN_FWH  := firmware/log/include/tripatrol/logcan.h firmware/log/include/tripatrol/frame.h \
                 firmware/core/include/tripatrol/types.h
# The host's reassembler checks what the bus carried.
LM3S_CAN_REASM := host/csrc/logcan_reasm.c

# The driver's register accesses and interrupt masking go to the model:
# TP_LM3S_CAN_MODEL_HOOKS with the model's header included first.
$(eval $(call host_ctest,lm3s-can,tests/drivers/test_lm3s_can.c,tests/drivers/lm3s_can_model.c \
    $(LM3S_CAN_SRC) firmware/log/src/logcan.c $(LM3S_CAN_REASM),$(FW_INCS) -I$(LM3S_CAN_DIR) \
    -Itests/drivers -Ihost/csrc -DTP_LM3S_CAN_MODEL_HOOKS -include tests/drivers/lm3s_can_model.h,\
    tests/drivers/lm3s_can_model.h $(LM3S_CAN_HDR) $(LM3S_CAN_FWH) mk/lm3s_can.mk))

.PHONY: arm-lm3s-can

LM3S_CAN_ARM_OBJ := build/arm-drivers/lm3s_can.o

$(LM3S_CAN_ARM_OBJ): $(LM3S_CAN_SRC) $(LM3S_CAN_HDR) $(LM3S_CAN_FWH)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_FLAGS) -I$(LM3S_CAN_DIR) -c -o $@ $<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-lm3s-can: $(LM3S_CAN_ARM_OBJ)
	@$(ARM_SIZE) $< | tail -1 | \
	    awk '{ printf "lm3s_can on the Cortex-M3 (-Os): text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
else
arm-lm3s-can:
	$(call SKIP,the Cortex-M3 build of the CAN driver,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-lm3s-can
