/*
 * motion.h - the r-one board's motion: the core's moves, the motors.
 *
 * board_motion_init() is called once at boot, before interrupts are on:
 * it sets up the motor driver (motion.c over firmware/drivers/rone_motor:
 * PWM generators 0 and 1, QEI0 and QEI1, every line at width 0).
 *
 * board_motion_start(m) is called from the main loop, in the round that
 * decided a move: cross the side (m->side_a, m->side_b) of triangle
 * m->from into triangle m->to, whose third corner is m->apex.  It keeps
 * the move and returns; the navigation controller (firmware/nav,
 * tripatrol/nav.h) drives it:
 *   board_motion_poll()    every pass of the main loop: starts a move
 *                          handed over, gives the navigation the IR frames
 *                          the IR tick queued (board_nav_heard: the sender
 *                          from the beacon, its bearing and range; each
 *                          stamped with the odometry heading when the
 *                          main loop takes it, within a millisecond of the
 *                          frame's end), and once a motor period (16 ms)
 *                          its command for the pose and the bump bits of
 *                          the MSP430's last sensor frame
 *   board_motion_round()   in the main loop just before each round: the
 *                          navigation's round (its filters' history, its
 *                          verdict); TP_MOVED_NONE, or how the move ended
 *                          (THERE, ELSEWHERE, GAVE_UP), which main.c hands
 *                          to the robot (tp_robot_move_ended) for that round
 * A new board_motion_start replaces a move still running.  With
 * BOARD_MOTORS=0 nothing moves and no move ends.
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
void board_motion_init_nav(void);
void board_motion_start(const tp_move *m);
void board_motion_poll(void);
uint8_t board_motion_round(void);
/* From the IR tick (ir.c): a frame heard, for the navigation. */
void board_nav_heard(tp_robot_id id, tp_bearing bearing, uint8_t flags, uint16_t range_mm);

void board_motors_tick(void);
void board_motors_stop(void);
void board_motors_resume(void);
int board_motion_velocity(int32_t tv_mms, int32_t rv_mrads);
void board_motion_pose(tp_rone_pose *p);
void board_motion_pose_reset(void);

#endif /* TP_BOARD_LM3S8962_MOTION_H */
