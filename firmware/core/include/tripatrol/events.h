/*
 * tripatrol/events.h - what the core reports: patrol events and moves.
 *
 * The core never touches hardware and never blocks.  What it decides goes
 * out in tp_outbox (node.h): the beacon, the radio packets and, for a
 * patroller, a move (tp_move) that the robot loop hands to the platform's
 * motion driver (port.h).  What it notices (a decision, an arrival, a
 * neighbour lost, a message dropped) goes to an event sink, given in the
 * node's configuration with a context of its own: the robot's logger turns
 * events into EVENT log records; tests and the emulator count them.  A NULL
 * sink costs one test per event; defining TP_NO_EVENTS compiles every event
 * away.
 */
#ifndef TRIPATROL_EVENTS_H
#define TRIPATROL_EVENTS_H

#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A move the patroller is told to make: cross the side (side_a, side_b) of
 * triangle `from` into triangle `to`, whose third corner is `apex` and
 * whose owner is `owner`. */
typedef struct tp_move {
    tp_tri_id from, to;
    tp_robot_id side_a, side_b, apex, owner;
} tp_move;

/* Kinds of events passed to the event hook (enum tp_event_kind,
 * protocol/records.json event_kind, in proto_core.h with tp_event_kind_name):
 *   TP_EV_DECISION   owner: robot = patroller, tri -> tri2, arg = side
 *   TP_EV_ARRIVAL    owner: robot = patroller arrived in tri from tri2
 *   TP_EV_REFUSAL    owner: robot = patroller, tri, arg = tp_reply_status
 *   TP_EV_NBR_FOUND  robot = neighbour now heard
 *   TP_EV_NBR_LOST   robot = neighbour silent for the timeout
 *   TP_EV_TRI_UP     owner: owned triangle tri became alive
 *   TP_EV_TRI_DOWN   owner: owned triangle tri lost a corner
 *   TP_EV_MOVE       patroller: moving tri -> tri2
 *   TP_EV_DROP       a message was dropped: arg = tp_drop reason
 *   TP_EV_GIVE_UP    patroller: no reply after all retries, relocating
 *   TP_EV_ASTRAY     patroller: the move tri -> tri2 (robot = the owner of
 *                    tri2) ended elsewhere (arg TP_MOVED_ELSEWHERE) or was
 *                    given up (TP_MOVED_GAVE_UP): relocating */

typedef struct tp_event {
    uint8_t kind; /* tp_event_kind */
    uint8_t arg;
    tp_time round; /* the node's round */
    tp_robot_id robot;
    tp_tri_id tri, tri2;
} tp_event;

typedef struct tp_event_sink {
    void *ctx;
    void (*event)(void *ctx, const tp_event *e);
} tp_event_sink;

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_EVENTS_H */
