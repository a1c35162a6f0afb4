/* motion.c - the r-one board's motion (motion.h): the motor driver, and
 * the core's moves driven by the navigation controller (firmware/nav)
 * from the IR frames (ir.c), odometry and the bump sensors (msp430.c). */
#include "motion.h"

#include "board.h"

#if BOARD_MOTORS
#include "rone_motor.h"
#include "tripatrol/nav.h"

/* IR frames for the navigation: the IR tick (board_nav_heard) is the only
 * producer, the main loop the only consumer; one byte each index. */
typedef struct board_frame {
    tp_robot_id id;
    tp_bearing bearing;
    uint8_t flags;
    uint16_t range_mm;
} board_frame;
#define BOARD_NAV_FRAMES 8u /* a frame takes 55 ms; the main loop drains every millisecond */

/* All of it in one place (one base address for the code to load). */
static struct {
    tp_rone_motor motors;
    tp_nav nav;
    /* the core's move, handed over in its round (board_motion_start) and
     * started by the main loop (board_motion_poll), out of the round's stack */
    tp_move move_next;
    uint32_t period; /* the motor period the last command was for */
    board_frame frames[BOARD_NAV_FRAMES];
    volatile uint8_t fr_head, fr_tail;
    volatile uint8_t move_pending;
    uint8_t driving;  /* commands go out (and a last 0 once idle) */
    uint16_t fr_lost; /* frames the ring had no room for */
} mo;

void board_motion_init(void)
{
    tp_rone_motor_init(&mo.motors);
}

void board_motors_tick(void)
{
    tp_rone_motor_tick(&mo.motors);
}

void board_motors_stop(void)
{
    tp_rone_motor_stop(&mo.motors);
}

void board_motors_resume(void)
{
    tp_rone_motor_resume(&mo.motors);
}

int board_motion_velocity(int32_t tv_mms, int32_t rv_mrads)
{
    return tp_rone_motor_velocity(&mo.motors, tv_mms, rv_mrads);
}

void board_motion_pose(tp_rone_pose *p)
{
    tp_rone_motor_pose(&mo.motors, p);
}

void board_motion_pose_reset(void)
{
    tp_rone_motor_pose_reset(&mo.motors);
}

void board_motion_init_nav(void)
{
    tp_nav_cfg cfg;
    tp_nav_cfg_default(&cfg);
    tp_nav_init(&mo.nav, &cfg);
}

void board_nav_heard(tp_robot_id id, tp_bearing bearing, uint8_t flags, uint16_t range_mm)
{
    const uint8_t h = mo.fr_head;
    board_frame *f;
    if ((uint8_t)(h - mo.fr_tail) >= BOARD_NAV_FRAMES) {
        mo.fr_lost++;
        return;
    }
    f = &mo.frames[h & (BOARD_NAV_FRAMES - 1u)];
    f->id = id;
    f->bearing = bearing;
    f->flags = flags;
    f->range_mm = range_mm;
    mo.fr_head = (uint8_t)(h + 1u);
}

void board_motion_start(const tp_move *m)
{
    mo.move_next = *m;
    mo.move_pending = 1;
}

void board_motion_poll(void)
{
    tp_rone_pose pose; /* the heading and odometer: all the navigation reads */
    tp_rone_motor_heading(&mo.motors, &pose);
    if (mo.move_pending) {
        mo.move_pending = 0;
        tp_nav_start(&mo.nav, &mo.move_next, &pose);
        mo.driving = 1;
    }
    while (mo.fr_tail != mo.fr_head) { /* stamped with the heading now: within a millisecond */
        const board_frame *f = &mo.frames[mo.fr_tail & (BOARD_NAV_FRAMES - 1u)];
        tp_nav_hear(&mo.nav, f->id, f->bearing, f->flags, f->range_mm, pose.theta_mrad);
        mo.fr_tail = (uint8_t)(mo.fr_tail + 1u);
    }
    if (mo.driving && mo.motors.stats.periods != mo.period) { /* once a motor period */
        int32_t tv, rv;
        mo.period = mo.motors.stats.periods;
        tp_nav_control(&mo.nav, &pose, board_bumps(), &tv, &rv);
        (void)tp_rone_motor_velocity(&mo.motors, tv, rv);
        if (mo.nav.state == TP_NAV_IDLE)
            mo.driving = 0; /* that was the last: 0, 0 */
    }
}

uint8_t board_motion_round(void)
{
    return tp_nav_round(&mo.nav);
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

void board_motion_init_nav(void)
{
}

void board_nav_heard(tp_robot_id id, tp_bearing bearing, uint8_t flags, uint16_t range_mm)
{
    (void)id;
    (void)bearing;
    (void)flags;
    (void)range_mm;
}

/* No wheels: the move is never made, never reported done. */
void board_motion_start(const tp_move *m)
{
    (void)m;
}

void board_motion_poll(void)
{
}

uint8_t board_motion_round(void)
{
    return TP_MOVED_NONE;
}
#endif
