/*
 * tripatrol/neighbours.h - the neighbour table: who this robot hears.
 *
 * A fixed table of TP_NBR_MAX entries: id, bearing of the last IR beacon,
 * the round it was last heard and what the neighbour published in it (its
 * role and claims version).  Only IR beacons refresh an entry (the radio
 * reaches further than the triangulation's sides).
 *
 * Deployed triangulation neighbours ("sides") are entered at deployment and
 * keep their slot for ever; they are alive while heard within the timeout.
 * Other robots take free slots while heard.  A robot silent for `timeout`
 * rounds (heard last in round h, still silent at the end of round
 * h + timeout) is lost: a side is marked not alive, any other entry freed.
 *
 * Overflow rule (a robot heard while every slot is taken): it takes the
 * slot of the non-side entry heard least recently, provided that entry has
 * missed at least one round (now - last >= 2; ties: the lowest slot);
 * otherwise it is refused.  Sides never need a slot at run time.  The node
 * counts evictions and refusals (tp_stats).
 */
#ifndef TRIPATROL_NEIGHBOURS_H
#define TRIPATROL_NEIGHBOURS_H

#include "tripatrol/config.h"
#include "tripatrol/idmatch.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TP_NBR_SIDE 0x01u /* deployed triangulation neighbour */

/* Slot i of the table: its id is id[i] of the table (kept apart, so that
 * a lookup compares one short array). */
typedef struct tp_nbr {
    tp_time last;       /* round last heard (meaningful while alive) */
    tp_bearing bearing; /* of the last beacon heard */
    uint8_t flags;      /* TP_NBR_SIDE */
    uint8_t ver;        /* the claims version it published last */
    uint8_t role;       /* tp_role it published */
} tp_nbr;

/* The id array is padded for tp_idmatch16; slots from n on hold
 * TP_ROBOT_NONE. */
#define TP_NBR_ID_SLOTS TP_IDMATCH_PAD(TP_NBR_MAX)

typedef struct tp_nbr_table {
    tp_robot_id id[TP_NBR_ID_SLOTS]; /* of slot i */
    tp_nbr e[TP_NBR_MAX];
    uint32_t alive; /* bit i: slot i heard within the timeout (none from n on) */
    uint8_t n;      /* e[0..n) in use */
    uint8_t sides;  /* how many of them are sides */
} tp_nbr_table;

enum tp_nbr_result {
    TP_NBR_UPDATED = 0, /* known and alive: refreshed */
    TP_NBR_FOUND = 1,   /* became alive (new entry or a side heard again) */
    TP_NBR_EVICTED = 2, /* became alive in the slot of an evicted entry */
    TP_NBR_REFUSED = 3  /* table full: not kept */
};

void tp_nbr_init(tp_nbr_table *t);

/* Deployment: add a side.  0 added, 1 already there, -1 table full. */
int tp_nbr_add_side(tp_nbr_table *t, tp_robot_id id);

/* Slot of `id`, or -1.  Inline, as the common case of tp_nbr_heard: a
 * robot hears a dozen beacons a round and the emulator steps 10^4-10^5
 * robots.  A build for size (-Os: the robot images), whose compiler
 * would not inline it anyway, calls one copy (neighbours.c) instead of
 * a copy in each file. */
static inline int tp_nbr_find_inline(const tp_nbr_table *t, tp_robot_id id)
{
    return tp_idmatch_first(tp_idmatch16(t->id, TP_NBR_ID_SLOTS, id), t->n);
}
#ifdef __OPTIMIZE_SIZE__
int tp_nbr_find(const tp_nbr_table *t, tp_robot_id id);
#else
static inline int tp_nbr_find(const tp_nbr_table *t, tp_robot_id id)
{
    return tp_nbr_find_inline(t, id);
}
#endif

/* 1 when slot i is alive. */
static inline int tp_nbr_slot_alive(const tp_nbr_table *t, int i)
{
    return (t->alive >> i) & 1u;
}

/* 1 when `id` is in the table and alive. */
int tp_nbr_alive(const tp_nbr_table *t, tp_robot_id id);

/* 1 when `id` is a deployed side (inline: records naming this robot are
 * judged by it). */
static inline int tp_nbr_is_side(const tp_nbr_table *t, tp_robot_id id)
{
    const int i = tp_nbr_find(t, id);
    return i >= 0 && (t->e[i].flags & TP_NBR_SIDE) != 0;
}

/* The part of tp_nbr_heard for a robot not alive in the table (slot i of
 * a side not alive, or -1): it becomes alive in that slot, a free one or
 * an evicted one.  Returns TP_NBR_FOUND, _EVICTED or _REFUSED. */
int tp_nbr_heard_anew(tp_nbr_table *t, int i, tp_robot_id id, tp_time now, tp_bearing bearing,
                      uint8_t role, uint8_t ver, tp_robot_id *evicted);

/* A beacon from `id` was heard in round `now`.  Returns a tp_nbr_result;
 * sets *evicted to the evicted id (TP_NBR_EVICTED) and *ver_changed to 1
 * when an alive entry's version changed.  Nearly every beacon comes from a
 * robot already alive in the table: that case is inline, and it adds the
 * bit of the slot it refreshed to *fresh (for tp_nbr_expire_fresh). */
static inline int tp_nbr_heard(tp_nbr_table *t, tp_robot_id id, tp_time now, tp_bearing bearing,
                               uint8_t role, uint8_t ver, tp_robot_id *evicted, int *ver_changed,
                               uint32_t *fresh)
{
    /* the alive mask decides without a load from the matched slot */
    const uint32_t hit = tp_idmatch16(t->id, TP_NBR_ID_SLOTS, id);
    const uint32_t live = hit & t->alive;
    *ver_changed = 0;
    if (live) {
        tp_nbr *e = &t->e[tp_idmatch_first(live, 32)]; /* no alive bit >= n */
        *fresh |= live & (0u - live);                  /* that slot's bit */
        e->last = now;
        e->bearing = bearing;
        e->role = role;
        if (e->ver != ver) {
            e->ver = ver;
            *ver_changed = 1;
        }
        return TP_NBR_UPDATED;
    }
    return tp_nbr_heard_anew(t, tp_idmatch_first(hit, t->n), id, now, bearing, role, ver, evicted);
}

/* End of round `now`: lose every alive entry silent for >= timeout rounds.
 * Their ids go to lost[] (room for TP_NBR_MAX); returns how many. */
int tp_nbr_expire(tp_nbr_table *t, tp_time now, uint8_t timeout, tp_robot_id *lost);

/* tp_nbr_expire, told which slots were heard in round `now` (bits of
 * `fresh`, as tp_nbr_heard sets them; none of them can be lost): in most
 * rounds every alive slot was, and the table need not be read. */
int tp_nbr_expire_fresh(tp_nbr_table *t, tp_time now, uint8_t timeout, uint32_t fresh,
                        tp_robot_id *lost);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_NEIGHBOURS_H */
