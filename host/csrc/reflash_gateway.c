/* reflash_gateway.c - the host's gateway of a swarm re-flash
 * (reflash_gateway.h). */
#include <string.h>

#include "reflash_gateway.h"

#include "tripatrol/bootle.h"

static int rw_gw_read(void *ctx, uint32_t off, uint8_t *dst, uint32_t n)
{
    const tp_rw_gw *g = ctx;
    if (off > g->size || n > g->size - off)
        return -1;
    memcpy(dst, g->img + off, n);
    return 0;
}

size_t tp_rw_gw_sizeof(void)
{
    return sizeof(tp_rw_gw);
}

int tp_rw_gw_setup(tp_rw_gw *g, const tp_rw_gw_cfg *c)
{
    tp_reflash_tx_cfg tc;
    if (g == NULL || c == NULL || c->img == NULL || c->ids > 65536u)
        return -1;
    g->img = c->img;
    g->size = c->size;
    memset(&tc, 0, sizeof tc);
    tc.read = rw_gw_read;
    tc.read_ctx = g;
    tc.size = c->size;
    tc.version = c->version;
    tc.kind = c->kind;
    tc.announce_sig = c->sig;
    tc.api = tp_bootapi_own();
    tc.session = c->session;
    tc.window = c->window;
    tc.swarm = c->swarm;
    tc.loss_hint = c->loss_permille > 950 ? 950 : c->loss_permille;
    tc.confirmed = g->confirmed;
    /* an id beyond those in use is refused (a report of a robot that is not there) */
    tc.confirmed_len = c->ids == 0 ? (uint32_t)sizeof g->confirmed : (c->ids + 7u) / 8u;
    return tp_reflash_tx_init(&g->tx, &tc);
}

int tp_rw_gw_init(tp_rw_gw *g, const uint8_t *img, uint32_t size, uint32_t version, uint8_t kind,
                  const uint8_t *sig, uint8_t session, uint16_t swarm, uint16_t loss_permille)
{
    tp_rw_gw_cfg c;
    memset(&c, 0, sizeof c);
    c.img = img;
    c.size = size;
    c.version = version;
    c.kind = kind;
    c.sig = sig;
    c.session = session;
    c.swarm = swarm;
    c.loss_permille = loss_permille;
    return tp_rw_gw_setup(g, &c);
}

size_t tp_rw_gw_next(tp_rw_gw *g, uint8_t *out, size_t cap)
{
    return g != NULL ? tp_reflash_tx_next(&g->tx, out, cap) : 0;
}

void tp_rw_gw_report(tp_rw_gw *g, const uint8_t *msg, size_t len)
{
    if (g != NULL)
        tp_reflash_tx_report(&g->tx, msg, len);
}

int tp_rw_gw_end_window(tp_rw_gw *g)
{
    return g != NULL ? tp_reflash_tx_end_window(&g->tx) : TP_RF_TX_GAVE_UP;
}

/* the statement: the chain's head (page 0's hash) in the ANNOUNCE's fields */
typedef struct rw_buf_img {
    const uint8_t *img;
    uint32_t size;
} rw_buf_img;

static int rw_buf_read(void *ctx, uint32_t off, uint8_t *dst, uint32_t n)
{
    const rw_buf_img *b = ctx;
    if (off > b->size || n > b->size - off)
        return -1;
    memcpy(dst, b->img + off, n);
    return 0;
}

int tp_rw_statement(const uint8_t *img, uint32_t size, uint32_t version, uint8_t kind,
                    uint32_t map_code, uint8_t out[TP_RF_STATEMENT_SIZE])
{
    uint8_t hash[TP_RF_PAGES_MAX][TP_RF_HASH_LEN], page[TP_RF_PAGE_BYTES], head[TP_RF_ANNOUNCE_LEN];
    rw_buf_img b;
    if (img == NULL || out == NULL)
        return -1;
    b.img = img;
    b.size = size;
    if (tp_reflash_chain(tp_bootapi_own(), rw_buf_read, &b, size, hash, page) < 0)
        return -1;
    memset(head, 0, sizeof head);
    head[0] = TP_RF_MSG_ANNOUNCE;
    tp_put_le32(head + TP_RF_ANNOUNCE_OFF_VERSION, version);
    tp_put_le32(head + TP_RF_ANNOUNCE_OFF_SIZE, size);
    head[TP_RF_ANNOUNCE_OFF_K] = TP_RF_K;
    head[TP_RF_ANNOUNCE_OFF_PAYLOAD] = TP_RF_PAYLOAD;
    head[TP_RF_ANNOUNCE_OFF_KIND] = kind;
    memcpy(head + TP_RF_ANNOUNCE_OFF_HASH0, hash[0], TP_RF_HASH_LEN);
    tp_reflash_statement(out, map_code, head);
    return 0;
}

const uint8_t *tp_rw_gw_confirmed(const tp_rw_gw *g, uint32_t *len, uint32_t *count)
{
    if (g == NULL || len == NULL || count == NULL)
        return NULL;
    *len = sizeof g->confirmed;
    *count = g->tx.n_confirmed;
    return g->confirmed;
}
