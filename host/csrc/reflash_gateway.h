/*
 * reflash_gateway.h - the gateway of a swarm re-flash on the host: the
 * firmware's engine (tp_reflash_tx) over a signed image in memory, with
 * its bitmap of the robots confirmed.  One gateway for both ways a swarm
 * is re-flashed from the host: the simulated world (reflash_world.c) runs
 * it against its robots, and `tripatrol flash --swarm --port` against real
 * robots behind a bridge robot (tripatrol.reflash.Gateway), so the world
 * measures the gateway that goes on the air.  Caller-owned state, no
 * allocation.
 */
#ifndef TRIPATROL_REFLASH_GATEWAY_H
#define TRIPATROL_REFLASH_GATEWAY_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/reflash.h"

/* The gateway engine alone over an image in memory, for a host that
 * drives real robots (through a bridge robot's radio): the same
 * tp_reflash_tx as in the world. */
typedef struct tp_rw_gw {
    tp_reflash_tx tx;
    const uint8_t *img;
    uint32_t size;
    uint8_t confirmed[65536u / 8u]; /* every u16 robot id */
} tp_rw_gw;

typedef struct tp_rw_gw_cfg {
    const uint8_t *img; /* the signed image's bytes sent (image, trailer, signature block) */
    uint32_t size, version;
    uint8_t kind;       /* TP_RF_KIND_* */
    const uint8_t *sig; /* its announcement's key id and signature (TP_RF_SIG_BYTES) */
    uint8_t session;
    uint8_t window;         /* report slots (0: the engine's default) */
    uint16_t swarm;         /* robots expected */
    uint16_t loss_permille; /* the operator's loss estimate (at most 950 taken) */
    uint32_t ids;           /* robot ids 0..ids-1 it may confirm (0: every u16 id) */
} tp_rw_gw_cfg;

size_t tp_rw_gw_sizeof(void);
/* 0, or -1 (no image, or tp_reflash_tx_init refused). */
int tp_rw_gw_setup(tp_rw_gw *g, const tp_rw_gw_cfg *cfg);
/* tp_rw_gw_setup with the default window, every u16 id confirmable. */
int tp_rw_gw_init(tp_rw_gw *g, const uint8_t *img, uint32_t size, uint32_t version, uint8_t kind,
                  const uint8_t *sig, uint8_t session, uint16_t swarm, uint16_t loss_permille);
size_t tp_rw_gw_next(tp_rw_gw *g, uint8_t *out, size_t cap);
void tp_rw_gw_report(tp_rw_gw *g, const uint8_t *msg, size_t len);
/* tp_reflash_tx_end_window: TP_RF_TX_RUNNING (0), DONE (1), GAVE_UP (2)
 * or INCOMPLETE (3). */
int tp_rw_gw_end_window(tp_rw_gw *g);
/* The robots confirmed VERIFIED: the bitmap (bit id % 8 of byte id / 8),
 * its bytes in *len, and their count in *count. */
const uint8_t *tp_rw_gw_confirmed(const tp_rw_gw *g, uint32_t *len, uint32_t *count);

/* What the announcement of the signed image img (size bytes sent) says to
 * a robot of map_code, the bytes its signature covers (tripatrol image
 * sign signs them): the page chain computed, its head in the statement.
 * 0, or -1 (too many pages). */
int tp_rw_statement(const uint8_t *img, uint32_t size, uint32_t version, uint8_t kind,
                    uint32_t map_code, uint8_t out[TP_RF_STATEMENT_SIZE]);

#endif /* TRIPATROL_REFLASH_GATEWAY_H */
