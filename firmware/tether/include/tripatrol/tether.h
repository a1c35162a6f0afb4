/*
 * tether.h - the tether's messages (protocol/tether.json, tether.md): what a
 * robot image under QEMU lacks (IR, radio, motion, the round tick) carried
 * as COBS + CRC-16 frames over its UART1 from the emulator's world.
 *
 * One portable codec serves both ends: the board (main.c) decodes what the
 * host sends and encodes its answers; the host (firmware/tether in its core,
 * through
 * cffi) does the reverse, and frames a robot's whole inbox in one call.
 * Records are the bytes inside a frame (tripatrol/frame.h), at most
 * TP_FRAME_MAX_RECORD; multi-byte fields big-endian.  No allocation, no
 * globals.
 */
#ifndef TRIPATROL_TETHER_H
#define TRIPATROL_TETHER_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/node.h"

#ifdef __cplusplus
extern "C" {
#endif

/* TP_TETHER_VERSION, the type codes (enum tp_tether_type, host -> board
 * 1..11, board -> host 64..68), the lengths and field offsets are
 * protocol/tether.json's, generated: */
#include "tripatrol/proto_tether.h"

/* The largest rx payload, TP_TETHER_RX_DATA_MAX, is one receive-queue slot
 * (rxq.h TP_RXQ_DATA_MAX). */

/* setup: the fields of tp_node_cfg, by name, without the event sink. */
typedef struct tp_tether_setup {
    uint16_t id;
    uint8_t role, policy, nbr_timeout, announce_period, publish_repeat, reply_timeout, max_retries,
        cache_ttl, cache_hold, backoff, locate_wait;
    uint16_t first_round;
    uint64_t seed;
    uint16_t round_ms;
} tp_tether_setup;

typedef struct tp_tether_side {
    uint16_t nbr;
} tp_tether_side;

typedef struct tp_tether_owned {
    uint32_t tri;
    uint16_t a, b, c;
} tp_tether_owned;

typedef struct tp_tether_place {
    uint32_t tri;
    uint16_t owner, a, b, c;
} tp_tether_place;

typedef struct tp_tether_rx {
    uint8_t chan, bearing, len;
    uint8_t data[TP_TETHER_RX_DATA_MAX];
} tp_tether_rx;

/* packet: a raw radio packet, the nRF24L01's 32 bytes (TP_TETHER_PACKET_DATA_LEN) */
typedef struct tp_tether_packet {
    uint8_t data[TP_TETHER_PACKET_DATA_LEN];
} tp_tether_packet;

typedef struct tp_tether_round {
    uint8_t moved;
} tp_tether_round;

/* heard: an IR frame for the navigation (tp_nav_hear's arguments), before
 * the round's rx messages; drive: one motor period (the heading and the
 * odometer, the bump bits), answered by wheels (tp_nav_control's command
 * and the navigation's state). */
typedef struct tp_tether_heard {
    uint16_t id;
    uint8_t bearing, flags;
    uint16_t range_mm;
    int16_t heading_mrad;
} tp_tether_heard;

typedef struct tp_tether_drive {
    int16_t theta_mrad;
    uint32_t odometer_mm;
    uint8_t bumps;
} tp_tether_drive;

/* nav: the navigation's configuration (tp_nav_cfg's fields, by name) */
typedef struct tp_tether_nav {
    int16_t cruise_mms, back_mms;
    uint16_t back_mm, turn_gain, rv_max, arrive_gap;
    uint8_t max_rounds, lost_rounds, max_bumps, reaim_deg;
} tp_tether_nav;

typedef struct tp_tether_wheels {
    int16_t tv, rv;
    uint8_t state;
} tp_tether_wheels;

typedef struct tp_tether_boot {
    uint8_t version;
    uint32_t hash;
    uint16_t node_size;
    uint8_t inbox_max, rxq_len, nbr_max, tri_max, owned_max, radio_tx_max;
    uint32_t tick_hz;
} tp_tether_boot;

typedef struct tp_tether_ack {
    uint8_t code;
    int8_t rc;
} tp_tether_ack;

/* sent: what one round put out through the port, as an outbox (only its
 * used parts are meaningful, as tp_node_step leaves it). */
typedef struct tp_tether_sent {
    uint16_t now;
    uint32_t ticks;
    uint8_t rx_dropped;
    tp_outbox out;
} tp_tether_sent;

typedef struct tp_tether_stats {
    uint32_t rounds, ticks_max, ticks_total, stack_used, stack_size, rx_dropped, ir_unsent,
        radio_unsent, log_frames, bad_frames, foreign;
} tp_tether_stats;

typedef struct tp_tether_msg {
    uint8_t type; /* tp_tether_type: which member of u */
    union tp_tether_body {
        tp_tether_setup setup;
        tp_tether_side side;
        tp_tether_owned owned;
        tp_tether_place place;
        tp_tether_rx rx;
        tp_tether_round round;
        tp_tether_packet packet;
        tp_tether_heard heard;
        tp_tether_drive drive;
        tp_tether_nav nav;
        tp_tether_wheels wheels;
        tp_tether_boot boot;
        tp_tether_ack ack;
        tp_tether_sent sent;
        tp_tether_stats stats;
    } u;
} tp_tether_msg;

/* One message as a record (unframed).  Returns its length, or 0 when a
 * field breaks the description (a range, a length) or cap is too small. */
size_t tp_tether_encode(const tp_tether_msg *m, uint8_t *rec, size_t cap);

/* Why tp_tether_decode refused a record: negative; tp_tether_strerror
 * says it in words ("ok" for TP_TETHER_OK; NULL for a code it does not
 * know). */
typedef enum tp_tether_err {
    TP_TETHER_OK = 0,
    TP_TETHER_EUNKNOWN = -1, /* no message has this type */
    TP_TETHER_ELENGTH = -2,  /* shorter or longer than its type's description */
    TP_TETHER_ERANGE = -3    /* a field's value outside its range */
} tp_tether_err;
const char *tp_tether_strerror(int rc);

/* A record back into a message: TP_TETHER_OK, or the first tp_tether_err
 * met (a record that is not a well formed tether message). */
int tp_tether_decode(const uint8_t *rec, size_t len, tp_tether_msg *m);

/* One message, framed (tp_frame_encode): bytes written, or 0. */
size_t tp_tether_frame(const tp_tether_msg *m, uint8_t *out, size_t cap);

/* ---- host side ------------------------------------------------------------ */
/* A robot's round as the host sends it: one framed rx per message of the
 * inbox, in order, then the framed round (moved = in->moved).  Returns the
 * bytes written, or 0 when cap is too small or a message is longer than
 * TP_TETHER_RX_DATA_MAX.  TP_TETHER_ROUND_WIRE_MAX(n) bytes always suffice. */
#define TP_TETHER_RX_WIRE_MAX (TP_TETHER_RX_MAX_LEN + 2u + 2u + 1u)
#define TP_TETHER_ROUND_WIRE_MAX(n) ((size_t)(n)*TP_TETHER_RX_WIRE_MAX + 8u)
size_t tp_tether_frame_round(const tp_inbox *in, uint8_t *out, size_t cap);

/* The used parts of two outboxes (beacon, radio packets, move) are equal:
 * 1, else 0. */
int tp_tether_outbox_equal(const tp_outbox *a, const tp_outbox *b);
/* Copy the used parts of src into dst. */
void tp_tether_outbox_copy(tp_outbox *dst, const tp_outbox *src);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_TETHER_H */
