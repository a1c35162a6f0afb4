/*
 * rone_plant.h - the r-one's drive train as physics (host only, doubles):
 * a wheel's motor answering its H-bridge, written once for the pin-level
 * model robot (tests/drivers/rone_robot_model.c) and the emulator's
 * physical world (physics.c).
 *
 * The H-bridge, from the time shares of one PWM period: only the
 * "reverse" line high drives forward (+), only the "forward" line high
 * drives backward (-) (the sense the r-one's drive law gives them); both
 * high brakes (the winding shorted); both low coasts (open: no current,
 * no braking but friction).  With u the signed drive share and g the
 * share with the winding closed (drive or brake):
 *
 *     dv/dt = (vmax * u - g * v) / tau  -  a_f * sign(v)
 *
 * v the wheel's surface speed (mm/s), vmax the no-load speed at full
 * drive, tau the mechanical time constant with the winding closed, a_f
 * the running friction's deceleration, a_f = dead * vmax / tau, so that
 * the steady-state duty-to-speed curve (winding closed all the time) is
 * v = vmax * (u - dead) for u > dead, 0 below: a dead band of `dead` (a
 * gear train's friction); from rest the wheel only starts when the drive
 * beats 1.2 x the running friction (sticking).  Coasting from speed,
 * friction alone stops it.
 *
 * The two wheels differ (tp_plant_default): left vmax 500 mm/s, dead
 * 0.30, tau 60 ms; right vmax 480 mm/s, dead 0.33, tau 75 ms, so neither
 * matches the controller's feed-forward (0.36 + 0.22 per 100 mm/s) and
 * each must be corrected by its loop.  At the r-one's 99 % clamp both
 * reach just over 300 mm/s (left 348, right 319).  These are a plausible
 * drive train, not a measured one: only a robot can give its curve.
 */
#ifndef TRIPATROL_RONE_PLANT_H
#define TRIPATROL_RONE_PLANT_H

#include "rone_motion.h"

typedef struct tp_plant_wheel {
    double vmax, dead, tau; /* the motor */
    double v;               /* mm/s */
    double travel_um;       /* since the start */
} tp_plant_wheel;

/* The model's two wheels (left, right), at rest. */
void tp_plant_default(tp_plant_wheel w[2]);
/* dt seconds of one wheel under drive share u and closed share g. */
void tp_plant_step(tp_plant_wheel *w, double u, double g, double dt);
/* The shares of a bridge whose two lines have these widths (centred
 * pulses in one period of TP_RONE_PWM_PERIOD counts: the shorter line's
 * high time lies within the longer's). */
void tp_plant_bridge(const tp_rone_lines *l, double *u, double *g);

#endif /* TRIPATROL_RONE_PLANT_H */
