# The LM3S flash controller driver of the boot loader
# (firmware/drivers/lm3s_flash) and its test against a register model of
# the controller (tests/drivers/lm3s_flash_model.c).
#
#   make ctest-lm3s-flash   the driver on the host, its registers and array
#                           in the model, under ASan/UBSan (in make test);
#                           compared with the simulated flash
#                           (host/bootsim/simflash.c) when that exists
#   make arm-lm3s-flash     the same driver cross-compiled for the Cortex-M3
#                           with -Werror, and its size (in make test when
#                           arm-none-eabi-gcc is installed)

LM3S_FLASH_DIR  := firmware/drivers/lm3s_flash
LM3S_FLASH_SRC  := $(LM3S_FLASH_DIR)/lm3s_flash.c
LM3S_FLASH_HDR  := $(LM3S_FLASH_DIR)/lm3s_flash.h
LM3S_FLASH_INC  := -Ifirmware/boot/include -Ifirmware/crypto/include -I$(LM3S_FLASH_DIR)
LM3S_FLASH_FWH  := firmware/boot/include/tripatrol/bootflash.h

# the simulated flash, when it is there:
LM3S_FLASH_SIM := $(wildcard host/bootsim/simflash.c)
# the same operations must give the same bytes, and the loader's own
# flash work (firmware/boot/src) must come out the same over both
LM3S_FLASH_SIMFLAGS := $(if $(LM3S_FLASH_SIM),-DTP_TEST_SIMFLASH -Ihost/bootsim)
LM3S_FLASH_BOOT := $(if $(LM3S_FLASH_SIM),$(wildcard firmware/boot/src/*.c firmware/crypto/src/*.c))

# The driver's register and array accesses go to the model:
# TP_LM3S_FLASH_MODEL_HOOKS with the model's header included first.
$(eval $(call host_ctest,lm3s-flash,tests/drivers/test_lm3s_flash.c,tests/drivers/lm3s_flash_model.c \
    $(LM3S_FLASH_SRC) $(LM3S_FLASH_SIM) $(LM3S_FLASH_BOOT),$(LM3S_FLASH_INC) -Itests/drivers \
    -DTP_LM3S_FLASH_MODEL_HOOKS $(LM3S_FLASH_SIMFLAGS) -include tests/drivers/lm3s_flash_model.h,\
    tests/drivers/lm3s_flash_model.h $(LM3S_FLASH_HDR) $(LM3S_FLASH_FWH) $(wildcard host/bootsim/simflash.h) \
    $(wildcard firmware/boot/include/tripatrol/*.h) mk/lm3s_flash.mk))

.PHONY: arm-lm3s-flash

LM3S_FLASH_ARM_OBJ := build/arm-drivers/lm3s_flash.o

$(LM3S_FLASH_ARM_OBJ): $(LM3S_FLASH_SRC) $(LM3S_FLASH_HDR) $(LM3S_FLASH_FWH)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_FLAGS) $(LM3S_FLASH_INC) -c -o $@ $<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-lm3s-flash: $(LM3S_FLASH_ARM_OBJ)
	@$(ARM_SIZE) $< | tail -1 | \
	    awk '{ printf "lm3s_flash on the Cortex-M3 (-Os): text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
else
arm-lm3s-flash:
	$(call SKIP,the Cortex-M3 build of the flash driver,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-lm3s-flash
