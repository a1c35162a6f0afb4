/*
 * rone_robot_model.h - a differential-drive robot on the r-one's drive
 * train, driven through the register model (rone_motor_model.h): each
 * wheel's H-bridge reads its generator's two pins, the motor answers with
 * a first-order lag, the wheel's travel becomes encoder edges on its QEI.
 * Doubles: this is the test's ground truth, not firmware.
 *
 * The H-bridge (per wheel, from the pins' time shares of one PWM period,
 * tp_rmm_pair): only the "reverse" line high drives forward (+), only the
 * "forward" line high drives backward (-) (the sense the r-one's drive law
 * gives them: a positive duty holds the reverse line on and moves the
 * robot forward); both high brakes (the winding shorted); both low coasts
 * (the winding open: no current, no braking but friction).  With u the
 * signed drive share and g the share with the winding closed (drive or
 * brake):
 *
 *     dv/dt = (vmax * u - g * v) / tau  -  a_f * sign(v)
 *
 * v the wheel's surface speed (mm/s), vmax the no-load speed at full drive,
 * tau the mechanical time constant with the winding closed, a_f the
 * running friction's deceleration, a_f = dead * vmax / tau, so that the
 * steady-state duty-to-speed curve (winding closed all the time) is
 *
 *     v = vmax * (u - dead)  for u > dead,  0 below:
 *
 * a dead band of `dead` (a gear train's friction); from rest the wheel
 * only starts when the drive beats 1.2 x the running friction (sticking).
 * Coasting from speed, friction alone stops it.  The two wheels differ
 * (tp_robot_default): left vmax 500 mm/s, dead 0.30, tau 60 ms; right
 * vmax 480 mm/s, dead 0.33, tau 75 ms, so neither matches the
 * controller's feed-forward (0.36 + 0.22 per 100 mm/s) and each must be
 * corrected by its loop.  At the r-one's 99 % clamp both reach just over
 * 300 mm/s (left 348, right 319).
 *
 * Encoders: the wheel's travel in um, quantised at 62.5 um per count; each
 * count is one quadrature state on the pins of its QEI (left QEI0, right
 * QEI1).  The left encoder is mounted mirrored: driving forward, its B
 * leads A on the pins (the driver's phase swap makes that count up); the
 * right's A leads B.
 *
 * Pose: x, y (mm), heading (rad, counter-clockwise from x), from the two
 * wheels 78 mm apart, integrated at the simulation step with the midpoint
 * heading; no slip.
 */
#ifndef TRIPATROL_RONE_ROBOT_MODEL_H
#define TRIPATROL_RONE_ROBOT_MODEL_H

#include "rone_motor_model.h"

typedef struct tp_robot_wheel {
    double vmax, dead, tau; /* the motor */
    double v;               /* mm/s */
    double travel_um;       /* since the start */
    long counts;            /* encoder states emitted */
    int mirrored;           /* B leads A when moving forward */
    int unit;               /* its QEI */
    int gen;                /* its PWM generator */
} tp_robot_wheel;

typedef struct tp_robot {
    tp_robot_wheel w[2]; /* left, right */
    double x, y, th;
    double base_mm;
    tp_rone_model *regs;
} tp_robot;

void tp_robot_default(tp_robot *r, tp_rone_model *regs);
/* dt seconds of motion (the bridge inputs read once, at the start). */
void tp_robot_step(tp_robot *r, double dt);
/* The drive and closed shares of wheel i's bridge now. */
void tp_robot_bridge(tp_robot *r, int i, double *u, double *g);

#endif
