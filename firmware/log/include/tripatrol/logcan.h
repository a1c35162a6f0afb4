/*
 * tripatrol/logcan.h - log records (and host commands) on a CAN bus.
 *
 * The robot segments with tp_can_segment (tp_logger_pop_can); the host
 * reassembles (host/csrc/logcan_reasm.h, through cffi in
 * tripatrol.link.can).  protocol/records.json ("can") describes the same
 * layout; tests check these constants against it.
 *
 * 29-bit extended identifier:
 *
 *   28      23 22  21 20    16 15                 0
 *   [ type 6 ][kind 2][index 5][      robot 16     ]
 *
 *   type   the record's (or command's) type code, 1..63
 *   kind   SINGLE 0: the whole record in this frame
 *          FIRST  1: first frame of a longer record
 *          NEXT   2: a continuation (index 1, 2, ...)
 *          3 is reserved (frames with it are ignored and counted)
 *   index  0 in SINGLE and FIRST frames; 1..30 in NEXT frames
 *   robot  the sender of a record, the destination of a command
 *
 * Lower identifiers win arbitration, so a lower type code (HELLO, EVENT)
 * has priority over bulk records (ROUND, TEXT), and filters can select
 * robots (mask 0xFFFF) or types (mask 0x3F << 23).
 *
 * Data: a record's first 3 bytes (type, robot) are in the identifier; the
 * rest, its payload of P = len - 3 bytes, goes in the data.  P <= 8: one
 * SINGLE frame with dlc P.  Otherwise a FIRST frame (dlc 8: data[0] = P,
 * then payload bytes 0..6) and NEXT frames of 8 payload bytes each, the
 * last one shorter when P - 7 is not a multiple of 8; a 250-byte record
 * (P = 247) takes 31 frames.  Frames of one record are sent back to back;
 * records of different robots or types may interleave on the bus.
 */
#ifndef TRIPATROL_LOGCAN_H
#define TRIPATROL_LOGCAN_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/frame.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The identifier's fields (TP_CAN_<FIELD>_SHIFT, _BITS), TP_CAN_IN_ID,
 * TP_CAN_FIRST_DATA, TP_CAN_MAX_FRAMES and enum tp_can_kind (SINGLE,
 * FIRST, NEXT) are records.json's "can", in proto_records.h (frame.h). */

typedef struct tp_can_frame {
    uint32_t id; /* 29-bit extended identifier */
    uint8_t dlc;
    uint8_t data[8];
} tp_can_frame;

static inline uint32_t tp_can_id(uint8_t type, uint8_t kind, uint8_t index, tp_robot_id robot)
{
    return ((uint32_t)(type & ((1u << TP_CAN_TYPE_BITS) - 1u)) << TP_CAN_TYPE_SHIFT) |
           ((uint32_t)(kind & ((1u << TP_CAN_KIND_BITS) - 1u)) << TP_CAN_KIND_SHIFT) |
           ((uint32_t)(index & ((1u << TP_CAN_INDEX_BITS) - 1u)) << TP_CAN_INDEX_SHIFT) |
           ((uint32_t)robot << TP_CAN_ROBOT_SHIFT);
}

/* Frames needed for a record of len bytes (0 when it cannot go on CAN). */
int tp_can_frames_for(size_t len);

/* Segment one record (type 1..63, 3..TP_FRAME_MAX_RECORD bytes) into
 * out[0..max).  Returns the number of frames, or 0 when the record cannot
 * be sent (bad type or length, or max too small). */
int tp_can_segment(const uint8_t *rec, size_t len, tp_can_frame *out, int max);
/* Frame i of that segmentation alone (1, or 0 as tp_can_segment would
 * refuse, or i out of range): a sender that puts frames out one at a time
 * holds one frame, not a record's worth, on its stack. */
int tp_can_frame_at(const uint8_t *rec, size_t len, int i, tp_can_frame *out);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_LOGCAN_H */
