# The nRF24L01 radio driver (firmware/drivers/nrf24l01) and its tests
# against a register-level model of the chip (tests/drivers).
#
#   make ctest-nrf24l01   the driver against the model, ASan + UBSan (in make test)
#   make arm-nrf24l01     the driver cross-compiled for the Cortex-M3 with
#                         -Werror, and its size (in make test when
#                         arm-none-eabi-gcc is installed); the r-one's bus
#                         for it is mk/rone_spi.mk's

NRF_DIR     := firmware/drivers/nrf24l01
NRF_SRC     := $(NRF_DIR)/nrf24l01.c
NRF_HDR     := $(NRF_DIR)/nrf24l01.h
NRF_MODEL   := tests/drivers/nrf24l01_model.c
NRF_ARM_OBJ := build/arm-drivers/nrf24l01.o

$(eval $(call host_ctest,nrf24l01,tests/drivers/test_nrf24l01.c,$(NRF_MODEL) $(NRF_SRC) firmware/port/src/rxq.c,\
    $(FW_INCS) -I$(NRF_DIR) -Itests/drivers,tests/drivers/nrf24l01_model.h $(NRF_HDR) $(FW_HEADERS) mk/nrf24l01.mk))

.PHONY: arm-nrf24l01

$(NRF_ARM_OBJ): $(NRF_SRC) $(NRF_HDR) $(FW_HEADERS)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_FLAGS) -I$(NRF_DIR) -c -o $@ $<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-nrf24l01: $(NRF_ARM_OBJ)
	@$(ARM_SIZE) $(NRF_ARM_OBJ) | tail -1 | \
	    awk '{ printf "nrf24l01 driver on the Cortex-M3, -Os: text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
else
arm-nrf24l01:
	$(call SKIP,the Cortex-M3 build of the nRF24L01 driver,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-nrf24l01
