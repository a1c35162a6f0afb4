/*
 * tripatrol/reflash_bridge.h - the gateway robot of `tripatrol flash IMAGE
 * --swarm --port`: a serial-to-radio bridge.  The host runs the gateway
 * engine (tp_reflash_tx) and sends its radio messages framed as log
 * records are (COBS + CRC-16, tripatrol/frame.h); the bridge puts each on
 * the air and, after a POLL, frames back the REPORTs it heard in the
 * report window, then a frame of the one byte TP_RF_MSG_POLL: the window
 * is over.
 *
 * Host bytes (tp_reflash_bridge_host): every decoded record that is a
 * re-flash message (type >= 0xE0, at most TP_RF_MSG_MAX bytes; a POLL
 * exactly TP_RF_POLL_LEN) goes to the radio through cfg.send, in order;
 * a message the radio does not take waits in a queue of
 * TP_REFLASH_BRIDGE_QUEUE and is offered again by tp_reflash_bridge_poll.
 * Anything else is dropped and counted.
 *
 * The window opens when the radio took the POLL and lasts window *
 * slot_ms + margin_ms (a POLL's window 0 counts as 1, as the robots count
 * it).  The robots' report slot s is [s * slot_ms, (s + 1) * slot_ms)
 * after they heard the POLL (tripatrol/reflash_node.h), so the last slot
 * ends window * slot_ms after it.  The margin (TP_REFLASH_BRIDGE_MARGIN_MS,
 * one slot) covers what lies between the bridge's clock and the end of
 * the last report: the POLL queued in the chip behind up to two DATA
 * (about 1.4 ms at 1 Mbit/s), both clocks counting whole milliseconds
 * (2 ms), the report's time on the air and the bridge's interrupt (0.5 ms).
 *
 * While a window is open (from a POLL queued until its end frame went
 * out) records from the host are REFUSED: dropped and counted in `busy`,
 * never queued.  Sending during a window would land on the robots' report
 * slots, and the host's gateway (host/tripatrol/cli/flash_swarm.py) sends
 * its next batch only after the end frame, so only a host that lost track
 * (restarted, timed out) sends then; the radio loses what it refuses like
 * any other loss.
 *
 * Radio messages (tp_reflash_bridge_hear, with the millisecond each was
 * heard, however late the caller hands it over): a REPORT of
 * TP_RF_REPORT_LEN bytes heard in the window is framed to the host through
 * cfg.out at once; anything heard outside a window (`outside`) or that is
 * not such a REPORT (`not_report`) is dropped and counted.  A report the
 * host link has no room for is lost (`out_lost`); the end frame is offered
 * again until it fits (the host waits for it).
 *
 * Caller-owned state, no globals, no allocation, never blocking; every
 * length checked.  Time is milliseconds from the caller's clock, compared
 * by unsigned differences (right across the clock's wrap).
 */
#ifndef TRIPATROL_REFLASH_BRIDGE_H
#define TRIPATROL_REFLASH_BRIDGE_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/frame.h"
#include "tripatrol/reflash_node.h"

#define TP_REFLASH_BRIDGE_MARGIN_MS 5u /* after the last slot (see above) */
#define TP_REFLASH_BRIDGE_QUEUE 4u     /* messages waiting for the radio */
/* a framed re-flash message: record + CRC + COBS code + delimiter */
#define TP_REFLASH_BRIDGE_WIRE (TP_RF_MSG_MAX + 4u)

/* Puts one message on the radio: 1 when taken, else 0 (offered again). */
typedef int (*tp_reflash_bridge_send_fn)(void *ctx, const uint8_t *data, uint8_t len);
/* Writes bytes to the host: 1 when all were taken, 0 when none were
 * (there was no room). */
typedef int (*tp_reflash_bridge_out_fn)(void *ctx, const uint8_t *data, size_t len);

typedef struct tp_reflash_bridge_cfg {
    uint32_t slot_ms;   /* 0: TP_REFLASH_NODE_SLOT_MS, the robots' default */
    uint32_t margin_ms; /* 0: TP_REFLASH_BRIDGE_MARGIN_MS */
    tp_reflash_bridge_send_fn send;
    void *send_ctx;
    tp_reflash_bridge_out_fn out;
    void *out_ctx;
} tp_reflash_bridge_cfg;

typedef struct tp_reflash_bridge_stats {
    uint32_t relayed; /* messages the radio took */
    uint32_t windows; /* windows ended (end frames sent) */
    uint32_t reports; /* REPORTs framed to the host */
    /* dropped, from the host */
    uint32_t not_reflash; /* empty, or type below 0xE0 */
    uint32_t too_long;    /* longer than TP_RF_MSG_MAX */
    uint32_t bad_poll;    /* a POLL of another length than TP_RF_POLL_LEN */
    uint32_t busy;        /* sent while a window was open (refused) */
    uint32_t full;        /* the radio's queue was full */
    /* dropped, from the radio */
    uint32_t outside;    /* heard outside a window */
    uint32_t not_report; /* heard in a window, not a REPORT */
    uint32_t out_lost;   /* a REPORT the host link had no room for */
} tp_reflash_bridge_stats;

typedef struct tp_reflash_bridge {
    tp_reflash_bridge_cfg cfg;
    tp_frame_decoder dec; /* the host's bytes; its drop counts are the frames' */
    uint8_t rec[TP_FRAME_MAX_RECORD];
    uint8_t q[TP_REFLASH_BRIDGE_QUEUE][TP_RF_MSG_MAX];
    uint8_t q_len[TP_REFLASH_BRIDGE_QUEUE];
    uint8_t q_head, q_count;
    uint8_t poll_queued; /* a POLL waits in the queue: its window has begun for the host */
    uint8_t state;       /* TP_RFB_IDLE, _OPEN, _ENDING */
    uint32_t open_at;    /* ms: the radio took the POLL */
    uint32_t length;     /* ms: window * slot_ms + margin_ms */
    tp_reflash_bridge_stats stats;
} tp_reflash_bridge;

enum {
    TP_RFB_IDLE = 0,  /* relaying */
    TP_RFB_OPEN = 1,  /* listening for reports */
    TP_RFB_ENDING = 2 /* the window is over, its end frame not yet taken */
};

/* 0, or -1 (b or cfg NULL, no send or out callback). */
int tp_reflash_bridge_init(tp_reflash_bridge *b, const tp_reflash_bridge_cfg *cfg);

/* Bytes from the host, all consumed (what cannot be relayed is counted). */
void tp_reflash_bridge_host(tp_reflash_bridge *b, const uint8_t *data, size_t len, uint32_t now_ms);

/* A radio message heard at at_ms (any type). */
void tp_reflash_bridge_hear(tp_reflash_bridge *b, const uint8_t *msg, size_t len, uint32_t at_ms);

/* Often (every main-loop pass, at least once a millisecond): ends the
 * window when its time is over (the end frame), offers the queue to the
 * radio again.  Hand over what was heard first: a message heard in time
 * but handed over after the window ended counts as outside. */
void tp_reflash_bridge_poll(tp_reflash_bridge *b, uint32_t now_ms);

/* 1 from the moment a POLL is queued until its end frame was taken, else 0. */
int tp_reflash_bridge_busy(const tp_reflash_bridge *b);

#endif /* TRIPATROL_REFLASH_BRIDGE_H */
