# The robot images: the LM3S boards (firmware/boards/lm3s*, docs/BOARDS.md).
#
#   make firmware-images        every image, as build/firmware/<board>/
#                               tripatrol.elf, .bin, .hex (+ .map)
#   make firmware-images-size   flash, RAM by item and the worst-case stack of
#                               each image; fails when an image is over the
#                               budget (BOARD_FLASH_BUDGET, BOARD_RAM_BUDGET)
#                               or its stack reserve is below its worst case
#   make firmware-qemu-images   the QEMU variants only (tests/test_board_boot.py)
#
# Images:
#   lm3s8962        the r-one robot (radio and MSP430 bottom board on the
#                   shared SPI bus, IR, motors, UART0 log; no CAN: the IR
#                   receivers have CAN0's pins)
#   lm3s8962-qemu   the r-one board built for QEMU's lm3s6965evb: no
#                   radio, no CAN (QEMU models neither), profile records on
#   lm3s8962-qemu-fault   the QEMU image with a deliberate UsageFault after 3
#                   rounds (the fault record and the reset, for the test)
#   lm3s8962-qemu-hang    the QEMU image whose main loop hangs after 2 rounds
#                   (the watchdog's reset, for the test)
#   lm3s8962-tpboot the robot linked for the run slot of tripatrol's boot
#                   loader on the LM3S8962 (map tpboot-lm3s8962: 0x4000),
#                   with the swarm re-flash path (BOARD_REFLASH: the robot's
#                   engine firmware/reflash, the staging calls of
#                   firmware/boot, the flash driver); the verifier and the
#                   public keys are the loader's, through the table it
#                   exports (make tpboot-images TPBOOT_PUBKEYS=lab.key.pub):
#                   no key and no verifier in this image, and under a
#                   loader without a key the path is never entered
#   lm3s8962-gateway the robot on the host's USB serial for `tripatrol flash
#                   IMAGE --swarm --port`: no patrol, UART0 to the radio
#                   through the bridge (gateway_main.c, firmware/reflash
#                   reflash_bridge.c), linked as lm3s8962 is (rone.ld); no key
#                   (the host signs, the bridge relays)
#   lm3s8962-qemu-tpboot  the QEMU image linked for the run slot of the
#                   loader under QEMU (map tpboot-qemu: SRAM 0x20002000,
#                   its RAM the 8 KB below); lm3s8962-qemu-tpboot-fault
#                   is its fault variant (a reset through the loader)
# Every image carries the identity block (firmware/boards/lm3s/imageid.c,
# BOARD_NAME); an image for a tpboot map is flashed sealed (tripatrol
# image seal / tripatrol flash), which needs its vector-table word 7 at 0.
#
# Without the cross toolchain each target prints one "skipped:" line and
# succeeds.

BOARD_OUT      := build/firmware
BOARD_IMAGES   := lm3s8962 lm3s8962-qemu lm3s8962-tpboot lm3s8962-qemu-tpboot lm3s8962-gateway
BOARD_QEMU_IMAGES := lm3s8962-qemu lm3s8962-qemu-fault lm3s8962-qemu-hang lm3s8962-qemu-tpboot \
                     lm3s8962-qemu-tpboot-fault
# The images the size report checks against the budgets: the tpboot-qemu
# image runs from SRAM addresses, which the report would count as RAM (its
# flash and RAM are those of lm3s8962-qemu, linked elsewhere).
BOARD_SIZE_IMAGES := lm3s8962 lm3s8962-qemu lm3s8962-tpboot lm3s8962-gateway
BOARD_PY       ?= $(PYTHON)
BOARD_FLASH_BUDGET ?= 40960
BOARD_RAM_BUDGET   ?= 8192
# The stack reserve at the top of RAM (lm3s_sections.ld: __stack_size).
BOARD_STACK    ?= 2048

# every driver's folder is an include dir (firmware/drivers/<driver>/<driver>.h)
BOARD_INCS   := -Ifirmware/boards/lm3s -Ifirmware/boards/lm3s8962 \
                $(addprefix -I,$(wildcard firmware/drivers/*)) $(FW_FLASH_INCS) $(call part_incs,$(PARTS_NAV))
# No image of the board has a CAN sink (board.h: BOARD_CAN is 0 in each, the
# r-one's IR receivers 0 and 1 on CAN0's pins, QEMU modelling no CAN), so
# the robot part links no CAN framing (TP_ROBOT_CAN=0; a build with
# BOARD_CAN=1 must set TP_ROBOT_CAN=1, board.h refuses it otherwise).
BOARD_DEFS   := -DTP_ROBOT_CAN=0

# the robot images' board: every file of it but the gateway's main; the
# image's CRC (HELLO) and the hand-over to the r-one's own loader (its
# state page: the flash driver)
BOARD_COMMON_SRC := $(FW_SOURCES) $(wildcard firmware/boards/lm3s/*.c) \
                    $(filter-out %/gateway_main.c,$(wildcard firmware/boards/lm3s8962/*.c)) \
                    firmware/boot/src/crc32.c firmware/drivers/lm3s_flash/lm3s_flash.c
BOARD_DRIVER_SRC := $(wildcard firmware/drivers/nrf24l01/*.c firmware/drivers/lm3s_can/*.c)
# The r-one's own hardware, one driver a line (each its folder's sources).
BOARD_DRIVER_SRC += $(wildcard firmware/drivers/rone_spi/*.c)

BOARD_DRIVER_SRC += $(wildcard firmware/drivers/rone_msp430/*.c)

BOARD_DRIVER_SRC += $(wildcard firmware/drivers/rone_ir/*.c)

BOARD_DRIVER_SRC += $(wildcard firmware/drivers/rone_motor/*.c)
# the navigation over them (firmware/nav: the motors, IR and bump sensors)
BOARD_DRIVER_SRC += $(call part_srcs,$(PARTS_NAV))

BOARD_HDRS := $(FW_HEADERS) $(FW_FLASH_HEADERS) $(wildcard firmware/boards/lm3s/*.h \
                 firmware/boards/lm3s8962/*.h firmware/drivers/*/*.h) $(call part_hdrs,$(PARTS_NAV))

# $(call board_image,name,sources,extra cflags,linker script): mk/rules.mk's
# arm_image, as build/firmware/<name>/tripatrol.elf (.bin, .hex, .map)
board_image = $(call arm_image,$(1),$(BOARD_OUT)/$(1)/tripatrol.elf,$(2),$(BOARD_DEFS) $(BOARD_INCS) $(3),$(4),$(BOARD_STACK),$(BOARD_HDRS) mk/boards.mk)

# The swarm re-flash path of the image for the tpboot-lm3s8962 map: the
# robot's engine and its codec (not the gateway's), the announcement and
# the page chain, the staging calls and the image check, the key list's
# reader, the flash driver.  No key and no verifier: SHA-256, Ed25519 and
# the public keys the loader trusts are the loader's, through its table
# (protocol/boot.json bootapi), so nothing of firmware/crypto is linked.
BOARD_RF_SRC := firmware/reflash/src/gf256.c firmware/reflash/src/rlnc.c \
                firmware/reflash/src/reflash_rx.c firmware/reflash/src/reflash_ann.c \
                firmware/reflash/src/reflash_chain.c firmware/reflash/src/reflash_node.c \
                firmware/boot/src/bootslot.c firmware/boot/src/bootimage.c firmware/boot/src/bootkeys.c \
                firmware/boot/src/bootapi.c

# The gateway robot: the board layer, the radio (radio.c built with
# BOARD_REFLASH for its interrupt's sort: re-flash messages to their own
# queue, stamped with the millisecond they came) on the shared SPI bus
# (spi.c, rone_spi), the bridge and its frames; none of main.c, reflash.c,
# the CAN sink, the MSP430 link, IR or motion.
BOARD_GW_SRC := $(FW_SOURCES) $(wildcard firmware/boards/lm3s/*.c) firmware/boards/lm3s8962/gateway_main.c \
                firmware/boards/lm3s8962/radio.c firmware/boards/lm3s8962/spi.c firmware/boards/lm3s8962/loader.c \
                firmware/drivers/lm3s_flash/lm3s_flash.c \
                $(wildcard firmware/drivers/nrf24l01/*.c firmware/drivers/rone_spi/*.c) \
                firmware/reflash/src/reflash_bridge.c

BOARD_ID_R1   := -DBOARD_NAME=\"lm3s8962\"
BOARD_ID_QEMU := -DBOARD_NAME=\"lm3s8962-qemu\"
$(eval $(call board_image,lm3s8962,$(BOARD_COMMON_SRC) $(BOARD_DRIVER_SRC),$(BOARD_ID_R1),rone.ld))
$(eval $(call board_image,lm3s8962-qemu,$(BOARD_COMMON_SRC),-DBOARD_QEMU=1 $(BOARD_ID_QEMU),rone-qemu.ld))
# for the tpboot maps' run slots (firmware/boards/lm3s/*-tpboot.ld)
$(eval $(call board_image,lm3s8962-tpboot,$(BOARD_COMMON_SRC) $(BOARD_DRIVER_SRC) $(BOARD_RF_SRC),$(BOARD_ID_R1) -DBOARD_REFLASH=1 -DTP_BOOT_VERIFY=0,rone-tpboot.ld))
$(eval $(call board_image,lm3s8962-qemu-tpboot,$(BOARD_COMMON_SRC),-DBOARD_QEMU=1 $(BOARD_ID_QEMU),qemu-tpboot.ld))
$(eval $(call board_image,lm3s8962-gateway,$(BOARD_GW_SRC),-DBOARD_NAME=\"lm3s8962-gateway\" -DBOARD_REFLASH=1 -DBOARD_RONEBL=1,rone.ld))
# The test variants differ from lm3s8962-qemu in main.c alone: the other
# objects are shared.  $(call board_variant,name,extra cflags)
define board_variant
$$(eval $$(call board_image,$(1),firmware/boards/lm3s8962/main.c,-DBOARD_QEMU=1 $(BOARD_ID_QEMU) $(2),rone-qemu.ld))
$(1)_OBJS += $$(filter-out %/main.o,$$(lm3s8962-qemu_OBJS))
$(BOARD_OUT)/$(1)/tripatrol.elf: $$(filter-out %/main.o,$$(lm3s8962-qemu_OBJS))
endef
$(eval $(call board_variant,lm3s8962-qemu-fault,-DBOARD_FAULT_ROUND=3))
$(eval $(call board_variant,lm3s8962-qemu-hang,-DBOARD_HANG_ROUND=2))
# the fault variant linked for the tpboot-qemu run slot: its reset (the
# fault path's SYSRESETREQ) goes through the loader again
# (tests/test_tpboot_qemu.py)
$(eval $(call board_image,lm3s8962-qemu-tpboot-fault,firmware/boards/lm3s8962/main.c,-DBOARD_QEMU=1 $(BOARD_ID_QEMU) -DBOARD_FAULT_ROUND=3,qemu-tpboot.ld))
lm3s8962-qemu-tpboot-fault_OBJS += $(filter-out %/main.o,$(lm3s8962-qemu-tpboot_OBJS))
$(BOARD_OUT)/lm3s8962-qemu-tpboot-fault/tripatrol.elf: $(filter-out %/main.o,$(lm3s8962-qemu-tpboot_OBJS))

# The interrupt handlers the stack report adds on top of main (all at one
# priority: they do not nest, so the deepest one counts), the handlers of
# the fast level above them (the IR tick: it may pre-empt any of them, so
# the deepest of those is added on top again) and the address-taken
# functions an indirect call may reach.
BOARD_ISRS := tp_lm3s_isr_systick,tp_lm3s_isr_uart0,tp_lm3s_isr_gpioa,tp_lm3s_isr_gpiob,tp_lm3s_isr_gpioc,tp_lm3s_isr_gpiod,tp_lm3s_isr_gpioe,tp_lm3s_isr_can0,tp_lm3s_isr_ssi0
BOARD_FAST_ISRS := tp_lm3s_isr_timer1a

.PHONY: firmware-images firmware-images-size firmware-qemu-images
ifneq ($(ARM_TOOLCHAIN),)
firmware-images: $(foreach i,$(BOARD_IMAGES),$($(i)_FILES))

firmware-qemu-images: $(foreach i,$(BOARD_QEMU_IMAGES),$($(i)_FILES))

# (the r-one image for tripatrol's loader counts the loader's exported
# functions at their worst case: mk/boot.mk measures them)
firmware-images-size: firmware-images build/firmware/tpboot-lm3s8962/bootapi-stack.txt
	@rc=0; for i in $(BOARD_SIZE_IMAGES); do \
	    $(BOARD_PY) tools/size_report.py --elf $(BOARD_OUT)/$$i/tripatrol.elf \
	        --map $(BOARD_OUT)/$$i/tripatrol.map --nm $(ARM_NM) \
	        --flash-budget $(BOARD_FLASH_BUDGET) --ram-budget $(BOARD_RAM_BUDGET) \
	        --isrs $(BOARD_ISRS) --fast-isrs $(BOARD_FAST_ISRS) --ci-dir $(BOARD_OUT)/$$i/obj \
	        --indirect $$(if [ $$i = lm3s8962-gateway ]; then echo firmware/boards/lm3s8962/gateway_indirect.txt; \
	                      elif [ $$i = lm3s8962-tpboot ]; then \
	                          echo firmware/boards/lm3s8962/indirect.txt,$(TPB_OUT)/tpboot-lm3s8962/bootapi-stack.txt; \
	                      else echo firmware/boards/lm3s8962/indirect.txt; fi) || rc=1; \
	done; \
	echo "lm3s8962-tpboot: its swarm re-flash path (counted above) calls the loader's verifier through its table (the loader's worst cases counted: $(TPB_OUT)/tpboot-lm3s8962/bootapi-stack.txt); under a loader without a key it is never entered"; \
	echo "lm3s8962-gateway: the bridge of tripatrol flash --swarm --port (no patrol, no key); never run on a robot or a radio"; \
	exit $$rc
else
firmware-images firmware-images-size firmware-qemu-images:
	$(call SKIP,the robot images,gcc-arm-none-eabi libnewlib-arm-none-eabi)
endif
