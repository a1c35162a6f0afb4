/*
 * replay.h - re-running a robot's recorded rounds through the core (host
 * only; host/tripatrol/replay drives it).
 *
 * A recorded round is its INPUT records' msgs (concatenated, in part
 * order) and the moved flag; tp_replay_round turns them back into the
 * inbox the robot's step took, steps the node with `box` as its event sink
 * and black box, and leaves in `box` the records the robot's own logger
 * wrote for that round (INPUT, the EVENTs, OUTPUT), for the caller to
 * compare with the recorded ones.
 */
#ifndef TRIPATROL_REPLAY_H
#define TRIPATROL_REPLAY_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/logrec.h"
#include "tripatrol/node.h"

/* The most messages one round's INPUT records can hold (2 bytes each at
 * least). */
#define TP_REPLAY_RX_MAX ((TP_LOG_INPUT_PARTS * TP_LOG_INPUT_MSGS_MAX) / 2)

/* Parse msgs (len bytes) into rx[0..max): the number of messages, or -1
 * when the bytes are not a sequence of whole messages. */
int tp_replay_inbox(const uint8_t *msgs, size_t len, tp_rx *rx, int max);

/* The node's events go to box, whose black box is on and whose other
 * periodic records are off (only what a round's step produces). */
void tp_replay_attach(tp_node *n, tp_logger *box);

/* What-if: the node goes on under cfg (its id and role unchanged; the
 * event sink kept).  A new seed reseeds the random policy's generator.
 * TP_NODE_EINVAL when tp_node_init would refuse cfg or it changes the id
 * or role. */
int tp_replay_configure(tp_node *n, const tp_node_cfg *cfg);

/* One round (moved: tp_inbox.moved, TP_MOVED_*): 0, or -1 when msgs is
 * malformed (nothing stepped). */
int tp_replay_round(tp_node *n, tp_logger *box, const uint8_t *msgs, size_t len, uint8_t moved,
                    tp_outbox *out);

#endif /* TRIPATROL_REPLAY_H */
