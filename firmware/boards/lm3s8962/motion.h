/*
 * motion.h - the r-one board's motion: the core's moves, the motors.
 *
 * board_motion_init() is called once at boot, before interrupts are on:
 * it sets up the motor driver (motion.c over firmware/drivers/rone_motor:
 * PWM generators 0 and 1, QEI0 and QEI1, every line at width 0).
 *
 * board_motion_start(m) is called from the main loop, in the round that
 * decided a move: cross the side (m->side_a, m->side_b) of triangle
 * m->from into triangle m->to, whose third corner is m->apex (the robots
 * are the corners; a navigation layer will steer by their IR bearings).
 * It must return at once; when the move is over (arrived, or given up)
 * the board is told with board_motion_done(), from any context (an
 * interrupt is fine: it only sets a flag the next round reads).  A new
 * board_motion_start replaces a move still running.  There is no
 * navigation layer yet: board_motion_start starts nothing and never
 * reports the move done, so a patroller built with this board never
 * moves (mapping robots never move anyway).
 *
 * The motors, for the board and for a navigation layer:
 *   board_motors_tick()    every millisecond, from SysTick (main.c's
 *                          board_tick): the driver's 16 ms controller and
 *                          odometry run inside it, every 16th call
 *   board_motors_stop()    from ANY context, interrupts included: every
 *                          motor line to width 0 at once, latched (commands
 *                          refused) until board_motors_resume(); call it
 *                          before leaving the image for a boot loader
 *   board_motion_velocity  (main loop) tv mm/s forward, rv mrad/s counter-
 *                          clockwise; each wheel limited to +-300 mm/s;
 *                          holds 1.92 s, then the wheels coast: repeat it
 *                          (every round); 0, or -1 (stopped, or no motors)
 *   board_motion_pose      (main loop) the pose from odometry as of the
 *                          last 16 ms period: x, y mm and theta mrad from
 *                          where the robot started (or the last reset),
 *                          the odometer in mm
 * With BOARD_MOTORS=0 (the QEMU images) there are no motors: the commands
 * return -1 and the pose stays at 0.
 */
#ifndef TP_BOARD_LM3S8962_MOTION_H
#define TP_BOARD_LM3S8962_MOTION_H

#include <stdint.h>

#include "rone_motion.h"
#include "tripatrol/events.h"

void board_motion_init(void);
void board_motion_start(const tp_move *m);
/* Defined by the board (main.c): the move is over. */
void board_motion_done(void);

void board_motors_tick(void);
void board_motors_stop(void);
void board_motors_resume(void);
int board_motion_velocity(int32_t tv_mms, int32_t rv_mrads);
void board_motion_pose(tp_rone_pose *p);
void board_motion_pose_reset(void);

#endif /* TP_BOARD_LM3S8962_MOTION_H */
