/*
 * tripatrol/reflash_node.h - the robot's re-flash engine (tp_reflash_rx,
 * tripatrol/reflash.h) on a real radio: the timing the simulated world
 * does in its own loop.
 *
 * The caller hands every radio message of type >= 0xE0 to
 * tp_reflash_node_hear with the time it took it from its queue, and calls
 * tp_reflash_node_poll often (every main-loop pass, at least once a
 * millisecond while a window is open).  After a POLL the window starts
 * when the POLL was heard; the robot's report slot s (tp_reflash_rx_
 * report_slot) is the interval [start + s * slot_ms, start + (s + 1) *
 * slot_ms).  Poll sends the report in its slot; a report whose slot has
 * passed (the robot was busy: a page written to flash stalls it for
 * milliseconds) is not sent, so that it never lands in another robot's
 * slot or after the gateway stopped listening (counted in `late`; the
 * gateway polls again).
 *
 * Slot timing (TP_REFLASH_NODE_SLOT_MS): a REPORT is a 32-byte packet,
 * 329 us on the air at 1 Mbit/s (165 us at 2), plus 130 us for the
 * chip's switch to sending and 130 us back to listening.  The robot's
 * clock counts whole milliseconds, the POLL waits in the queue until the
 * main loop takes it (up to about 2 ms behind a page's HMAC), and the
 * report leaves at the first pass after its slot opened (SysTick wakes
 * the loop every millisecond): the start of a slot is known to within
 * about 3 ms, so a slot of 5 ms keeps two neighbouring slots' reports
 * apart at either data rate.  The gateway must listen for window *
 * slot_ms from the end of its POLL, and a little more (a slot's report
 * ends up to 1 ms after it).
 *
 * Caller-owned state, no globals, no allocation, never blocking; every
 * length checked.
 */
#ifndef TRIPATROL_REFLASH_NODE_H
#define TRIPATROL_REFLASH_NODE_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/reflash.h"

#define TP_REFLASH_NODE_SLOT_MS 5u      /* a report slot (the default; see above): the bridge's too */
#define TP_REFLASH_NODE_QUIET_MS 10000u /* no re-flash message for this long: give up */

/* What tp_reflash_node_poll says. */
enum {
    TP_RFN_BUSY = 0,    /* keep going */
    TP_RFN_DONE = 1,    /* VERIFIED and confirmed by the gateway: reset into the loader */
    TP_RFN_QUIET = -1   /* nothing heard for quiet_ms: the session is over without it */
};

/* Sends one message: 1 when taken (the port's radio send, tripatrol/port.h). */
typedef int (*tp_reflash_node_send_fn)(void *ctx, const uint8_t *data, uint8_t len);

typedef struct tp_reflash_node {
    tp_reflash_rx rx;
    uint32_t slot_ms, quiet_ms;
    uint32_t window_at;   /* ms: the last POLL heard (its window's start) */
    uint32_t heard_at;    /* ms: the last re-flash message heard */
    uint8_t window;       /* the last POLL's window (slots) */
    uint8_t polled;       /* a POLL was heard since init */
    uint32_t sent;        /* reports sent */
    uint32_t late;        /* reports not sent: their slot had passed */
    uint32_t unsent;      /* reports the radio did not take */
} tp_reflash_node;

/* cfg as tp_reflash_rx_init takes it; slot_ms and quiet_ms 0 for the
 * defaults.  now_ms starts the quiet count.  0, or -1 (tp_reflash_rx_init
 * refused cfg, or n is NULL). */
int tp_reflash_node_init(tp_reflash_node *n, const tp_reflash_rx_cfg *cfg, uint32_t slot_ms,
                         uint32_t quiet_ms, uint32_t now_ms);

/* A radio message heard (any type: those below 0xE0 are ignored). */
void tp_reflash_node_hear(tp_reflash_node *n, const uint8_t *msg, size_t len, uint32_t now_ms);

/* Sends the report when its slot has come; then TP_RFN_DONE (VERIFIED,
 * and a CONFIRM of the session held its bit), TP_RFN_QUIET (no re-flash
 * message for quiet_ms, whatever the state: a REFUSED robot stays until
 * the session is over, so that it answers the roll calls and is not
 * taken again by the ANNOUNCE's repeats) or TP_RFN_BUSY. */
int tp_reflash_node_poll(tp_reflash_node *n, uint32_t now_ms, tp_reflash_node_send_fn send, void *ctx);

/* Before a robot gives anything up for a re-flash: 1 only for an ANNOUNCE
 * of the right length whose tag8 verifies under the key and whose version
 * is above `running`; else 0 (a forged or replayed old announcement never
 * stops a robot's patrol). */
int tp_reflash_node_worth(const uint8_t *key, uint32_t key_len, uint32_t running, const uint8_t *msg,
                          size_t len);

#endif /* TRIPATROL_REFLASH_NODE_H */
