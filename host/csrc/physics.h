/*
 * physics.h - the emulator's physical world (host only, doubles): the
 * patrollers as r-one bodies driven by the navigation controller
 * (firmware/nav), the mapping robots as discs at their positions, IR as
 * the r-one has it.  world.c calls it through five hooks when tp_world.phys
 * is set (tp_phys_place, tp_phys_slot, tp_phys_start, tp_phys_hear, and
 * the move's end through tp_wpat.moved); without it, nothing here runs.
 *
 * A body (tp_pbody) is a 10 cm disc on two wheels 78 mm apart.  Every
 * motor period (16 ms) the bridges' inputs of the last period drive each
 * wheel's motor (rone_plant.h), the wheels' mean speed and their
 * difference move the body (midpoint heading), the body is stopped at
 * every disc it would enter (it slides along it: the wheels keep turning
 * and slip, so odometry drifts from the truth there), the bump sensor
 * facing each contact is set (sensor i covers 45 i .. 45 (i + 1) degrees
 * counter-clockwise from forward), the wheels' travel becomes encoder
 * counts (62.5 um each), and the robot's own controller and odometry
 * (rone_motion.h: tp_rone_motion_step) turn them into the next period's
 * bridge inputs.  The navigation's command goes in as the motor driver
 * takes it (tp_rone_mix, then the wheels' goals).
 *
 * IR (tp_phys_ir).  A receiver hears a sender when the sender lies in the
 * cone of one of its receivers, one of the sender's emitters faces it
 * (rone_irgeom.h: 33.75 degree half-angles, the 16 directions) and the
 * frame's full power (255: 2445 mm) reaches it; the receivers that see it
 * give the bearing, the emitters the orientation, the slots whose power
 * reaches the distance the range (all through the IR driver's own rules:
 * tp_rone_ir_bearing, tp_rone_ir_orientation, tp_rone_ir_range_mm).  Not
 * modelled: occlusion by a third robot, reflections, the receivers'
 * analogue edge (a hard cone and range here), collisions of frames (the
 * world's loss stands for them).
 *
 * In the world (tp_phys).  Time is physical: a slot is slot_us of it (a
 * round, 500 ms, over the world's slots per round); every slot each
 * patroller drives for as many motor periods as fit.  At each of its
 * rounds, the IR messages the world delivered to it (its range, its loss)
 * pass through the geometry above: those it cannot hear are dropped, the
 * others get the bearing its receivers give, and each goes to its
 * navigation, which then decides (tp_nav_round); a move that ends is
 * reported to the core (tp_wpat.moved = TP_MOVED_*), logged as an arrival
 * in the triangle the body's centre is in, and recorded (tp_phys_move:
 * duration, path, straight distance, turn).  Faults (per patroller round,
 * while a move is under way): a phantom bump (p_bump: one bump sensor
 * fires for one period), a corner of the move falling silent (p_lose: for
 * lose_rounds rounds its frames are dropped before the core or the
 * navigation hear them).  Every round the body's centre is located; a
 * round outside every triangle is counted (outside_rounds).
 *
 * Mapping robots are obstacles whether alive or not; patrollers are
 * obstacles to each other while alive.  The caller (sim/physics.py) owns
 * every array; nothing here allocates.
 */
#ifndef TRIPATROL_PHYSICS_H
#define TRIPATROL_PHYSICS_H

#include <stddef.h>
#include <stdint.h>

#include "rone_ir.h"
#include "rone_motion.h"
#include "rone_plant.h"
#include "tripatrol/io.h"
#include "tripatrol/nav.h"

#define TP_PHYS_PERIOD_US ((int64_t)TP_RONE_PERIOD_MS * 1000)
#define TP_PHYS_BODY_R_MM 50.0 /* an r-one: a 10 cm disc */
#define TP_PHYS_NEAR_MAX 64    /* discs one body may touch within a slot */

/* ---- a body ----------------------------------------------------------------- */
typedef struct tp_pbody {
    double x, y, th;         /* mm, mm, rad (counter-clockwise from x): the truth */
    tp_plant_wheel wheel[2]; /* left, right */
    long counts[2];          /* encoder counts emitted */
    tp_rone_motion motion;   /* the robot's controller and odometry */
    tp_rone_lines lines[2];  /* the bridges' inputs now */
    uint8_t bumps;           /* the bump sensors now */
    uint8_t phantom;         /* a bump sensor to fire at the next period */
    double path_mm;          /* distance the centre travelled */
} tp_pbody;

void tp_pbody_init(tp_pbody *b, double x_mm, double y_mm, double th);
/* The motor driver's velocity command (tp_rone_motor_velocity's arithmetic). */
void tp_pbody_command(tp_pbody *b, int32_t tv_mms, int32_t rv_mrads);
/* One motor period among discs of radius r_mm (centres ox, oy in mm; the
 * body's own radius is TP_PHYS_BODY_R_MM). */
void tp_pbody_period(tp_pbody *b, const double *ox, const double *oy, int n, double r_mm);
/* What odometry says. */
void tp_pbody_pose(const tp_pbody *b, tp_rone_pose *p);

/* ---- IR ------------------------------------------------------------------- */
typedef struct tp_phys_heard {
    uint8_t receivers, emitters, flags; /* flags: TP_RONE_IR_F_NO_BEARING, _NO_ORIENTATION */
    uint32_t range_bits;
    tp_bearing bearing, orientation;
    uint16_t range_mm;
} tp_phys_heard;

/* A receiver at (rx, ry) heading rth hears a sender at (sx, sy) heading
 * sth (mm, rad): 1 and *h, or 0 (out of reach or of every cone). */
int tp_phys_ir(double rx, double ry, double rth, double sx, double sy, double sth, double rx_half,
               double tx_half, tp_phys_heard *h);

/* ---- the world's patrollers ---------------------------------------------------- */
typedef struct tp_phys_pat {
    tp_pbody body;
    tp_nav nav;
    tp_move move;
    int64_t us;         /* simulated time owed to it (us) */
    int64_t start_slot; /* of the move under way */
    double start_path_mm, start_x, start_y, start_th;
    uint16_t start_bumps, start_waits; /* the navigation's counters then */
    uint8_t moving;
    uint8_t lost_left; /* rounds the lost corner stays silent */
    tp_robot_id lost_id;
    tp_rone_pose pose; /* what the last motor period's command was for
                             (a move starts from it: as on a robot) */
} tp_phys_pat;

/* One move, from the core's order to the navigation's verdict. */
typedef struct tp_phys_move {
    int64_t start_slot, end_slot;
    int32_t patroller, from, to;
    int32_t ended; /* the triangle the body stopped in, -1 outside all */
    uint8_t how;   /* TP_MOVED_* */
    uint8_t pad;
    uint16_t bumps, waits; /* felt, and rounds waiting for a corner */
    double path_mm;        /* driven by the centre */
    double dist_mm;        /* from start to end, straight */
    double turn_rad;       /* between the start heading and the start-to-end line, 0..pi */
} tp_phys_move;

/* A patroller's body, sampled. */
typedef struct tp_phys_sample {
    int64_t slot;
    int32_t patroller;
    int32_t pad;
    double x, y, th; /* metres, metres, rad */
} tp_phys_sample;

typedef struct tp_phys_counters {
    uint64_t periods;        /* motor periods simulated */
    uint64_t bumps;          /* periods with a contact */
    uint64_t phantom_bumps;  /* faults injected */
    uint64_t lost_frames;    /* frames dropped by the lost-corner fault */
    uint64_t unseen;         /* frames delivered but out of the IR's reach or cones */
    uint64_t outside_rounds; /* patroller rounds with the centre outside every triangle */
    uint64_t mislocated;     /* arrivals (THERE) whose centre is not in `to` */
    uint64_t moves_dropped, path_dropped; /* logs full */
    uint64_t near_full;                   /* discs beyond TP_PHYS_NEAR_MAX near a body */
} tp_phys_counters;

typedef struct tp_phys {
    tp_phys_pat *pats;     /* max_pat */
    const uint16_t *ids;   /* robot id by robot index (n_bots) */
    const int32_t *vt_off; /* n_map + 1: the triangles around each mapping robot (CSR) */
    const int32_t *vt_tri;
    tp_nav_cfg nav;          /* every patroller's */
    double rx_half, tx_half; /* degrees */
    int64_t slot_us;         /* physical time of a slot */
    uint32_t p_bump, p_lose; /* per patroller round while moving, * 2^32 */
    uint8_t lose_rounds;
    uint64_t rng;
    tp_phys_move *moves; /* the log of moves (the caller drains it) */
    int64_t moves_cap, moves_len;
    tp_phys_sample *path; /* bodies sampled every path_every slots (0: none) */
    int64_t path_cap, path_len;
    int32_t path_every;
    tp_phys_counters c;
    /* External patrollers (QEMU images, sim/qemu.py): their own
     * navigation is given what the world's copy of it is given, every
     * frame heard (ext_heard) and every motor period (ext_drive, with the
     * world's command to compare), while the world drives the body with
     * its copy.  NULL: none. */
    void (*ext_heard)(void *ctx, int32_t p, uint16_t id, uint8_t bearing, uint8_t flags,
                      uint16_t range_mm, int32_t heading_mrad);
    void (*ext_drive)(void *ctx, int32_t p, int32_t theta_mrad, uint32_t odometer_mm, uint8_t bumps,
                      int32_t tv, int32_t rv);
    void *ext_ctx;
} tp_phys;

struct tp_world;
struct tp_rx;

/* The hooks (world.c). */
void tp_phys_place(struct tp_world *w, int32_t p);
void tp_phys_slot(struct tp_world *w);
void tp_phys_start(struct tp_world *w, int32_t p, const tp_move *m);
/* The patroller's IR messages rx[0..n) of the round (the world's
 * deliveries): filtered in place; returns how many remain.  Then the
 * navigation's round. */
uint16_t tp_phys_hear(struct tp_world *w, int32_t p, struct tp_rx *rx, uint16_t n);

/* The triangle whose interior or edge holds (x, y) (metres), or -1. */
int32_t tp_phys_locate(const struct tp_world *w, double x, double y);

size_t tp_phys_pat_size(void);

#endif /* TRIPATROL_PHYSICS_H */
