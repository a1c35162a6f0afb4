/*
 * snapdec.h - rebuilding a node from its snapshot (host only; the robot
 * only encodes: firmware/log/include/tripatrol/snapshot.h).
 *
 * The decoder walks the encoder's own field table (tp_snap_fields), so the
 * two cannot disagree on the layout.
 */
#ifndef TRIPATROL_SNAPDEC_H
#define TRIPATROL_SNAPDEC_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/node.h"
#include "tripatrol/snapshot.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Why a snapshot was refused: negative; tp_snap_strerror says it in words. */
enum tp_snap_status {
    TP_SNAP_OK = 0,
    TP_SNAP_ELEN = -1,    /* too short, too long, or a count runs past the end */
    TP_SNAP_ELAYOUT = -2, /* the layout hash is not tp_snap_layout() */
    TP_SNAP_ERANGE = -3   /* a count or value out of its range, or fields that
                             disagree (a copy of cfg, a mask bit past a count) */
};
/* A tp_snap_status in words, as a sentence's end ("it was made by another
 * core layout"); NULL for a code it does not know. */
const char *tp_snap_strerror(int rc);

/* Rebuild n from a snapshot of exactly len bytes.  Returns 0 or one of the
 * codes above; n is left untouched on failure.  On success n is as
 * tp_node_init(n, &decoded cfg) left it, with every encoded field
 * overwritten: the slots not in use keep tp_node_init's padding, stats are
 * zero, cfg.events is NULL (the caller sets it). */
int tp_snap_decode(struct tp_node *n, const uint8_t *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_SNAPDEC_H */
