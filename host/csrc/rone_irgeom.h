/*
 * rone_irgeom.h - the r-one's IR as geometry (host only, doubles): which
 * of a robot's 8 receivers face a direction, which of a sender's 8
 * emitters face a receiver, how far the carrier carries at a duty, and so
 * which range slots reach a distance.  The rules of the pin-level model
 * of several robots (tests/drivers/rone_ir_model.c) and of the emulator's
 * physical world (physics.c), written once for both.
 *
 * Receiver i faces 22.5 + 45 i degrees, emitter k 45 k degrees,
 * counter-clockwise from the robot's heading.  An element sees (or lights)
 * the directions within its half-angle of its axis; at the model's 33.75
 * degrees the cones of neighbours overlap by 22.5 degrees, so a sender is
 * seen by one receiver over 22.5 degrees around each axis and by two over
 * the 22.5 degrees around each boundary: the 16 directions of the r-one's
 * run rule (tp_rone_ir_bearing).  The reach is the r-one's range table
 * (power p emits a duty of (p + 1) / 512: 255 -> 2445 mm ... 80 -> 120 mm),
 * linear in the duty between its rows.
 */
#ifndef TRIPATROL_RONE_IRGEOM_H
#define TRIPATROL_RONE_IRGEOM_H

#include <stdint.h>

#define TP_IRGEOM_RX_AXIS0 22.5 /* receiver 0's axis, degrees */
#define TP_IRGEOM_TX_AXIS0 0.0  /* emitter 0's */
#define TP_IRGEOM_HALF 33.75    /* the default half-angle of both */

/* deg in (-180, 180]. */
double tp_irgeom_wrap(double deg);
/* Bit k set when element k (axis axis0 + 45 k degrees) lies within half
 * degrees of direction dir (degrees, in the robot's frame). */
uint8_t tp_irgeom_cone(double dir, double axis0, double half);
/* How far light of this duty (0..1 of the carrier's period) carries, mm. */
double tp_irgeom_reach_mm(double duty);
/* The duty the r-one emits at power p (1..255): (p + 1) / 512. */
double tp_irgeom_duty(unsigned power);
/* The range slots (bit s = slot s, as tp_rone_ir_msg.range_bits) whose
 * power reaches d mm. */
uint32_t tp_irgeom_range_bits(double d_mm);

#endif /* TRIPATROL_RONE_IRGEOM_H */
