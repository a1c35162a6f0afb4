/*
 * tripatrol/triangles.h - the triangles a robot knows, and who owns them.
 *
 * One table of TP_TRI_MAX records.  Slots 0..n_owned-1 hold the triangles
 * this robot owns, entered at deployment (tp_node_add_owned_triangle) and
 * never moved; the rest is learned from neighbour-of-neighbour data: every
 * owner announces the triangles it owns with their corners (OWNER message),
 * so a robot hearing its neighbour o say "I own t with corners a, b"
 * learns that o's neighbours a and b close a triangle with o.
 *
 * What is kept:
 *   mapping robot  every triangle it is a corner of (MEMBER), and every
 *                  triangle across a side of one it owns (it needs their
 *                  state for vertex policies and their ids as candidates);
 *   patroller      every triangle announced by a robot it hears.
 *
 * A learned record is VALID (alive, usable) while its owner is an alive
 * neighbour whose current claims version (from its beacons) is the one
 * the record was announced with, and, when this robot is a corner, while
 * the other corners are alive neighbours.  An owned triangle is VALID while
 * its two other corners are alive neighbours.  So a triangle whose robot
 * went silent stops being VALID at each of its corners within the
 * neighbour timeout, and at the owners of adjacent triangles one round
 * later (the owner bumps its version).
 *
 * Overflow rule: a new record takes a free slot, else the slot of the first
 * learned record that is not VALID, else it is refused (counted).
 */
#ifndef TRIPATROL_TRIANGLES_H
#define TRIPATROL_TRIANGLES_H

#include "tripatrol/config.h"
#include "tripatrol/idmatch.h"
#include "tripatrol/neighbours.h"
#include "tripatrol/types.h"
#include "tripatrol/wire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TP_TRI_OWNED 0x01u  /* this robot owns it (deployment) */
#define TP_TRI_VALID 0x02u  /* alive as far as this robot can tell */
#define TP_TRI_NEVER 0x04u  /* never visited: `stamp` means nothing */
#define TP_TRI_MEMBER 0x08u /* this robot is one of its corners */
#define TP_TRI_AHEAD \
    0x10u /* learned record running ahead of its owner's word:
                               this robot sent a patroller there (see
                               tp_tri_predict_visit) */

/* Rounds a predicted visit is kept against older announcements. */
#define TP_AHEAD_MAX 64u

/* Slot i of the table; its id is id[i] of the table (kept apart for
 * tp_idmatch32). */
typedef struct tp_tri {
    tp_robot_id v[3]; /* corners: v[0] the owner, v[1] < v[2] */
    tp_time stamp;    /* last visit, on this robot's clock */
    tp_count visits;
    uint8_t ver;   /* learned: the owner's claims version it came with */
    uint8_t flags; /* TP_TRI_* */
} tp_tri;

#define TP_TRI_ID_SLOTS TP_IDMATCH_PAD(TP_TRI_MAX)

typedef struct tp_tri_table {
    tp_tri_id id[TP_TRI_ID_SLOTS]; /* of slot i; TP_TRI_NONE from n on */
    tp_tri e[TP_TRI_MAX];
    uint8_t n;       /* e[0..n) in use */
    uint8_t n_owned; /* e[0..n_owned) are owned */
} tp_tri_table;

enum tp_tri_learn_result {
    TP_TRI_SAME = 0,      /* known, same claim: state refreshed */
    TP_TRI_CHANGED = 1,   /* new record or a changed claim: validity to recompute */
    TP_TRI_IGNORED = 2,   /* not a triangle this robot keeps */
    TP_TRI_OVERFLOW = 3,  /* no room (overflow rule) */
    TP_TRI_CONFLICT = 4,  /* claims an owned triangle, or a valid one of another owner */
    TP_TRI_IMPOSSIBLE = 5 /* names this robot with corners that are not its sides */
};

void tp_tri_init(tp_tri_table *t);

/* Deployment: this robot `self` owns triangle `id` with other corners a, b.
 * Returns the slot, or -1 (full, or learned records exist already), -2 (id
 * known already). */
int tp_tri_add_owned(tp_tri_table *t, tp_tri_id id, tp_robot_id self, tp_robot_id a, tp_robot_id b);

/* Slot of triangle `id`, or -1 (inline: every record heard is looked up;
 * a build for size calls one copy, triangles.c, as tp_nbr_find). */
static inline int tp_tri_find_inline(const tp_tri_table *t, tp_tri_id id)
{
    return tp_idmatch_first(tp_idmatch32(t->id, TP_TRI_ID_SLOTS, id), t->n);
}
#ifdef __OPTIMIZE_SIZE__
int tp_tri_find(const tp_tri_table *t, tp_tri_id id);
#else
static inline int tp_tri_find(const tp_tri_table *t, tp_tri_id id)
{
    return tp_tri_find_inline(t, id);
}
#endif

/* 1 when record `r` has corner `v`. */
static inline int tp_tri_has(const tp_tri *r, tp_robot_id v)
{
    return r->v[0] == v || r->v[1] == v || r->v[2] == v;
}

/* The two corners of side k of a triangle: side k is opposite corner v[k]. */
static inline void tp_tri_side(const tp_tri *r, int k, tp_robot_id *x, tp_robot_id *y)
{
    *x = r->v[k == 0 ? 1 : 0];
    *y = r->v[k == 2 ? 1 : 2];
}

/* The side of `r` shared with `s` (both corners in common), or -1. */
int tp_tri_shared_side(const tp_tri *r, const tp_tri *s);
/* Slot of the VALID triangle across side s of slot k (the smallest id if
 * several), or -1. */
int tp_tri_across(const tp_tri_table *t, int k, int s);

/* Judge one announced record of owner `owner` without changing anything:
 * TP_TRI_SAME (acceptable), TP_TRI_IGNORED, TP_TRI_IMPOSSIBLE or
 * TP_TRI_CONFLICT.  `self` and `role` are this robot's; `nbrs` says which
 * robots are its sides. */
int tp_tri_check(const tp_tri_table *t, const tp_nbr_table *nbrs, tp_robot_id self, uint8_t role,
                 tp_robot_id owner, const tp_owner_rec *r);

/* Judge the n records `rec` of one owner message from `owner` as
 * tp_tri_check does, each against the table as it is: res[i] gets record
 * i's verdict and known[i] the slot of a record kept already with its id,
 * owner and corners (-1 when there is none or the verdict is not
 * TP_TRI_SAME), which tp_tri_learn_judged takes.  Returns the first
 * verdict that drops the message (TP_TRI_IMPOSSIBLE or TP_TRI_CONFLICT;
 * the records after it are not judged), else TP_TRI_SAME.  One call per
 * message: every owner message a robot hears is judged. */
int tp_tri_judge_msg(const tp_tri_table *t, const tp_nbr_table *nbrs, tp_robot_id self,
                     uint8_t role, tp_robot_id owner, const tp_owner_rec *rec, int n, int *res,
                     int *known);

/* Learn one announced record of owner `owner` (claims version `ver`),
 * heard in round `now` (the age is converted to this robot's clock,
 * assuming the message was sent in the previous round).  `self` and
 * `role` are this robot's; `nbrs` says which robots are sides. */
int tp_tri_learn(tp_tri_table *t, const tp_nbr_table *nbrs, tp_robot_id self, uint8_t role,
                 tp_robot_id owner, uint8_t ver, const tp_owner_rec *r, tp_time now);

/* tp_tri_learn of a record tp_tri_judge_msg found TP_TRI_SAME, `known` as
 * it gave it, on the table as it judged it: no lookup or check twice.  The
 * table may have been learnt into since only by tp_tri_learn* calls that
 * did not return TP_TRI_CHANGED (they change no id, corner, VALID or
 * OWNED flag, which is all a verdict or `known` depends on). */
int tp_tri_learn_judged(tp_tri_table *t, tp_robot_id self, tp_robot_id owner, uint8_t ver,
                        const tp_owner_rec *r, tp_time now, int known);

/* Forget every learned record owned by `owner`.  Returns how many. */
/* A patroller was just sent into learned triangle `id`: count the visit in
 * this robot's copy now (stamp = now, visits + 1), as the kernel counts it
 * at the move, instead of waiting for the owner to record the arrival and
 * announce it.  Without this, a second patroller served here before that
 * announcement sees the old state and follows the first one into the same
 * triangle (measured: LRV-v with several patrollers herded and lost its
 * speedup).  Announcements older than the prediction do not undo it; the
 * owner's own record of the arrival replaces it.  Owned triangles are left
 * alone: their arrival is recorded here, and counting it twice would be wrong. */
void tp_tri_predict_visit(tp_tri_table *t, tp_tri_id id, tp_time now);

int tp_tri_purge_owner(tp_tri_table *t, tp_robot_id owner);

/* Recompute every VALID flag from the neighbour table.  Returns the bit
 * mask of owned slots that are VALID afterwards. */
uint32_t tp_tri_refresh(tp_tri_table *t, const tp_nbr_table *nbrs, tp_robot_id self);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_TRIANGLES_H */
