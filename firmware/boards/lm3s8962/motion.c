/* motion.c - the r-one board's motion (motion.h): the motor driver, and
 * the core's moves, which nothing makes yet. */
#include "motion.h"

#include "board.h"

#if BOARD_MOTORS
#include "rone_motor.h"

static tp_rone_motor motors;

void board_motion_init(void)
{
    tp_rone_motor_init(&motors);
}

void board_motors_tick(void)
{
    tp_rone_motor_tick(&motors);
}

void board_motors_stop(void)
{
    tp_rone_motor_stop(&motors);
}

void board_motors_resume(void)
{
    tp_rone_motor_resume(&motors);
}

int board_motion_velocity(int32_t tv_mms, int32_t rv_mrads)
{
    return tp_rone_motor_velocity(&motors, tv_mms, rv_mrads);
}

void board_motion_pose(tp_rone_pose *p)
{
    tp_rone_motor_pose(&motors, p);
}

void board_motion_pose_reset(void)
{
    tp_rone_motor_pose_reset(&motors);
}

#else /* no motors (QEMU models neither the PWM nor the QEI) */

void board_motion_init(void)
{
}

void board_motors_tick(void)
{
}

void board_motors_stop(void)
{
}

void board_motors_resume(void)
{
}

int board_motion_velocity(int32_t tv_mms, int32_t rv_mrads)
{
    (void)tv_mms;
    (void)rv_mrads;
    return -1;
}

void board_motion_pose(tp_rone_pose *p)
{
    p->x_mm = 0;
    p->y_mm = 0;
    p->theta_mrad = 0;
    p->odometer_mm = 0;
}

void board_motion_pose_reset(void)
{
}
#endif

/* No navigation layer yet: the move is never made, never reported done. */
void board_motion_start(const tp_move *m)
{
    (void)m;
}
