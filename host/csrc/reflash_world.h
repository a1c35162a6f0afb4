/*
 * reflash_world.h - a swarm re-flashed over the radio, simulated: N robots,
 * each a tp_reflash_rx over its own staging slot (a plain byte buffer behind
 * tp_flash_ops, with flash's rules), and one gateway (tp_reflash_tx).
 *
 * A round: the gateway's batch, broadcast with independent loss per packet
 * and robot (optionally Gilbert-Elliott bursts per robot), then the report
 * window: due robots report in slot order over the same lossy radio, to
 * the gateway and overheard by the others (suppression).  Faults by round
 * (tp_rw_fault).  Scheme TP_RW_RESEND is the baseline: uncoded packets
 * only, each round the packets some robot still lacks, requested
 * perfectly (the world reads the robots' bitmaps); a complete robot writes
 * its image through tp_stage_* like the others.
 *
 * The gateway is the host's (reflash_gateway.h), the one `flash --swarm
 * --port` runs.  The caller owns everything: tp_rw, and one buffer of
 * tp_rw_mem_size() bytes (8-aligned) for the robots, their flash and
 * bitmaps.
 */
#ifndef TRIPATROL_REFLASH_WORLD_H
#define TRIPATROL_REFLASH_WORLD_H

#include <stddef.h>
#include <stdint.h>

#include "reflash_gateway.h"
#include "tripatrol/reflash.h"

enum { TP_RW_RLNC = 0, TP_RW_RESEND = 1 };

enum {
    TP_RW_DIE = 1,   /* robot stops at round */
    TP_RW_REBOOT,    /* robot loses its RAM at round and starts again */
    TP_RW_JOIN,      /* robot is absent until round */
    TP_RW_FORGE,     /* a forged announcement (a higher version, a signature of
                             random bytes under the image's key id) at round */
    TP_RW_JUNK,      /* arg random DATA packets of the session at round */
    TP_RW_CORRUPT,   /* the round's first DATA has one byte changed (byte arg) */
    TP_RW_IMAGE2,    /* the gateway announces the second image at round */
    TP_RW_WRONG_KEY, /* robot's loader trusts another key (from the start) */
    TP_RW_RUNNING,   /* robot runs version arg (from the start) */
    TP_RW_FAULT_KINDS
};

typedef struct tp_rw_fault {
    int32_t round, kind, robot, arg;
} tp_rw_fault;

typedef struct tp_rw_cfg {
    int32_t robots;
    int32_t scheme;
    uint32_t map_code; /* TP_MAP_TPBOOT_*_CODE */
    double loss;
    int32_t burst; /* Gilbert-Elliott on */
    double p_enter, p_leave, loss_bad;
    uint64_t seed;
    const uint8_t *keys;  /* the key block every robot's loader trusts (TP_KEYBLOCK_SIZE) */
    const uint8_t *image; /* signed images: image, trailer, signature block */
    uint32_t image_size, version;
    const uint8_t *image_sig; /* its announcement's key id and signature (TP_RF_SIG_BYTES) */
    uint8_t kind, kind2;      /* TP_RF_KIND_* of each */
    const uint8_t *image2;
    uint32_t image2_size, version2;
    const uint8_t *image2_sig;
    uint32_t running; /* version every robot runs */
    const tp_rw_fault *faults;
    int32_t n_faults;
    int32_t max_rounds; /* 0: 2000 */
    int32_t window;     /* report slots (0: 16) */
} tp_rw_cfg;

typedef struct tp_rw_robot {
    tp_reflash_rx rx;
    tp_rf_ann ann;  /* where its announcements gather */
    tp_bootmap map; /* its staging slot (no keys: the chain checks the bytes) */
    tp_flash_ops ops;
    uint8_t *mem;     /* the staging slot's image pages, then its seal page */
    uint8_t *have;    /* resend: a bit per packet */
    uint32_t missing; /* resend: packets lacking */
    int32_t index;
    uint8_t present, dead, bad, resend_done;
    uint8_t keys[TP_KEYBLOCK_SIZE]; /* what its loader trusts */
    uint32_t running;
    uint32_t slot_pages; /* pages of mem: image pages, then the seal page */
} tp_rw_robot;

typedef struct tp_rw_totals {
    uint64_t radio_packets; /* every message the gateway sent, and reports */
    uint64_t gateway_packets;
    uint64_t data_packets;
    uint64_t reports;        /* sent by robots */
    uint64_t reports_heard;  /* by the gateway */
    uint64_t attack_packets; /* injected by the faults (not counted above) */
    uint64_t image_packets;  /* the (last) image's bytes / payload, rounded up */
    uint64_t confirmed;      /* robots the gateway confirmed VERIFIED (roll call);
                                   resend: those verified (its requests are perfect) */
    uint64_t roll_calls;     /* roll calls the gateway sent */
    uint64_t confirms;       /* CONFIRMs the gateway sent (in gateway_packets) */
} tp_rw_totals;

typedef struct tp_rw {
    tp_rw_cfg cfg;
    tp_rw_robot *bots;
    uint8_t *flash;
    uint32_t slot_pages; /* pages of flash per robot (image pages + seal page) */
    uint32_t page;
    uint32_t packets; /* resend: pages * k */
    uint64_t rng;
    int32_t round;
    int32_t done;         /* 1 done, 2 gave up, 3 round cap, 4 incomplete (a robot
                                   never confirmed) */
    int32_t poll_window;  /* of the last POLL sent: the slots of its window */
    int32_t image_no;     /* 1 or 2: the image announced */
    int32_t corrupt_byte; /* >= 0: the next DATA gets that byte changed */
    const uint8_t *img;
    uint32_t img_size, img_version;
    uint8_t img_kind;
    tp_rw_gw gw; /* the gateway (reflash_gateway.h), its bitmap of robots confirmed */
    tp_rw_totals t;
} tp_rw;

size_t tp_rw_mem_size(const tp_rw_cfg *cfg);
/* 0, or -1 (bad configuration or buffer too small). */
int tp_rw_init(tp_rw *w, const tp_rw_cfg *cfg, void *mem, size_t len);
/* One round: 1 while the transfer goes on, 0 when over (w->done says why). */
int tp_rw_round(tp_rw *w);

typedef struct tp_rw_info {
    int32_t state; /* TP_RF_STATE_*, or -1 absent, -2 dead */
    int32_t page, rank, pages;
    uint32_t version;
    int32_t staged_ok; /* the slot holds the current image byte for byte, STAGED, and
                                   it verifies as the robot's loader will check it */
    int32_t confirmed; /* the gateway confirmed it (rlnc) */
    tp_reflash_counts count;
} tp_rw_info;

int tp_rw_robot_info(tp_rw *w, int32_t i, tp_rw_info *out);
/* robots per state: [0] idle [1] receiving [2] verified [3] refused [4] absent [5] dead;
 * returns the mean progress 0..1 (pages done and rank, over robots present) */
double tp_rw_states(const tp_rw *w, int32_t counts[6]);

/* A gateway outside the world (a host's, through a bridge robot): its
 * messages go to the robots with tp_rw_radio; after its POLL,
 * tp_rw_window runs the report window (the round's faults first) and
 * writes the answers the gateway hears (REPORTs and TALLYs) to out, a
 * record of TP_RW_REC bytes each (its length, then the message), as many
 * as cap holds; it returns their count. */
#define TP_RW_REC (1u + TP_RF_MSG_MAX)
void tp_rw_radio(tp_rw *w, const uint8_t *msg, size_t len);
size_t tp_rw_window(tp_rw *w, uint8_t *out, size_t cap);

/* for Python, to which tp_rw is opaque */
size_t tp_rw_sizeof(void);
int tp_rw_totals_of(const tp_rw *w, tp_rw_totals *out, int32_t *rounds, int32_t *done,
                    int32_t *image_no);

#endif /* TRIPATROL_REFLASH_WORLD_H */
