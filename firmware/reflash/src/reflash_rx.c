/* reflash_rx.c - the robot's re-flash engine (tripatrol/reflash.h).
 *
 * One page at a time: the decoder holds the first page the robot lacks;
 * packets of other pages are not for it yet.  Nothing reaches the staging
 * slot before its page's hash matched (the page chain: the hash came with
 * the page before, or with the signed announcement), and nothing is
 * STAGED before the whole image and its version did. */
#include <string.h>

#include "tripatrol/bootkeys.h"
#include "tripatrol/bootle.h"
#include "tripatrol/reflash.h"

/* a hash's context kept out of the frame that verifies an announcement */
#if defined(__GNUC__)
#define RX_NOINLINE __attribute__((noinline))
#else
#define RX_NOINLINE
#endif

int tp_reflash_rx_init(tp_reflash_rx *rx, const tp_reflash_rx_cfg *cfg)
{
    tp_reflash_rx_cfg c;
    if (rx == NULL)
        return -1;
    if (cfg != NULL) {
        c = *cfg; /* (cfg may be rx's own: a reboot) */
        cfg = &c;
    }
    memset(rx, 0, sizeof *rx);
    rx->state = TP_RF_STATE_IDLE;
    rx->gate = 1;
    if (cfg == NULL || cfg->map == NULL || cfg->flash == NULL || cfg->api == NULL ||
        cfg->keys == NULL || cfg->ann == NULL)
        return -1;
    rx->cfg = *cfg;
    return 0;
}

/* the page's packets: k in every page but the last */
static unsigned rx_page_k(const tp_reflash_rx *rx)
{
    return tp_reflash_page_k(rx->size, rx->page);
}

static void rx_refuse(tp_reflash_rx *rx)
{
    rx->state = TP_RF_STATE_REFUSED;
    rx->report_due = 0;
}

/* Remember the announcement's image (what its repeats are compared with). */
static void rx_remember(tp_reflash_rx *rx, const uint8_t *m)
{
    rx->session = m[1];
    rx->version = tp_le32(m + TP_RF_ANNOUNCE_OFF_VERSION);
    rx->size = tp_le32(m + TP_RF_ANNOUNCE_OFF_SIZE);
    rx->k = m[TP_RF_ANNOUNCE_OFF_K];
    rx->payload = m[TP_RF_ANNOUNCE_OFF_PAYLOAD];
    rx->kind = m[TP_RF_ANNOUNCE_OFF_KIND];
    rx->pages = (uint16_t)tp_reflash_pages(rx->size);
    memcpy(rx->hash0, m + TP_RF_ANNOUNCE_OFF_HASH0, TP_RF_HASH_LEN);
}

static void rx_start(tp_reflash_rx *rx, const uint8_t *m)
{
    int r;
    if (rx->state == TP_RF_STATE_RECEIVING || rx->state == TP_RF_STATE_VERIFIED)
        rx->count.abandoned++;
    rx_remember(rx, m);
    memcpy(rx->hash, rx->hash0, TP_RF_HASH_LEN);
    memcpy(rx->key_id, rx->cfg.ann->sig, TP_SIG_KEY_ID_LEN);
    rx->page = 0;
    rx->report_due = 0;
    rx->confirmed = 0;
    memset(rx->tally, 0, sizeof rx->tally);
    (void)tp_rlnc_dec_init(&rx->dec, rx_page_k(rx), rx->payload);
    r = tp_stage_begin(&rx->stage, rx->cfg.map, rx->cfg.flash, rx->size);
    if (r < 0) {
        if (r == TP_STAGE_ERANGE)
            rx->count.malformed++;
        else
            rx->count.flash++;
        rx_refuse(rx);
        return;
    }
    rx->state = TP_RF_STATE_RECEIVING;
    rx->count.started++;
}

void tp_reflash_rx_begin(tp_reflash_rx *rx)
{
    if (rx != NULL && rx->cfg.ann != NULL)
        rx_start(rx, rx->cfg.ann->head);
}

/* The announcement m names the image held: the same version, size, kind
 * and page 0 (so the same pages), whatever the session. */
static int rx_same_image(const tp_reflash_rx *rx, const uint8_t *m)
{
    return rx->state != TP_RF_STATE_IDLE &&
           tp_le32(m + TP_RF_ANNOUNCE_OFF_VERSION) == rx->version &&
           tp_le32(m + TP_RF_ANNOUNCE_OFF_SIZE) == rx->size &&
           m[TP_RF_ANNOUNCE_OFF_KIND] == rx->kind &&
           memcmp(m + TP_RF_ANNOUNCE_OFF_HASH0, rx->hash0, TP_RF_HASH_LEN) == 0;
}

/* A whole announcement in cfg.ann: a repeat costs nothing; a new image is
 * worth its one verification only when it would be taken, and while the
 * gate is open. */
static void rx_announcement(tp_reflash_rx *rx)
{
    const uint8_t *m = rx->cfg.ann->head;
    uint32_t version;
    int v;
    if (!tp_reflash_announce_fits(rx->cfg.map, m, TP_RF_ANNOUNCE_LEN)) {
        rx->count.malformed++;
        tp_rf_ann_clear(rx->cfg.ann);
        return;
    }
    version = tp_le32(m + TP_RF_ANNOUNCE_OFF_VERSION);
    if (rx_same_image(rx, m)) {
        /* the same image under a new session: its pages are the same (the
         * session is no part of what is signed: the gateway picks it) */
        if (m[1] != rx->session) {
            rx->session = m[1];
            rx->confirmed = 0;
            memset(rx->tally, 0, sizeof rx->tally);
        }
        return;
    }
    if (rx->state != TP_RF_STATE_IDLE && version == rx->version) {
        rx->count.conflict++;
        tp_rf_ann_clear(rx->cfg.ann);
        return;
    }
    if (rx->state != TP_RF_STATE_IDLE && version < rx->version) {
        rx->count.old_version++;
        tp_rf_ann_clear(rx->cfg.ann);
        return;
    }
    if (!rx->gate) {
        rx->count.deferred++; /* whole: it is looked at again at its next message */
        return;
    }
    v = tp_reflash_ann_check(rx->cfg.ann, rx->cfg.map, rx->cfg.api, rx->cfg.keys, rx->cfg.running);
    if (v != TP_RF_ANN_NO_KEY && v != TP_RF_ANN_MALFORMED)
        rx->count.checks++;
    if (v < TP_RF_ANN_OLD) {
        rx->count.forged++;
        tp_rf_ann_clear(rx->cfg.ann);
        return;
    }
    if (v == TP_RF_ANN_OLD) {
        rx->count.old_version++;
        if (rx->state == TP_RF_STATE_IDLE) {
            /* remembered, so that its repeats cost nothing and are not
             * counted again */
            rx_remember(rx, m);
            rx_refuse(rx);
        }
        return;
    }
    rx_start(rx, m);
}

static void rx_announce(tp_reflash_rx *rx, const uint8_t *m, size_t len)
{
    const int r = tp_rf_ann_add(rx->cfg.ann, m, len);
    if (r < 0)
        rx->count.malformed++;
    else if (r == 1)
        rx_announcement(rx);
}

/* The trailer in the staging slot is of the version and kind announced,
 * newer than what the robot runs (a key update: than the list in force),
 * and its signature block names the announcement's key; the rest is
 * tp_stage_finish's, and the loader's before it installs it. */
static int rx_version_ok(tp_reflash_rx *rx)
{
    const tp_flash_ops *f = rx->cfg.flash;
    const uint32_t base = rx->cfg.map->stage_base;
    uint8_t trailer[TP_TRAILER_SIZE];
    uint32_t len, current;
    f->read(f->ctx, base + TP_TRAILER_LENGTH_VECTOR_OFFSET, trailer, 4);
    len = tp_le32(trailer);
    if (len > rx->size || rx->size - len < TP_TRAILER_SIZE)
        return 0;
    f->read(f->ctx, base + len, trailer, TP_TRAILER_SIZE);
    if (rx->size - len < TP_TRAILER_SIZE + TP_SIG_SIZE)
        return 0;
    {
        /* signed by the key that announced it */
        uint8_t id[TP_SIG_KEY_ID_LEN];
        f->read(f->ctx, base + len + TP_TRAILER_SIZE + TP_SIG_OFF_KEY_ID, id, sizeof id);
        if (memcmp(id, rx->key_id, sizeof id) != 0)
            return 0;
    }
    if (rx->kind == TP_RF_KIND_KEYS)
        current =
            tp_keyblock_count(rx->cfg.keys) >= 0 ? tp_keyblock_seq(rx->cfg.keys) : 0xFFFFFFFFu;
    else
        current = rx->cfg.running;
    return tp_le32(trailer + TP_TRAILER_OFF_VERSION) == rx->version &&
           ((tp_le32(trailer + TP_TRAILER_OFF_FLAGS) & TP_SIG_FLAG_KEYS) != 0) ==
               (rx->kind == TP_RF_KIND_KEYS) &&
           rx->version > current;
}

static void rx_finish(tp_reflash_rx *rx)
{
    if (!rx_version_ok(rx)) {
        rx->count.bad_image++;
        rx->stage.active = 0; /* nothing is STAGED: the seal page stays erased */
        rx_refuse(rx);
        return;
    }
    if (tp_stage_finish(&rx->stage) < 0) {
        rx->count.bad_image++;
        rx_refuse(rx);
        return;
    }
    rx->state = TP_RF_STATE_VERIFIED;
    rx->report_due = 0;
}

/* The decoded page against the hash it must have (public data: no need
 * for a constant-time comparison). */
static RX_NOINLINE int rx_hash_ok(tp_reflash_rx *rx)
{
    uint8_t d[TP_SHA256_LEN];
    tp_sha256_ctx c;
    const unsigned k = rx_page_k(rx);
    unsigned i;
    int ok = 1;
    rx->cfg.api->sha256_init(&c);
    for (i = 0; ok && i < k; i++)
        ok = rx->cfg.api->sha256_update(&c, tp_rlnc_dec_packet(&rx->dec, i), rx->payload) == 0;
    return rx->cfg.api->sha256_final(&c, d) == 0 && ok && memcmp(d, rx->hash, TP_RF_HASH_LEN) == 0;
}

/* The page's image bytes into the slot; in every page but the last, its
 * last TP_RF_HASH_LEN bytes are the next page's hash. */
static int rx_write_page(tp_reflash_rx *rx)
{
    const uint32_t per = TP_RF_PAGE_IMAGE, base = (uint32_t)rx->page * per;
    const unsigned k = rx_page_k(rx);
    uint32_t done = 0;
    unsigned i;
    for (i = 0; i < k && done < per && base + done < rx->size; i++) {
        const uint8_t *pkt = tp_rlnc_dec_packet(&rx->dec, i);
        uint32_t n = rx->payload;
        if (n > per - done)
            n = per - done;
        if (n > rx->size - (base + done))
            n = rx->size - (base + done); /* the last page's padding */
        if (tp_stage_write(&rx->stage, pkt, n) < 0) {
            rx->count.flash++;
            rx_refuse(rx);
            return -1;
        }
        done += n;
    }
    if (rx->page + 1u < rx->pages)
        for (i = 0; i < TP_RF_HASH_LEN; i++) {
            const uint32_t at = per + i;
            rx->hash[i] = tp_rlnc_dec_packet(&rx->dec, at / rx->payload)[at % rx->payload];
        }
    rx->page++;
    (void)tp_rlnc_dec_init(&rx->dec, rx_page_k(rx), rx->payload);
    return 0;
}

/* A complete page: written when its hash matches, else dropped (a forged
 * or changed packet went in) and started again. */
static void rx_try_page(tp_reflash_rx *rx)
{
    if (rx->state != TP_RF_STATE_RECEIVING || !tp_rlnc_dec_complete(&rx->dec) ||
        rx->page >= rx->pages)
        return;
    if (!rx_hash_ok(rx)) {
        rx->count.bad_page++;
        (void)tp_rlnc_dec_init(&rx->dec, rx_page_k(rx), rx->payload);
        return;
    }
    if (rx_write_page(rx) == 0 && rx->page == rx->pages)
        rx_finish(rx);
}

/* Messages of a transfer: an idle robot has no session to compare with;
 * one that holds a transfer counts those of other sessions. */
static int rx_in_session(tp_reflash_rx *rx, uint8_t session)
{
    if (rx->state == TP_RF_STATE_IDLE)
        return 0;
    if ((session & 0x0Fu) != (rx->session & 0x0Fu)) {
        rx->count.wrong_session++;
        return 0;
    }
    return rx->state == TP_RF_STATE_RECEIVING;
}

static void rx_data(tp_reflash_rx *rx, const uint8_t *m, size_t len)
{
    if (len !=
        TP_RF_DATA_HEAD + (rx->state == TP_RF_STATE_RECEIVING ? rx->payload : TP_RF_PAYLOAD)) {
        rx->count.malformed++;
        return;
    }
    if (!rx_in_session(rx, m[0]))
        return;
    if (m[1] != rx->page)
        return; /* a page it has, or one it cannot take yet */
    if (tp_rlnc_dec_add(&rx->dec, (uint16_t)(m[2] | (m[3] << 8)), m + TP_RF_DATA_HEAD,
                        len - TP_RF_DATA_HEAD) == TP_RLNC_INNOVATIVE &&
        tp_rlnc_dec_complete(&rx->dec))
        rx_try_page(rx);
}

static unsigned rx_jitter(const tp_reflash_rx *rx, unsigned span)
{
    const uint32_t h = ((uint32_t)rx->cfg.robot * 2654435761u) ^ ((uint32_t)rx->polls * 40503u);
    return span > 1 ? (unsigned)((h >> 16) % span) : 0;
}

/* What its report says: the first page it lacks and its rank there. */
static void rx_said(const tp_reflash_rx *rx, unsigned *page, unsigned *rank)
{
    *page = rx->page;
    *rank = tp_rlnc_dec_rank(&rx->dec);
}

static void rx_poll(tp_reflash_rx *rx, const uint8_t *m, size_t len)
{
    unsigned w, q, page, rank;
    if (len != TP_RF_POLL_LEN) {
        rx->count.malformed++;
        return;
    }
    rx->report_due = 0;
    rx->report_again = 0;
    w = m[3] ? m[3] : 1u;
    q = w / 4u ? w / 4u : 1u;
    rx->polls++;
    rx->roll_call = m[2] == TP_RF_POLL_ROLL_CALL;
    if (rx->roll_call) {
        /* every robot answers, in its own slot: the gateway counts the
         * verified; one it confirmed (CONFIRM) keeps the channel free */
        if (rx->state == TP_RF_STATE_RECEIVING && m[1] != rx->session)
            rx->count.wrong_session++;
        if (rx->confirmed && rx->state == TP_RF_STATE_VERIFIED && m[1] == rx->session)
            return;
        /* a block's robots in id order: a TALLY carries the earlier ones' */
        rx->report_slot = (uint8_t)(rx->cfg.robot % TP_RF_TALLY_IDS % w);
        rx->report_due = 1;
        return;
    }
    if (rx->state == TP_RF_STATE_IDLE ||
        (rx->state == TP_RF_STATE_RECEIVING && m[1] != rx->session)) {
        /* the gateway must announce (again) */
        if (rx->state != TP_RF_STATE_IDLE)
            rx->count.wrong_session++;
        rx->report_slot = (uint8_t)rx_jitter(rx, q);
        rx->report_due = 1;
        return;
    }
    if (rx->state != TP_RF_STATE_RECEIVING)
        return; /* verified or refused: nothing to ask for */
    rx_said(rx, &page, &rank);
    if (page < m[2]) {
        rx->report_slot = (uint8_t)rx_jitter(rx, q);
        rx->report_due = 1;
    } else if (page == m[2]) {
        /* the largest deficit first */
        rx->report_slot = (uint8_t)(q + (rank * (w - q - (w > q ? 1u : 0u))) / rx_page_k(rx));
        rx->report_due = 1;
    }
    if (rx->report_due) {
        /* and again halfway to the window's end: a laggard missed costs a page */
        const unsigned again = rx->report_slot + (w - rx->report_slot) / 2u;
        if (again > rx->report_slot && again < w)
            rx->report_again = (uint8_t)again;
    }
}

/* CONFIRM: its own bit set, in its session, while VERIFIED -> silent at
 * the session's roll calls.  A robot in another state ignores it: one
 * that lacks something must keep answering. */
static void rx_confirm(tp_reflash_rx *rx, const uint8_t *m, size_t len)
{
    unsigned first, count, i;
    if (len != TP_RF_CONFIRM_LEN || m[TP_RF_CONFIRM_OFF_COUNT] < 1 ||
        m[TP_RF_CONFIRM_OFF_COUNT] > TP_RF_CONFIRM_IDS) {
        rx->count.malformed++;
        return;
    }
    if (rx->state == TP_RF_STATE_IDLE)
        return;
    if (m[TP_RF_CONFIRM_OFF_SESSION] != rx->session) {
        rx->count.wrong_session++;
        return;
    }
    first = tp_le16(m + TP_RF_CONFIRM_OFF_FIRST);
    count = m[TP_RF_CONFIRM_OFF_COUNT];
    if (rx->state != TP_RF_STATE_VERIFIED || rx->cfg.robot < first ||
        rx->cfg.robot - first >= count)
        return;
    i = rx->cfg.robot - first;
    if ((m[TP_RF_CONFIRM_OFF_BITMAP + i / 8u] >> (i % 8u)) & 1u)
        rx->confirmed = 1;
}

/* Another VERIFIED robot's TALLY of its block, session and version (the
 * one this robot holds): its words are relayed in this robot's own. */
static void rx_tally(tp_reflash_rx *rx, const uint8_t *m, size_t len)
{
    unsigned i;
    if (len != TP_RF_TALLY_LEN) {
        rx->count.malformed++;
        return;
    }
    if (rx->state != TP_RF_STATE_VERIFIED || m[TP_RF_TALLY_OFF_SESSION] != rx->session ||
        tp_le32(m + TP_RF_TALLY_OFF_VERSION) != rx->version ||
        tp_le16(m + TP_RF_TALLY_OFF_ROBOT) / TP_RF_TALLY_IDS != rx->cfg.robot / TP_RF_TALLY_IDS)
        return;
    for (i = 0; i < TP_RF_TALLY_BYTES; i++)
        rx->tally[i] |= m[TP_RF_TALLY_OFF_BITMAP + i];
}

/* Another robot's REPORT: one at least as bad as ours says what ours would. */
static void rx_overhear(tp_reflash_rx *rx, const uint8_t *m, size_t len)
{
    unsigned page, rank;
    if (!rx->report_due || rx->roll_call || len != TP_RF_REPORT_LEN)
        return; /* a roll call's answers are never suppressed */
    if (rx->state == TP_RF_STATE_IDLE) {
        if (m[4] == TP_RF_STATE_IDLE)
            rx->report_due = 0;
        return;
    }
    if (m[4] != TP_RF_STATE_RECEIVING || m[3] != rx->session)
        return;
    rx_said(rx, &page, &rank);
    if (m[6] < tp_reflash_page_k(rx->size, m[5]) && (m[5] < page || (m[5] == page && m[6] <= rank)))
        rx->report_due = 0;
}

void tp_reflash_rx_hear(tp_reflash_rx *rx, const uint8_t *msg, size_t len)
{
    if (rx == NULL || rx->cfg.map == NULL || msg == NULL || len < 1 || msg[0] < 0xE0u)
        return;
    if ((msg[0] & 0xF0u) == TP_RF_MSG_DATA) {
        rx_data(rx, msg, len);
        return;
    }
    switch (msg[0]) {
    case TP_RF_MSG_ANNOUNCE:
    case TP_RF_MSG_ANNOUNCE_SIG:
        rx_announce(rx, msg, len);
        break;
    case TP_RF_MSG_POLL:
        rx_poll(rx, msg, len);
        break;
    case TP_RF_MSG_REPORT:
        rx_overhear(rx, msg, len);
        break;
    case TP_RF_MSG_CONFIRM:
        rx_confirm(rx, msg, len);
        break;
    case TP_RF_MSG_TALLY:
        rx_tally(rx, msg, len);
        break;
    default:
        rx->count.malformed++;
        break;
    }
}

int tp_reflash_rx_report_slot(const tp_reflash_rx *rx)
{
    return rx != NULL && rx->report_due ? rx->report_slot : -1;
}

size_t tp_reflash_rx_report(tp_reflash_rx *rx, uint8_t *out, size_t cap)
{
    unsigned page = 0, rank = 0;
    uint32_t v;
    if (rx == NULL || out == NULL || !rx->report_due || cap < TP_RF_REPORT_LEN)
        return 0;
    if (rx->roll_call && rx->state == TP_RF_STATE_VERIFIED) {
        /* its word and the ones it overheard (its own bit among them) */
        const unsigned own = rx->cfg.robot % TP_RF_TALLY_IDS;
        if (cap < TP_RF_TALLY_LEN)
            return 0;
        rx->report_due = 0;
        rx->tally[own / 8u] |= (uint8_t)(1u << (own % 8u));
        out[TP_RF_TALLY_OFF_TYPE] = TP_RF_MSG_TALLY;
        out[TP_RF_TALLY_OFF_ROBOT] = (uint8_t)rx->cfg.robot;
        out[TP_RF_TALLY_OFF_ROBOT + 1u] = (uint8_t)(rx->cfg.robot >> 8);
        out[TP_RF_TALLY_OFF_SESSION] = rx->session;
        tp_put_le32(out + TP_RF_TALLY_OFF_VERSION, rx->version);
        memcpy(out + TP_RF_TALLY_OFF_BITMAP, rx->tally, TP_RF_TALLY_BYTES);
        return TP_RF_TALLY_LEN;
    }
    rx->report_due = 0;
    if (rx->report_again) {
        rx->report_slot = rx->report_again; /* unless it overhears one as bad first */
        rx->report_again = 0;
        rx->report_due = 1;
    }
    v = rx->state == TP_RF_STATE_VERIFIED ? rx->version : rx->cfg.running;
    if (rx->state == TP_RF_STATE_RECEIVING)
        rx_said(rx, &page, &rank);
    else if (rx->state == TP_RF_STATE_VERIFIED)
        page = rx->pages; /* all in */
    out[0] = TP_RF_MSG_REPORT;
    out[1] = (uint8_t)rx->cfg.robot;
    out[2] = (uint8_t)(rx->cfg.robot >> 8);
    out[3] = rx->session;
    out[4] = rx->state;
    out[5] = (uint8_t)page;
    out[6] = (uint8_t)rank;
    out[7] = (uint8_t)v;
    out[8] = (uint8_t)(v >> 8);
    out[9] = (uint8_t)(v >> 16);
    out[10] = (uint8_t)(v >> 24);
    return TP_RF_REPORT_LEN;
}

unsigned tp_reflash_rx_rank(const tp_reflash_rx *rx)
{
    return rx != NULL ? tp_rlnc_dec_rank(&rx->dec) : 0;
}
