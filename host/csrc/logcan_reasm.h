/*
 * logcan_reasm.h - reassembling log records from CAN frames (host only).
 *
 * The robot segments records with tp_can_segment (firmware/log, logcan.h);
 * the host puts them together again here.  It keeps one slot per (robot,
 * type) being received, in a table the caller provides.  A NEXT frame out
 * of order, of the wrong length or without its FIRST drops the record and
 * is counted; so is a record cut short by a new FIRST or SINGLE of the same
 * (robot, type), and the oldest record in progress when the table is full.
 * Frames that are not extended data frames of this layout are counted as
 * foreign (other traffic on a shared bus), not as errors.
 */
#ifndef TRIPATROL_LOGCAN_REASM_H
#define TRIPATROL_LOGCAN_REASM_H

#include "tripatrol/logcan.h"

/* Why a frame or a record in progress was dropped. */
typedef enum tp_can_drop {
    TP_CAN_DROP_FOREIGN = 0,    /* not an extended data frame of this layout */
    TP_CAN_DROP_ORPHAN = 1,     /* a NEXT frame with no record in progress */
    TP_CAN_DROP_SEQUENCE = 2,   /* a NEXT frame out of order (a frame was lost) */
    TP_CAN_DROP_LENGTH = 3,     /* a FIRST or NEXT frame of the wrong length */
    TP_CAN_DROP_INCOMPLETE = 4, /* a record cut short (new FIRST/SINGLE, flush) */
    TP_CAN_DROP_EVICTED = 5,    /* the oldest record in progress, table full */
    TP_CAN_DROP_COUNT = 6
} tp_can_drop;
/* The name of a tp_can_drop ("foreign", ...; NULL when out of range). */
const char *tp_can_drop_name(int reason);

typedef struct tp_can_slot {
    tp_robot_id robot;
    uint8_t type;     /* 0: free */
    uint8_t next;     /* index of the NEXT frame expected */
    uint8_t total;    /* payload length */
    uint8_t got;      /* payload bytes received */
    uint32_t started; /* reassembler clock at the FIRST frame */
    uint8_t rec[TP_FRAME_MAX_RECORD];
} tp_can_slot;

typedef struct tp_can_reasm {
    tp_can_slot *slot;
    uint16_t n_slots;
    uint32_t clock;   /* frames fed */
    uint32_t records; /* records completed */
    uint32_t dropped[TP_CAN_DROP_COUNT];
} tp_can_reasm;

void tp_can_reasm_init(tp_can_reasm *r, tp_can_slot *slots, uint16_t n_slots);

/* Feed one frame (extended = 1 for an extended data frame, 0 for anything
 * else: standard, remote or error frames are foreign).  Returns the record
 * length when this frame completes a record (copied into rec, capacity
 * TP_FRAME_MAX_RECORD), else -1. */
int tp_can_reasm_feed(tp_can_reasm *r, uint32_t id, int extended, const uint8_t *data, uint8_t dlc,
                      uint8_t *rec);

/* End of input: every record in progress is dropped as incomplete.
 * Returns how many. */
int tp_can_reasm_flush(tp_can_reasm *r);

#endif /* TRIPATROL_LOGCAN_REASM_H */
