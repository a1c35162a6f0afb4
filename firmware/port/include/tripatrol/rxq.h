/*
 * tripatrol/rxq.h - a queue of messages heard, filled by one producer (an
 * interrupt handler on a robot: the IR receiver, the radio) and emptied by
 * one consumer (the round, tp_robot_round).
 *
 * Single producer, single consumer, fixed slots, no locks: the producer
 * writes only `head`, the consumer only `tail`, each index is one byte read
 * and written whole (atomic on a Cortex-M3), and a slot is filled before
 * `head` moves past it.  A message that finds the queue full is dropped and
 * counted (`overflow`), never half-stored; one longer than a slot is
 * dropped and counted (`too_long`).
 *
 * The caller owns the storage and sizes each queue for its channel: an IR
 * queue needs slots of TP_IR_PAYLOAD_MAX bytes, a radio queue slots of a
 * whole radio message, and a round hears more radio packets than beacons
 * (up to TP_RADIO_TX_MAX from each neighbour).  For example
 *
 *   static uint8_t ir_buf[TP_RXQ_BYTES(16, TP_IR_PAYLOAD_MAX)];
 *   tp_rxq_init(&ir, ir_buf, 16, TP_IR_PAYLOAD_MAX);
 */
#ifndef TRIPATROL_RXQ_H
#define TRIPATROL_RXQ_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The largest slot: a whole nRF24L01 payload (32 bytes), the largest
 * message any channel carries. */
#define TP_RXQ_DATA_MAX 32
/* The most slots a queue may have (the byte indices must not wrap into
 * each other). */
#define TP_RXQ_SLOTS_MAX 128
/* Bytes of storage for `slots` slots of `data_max` message bytes. */
#define TP_RXQ_HDR 3 /* len, chan, bearing */
#define TP_RXQ_BYTES(slots, data_max) ((size_t)(slots) * (TP_RXQ_HDR + (size_t)(data_max)))

/* A message as it sits in its slot. */
typedef struct tp_rxq_msg {
    uint8_t len;
    uint8_t chan;       /* tp_chan */
    tp_bearing bearing; /* TP_CHAN_IR: where it came from */
    uint8_t data[];     /* len bytes */
} tp_rxq_msg;

typedef struct tp_rxq {
    volatile uint8_t head; /* next slot the producer fills */
    volatile uint8_t tail; /* next slot the consumer takes */
    uint8_t mask;          /* slots - 1 */
    uint8_t data_max;      /* message bytes a slot holds */
    volatile uint32_t overflow, too_long;
    uint8_t *buf; /* TP_RXQ_BYTES(slots, data_max), the caller's */
} tp_rxq;

/* Set up q over buf: `slots` a power of two in 2..TP_RXQ_SLOTS_MAX,
 * `data_max` in 1..TP_RXQ_DATA_MAX.  Returns 0, or -1 (q unusable: every
 * push is then counted as overflow). */
int tp_rxq_init(tp_rxq *q, uint8_t *buf, unsigned slots, unsigned data_max);

/* Producer: store one message.  Returns 1, or 0 when it was dropped (queue
 * full, or len > the slot's data_max; both counted). */
int tp_rxq_push(tp_rxq *q, uint8_t chan, tp_bearing bearing, const uint8_t *data, size_t len);

/* Consumer: the k-th oldest message (0: the oldest), or NULL when fewer
 * are queued.  Messages stay in their slots, untouched by the producer,
 * until released, so a round reads them in place. */
const tp_rxq_msg *tp_rxq_peek(const tp_rxq *q, unsigned k);
/* Consumer: free the n oldest messages (at most the number queued). */
void tp_rxq_release(tp_rxq *q, unsigned n);

/* Messages waiting; slots in all. */
unsigned tp_rxq_count(const tp_rxq *q);
unsigned tp_rxq_capacity(const tp_rxq *q);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_RXQ_H */
