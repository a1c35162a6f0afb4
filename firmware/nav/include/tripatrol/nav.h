/*
 * tripatrol/nav.h - the patroller's navigation: the core's move (cross
 * side (side_a, side_b) of triangle `from` into `to`, whose third corner
 * is `apex`) turned into wheel commands (tv mm/s, rv mrad/s), from what an
 * r-one senses and nothing else:
 *
 *   - the IR frames heard from the move's three corners: each frame's
 *     bearing (the IR driver's 16 directions, 256 binary units a turn),
 *     range (the range table's millimetres of the weakest slot heard), and
 *     the odometry heading when it was heard (tp_nav_hear);
 *   - odometry (tp_rone_pose: x, y mm, heading mrad, odometer mm);
 *   - the 8 bump bits of the bottom board (bit i: the sensor centred at
 *     22.5 + 45 i degrees counter-clockwise from forward).
 *
 * Pure C99 over the caller's tp_nav: no heap, no globals, no floats, no
 * blocking.  RAM: sizeof(tp_nav), under 100 bytes on the Cortex-M3.
 *
 * Filtering, as the r-one's neighbour system does it (facts: the
 * neighbour layer), once per frame: a 3-deep history vote (the newest
 * bearing is kept when it lies within 45 degrees of the one before or
 * 90 degrees of the one before that, else the one before), then an IIR
 * on the unit circle weighting the new value 75/100 (bearings) and 50/100
 * (range); a corner heard for the first time takes its raw values.
 * Per round (tp_nav_round) each corner's 4-round history of "heard"
 * shifts; a corner silent for 4 rounds is forgotten.  One difference:
 * the r-one filters bearings in the robot's frame, where a turn of the
 * robot looks like a move of every neighbour; here each frame's bearing
 * is first rotated by the odometry heading it was heard at, so the
 * filter runs in the odometry frame and a turn costs it nothing.
 *
 * The drive.  A and B are the filtered bearings of side_a and side_b, C
 * of the apex.  On the side of `from` the arc from A to B through the side
 * is under half a turn; its direction of travel (the sense) is fixed at
 * the move's first look.  The arc from A to B in that sense widens as the
 * robot nears the side, is half a turn on it and more past it.
 *   - CROSS (arc under half a turn + margin): aim at the side's middle,
 *     estimated from the two ranges (r_A u_A + r_B u_B), or along the
 *     arc's bisector when the ranges say nothing or the side is wide;
 *   - ENTER (past it): make for the triangle's middle, where no gap
 *     between consecutive corners is wide: aim away from each gap wider
 *     than 90 degrees, weighted by how much wider (the widest gap is the
 *     side the robot is nearest); along the arc's bisector, away from the
 *     side, while the apex is unheard.  Half the cruise speed through the
 *     side itself (the arc wider than 150 degrees) and once every gap is
 *     under 165 degrees, a quarter near another side (a gap to the apex
 *     over 160 degrees): the round's verdict comes late;
 *   - ARRIVED: the apex lies inside the arc, on the side expected (the
 *     three corners surround the robot), and each of the three gaps is at
 *     most cfg.arrive_gap: the robot is clear of every side, and side_a
 *     and side_b lie behind it within that angle.  A verdict on the
 *     robot's place, whatever its heading.  Or, inside with a margin, the
 *     apex is closer than TP_NAV_NEAR_MM or the robot bumped (into the
 *     apex, most likely): it stops there.
 *     (150 degrees, the default, and a bearing off by a whole IR
 *     direction still leave the robot inside `to`.)
 * Between rounds the heading is held on the last round's aim by odometry:
 * rv proportional to the heading error, tv falling linearly to 0 at 60
 * degrees of error (turning in place beyond).
 *
 * Recovery.
 *   - A bump: stop, back off cfg.back_mm at cfg.back_mms (backwards from
 *     a contact ahead, forwards from one behind; a new contact on the side
 *     it backs towards ends it early); on the way to the side, then aim
 *     cfg.reaim_deg away from the bumped side for the next rounds (past
 *     it, the aim for the middle already keeps clear, and an offset could
 *     take it over a side of the region).  More than cfg.max_bumps bumps
 *     in a move: give up.
 *   - A corner unheard for cfg.lost_rounds rounds (side_a or side_b, or
 *     all three past the side): stop and wait; the filters keep its last
 *     bearing, so the drive resumes once it is heard again.
 *   - The wrong triangle: past the side, a gap between the apex and a side
 *     corner wider than half a turn (plus a margin; the robot left `to`
 *     through another side) two rounds running (it stands still after
 *     the first): the move ends TP_MOVED_ELSEWHERE, and the core locates itself afresh
 *     (tripatrol/patroller.h, LOCATE without an expected triangle).
 *   - Too long: cfg.max_rounds rounds without arriving: TP_MOVED_GAVE_UP.
 * The result goes to the core as tp_inbox.moved (TP_MOVED_*, io.h).
 *
 * The pose: tp_nav_control and tp_nav_start read its heading and odometer
 * only (tp_rone_motor_heading gives just those on a robot).
 *
 * Use (a robot or the emulator's physics):
 *   tp_nav_init(&nav, &cfg);
 *   the core's move:            tp_nav_start(&nav, &move, &pose);
 *   every IR frame heard:       tp_nav_hear(&nav, id, bearing, flags, range_mm, heading);
 *   once a round, after those:  moved = tp_nav_round(&nav);  -> inbox.moved
 *   every motor period (16 ms): tp_nav_control(&nav, &pose, bumps, &tv, &rv);
 *                               then the motor driver's velocity command
 */
#ifndef TRIPATROL_NAV_H
#define TRIPATROL_NAV_H

#include <stdint.h>

#include "rone_motion.h"
#include "tripatrol/events.h"
#include "tripatrol/io.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Binary angles: 65536 a turn, counter-clockwise (tp_bearing << 8). */
#define TP_NAV_TURN 65536
/* whole degrees as binary units */
#define TP_NAV_DEG(d) ((int32_t)(d)*65536 / 360)

/* Frame flags (tp_nav_hear): the IR driver's "heard on all 8 receivers"
 * (TP_RONE_IR_F_NO_BEARING has this value). */
#define TP_NAV_F_NO_BEARING 0x01u

/* Apex range at which an arrival inside the triangle stops short of it
 * (the range table's 282 mm: slots 17-18). */
#define TP_NAV_NEAR_MM 282u

typedef struct tp_nav_cfg {
    int16_t cruise_mms;  /* forward speed towards the side (150) */
    int16_t back_mms;    /* backing off after a bump (100) */
    uint16_t back_mm;    /* how far (60) */
    uint16_t turn_gain;  /* rv = gain / 100 x heading error: 250 = 2.5 / s */
    uint16_t rv_max;     /* mrad/s (1500) */
    uint16_t arrive_gap; /* binary units: the widest gap allowed on arrival (150 deg) */
    uint8_t max_rounds;  /* a move's time-out (120 rounds: 60 s) */
    uint8_t lost_rounds; /* a corner unheard this long: wait (2) */
    uint8_t max_bumps;   /* bumps in one move before giving up (12) */
    uint8_t reaim_deg;   /* re-aim away from a bump (30) */
} tp_nav_cfg;

/* One corner of the move, as the filters see it. */
typedef struct tp_nav_corner {
    tp_robot_id id;    /* TP_ROBOT_NONE: free */
    uint8_t signal;    /* bit k: heard in the round k rounds before the last closed */
    uint8_t flags;     /* NAV_C_* (nav.c) */
    uint16_t hist[3];  /* raw bearings, odometry frame, newest first */
    uint16_t bearing;  /* filtered, odometry frame */
    uint16_t range_mm; /* filtered; 0: no range heard */
} tp_nav_corner;

enum tp_nav_state {
    TP_NAV_IDLE = 0,  /* no move: still */
    TP_NAV_DRIVE = 1, /* towards the side, or past it towards the apex */
    TP_NAV_WAIT = 2,  /* a corner unheard: still */
    TP_NAV_BACK = 3,  /* backing off a bump */
    TP_NAV_DONE = 4   /* the move ended: still, result to report */
};

typedef struct tp_nav_stats {
    uint16_t moves, arrived, elsewhere, gave_up;
    uint16_t bumps, waits; /* bumps felt, rounds spent waiting for a corner */
} tp_nav_stats;

typedef struct tp_nav {
    tp_nav_cfg cfg;
    tp_nav_corner c[3]; /* side_a, side_b, apex */
    uint8_t state;      /* tp_nav_state */
    int8_t sense;       /* +1: the arc from A to B through the side runs
                           counter-clockwise; -1 clockwise; 0 not yet known */
    uint8_t crossed;    /* past the side */
    uint8_t rounds;     /* rounds since the move began (saturating) */
    uint8_t bumps;      /* in this move */
    uint8_t astray;     /* rounds running with the apex outside the arc */
    uint8_t aim_rounds; /* rounds the re-aim offset still holds */
    uint8_t result;     /* TP_MOVED_* to report (state DONE) */
    uint8_t bumped;     /* bump bits that started the back-off */
    uint8_t inside;     /* the last round found the three corners around */
    int8_t back_dir;    /* backing off: -1 backwards (hit ahead), +1 forwards */
    uint16_t goal;      /* the heading to hold, odometry frame */
    int16_t aim;        /* the re-aim offset (binary units) */
    int16_t tv;         /* the forward speed of the drive */
    uint32_t back_from; /* odometer at the bump */
    tp_nav_stats stats;
} tp_nav;

void tp_nav_cfg_default(tp_nav_cfg *cfg);
void tp_nav_init(tp_nav *n, const tp_nav_cfg *cfg);

/* Begin the core's move at `pose` (a move under way is dropped).  The
 * filters of side_a and side_b carry over from the last move when they
 * were its corners (they are the corners of `from`). */
void tp_nav_start(tp_nav *n, const tp_move *m, const tp_rone_pose *pose);

/* One IR frame heard from robot `id` (any robot: frames of others than the
 * move's corners are ignored): its bearing (TP_NAV_F_NO_BEARING in flags:
 * none), its range in mm (0: none) and the odometry heading (mrad) when it
 * was heard.  In any state; cheap. */
void tp_nav_hear(tp_nav *n, tp_robot_id id, tp_bearing bearing, uint8_t flags, uint16_t range_mm,
                 int32_t heading_mrad);

/* Once a round, after the round's frames: TP_MOVED_NONE while moving or
 * idle; the end of the move once (TP_MOVED_THERE, TP_MOVED_ELSEWHERE,
 * TP_MOVED_GAVE_UP), for the core's tp_inbox.moved. */
uint8_t tp_nav_round(tp_nav *n);

/* Every motor period: the command for the motor driver (tv mm/s, rv
 * mrad/s, counter-clockwise positive). */
void tp_nav_control(tp_nav *n, const tp_rone_pose *pose, uint8_t bumps, int32_t *tv, int32_t *rv);

/* ---- angle arithmetic (binary units, 65536 a turn), for the tests ---------- */
/* atan2(y, x) as a binary angle (0 for 0, 0), error under 0.01 degree. */
uint16_t tp_nav_atan2(int32_t y, int32_t x);
/* a - b in -32768..32767. */
int32_t tp_nav_sdiff(uint16_t a, uint16_t b);
/* The r-one's angle IIR: alpha / 100 of `now`, the rest of `avg`, on the
 * unit circle. */
uint16_t tp_nav_iir_angle(uint16_t avg, uint16_t now, int32_t alpha);
/* The r-one's history vote over h[0] (newest), h[1], h[2]. */
uint16_t tp_nav_vote(const uint16_t h[3]);
/* An odometry heading (mrad, -3142..3142) as a binary angle. */
uint16_t tp_nav_heading(int32_t theta_mrad);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_NAV_H */
