/*
 * tripatrol/patrol.h - the owner's side of patrolling.
 *
 * The owner of a triangle T keeps T's last-visit time and visit count (in
 * T's record, triangles.h) and, for each side of T, its copy of the dual
 * edge to the triangle across: last-use time and use count (each dual edge
 * has two owners and each keeps a copy, as the paper describes; both are
 * updated on every crossing, the one at the origin when it decides, the one
 * at the destination when the arrival is reported).
 *
 * Serving a request of patroller p standing in T (tp_patrol_serve):
 *   1. T not owned: refused (NOT_OWNER), no change;
 *   2. the same (p, seq, T) as the cached last reply to p, within
 *      cache_ttl rounds: the cached reply is sent again, nothing changes (a
 *      retry after a lost reply neither double-counts nor decides twice),
 *      even if T has died since;
 *   3. both other corners of T silent: refused (NOT_ALIVE); no room in the
 *      reply cache: refused (BUSY); no change.  A T that lost one corner is
 *      no candidate for anyone (it is not VALID), but a patroller caught in
 *      it is still served, so it can leave across the side between the two
 *      live corners (the only triangle across that is still VALID);
 *   4. otherwise: if the request carries an arrival, it is recorded (T's
 *      visit time and count, and the edge copy of the side shared with the
 *      triangle p came from); then the next triangle is chosen with the
 *      configured policy among the VALID triangles across T's sides,
 *      offered in increasing global triangle id to tp_choice_offer (ties go
 *      to the smallest id, as in the kernel); the edge copy of that side is
 *      stamped and counted; the reply names the triangle, its owner, the
 *      side to cross and the far corner, and is cached for p (NO_EXIT when
 *      there is no candidate: the arrival still counts).
 * Requests heard in one round are served in increasing patroller id.
 *
 * Cache rule: one entry per patroller (its last decision).  A new patroller
 * takes a free or expired entry, else the oldest entry older than
 * cache_hold rounds (counted in cache_evicted), else it is refused BUSY
 * (nothing recorded; it asks again after a back-off).
 *
 * Times: an arrival is stamped now - 1 - since (the request left the
 * patroller one round ago, `since` rounds after it arrived); a decision is
 * stamped now.  So a departure is always stamped after the arrival it
 * follows, as in the kernel where step t's arrival precedes step t+1's
 * departure.
 */
#ifndef TRIPATROL_PATROL_H
#define TRIPATROL_PATROL_H

#include "tripatrol/config.h"
#include "tripatrol/io.h"
#include "tripatrol/neighbours.h"
#include "tripatrol/nodecfg.h"
#include "tripatrol/policy.h"
#include "tripatrol/triangles.h"
#include "tripatrol/types.h"
#include "tripatrol/wire.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One copy of a dual edge. */
typedef struct tp_edge {
    tp_time stamp; /* last use (meaningless while never used) */
    tp_count uses;
} tp_edge;

/* Owner-only state of an owned triangle (tp_node.own[k] goes with the
 * triangle record in slot k). */
typedef struct tp_owned {
    tp_edge edge[3]; /* side k: opposite corner v[k] of the triangle */
    uint8_t never;   /* bit k: edge k never used */
    uint8_t rotor;   /* rotor-router pointer into the sorted candidates */
    uint8_t pub;     /* rounds its state is still to be published */
    uint8_t pad;
} tp_owned;

/* The last reply sent to one patroller. */
typedef struct tp_cache {
    tp_tri_id tri, next;
    tp_robot_id patroller, next_owner, side_a, side_b, apex;
    tp_time stamp; /* round of the decision */
    uint8_t seq, status, used, pad;
} tp_cache;

/* A decision, as tp_patrol_decide computes it. */
typedef struct tp_decision {
    uint8_t status; /* TP_REPLY_OK or TP_REPLY_NO_EXIT */
    uint8_t side;   /* side of the triangle to cross */
    uint8_t n_cand; /* candidates considered */
    tp_tri_id next;
    tp_robot_id next_owner, side_a, side_b, apex;
    tp_tri_id cand[3]; /* the candidates, in increasing id */
} tp_decision;

/* The owner side's timers, kept with the robot's hot header. */
typedef struct tp_owner_sched {
    uint8_t announce_in; /* rounds until the next full announce */
    uint8_t sweep;       /* wrap-clamp sweep position */
    uint8_t sweep_in;    /* rounds until the sweep's next slot */
    uint8_t pub_pending; /* some own[k].pub > 0 */
} tp_owner_sched;

/* What the owner side works on in one round: its own state (own, cache,
 * sched), the tables it reads and stamps, the generator of the random
 * policy, the configuration, the robot's claims version and the round's io.
 * The node builds it; tests may build one over their own tables. */
typedef struct tp_patrol {
    tp_owned *own;   /* TP_OWNED_MAX, slot k with triangle slot k */
    tp_cache *cache; /* TP_CACHE_MAX */
    tp_owner_sched *sched;
    tp_tri_table *tris;
    const tp_nbr_table *nbrs;
    tp_rng *rng;
    const tp_node_cfg *cfg;
    uint8_t ver;
    tp_io *io;
} tp_patrol;

/* Serve one request (addressed to this robot); may send a reply. */
void tp_patrol_serve(tp_patrol *pa, const tp_request *q);

/* Choose where a patroller in owned slot k goes next, without changing any
 * state except the rotor pointer and the random generator (which a real
 * decision advances).  For tests and for tp_patrol_serve. */
void tp_patrol_decide(tp_patrol *pa, int k, tp_decision *d);

/* Record an arrival in owned slot k from triangle `from` (or TP_TRI_NONE),
 * `since` rounds after it happened plus one round of latency. */
void tp_patrol_arrival(tp_patrol *pa, int k, tp_tri_id from, uint8_t since);

/* Send this round's owner-state messages (budget permitting). */
void tp_patrol_publish(tp_patrol *pa);

/* Wrap-safety sweep: clamp the stored times of one slot per round. */
void tp_patrol_sweep(tp_patrol *pa);

/* Someone (re)appeared: publish every owned triangle soon. */
void tp_patrol_republish(tp_patrol *pa);

/* The owned triangles alive are now `mask` (bit k: slot k), which changed
 * the claims version: publish the alive ones publish_repeat times. */
void tp_patrol_claims_changed(tp_patrol *pa, uint32_t mask);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_PATROL_H */
