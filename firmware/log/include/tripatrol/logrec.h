/*
 * tripatrol/logrec.h - the robot's log stream: log records, host commands
 * and the per-robot logger that queues them.
 *
 * protocol/records.json is the one description of these bytes (codes,
 * fields, sizes, ranges, golden vectors); protocol/records.md explains it.
 * The host's decoders are built from that file; tests/test_protocol_c.py
 * checks this C against it (sizes, field offsets, codes, enum values,
 * golden vectors both ways, and that every field of the description is a
 * member of the C struct below of the same name).  Big-endian throughout.
 *
 *   record  code bytes     contents (after the 6-byte header)
 *   HELLO   1    25        protocol version and hash, role, capacities, round length,
 *                             the running image's length and CRC-32
 *   EVENT   2    16        one tp_event of the core's event sink (events.h)
 *   ROUND   3    13..229   end-of-round summary: alive neighbours, owned
 *                          triangles with their visit and edge counters
 *   DROPS   4    11..75    drop counters by reason (wire.h tp_drop), lost log records
 *   TEXT    5    7..250    a console line
 *   ACK     6    9         answer to a host command
 *   INPUT   7    8..250    black box: the messages a round's step takes in
 *   OUTPUT  8    19..51    black box: a digest of what the step sent and reported
 *   SNAP    9    11..250   black box: a part of a snapshot of the node (snapshot.h)
 *
 *   header  type u8, robot u16, round u16, seq u8    (every record)
 *
 *   command code bytes     (header: type u8, robot u16 (65535 = all), token u8)
 *   HELLO_REQ 32 4         send a HELLO now
 *   PING      33 4         answered by an ACK
 *   SET_LOG   34 8         what to log and how often
 *
 * On a byte stream every record is one frame (frame.h); on CAN it is
 * mapped to frames by logcan.h.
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
#include "tripatrol/events.h"
#include "tripatrol/io.h"
#include "tripatrol/logcan.h"
#include "tripatrol/protohash.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

struct tp_node;

/* Type codes (records 1..31, host commands 32..63: the CAN identifier
 * holds 6 bits of type). */
enum tp_log_type {
    TP_LOG_HELLO = 1,
    TP_LOG_EVENT = 2,
    TP_LOG_ROUND = 3,
    TP_LOG_DROPS = 4,
    TP_LOG_TEXT = 5,
    TP_LOG_ACK = 6,
    TP_LOG_INPUT = 7,
    TP_LOG_OUTPUT = 8,
    TP_LOG_SNAP = 9,
    TP_LOG_CMD_HELLO_REQ = 32,
    TP_LOG_CMD_PING = 33,
    TP_LOG_CMD_SET_LOG = 34,
    TP_LOG_CMD_ENTER_LOADER = 35
};

#define TP_LOG_HDR_LEN 6     /* type, robot, round, seq */
#define TP_LOG_CMD_HDR_LEN 4 /* type, robot, token */
#define TP_LOG_HELLO_LEN 25
#define TP_LOG_EVENT_LEN 16
#define TP_LOG_ROUND_NBR_MAX 24
#define TP_LOG_ROUND_OWNED_MAX 12
#define TP_LOG_OWNED_LEN 14
#define TP_LOG_ROUND_LEN(nn, no) (TP_LOG_HDR_LEN + 7 + 2 * (nn) + TP_LOG_OWNED_LEN * (no))
#define TP_LOG_DROPS_MAX 16
#define TP_LOG_DROPS_LEN(n) (TP_LOG_HDR_LEN + 5 + 4 * (n))
#define TP_LOG_TEXT_MAX 243
#define TP_LOG_TEXT_LEN(n) (TP_LOG_HDR_LEN + 1 + (n))
#define TP_LOG_ACK_LEN 9
#define TP_LOG_INPUT_MAX 243 /* msgs bytes in one INPUT */
#define TP_LOG_INPUT_LEN(n) (TP_LOG_HDR_LEN + 1 + (n))
#define TP_LOG_INPUT_PARTS 8 /* part is 3 bits */
#define TP_LOG_OUTPUT_RADIO_MAX 8
#define TP_LOG_OUTPUT_LEN(n) (TP_LOG_HDR_LEN + 13 + 4 * (n))
#define TP_LOG_SNAP_DATA_MAX 239
#define TP_LOG_SNAP_LEN(n) (TP_LOG_HDR_LEN + 5 + (n))
#define TP_LOG_HELLO_REQ_LEN 4
#define TP_LOG_PING_LEN 4
#define TP_LOG_SET_LOG_LEN 8
#define TP_LOG_ENTER_LOADER_LEN 5
#define TP_LOG_MAX_LEN TP_FRAME_MAX_RECORD

/* Results of decoding (and of tp_logger_command). */
enum tp_log_status {
    TP_LOG_OK = 0,
    TP_LOG_ESHORT = 1, /* shorter than its type needs (or than a header) */
    TP_LOG_ELONG = 2,  /* longer than its type allows */
    TP_LOG_ETYPE = 3,  /* a type code this side does not know */
    TP_LOG_EFIELD = 4, /* a field out of its range, reserved bits set */
    TP_LOG_ENOTUS = 5  /* a command for another robot (tp_logger_command) */
};

/* Statuses in an ACK (records.json enum ack_status). */
enum tp_log_ack_status {
    TP_LOG_ACK_OK = 0,
    TP_LOG_ACK_UNKNOWN = 1,
    TP_LOG_ACK_BAD = 2,
    TP_LOG_ACK_UNSUPPORTED = 3
};

/* The modes ENTER_LOADER asks for (records.json enum loader_mode; the
 * port's loader piece, tripatrol/port.h, takes the same numbers). */
enum tp_log_loader_mode {
    TP_LOG_LOADER_XMODEM = 0,
    TP_LOG_LOADER_HOST = 1,
    TP_LOG_LOADER_RECEIVE = 2,
    TP_LOG_LOADER_LIMBO = 3
};

/* Console levels (records.json enum level). */
enum tp_log_level { TP_LOG_DEBUG = 0, TP_LOG_INFO = 1, TP_LOG_WARN = 2, TP_LOG_ERROR = 3 };

/* ---- record contents: one struct per type; member names are the field
 * names of records.json ("bits" sub-fields are members of their own; a
 * "str" field X is X[] with its length X_len) ---------------------------- */
typedef struct tp_log_hello {
    uint8_t version;
    uint32_t hash;
    uint8_t role, nbr_max, tri_max, owned_max;
    uint16_t round_ms;
    uint32_t image_len, image_crc;
} tp_log_hello;

typedef struct tp_log_event {
    uint8_t kind, arg;
    uint16_t subject;
    uint32_t tri, tri2; /* <= 0xFFFFFF; TP_TRI_NONE = none */
} tp_log_event;

typedef struct tp_log_owned {
    uint32_t tri;
    uint8_t valid, never, edge_never, reserved; /* tflags */
    uint16_t age, visits;
    uint16_t uses[3];
} tp_log_owned;

typedef struct tp_log_round {
    uint8_t role, pstate, trunc_nbr, trunc_owned, reserved; /* flags */
    uint32_t cur;
    uint8_t n_known;
    uint8_t n_nbr;
    uint16_t nbr[TP_LOG_ROUND_NBR_MAX];
    uint8_t n_owned;
    tp_log_owned owned[TP_LOG_ROUND_OWNED_MAX];
} tp_log_round;

typedef struct tp_log_drops {
    uint32_t lost;
    uint8_t n;
    uint32_t count[TP_LOG_DROPS_MAX];
} tp_log_drops;

typedef struct tp_log_text {
    uint8_t level;
    uint8_t text_len;
    char text[TP_LOG_TEXT_MAX];
} tp_log_text;

typedef struct tp_log_ack {
    uint8_t cmd, token, status;
} tp_log_ack;

typedef struct tp_log_input {
    uint8_t moved, more, part, astray, reserved; /* flags (astray: 1 the move
                                                     ended elsewhere, 2 given up) */
    uint8_t msgs_len;
    uint8_t msgs[TP_LOG_INPUT_MAX];
} tp_log_input;

typedef struct tp_log_radio_digest {
    uint8_t mtype, len;
    uint16_t crc;
} tp_log_radio_digest;

typedef struct tp_log_output {
    uint8_t has_move, reserved; /* oflags */
    uint8_t ir_len;
    uint16_t ir_crc;
    uint8_t n_radio;
    tp_log_radio_digest radio[TP_LOG_OUTPUT_RADIO_MAX];
    uint32_t move_to; /* TP_TRI_NONE: no move */
    uint16_t move_crc;
    uint8_t n_events;
    uint16_t events_crc;
} tp_log_output;

typedef struct tp_log_snap {
    uint8_t snap, part, parts;
    uint16_t size;
    uint8_t data_len;
    uint8_t data[TP_LOG_SNAP_DATA_MAX];
} tp_log_snap;

typedef struct tp_log_rec {
    uint8_t type;
    tp_robot_id robot;
    tp_time round;
    uint8_t seq;
    union {
        tp_log_hello hello;
        tp_log_event event;
        tp_log_round round;
        tp_log_drops drops;
        tp_log_text text;
        tp_log_ack ack;
        tp_log_input input;
        tp_log_output output;
        tp_log_snap snap;
    } u;
} tp_log_rec;

typedef struct tp_log_set_log {
    uint8_t event, round, drops, text, bbox, reserved; /* mask */
    uint8_t round_period, drops_period, hello_period;
} tp_log_set_log;

typedef struct tp_log_enter_loader {
    uint8_t mode; /* enum tp_log_loader_mode */
} tp_log_enter_loader;

typedef struct tp_log_cmd {
    uint8_t type;
    tp_robot_id robot;
    uint8_t token;
    union {
        tp_log_set_log set_log;
        tp_log_enter_loader enter_loader;
    } u;
} tp_log_cmd;

/* ---- encoding and decoding -------------------------------------------- */

/* The encoded length of r, or 0 when it breaks a rule (unknown type, a
 * count or value out of range, robot 65535). */
size_t tp_log_len(const tp_log_rec *r);
/* Encode r into buf (capacity cap).  Returns the length, or 0 when r
 * breaks a rule or does not fit. */
size_t tp_log_encode(const tp_log_rec *r, uint8_t *buf, size_t cap);
/* Decode one host command (exactly len bytes): a tp_log_status.  (Decoding
 * records and encoding commands is the host's half: host/csrc/logdec.h.) */
int tp_log_cmd_decode(const uint8_t *buf, size_t len, tp_log_cmd *out);

/* The rules both halves apply: a ROUND record's fields within their
 * ranges (1/0); the length of a command type (0: unknown). */
int tp_log_round_ok(const tp_log_round *o);
size_t tp_log_cmd_len(uint8_t type);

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
