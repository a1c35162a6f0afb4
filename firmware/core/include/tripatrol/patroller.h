/*
 * tripatrol/patroller.h - the patrolling robot's side.
 *
 * A patroller runs the same core with role TP_ROLE_PATROLLER.  Its cycle:
 *
 *   LOCATE      work out the triangle it stands in: after a move, the
 *               triangle the reply named once its three corners are heard
 *               (or after locate_wait rounds, trusting the reply); without
 *               one (at start, after NOT_OWNER or giving up), among the
 *               VALID announced triangles whose three corners it heard in
 *               the last TP_LOCATE_FRESH rounds: the one it believes it is
 *               in, else the one whose corners' bearings surround it (no
 *               gap of more than half a turn), else the smallest id.  Then
 *               it asks the owner (REQUEST with its sequence number,
 *               carrying the arrival to record while one is pending).
 *   WAIT_REPLY  a reply with its (seq, triangle, owner) -> OK: call the
 *               HAL's move and go MOVING; NO_EXIT, BUSY or NOT_ALIVE:
 *               BACKOFF (then ask about the same triangle again); NOT_OWNER:
 *               LOCATE afresh.  The seq advances only past a decision (OK,
 *               NO_EXIT); after a refusal the next request keeps it, so a
 *               copy of the refused request that an owner accepts later is
 *               still the one decision.  No reply within reply_timeout
 *               rounds: resend the same request (same seq, so the owner
 *               answers it again instead of deciding again), up to
 *               max_retries times, then LOCATE afresh keeping the seq.
 *   MOVING      until the platform reports the move done (tp_inbox.moved);
 *               then LOCATE with the arrival pending: in the triangle
 *               asked for, or, when the platform says it ended elsewhere
 *               or gave up, afresh (event TP_EV_ASTRAY).
 *   BACKOFF     wait `backoff` rounds, then LOCATE (same triangle preferred).
 *
 * The start counts as an arrival (from no triangle), as the kernel counts
 * the start vertex as visited at t = 0.
 */
#ifndef TRIPATROL_PATROLLER_H
#define TRIPATROL_PATROLLER_H

#include "tripatrol/events.h"
#include "tripatrol/io.h"
#include "tripatrol/neighbours.h"
#include "tripatrol/nodecfg.h"
#include "tripatrol/triangles.h"
#include "tripatrol/types.h"
#include "tripatrol/wire.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Locating by announced triangles uses corners heard this recently. */
#define TP_LOCATE_FRESH 2

/* The states (enum tp_pat_state: TP_PAT_LOCATE, WAIT_REPLY, MOVING,
 * BACKOFF) are protocol/records.json's patroller_state: proto_core.h. */

typedef struct tp_patroller {
    tp_tri_id cur;    /* triangle asked about (LOCATE: last known) */
    tp_tri_id from;   /* triangle of the pending arrival's origin */
    tp_tri_id expect; /* triangle the last reply sent it to */
    tp_robot_id cur_owner, expect_owner;
    tp_robot_id expect_v[3]; /* corners of `expect` */
    tp_move move;            /* the last move asked for */
    uint8_t state;           /* tp_pat_state */
    uint8_t seq;             /* sequence number of the current request */
    uint8_t arrived;         /* an arrival is still to be recorded */
    uint8_t since;           /* rounds since that arrival */
    uint8_t wait;            /* rounds in the current state / since the last send */
    uint8_t tries;           /* resends of the current request */
    uint8_t has_expect;
    uint8_t last_status; /* status of the last reply */
} tp_patroller;

/* What the patroller side works on: its state, the tables it reads, the
 * configuration and the round's io. */
typedef struct tp_patrol_walk {
    tp_patroller *pat;
    const tp_tri_table *tris;
    const tp_nbr_table *nbrs;
    const tp_node_cfg *cfg;
    tp_io *io;
} tp_patrol_walk;

void tp_patroller_init(tp_patroller *p);

/* 1 when `r` answers the request this patroller is waiting for. */
int tp_patroller_match(const tp_patrol_walk *w, const tp_reply *r);

/* One round of the patroller: `reply` is the matching reply heard this
 * round (or NULL), `moved` the platform's "move done" (TP_MOVED_*, io.h:
 * ELSEWHERE and GAVE_UP send it to LOCATE afresh, with the arrival still
 * to be recorded wherever it finds itself). */
void tp_patroller_round(tp_patrol_walk *w, const tp_reply *reply, int moved);

/* Which triangle the patroller stands in (see above), or TP_TRI_NONE;
 * *owner gets its owner.  `now` is the round.  Reads only. */
tp_tri_id tp_patroller_locate(const tp_patroller *p, const tp_tri_table *t, const tp_nbr_table *nb,
                              tp_time now, tp_robot_id *owner);

/* 1 when three bearings surround the observer: no gap between consecutive
 * bearings exceeds half a turn (128 units). */
int tp_bearings_surround(tp_bearing a, tp_bearing b, tp_bearing c);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_PATROLLER_H */
