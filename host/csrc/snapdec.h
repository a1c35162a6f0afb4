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

#define TP_SNAP_ELEN -1    /* too short, too long, or a count runs past the end */
#define TP_SNAP_ELAYOUT -2 /* the layout hash is not tp_snap_layout() */
#define TP_SNAP_ERANGE \
    -3 /* a count or value out of its range, or fields that
                              disagree (a copy of cfg, a mask bit past a count) */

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
