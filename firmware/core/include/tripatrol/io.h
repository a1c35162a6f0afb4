/*
 * tripatrol/io.h - a round's input and output, and the small context
 * through which the parts of the core send and report.
 *
 * tp_inbox holds what was heard since the last round (IR messages with
 * their bearing), tp_outbox what this round sends: the IR beacon, at most
 * TP_RADIO_TX_MAX radio packets and, for a patroller, a move.  The owner
 * side (patrol.c) and the patroller side (patroller.c) never see the node:
 * they get their own state, the tables they read, and a tp_io, which
 * encodes what they send into the outbox within the round's budget, counts
 * it, and passes their events to the robot's event sink.
 */
#ifndef TRIPATROL_IO_H
#define TRIPATROL_IO_H

#include <stdint.h>

#include "tripatrol/config.h"
#include "tripatrol/events.h"
#include "tripatrol/stats.h"
#include "tripatrol/types.h"
#include "tripatrol/wire.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One message heard. */
typedef struct tp_rx {
    const uint8_t *data;
    uint16_t len;
    uint8_t chan;       /* tp_chan */
    tp_bearing bearing; /* TP_CHAN_IR: where it came from */
} tp_rx;

/* tp_inbox.moved: a patroller's move has ended, and how (enum tp_moved,
 * proto_core.h from records.json "moved"): TP_MOVED_NONE not (yet),
 * TP_MOVED_THERE in the triangle asked for, TP_MOVED_ELSEWHERE in another
 * triangle (locate afresh), TP_MOVED_GAVE_UP the platform gave up (the move
 * took too long: locate afresh). */

typedef struct tp_inbox {
    const tp_rx *rx;
    uint16_t n;
    uint8_t moved; /* patroller: TP_MOVED_*; any other value reads as THERE */
} tp_inbox;

typedef struct tp_outbox {
    uint8_t ir_len; /* the IR beacon, every round */
    uint8_t n_radio;
    uint8_t has_move; /* patroller: start this move */
    uint8_t radio_len[TP_RADIO_TX_MAX];
    uint8_t ir[TP_IR_PAYLOAD_MAX];
    uint8_t radio[TP_RADIO_TX_MAX][TP_RADIO_PAYLOAD_MAX];
    tp_move move;
} tp_outbox;

/* What a part of the core may do to the round. */
typedef struct tp_io {
    tp_outbox *out;
    tp_stats *stats;
    const tp_event_sink *sink;
    tp_time now;
} tp_io;

/* Encode m into the next radio slot of the outbox; counts tx or
 * tx_deferred.  Returns 1 when it was added, 0 when the round's budget is
 * spent, -1 when m breaks a rule of the protocol (nothing sent). */
int tp_io_send(tp_io *io, const tp_msg *m);

/* Report an event (kind tp_event_kind) to the sink, stamped with io->now. */
void tp_io_event(const tp_io *io, uint8_t kind, uint8_t arg, tp_robot_id robot, tp_tri_id tri,
                 tp_tri_id tri2);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_IO_H */
