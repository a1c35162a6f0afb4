# The portable boot loader logic (firmware/boot: the image check, the
# staging slot, XMODEM-1K and Stellaris receivers) and its host tests over
# a simulated flash that loses power on demand (host/bootsim/simflash.c).
#
#   make bootproto    rewrite firmware/boot/include/tripatrol/bootproto.h
#                     from protocol/boot.json: an alias of `make protocol`
#                     (mk/protocol.mk; tools/gen_bootproto.py is its boot
#                     backend)
#   make ctest-boot   tests/boot/test_*.c, ASan + UBSan (in make test);
#                     test_bootnoverify.c with firmware/boot built
#                     TP_BOOT_VERIFY=0 (an application's staging)
#   make arm-boot     firmware/boot/src cross-compiled for the Cortex-M3
#                     with -Werror, and its size (in make test when
#                     arm-none-eabi-gcc is installed)
#
# For the host build of the loader program: BOOT_SRC, BOOT_INC, SIMFLASH_SRC.
# The image check verifies signatures with firmware/crypto: BOOT_INC names
# its headers, and whatever links BOOT_SRC links BOOT_CRYPTO_SRC too (the
# same files as mk/crypto.mk's CRYPTO_SRC, which is read after this file).
# The tests sign their images with TEST_SIGN_SRC (only tests sign).

BOOT_SRC     := $(wildcard firmware/boot/src/*.c)
BOOT_CRYPTO_SRC := $(wildcard firmware/crypto/src/*.c)
BOOT_HDR     := $(wildcard firmware/boot/include/tripatrol/*.h firmware/crypto/include/tripatrol/*.h)
BOOT_INC     := -Ifirmware/boot/include -Ifirmware/crypto/include
SIMFLASH_SRC := host/bootsim/simflash.c
SIMFLASH_INC := -Ihost/bootsim
# the tests' Ed25519 signer (tests/crypto/ed25519_sign.h): signed images made in a test
TEST_SIGN_SRC := tests/crypto/ed25519_sign.c
TEST_SIGN_INC := -Itests/crypto
BOOT_ARM_OBJ := $(patsubst firmware/boot/src/%.c,build/arm-boot/%.o,$(BOOT_SRC))
BOOT_ARM_CRYPTO := $(patsubst firmware/crypto/src/%.c,build/arm-boot/crypto/%.o,$(BOOT_CRYPTO_SRC))

.PHONY: bootproto arm-boot
bootproto: protocol

BOOT_CTEST_LINK := $(BOOT_SRC) $(BOOT_CRYPTO_SRC) $(SIMFLASH_SRC) $(TEST_SIGN_SRC)
BOOT_CTEST_INC  := $(BOOT_INC) $(SIMFLASH_INC) $(TEST_SIGN_INC) -Itests/boot
BOOT_CTEST_DEPS := $(BOOT_HDR) host/bootsim/simflash.h $(wildcard tests/boot/*.h) tests/crypto/ed25519_sign.h \
                   mk/bootcore.mk
$(eval $(call host_ctest,boot,$(filter-out %/test_bootnoverify.c,$(wildcard tests/boot/test_*.c)),\
    $(BOOT_CTEST_LINK),$(BOOT_CTEST_INC),$(BOOT_CTEST_DEPS)))
# test_bootnoverify: the image check and the staging of an application's
# build (TP_BOOT_VERIFY=0, the tpboot robot image's), firmware/boot built
# with it too
$(eval $(call host_ctest,boot,tests/boot/test_bootnoverify.c,$(BOOT_CTEST_LINK),-DTP_BOOT_VERIFY=0 \
    $(BOOT_CTEST_INC),$(BOOT_CTEST_DEPS)))

build/arm-boot/%.o: firmware/boot/src/%.c $(BOOT_HDR)
	@mkdir -p $(@D)
	@cd $(@D) && $(ARM_CC) $(patsubst -I%,-I$(CURDIR)/%,$(ARM_FLAGS) $(BOOT_INC)) $(ARM_STACK_INFO) \
	    -c -o $(notdir $@) $(CURDIR)/$<

build/arm-boot/crypto/%.o: firmware/crypto/src/%.c $(BOOT_HDR)
	@mkdir -p $(@D)
	@cd $(@D) && $(ARM_CC) $(patsubst -I%,-I$(CURDIR)/%,$(ARM_FLAGS) $(BOOT_INC)) $(ARM_STACK_INFO) \
	    -c -o $(notdir $@) $(CURDIR)/$<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-boot: $(BOOT_ARM_OBJ) $(BOOT_ARM_CRYPTO)
	@$(ARM_SIZE) -t $(BOOT_ARM_OBJ) | tail -1 | \
	    awk '{ printf "boot loader logic on the Cortex-M3, -Os: text %d, data %d, bss %d bytes (+ firmware/crypto)\n", $$1, $$2, $$3 }'
	@set -e; for root in tp_bootserial_byte tp_bootserial_poll tp_boot_decide tp_boot_install; do \
	    $(PYTHON) tests/arm/stack_usage.py $$root $(BOOT_ARM_OBJ:.o=.ci) $(BOOT_ARM_CRYPTO:.o=.ci) | \
	        sed -e 's/^/   /' -e 's/the event sink (cfg.events)/the flash operations/'; done
else
arm-boot:
	$(call SKIP,the Cortex-M3 build of the boot loader logic,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-boot

# the fuzz target (tests/fuzz/fuzz_boot.c; FUZZ_TARGETS in mk/firmware.mk)
build/fuzz/fuzz_boot: tests/fuzz/fuzz_boot.c $(BOOT_SRC) $(BOOT_CRYPTO_SRC) $(BOOT_HDR) $(SIMFLASH_SRC) \
                      host/bootsim/simflash.h $(wildcard tests/boot/*.h) $(TEST_SIGN_SRC)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(BOOT_INC) $(SIMFLASH_INC) $(TEST_SIGN_INC) -Itests/boot -o $@ tests/fuzz/fuzz_boot.c \
	    $(BOOT_SRC) $(BOOT_CRYPTO_SRC) $(SIMFLASH_SRC) $(TEST_SIGN_SRC)
