# The r-one's SPI bus (firmware/drivers/rone_spi: SSI0 and the device
# decoder, the radio's tp_nrf_bus) and its test against a register model
# of SSI0, the GPIO ports and the decoder with the nRF24L01 model on it
# (tests/drivers/rone_spi_model.c, rone_rig.c).
#
#   make ctest-rone-spi   the bus and the radio on it, ASan + UBSan (in make test)
#   make arm-rone-spi     the bus driver cross-compiled for the Cortex-M3 with
#                         -Werror, and its size (in make test when
#                         arm-none-eabi-gcc is installed)

RONE_SPI_DIR   := firmware/drivers/rone_spi
RONE_SPI_SRC   := $(RONE_SPI_DIR)/rone_spi.c
RONE_SPI_HDR   := $(RONE_SPI_DIR)/rone_spi.h
RONE_SPI_ARM   := build/arm-drivers/rone_spi.o
# the drivers on the bus and the models of what is on it
RONE_SPI_INCS  := -I$(RONE_SPI_DIR) -Ifirmware/drivers/nrf24l01 -Ifirmware/drivers/rone_msp430
RONE_SPI_TSRC  := tests/drivers/rone_spi_model.c tests/drivers/nrf24l01_model.c \
                  tests/drivers/msp430_model.c tests/drivers/rone_rig.c $(RONE_SPI_SRC) \
                  firmware/drivers/nrf24l01/nrf24l01.c firmware/drivers/rone_msp430/rone_msp430.c \
                  firmware/port/src/rxq.c
RONE_SPI_THDR  := $(wildcard tests/drivers/rone_spi_model.h tests/drivers/nrf24l01_model.h \
                  tests/drivers/msp430_model.h tests/drivers/rone_rig.h) $(RONE_SPI_HDR) \
                  firmware/drivers/nrf24l01/nrf24l01.h firmware/drivers/rone_msp430/rone_msp430.h \
                  $(FW_HEADERS) tests/c/check.h

# The drivers' register accesses go to the model: TP_RONE_SPI_MODEL_HOOKS
# with the model's header included first.
$(eval $(call host_ctest,rone-spi,tests/drivers/test_rone_spi.c,$(RONE_SPI_TSRC),$(FW_INCS) $(RONE_SPI_INCS) \
    -Itests/drivers -DTP_RONE_SPI_MODEL_HOOKS -include tests/drivers/rone_spi_model.h,$(RONE_SPI_THDR) mk/rone_spi.mk))

.PHONY: arm-rone-spi

$(RONE_SPI_ARM): $(RONE_SPI_SRC) $(RONE_SPI_HDR) firmware/drivers/nrf24l01/nrf24l01.h $(FW_HEADERS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_FLAGS) $(RONE_SPI_INCS) -c -o $@ $<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-rone-spi: $(RONE_SPI_ARM)
	@$(ARM_SIZE) $< | tail -1 | \
	    awk '{ printf "rone_spi (SSI0, decoder, radio adapter) on the Cortex-M3, -Os: text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
else
arm-rone-spi:
	$(call SKIP,the Cortex-M3 build of the r-one SPI bus driver,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-rone-spi
