# The patroller's navigation (firmware/nav: the core's move turned into
# wheel commands from IR bearings, ranges, odometry and bumps) and its
# tests: exactly, on hand-made inputs (tests/nav/test_nav.c), and in a
# closed loop over the physical world of the emulator
# (host/csrc/physics.c: tests/nav/test_nav_world.c).
#
#   make ctest-nav   both tests under ASan/UBSan (in make test)
#   make arm-nav     the controller cross-compiled for the Cortex-M3 with
#                    -Werror: its size and the worst-case stack of each
#                    entry point (in make test when arm-none-eabi-gcc is
#                    installed)
#
# The host's C core and the C tests link the controller and the portable
# arithmetic of the r-one drivers it and the physics use (NAV_HOST_SRC in
# the Makefile); the robot images link it in mk/boards.mk and mk/qemu.mk.

NAV_DIR   := firmware/nav
NAV_SRC   := $(wildcard $(NAV_DIR)/src/*.c)
NAV_HDR   := $(wildcard $(NAV_DIR)/include/tripatrol/*.h)
NAV_DEPS  := $(NAV_HDR) firmware/drivers/rone_motor/rone_motion.h $(FW_HEADERS) mk/nav.mk
NAV_CFLAGS := $(FW_INCS) $(NAV_INCS) -Ihost/csrc
# the physics and what it runs of the robot's own code
NAV_PHYS_SRC := host/csrc/physics.c host/csrc/rone_irgeom.c host/csrc/rone_plant.c \
                firmware/drivers/rone_motor/rone_motion.c firmware/drivers/rone_motor/rone_odom.c \
                firmware/drivers/rone_ir/rone_ir.c firmware/core/src/wire.c
NAV_PHYS_HDR := $(wildcard host/csrc/*.h) $(NAV_HOST_HDR)

$(eval $(call host_ctest,nav,tests/nav/test_nav.c,$(NAV_SRC) firmware/drivers/rone_motor/rone_odom.c,\
    $(NAV_CFLAGS),$(NAV_DEPS)))
$(eval $(call host_ctest,nav,tests/nav/test_nav_world.c,$(NAV_SRC) $(NAV_PHYS_SRC),$(NAV_CFLAGS),\
    $(NAV_DEPS) $(NAV_PHYS_HDR)))
# The r-one board's motion.c (what the robot image links) over the motor
# driver, its registers in the register model, the model robot's wheels.
NAV_BOARD_SRC  := firmware/boards/lm3s8962/motion.c firmware/drivers/rone_motor/rone_motor.c \
                  tests/drivers/rone_motor_model.c tests/drivers/rone_robot_model.c
$(eval $(call host_ctest,nav,tests/nav/test_nav_board.c,$(NAV_SRC) $(NAV_PHYS_SRC) $(NAV_BOARD_SRC),\
    $(NAV_CFLAGS) -Itests/drivers -Ifirmware/boards/lm3s8962 -DBOARD_MOTORS=1 -DTP_RONE_MOTOR_MODEL_HOOKS \
    -include tests/drivers/rone_motor_model.h,$(NAV_DEPS) $(NAV_PHYS_HDR) firmware/boards/lm3s8962/motion.h \
    firmware/boards/lm3s8962/board.h tests/drivers/rone_motor_model.h tests/drivers/rone_robot_model.h))

.PHONY: arm-nav

NAV_ARM     := build/arm-nav
NAV_ARM_OBJ := $(patsubst $(NAV_DIR)/src/%.c,$(NAV_ARM)/%.o,$(NAV_SRC))

$(NAV_ARM)/%.o: $(NAV_DIR)/src/%.c $(NAV_HDR) $(FW_HEADERS) mk/nav.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_FLAGS) $(NAV_INCS) $(ARM_STACK_INFO) -c -o $@ $<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-nav: $(NAV_ARM_OBJ)
	@$(ARM_SIZE) -t $(NAV_ARM_OBJ) | tail -1 | \
	    awk '{ printf "nav on the Cortex-M3 (-Os): text %d, data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@set -e; for f in tp_nav_round tp_nav_control tp_nav_hear tp_nav_start; do \
	    out=$$($(PYTHON) tests/arm/stack_usage.py $$f $(NAV_ARM_OBJ:.o=.ci)) || { echo "$$out"; exit 1; }; \
	    echo "$$out" | sed -n '1s/^/   /p'; \
	done
else
arm-nav:
	$(call SKIP,the Cortex-M3 build of the navigation,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-nav
