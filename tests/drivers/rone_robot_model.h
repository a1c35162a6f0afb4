/*
 * rone_robot_model.h - a differential-drive robot on the r-one's drive
 * train, driven through the register model (rone_motor_model.h): each
 * wheel's H-bridge reads its generator's two pins, the motor answers with
 * a first-order lag, the wheel's travel becomes encoder edges on its QEI.
 * Doubles: this is the test's ground truth, not firmware.
 *
 * The H-bridge and the motor: host/csrc/rone_plant.h (the same drive
 * train as the emulator's physics), each wheel's two pin shares of one
 * PWM period read from the register model (tp_rmm_pair).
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
#include "rone_plant.h"

typedef struct tp_robot_wheel {
    tp_plant_wheel m;       /* the motor (rone_plant.h) */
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
