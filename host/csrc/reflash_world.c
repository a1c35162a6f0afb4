/* reflash_world.c - the simulated swarm re-flash (reflash_world.h). */
#include <string.h>

#include "reflash_world.h"

#include "tripatrol/bootkeys.h"
#include "tripatrol/bootle.h"

#define RW_PER TP_RF_PAGE_IMAGE /* image bytes a page (the page chain) */
#define RW_SLOTS 256

static uint64_t rw_next(tp_rw *w)
{
    uint64_t x = w->rng;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    w->rng = x;
    return x * 0x2545F4914F6CDD1DULL;
}

static double rw_unit(tp_rw *w)
{
    return (double)(rw_next(w) >> 11) * (1.0 / 9007199254740992.0);
}

/* ---- a robot's flash: the slot's first pages, then its seal page ---------- */
static uint8_t *rw_at(tp_rw_robot *b, uint32_t addr)
{
    uint32_t off, idx;
    if (addr < b->map.stage_base || addr - b->map.stage_base >= b->map.slot_size)
        return NULL;
    off = addr - b->map.stage_base;
    idx = off / b->map.page;
    if (idx == b->map.slot_size / b->map.page - 1u)
        idx = b->slot_pages - 1u;
    else if (idx >= b->slot_pages - 1u)
        return NULL;
    return b->mem + idx * b->map.page + off % b->map.page;
}

static int rw_erase(void *ctx, uint32_t addr)
{
    tp_rw_robot *b = ctx;
    uint8_t *p = rw_at(b, addr);
    if (p == NULL || (addr - b->map.stage_base) % b->map.page != 0)
        return -1;
    memset(p, 0xFF, b->map.page);
    return 0;
}

static int rw_program(void *ctx, uint32_t addr, uint32_t word)
{
    tp_rw_robot *b = ctx;
    uint8_t *p = rw_at(b, addr);
    int i;
    if (p == NULL || (addr & 3u) != 0)
        return -1;
    for (i = 0; i < 4; i++)
        if ((uint8_t)(word >> (8 * i)) & (uint8_t)~p[i])
            return -1; /* would set a bit */
    for (i = 0; i < 4; i++)
        p[i] &= (uint8_t)(word >> (8 * i));
    return 0;
}

static void rw_read(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n)
{
    tp_rw_robot *b = ctx;
    uint32_t i;
    for (i = 0; i < n; i++) {
        const uint8_t *p = rw_at(b, addr + i);
        dst[i] = p ? *p : 0xFFu;
    }
}

static int rw_map(uint32_t code, tp_bootmap *m)
{
    memset(m, 0, sizeof *m);
    return tp_bootmap_of(code, m) == TP_BOOTMAP_OK ? 0 : -1;
}

static uint32_t rw_max_size(const tp_rw_cfg *c)
{
    return c->image2 != NULL && c->image2_size > c->image_size ? c->image2_size : c->image_size;
}

static uint32_t rw_packets(uint32_t size)
{
    return (size + RW_PER - 1u) / RW_PER * TP_RF_K;
}

static size_t rw_sizes(const tp_rw_cfg *c, uint32_t *slot_pages, size_t *bitmap)
{
    tp_bootmap m;
    if (c == NULL || c->robots < 1 || rw_map(c->map_code, &m) < 0 || c->image == NULL ||
        c->image_size == 0)
        return 0;
    *slot_pages = (rw_max_size(c) + m.page - 1u) / m.page + 1u;
    *bitmap = ((size_t)rw_packets(rw_max_size(c)) + 63u) / 64u * 8u;
    return (size_t)c->robots * (sizeof(tp_rw_robot) + (size_t)*slot_pages * m.page + *bitmap);
}

size_t tp_rw_mem_size(const tp_rw_cfg *cfg)
{
    uint32_t sp;
    size_t bm;
    return rw_sizes(cfg, &sp, &bm);
}

static void rw_robot_start(tp_rw *w, tp_rw_robot *b)
{
    tp_reflash_rx_cfg rc;
    rc.map = &b->map;
    rc.flash = &b->ops;
    rc.api = tp_bootapi_own();
    rc.keys = b->keys;
    rc.ann = &b->ann;
    rc.running = b->running;
    rc.robot = (uint16_t)b->index;
    tp_rf_ann_clear(&b->ann);
    (void)tp_reflash_rx_init(&b->rx, &rc);
    b->missing = w->packets;
    b->resend_done = 0;
    memset(b->have, 0, (w->packets + 7u) / 8u);
}

/* the operator's loss estimate: the channel's mean (bursts included) */
static double rw_mean_loss(const tp_rw_cfg *c)
{
    double bad;
    if (!c->burst || c->p_enter + c->p_leave <= 0.0)
        return c->loss;
    bad = c->p_enter / (c->p_enter + c->p_leave);
    return c->loss * (1.0 - bad) + c->loss_bad * bad;
}

static int rw_gateway(tp_rw *w, const uint8_t *img, uint32_t size, uint32_t version, uint8_t kind,
                      const uint8_t *sig, uint8_t session)
{
    tp_rw_gw_cfg gc;
    memset(&gc, 0, sizeof gc);
    w->img = img;
    w->img_size = size;
    w->img_version = version;
    w->img_kind = kind;
    w->packets = rw_packets(size);
    /* the image in payload-sized packets: what any scheme must deliver (the
     * padding of the last page and the page chain's hashes are overhead) */
    w->t.image_packets = (size + TP_RF_PAYLOAD - 1u) / TP_RF_PAYLOAD;
    gc.img = img;
    gc.size = size;
    gc.version = version;
    gc.kind = kind;
    gc.sig = sig;
    gc.session = session;
    gc.window = (uint8_t)w->cfg.window;
    gc.swarm = (uint16_t)w->cfg.robots;
    gc.loss_permille = (uint16_t)(rw_mean_loss(&w->cfg) * 1000.0 + 0.5);
    /* the robots' ids, in 64s: a report of an id beyond is refused */
    gc.ids = ((uint32_t)w->cfg.robots + 63u) / 64u * 64u;
    return tp_rw_gw_setup(&w->gw, &gc);
}

int tp_rw_init(tp_rw *w, const tp_rw_cfg *cfg, void *mem, size_t len)
{
    uint32_t slot_pages;
    size_t bitmap, need;
    uint8_t *p = mem;
    int32_t i, f;
    if (w == NULL)
        return -1;
    memset(w, 0, sizeof *w);
    need = rw_sizes(cfg, &slot_pages, &bitmap);
    if (need == 0 || mem == NULL || len < need || ((uintptr_t)mem & 7u) != 0 || cfg->keys == NULL ||
        tp_keyblock_count(cfg->keys) < 0 || cfg->image_sig == NULL ||
        (cfg->image2 != NULL && cfg->image2_sig == NULL) || cfg->robots > 65535 ||
        (cfg->n_faults > 0 && cfg->faults == NULL) || cfg->window < 0 || cfg->window > 255)
        return -1;
    w->cfg = *cfg;
    if (w->cfg.max_rounds <= 0)
        w->cfg.max_rounds = 2000;
    if (w->cfg.window == 0)
        w->cfg.window = 16;
    w->rng = cfg->seed * 0x9E3779B97F4A7C15ULL + 0x1234567u;
    if (w->rng == 0)
        w->rng = 1;
    w->slot_pages = slot_pages;
    w->bots = (tp_rw_robot *)(void *)p;
    p += (size_t)cfg->robots * sizeof(tp_rw_robot);
    w->flash = p;
    p += (size_t)cfg->robots * slot_pages * TP_MAP_TPBOOT_LM3S8962_PAGE;
    w->poll_window = w->cfg.window;
    w->corrupt_byte = -1;
    w->image_no = 1;
    if (rw_gateway(w, cfg->image, cfg->image_size, cfg->version, cfg->kind, cfg->image_sig, 1) < 0)
        return -1;
    for (i = 0; i < cfg->robots; i++) {
        tp_rw_robot *b = &w->bots[i];
        memset(b, 0, sizeof *b);
        (void)rw_map(cfg->map_code, &b->map);
        b->index = i;
        b->slot_pages = slot_pages;
        b->mem = w->flash + (size_t)i * slot_pages * b->map.page;
        memset(b->mem, 0xFF, (size_t)slot_pages * b->map.page);
        b->have = p + (size_t)i * bitmap;
        b->ops.erase = rw_erase;
        b->ops.program = rw_program;
        b->ops.read = rw_read;
        b->ops.ctx = b;
        b->present = 1;
        b->running = cfg->running;
        memcpy(b->keys, cfg->keys, TP_KEYBLOCK_SIZE);
    }
    for (f = 0; f < cfg->n_faults; f++) {
        const tp_rw_fault *x = &cfg->faults[f];
        if (x->kind < TP_RW_DIE || x->kind >= TP_RW_FAULT_KINDS)
            return -1;
        if (x->kind == TP_RW_IMAGE2 && cfg->image2 == NULL)
            return -1;
        if (x->kind == TP_RW_DIE || x->kind == TP_RW_REBOOT || x->kind == TP_RW_JOIN ||
            x->kind == TP_RW_WRONG_KEY || x->kind == TP_RW_RUNNING) {
            if (x->robot < 0 || x->robot >= cfg->robots)
                return -1;
            if (x->kind == TP_RW_JOIN && x->round > 0)
                w->bots[x->robot].present = 0;
            if (x->kind == TP_RW_WRONG_KEY)
                w->bots[x->robot].keys[TP_KEYBLOCK_OFF_KEYS] ^= 0x55u; /* its first key another */
            if (x->kind == TP_RW_RUNNING)
                w->bots[x->robot].running = (uint32_t)x->arg;
        }
    }
    for (i = 0; i < cfg->robots; i++)
        rw_robot_start(w, &w->bots[i]);
    return 0;
}

/* ---- the radio -------------------------------------------------------------- */
static int rw_heard(tp_rw *w, tp_rw_robot *b)
{
    double loss = w->cfg.loss;
    if (w->cfg.burst) {
        if (b->bad ? rw_unit(w) < w->cfg.p_leave : rw_unit(w) < w->cfg.p_enter)
            b->bad = (uint8_t)!b->bad;
        if (b->bad)
            loss = w->cfg.loss_bad;
    }
    return loss <= 0.0 || rw_unit(w) >= loss;
}

static int rw_live(const tp_rw_robot *b)
{
    return b->present && !b->dead;
}

static void rw_broadcast(tp_rw *w, const uint8_t *msg, size_t len)
{
    int32_t i;
    if (msg[0] == TP_RF_MSG_POLL && len == TP_RF_POLL_LEN)
        w->poll_window = msg[3] ? msg[3] : 1; /* a roll call's is its own */
    for (i = 0; i < w->cfg.robots; i++) {
        tp_rw_robot *b = &w->bots[i];
        if (rw_live(b) && rw_heard(w, b))
            tp_reflash_rx_hear(&b->rx, msg, len);
    }
}

/* ---- faults ---------------------------------------------------------------- */
/* the attacker aims at the page most robots decode (the lowest of them on a tie) */
static unsigned rw_target_page(const tp_rw *w)
{
    unsigned hist[TP_RF_PAGES_MAX + 1], best = 0;
    int32_t i;
    memset(hist, 0, sizeof hist);
    for (i = 0; i < w->cfg.robots; i++)
        if (rw_live(&w->bots[i]) && w->bots[i].rx.state == TP_RF_STATE_RECEIVING)
            hist[w->bots[i].rx.page]++;
    for (i = 1; i <= (int32_t)TP_RF_PAGES_MAX; i++)
        if (hist[i] > hist[best])
            best = (unsigned)i;
    return best;
}

static void rw_attack(tp_rw *w, const tp_rw_fault *x)
{
    uint8_t m[TP_RF_MSG_MAX];
    int32_t n, j;
    unsigned i;
    if (x->kind == TP_RW_FORGE) {
        /* the announcement of a higher version in another session, with the
         * real key id (so that a robot spends its verification on it) and
         * random bytes for a signature */
        const uint8_t session = (uint8_t)(w->gw.tx.cfg.session + 7u);
        for (i = 0; i <= TP_RF_SIG_PARTS; i++) {
            (void)tp_reflash_tx_announce(&w->gw.tx, i, m, sizeof m);
            m[1] = session;
            if (i == 0) {
                tp_put_le32(m + TP_RF_ANNOUNCE_OFF_VERSION,
                            tp_le32(m + TP_RF_ANNOUNCE_OFF_VERSION) + 100u);
            } else {
                for (j = (i == 1 ? TP_SIG_KEY_ID_LEN : 0); j < (int32_t)TP_RF_SIG_PART; j++)
                    m[TP_RF_ANNOUNCE_SIG_OFF_BYTES + j] = (uint8_t)rw_next(w);
            }
            rw_broadcast(w, m, i == 0 ? TP_RF_ANNOUNCE_LEN : TP_RF_ANNOUNCE_SIG_LEN);
            w->t.attack_packets++;
        }
    } else if (x->kind == TP_RW_JUNK) {
        n = x->arg > 0 ? x->arg : 1;
        for (j = 0; j < n; j++) {
            size_t k;
            const uint16_t seed = (uint16_t)(TP_RF_K + rw_next(w) % (65536u - TP_RF_K));
            m[0] = (uint8_t)(TP_RF_MSG_DATA | (w->gw.tx.cfg.session & 0x0Fu));
            m[1] = (uint8_t)rw_target_page(w);
            m[2] = (uint8_t)seed;
            m[3] = (uint8_t)(seed >> 8);
            for (k = TP_RF_DATA_HEAD; k < TP_RF_DATA_LEN; k++)
                m[k] = (uint8_t)rw_next(w);
            rw_broadcast(w, m, TP_RF_DATA_LEN);
            w->t.attack_packets++;
        }
    }
}

static void rw_faults(tp_rw *w)
{
    int32_t f;
    for (f = 0; f < w->cfg.n_faults; f++) {
        const tp_rw_fault *x = &w->cfg.faults[f];
        tp_rw_robot *b = x->robot >= 0 && x->robot < w->cfg.robots ? &w->bots[x->robot] : NULL;
        if (x->round != w->round)
            continue;
        switch (x->kind) {
        case TP_RW_DIE:
            b->dead = 1;
            break;
        case TP_RW_REBOOT:
            rw_robot_start(w, b);
            break;
        case TP_RW_JOIN:
            b->present = 1;
            break;
        case TP_RW_FORGE:
        case TP_RW_JUNK:
            rw_attack(w, x);
            break;
        case TP_RW_CORRUPT:
            w->corrupt_byte = x->arg >= 0 ? x->arg % (int32_t)TP_RF_DATA_LEN : 0;
            break;
        case TP_RW_IMAGE2:
            if (w->image_no == 1 &&
                rw_gateway(w, w->cfg.image2, w->cfg.image2_size, w->cfg.version2, w->cfg.kind2,
                           w->cfg.image2_sig, 2) == 0) {
                int32_t i;
                w->image_no = 2;
                w->done = 0;
                for (i = 0; i < w->cfg.robots; i++)
                    if (w->cfg.scheme == TP_RW_RESEND)
                        rw_robot_start(w, &w->bots[i]);
            }
            break;
        default:
            break;
        }
    }
}

static int rw_pending(const tp_rw *w)
{
    int32_t f;
    for (f = 0; f < w->cfg.n_faults; f++) {
        const tp_rw_fault *x = &w->cfg.faults[f];
        if (x->round > w->round && (x->kind == TP_RW_JOIN || x->kind == TP_RW_REBOOT ||
                                    (x->kind == TP_RW_IMAGE2 && w->image_no == 1)))
            return 1;
    }
    return 0;
}

/* ---- the report window ------------------------------------------------------ */
typedef void (*rw_sink)(void *ctx, const uint8_t *report, size_t len);

static void rw_to_gateway(void *ctx, const uint8_t *report, size_t len)
{
    tp_rw *w = ctx;
    tp_reflash_tx_report(&w->gw.tx, report, len);
}

/* due robots report in slot order; each report reaches the gateway (the
 * sink) and the other due robots through the lossy radio */
static void rw_window(tp_rw *w, rw_sink sink, void *ctx)
{
    uint8_t m[TP_RF_MSG_MAX];
    size_t n;
    int32_t s, i, j;
    for (s = 0; s < w->poll_window && s < RW_SLOTS; s++) {
        for (i = 0; i < w->cfg.robots; i++) {
            tp_rw_robot *b = &w->bots[i];
            if (!rw_live(b) || tp_reflash_rx_report_slot(&b->rx) != s)
                continue;
            n = tp_reflash_rx_report(&b->rx, m, sizeof m);
            if (n == 0)
                continue;
            w->t.radio_packets++;
            w->t.reports++;
            if (rw_heard(w, b)) {
                w->t.reports_heard++;
                sink(ctx, m, n);
            }
            for (j = 0; j < w->cfg.robots; j++) {
                tp_rw_robot *o = &w->bots[j];
                if (j != i && rw_live(o) && tp_reflash_rx_report_slot(&o->rx) >= 0 &&
                    rw_unit(w) >= w->cfg.loss)
                    tp_reflash_rx_hear(&o->rx, m, n);
            }
        }
    }
}

/* ---- a gateway outside the world (tp_rw_radio, tp_rw_window) -------------- */
typedef struct rw_buf {
    uint8_t *out;
    size_t cap, len, count;
} rw_buf;

static void rw_to_buf(void *ctx, const uint8_t *report, size_t len)
{
    rw_buf *b = ctx;
    if (len <= TP_RF_MSG_MAX && b->len + TP_RW_REC <= b->cap) {
        b->out[b->len] = (uint8_t)len;
        memcpy(b->out + b->len + 1u, report, len);
        b->len += TP_RW_REC;
        b->count++;
    }
}

void tp_rw_radio(tp_rw *w, const uint8_t *msg, size_t len)
{
    if (w == NULL || msg == NULL || len == 0 || len > TP_RF_MSG_MAX)
        return;
    w->t.radio_packets++;
    w->t.gateway_packets++;
    if ((msg[0] & 0xF0u) == TP_RF_MSG_DATA)
        w->t.data_packets++;
    rw_broadcast(w, msg, len);
}

size_t tp_rw_window(tp_rw *w, uint8_t *out, size_t cap)
{
    rw_buf b;
    if (w == NULL || out == NULL)
        return 0;
    b.out = out;
    b.cap = cap;
    b.len = b.count = 0;
    rw_faults(w);
    rw_window(w, rw_to_buf, &b);
    w->round++;
    return b.count;
}

/* ---- rlnc: a batch, then the report window ------------------------------------ */
static void rw_round_rlnc(tp_rw *w)
{
    uint8_t m[TP_RF_MSG_MAX];
    size_t n;
    if (w->gw.tx.status != TP_RF_TX_RUNNING)
        return;
    while ((n = tp_reflash_tx_next(&w->gw.tx, m, sizeof m)) > 0) {
        w->t.radio_packets++;
        w->t.gateway_packets++;
        if ((m[0] & 0xF0u) == TP_RF_MSG_DATA) {
            w->t.data_packets++;
            if (w->corrupt_byte >= 0) {
                /* changed on the air: the header too, when the byte is there */
                m[w->corrupt_byte] ^= 0x5Au;
                w->corrupt_byte = -1;
            }
        }
        rw_broadcast(w, m, n);
    }
    rw_window(w, rw_to_gateway, w);
    (void)tp_reflash_tx_end_window(&w->gw.tx);
}

/* ---- resend: every packet some robot lacks, again --------------------------- */
static int rw_has(const tp_rw_robot *b, uint32_t j)
{
    return (b->have[j >> 3] >> (j & 7u)) & 1u;
}

static void rw_resend_finish(tp_rw *w, tp_rw_robot *b)
{
    tp_stage st;
    b->resend_done = 1;
    b->rx.version = w->img_version;
    b->rx.state = TP_RF_STATE_REFUSED;
    if (tp_stage_begin(&st, &b->map, &b->ops, w->img_size) < 0 ||
        tp_stage_write(&st, w->img, w->img_size) < 0 || tp_stage_finish(&st) < 0)
        return;
    b->rx.state = TP_RF_STATE_VERIFIED;
    b->rx.page = b->rx.pages = (uint16_t)(w->packets / TP_RF_K);
}

static void rw_round_resend(tp_rw *w)
{
    uint32_t j, per_page = TP_RF_K;
    int32_t i;
    for (j = 0; j < w->packets; j++) {
        int want = 0;
        for (i = 0; i < w->cfg.robots && !want; i++)
            want = rw_live(&w->bots[i]) && !rw_has(&w->bots[i], j);
        if (!want)
            continue;
        w->t.radio_packets++;
        w->t.gateway_packets++;
        w->t.data_packets++;
        for (i = 0; i < w->cfg.robots; i++) {
            tp_rw_robot *b = &w->bots[i];
            if (rw_live(b) && !rw_has(b, j) && rw_heard(w, b)) {
                b->have[j >> 3] |= (uint8_t)(1u << (j & 7u));
                b->missing--;
            }
        }
    }
    (void)per_page;
    for (i = 0; i < w->cfg.robots; i++) {
        tp_rw_robot *b = &w->bots[i];
        if (rw_live(b) && b->missing == 0 && !b->resend_done)
            rw_resend_finish(w, b);
    }
}

static int rw_resend_over(const tp_rw *w)
{
    int32_t i;
    for (i = 0; i < w->cfg.robots; i++)
        if (rw_live(&w->bots[i]) && w->bots[i].missing > 0)
            return 0;
    return 1;
}

int tp_rw_round(tp_rw *w)
{
    int over;
    if (w == NULL || w->done)
        return 0;
    rw_faults(w);
    if (w->cfg.scheme == TP_RW_RESEND)
        rw_round_resend(w);
    else
        rw_round_rlnc(w);
    w->round++;
    over = w->cfg.scheme == TP_RW_RESEND ? rw_resend_over(w) : w->gw.tx.status != TP_RF_TX_RUNNING;
    if (over && !rw_pending(w))
        w->done = w->cfg.scheme == TP_RW_RESEND || w->gw.tx.status == TP_RF_TX_DONE ? 1
                  : w->gw.tx.status == TP_RF_TX_INCOMPLETE                          ? 4
                                                                                    : 2;
    else if (w->round >= w->cfg.max_rounds)
        w->done = 3;
    return w->done == 0;
}

/* ---- what the robots hold ------------------------------------------------- */
static int rw_staged_ok(tp_rw *w, tp_rw_robot *b)
{
    uint8_t buf[64], seal[4];
    tp_bootmap loader = b->map;
    tp_keystore ks;
    uint32_t off;
    for (off = 0; off < w->img_size; off += sizeof buf) {
        const uint32_t n =
            w->img_size - off < sizeof buf ? w->img_size - off : (uint32_t)sizeof buf;
        rw_read(b, b->map.stage_base + off, buf, n);
        if (memcmp(buf, w->img + off, n) != 0)
            return 0;
    }
    rw_read(b, b->map.stage_base + b->map.slot_size - 8u, seal, 4);
    if (((uint32_t)seal[0] | (uint32_t)seal[1] << 8 | (uint32_t)seal[2] << 16 |
         (uint32_t)seal[3] << 24) != TP_SEAL_STAGED)
        return 0;
    /* as its loader checks it before installing it: the signature under
     * the keys it trusts */
    memset(&ks, 0, sizeof ks);
    ks.own = ks.current = b->keys;
    loader.api = tp_bootapi_own();
    loader.keys = &ks;
    return tp_image_check(&loader, &b->ops, b->map.stage_base, NULL) == TP_IMAGE_OK;
}

int tp_rw_robot_info(tp_rw *w, int32_t i, tp_rw_info *out)
{
    tp_rw_robot *b;
    if (w == NULL || out == NULL || i < 0 || i >= w->cfg.robots)
        return -1;
    b = &w->bots[i];
    memset(out, 0, sizeof *out);
    out->state = !b->present ? -1 : b->dead ? -2 : b->rx.state;
    out->page = b->rx.page;
    out->pages = b->rx.pages;
    out->rank = (int32_t)tp_reflash_rx_rank(&b->rx);
    out->version = b->rx.version;
    out->staged_ok = rw_staged_ok(w, b);
    out->confirmed = w->cfg.scheme == TP_RW_RLNC && ((w->gw.confirmed[i / 8] >> (i % 8)) & 1u);
    out->count = b->rx.count;
    return 0;
}

double tp_rw_states(const tp_rw *w, int32_t counts[6])
{
    double sum = 0.0;
    int32_t i, live = 0;
    memset(counts, 0, 6 * sizeof counts[0]);
    for (i = 0; i < w->cfg.robots; i++) {
        const tp_rw_robot *b = &w->bots[i];
        if (!b->present) {
            counts[4]++;
            continue;
        }
        if (b->dead) {
            counts[5]++;
            continue;
        }
        counts[b->rx.state & 3u]++;
        live++;
        if (w->cfg.scheme == TP_RW_RESEND)
            sum += w->packets ? 1.0 - (double)b->missing / w->packets : 1.0;
        else if (b->rx.state == TP_RF_STATE_VERIFIED || b->rx.state == TP_RF_STATE_REFUSED)
            sum += 1.0;
        else if (b->rx.state == TP_RF_STATE_RECEIVING && b->rx.pages > 0)
            sum += (b->rx.page + (double)tp_reflash_rx_rank(&b->rx) / b->rx.k) / b->rx.pages;
    }
    return live ? sum / live : 0.0;
}

size_t tp_rw_sizeof(void)
{
    return sizeof(tp_rw);
}

int tp_rw_totals_of(const tp_rw *w, tp_rw_totals *out, int32_t *rounds, int32_t *done,
                    int32_t *image_no)
{
    if (w == NULL || out == NULL || rounds == NULL || done == NULL || image_no == NULL)
        return -1;
    *out = w->t;
    out->confirmed = 0;
    if (w->cfg.scheme == TP_RW_RLNC) {
        out->confirmed = w->gw.tx.n_confirmed;
    } else {
        int32_t i;
        for (i = 0; i < w->cfg.robots; i++)
            out->confirmed += rw_live(&w->bots[i]) && w->bots[i].rx.state == TP_RF_STATE_VERIFIED;
    }
    out->roll_calls = w->gw.tx.roll_calls;
    out->confirms = w->gw.tx.confirms;
    *rounds = w->round;
    *done = w->done;
    *image_no = w->image_no;
    return 0;
}
