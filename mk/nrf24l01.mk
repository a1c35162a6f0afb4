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
NRF_TEST    := build/ctest/drivers/test_nrf24l01
NRF_ARM_OBJ := build/arm-drivers/nrf24l01.o

$(NRF_TEST): tests/drivers/test_nrf24l01.c $(NRF_MODEL) tests/drivers/nrf24l01_model.h \
             $(NRF_SRC) $(NRF_HDR) firmware/port/src/rxq.c $(FW_HEADERS) tests/c/check.h
	@mkdir -p $(@D)
	$(CC) -std=c99 -Wall -Wextra -Werror -g -O1 $(SANITIZE) $(FW_INCS) -I$(NRF_DIR) \
	    -Itests/c -Itests/drivers -o $@ tests/drivers/test_nrf24l01.c $(NRF_MODEL) \
	    $(NRF_SRC) firmware/port/src/rxq.c

.PHONY: ctest-nrf24l01 arm-nrf24l01
ctest-nrf24l01: $(NRF_TEST)
	@echo "== $<"
	@$<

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

TEST_EXTRA += ctest-nrf24l01 arm-nrf24l01
