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
 * in one or two reports.  A robot lacking a page reports it a second time
 * later in the window unless it overheard one as bad by then: a laggard
 * the gateway misses costs it the next page again (the laggard drops what
 * it cannot use yet), a report costs one packet.  A page's first batch is
 * its k uncoded packets and enough coded ones to complete the whole swarm
 * with probability 0.9; repairs are sized from the worst deficit reported.
 * A silent window means nobody lacks the page; the gateway polls up to
 * `confirm` times (a lost report must not skip a page) and moves on.  The
 * robots it went back for lack every page after (they dropped them): each
 * gets its first batch again, without asking.
 *
 * The page chain (Seluge's): every page but the last is k packets of
 * payload bytes, the first TP_RF_PAGE_IMAGE of them the image's, the last
 * TP_RF_HASH_LEN the hash of the next page; the last page is as many
 * packets as its bytes need (0xFF after them) and ends the chain.  A
 * page's hash is SHA-256 of its bytes as coded, cut to TP_RF_HASH_LEN.
 * The ANNOUNCE carries page 0's hash with the image's size, version and
 * kind; ANNOUNCE_SIG, in TP_RF_SIG_PARTS parts, the signer's key id and an
 * Ed25519 signature of its statement (tp_reflash_statement), made when the
 * image was signed (its reflash_block): the gateway holds no key.  So a
 * robot verifies one signature, the announcement's, and then checks every
 * page the moment it decodes it against a hash it already trusts, and no
 * message carries hashes: a lost one cannot stall a robot.
 *
 * Why 16 bytes of hash: the chain's head is signed, so a forger must find,
 * during the transfer, a second page whose cut hash equals the one the
 * robot holds: a second preimage of a 128-bit value, 2^128 tries (2^120
 * with all 254 pages of a session as targets).  Collisions (2^64) would
 * help only the signer, who is trusted, and whatever the pages held, the
 * loader verifies the image's own signature again before it installs it.
 * Eight bytes (the keyed tags' length in the former HMAC design) would
 * leave an unkeyed hash at 2^64.
 *
 * The roll call: every page served (and the last one's silent windows,
 * as any page's: no longer quiet period, as a robot still lacking answers
 * the roll call too), the gateway sends POLL with page
 * TP_RF_POLL_ROLL_CALL (0xFF) and a window of the robots it has not
 * confirmed yet.  EVERY
 * robot answers a roll call, whatever its state and never suppressed, in
 * slot (robot id mod window).  A REPORT VERIFIED of this session and
 * version confirms its robot in the caller's bitmap (cfg.confirmed); the
 * gateway is DONE only once cfg.swarm robots are confirmed (and no robot
 * of the transfer said it lacks something in that window).  A robot
 * answering RECEIVING sends the gateway back to its page (and to another
 * roll call after it); after a quiet period of roll calls without a new
 * confirmation (the loss estimate sizes it, at least cfg.quiet) it ends
 * INCOMPLETE (a robot died, refused, or never heard it).  After each roll call's window (and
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
 * Robot: an announcement (the ANNOUNCE and every ANNOUNCE_SIG part of one
 * session, gathered by a tp_rf_ann the caller owns) whose signature
 * verifies under a key of the list the loader trusts (cfg.keys), of a
 * version above the one it runs (a key update: above the list's seq) and
 * above any it holds, starts a transfer (tp_stage_begin on its staging
 * slot).  A repeat of the announcement it follows (the same image, another
 * session or not) costs nothing: only a new image is verified, and only
 * while the caller's gate (rx.gate) is open, so that a forger cannot keep
 * a robot verifying.  DATA of its session for the first page it lacks goes
 * to its decoder; a complete page whose hash is the one it holds is
 * written (tp_stage_write) and its last bytes are the next page's hash;
 * one that is not is dropped and the page starts again.  After the last
 * page the trailer's version and kind must be the ones announced, its
 * signature block must name the key that signed the announcement, and
 * tp_stage_finish (its structure and CRC: cfg.map has no keys, the bytes
 * being those the signed chain named) marks it STAGED (VERIFIED), or the
 * robot is REFUSED.  The loader verifies the image's own signature before
 * it installs it: only a signer that signed an announcement for an image
 * whose own signature fails could make a robot say VERIFIED of an image
 * its loader then refuses (it keeps running the old one).  Every message
 * refused is counted.
 *
 * Caller-owned state, no globals, no allocation, never blocking; every
 * length checked (a message of the wrong length is counted and dropped).
 */
#ifndef TRIPATROL_REFLASH_H
#define TRIPATROL_REFLASH_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/bootapi.h"
#include "tripatrol/bootimage.h"
#include "tripatrol/bootproto.h"
#include "tripatrol/bootslot.h"
#include "tripatrol/rlnc.h"

#define TP_RF_DATA_HEAD 4u /* type, page, seed u16 */
#define TP_RF_DATA_LEN (TP_RF_DATA_HEAD + TP_RF_PAYLOAD)
#define TP_RF_ANNOUNCE_LEN 30u
#define TP_RF_POLL_LEN 4u
#define TP_RF_REPORT_LEN 11u
#define TP_RF_CONFIRM_LEN 30u
#define TP_RF_CONFIRM_IDS 200u /* robot ids one CONFIRM covers, at most (its 25-byte bitmap) */
#define TP_RF_TALLY_LEN TP_RF_TALLY_SIZE
#define TP_RF_TALLY_BYTES (TP_RF_TALLY_SIZE - TP_RF_TALLY_OFF_BITMAP)
#define TP_RF_MSG_MAX 30u
/* the CONFIRM ranges of every u16 robot id, a bit each */
#define TP_RF_CONFIRM_RANGES_BYTES ((65536u / TP_RF_CONFIRM_IDS + 1u + 7u) / 8u)
#if TP_RF_TALLY_BYTES * 8u != TP_RF_TALLY_IDS || TP_RF_TALLY_SIZE > TP_RF_MSG_MAX
#error "a TALLY's bitmap must cover tally_ids robots in a radio message"
#endif
#define TP_RF_PAGES_MAX \
    254u                           /* page indices are u8; "page = pages" means all in;
                                    0xFF is the roll call's */
#define TP_RF_POLL_ROLL_CALL 0xFFu /* POLL page: roll call, every robot answers */
#define TP_RF_PAGE_BYTES (TP_RF_K * TP_RF_PAYLOAD) /* a page, as coded */
#if TP_RLNC_K_MAX < TP_RF_K || TP_RLNC_PAYLOAD_MAX < TP_RF_PAYLOAD
#error \
    "the decoder (TP_RLNC_K_MAX, TP_RLNC_PAYLOAD_MAX) must hold a re-flash page (TP_RF_K, TP_RF_PAYLOAD)"
#endif
#define TP_RF_PAGE_IMAGE (TP_RF_PAGE_BYTES - TP_RF_HASH_LEN) /* the image's bytes in a page */
#define TP_RF_ANNOUNCE_SIG_LEN (TP_RF_ANNOUNCE_SIG_OFF_BYTES + TP_RF_SIG_PART)
#define TP_RF_SIG_BYTES (TP_RF_SIG_PARTS * TP_RF_SIG_PART) /* key id, then the signature */
#if TP_RF_SIG_BYTES != TP_SIG_KEY_ID_LEN + TP_SIG_SIG_LEN
#error "ANNOUNCE_SIG's parts must carry the key id and the signature"
#endif

/* Refusals and events, counted per robot (and totalled by a gateway for
 * the reports it hears). */
typedef struct tp_reflash_counts {
    uint32_t forged;      /* announcements whose signature does not verify (or no key of its id) */
    uint32_t old_version; /* announcements not newer than what runs or is held */
    uint32_t conflict;    /* an announcement of the version held with another page-0 hash */
    uint32_t wrong_session; /* DATA/POLL/CONFIRM of another session (or none) */
    uint32_t malformed;     /* a length or a field out of range */
    uint32_t bad_page;      /* a decoded page whose hash is not the one the chain gave */
    uint32_t bad_image;     /* the complete image refused (signature, version, check) */
    uint32_t flash;         /* the staging slot refused an erase or a write */
    uint32_t abandoned;     /* a transfer left for a newer version */
    uint32_t started;       /* transfers begun */
    uint32_t checks;        /* signatures verified (each an Ed25519 verification) */
    uint32_t deferred;      /* whole announcements left for later: the gate was shut */
} tp_reflash_counts;

/* ---- the announcement ------------------------------------------------------ */

/* An announcement being gathered: the ANNOUNCE and the ANNOUNCE_SIG parts
 * of one session (caller-owned: a robot keeps one while it patrols, and
 * its engine goes on with it). */
typedef struct tp_rf_ann {
    uint8_t head[TP_RF_ANNOUNCE_LEN]; /* the ANNOUNCE */
    uint8_t sig[TP_RF_SIG_BYTES];     /* key id, then the signature */
    uint8_t have;                     /* bit 0: the head; bit 1 + i: part i */
    uint8_t session;
} tp_rf_ann;

void tp_rf_ann_clear(tp_rf_ann *a);
/* An ANNOUNCE or an ANNOUNCE_SIG (anything else is ignored): 1 when the
 * announcement is now whole, 0 when not yet, -1 when the message is
 * malformed (its length, a part out of range).  A message of another
 * session starts the gathering again. */
int tp_rf_ann_add(tp_rf_ann *a, const uint8_t *msg, size_t len);
int tp_rf_ann_whole(const tp_rf_ann *a);

/* The 36 bytes an announcement's signature covers (protocol/boot.json
 * "reflash" statement): 'TPAN', the map's code, the ANNOUNCE's bytes
 * 2..29 (its session is not signed: the gateway picks it). */
void tp_reflash_statement(uint8_t out[TP_RF_STATEMENT_SIZE], uint32_t map_code,
                          const uint8_t announce[TP_RF_ANNOUNCE_LEN]);

/* What a whole announcement is to a robot that runs `running` (its image's
 * version) and trusts the key block `keys`, checked cheapest first; the
 * signature is verified (through api) only for TP_RF_ANN_CHECK's callers. */
enum {
    TP_RF_ANN_MALFORMED = -3, /* tp_reflash_announce_fits says no */
    TP_RF_ANN_NO_KEY = -2,    /* its key id names no key of the list */
    TP_RF_ANN_FORGED = -1,    /* the signature does not verify */
    TP_RF_ANN_OLD = 0,        /* genuine, not newer than what the robot runs */
    TP_RF_ANN_NEWER = 1       /* genuine and newer: worth a transfer */
};
/* The version a robot compares an announcement with: its image's, or for
 * a key update the seq of the list in force. */
uint32_t tp_reflash_ann_current(const tp_rf_ann *a, uint32_t running, const uint8_t *keys);
/* Verifies the signature (one Ed25519 verification) unless a cheaper check
 * already refuses; TP_RF_ANN_*. */
int tp_reflash_ann_check(const tp_rf_ann *a, const tp_bootmap *map, const tp_bootapi *api,
                         const uint8_t *keys, uint32_t running);

/* ---- the robot ----------------------------------------------------------- */

typedef struct tp_reflash_rx_cfg {
    const tp_bootmap *map; /* its staging slot (no keys: the chain checks the bytes) */
    const tp_flash_ops *flash;
    const tp_bootapi *api; /* SHA-256 and Ed25519 (a robot: the loader's table) */
    const uint8_t *keys;   /* the key block the loader trusts (a robot: api->keys()) */
    tp_rf_ann *ann;        /* where announcements are gathered (caller-owned) */
    uint32_t running;      /* version of the image it runs */
    uint16_t robot;        /* its id, in its reports */
} tp_reflash_rx_cfg;

typedef struct tp_reflash_rx {
    tp_reflash_rx_cfg cfg;
    uint8_t state; /* TP_RF_STATE_* */
    uint8_t session;
    uint8_t k, payload;
    uint8_t kind;                      /* TP_RF_KIND_*: of the image held or being received */
    uint8_t gate;                      /* the caller's: 1 when it may verify a signature now */
    uint16_t pages, page;              /* page: the first it lacks (in its decoder) */
    uint32_t version, size;            /* of the image held or being received */
    uint8_t hash0[TP_RF_HASH_LEN];     /* page 0's hash, from the announcement: names the image */
    uint8_t hash[TP_RF_HASH_LEN];      /* the hash `page` must have */
    uint8_t key_id[TP_SIG_KEY_ID_LEN]; /* of the key that signed the announcement */
    uint8_t report_due;                /* a POLL asked; cleared by report or suppression */
    uint8_t report_slot;
    uint8_t report_again;             /* the slot of its second report (0: none) */
    uint8_t polls;                    /* POLLs answered: jitters the slot */
    uint8_t roll_call;                /* the last POLL was a roll call: no suppression */
    uint8_t confirmed;                /* a CONFIRM of its session held its bit: silent at roll calls
                                   (cleared by any new transfer or session) */
    uint8_t tally[TP_RF_TALLY_BYTES]; /* VERIFIED robots of its block overheard (TALLY), relayed
                                   in its own TALLY (cleared with `confirmed`) */
    tp_reflash_counts count;
    tp_stage stage;
    tp_rlnc_dec dec;
} tp_reflash_rx;

/* 0, or -1 when the configuration is unusable (no map, flash, api, key
 * block or gathering).  The gate starts open. */
int tp_reflash_rx_init(tp_reflash_rx *rx, const tp_reflash_rx_cfg *cfg);

/* Start the transfer of an announcement the caller verified already
 * (tp_reflash_ann_check gave TP_RF_ANN_NEWER for cfg.ann): a robot checks
 * one before it leaves its patrol, and this costs no second verification. */
void tp_reflash_rx_begin(tp_reflash_rx *rx);

/* A radio message of type >= 0xE0 (a REPORT of another robot included:
 * it may suppress this robot's own). */
void tp_reflash_rx_hear(tp_reflash_rx *rx, const uint8_t *msg, size_t len);

/* After a POLL: the slot of the window this robot would report in, or -1
 * when it has nothing to report (or was suppressed).  After a roll call:
 * (robot id mod TP_RF_TALLY_IDS) mod window, whatever its state, unless it
 * is VERIFIED and a CONFIRM of the session held its bit (-1). */
int tp_reflash_rx_report_slot(const tp_reflash_rx *rx);

/* At its slot: writes its REPORT (TP_RF_REPORT_LEN bytes), or at a roll
 * call while VERIFIED its TALLY (TP_RF_TALLY_LEN), and returns the length,
 * or 0 when nothing is due (suppressed meanwhile) or cap is short. */
size_t tp_reflash_rx_report(tp_reflash_rx *rx, uint8_t *out, size_t cap);

/* Packets of its current page held (the decoder's rank). */
unsigned tp_reflash_rx_rank(const tp_reflash_rx *rx);

/* ---- the gateway ------------------------------------------------------- */

/* Reads n bytes of the signed image at off into dst: 0, or < 0. */
typedef int (*tp_reflash_read_fn)(void *ctx, uint32_t off, uint8_t *dst, uint32_t n);

typedef struct tp_reflash_tx_cfg {
    tp_reflash_read_fn read;
    void *read_ctx;
    uint32_t size;               /* bytes sent: image, trailer, signature block */
    uint32_t version;            /* its trailer's version */
    uint8_t kind;                /* TP_RF_KIND_IMAGE, or _KEYS for a key update */
    const uint8_t *announce_sig; /* TP_RF_SIG_BYTES: the signature block's key id, then the
                                   reflash_block's signature (made when the image was signed) */
    const tp_bootapi *api;       /* SHA-256 for the page chain */
    uint8_t session;
    uint8_t window;          /* report slots after each POLL (0: 16) */
    uint8_t announce_every;  /* rounds between copies of the announcement (0: 64: its
                                   four messages cost what one ANNOUNCE every 16 rounds did) */
    uint8_t max_rounds_page; /* rounds on one page before giving up (0: 64) */
    uint8_t quiet;           /* roll calls without a new confirmation before INCOMPLETE,
                                   at least (0: 8) */
    uint8_t confirm;         /* silent windows before leaving a page, at most (0: 2;
                                   fewer when the loss estimate is low) */
    uint16_t loss_hint;      /* the operator's loss estimate, per mille */
    uint16_t swarm;          /* robots expected (0: 1): sizes each page's first batch;
                                   DONE once this many are confirmed */
    uint8_t *confirmed;      /* caller-owned: bit (id % 8) of byte id / 8 set when robot id
                                   confirmed VERIFIED in this session (cleared by init) */
    uint32_t confirmed_len;  /* its bytes: for the robot ids in use, at least swarm bits */
} tp_reflash_tx_cfg;

/* INCOMPLETE: roll calls without a new confirmation ran out before
 * cfg.swarm robots were confirmed (some robot never confirmed). */
enum { TP_RF_TX_RUNNING = 0, TP_RF_TX_DONE = 1, TP_RF_TX_GAVE_UP = 2, TP_RF_TX_INCOMPLETE = 3 };

typedef struct tp_reflash_tx {
    tp_reflash_tx_cfg cfg;
    uint8_t sig[TP_RF_SIG_BYTES];                  /* a copy of cfg.announce_sig */
    uint8_t hash[TP_RF_PAGES_MAX][TP_RF_HASH_LEN]; /* the page chain: hash[p] of page p */
    uint16_t pages;
    uint16_t page;      /* the page being served (= pages: all served) */
    uint16_t loaded;    /* the page in buf (0xFFFF: none) */
    uint16_t served;    /* pages before it had their first batch */
    uint16_t next_seed; /* of the next coded packet */
    uint8_t status;     /* TP_RF_TX_* */
    uint8_t silent;     /* silent windows in a row */
    uint8_t rounds_page;
    uint8_t want_announce;
    /* the batch being sent */
    uint8_t b_announce, b_ann_part, b_poll; /* b_ann_part: the next of the ANNOUNCE's messages */
    uint16_t b_seed;                        /* next uncoded seed */
    uint16_t b_sys, b_left;                 /* uncoded, coded DATA still to send */
    uint16_t sent_page;                     /* DATA sent for the page since it was (re)started */
    uint8_t b_roll;                         /* the batch's POLL is a roll call */
    uint8_t b_confirm;                      /* copies of the batch's CONFIRMs still to send */
    uint32_t b_conf_id;                     /* the next robot id a CONFIRM may cover */
    /* ranges of TP_RF_CONFIRM_IDS ids in which a robot's word was heard: in
     * this window (dirty), and those the batch's CONFIRMs cover (due) */
    uint8_t conf_dirty[TP_RF_CONFIRM_RANGES_BYTES];
    uint8_t conf_due[TP_RF_CONFIRM_RANGES_BYTES];
    uint8_t b_window; /* its window */
    /* the roll call */
    uint32_t n_confirmed; /* bits set in cfg.confirmed */
    uint32_t roll_calls;  /* roll calls sent */
    uint32_t confirms;    /* CONFIRM messages sent */
    uint8_t stale;        /* roll calls in a row without a new confirmation */
    /* the reports of the window */
    uint16_t r_count;
    uint16_t r_page;   /* the lowest page reported lacking */
    uint8_t r_deficit; /* the largest deficit at r_page */
    uint8_t r_at_page; /* reports at r_page */
    uint8_t r_rank;    /* rank of the worst report */
    uint8_t r_idle;    /* a robot not in this transfer */
    uint16_t r_new;    /* robots confirmed in this window */
    uint32_t r_words;  /* robots' words heard in this window (again or not) */
    float loss;        /* the estimate */
    uint32_t rounds;
    uint32_t sent;                 /* messages sent */
    uint32_t reports;              /* reports heard */
    uint32_t refused_reports;      /* reports of REFUSED robots */
    uint32_t bad_reports;          /* malformed, of another session, or VERIFIED of another
                                   version or of a robot id beyond cfg.confirmed */
    uint32_t passes;               /* systematic passes sent */
    uint32_t repairs;              /* coded batches sent */
    uint32_t backs;                /* returns to an earlier page */
    uint8_t behind;                /* robots known to lack the pages after the one it went back
                                   to (they dropped them): those get a page's first batch */
    uint8_t buf[TP_RF_PAGE_BYTES]; /* the page served */
} tp_reflash_tx;

/* Reads the image once, last page first (the page chain), and clears
 * cfg.confirmed: 0, or -1 when the configuration is unusable (size 0 or
 * too many pages, no api or announcement signature, a kind out of range,
 * read fails, no bitmap or one short of swarm bits). */
int tp_reflash_tx_init(tp_reflash_tx *tx, const tp_reflash_tx_cfg *cfg);

/* The next message of the batch (CONFIRMs when due, ANNOUNCE when due,
 * DATA, then POLL) into out (cap >= TP_RF_MSG_MAX): its length, or
 * 0 when the batch is over (after its POLL) or done. */
size_t tp_reflash_tx_next(tp_reflash_tx *tx, uint8_t *out, size_t cap);

/* A REPORT heard during the window. */
void tp_reflash_tx_report(tp_reflash_tx *tx, const uint8_t *msg, size_t len);

/* The window is over: plan the next batch.  Returns tx->status. */
int tp_reflash_tx_end_window(tp_reflash_tx *tx);

/* Message i of this transfer's announcement: 0 its ANNOUNCE
 * (TP_RF_ANNOUNCE_LEN bytes), 1..TP_RF_SIG_PARTS its ANNOUNCE_SIG parts
 * (TP_RF_ANNOUNCE_SIG_LEN); the length, or 0. */
size_t tp_reflash_tx_announce(const tp_reflash_tx *tx, unsigned i, uint8_t *out, size_t cap);

/* ---- shared ---------------------------------------------------------------- */

/* 1 when an ANNOUNCE's fields are sane for the map (a decodable page, an
 * image its staging slot holds, pages that add up, a known kind), else 0:
 * what a robot checks before it spends a verification on one. */
int tp_reflash_announce_fits(const tp_bootmap *map, const uint8_t *msg, size_t len);

/* Pages of an image of `size` bytes, and packets in page p of them (k in
 * every page but the last, which has as many as its bytes need). */
unsigned tp_reflash_pages(uint32_t size);
unsigned tp_reflash_page_k(uint32_t size, unsigned page);

/* A page's hash (its first TP_RF_HASH_LEN bytes of SHA-256): 0, or -1. */
int tp_reflash_page_hash(const tp_bootapi *api, const uint8_t *page, size_t n,
                         uint8_t out[TP_RF_HASH_LEN]);

/* The page chain of an image read through `read`, last page first: hash[p]
 * of page p for every p < tp_reflash_pages(size); buf holds a page.  0, or
 * -1 (too many pages, a read failed). */
int tp_reflash_chain(const tp_bootapi *api, tp_reflash_read_fn read, void *ctx, uint32_t size,
                     uint8_t (*hash)[TP_RF_HASH_LEN], uint8_t buf[TP_RF_PAGE_BYTES]);

/* Page p of the image in buf as it is coded (its image bytes, the next
 * page's hash, 0xFF): its length in bytes (k of it * payload), or 0 when
 * the read failed. */
uint32_t tp_reflash_page(tp_reflash_read_fn read, void *ctx, uint32_t size, unsigned page,
                         const uint8_t *next_hash, uint8_t buf[TP_RF_PAGE_BYTES]);

#endif /* TRIPATROL_REFLASH_H */
