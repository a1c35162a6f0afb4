# A stand-in for the r-one's own boot loader, ronebl (host/ronebl: its
# console, XMODEM receiver and radio programming, written from the facts
# of protocol/boot.json "ronebl"), and the places it runs.
#
#   make ctest-ronebl   tests/ronebl/test_*.c under ASan + UBSan (in make test)
#   make arm-ronebl     host/ronebl cross-compiled for the Cortex-M3 with
#                       -Werror, and its size (in make test)

RONEBL_SRC  := $(filter-out host/ronebl/rb_world.c,$(wildcard host/ronebl/rb_*.c))
# the simulated swarm: host only (not in the Cortex-M3 build)
RONEBL_WORLD := host/ronebl/rb_world.c
RONEBL_HDR  := $(wildcard host/ronebl/*.h) firmware/boot/include/tripatrol/bootproto.h \
               firmware/boot/include/tripatrol/bootflash.h
RONEBL_INC  := -Ihost/ronebl -Ifirmware/boot/include
# the simulated robots hand over with the robot's own code (firmware/robot ronebl.c)
RONEBL_APP  := firmware/robot/src/ronebl.c
RONEBL_ARM_OBJ := $(patsubst host/ronebl/%.c,build/arm-ronebl/%.o,$(RONEBL_SRC))

.PHONY: arm-ronebl

$(eval $(call host_ctest,ronebl,$(wildcard tests/ronebl/test_*.c),$(RONEBL_SRC) $(RONEBL_WORLD) $(RONEBL_APP) \
    host/bootsim/simflash.c,$(RONEBL_INC) $(FW_INCS) -Ihost/bootsim -Itests/ronebl,$(RONEBL_HDR) \
    $(wildcard tests/ronebl/*.h) host/bootsim/simflash.h))

build/arm-ronebl/%.o: host/ronebl/%.c $(RONEBL_HDR)
	@mkdir -p $(@D)
	@cd $(@D) && $(ARM_CC) $(patsubst -I%,-I$(CURDIR)/%,$(ARM_FLAGS) $(RONEBL_INC)) $(ARM_STACK_INFO) \
	    -c -o $(notdir $@) $(CURDIR)/$<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-ronebl: $(RONEBL_ARM_OBJ)
	@$(ARM_SIZE) -t $(RONEBL_ARM_OBJ) | tail -1 | \
	    awk '{ printf "ronebl stand-in on the Cortex-M3, -Os: text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@set -e; for root in rb_byte rb_packet rb_poll rb_start; do \
	    $(PYTHON) tests/arm/stack_usage.py $$root $(RONEBL_ARM_OBJ:.o=.ci) | \
	        sed -e 's/^/   /' -e 's/the event sink (cfg.events)/the flash operations/'; done
else
arm-ronebl:
	$(call SKIP,the Cortex-M3 build of the ronebl stand-in,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-ronebl

# ---- rone-host: a simulated r-one behind a port (host/ronebl/rone_host.c) -------
#   make rone-host      build/boot/rone-host (-O2) and build/boot/rone-host-asan
#                       (ASan + UBSan: the tests run it)
# Its application's HELLO is encoded by the core's own logger code
# (firmware/log), so it links the firmware parts the host links.
RONE_HOST_SRC := host/ronebl/rone_host.c $(RONEBL_SRC) $(RONEBL_WORLD) host/bootsim/simwire.c \
                 firmware/boot/src/crc32.c $(FW_SOURCES)
RONE_HOST_DEPS := $(RONE_HOST_SRC) $(RONEBL_HDR) $(FW_HEADERS) host/bootsim/simwire.h mk/ronebl.mk
RONE_HOST_FLAGS := $(C_STRICT) -g $(RONEBL_INC) -Ihost/bootsim $(FW_INCS)

build/boot/rone-host: $(RONE_HOST_DEPS)
	@mkdir -p $(@D)
	@echo "CC $@"
	@$(CC) $(RONE_HOST_FLAGS) -O2 -o $@ $(RONE_HOST_SRC) -lm

build/boot/rone-host-asan: $(RONE_HOST_DEPS)
	@mkdir -p $(@D)
	@echo "CC $@"
	@$(CC) $(RONE_HOST_FLAGS) -O1 $(SANITIZE) -o $@ $(RONE_HOST_SRC) -lm

.PHONY: rone-host
rone-host: build/boot/rone-host build/boot/rone-host-asan

# ---- the stand-in under QEMU (host/ronebl/qemu) ------------------------------------
#   make ronebl-qemu    build/ronebl/qemu/ronebl.elf: the stand-in linked at
#                       0x3A000 for QEMU's lm3s6965evb (load it beside an image
#                       with -device loader,file=ronebl.elf), and
#                       build/ronebl/qemu/testapp.elf, a test application at
#                       0x0 (tests/test_ronebl_qemu.py); -Os -Werror, sizes
RBQ_DIR := host/ronebl/qemu
RBQ_OUT := build/ronebl/qemu
RBQ_INC := $(RONEBL_INC) -I$(RBQ_DIR) -Ifirmware/boards/tpboot -Ifirmware/boards/lm3s $(FW_INCS)
# the polled UART and millisecond clock of tripatrol's loader, the LM3S start-up
RBQ_BOARD := firmware/boards/tpboot/uart_poll.c firmware/boards/tpboot/mstime.c \
             firmware/boards/lm3s/startup.c firmware/boards/lm3s/clock.c firmware/boards/lm3s/fault.c
RBQ_RONEBL_SRC := $(RBQ_DIR)/main.c $(RONEBL_SRC) $(RBQ_BOARD)
RBQ_APP_SRC := $(RBQ_DIR)/testapp.c firmware/boards/lm3s/jump.c firmware/boards/lm3s/ronebl.c \
               firmware/boards/lm3s/ramflash.c $(RONEBL_APP) firmware/boot/src/crc32.c \
               firmware/log/src/logcodec.c firmware/log/src/frame.c $(RBQ_BOARD)
RBQ_DEPS := $(RONEBL_HDR) $(wildcard $(RBQ_DIR)/*.h firmware/boards/lm3s/*.h) mk/ronebl.mk
# (each image its objects: mk/rules.mk's arm_image)
rbq-ronebl_OBJDIR  := $(RBQ_OUT)/obj-ronebl
rbq-testapp_OBJDIR := $(RBQ_OUT)/obj-testapp
$(eval $(call arm_image,rbq-ronebl,$(RBQ_OUT)/ronebl.elf,$(RBQ_RONEBL_SRC),$(RBQ_INC),$(RBQ_DIR)/ronebl-qemu.ld,2048,$(RBQ_DEPS)))
$(eval $(call arm_image,rbq-testapp,$(RBQ_OUT)/testapp.elf,$(RBQ_APP_SRC),$(RBQ_INC),$(RBQ_DIR)/testapp.ld,2048,$(RBQ_DEPS)))

.PHONY: ronebl-qemu
ifneq ($(ARM_TOOLCHAIN),)
ronebl-qemu: $(RBQ_OUT)/ronebl.elf $(RBQ_OUT)/testapp.elf
else
ronebl-qemu:
	$(call SKIP,the ronebl stand-in under QEMU,gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif
TEST_EXTRA += ronebl-qemu

# the Python package's C core compiles host/ronebl's rb_*.c too (host/build_core.py)
$(STAMP): $(RONEBL_SRC) $(RONEBL_WORLD) $(RONEBL_HDR)
