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
 * main loop takes it (up to about 2 ms behind a page's SHA-256 and its
 * write; a new announcement's signature, tens of milliseconds, makes that
 * window's report late, and it is not sent), and the
 * report leaves at the first pass after its slot opened (SysTick wakes
 * the loop every millisecond): the start of a slot is known to within
 * about 3 ms, so a slot of 5 ms keeps two neighbouring slots' reports
 * apart at either data rate.  The gateway must listen for window *
 * slot_ms from the end of its POLL, and a little more (a slot's report
 * ends up to 1 ms after it).
 *
 * Signatures: a robot verifies an announcement's signature (one Ed25519
 * verification, tens of milliseconds on a robot) only for an image it
 * would take, and at most once per check_ms (TP_REFLASH_NODE_CHECK_MS):
 * while it patrols (tp_reflash_offer) and while it re-flashes (the
 * engine's gate).  A forger who sends a forged announcement without end
 * thus takes at most one verification a check_ms of the robot's time, and
 * nothing of its patrol state; its cost is the radio he jams.
 *
 * Caller-owned state, no globals, no allocation, never blocking; every
 * length checked.
 */
#ifndef TRIPATROL_REFLASH_NODE_H
#define TRIPATROL_REFLASH_NODE_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/reflash.h"

#define TP_REFLASH_NODE_SLOT_MS 5u /* a report slot (the default; see above): the bridge's too */
#define TP_REFLASH_NODE_QUIET_MS 10000u /* no re-flash message for this long: give up */
#define TP_REFLASH_NODE_CHECK_MS 1000u  /* at most one signature verified in this time */

/* What tp_reflash_node_poll says. */
enum {
    TP_RFN_BUSY = 0,  /* keep going */
    TP_RFN_DONE = 1,  /* VERIFIED and confirmed by the gateway: reset into the loader */
    TP_RFN_QUIET = -1 /* nothing heard for quiet_ms: the session is over without it */
};

/* Sends one message: 1 when taken (the port's radio send, tripatrol/port.h). */
typedef int (*tp_reflash_node_send_fn)(void *ctx, const uint8_t *data, uint8_t len);

typedef struct tp_reflash_node {
    tp_reflash_rx rx;
    uint32_t slot_ms, quiet_ms;
    uint32_t window_at;  /* ms: the last POLL heard (its window's start) */
    uint32_t heard_at;   /* ms: the last re-flash message heard */
    uint8_t window;      /* the last POLL's window (slots) */
    uint8_t polled;      /* a POLL was heard since init */
    uint32_t sent;       /* reports sent */
    uint32_t late;       /* reports not sent: their slot had passed */
    uint32_t unsent;     /* reports the radio did not take */
    uint32_t checked_at; /* ms: the last signature verified */
    uint8_t checked;     /* one was (else the gate is open) */
} tp_reflash_node;

/* cfg as tp_reflash_rx_init takes it; slot_ms and quiet_ms 0 for the
 * defaults.  now_ms starts the quiet count.  0, or -1 (tp_reflash_rx_init
 * refused cfg, or n is NULL). */
int tp_reflash_node_init(tp_reflash_node *n, const tp_reflash_rx_cfg *cfg, uint32_t slot_ms,
                         uint32_t quiet_ms, uint32_t now_ms);

/* Start the transfer of cfg.ann's announcement, which the caller verified
 * at checked_ms (tp_reflash_offer_hear said so): that verification counts
 * for the check window. */
void tp_reflash_node_begin(tp_reflash_node *n, uint32_t checked_ms);

/* A radio message heard (any type: those below 0xE0 are ignored). */
void tp_reflash_node_hear(tp_reflash_node *n, const uint8_t *msg, size_t len, uint32_t now_ms);

/* Sends the report when its slot has come; then TP_RFN_DONE (VERIFIED,
 * and a CONFIRM of the session held its bit), TP_RFN_QUIET (no re-flash
 * message for quiet_ms, whatever the state: a REFUSED robot stays until
 * the session is over, so that it answers the roll calls and is not
 * taken again by the ANNOUNCE's repeats) or TP_RFN_BUSY. */
int tp_reflash_node_poll(tp_reflash_node *n, uint32_t now_ms, tp_reflash_node_send_fn send,
                         void *ctx);

/* While a robot patrols: the announcement it gathers, and when it last
 * verified one (caller-owned, apart from the patrol's memory: the engine
 * goes on with ann once the patrol ends). */
typedef struct tp_reflash_offer {
    tp_rf_ann ann;
    uint32_t checked_at; /* ms: the last signature verified */
    uint8_t checked;     /* one was (else the gate is open) */
    uint32_t checks;     /* signatures verified */
    uint32_t refused;    /* whole announcements not worth the patrol: malformed, no key,
                             forged, not newer */
    uint32_t deferred;   /* whole announcements left: the last check was too recent */
} tp_reflash_offer;

void tp_reflash_offer_init(tp_reflash_offer *o);

/* A radio message heard while patrolling, at now_ms (types below 0xE0 and
 * others than ANNOUNCE and ANNOUNCE_SIG are ignored): 1 when it completed
 * a genuine announcement the engine would take (its fields fit map, its
 * key is in `keys`, its version is above `running`, or above the list's
 * seq for a key update): leave the patrol and hand o->ann to the engine.
 * Else 0, and the patrol goes on untouched.  The signature is verified at
 * most once per check_ms (0: TP_REFLASH_NODE_CHECK_MS), and only for an
 * announcement that passed every cheaper check. */
int tp_reflash_offer_hear(tp_reflash_offer *o, const tp_bootmap *map, const tp_bootapi *api,
                          const uint8_t *keys, uint32_t running, const uint8_t *msg, size_t len,
                          uint32_t now_ms, uint32_t check_ms);

#endif /* TRIPATROL_REFLASH_NODE_H */
