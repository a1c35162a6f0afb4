/*
 * tripatrol/node.h - one robot: its whole state and the round step.
 *
 * Every robot (mapping or patrolling) is one tp_node that the caller
 * provides; the core allocates nothing, owns no globals, never blocks and
 * uses no floating point.  Use:
 *
 *   tp_node_cfg cfg;
 *   tp_node_cfg_default(&cfg, my_id, TP_ROLE_MAPPING);
 *   cfg.policy = TP_POLICY_LFV_E;
 *   tp_node_init(&node, &cfg);
 *   tp_node_add_neighbour(&node, id);               deployment: the sides
 *   tp_node_add_owned_triangle(&node, tri, a, b, c); deployment: owned triangles
 *   every round:
 *     tp_node_step(&node, &inbox, &outbox);
 *     send outbox.ir (IR beacon) and outbox.radio[i] (radio packets)
 *
 * The deployment hands over what the triangulation algorithm leaves each
 * robot with: its triangulation neighbours and the triangles it owns, by
 * global triangle id.  Everything else (which triangles it is a corner of,
 * which triangle lies across each side of an owned one, their owners and
 * state) is learned from the neighbours' messages, and forgotten when they
 * fall silent.
 *
 * A round: the inbox holds the messages heard since the last round (IR
 * ones with their bearing); the outbox receives this round's IR beacon, at
 * most TP_RADIO_TX_MAX radio packets, and for a patroller a move to make.
 * Rounds need not be synchronised across robots: each node counts its own.
 */
#ifndef TRIPATROL_NODE_H
#define TRIPATROL_NODE_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/config.h"
#include "tripatrol/events.h"
#include "tripatrol/io.h"
#include "tripatrol/neighbours.h"
#include "tripatrol/nodecfg.h"
#include "tripatrol/patrol.h"
#include "tripatrol/patroller.h"
#include "tripatrol/policy.h"
#include "tripatrol/stats.h"
#include "tripatrol/triangles.h"
#include "tripatrol/types.h"
#include "tripatrol/wire.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Return codes of the deployment calls. */
enum tp_node_rc {
    TP_NODE_OK = 0,
    TP_NODE_EINVAL = -1,   /* an argument out of range */
    TP_NODE_EFULL = -2,    /* a table is full */
    TP_NODE_EEXIST = -3,   /* that triangle id is known already */
    TP_NODE_ESTARTED = -4, /* deployment after the first round */
    TP_NODE_EROLE = -5     /* not for this role */
};
/* A tp_node_rc in words ("ok" for 0; NULL for a code it does not know). */
const char *tp_node_strerror(int rc);

typedef struct tp_node {
    /* Touched every round, kept in the first three cache lines: the header,
     * the neighbour table and the per-type counters (the emulator steps
     * 10^5 nodes per round, so lines touched matter more than bytes). */
    tp_time now;          /* this robot's round number */
    uint8_t flags;        /* TP_NODE_F_* */
    uint8_t ver;          /* claims version: bumped when an owned triangle
                             becomes alive or dies */
    tp_owner_sched sched; /* the owner side's timers (patrol.h) */
    tp_robot_id id;       /* copies of cfg.id, cfg.role, cfg.nbr_timeout */
    uint8_t role;
    uint8_t nbr_timeout;
    uint32_t rounds;      /* rounds stepped */
    uint32_t owned_valid; /* bit k: owned slot k VALID */
    tp_nbr_table nbrs;
    tp_stats stats;
    /* touched on events */
    tp_node_cfg cfg;
    tp_tri_table tris;
    tp_owned own[TP_OWNED_MAX];
    tp_cache cache[TP_CACHE_MAX];
    tp_patroller pat;
    tp_rng rng;
} tp_node;

#define TP_NODE_F_STARTED 0x01u /* stepped at least once */
#define TP_NODE_F_LIVE 0x02u    /* triangle validity to recompute */

/* ---- set-up ----------------------------------------------------------- */
void tp_node_cfg_default(tp_node_cfg *cfg, tp_robot_id id, uint8_t role);
int tp_node_init(tp_node *n, const tp_node_cfg *cfg);
/* Deployment (mapping robots, before the first round). */
int tp_node_add_neighbour(tp_node *n, tp_robot_id id);
/* Triangle `tri` with corners a, b, c (one of them this robot) is owned by
 * this robot; the two other corners are added as neighbours.  EEXIST for a
 * triangle id, or a set of corners, owned already. */
int tp_node_add_owned_triangle(tp_node *n, tp_tri_id tri, tp_robot_id a, tp_robot_id b,
                               tp_robot_id c);

/* Deployment of a patroller: it was put in triangle `tri` (corners a, b, c,
 * owner `owner`), as an experimenter places a robot.  It then behaves as
 * after a move into `tri`: it asks the owner once it hears the corners,
 * reporting its start as an arrival (from no triangle).  Without it, a
 * patroller works out its first triangle from bearings and announcements. */
int tp_node_place_patroller(tp_node *n, tp_tri_id tri, tp_robot_id owner, tp_robot_id a,
                            tp_robot_id b, tp_robot_id c);

/* ---- the round -------------------------------------------------------- */
/* `in` may be NULL (nothing heard).  Writes only the used parts of `out`. */
void tp_node_step(tp_node *n, const tp_inbox *in, tp_outbox *out);

/* ---- looking inside (host, tests, logs) --------------------------------- */
typedef struct tp_nbr_info {
    tp_robot_id id;
    uint16_t age; /* rounds since heard */
    tp_bearing bearing;
    uint8_t side, alive, role, ver;
} tp_nbr_info;

typedef struct tp_tri_info {
    tp_tri_id id;
    tp_robot_id owner;
    tp_robot_id v[3];
    uint8_t owned, valid, member, pad;
    uint16_t age; /* rounds since the last visit, TP_AGE_NEVER if never */
    tp_count visits;
    /* owned triangles only: */
    tp_tri_id across[3];  /* VALID triangle across side k, or TP_TRI_NONE */
    uint16_t edge_age[3]; /* TP_AGE_NEVER if never used */
    tp_count edge_uses[3];
} tp_tri_info;

tp_time tp_node_now(const tp_node *n);
const tp_stats *tp_node_stats(const tp_node *n);
int tp_node_nbr_count(const tp_node *n);
int tp_node_nbr_info(const tp_node *n, int i, tp_nbr_info *out);
int tp_node_tri_count(const tp_node *n);
int tp_node_tri_find(const tp_node *n, tp_tri_id id);
int tp_node_tri_info(const tp_node *n, int i, tp_tri_info *out);
const tp_patroller *tp_node_patroller(const tp_node *n);
/* Which triangle a patroller believes it stands in (tp_patroller_locate). */
tp_tri_id tp_node_locate(const tp_node *n, tp_robot_id *owner);
size_t tp_node_size(void);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_NODE_H */
