/* reflash_tx.c - the gateway's re-flash engine (tripatrol/reflash.h).
 *
 * The batch rule (tools/reflash_study.py): a page goes out first as its k
 * uncoded packets (systematic), then coded repairs, each batch the
 * smallest that completes the worst robot reported with probability 0.9
 * (P(Binomial(n, 1 - loss) >= deficit)^m >= 0.9, m the robots reporting
 * at that page) under the operator's loss estimate (cfg.loss_hint): the
 * reports cannot give one, as suppression lets mostly the unluckiest
 * robots speak.  A page's first batch is its k uncoded packets and the
 * coded ones that make the whole swarm (cfg.swarm) complete it with
 * probability 0.9.  Each page but the last ends with the hash of the next
 * (the page chain, tripatrol/reflash.h): the hashes are computed once,
 * last page first, at init; the last page has only the packets its bytes
 * need.  The announcement is the ANNOUNCE and its ANNOUNCE_SIG parts, sent
 * together.  The end is a roll call (reflash.h): done only when every
 * robot expected confirmed VERIFIED; CONFIRM tells the confirmed ones to
 * keep out of the next roll calls. */
#include <string.h>

#include "tripatrol/bootle.h"
#include "tripatrol/reflash.h"

#define TX_NO_PAGE 0xFFFFu
#define TX_TARGET 0.9f

static int tx_read(void *ctx, uint32_t off, uint8_t *dst, uint32_t n)
{
    const tp_reflash_tx *tx = ctx;
    return tx->cfg.read(tx->cfg.read_ctx, off, dst, n);
}

/* packets in `page` */
static unsigned tx_k(const tp_reflash_tx *tx, unsigned page)
{
    return tp_reflash_page_k(tx->cfg.size, page);
}

/* The whole page into buf, as it is coded. */
static int tx_load(tp_reflash_tx *tx, unsigned page)
{
    if (tx->loaded == page)
        return 0;
    tx->loaded = TX_NO_PAGE;
    if (tp_reflash_page(tx_read, tx, tx->cfg.size, page,
                        page + 1u < tx->pages ? tx->hash[page + 1u] : NULL, tx->buf) == 0)
        return -1;
    tx->loaded = (uint16_t)page;
    return 0;
}

static void tx_reset_window(tp_reflash_tx *tx)
{
    tx->r_count = 0;
    tx->r_page = TX_NO_PAGE;
    tx->r_deficit = 0;
    tx->r_at_page = 0;
    tx->r_rank = 0;
    tx->r_idle = 0;
    tx->r_new = 0;
    tx->r_words = 0;
}

static unsigned tx_batch(unsigned d, unsigned m, float loss);

/* a batch: the page's k uncoded packets first (systematic) when asked,
 * then n coded ones */
static void tx_plan(tp_reflash_tx *tx, int systematic, unsigned n)
{
    tx->b_announce = tx->want_announce;
    tx->want_announce = 0;
    tx->b_poll = 1;
    tx->b_roll = 0;
    tx->b_window = tx->cfg.window;
    tx->b_seed = 0;
    tx->b_sys = 0;
    tx->b_left = 0;
    if (tx->page >= tx->pages)
        return;
    if (systematic) {
        tx->b_sys = (uint16_t)tx_k(tx, tx->page);
        tx->passes++;
    } else if (n > 0) {
        tx->repairs++;
    }
    tx->b_left = (uint16_t)n;
}

/* a page from nothing (m robots lack all of it): k uncoded packets and
 * the coded ones that make a batch complete them all with probability 0.9 */
static void tx_plan_page(tp_reflash_tx *tx, unsigned m)
{
    const unsigned k = tx_k(tx, tx->page);
    if (tx->page >= tx->served)
        tx->served = (uint16_t)(tx->page + 1u);
    tx_plan(tx, 1, tx_batch(k, m, tx->loss) - k);
}

/* Copies of the announcement (its ANNOUNCE and every ANNOUNCE_SIG part)
 * until fewer than one robot in a hundred swarms is expected to miss one
 * of its messages in every copy (at most 16). */
static uint8_t tx_announce_copies(const tp_reflash_tx *tx)
{
    const float parts = (float)(1u + TP_RF_SIG_PARTS);
    float lost = 1.0f;
    uint8_t n = 0;
    while (n < 16u && (n < 1u || (float)tx->cfg.swarm * parts * lost > 0.01f)) {
        lost *= tx->loss;
        n++;
    }
    return n;
}

int tp_reflash_tx_init(tp_reflash_tx *tx, const tp_reflash_tx_cfg *cfg)
{
    tp_reflash_tx_cfg c;
    uint8_t sig[TP_RF_SIG_BYTES];
    if (tx == NULL)
        return -1;
    if (cfg != NULL) {
        c = *cfg; /* (cfg may be tx's own: init again) */
        if (cfg->announce_sig != NULL)
            memcpy(sig, cfg->announce_sig, sizeof sig);
    }
    memset(tx, 0, sizeof *tx);
    tx->status = TP_RF_TX_GAVE_UP;
    if (cfg == NULL)
        return -1;
    cfg = &c;
    if (cfg->read == NULL || cfg->size == 0 || cfg->api == NULL || cfg->announce_sig == NULL ||
        cfg->kind > TP_RF_KIND_KEYS || tp_reflash_pages(cfg->size) > TP_RF_PAGES_MAX)
        return -1;
    tx->cfg = *cfg;
    memcpy(tx->sig, sig, sizeof tx->sig);
    tx->cfg.announce_sig = tx->sig;
    if (tx->cfg.window == 0)
        tx->cfg.window = 16;
    if (tx->cfg.announce_every == 0)
        tx->cfg.announce_every = 64;
    if (tx->cfg.max_rounds_page == 0)
        tx->cfg.max_rounds_page = 64;
    if (tx->cfg.quiet == 0)
        tx->cfg.quiet = 8;
    if (tx->cfg.confirm == 0)
        tx->cfg.confirm = 2; /* a third silent window cost more than the laggards it found */
    if (tx->cfg.swarm == 0)
        tx->cfg.swarm = 1;
    if (tx->cfg.confirmed == NULL || tx->cfg.confirmed_len < (tx->cfg.swarm + 7u) / 8u)
        return -1;
    memset(tx->cfg.confirmed, 0, tx->cfg.confirmed_len);
    tx->pages = (uint16_t)tp_reflash_pages(cfg->size);
    /* the chain, from the last page: page p ends with the hash of p + 1 */
    tx->loaded = TX_NO_PAGE;
    if (tp_reflash_chain(tx->cfg.api, tx_read, tx, tx->cfg.size, tx->hash, tx->buf) < 0)
        return -1;
    tx->next_seed = TP_RF_K;
    tx->loss = (float)tx->cfg.loss_hint / 1000.0f;
    if (tx->loss > 0.95f)
        tx->loss = 0.95f;
    tx->status = TP_RF_TX_RUNNING;
    tx_reset_window(tx);
    tx->want_announce = 1;
    tx_plan_page(tx, tx->cfg.swarm);
    /* a robot that misses the first announcement misses the first page */
    tx->b_announce = tx_announce_copies(tx);
    return 0;
}

size_t tp_reflash_tx_announce(const tp_reflash_tx *tx, unsigned i, uint8_t *out, size_t cap)
{
    if (tx == NULL || out == NULL || i > TP_RF_SIG_PARTS)
        return 0;
    if (i == 0) {
        if (cap < TP_RF_ANNOUNCE_LEN)
            return 0;
        out[0] = TP_RF_MSG_ANNOUNCE;
        out[1] = tx->cfg.session;
        tp_put_le32(out + TP_RF_ANNOUNCE_OFF_VERSION, tx->cfg.version);
        tp_put_le32(out + TP_RF_ANNOUNCE_OFF_SIZE, tx->cfg.size);
        out[TP_RF_ANNOUNCE_OFF_K] = TP_RF_K;
        out[TP_RF_ANNOUNCE_OFF_PAYLOAD] = TP_RF_PAYLOAD;
        out[TP_RF_ANNOUNCE_OFF_KIND] = tx->cfg.kind;
        out[TP_RF_ANNOUNCE_OFF_RESERVED] = 0;
        memcpy(out + TP_RF_ANNOUNCE_OFF_HASH0, tx->hash[0], TP_RF_HASH_LEN);
        return TP_RF_ANNOUNCE_LEN;
    }
    if (cap < TP_RF_ANNOUNCE_SIG_LEN)
        return 0;
    out[0] = TP_RF_MSG_ANNOUNCE_SIG;
    out[1] = tx->cfg.session;
    out[TP_RF_ANNOUNCE_SIG_OFF_PART] = (uint8_t)(i - 1u);
    memcpy(out + TP_RF_ANNOUNCE_SIG_OFF_BYTES, tx->sig + (i - 1u) * TP_RF_SIG_PART, TP_RF_SIG_PART);
    return TP_RF_ANNOUNCE_SIG_LEN;
}

static size_t tx_data(tp_reflash_tx *tx, uint8_t *out, int systematic)
{
    uint16_t seed;
    if (tx_load(tx, tx->page) < 0)
        return 0;
    if (systematic) {
        seed = tx->b_seed++;
    } else {
        seed = tx->next_seed;
        tx->next_seed = tx->next_seed == 0xFFFFu ? TP_RF_K : (uint16_t)(tx->next_seed + 1u);
    }
    out[0] = (uint8_t)(TP_RF_MSG_DATA | (tx->cfg.session & 0x0Fu));
    out[1] = (uint8_t)tx->page;
    out[2] = (uint8_t)seed;
    out[3] = (uint8_t)(seed >> 8);
    {
        const unsigned k = tx_k(tx, tx->page);
        if (tp_rlnc_encode(tx->buf, (size_t)k * TP_RF_PAYLOAD, k, TP_RF_PAYLOAD, seed,
                           out + TP_RF_DATA_HEAD, TP_RF_PAYLOAD) != TP_RF_PAYLOAD)
            return 0;
    }
    tx->sent_page++;
    return TP_RF_DATA_LEN;
}

static int tx_is_confirmed(const tp_reflash_tx *tx, uint32_t id)
{
    return (tx->cfg.confirmed[id / 8u] >> (id & 7u)) & 1u;
}

/* A robot's word heard: its range gets a CONFIRM after the window. */
static void tx_heard(tp_reflash_tx *tx, uint32_t id)
{
    const uint32_t r = id / TP_RF_CONFIRM_IDS;
    tx->conf_dirty[r / 8u] |= (uint8_t)(1u << (r % 8u));
    tx->r_words++;
}

static int tx_range_due(const tp_reflash_tx *tx, uint32_t r)
{
    return (tx->conf_due[r / 8u] >> (r % 8u)) & 1u;
}

/* The CONFIRM of the next due TP_RF_CONFIRM_IDS-aligned range from
 * b_conf_id that holds a confirmed robot (its bitmap up to the last of
 * them), the due ranges again for each copy; 0 when the copies are out. */
static size_t tx_confirm_msg(tp_reflash_tx *tx, uint8_t *out)
{
    uint32_t bits = tx->cfg.confirmed_len * 8u, id = tx->b_conf_id, first, i, last = 0;
    if (bits > 65536u)
        bits = 65536u; /* robot ids are u16 */
    for (;;) {
        while (id < bits && (!tx_range_due(tx, id / TP_RF_CONFIRM_IDS) || !tx_is_confirmed(tx, id)))
            id = !tx_range_due(tx, id / TP_RF_CONFIRM_IDS)
                     ? id - id % TP_RF_CONFIRM_IDS + TP_RF_CONFIRM_IDS
                     : id + ((id & 7u) == 0 && tx->cfg.confirmed[id / 8u] == 0 ? 8u : 1u);
        if (id < bits)
            break;
        if (tx->b_confirm <= 1u || tx->b_conf_id == 0) {
            tx->b_confirm = 0;
            return 0;
        }
        tx->b_confirm--; /* the next copy */
        id = tx->b_conf_id = 0;
    }
    first = id - id % TP_RF_CONFIRM_IDS;
    memset(out, 0, TP_RF_CONFIRM_LEN);
    for (i = 0; i < TP_RF_CONFIRM_IDS && first + i < bits; i++)
        if (tx_is_confirmed(tx, first + i)) {
            out[TP_RF_CONFIRM_OFF_BITMAP + i / 8u] |= (uint8_t)(1u << (i & 7u));
            last = i;
        }
    out[TP_RF_CONFIRM_OFF_TYPE] = TP_RF_MSG_CONFIRM;
    out[TP_RF_CONFIRM_OFF_SESSION] = tx->cfg.session;
    out[TP_RF_CONFIRM_OFF_FIRST] = (uint8_t)first;
    out[TP_RF_CONFIRM_OFF_FIRST + 1] = (uint8_t)(first >> 8);
    out[TP_RF_CONFIRM_OFF_COUNT] = (uint8_t)(last + 1u);
    tx->b_conf_id = first + TP_RF_CONFIRM_IDS;
    tx->confirms++;
    return TP_RF_CONFIRM_LEN;
}

size_t tp_reflash_tx_next(tp_reflash_tx *tx, uint8_t *out, size_t cap)
{
    size_t n = 0;
    if (tx == NULL || out == NULL || cap < TP_RF_MSG_MAX || tx->status != TP_RF_TX_RUNNING)
        return 0;
    if (tx->b_confirm)
        n = tx_confirm_msg(tx, out);
    if (n > 0) {
        /* a CONFIRM */
    } else if (tx->b_announce) {
        /* a copy is the ANNOUNCE, then its ANNOUNCE_SIG parts */
        n = tp_reflash_tx_announce(tx, tx->b_ann_part, out, cap);
        if (++tx->b_ann_part > TP_RF_SIG_PARTS) {
            tx->b_ann_part = 0;
            tx->b_announce--;
        }
    } else if (tx->b_sys > 0) {
        tx->b_sys--;
        n = tx_data(tx, out, 1);
    } else if (tx->b_left > 0) {
        tx->b_left--;
        n = tx_data(tx, out, 0);
    } else if (tx->b_poll) {
        tx->b_poll = 0;
        out[0] = TP_RF_MSG_POLL;
        out[1] = tx->cfg.session;
        out[2] = tx->b_roll ? (uint8_t)TP_RF_POLL_ROLL_CALL : (uint8_t)tx->page;
        out[3] = tx->b_window;
        if (tx->b_roll)
            tx->roll_calls++;
        n = TP_RF_POLL_LEN;
    }
    if (n > 0)
        tx->sent++;
    return n;
}

/* A TALLY: its sender's word and the ones it relays, each confirming its
 * robot (a word relayed is as good as one heard: neither is signed). */
static void tx_tally(tp_reflash_tx *tx, const uint8_t *m)
{
    const uint32_t id = tp_le16(m + TP_RF_TALLY_OFF_ROBOT), base = id - id % TP_RF_TALLY_IDS;
    const unsigned own = id % TP_RF_TALLY_IDS;
    unsigned i;
    if (m[TP_RF_TALLY_OFF_SESSION] != tx->cfg.session) {
        tx->r_idle = 1; /* it holds another session's image: announce again */
        return;
    }
    if (tp_le32(m + TP_RF_TALLY_OFF_VERSION) != tx->cfg.version ||
        !((m[TP_RF_TALLY_OFF_BITMAP + own / 8u] >> (own % 8u)) & 1u)) {
        tx->bad_reports++;
        return;
    }
    for (i = 0; i < TP_RF_TALLY_IDS; i++) {
        const uint32_t r = base + i;
        const uint8_t bit = (uint8_t)(1u << (r & 7u));
        if (!((m[TP_RF_TALLY_OFF_BITMAP + i / 8u] >> (i % 8u)) & 1u))
            continue;
        if (r / 8u >= tx->cfg.confirmed_len) {
            tx->bad_reports++; /* beyond the caller's bitmap: the rest too */
            return;
        }
        if (!(tx->cfg.confirmed[r / 8u] & bit)) {
            tx->cfg.confirmed[r / 8u] |= bit;
            tx->n_confirmed++;
            tx->r_new++;
        }
        tx_heard(tx, r);
    }
}

void tp_reflash_tx_report(tp_reflash_tx *tx, const uint8_t *m, size_t len)
{
    unsigned page, rank;
    if (tx == NULL || m == NULL)
        return;
    if (len == TP_RF_TALLY_LEN && m[0] == TP_RF_MSG_TALLY) {
        tx->reports++;
        tx->r_count++;
        tx_tally(tx, m);
        return;
    }
    if (len != TP_RF_REPORT_LEN || m[0] != TP_RF_MSG_REPORT) {
        tx->bad_reports++;
        return;
    }
    tx->reports++;
    tx->r_count++;
    if (m[4] == TP_RF_STATE_IDLE || m[3] != tx->cfg.session) {
        tx->r_idle = 1; /* it has not heard this transfer's ANNOUNCE */
        return;
    }
    if (m[4] == TP_RF_STATE_REFUSED) {
        tx->refused_reports++;
        return;
    }
    if (m[4] == TP_RF_STATE_VERIFIED) {
        const unsigned id = (unsigned)m[1] | ((unsigned)m[2] << 8);
        const uint32_t v = (uint32_t)m[7] | ((uint32_t)m[8] << 8) | ((uint32_t)m[9] << 16) |
                           ((uint32_t)m[10] << 24);
        const uint8_t bit = (uint8_t)(1u << (id & 7u));
        if (v != tx->cfg.version || id / 8u >= tx->cfg.confirmed_len) {
            tx->bad_reports++;
            return;
        }
        if (!(tx->cfg.confirmed[id / 8u] & bit)) {
            tx->cfg.confirmed[id / 8u] |= bit;
            tx->n_confirmed++;
            tx->r_new++;
        }
        tx_heard(tx, id);
        return;
    }
    page = m[5];
    rank = m[6];
    /* a robot decodes a page as soon as it is complete: rank k is not a report */
    if (m[4] != TP_RF_STATE_RECEIVING || page >= tx->pages || rank >= tx_k(tx, page)) {
        tx->bad_reports++;
        return;
    }
    if (tx->r_page == TX_NO_PAGE || page < tx->r_page) {
        tx->r_page = (uint16_t)page;
        tx->r_deficit = (uint8_t)(tx_k(tx, page) - rank);
        tx->r_rank = (uint8_t)rank;
        tx->r_at_page = 1;
    } else if (page == tx->r_page) {
        tx->r_at_page++;
        if (tx_k(tx, page) - rank > tx->r_deficit) {
            tx->r_deficit = (uint8_t)(tx_k(tx, page) - rank);
            tx->r_rank = (uint8_t)rank;
        }
    }
}

/* smallest n >= d with P(Binomial(n, q) >= d)^m >= TX_TARGET (capped) */
static unsigned tx_batch(unsigned d, unsigned m, float loss)
{
    float dist[TP_RF_K + 1], all;
    const float q = 1.0f - loss;
    const unsigned cap = 8u * TP_RF_K;
    unsigned n, j, i;
    if (d == 0)
        return 0;
    if (m < 1)
        m = 1;
    if (m > 4096)
        m = 4096;
    memset(dist, 0, sizeof dist);
    dist[0] = 1.0f; /* successes so far, d absorbing */
    for (n = 1; n <= cap; n++) {
        dist[d] += dist[d - 1] * q;
        for (j = d - 1; j > 0; j--)
            dist[j] = dist[j] * (1.0f - q) + dist[j - 1] * q;
        dist[0] *= 1.0f - q;
        if (n < d)
            continue;
        for (all = 1.0f, i = 0; i < m; i++)
            all *= dist[d];
        if (all >= TX_TARGET)
            return n;
    }
    return cap;
}

/* Roll calls without a new confirmation before the transfer ends
 * INCOMPLETE: a robot alive is heard (its POLL and its REPORT both
 * arrive) with probability (1 - loss)^2 a roll call, so wait until
 * missing it is below 1 in 1000 (at least cfg.quiet, at most 64). */
static unsigned tx_quiet(const tp_reflash_tx *tx)
{
    const float q = (1.0f - tx->loss) * (1.0f - tx->loss);
    float miss = 1.0f;
    unsigned n = 0;
    while (n < 64u && (n < tx->cfg.quiet || miss > 0.001f)) {
        miss *= 1.0f - q;
        n++;
    }
    return n;
}

/* Silent windows before leaving a page: until a robot still lacking it
 * would have been heard with probability 0.9 (a clean channel needs one),
 * at most cfg.confirm. */
static unsigned tx_confirm(const tp_reflash_tx *tx)
{
    const float q = (1.0f - tx->loss) * (1.0f - tx->loss);
    float miss = 1.0f - q;
    unsigned n = 1;
    while (n < tx->cfg.confirm && miss > 0.1f) {
        miss *= 1.0f - q;
        n++;
    }
    return n;
}

/* Copies of a batch's CONFIRMs: a robot that misses them all answers the
 * next roll call again (one report, if it hears the POLL), so one more
 * copy of each range's CONFIRM is worth sending while it spares more than
 * one report, judged by the words heard per range (at least 1, at most 4). */
static uint8_t tx_confirm_copies(const tp_reflash_tx *tx)
{
    const float q = (1.0f - tx->loss) * (1.0f - tx->loss);
    unsigned ranges = 0, i;
    float spared;
    uint8_t n = 1;
    for (i = 0; i < sizeof tx->conf_due; i++) {
        unsigned b = tx->conf_due[i];
        for (; b != 0; b &= b - 1u)
            ranges++;
    }
    if (ranges == 0)
        return 0;
    /* robots of a range that would miss n copies and answer again */
    spared = (float)tx->r_words / (float)ranges * tx->loss * q;
    while (n < 4u && spared >= 1.0f) {
        spared *= tx->loss;
        n++;
    }
    return n;
}

/* A roll call: a window for the robots not confirmed yet, one slot wider
 * for each roll call in a row without a new confirmation (two robots
 * whose ids differ by a multiple of one width do not share the next). */
static void tx_plan_roll_call(tp_reflash_tx *tx)
{
    unsigned w = tx->cfg.swarm > tx->n_confirmed ? tx->cfg.swarm - tx->n_confirmed : 1u;
    w += tx->stale;
    tx_plan(tx, 0, 0);
    tx->b_roll = 1;
    tx->b_window = (uint8_t)(w > 255u ? 255u : w);
}

int tp_reflash_tx_end_window(tp_reflash_tx *tx)
{
    const int roll = tx != NULL && tx->b_roll;
    if (tx == NULL)
        return TP_RF_TX_GAVE_UP;
    if (tx->status != TP_RF_TX_RUNNING)
        return tx->status;
    tx->rounds++;
    if (tx->n_confirmed >= tx->cfg.swarm && tx->r_page == TX_NO_PAGE) {
        /* every robot expected said VERIFIED, and none in this transfer lacks anything */
        tx->status = TP_RF_TX_DONE;
        return tx->status;
    }
    if (tx->r_idle || tx->rounds % tx->cfg.announce_every == 0)
        tx->want_announce = 1;
    if (roll) {
        tx->stale = tx->r_new ? 0 : (uint8_t)(tx->stale < 255u ? tx->stale + 1u : 255u);
        if (tx->stale >= tx_quiet(tx)) {
            tx->status = TP_RF_TX_INCOMPLETE;
            return tx->status;
        }
    }
    if (roll && tx->r_page == TX_NO_PAGE) {
        /* nobody lacks a page */
        tx_plan_roll_call(tx);
    } else if (tx->r_page != TX_NO_PAGE) {
        tx->silent = 0;
        if (tx->r_page != tx->page) {
            /* a robot lacks an earlier page (it joined late, rebooted or
             * missed the end of it): serve that one again */
            tx->page = tx->r_page;
            tx->backs++;
            if (tx->r_at_page > tx->behind)
                tx->behind = tx->r_at_page;
            tx->rounds_page = 0;
            tx->sent_page = 0;
        }
        if (++tx->rounds_page > tx->cfg.max_rounds_page) {
            tx->status = TP_RF_TX_GAVE_UP;
            return tx->status;
        }
        if (tx->r_deficit == tx_k(tx, tx->page))
            tx_plan_page(tx, tx->r_at_page);
        else
            tx_plan(tx, 0, tx_batch(tx->r_deficit, tx->r_at_page, tx->loss));
    } else {
        tx->silent++;
        if (tx->page < tx->pages && tx->silent >= tx_confirm(tx)) {
            tx->page++;
            tx->silent = 0;
            tx->rounds_page = 0;
            tx->sent_page = 0;
            if (tx->page >= tx->pages) {
                /* every page served: the roll call (one still lacking answers it too) */
                tx->behind = 0;
                tx_plan_roll_call(tx);
            } else if (tx->page < tx->served && tx->behind > 0) {
                tx_plan_page(tx, tx->behind); /* the robots we went back for lack it all */
            } else if (tx->page < tx->served) {
                tx_plan(tx, 0, 0); /* served before (we went back): ask first */
            } else {
                tx->behind = 0;
                tx_plan_page(tx, tx->cfg.swarm);
            }
        } else if (tx->page >= tx->pages) {
            tx->silent = 0;
            tx_plan_roll_call(tx);
        } else {
            tx_plan(tx, 0, 0); /* poll again */
        }
    }
    /* after a window in which robots' words were heard: tell those ranges'
     * confirmed robots, so that the next roll call hears only the others */
    memcpy(tx->conf_due, tx->conf_dirty, sizeof tx->conf_due);
    memset(tx->conf_dirty, 0, sizeof tx->conf_dirty);
    tx->b_confirm = tx->n_confirmed > 0 ? tx_confirm_copies(tx) : 0;
    tx->b_conf_id = 0;
    tx_reset_window(tx);
    return tx->status;
}
