/* reflash_rx.c - the robot's re-flash engine (tripatrol/reflash.h).
 *
 * One page at a time: the decoder holds the first page the robot lacks;
 * packets of other pages are not for it yet.  Nothing reaches the staging
 * slot before its page's tag verified (the page chain: the tag came with
 * the page before, or the ANNOUNCE), and nothing is STAGED before the
 * whole image's signature and version did. */
#include <string.h>

#include "tripatrol/bootle.h"
#include "tripatrol/hmac.h"
#include "tripatrol/reflash.h"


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
    /* the map must carry a key: tp_stage_finish checks the signature with it */
    if (cfg == NULL || cfg->map == NULL || cfg->flash == NULL || cfg->key == NULL ||
        cfg->key_len < TP_SIG_KEY_MIN || cfg->key_len > TP_SIG_KEY_MAX || cfg->map->key == NULL)
        return -1;
    rx->cfg = *cfg;
    return 0;
}

static void rx_refuse(tp_reflash_rx *rx)
{
    rx->state = TP_RF_STATE_REFUSED;
    rx->report_due = 0;
}

static void rx_start(tp_reflash_rx *rx, const uint8_t *m)
{
    int r;
    if (rx->state == TP_RF_STATE_RECEIVING || rx->state == TP_RF_STATE_VERIFIED)
        rx->count.abandoned++;
    rx->session = m[1];
    rx->version = tp_le32(m + 2);
    rx->size = tp_le32(m + 6);
    rx->k = m[10];
    rx->payload = m[11];
    rx->pages = tp_le16(m + 12);
    memcpy(rx->tag0, m + TP_RF_ANNOUNCE_OFF_TAG0, TP_RF_TAG_LEN);
    memcpy(rx->tag, rx->tag0, TP_RF_TAG_LEN);
    rx->page = 0;
    rx->report_due = 0;
    rx->confirmed = 0;
    (void)tp_rlnc_dec_init(&rx->dec, rx->k, rx->payload);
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

int tp_reflash_announce_fits(const tp_bootmap *map, const uint8_t *m, size_t len)
{
    uint32_t size, per;
    unsigned k, payload, pages;
    if (map == NULL || m == NULL || len != TP_RF_ANNOUNCE_LEN || m[0] != TP_RF_MSG_ANNOUNCE)
        return 0;
    size = tp_le32(m + TP_RF_ANNOUNCE_OFF_SIZE);
    k = m[TP_RF_ANNOUNCE_OFF_K];
    payload = m[TP_RF_ANNOUNCE_OFF_PAYLOAD];
    pages = tp_le16(m + TP_RF_ANNOUNCE_OFF_PAGES);
    /* a decodable page with room for the chain's tag, an image that fits
     * the slot, pages that add up */
    if (k < 1 || k > TP_RLNC_K_MAX || payload < 1 || payload > TP_RLNC_PAYLOAD_MAX ||
        TP_RF_DATA_HEAD + payload > TP_RF_MSG_MAX || k * payload <= TP_RF_TAG_LEN || (size & 3u) != 0 ||
        size < 32u + TP_TRAILER_SIZE + TP_SIG_SIZE || size > tp_bootmap_image_max(map))
        return 0;
    per = (uint32_t)k * payload - TP_RF_TAG_LEN; /* image bytes a page */
    return pages >= 1 && pages <= TP_RF_PAGES_MAX && pages == (size + per - 1u) / per;
}

static void rx_announce(tp_reflash_rx *rx, const uint8_t *m, size_t len)
{
    uint8_t tag[TP_RF_TAG_LEN];
    uint32_t version;
    if (len != TP_RF_ANNOUNCE_LEN) {
        rx->count.malformed++;
        return;
    }
    if (tp_reflash_announce_tag(rx->cfg.key, rx->cfg.key_len, m, tag) < 0 ||
        !tp_ct_equal(tag, m + TP_RF_ANNOUNCE_OFF_TAG8, TP_RF_TAG_LEN)) {
        rx->count.forged++;
        return;
    }
    if (!tp_reflash_announce_fits(rx->cfg.map, m, len)) {
        rx->count.malformed++;
        return;
    }
    version = tp_le32(m + TP_RF_ANNOUNCE_OFF_VERSION);
    if (rx->state != TP_RF_STATE_IDLE) {
        if (version == rx->version) {
            if (memcmp(m + TP_RF_ANNOUNCE_OFF_TAG0, rx->tag0, TP_RF_TAG_LEN) != 0) {
                rx->count.conflict++;
            } else if (m[1] != rx->session) {
                /* the same image under a new session: its pages are the same */
                rx->session = m[1];
                rx->confirmed = 0;
            }
            return; /* a repeat */
        }
        if (version < rx->version) {
            rx->count.old_version++;
            return;
        }
    }
    if (version <= rx->cfg.running) {
        rx->count.old_version++;
        if (rx->state == TP_RF_STATE_IDLE) {
            /* remembered, so that its repeats are not counted again */
            rx->session = m[1];
            rx->version = version;
            memcpy(rx->tag0, m + TP_RF_ANNOUNCE_OFF_TAG0, TP_RF_TAG_LEN);
            rx_refuse(rx);
        }
        return;
    }
    rx_start(rx, m);
}

/* The trailer in the staging slot is of the version announced (the
 * signature, and the version against the run slot's, are tp_stage_finish's:
 * the map carries the key). */
static int rx_version_ok(tp_reflash_rx *rx)
{
    const tp_flash_ops *f = rx->cfg.flash;
    const uint32_t base = rx->cfg.map->stage_base;
    uint8_t trailer[TP_TRAILER_SIZE];
    uint32_t len;
    f->read(f->ctx, base + TP_TRAILER_LENGTH_VECTOR_OFFSET, trailer, 4);
    len = tp_le32(trailer);
    if (len > rx->size || rx->size - len < TP_TRAILER_SIZE)
        return 0;
    f->read(f->ctx, base + len, trailer, TP_TRAILER_SIZE);
    return tp_le32(trailer + TP_TRAILER_OFF_VERSION) == rx->version && rx->version > rx->cfg.running;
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

/* The decoded page against the tag it must have (constant time). */
static int rx_tag_ok(tp_reflash_rx *rx)
{
    uint8_t head[9], mac[TP_SHA256_LEN];
    tp_hmac_sha256_ctx m;
    unsigned i;
    int ok;
    memcpy(head, "PAGE", 4);
    tp_put_le32(head + 4, rx->version);
    head[8] = (uint8_t)rx->page;
    ok = tp_hmac_sha256_init(&m, rx->cfg.key, rx->cfg.key_len) == 0 &&
         tp_hmac_sha256_update(&m, head, sizeof head) == 0;
    for (i = 0; ok && i < rx->k; i++)
        ok = tp_hmac_sha256_update(&m, tp_rlnc_dec_packet(&rx->dec, i), rx->payload) == 0;
    ok = tp_hmac_sha256_final(&m, mac) == 0 && ok && tp_ct_equal(mac, rx->tag, TP_RF_TAG_LEN);
    memset(mac, 0, sizeof mac);
    return ok;
}

/* The page's image bytes into the slot; its last TP_RF_TAG_LEN bytes are
 * the next page's tag. */
static int rx_write_page(tp_reflash_rx *rx)
{
    const uint32_t per = (uint32_t)rx->k * rx->payload - TP_RF_TAG_LEN, base = rx->page * per;
    uint32_t done = 0;
    unsigned i;
    for (i = 0; i < rx->k && done < per && base + done < rx->size; i++) {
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
    for (i = 0; i < TP_RF_TAG_LEN; i++) {
        const uint32_t at = per + i;
        rx->tag[i] = tp_rlnc_dec_packet(&rx->dec, at / rx->payload)[at % rx->payload];
    }
    rx->page++;
    (void)tp_rlnc_dec_init(&rx->dec, rx->k, rx->payload);
    return 0;
}

/* A complete page: written when its tag matches, else dropped (a forged or
 * changed packet went in) and started again. */
static void rx_try_page(tp_reflash_rx *rx)
{
    if (rx->state != TP_RF_STATE_RECEIVING || !tp_rlnc_dec_complete(&rx->dec) || rx->page >= rx->pages)
        return;
    if (!rx_tag_ok(rx)) {
        rx->count.bad_page++;
        (void)tp_rlnc_dec_init(&rx->dec, rx->k, rx->payload);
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
    if (len != TP_RF_DATA_HEAD + (rx->state == TP_RF_STATE_RECEIVING ? rx->payload : TP_RF_PAYLOAD)) {
        rx->count.malformed++;
        return;
    }
    if (!rx_in_session(rx, m[0]))
        return;
    if (m[1] != rx->page)
        return; /* a page it has, or one it cannot take yet */
    if (tp_rlnc_dec_add(&rx->dec, (uint16_t)(m[2] | (m[3] << 8)), m + TP_RF_DATA_HEAD,
                        len - TP_RF_DATA_HEAD) == TP_RLNC_INNOVATIVE && tp_rlnc_dec_complete(&rx->dec))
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
        rx->report_slot = (uint8_t)(rx->cfg.robot % w);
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
        rx->report_slot = (uint8_t)(q + (rank * (w - q - (w > q ? 1u : 0u))) / rx->k);
        rx->report_due = 1;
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
    if (rx->state != TP_RF_STATE_VERIFIED || rx->cfg.robot < first || rx->cfg.robot - first >= count)
        return;
    i = rx->cfg.robot - first;
    if ((m[TP_RF_CONFIRM_OFF_BITMAP + i / 8u] >> (i % 8u)) & 1u)
        rx->confirmed = 1;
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
    if (m[6] < rx->k && (m[5] < page || (m[5] == page && m[6] <= rank)))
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
    case TP_RF_MSG_ANNOUNCE: rx_announce(rx, msg, len); break;
    case TP_RF_MSG_POLL: rx_poll(rx, msg, len); break;
    case TP_RF_MSG_REPORT: rx_overhear(rx, msg, len); break;
    case TP_RF_MSG_CONFIRM: rx_confirm(rx, msg, len); break;
    default: rx->count.malformed++; break;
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
    rx->report_due = 0;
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
