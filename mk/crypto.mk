# firmware/crypto: SHA-256, SHA-512 and Ed25519 verification, which the
# boot loader links (images signed with Ed25519, its key ids) and exports
# in its table (a robot image's re-flash calls them there); and
# HMAC-SHA256, left from the shared-key design: tested, benchmarked and
# fuzzed here, linked by no image.
#
#   make ctest-crypto    tests/crypto/test_*.c under ASan + UBSan, and
#                        build/crypto/crypto_vectors, build/crypto/ed25519_vectors
#                        (the host's cross-checks run them:
#                        tests/test_crypto_vectors.py, tests/test_ed25519.py)
#                        (in make test)
#   make arm-crypto      firmware/crypto/src cross-compiled for the Cortex-M3
#                        with -Werror: sizes and worst-case stack (in make test
#                        when arm-none-eabi-gcc is installed)
#   make qemu-ed25519    tests/crypto/m3_ed25519.c on the Cortex-M3 under QEMU:
#                        fixed signatures verified (1/0 as expected) with the
#                        instructions each took, the stack used (in make test
#                        when qemu-system-arm is installed)
#   make bench-crypto    SHA-256 and HMAC-SHA256 speed on this machine, -O2
#                        (in make bench)
#   make bench-crypto-m3 the same code on the Cortex-M3 under QEMU
#                        (tests/crypto/m3_count.c): known answers checked,
#                        instructions per block and per MAC, stack used (in
#                        make bench when qemu-system-arm is installed)
#
# For other parts: CRYPTO_SRC, CRYPTO_HDR, CRYPTO_INC.  The fuzz targets
# tests/fuzz/fuzz_crypto.c and fuzz_ed25519.c link CRYPTO_SRC (FUZZ_TARGETS
# in mk/firmware.mk).

CRYPTO_SRC     := $(wildcard firmware/crypto/src/*.c)
CRYPTO_HDR     := $(wildcard firmware/crypto/include/tripatrol/*.h)
CRYPTO_INC     := -Ifirmware/crypto/include
CRYPTO_VECTORS := build/crypto/crypto_vectors build/crypto/ed25519_vectors
CRYPTO_ARM     := build/arm-crypto
CRYPTO_ARM_OBJ := $(patsubst firmware/crypto/src/%.c,$(CRYPTO_ARM)/%.o,$(CRYPTO_SRC))
CRYPTO_CFLAGS  := $(HOST_TEST_CFLAGS) $(CRYPTO_INC)

$(eval $(call host_ctest,crypto,$(filter-out %/test_ed25519_field.c %/test_ed25519_sign.c,\
    $(wildcard tests/crypto/test_*.c)),$(CRYPTO_SRC),$(CRYPTO_INC),$(CRYPTO_HDR) mk/crypto.mk))
# the tests' Ed25519 signer (white-box over ed25519.c, as the field test
# is), checked against RFC 8032's signatures; tests/boot and tests/reflash
# link it to make signed images
$(eval $(call host_ctest,crypto,tests/crypto/test_ed25519_sign.c,tests/crypto/ed25519_sign.c $(CRYPTO_SRC),\
    $(CRYPTO_INC),tests/crypto/ed25519_sign.h $(CRYPTO_HDR) mk/crypto.mk))
# (white-box: it includes ed25519.c to reach its static functions)
$(eval $(call host_ctest,crypto,tests/crypto/test_ed25519_field.c,firmware/crypto/src/sha512.c,$(CRYPTO_INC),\
    firmware/crypto/src/ed25519.c $(CRYPTO_HDR) mk/crypto.mk))

build/crypto/%: tests/crypto/%.c $(CRYPTO_SRC) $(CRYPTO_HDR) mk/crypto.mk
	@mkdir -p $(@D)
	@echo "CC $@"
	@$(CC) $(CRYPTO_CFLAGS) -o $@ $< $(CRYPTO_SRC)

.PHONY: arm-crypto bench-crypto
# (the vector programs: the Python tests run them)
ctest-crypto:: $(CRYPTO_VECTORS)
	@:

# -fcallgraph-info=su writes the .ci beside the object (the stack's call tree)
$(CRYPTO_ARM)/%.o: firmware/crypto/src/%.c $(CRYPTO_HDR) mk/crypto.mk
	@mkdir -p $(@D)
	@$(ARM_CC) $(ARM_FLAGS) $(CRYPTO_INC) $(ARM_STACK_INFO) -c -o $@ $<

# what each object costs on the Cortex-M3 (-Os, constants included): the
# HMAC pair, then SHA-512 and Ed25519 on their own
CRYPTO_ARM_HMAC := $(CRYPTO_ARM)/sha256.o $(CRYPTO_ARM)/hmac.o
CRYPTO_ARM_SIZE = $(ARM_SIZE) -t $(1) | tail -1 | \
    awk '{ printf "$(2) on the Cortex-M3, -Os: text %d (constants included), data %d, bss %d bytes\n", $$1, $$2, $$3 }'

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-crypto: $(CRYPTO_ARM_OBJ)
	@$(call CRYPTO_ARM_SIZE,$(CRYPTO_ARM_HMAC),SHA-256 + HMAC-SHA256)
	@$(call CRYPTO_ARM_SIZE,$(CRYPTO_ARM)/sha512.o,SHA-512)
	@$(call CRYPTO_ARM_SIZE,$(CRYPTO_ARM)/ed25519.o,Ed25519 verification)
	@set -e; for f in tp_sha256 tp_hmac_sha256_init tp_hmac_sha256_final tp_hmac_sha256 \
	                  tp_sha512 tp_ed25519_verify tp_ed25519_verify_final tp_ed25519_pubkey_ok; do \
	    out=$$($(PYTHON) tests/arm/stack_usage.py $$f $(CRYPTO_ARM_OBJ:.o=.ci)) || { echo "$$out"; exit 1; }; \
	    echo "$$out" | sed -n '1s/^/   /p'; \
	done
else
arm-crypto:
	$(call SKIP,the Cortex-M3 build of SHA-256 and HMAC-SHA256,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-crypto

build/bench/bench_crypto: tests/crypto/bench_crypto.c $(CRYPTO_SRC) $(CRYPTO_HDR) mk/crypto.mk
	@mkdir -p $(@D)
	$(CC) $(C_STRICT) -O2 $(CRYPTO_INC) -o $@ $< $(CRYPTO_SRC)

bench-crypto: build/bench/bench_crypto
	@build/bench/bench_crypto

BENCH_EXTRA += bench-crypto

# the fuzz targets (tests/fuzz/fuzz_crypto.c, fuzz_ed25519.c)
build/fuzz/fuzz_crypto build/fuzz/fuzz_ed25519: build/fuzz/fuzz_%: tests/fuzz/fuzz_%.c $(CRYPTO_SRC) $(CRYPTO_HDR)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(CRYPTO_INC) -o $@ $< $(CRYPTO_SRC)

# ---- the Cortex-M3 under QEMU: instructions per block -----------------------
CRYPTO_M3      := $(CRYPTO_ARM)/m3_count.elf
CRYPTO_M3_LINK := $(ARM_TEST_LINK) -Wl,--entry=m3_reset
# (also set by mk/firmware.mk, which is read after this file)
QEMU_ARM       ?= qemu-system-arm

$(CRYPTO_M3): tests/crypto/m3_count.c tests/arm/m3rig.h $(CRYPTO_SRC) $(CRYPTO_HDR) tests/arm/lm3s.ld mk/crypto.mk
	@mkdir -p $(@D)
	@$(ARM_CC) $(ARM_FLAGS) $(CRYPTO_INC) -Itests/arm $(CRYPTO_M3_LINK) -o $@ \
	    tests/crypto/m3_count.c $(CRYPTO_SRC)

# An image run under QEMU with -icount shift=0, its UART on stdout; a
# non-zero exit (a wrong answer) fails the step.
#   $(call CRYPTO_QEMU,image,log,step name)
CRYPTO_QEMU = rc=0; timeout 120 $(QEMU_ARM) -M lm3s6965evb -icount shift=0 -nographic -monitor none \
    -serial stdio -semihosting-config enable=on,target=native -kernel $(1) > $(2) 2>&1 || rc=$$?; \
    grep -v 'Timer with period zero' $(2) | tr -d '\r'; \
    if [ $$rc -ne 0 ]; then echo "$(3): failed ($$rc)"; exit 1; fi

.PHONY: bench-crypto-m3
ifeq ($(call HAVE,$(QEMU_ARM))$(call HAVE,$(ARM_CC)),yesyes)
bench-crypto-m3: $(CRYPTO_M3)
	@$(call CRYPTO_QEMU,$<,$(CRYPTO_ARM)/qemu.log,bench-crypto-m3)
else
bench-crypto-m3:
	$(call SKIP,SHA-256 on the Cortex-M3 under QEMU,qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif
BENCH_EXTRA += bench-crypto-m3

# ---- Ed25519 on the Cortex-M3 under QEMU: verdicts, instructions, stack -----
# (the 32 KB message's signature in m3_ed25519.c was made on the host with
# `cryptography`, the key's seed SHA-256 of the phrase the file names)
CRYPTO_M3_ED := $(CRYPTO_ARM)/m3_ed25519.elf

$(CRYPTO_M3_ED): tests/crypto/m3_ed25519.c tests/arm/m3rig.h $(CRYPTO_SRC) $(CRYPTO_HDR) tests/arm/lm3s.ld mk/crypto.mk
	@mkdir -p $(@D)
	@$(ARM_CC) $(ARM_FLAGS) $(CRYPTO_INC) -Itests/arm $(CRYPTO_M3_LINK) -o $@ \
	    tests/crypto/m3_ed25519.c $(CRYPTO_SRC)

.PHONY: qemu-ed25519
ifeq ($(call HAVE,$(QEMU_ARM))$(call HAVE,$(ARM_CC)),yesyes)
qemu-ed25519: $(CRYPTO_M3_ED)
	@$(call CRYPTO_QEMU,$<,$(CRYPTO_ARM)/qemu-ed25519.log,qemu-ed25519)
else
qemu-ed25519:
	$(call SKIP,Ed25519 on the Cortex-M3 under QEMU,qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif
TEST_EXTRA += qemu-ed25519
