# The r-one's bottom board (firmware/drivers/rone_msp430: the MSP430's
# frames both ways, one byte a millisecond on the shared SPI bus) and its
# test: frames against frames built by hand, and the driver on the bus
# model with the MSP430 model at code 1 beside the radio at code 2
# (tests/drivers/msp430_model.c, rone_rig.c).
#
#   make ctest-rone-msp430   the driver, ASan + UBSan (in make test)
#   make arm-rone-msp430     the driver cross-compiled for the Cortex-M3 with
#                            -Werror, and its size (in make test when
#                            arm-none-eabi-gcc is installed)

RONE_MSP430_DIR  := firmware/drivers/rone_msp430
RONE_MSP430_SRC  := $(RONE_MSP430_DIR)/rone_msp430.c
RONE_MSP430_HDR  := $(RONE_MSP430_DIR)/rone_msp430.h
RONE_MSP430_ARM  := build/arm-drivers/rone_msp430.o
# the bus under it and the models on it (as mk/rone_spi.mk builds them)
RONE_MSP430_INCS := -I$(RONE_MSP430_DIR) -Ifirmware/drivers/rone_spi -Ifirmware/drivers/nrf24l01
RONE_MSP430_TSRC := tests/drivers/rone_spi_model.c tests/drivers/nrf24l01_model.c \
                    tests/drivers/msp430_model.c tests/drivers/rone_rig.c $(RONE_MSP430_SRC) \
                    firmware/drivers/rone_spi/rone_spi.c firmware/drivers/nrf24l01/nrf24l01.c \
                    firmware/port/src/rxq.c
RONE_MSP430_THDR := tests/drivers/rone_spi_model.h tests/drivers/nrf24l01_model.h \
                    tests/drivers/msp430_model.h tests/drivers/rone_rig.h $(RONE_MSP430_HDR) \
                    firmware/drivers/rone_spi/rone_spi.h firmware/drivers/nrf24l01/nrf24l01.h \
                    $(FW_HEADERS) tests/c/check.h

$(eval $(call host_ctest,rone-msp430,tests/drivers/test_rone_msp430.c,$(RONE_MSP430_TSRC),$(FW_INCS) \
    $(RONE_MSP430_INCS) -Itests/drivers -DTP_RONE_SPI_MODEL_HOOKS -include tests/drivers/rone_spi_model.h,\
    $(RONE_MSP430_THDR) mk/rone_msp430.mk))

.PHONY: arm-rone-msp430

$(RONE_MSP430_ARM): $(RONE_MSP430_SRC) $(RONE_MSP430_HDR) firmware/drivers/rone_spi/rone_spi.h \
                    firmware/drivers/nrf24l01/nrf24l01.h $(FW_HEADERS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_FLAGS) $(RONE_MSP430_INCS) -c -o $@ $<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-rone-msp430: $(RONE_MSP430_ARM)
	@$(ARM_SIZE) $< | tail -1 | \
	    awk '{ printf "rone_msp430 (the bottom board) on the Cortex-M3, -Os: text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
else
arm-rone-msp430:
	$(call SKIP,the Cortex-M3 build of the r-one MSP430 driver,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-rone-msp430
