/*
 * tripatrol/reflash.h - re-flashing a swarm over the radio: the robot's
 * engine (tp_reflash_rx) and the gateway's (tp_reflash_tx), both portable
 * so that a robot can be the gateway.  Messages: protocol/boot.json
 * "reflash" (TP_RF_* in bootproto.h); pages are coded with tripatrol/rlnc.h.
 *
 * A round: the gateway sends a batch (ANNOUNCE when due, DATA, then
 * POLL), then listens for REPORTs during `window` slots.  Only robots
 * lacking something report (and idle ones, so that the gateway announces
 * again), each in a slot of the window chosen by how far behind it is
 * (the worst first), and a robot that overhears a report at least as bad
 * as its own stays quiet: the gateway hears the worst deficit of the page
 * in one or two reports.  A page's first batch is its k uncoded packets
 * and enough coded ones to complete the whole swarm with probability 0.9;
 * repairs are sized from the worst deficit reported.  A silent window
 * means nobody lacks the page; the gateway polls up to `confirm` times (a
 * lost report must not skip a page) and moves on.
 *
 * The page chain: a page is k packets of payload bytes, the first
 * TP_RF_PAGE_IMAGE of them the image's (0xFF past its end), the last
 * TP_RF_TAG_LEN the tag of the next page (0xFF in the last page).  A
 * page's tag is HMAC(key, 'PAGE' + version + page + its k * payload
 * bytes) cut to 8 bytes, and the ANNOUNCE (itself tagged) carries page
 * 0's.  So a robot checks every page the moment it decodes it, against a
 * tag it already holds, and no message carries tags: a lost one cannot
 * stall a robot.
 *
 * The roll call: every page served and a quiet period (the loss estimate
 * sizes it) passed, the gateway sends POLL with page TP_RF_POLL_ROLL_CALL
 * (0xFF) and a window of the robots it has not confirmed yet.  EVERY
 * robot answers a roll call, whatever its state and never suppressed, in
 * slot (robot id mod window).  A REPORT VERIFIED of this session and
 * version confirms its robot in the caller's bitmap (cfg.confirmed); the
 * gateway is DONE only once cfg.swarm robots are confirmed (and no robot
 * of the transfer said it lacks something in that window).  A robot
 * answering RECEIVING sends the gateway back to its page (and to another
 * roll call after it); after as many roll calls without a new
 * confirmation as the quiet period has windows it ends INCOMPLETE (a robot
 * died, refused, or never heard it).  After each roll call's window (and
 * any window that confirmed a robot) the next batch opens with CONFIRM
 * messages: the confirmed ids, one message per TP_RF_CONFIRM_IDS ids that
 * hold one.  A VERIFIED robot that sees its own bit in a CONFIRM of its
 * session answers no more roll calls of that session, so each roll call
 * costs about one report per robot not yet confirmed (one that missed the
 * CONFIRM answers again and is confirmed again: harmless).  The world
 * does not model collisions: the window is sized for the unconfirmed
 * robots, the only ones that answer (its width changes with each roll
 * call without progress, so that two robots do not share every slot).
 *
 * Robot: an ANNOUNCE whose tag8 verifies under the robot's key, of a
 * version above the one it runs and above any it holds, starts a transfer
 * (tp_stage_begin on its staging slot).  DATA of its session for the
 * first page it lacks goes to its decoder; a complete page whose tag
 * matches the one it holds is written (tp_stage_write) and its last bytes
 * are the next page's tag; one that does not match is dropped and the page
 * starts again.  After the last page the trailer's version must be the one
 * announced, and tp_stage_finish (the signature under the map's key, the
 * version against the run slot's image) marks it STAGED (VERIFIED), or the
 * robot is REFUSED.  Every message refused is counted.
 *
 * Caller-owned state, no globals, no allocation, never blocking; every
 * length checked (a message of the wrong length is counted and dropped).
 */
#ifndef TRIPATROL_REFLASH_H
#define TRIPATROL_REFLASH_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/bootimage.h"
#include "tripatrol/bootproto.h"
#include "tripatrol/bootslot.h"
#include "tripatrol/rlnc.h"

#define TP_RF_DATA_HEAD 4u       /* type, page, seed u16 */
#define TP_RF_DATA_LEN (TP_RF_DATA_HEAD + TP_RF_PAYLOAD)
#define TP_RF_ANNOUNCE_LEN 30u
#define TP_RF_POLL_LEN 4u
#define TP_RF_REPORT_LEN 11u
#define TP_RF_CONFIRM_LEN 30u
#define TP_RF_CONFIRM_IDS 200u  /* robot ids one CONFIRM covers, at most (its 25-byte bitmap) */
#define TP_RF_MSG_MAX 30u
#define TP_RF_PAGES_MAX 254u     /* page indices are u8; "page = pages" means all in;
                                    0xFF is the roll call's */
#define TP_RF_POLL_ROLL_CALL 0xFFu /* POLL page: roll call, every robot answers */
#define TP_RF_PAGE_BYTES (TP_RF_K * TP_RF_PAYLOAD)           /* a page, as coded */
#if TP_RLNC_K_MAX < TP_RF_K || TP_RLNC_PAYLOAD_MAX < TP_RF_PAYLOAD
#error "the decoder (TP_RLNC_K_MAX, TP_RLNC_PAYLOAD_MAX) must hold a re-flash page (TP_RF_K, TP_RF_PAYLOAD)"
#endif
#define TP_RF_PAGE_IMAGE (TP_RF_PAGE_BYTES - TP_RF_TAG_LEN)   /* the image's bytes in it */

/* Refusals and events, counted per robot (and totalled by a gateway for
 * the reports it hears). */
typedef struct tp_reflash_counts {
    uint32_t forged;         /* ANNOUNCE whose tag8 does not verify */
    uint32_t old_version;    /* ANNOUNCE not newer than what runs or is held */
    uint32_t conflict;       /* ANNOUNCE of the version held with another page-0 tag */
    uint32_t wrong_session;  /* DATA/POLL/CONFIRM of another session (or none) */
    uint32_t malformed;      /* a length or a field out of range */
    uint32_t bad_page;       /* a decoded page whose tag did not verify */
    uint32_t bad_image;      /* the complete image refused (signature, version, check) */
    uint32_t flash;          /* the staging slot refused an erase or a write */
    uint32_t abandoned;      /* a transfer left for a newer version */
    uint32_t started;        /* transfers begun */
} tp_reflash_counts;

/* ---- the robot ----------------------------------------------------------- */

typedef struct tp_reflash_rx_cfg {
    const tp_bootmap *map;      /* its staging slot, with the key (tp_stage_finish checks
                                   the signature and the version with it) */
    const tp_flash_ops *flash;
    const uint8_t *key;         /* the lab key: tags and the image signature */
    uint32_t key_len;           /* TP_SIG_KEY_MIN..TP_SIG_KEY_MAX */
    uint32_t running;           /* version of the image it runs */
    uint16_t robot;             /* its id, in its reports */
} tp_reflash_rx_cfg;

typedef struct tp_reflash_rx {
    tp_reflash_rx_cfg cfg;
    uint8_t state;              /* TP_RF_STATE_* */
    uint8_t session;
    uint8_t k, payload;
    uint16_t pages, page;       /* page: the first it lacks (in its decoder) */
    uint32_t version, size;     /* of the image held or being received */
    uint8_t tag0[TP_RF_TAG_LEN]; /* page 0's tag, from the ANNOUNCE: names the image */
    uint8_t tag[TP_RF_TAG_LEN]; /* the tag `page` must have */
    uint8_t report_due;         /* a POLL asked; cleared by report or suppression */
    uint8_t report_slot;
    uint8_t polls;              /* POLLs answered: jitters the slot */
    uint8_t roll_call;          /* the last POLL was a roll call: no suppression */
    uint8_t confirmed;          /* a CONFIRM of its session held its bit: silent at roll calls
                                   (cleared by any new transfer or session) */
    tp_reflash_counts count;
    tp_stage stage;
    tp_rlnc_dec dec;
} tp_reflash_rx;

/* 0, or -1 when the configuration is unusable (no map, flash or key, key
 * length out of range, a map without a key). */
int tp_reflash_rx_init(tp_reflash_rx *rx, const tp_reflash_rx_cfg *cfg);

/* A radio message of type >= 0xE0 (a REPORT of another robot included:
 * it may suppress this robot's own). */
void tp_reflash_rx_hear(tp_reflash_rx *rx, const uint8_t *msg, size_t len);

/* After a POLL: the slot of the window this robot would report in, or -1
 * when it has nothing to report (or was suppressed).  After a roll call:
 * robot id mod window, whatever its state, unless it is VERIFIED and a
 * CONFIRM of the session held its bit (-1). */
int tp_reflash_rx_report_slot(const tp_reflash_rx *rx);

/* At its slot: writes its REPORT (TP_RF_REPORT_LEN bytes) and returns the
 * length, or 0 when nothing is due (suppressed meanwhile) or cap is short. */
size_t tp_reflash_rx_report(tp_reflash_rx *rx, uint8_t *out, size_t cap);

/* Packets of its current page held (the decoder's rank). */
unsigned tp_reflash_rx_rank(const tp_reflash_rx *rx);

/* ---- the gateway ------------------------------------------------------- */

/* Reads n bytes of the signed image at off into dst: 0, or < 0. */
typedef int (*tp_reflash_read_fn)(void *ctx, uint32_t off, uint8_t *dst, uint32_t n);

typedef struct tp_reflash_tx_cfg {
    tp_reflash_read_fn read;
    void *read_ctx;
    uint32_t size;              /* bytes of the signed image */
    uint32_t version;           /* its trailer's version */
    const uint8_t *key;
    uint32_t key_len;
    uint8_t session;
    uint8_t window;             /* report slots after each POLL (0: 16) */
    uint8_t announce_every;     /* rounds between ANNOUNCEs (0: 16) */
    uint8_t max_rounds_page;    /* rounds on one page before giving up (0: 64) */
    uint8_t quiet;              /* silent windows before done, at least (0: 8) */
    uint8_t confirm;            /* silent windows before leaving a page, at most (0: 2;
                                   fewer when the loss estimate is low) */
    uint16_t loss_hint;         /* the operator's loss estimate, per mille */
    uint16_t swarm;             /* robots expected (0: 1): sizes each page's first batch;
                                   DONE once this many are confirmed */
    uint8_t *confirmed;         /* caller-owned: bit (id % 8) of byte id / 8 set when robot id
                                   confirmed VERIFIED in this session (cleared by init) */
    uint32_t confirmed_len;     /* its bytes: for the robot ids in use, at least swarm bits */
} tp_reflash_tx_cfg;

/* INCOMPLETE: roll calls without a new confirmation ran out before
 * cfg.swarm robots were confirmed (some robot never confirmed). */
enum { TP_RF_TX_RUNNING = 0, TP_RF_TX_DONE = 1, TP_RF_TX_GAVE_UP = 2, TP_RF_TX_INCOMPLETE = 3 };

typedef struct tp_reflash_tx {
    tp_reflash_tx_cfg cfg;
    uint8_t tag[TP_RF_PAGES_MAX][TP_RF_TAG_LEN];  /* the page chain: tag[p] of page p */
    uint16_t pages;
    uint16_t page;              /* the page being served (= pages: all served) */
    uint16_t loaded;            /* the page in buf (0xFFFF: none) */
    uint16_t served;            /* pages before it had their first batch */
    uint16_t next_seed;         /* of the next coded packet */
    uint8_t status;             /* TP_RF_TX_* */
    uint8_t silent;             /* silent windows in a row */
    uint8_t rounds_page;
    uint8_t want_announce;
    /* the batch being sent */
    uint8_t b_announce, b_poll;
    uint16_t b_seed;            /* next uncoded seed */
    uint16_t b_sys, b_left;     /* uncoded, coded DATA still to send */
    uint16_t sent_page;         /* DATA sent for the page since it was (re)started */
    uint8_t b_roll;             /* the batch's POLL is a roll call */
    uint8_t b_confirm;          /* the batch opens with CONFIRMs */
    uint32_t b_conf_id;         /* the next robot id a CONFIRM may cover */
    uint8_t b_window;           /* its window */
    /* the roll call */
    uint32_t n_confirmed;       /* bits set in cfg.confirmed */
    uint32_t roll_calls;        /* roll calls sent */
    uint32_t confirms;          /* CONFIRM messages sent */
    uint8_t stale;              /* roll calls in a row without a new confirmation */
    /* the reports of the window */
    uint16_t r_count;
    uint16_t r_page;            /* the lowest page reported lacking */
    uint8_t r_deficit;          /* the largest deficit at r_page */
    uint8_t r_at_page;          /* reports at r_page */
    uint8_t r_rank;             /* rank of the worst report */
    uint8_t r_idle;             /* a robot not in this transfer */
    uint16_t r_new;             /* robots confirmed in this window */
    float loss;                 /* the estimate */
    uint32_t rounds;
    uint32_t sent;              /* messages sent */
    uint32_t reports;           /* reports heard */
    uint32_t refused_reports;   /* reports of REFUSED robots */
    uint32_t bad_reports;       /* malformed, of another session, or VERIFIED of another
                                   version or of a robot id beyond cfg.confirmed */
    uint32_t passes;            /* systematic passes sent */
    uint32_t repairs;           /* coded batches sent */
    uint32_t backs;             /* returns to an earlier page */
    uint8_t buf[TP_RF_PAGE_BYTES];  /* the page served */
} tp_reflash_tx;

/* Reads the image once, last page first (the page chain), and clears
 * cfg.confirmed: 0, or -1 when the configuration is unusable (size 0 or
 * too many pages, no key, read fails, no bitmap or one short of swarm bits). */
int tp_reflash_tx_init(tp_reflash_tx *tx, const tp_reflash_tx_cfg *cfg);

/* The next message of the batch (CONFIRMs when due, ANNOUNCE when due,
 * DATA, then POLL) into out (cap >= TP_RF_MSG_MAX): its length, or
 * 0 when the batch is over (after its POLL) or done. */
size_t tp_reflash_tx_next(tp_reflash_tx *tx, uint8_t *out, size_t cap);

/* A REPORT heard during the window. */
void tp_reflash_tx_report(tp_reflash_tx *tx, const uint8_t *msg, size_t len);

/* The window is over: plan the next batch.  Returns tx->status. */
int tp_reflash_tx_end_window(tp_reflash_tx *tx);

/* The ANNOUNCE of this transfer (TP_RF_ANNOUNCE_LEN bytes). */
size_t tp_reflash_tx_announce(const tp_reflash_tx *tx, uint8_t *out, size_t cap);

/* ---- shared ---------------------------------------------------------------- */

/* 1 when an ANNOUNCE's fields are sane for the map (a decodable page, an
 * image its staging slot holds, pages that add up), else 0: what a robot
 * checks, beside the tag and the version, before it takes one. */
int tp_reflash_announce_fits(const tp_bootmap *map, const uint8_t *msg, size_t len);

/* tag8 of an ANNOUNCE (its first 22 bytes): 0, or -1 when the key is unusable. */
int tp_reflash_announce_tag(const uint8_t *key, uint32_t key_len, const uint8_t *msg22,
                            uint8_t tag[TP_RF_TAG_LEN]);

/* The tag of one page: HMAC(key, 'PAGE' + version u32 + page u8 + data) cut to
 * 8 bytes (not the session's: a page's bytes, its last 8 included, are
 * the same in every session of one image). */
int tp_reflash_page_tag(const uint8_t *key, uint32_t key_len, uint32_t version, uint8_t page,
                        const uint8_t *data, size_t n, uint8_t tag[TP_RF_TAG_LEN]);

#endif /* TRIPATROL_REFLASH_H */
