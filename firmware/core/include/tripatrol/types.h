/*
 * tripatrol/types.h - the scalar types of the firmware core and their
 * wrap-safe arithmetic.
 *
 * Robot ids are 16 bits.  The r-one's id is the last byte of its MAC
 * address: that is the case id < 256, and the IR beacon spends 2 of its 6
 * payload bytes on the id either way; 16 bits let one emulator process hold
 * 100,000 robots.  0xFFFF means "no robot".
 *
 * Triangle ids are the deployment's global triangle numbers (the index in
 * the environment file), 32-bit in state and 24-bit on the wire, so that
 * triangles are compared and tie-broken exactly as the graph kernel breaks
 * ties between dual vertices.  0xFFFFFF means "no triangle".
 *
 * Times are 16-bit round numbers on the robot's own clock (no global clock
 * exists); counts are 16-bit.  Both wrap; see TP_AGE_CAP and policy.h
 * (tp_counter_from16) for the rule that keeps decisions identical to
 * unbounded counters.
 */
#ifndef TRIPATROL_TYPES_H
#define TRIPATROL_TYPES_H

#include <stdint.h>

/* TP_ROBOT_NONE, TP_TRI_NONE, TP_TRI_ID_MAX, TP_AGE_CAP, TP_AGE_NEVER, enum
 * tp_role and enum tp_chan: protocol/messages.json, tether.json */
#include "tripatrol/proto_core.h"

typedef uint16_t tp_robot_id;
typedef uint32_t tp_tri_id;
typedef uint16_t tp_time;  /* a round number, modulo 2^16 */
typedef uint16_t tp_count; /* a visit or use count, modulo 2^16 */

/* TP_ROBOT_NONE: no robot; TP_TRI_NONE: the wire's "no triangle";
 * TP_TRI_ID_MAX: the largest usable triangle id.
 *
 * Roles (enum tp_role): TP_ROLE_MAPPING, stationary at a vertex of the
 * triangulation; TP_ROLE_PATROLLER, mobile from triangle to triangle.
 * Channels (enum tp_chan): TP_CHAN_IR, the IR beacon (payload <=
 * TP_IR_PAYLOAD_MAX, with a bearing); TP_CHAN_RADIO, the radio broadcast
 * (<= TP_RADIO_PAYLOAD_MAX data bytes). */

/* Bearings are binary angles: 256 units = one turn, counter-clockwise from
 * the receiving robot's heading (the r-one reports the bearing of each IR
 * message from its 8 receivers; finer hardware just fills more bits). */
typedef uint8_t tp_bearing;

/* Ages (now - then) above TP_AGE_CAP rounds are clamped to it: the core
 * visits every stored time at least once per TP_SWEEP_PERIOD *
 * (TP_TRI_MAX + TP_CACHE_MAX) rounds (1,792 by default, far below the
 * 2^16 - TP_AGE_CAP = 16,384 allowed) and clamps it, so no stored time
 * ever gets 2^16 rounds old and wraps back to looking recent.  LRV decisions equal those of unbounded
 * times as long as every compared age is at most TP_AGE_CAP (13.6 hours of
 * 1 s rounds, 6.8 hours of the r-one's 500 ms rounds); older times compare
 * equal (ties go to the smallest triangle id).  (TP_AGE_NEVER is the wire's
 * "never".) */
/* Rounds between two steps of that sweep (one slot per step). */
#define TP_SWEEP_PERIOD 64u

/* Rounds from `then` to `now` on a 16-bit clock (exact for true ages below
 * 2^16, which the clamping above guarantees for stored times). */
static inline uint16_t tp_age16(tp_time now, tp_time then)
{
    return (uint16_t)(now - then);
}

/* Serial-number difference a - b of two 16-bit values, in -32768..32767:
 * exact whenever the unbounded values differ by less than 2^15.  Written
 * without the implementation-defined uint16 -> int16 conversion. */
static inline int32_t tp_serial16(uint16_t a, uint16_t b)
{
    uint16_t d = (uint16_t)(a - b);
    return d < 0x8000u ? (int32_t)d : (int32_t)d - 0x10000;
}

/* Saturating 8-bit increment (timers that count rounds). */
static inline uint8_t tp_sat_inc8(uint8_t x)
{
    return x == 0xFFu ? x : (uint8_t)(x + 1u);
}

#endif /* TRIPATROL_TYPES_H */
