# The robot image under QEMU with the world on a tether (docs/QEMU.md).
#
#   make qemu-image      build/firmware/qemu-lm3s6965/tripatrol.elf (.bin, .hex):
#                        the firmware (core, log, port, robot, tether) and the
#                        QEMU board (firmware/boards/qemu-lm3s6965) for
#                        -M lm3s6965evb; part of `make firmware`
#   make test-qemu-loop  tests/test_qemu_loop.py alone: QEMU robots in the
#                        emulated swarm (`make test` runs it with the other
#                        Python tests; it builds the image itself)
#
# The image takes as many messages per round as the emulator's world
# delivers (host/csrc/world.h TP_WORLD_INBOX_MAX), so that its rounds equal
# the emulated node's; its boot message reports both capacities and the
# host checks them.  It is no robot's image, so it has no RAM budget: its
# two 128-slot receive queues alone take 9 KB.  (mk/boards.mk builds the
# r-one image for QEMU too, running on its own clock: lm3s8962-qemu.)

QEMU_BOARD_DIR := firmware/boards/qemu-lm3s6965
QEMU_BUILD     := build/firmware/qemu-lm3s6965
QEMU_IMAGE     := $(QEMU_BUILD)/tripatrol.elf
QEMU_CAPS      := -DTP_ROBOT_INBOX_MAX=160
# The shared LM3S layer (firmware/boards/lm3s) gives the start-up, the
# vectors, fault capture (its record goes out by the layer's polled UART
# write), the clock and the linker script; the board adds
# its UARTs and the tether (firmware/boards/qemu-lm3s6965).  The identity
# block (imageid.c) names the board "qemu-lm3s6965".
QEMU_LM3S      := firmware/boards/lm3s
# The hand-over to the r-one's own loader: its state page in RAM, the
# jump, the image's CRC for HELLO.
# The navigation (motion in the world), with the odometry's arithmetic it
# uses (sine, cosine, binary angles).
QEMU_SRC       := $(FW_SOURCES) $(wildcard $(QEMU_BOARD_DIR)/*.c) \
                  $(addprefix $(QEMU_LM3S)/,startup.c clock.c fault.c uart.c imageid.c \
                                              jump.c ramflash.c ronebl.c) \
                  firmware/boot/src/crc32.c $(wildcard firmware/nav/src/*.c) \
                  firmware/drivers/rone_motor/rone_odom.c
QEMU_ID        := -DBOARD_NAME=\"qemu-lm3s6965\"
QEMU_STACK     := 4096
$(eval $(call arm_image,qemu-image,$(QEMU_IMAGE),$(QEMU_SRC),$(QEMU_CAPS) $(QEMU_ID) $(NAV_INCS) \
    -I$(QEMU_BOARD_DIR) -I$(QEMU_LM3S),rone-qemu.ld,$(QEMU_STACK),$(C_HEADERS) \
    $(wildcard $(QEMU_BOARD_DIR)/*.h $(QEMU_LM3S)/*.h) mk/qemu.mk))

.PHONY: qemu-image test-qemu-loop
ifneq ($(ARM_TOOLCHAIN),)
qemu-image: $(qemu-image_FILES)
else
qemu-image:
	$(call SKIP,the QEMU robot image,gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif
firmware: qemu-image

test-qemu-loop: $(STAMP)
	$(PY) -m pytest -q tests/test_qemu_loop.py
