/*
 * tripatrol/logrec.h - the robot's logger: the per-robot queue of log
 * records (logger.c), the records made from the core's state (lognode.c),
 * the black box (bbox.c) and the host's commands applied (logger.c).  The
 * records themselves and their codec are logcodec.h's.
 *
 * The logger (tp_logger) is the robot side: one per robot, provided by the
 * platform, no allocation, no globals.  Records are queued in a ring of
 * TP_LOG_RING bytes; when it is full a record is lost and counted (its
 * sequence number is used up anyway, so the host sees the gap).  The
 * platform drains it as UART frames (tp_logger_pop_frame), CAN frames
 * (tp_logger_pop_can) or plain records (tp_logger_pop).  Wiring:
 *
 *   cfg.events.event = tp_logger_on_event; cfg.events.ctx = &logger;
 *   tp_logger_init(&logger, id, role, 500);
 *   tp_logger_hello(&logger, 0);                  at boot
 *   every round: tp_node_step(...); tp_logger_end_round(&logger, &node);
 *   then drain, e.g. while ((k = tp_logger_pop_frame(&logger, buf, sizeof buf))) uart_send(buf, k);
 *   bytes from the host: tp_logger_command(&logger, now, record, len)
 */
#ifndef TRIPATROL_LOGREC_H
#define TRIPATROL_LOGREC_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/config.h"
#include "tripatrol/frame.h"
#include "tripatrol/logcodec.h"
#include "tripatrol/events.h"
#include "tripatrol/io.h"
#include "tripatrol/logcan.h"
#include "tripatrol/protohash.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

struct tp_node;

/* Fill the contents of a record from the core's own state (the header's
 * robot and round are set too; seq is left to the logger). */
void tp_log_from_event(tp_log_rec *r, tp_robot_id robot, const tp_event *e);
void tp_log_round_from_node(tp_log_rec *r, const struct tp_node *n);
void tp_log_drops_from_node(tp_log_rec *r, const struct tp_node *n, uint32_t lost);

/* ---- the logger ---------------------------------------------------------- */
#ifndef TP_LOG_RING
#define TP_LOG_RING 1024 /* bytes; each queued record takes 1 + its length */
#endif
#if TP_LOG_RING < TP_LOG_MAX_LEN + 1 || TP_LOG_RING > 65535
#error "TP_LOG_RING must be in TP_LOG_MAX_LEN+1..65535"
#endif

#define TP_LOG_DEFAULT_ROUND_PERIOD 1 /* ROUND every round */
#define TP_LOG_DEFAULT_DROPS_PERIOD 10
#define TP_LOG_DEFAULT_HELLO_PERIOD 20 /* a host that joins late learns who speaks */
#define TP_LOG_DEFAULT_SNAP_PERIOD 100 /* black box: rounds between snapshots */

typedef struct tp_logger {
    tp_robot_id robot;
    uint8_t role;
    uint8_t seq; /* the next record's */
    uint8_t en_event, en_round, en_drops, en_text;
    uint8_t round_period, drops_period, hello_period; /* 0 = never */
    /* the black box (off unless asked for: it takes bandwidth) */
    uint8_t en_bbox;
    uint8_t snap_period; /* rounds between snapshots; 0: only the first */
    uint8_t snap_seq;    /* the next snapshot's number */
    uint8_t bb_open;     /* between bbox_input and bbox_output */
    uint8_t bb_events;   /* events of the open round */
    uint8_t bb_snapped;  /* a snapshot was sent since the black box was on */
    uint16_t bb_round;   /* the open round's number */
    uint16_t bb_ev_crc;  /* CRC register over the open round's events */
    uint32_t snap_cut;   /* snapshots abandoned or put off: no room */
    uint16_t round_ms;
    uint32_t image_len, image_crc; /* the running image, for HELLO (0: not known) */
    uint8_t
        loader_ok; /* 1: ENTER_LOADER can be honoured (the robot has a loader to hand over to) */
    uint8_t
        loader_req; /* set by ENTER_LOADER: 1 + the mode asked for; the owner acts on it and clears it */
    uint32_t queued; /* records queued */
    uint32_t lost;   /* records lost: ring full */
    uint16_t head;   /* ring: first byte of the oldest record */
    uint16_t used;   /* bytes in use */
    uint16_t count;  /* records in the ring */
    uint8_t ring[TP_LOG_RING];
} tp_logger;

void tp_logger_init(tp_logger *l, tp_robot_id robot, uint8_t role, uint16_t round_ms);

/* Queue r: sets r->robot and r->seq (which advances even when the record
 * is lost), encodes.  Returns 0, or -1 when lost (counted). */
int tp_logger_put(tp_logger *l, tp_log_rec *r);

int tp_logger_hello(tp_logger *l, tp_time now);
int tp_logger_text(tp_logger *l, tp_time now, uint8_t level, const char *text, size_t len);
/* A MOVE_END record (with EVENT records: set_log's event bit): a move
 * for triangle `to` (or TP_TRI_NONE) ended `result` (TP_MOVED_THERE..
 * GAVE_UP) `rounds` rounds after it began.  0, or -1 when lost. */
int tp_logger_move_end(tp_logger *l, tp_time now, uint8_t result, tp_tri_id to, uint16_t rounds);
/* The event sink: cfg.events.event = tp_logger_on_event, cfg.events.ctx = logger. */
void tp_logger_on_event(void *ctx, const tp_event *e);
int tp_logger_round(tp_logger *l, const struct tp_node *n);
int tp_logger_drops(tp_logger *l, const struct tp_node *n);
/* After tp_node_step: HELLO, ROUND and DROPS as their periods say (a
 * period p means rounds that are multiples of p). */
void tp_logger_end_round(tp_logger *l, const struct tp_node *n);

/* The black box (en_bbox; INPUT, OUTPUT and SNAP records), around the
 * step:
 *   if (tp_logger_snap_due(l, n)) for each part k < tp_logger_snap_parts(n):
 *       tp_logger_snap_part(l, n, k)    (drain between parts if the ring is small)
 *   tp_logger_bbox_input(l, n, &inbox);
 *   tp_node_step(n, &inbox, &out);
 *   tp_logger_bbox_output(l, &out);
 * A snapshot is due at the first black-box round and then every
 * snap_period rounds.  tp_logger_snap_part returns -1 when the part was
 * lost; the caller then abandons that snapshot (tp_logger_snap_cut; also
 * for one it puts off) and it is due again the next round. */
int tp_logger_snap_due(const tp_logger *l, const struct tp_node *n);
unsigned tp_logger_snap_parts(const struct tp_node *n);
int tp_logger_snap_part(tp_logger *l, const struct tp_node *n, unsigned part);
void tp_logger_snap_done(tp_logger *l);
void tp_logger_snap_cut(tp_logger *l);
void tp_logger_bbox_input(tp_logger *l, const struct tp_node *n, const tp_inbox *in);
/* The same, calling drain(ctx) after every INPUT part but the last: a
 * robot empties its ring into the sinks there, so that a round's INPUT
 * (a full inbox takes more than TP_LOG_RING) never needs the whole ring. */
void tp_logger_bbox_input_drained(tp_logger *l, const struct tp_node *n, const tp_inbox *in,
                                  void (*drain)(void *ctx), void *ctx);
void tp_logger_bbox_output(tp_logger *l, const tp_outbox *out);
/* The digest of a round's output (OUTPUT's contents), given its events'
 * count and CRC register: what the black box records and a replay
 * compares. */
void tp_log_output_digest(tp_log_output *o, const tp_outbox *out, uint8_t n_events,
                          uint16_t ev_crc);
/* Bytes free in the ring. */
size_t tp_logger_room(const tp_logger *l);

/* A command from the host (exactly len bytes).  Applies it and queues its
 * ACK (HELLO_REQ: a HELLO, then the ACK; ENTER_LOADER: ACK ok and
 * loader_req set when loader_ok, else ACK unsupported).  Returns a tp_log_status:
 * TP_LOG_ENOTUS for a command addressed to another robot (no ACK). */
int tp_logger_command(tp_logger *l, tp_time now, const uint8_t *buf, size_t len);

/* Take the oldest queued record: into rec (returns its length), framed for
 * a byte stream into out (returns the frame's length), or as CAN frames
 * (returns their number).  0 when nothing is queued; a record that does
 * not fit the caller's buffer stays queued (and 0 is returned). */
size_t tp_logger_pop(tp_logger *l, uint8_t *rec, size_t cap);
/* The oldest record without taking it (its length, 0: none or cap too
 * small), and taking it without reading it: for a platform that sends each
 * record to several sinks. */
size_t tp_logger_peek(const tp_logger *l, uint8_t *rec, size_t cap);
void tp_logger_drop(tp_logger *l);
size_t tp_logger_pop_frame(tp_logger *l, uint8_t *out, size_t cap);
int tp_logger_pop_can(tp_logger *l, tp_can_frame *out, int max);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_LOGREC_H */
