# The r-one's motors, encoders, odometry and velocity controller
# (firmware/drivers/rone_motor) and their test against a register model of
# the LM3S8962's PWM and QEI (tests/drivers/rone_motor_model.c) driving a
# model robot (tests/drivers/rone_robot_model.c).
#
#   make ctest-rone-motor  the driver on the host, its registers in the
#                          model, the closed loop through the model robot,
#                          under ASan/UBSan (in make test)
#   make arm-rone-motor    the driver cross-compiled for the Cortex-M3 with
#                          -Werror: its size and the worst-case stack of
#                          each entry point (in make test when
#                          arm-none-eabi-gcc is installed)

RONE_MOTOR_DIR  := firmware/drivers/rone_motor
RONE_MOTOR_SRC  := $(wildcard $(RONE_MOTOR_DIR)/*.c)
RONE_MOTOR_HDR  := $(wildcard $(RONE_MOTOR_DIR)/*.h)
RONE_MOTOR_MODEL := tests/drivers/rone_motor_model.c tests/drivers/rone_robot_model.c host/csrc/rone_plant.c
# The driver's register accesses and masking go to the model:
# TP_RONE_MOTOR_MODEL_HOOKS with the model's header included first.
$(eval $(call host_ctest,rone-motor,tests/drivers/test_rone_motor.c,$(RONE_MOTOR_MODEL) $(RONE_MOTOR_SRC),\
    -I$(RONE_MOTOR_DIR) -Itests/drivers -Ihost/csrc -DTP_RONE_MOTOR_MODEL_HOOKS \
    -include tests/drivers/rone_motor_model.h,tests/drivers/rone_motor_model.h tests/drivers/rone_robot_model.h \
    host/csrc/rone_plant.h $(RONE_MOTOR_HDR) mk/rone_motor.mk))

.PHONY: arm-rone-motor

RONE_MOTOR_ARM := build/arm-drivers/rone_motor
RONE_MOTOR_ARM_OBJ := $(patsubst $(RONE_MOTOR_DIR)/%.c,$(RONE_MOTOR_ARM)/%.o,$(RONE_MOTOR_SRC))

# -fcallgraph-info=su writes the .ci beside the object (the stack's call tree)
$(RONE_MOTOR_ARM)/%.o: $(RONE_MOTOR_DIR)/%.c $(RONE_MOTOR_HDR) mk/rone_motor.mk
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_FLAGS) -I$(RONE_MOTOR_DIR) $(ARM_STACK_INFO) -c -o $@ $<

ifeq ($(call HAVE,$(ARM_CC)),yes)
arm-rone-motor: $(RONE_MOTOR_ARM_OBJ)
	@$(ARM_SIZE) -t $(RONE_MOTOR_ARM_OBJ) | tail -1 | \
	    awk '{ printf "rone_motor on the Cortex-M3 (-Os): text %d (the sine table included), data %d, bss %d bytes\n", $$1, $$2, $$3 }'
	@set -e; for f in tp_rone_motor_tick tp_rone_motor_stop tp_rone_motor_init tp_rone_motor_velocity \
	                  tp_rone_motor_pose; do \
	    out=$$($(PYTHON) tests/arm/stack_usage.py $$f $(RONE_MOTOR_ARM_OBJ:.o=.ci)) || { echo "$$out"; exit 1; }; \
	    echo "$$out" | sed -n '1s/^/   /p'; \
	done
else
arm-rone-motor:
	$(call SKIP,the Cortex-M3 build of the r-one motor driver,gcc-arm-none-eabi)
endif

TEST_EXTRA += arm-rone-motor
