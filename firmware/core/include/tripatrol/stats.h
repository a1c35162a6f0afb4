/*
 * tripatrol/stats.h - a robot's counters: what it received, sent, dropped
 * and ignored, and what each part of the core did.  Every module counts
 * into the one tp_stats of its robot, through the round's io (io.h).
 */
#ifndef TRIPATROL_STATS_H
#define TRIPATROL_STATS_H

#include <stdint.h>

#include "tripatrol/wire.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Well-formed messages that are not for this robot (index into
 * tp_stats.ignore).  Not bad input, so not drops. */
enum tp_ignore {
    TP_IGN_NOT_FOR_US = 0,       /* request or reply addressed to another robot */
    TP_IGN_UNKNOWN_SENDER = 1,   /* owner data from a robot not heard (by IR) */
    TP_IGN_IRRELEVANT = 2,       /* an announced triangle this robot does not keep */
    TP_IGN_PATROLLER_BEACON = 3, /* beacons of patrollers are not neighbours */
    TP_IGN_WRONG_ROLE = 4,       /* a request heard by a patroller, a reply by a mapping robot */
    TP_IGN_STALE_REPLY = 5,      /* a reply to a request not (or no longer) awaited */
    TP_IGN_COUNT = 6
};

/* The name of a tp_ignore (NULL when out of range): the core's own
 * reasons, not a protocol's. */
static inline const char *tp_ignore_name(int v)
{
    static const char *const names[TP_IGN_COUNT] = {
        "not_for_us",       "unknown_sender", "irrelevant",
        "patroller_beacon", "wrong_role",     "stale_reply",
    };
    return v >= 0 && v < TP_IGN_COUNT ? names[v] : 0;
}

typedef struct tp_stats {
    uint32_t rx[TP_MSG_TYPES];     /* accepted, per message type */
    uint32_t tx[TP_MSG_TYPES];     /* sent, per message type */
    uint32_t drop[TP_DROP_COUNT];  /* dropped, per tp_drop reason (drop[0] unused) */
    uint32_t ignore[TP_IGN_COUNT]; /* per tp_ignore */
    uint32_t tx_deferred;          /* radio messages over the round's budget */
    /* neighbours */
    uint32_t nbr_found, nbr_lost, nbr_evicted, nbr_refused;
    /* triangles */
    uint32_t tri_overflow, tri_up, tri_down, ver_bumps;
    /* owner */
    uint32_t req_served, req_replayed, req_refused, req_overflow, cache_busy, cache_evicted;
    uint32_t decisions, no_exit, arrivals, arrival_unknown_from;
    /* patroller */
    uint32_t pat_requests, pat_retries, pat_give_ups, pat_moves, pat_refusals;
} tp_stats;

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_STATS_H */
