# tripatrol's boot loader "tpboot" (firmware/boards/tpboot, over the
# portable engines of firmware/boot) as board images and as a host program.
#
#   make tpboot-images [TPBOOT_PUBKEYS=lab.key.pub[,other.pub]]
#                        build/firmware/tpboot-lm3s8962/tpboot.elf, .bin
#                        (the LM3S8962, its flash controller) and
#                        build/firmware/tpboot-qemu/tpboot.elf, .bin (QEMU's
#                        lm3s6965evb, the slots in SRAM), -Os -Werror, with
#                        their flash and RAM; the link fails if a loader
#                        does not fit its 16 KB, the build if its
#                        worst-case stack (tools/stack_usage.py,
#                        firmware/boards/tpboot/indirect.txt) exceeds the reserve;
#                        part of `make firmware`
#                        and of `make test`.  TPBOOT_PUBKEYS: up to 4 public
#                        keys (`tripatrol image keygen` writes lab.key.pub),
#                        built into each loader's own key block
#                        (tools/gen_key_c.py -> build/firmware/tpboot-*/key.c,
#                        public keys only): it then runs only images one of
#                        them signed; without it the loader has no key (said
#                        in the build output)
#   make tpboot-host     build/boot/tpboot-host: the same logic over a
#                        simulated flash in a file, its port on TCP or a pty
#                        (host/bootsim/main.c; --help); -O2, no sanitizers
#                        (it serves benchmarks);
#                        build/boot/tpboot-host-asan is the same under
#                        ASan/UBSan (tests/test_tpboot_host.py runs it)

TPB_DIR    := firmware/boards/tpboot
TPB_OUT    := build/firmware
# The portable engines and the simulated flash (mk/bootcore.mk names them
# BOOT_SRC and SIMFLASH_SRC; read here by the same globs, as this file may
# be read first).
# the loader as a program (platform-free, firmware/boot), then the rest of
# the boot library
TPB_PROG   := firmware/boot/src/tpboot.c
TPB_CORE   := $(filter-out $(TPB_PROG),$(wildcard firmware/boot/src/*.c))
# the image check's SHA-256, SHA-512 and Ed25519 (mk/crypto.mk's CRYPTO_SRC, read later)
TPB_CRYPTO := $(wildcard firmware/crypto/src/*.c)
TPB_SIM    := $(wildcard host/bootsim/simflash.c)
TPB_INC    := -Ifirmware/boot/include -Ifirmware/crypto/include -I$(TPB_DIR) -Ifirmware/boards/lm3s \
              -Ifirmware/drivers/lm3s_flash $(FW_INCS)
TPB_HDRS   := $(wildcard firmware/boot/include/tripatrol/*.h firmware/crypto/include/tripatrol/*.h \
                 $(TPB_DIR)/*.h $(TPB_DIR)/indirect.txt \
                 firmware/drivers/lm3s_flash/*.h firmware/boards/lm3s/*.h)
TPB_STACK  := 2048
# the loader's own pieces, then the LM3S layer's start-up and clock
TPB_COMMON := $(TPB_DIR)/main.c $(TPB_PROG) $(TPB_DIR)/keys.c $(TPB_DIR)/uart_poll.c $(TPB_DIR)/mstime.c \
              firmware/boards/lm3s/jump.c firmware/boards/lm3s/startup.c firmware/boards/lm3s/clock.c \
              $(TPB_CORE) $(TPB_CRYPTO)
TPBOOT_PUBKEYS ?=
ifneq ($(TPBOOT_KEY),)
$(error TPBOOT_KEY is gone: loaders hold public keys now, TPBOOT_PUBKEYS=lab.key.pub[,other.pub] (tripatrol image keygen makes a key pair))
endif

# what the link says of a loader: its code against the room below its key
# block (the linker's __flash_used), and its RAM with the stack
tpboot_ld_report = used=$$(( 0x$$($(ARM_NM) $@ | awk '$$3 == "__flash_used" { print $$1 }') )); \
    $(ARM_SIZE) $@ | tail -1 | awk -v used=$$used '{ printf "  LD  $@: code %d of 14080 bytes (below its key block at 0x3700), RAM %d (.data %d + .bss %d + stack $(TPB_STACK))\n", used, $$2 + $$3 + $(TPB_STACK), $$2, $$3 }'

# $(call tpboot_image,name,sources,extra cflags): mk/rules.mk's arm_image
# as build/firmware/<name>/tpboot.elf, with the key block (below)
define tpboot_image
$(1)_LD_REPORT = $$(tpboot_ld_report)
$$(eval $$(call arm_image,$(1),$(TPB_OUT)/$(1)/tpboot.elf,$(2) $(TPB_OUT)/$(1)/key.c,$$(TPB_INC) $(3),$(TPB_DIR)/$(1).ld,$(TPB_STACK),$$(TPB_HDRS) mk/boot.mk))

# the key block, always regenerated (it follows TPBOOT_PUBKEYS), rewritten only when it changes
$(TPB_OUT)/$(1)/key.c: FORCE
	@mkdir -p $$(@D)
	@$$(PYTHON) tools/gen_key_c.py $$@ $$(TPBOOT_PUBKEYS)
endef

$(eval $(call tpboot_image,tpboot-lm3s8962,$(TPB_COMMON) firmware/drivers/lm3s_flash/lm3s_flash.c,))
$(eval $(call tpboot_image,tpboot-qemu,$(TPB_COMMON) firmware/boards/lm3s/ramflash.c,-DTPBOOT_QEMU=1))

TPB_IMAGES := $(foreach i,tpboot-lm3s8962 tpboot-qemu,$(TPB_OUT)/$(i)/tpboot.elf $(TPB_OUT)/$(i)/tpboot.bin)

.PHONY: tpboot-images tpboot-host FORCE
FORCE:
ifneq ($(ARM_TOOLCHAIN),)
# and the worst-case stack (tools/stack_usage.py) must fit the reserve
tpboot-images: $(TPB_IMAGES) $(TPB_OUT)/tpboot-lm3s8962/bootapi-stack.txt
	@for i in tpboot-lm3s8962 tpboot-qemu; do \
	    $(PYTHON) tools/stack_usage.py --root tp_lm3s_reset_handler --objdir $(TPB_OUT)/$$i/obj \
	        --indirect $(TPB_DIR)/indirect.txt > $(TPB_OUT)/$$i/stack.txt || exit 1; \
	    s=$$(head -1 $(TPB_OUT)/$$i/stack.txt | awk '{ print $$(NF-1) }'); \
	    echo "  $$i: worst-case stack $$s of $(TPB_STACK) bytes"; \
	    test "$$s" -le $(TPB_STACK) || { echo "$$i: the stack does not fit its reserve"; exit 1; }; \
	done

# The worst-case stack of each function the loader exports (its table,
# keys.c), for an application's own stack count (tools/stack_usage.py's
# `= NAME BYTES` lines: mk/boards.mk hands this file to the size report)
TPB_EXPORTS := tp_sha256_init tp_sha256_update tp_sha256_final tp_sha512_init tp_sha512_update \
               tp_sha512_final tp_ed25519_verify tp_ed25519_verify_init tp_ed25519_verify_update \
               tp_ed25519_verify_final tp_ed25519_pubkey_ok tpboot_keys
$(TPB_OUT)/tpboot-lm3s8962/bootapi-stack.txt: $(TPB_OUT)/tpboot-lm3s8962/tpboot.elf tools/stack_usage.py
	@{ echo "# GENERATED (mk/boot.mk): the worst-case stack of the loader's exported functions"; \
	   for f in $(TPB_EXPORTS); do \
	       s=$$($(PYTHON) tools/stack_usage.py --root $$f --objdir $(TPB_OUT)/tpboot-lm3s8962/obj \
	           --indirect $(TPB_DIR)/indirect.txt | awk 'NR == 1 { print $$(NF-1) }') || exit 1; \
	       echo "= $$f $$s"; \
	   done; } > $@.tmp && mv $@.tmp $@
	@echo "  tpboot-lm3s8962: its exported functions' worst-case stacks in $@: $$(grep -E '= tp_ed25519_verify ' $@ | cut -d' ' -f3) bytes for tp_ed25519_verify"
else
tpboot-images:
	$(call SKIP,the boot loader images,gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif
firmware: tpboot-images
TEST_EXTRA += tpboot-images

# ---- the host program -------------------------------------------------------
TPB_HOST_SRC := host/bootsim/main.c host/bootsim/simwire.c $(TPB_PROG) $(TPB_CORE) $(TPB_CRYPTO) $(TPB_SIM)
TPB_HOST_DEPS := $(TPB_HOST_SRC) $(TPB_HDRS) $(wildcard host/bootsim/*.h) mk/boot.mk
TPB_HOST_FLAGS := $(C_STRICT) -g -Ifirmware/boot/include -Ifirmware/crypto/include \
                  -I$(TPB_DIR) -Ihost/bootsim

build/boot/tpboot-host: $(TPB_HOST_DEPS)
	@mkdir -p $(@D)
	$(CC) $(TPB_HOST_FLAGS) -O2 -o $@ $(TPB_HOST_SRC)

build/boot/tpboot-host-asan: $(TPB_HOST_DEPS)
	@mkdir -p $(@D)
	$(CC) $(TPB_HOST_FLAGS) -O1 $(SANITIZE) -o $@ $(TPB_HOST_SRC)

tpboot-host: build/boot/tpboot-host build/boot/tpboot-host-asan
