/* tether.c - the tether's codec (tether.h, protocol/tether.json). */
#include "tripatrol/tether.h"

#include <string.h>

#include "tripatrol/frame.h"

/* ---- writing ---------------------------------------------------------------- */
typedef struct tt_w {
    uint8_t *p;
    size_t n, cap;
    int bad;
} tt_w;

static void tt_put(tt_w *w, uint32_t v, unsigned bytes)
{
    while (bytes-- > 0) {
        if (w->n >= w->cap) {
            w->bad = 1;
            return;
        }
        w->p[w->n++] = (uint8_t)(v >> (8u * bytes));
    }
}

static void tt_bytes(tt_w *w, const uint8_t *d, size_t len)
{
    if (w->cap - w->n < len) {
        w->bad = 1;
        return;
    }
    memcpy(w->p + w->n, d, len);
    w->n += len;
}

/* ---- reading ---------------------------------------------------------------- */
typedef struct tt_r {
    const uint8_t *p;
    size_t n, len;
    int bad; /* 0, or the first tp_tether_err met */
} tt_r;

static void tt_fail(tt_r *r, int err)
{
    if (r->bad == 0)
        r->bad = err;
}

static uint32_t tt_get(tt_r *r, unsigned bytes)
{
    uint32_t v = 0;
    while (bytes-- > 0) {
        if (r->n >= r->len) {
            tt_fail(r, TP_TETHER_ELENGTH);
            return 0;
        }
        v = (v << 8) | r->p[r->n++];
    }
    return v;
}

/* u8 in [lo, hi] */
static uint8_t tt_get8(tt_r *r, unsigned lo, unsigned hi)
{
    uint8_t v = (uint8_t)tt_get(r, 1);
    if (v < lo || v > hi)
        tt_fail(r, TP_TETHER_ERANGE);
    return v;
}

static void tt_take(tt_r *r, uint8_t *d, size_t len)
{
    if (r->len - r->n < len) {
        tt_fail(r, TP_TETHER_ELENGTH);
        return;
    }
    memcpy(d, r->p + r->n, len);
    r->n += len;
}

/* ---- messages ----------------------------------------------------------------- */
size_t tp_tether_encode(const tp_tether_msg *m, uint8_t *rec, size_t cap)
{
    tt_w w;
    unsigned k;
    w.p = rec;
    w.n = 0;
    w.cap = cap;
    w.bad = 0;
    tt_put(&w, m->type, 1);
    switch (m->type) {
    case TP_TETHER_SETUP: {
        const tp_tether_setup *s = &m->u.setup;
        if (s->id == TP_ROBOT_NONE || s->role > 1)
            return 0;
        tt_put(&w, s->id, 2);
        tt_put(&w, s->role, 1);
        tt_put(&w, s->policy, 1);
        tt_put(&w, s->nbr_timeout, 1);
        tt_put(&w, s->announce_period, 1);
        tt_put(&w, s->publish_repeat, 1);
        tt_put(&w, s->reply_timeout, 1);
        tt_put(&w, s->max_retries, 1);
        tt_put(&w, s->cache_ttl, 1);
        tt_put(&w, s->cache_hold, 1);
        tt_put(&w, s->backoff, 1);
        tt_put(&w, s->locate_wait, 1);
        tt_put(&w, s->first_round, 2);
        tt_put(&w, (uint32_t)(s->seed >> 32), 4);
        tt_put(&w, (uint32_t)s->seed, 4);
        tt_put(&w, s->round_ms, 2);
        break;
    }
    case TP_TETHER_SIDE:
        if (m->u.side.nbr == TP_ROBOT_NONE)
            return 0;
        tt_put(&w, m->u.side.nbr, 2);
        break;
    case TP_TETHER_OWNED:
        tt_put(&w, m->u.owned.tri, 4);
        tt_put(&w, m->u.owned.a, 2);
        tt_put(&w, m->u.owned.b, 2);
        tt_put(&w, m->u.owned.c, 2);
        break;
    case TP_TETHER_PLACE:
        tt_put(&w, m->u.place.tri, 4);
        tt_put(&w, m->u.place.owner, 2);
        tt_put(&w, m->u.place.a, 2);
        tt_put(&w, m->u.place.b, 2);
        tt_put(&w, m->u.place.c, 2);
        break;
    case TP_TETHER_RX:
        if (m->u.rx.chan > TP_CHAN_RADIO || m->u.rx.len > TP_TETHER_RX_DATA_MAX)
            return 0;
        tt_put(&w, m->u.rx.chan, 1);
        tt_put(&w, m->u.rx.bearing, 1);
        tt_bytes(&w, m->u.rx.data, m->u.rx.len);
        break;
    case TP_TETHER_ROUND:
        if (m->u.round.moved > TP_MOVED_GAVE_UP)
            return 0;
        tt_put(&w, m->u.round.moved, 1);
        break;
    case TP_TETHER_QUERY:
        break;
    case TP_TETHER_PACKET:
        tt_bytes(&w, m->u.packet.data, TP_TETHER_PACKET_DATA_LEN);
        break;
    case TP_TETHER_HEARD:
        tt_put(&w, m->u.heard.id, 2);
        tt_put(&w, m->u.heard.bearing, 1);
        tt_put(&w, m->u.heard.flags, 1);
        tt_put(&w, m->u.heard.range_mm, 2);
        tt_put(&w, (uint16_t)m->u.heard.heading_mrad, 2);
        break;
    case TP_TETHER_DRIVE:
        tt_put(&w, (uint16_t)m->u.drive.theta_mrad, 2);
        tt_put(&w, m->u.drive.odometer_mm, 4);
        tt_put(&w, m->u.drive.bumps, 1);
        break;
    case TP_TETHER_NAV: {
        const tp_tether_nav *c = &m->u.nav;
        if (c->cruise_mms < 1)
            return 0;
        tt_put(&w, (uint16_t)c->cruise_mms, 2);
        tt_put(&w, (uint16_t)c->back_mms, 2);
        tt_put(&w, c->back_mm, 2);
        tt_put(&w, c->turn_gain, 2);
        tt_put(&w, c->rv_max, 2);
        tt_put(&w, c->arrive_gap, 2);
        tt_put(&w, c->max_rounds, 1);
        tt_put(&w, c->lost_rounds, 1);
        tt_put(&w, c->max_bumps, 1);
        tt_put(&w, c->reaim_deg, 1);
        break;
    }
    case TP_TETHER_WHEELS:
        tt_put(&w, (uint16_t)m->u.wheels.tv, 2);
        tt_put(&w, (uint16_t)m->u.wheels.rv, 2);
        tt_put(&w, m->u.wheels.state, 1);
        break;
    case TP_TETHER_BOOT: {
        const tp_tether_boot *b = &m->u.boot;
        tt_put(&w, b->version, 1);
        tt_put(&w, b->hash, 4);
        tt_put(&w, b->node_size, 2);
        tt_put(&w, b->inbox_max, 1);
        tt_put(&w, b->rxq_len, 1);
        tt_put(&w, b->nbr_max, 1);
        tt_put(&w, b->tri_max, 1);
        tt_put(&w, b->owned_max, 1);
        tt_put(&w, b->radio_tx_max, 1);
        tt_put(&w, b->tick_hz, 4);
        break;
    }
    case TP_TETHER_ACK:
        tt_put(&w, m->u.ack.code, 1);
        tt_put(&w, (uint8_t)m->u.ack.rc, 1);
        break;
    case TP_TETHER_SENT: {
        const tp_tether_sent *s = &m->u.sent;
        const tp_outbox *o = &s->out;
        if (o->ir_len > TP_IR_PAYLOAD_MAX || o->n_radio > TP_RADIO_TX_MAX || o->has_move > 1)
            return 0;
        tt_put(&w, s->now, 2);
        tt_put(&w, s->ticks, 4);
        tt_put(&w, s->rx_dropped, 1);
        tt_put(&w, o->ir_len, 1);
        tt_bytes(&w, o->ir, o->ir_len);
        tt_put(&w, o->n_radio, 1);
        for (k = 0; k < o->n_radio; k++) {
            if (o->radio_len[k] < 1 || o->radio_len[k] > TP_RADIO_PAYLOAD_MAX)
                return 0;
            tt_put(&w, o->radio_len[k], 1);
            tt_bytes(&w, o->radio[k], o->radio_len[k]);
        }
        tt_put(&w, o->has_move, 1);
        if (o->has_move) {
            tt_put(&w, o->move.from, 4);
            tt_put(&w, o->move.to, 4);
            tt_put(&w, o->move.side_a, 2);
            tt_put(&w, o->move.side_b, 2);
            tt_put(&w, o->move.apex, 2);
            tt_put(&w, o->move.owner, 2);
        }
        break;
    }
    case TP_TETHER_STATS: {
        const tp_tether_stats *s = &m->u.stats;
        tt_put(&w, s->rounds, 4);
        tt_put(&w, s->ticks_max, 4);
        tt_put(&w, s->ticks_total, 4);
        tt_put(&w, s->stack_used, 4);
        tt_put(&w, s->stack_size, 4);
        tt_put(&w, s->rx_dropped, 4);
        tt_put(&w, s->ir_unsent, 4);
        tt_put(&w, s->radio_unsent, 4);
        tt_put(&w, s->log_frames, 4);
        tt_put(&w, s->bad_frames, 4);
        tt_put(&w, s->foreign, 4);
        break;
    }
    default:
        return 0;
    }
    return w.bad || w.n > TP_FRAME_MAX_RECORD ? 0 : w.n;
}

/* a 16-bit field as the signed value it carries (two's complement) */
static int16_t tt_i16(uint32_t v)
{
    return (int16_t)(v < 0x8000u ? (int32_t)v : (int32_t)v - 0x10000);
}

int tp_tether_decode(const uint8_t *rec, size_t len, tp_tether_msg *m)
{
    tt_r r;
    unsigned k;
    r.p = rec;
    r.n = 0;
    r.len = len;
    r.bad = 0;
    memset(m, 0, sizeof *m);
    m->type = (uint8_t)tt_get(&r, 1);
    if (r.bad)
        return r.bad;
    switch (m->type) {
    case TP_TETHER_SETUP: {
        tp_tether_setup *s = &m->u.setup;
        uint32_t hi;
        s->id = (uint16_t)tt_get(&r, 2);
        if (s->id == TP_ROBOT_NONE)
            tt_fail(&r, TP_TETHER_ERANGE);
        s->role = tt_get8(&r, 0, 1);
        s->policy = (uint8_t)tt_get(&r, 1);
        s->nbr_timeout = (uint8_t)tt_get(&r, 1);
        s->announce_period = (uint8_t)tt_get(&r, 1);
        s->publish_repeat = (uint8_t)tt_get(&r, 1);
        s->reply_timeout = (uint8_t)tt_get(&r, 1);
        s->max_retries = (uint8_t)tt_get(&r, 1);
        s->cache_ttl = (uint8_t)tt_get(&r, 1);
        s->cache_hold = (uint8_t)tt_get(&r, 1);
        s->backoff = (uint8_t)tt_get(&r, 1);
        s->locate_wait = (uint8_t)tt_get(&r, 1);
        s->first_round = (uint16_t)tt_get(&r, 2);
        hi = tt_get(&r, 4);
        s->seed = ((uint64_t)hi << 32) | tt_get(&r, 4);
        s->round_ms = (uint16_t)tt_get(&r, 2);
        break;
    }
    case TP_TETHER_SIDE:
        m->u.side.nbr = (uint16_t)tt_get(&r, 2);
        if (m->u.side.nbr == TP_ROBOT_NONE)
            tt_fail(&r, TP_TETHER_ERANGE);
        break;
    case TP_TETHER_OWNED:
        m->u.owned.tri = tt_get(&r, 4);
        m->u.owned.a = (uint16_t)tt_get(&r, 2);
        m->u.owned.b = (uint16_t)tt_get(&r, 2);
        m->u.owned.c = (uint16_t)tt_get(&r, 2);
        break;
    case TP_TETHER_PLACE:
        m->u.place.tri = tt_get(&r, 4);
        m->u.place.owner = (uint16_t)tt_get(&r, 2);
        m->u.place.a = (uint16_t)tt_get(&r, 2);
        m->u.place.b = (uint16_t)tt_get(&r, 2);
        m->u.place.c = (uint16_t)tt_get(&r, 2);
        break;
    case TP_TETHER_RX:
        m->u.rx.chan = tt_get8(&r, 0, 1);
        m->u.rx.bearing = (uint8_t)tt_get(&r, 1);
        if (!r.bad && len - r.n <= TP_TETHER_RX_DATA_MAX) {
            m->u.rx.len = (uint8_t)(len - r.n);
            tt_take(&r, m->u.rx.data, m->u.rx.len);
        } else {
            tt_fail(&r, TP_TETHER_ELENGTH);
        }
        break;
    case TP_TETHER_ROUND:
        m->u.round.moved = tt_get8(&r, 0, TP_MOVED_GAVE_UP);
        break;
    case TP_TETHER_QUERY:
        break;
    case TP_TETHER_PACKET:
        tt_take(&r, m->u.packet.data, TP_TETHER_PACKET_DATA_LEN);
        break;
    case TP_TETHER_HEARD:
        m->u.heard.id = (uint16_t)tt_get(&r, 2);
        m->u.heard.bearing = (uint8_t)tt_get(&r, 1);
        m->u.heard.flags = (uint8_t)tt_get(&r, 1);
        m->u.heard.range_mm = (uint16_t)tt_get(&r, 2);
        m->u.heard.heading_mrad = tt_i16(tt_get(&r, 2));
        break;
    case TP_TETHER_DRIVE:
        m->u.drive.theta_mrad = tt_i16(tt_get(&r, 2));
        m->u.drive.odometer_mm = tt_get(&r, 4);
        m->u.drive.bumps = (uint8_t)tt_get(&r, 1);
        break;
    case TP_TETHER_NAV: {
        tp_tether_nav *c = &m->u.nav;
        c->cruise_mms = tt_i16(tt_get(&r, 2));
        if (c->cruise_mms < 1)
            tt_fail(&r, TP_TETHER_ERANGE);
        c->back_mms = tt_i16(tt_get(&r, 2));
        c->back_mm = (uint16_t)tt_get(&r, 2);
        c->turn_gain = (uint16_t)tt_get(&r, 2);
        c->rv_max = (uint16_t)tt_get(&r, 2);
        c->arrive_gap = (uint16_t)tt_get(&r, 2);
        c->max_rounds = (uint8_t)tt_get(&r, 1);
        c->lost_rounds = (uint8_t)tt_get(&r, 1);
        c->max_bumps = (uint8_t)tt_get(&r, 1);
        c->reaim_deg = (uint8_t)tt_get(&r, 1);
        break;
    }
    case TP_TETHER_WHEELS:
        m->u.wheels.tv = tt_i16(tt_get(&r, 2));
        m->u.wheels.rv = tt_i16(tt_get(&r, 2));
        m->u.wheels.state = (uint8_t)tt_get(&r, 1);
        break;
    case TP_TETHER_BOOT: {
        tp_tether_boot *b = &m->u.boot;
        b->version = (uint8_t)tt_get(&r, 1);
        b->hash = tt_get(&r, 4);
        b->node_size = (uint16_t)tt_get(&r, 2);
        b->inbox_max = (uint8_t)tt_get(&r, 1);
        b->rxq_len = (uint8_t)tt_get(&r, 1);
        b->nbr_max = (uint8_t)tt_get(&r, 1);
        b->tri_max = (uint8_t)tt_get(&r, 1);
        b->owned_max = (uint8_t)tt_get(&r, 1);
        b->radio_tx_max = (uint8_t)tt_get(&r, 1);
        b->tick_hz = tt_get(&r, 4);
        break;
    }
    case TP_TETHER_ACK:
        m->u.ack.code = (uint8_t)tt_get(&r, 1);
        {
            const uint8_t rc = (uint8_t)tt_get(&r, 1);
            m->u.ack.rc = (int8_t)(rc < 0x80u ? (int)rc : (int)rc - 0x100);
        }
        break;
    case TP_TETHER_SENT: {
        tp_tether_sent *s = &m->u.sent;
        tp_outbox *o = &s->out;
        s->now = (uint16_t)tt_get(&r, 2);
        s->ticks = tt_get(&r, 4);
        s->rx_dropped = (uint8_t)tt_get(&r, 1);
        o->ir_len = tt_get8(&r, 0, TP_IR_PAYLOAD_MAX);
        if (!r.bad)
            tt_take(&r, o->ir, o->ir_len);
        o->n_radio = tt_get8(&r, 0, TP_RADIO_TX_MAX);
        for (k = 0; !r.bad && k < o->n_radio; k++) {
            o->radio_len[k] = tt_get8(&r, 1, TP_RADIO_PAYLOAD_MAX);
            if (!r.bad)
                tt_take(&r, o->radio[k], o->radio_len[k]);
        }
        o->has_move = tt_get8(&r, 0, 1);
        if (o->has_move) {
            o->move.from = tt_get(&r, 4);
            o->move.to = tt_get(&r, 4);
            o->move.side_a = (uint16_t)tt_get(&r, 2);
            o->move.side_b = (uint16_t)tt_get(&r, 2);
            o->move.apex = (uint16_t)tt_get(&r, 2);
            o->move.owner = (uint16_t)tt_get(&r, 2);
        }
        break;
    }
    case TP_TETHER_STATS: {
        tp_tether_stats *s = &m->u.stats;
        s->rounds = tt_get(&r, 4);
        s->ticks_max = tt_get(&r, 4);
        s->ticks_total = tt_get(&r, 4);
        s->stack_used = tt_get(&r, 4);
        s->stack_size = tt_get(&r, 4);
        s->rx_dropped = tt_get(&r, 4);
        s->ir_unsent = tt_get(&r, 4);
        s->radio_unsent = tt_get(&r, 4);
        s->log_frames = tt_get(&r, 4);
        s->bad_frames = tt_get(&r, 4);
        s->foreign = tt_get(&r, 4);
        break;
    }
    default:
        return TP_TETHER_EUNKNOWN;
    }
    if (r.bad == 0 && r.n != len)
        tt_fail(&r, TP_TETHER_ELENGTH);
    return r.bad;
}

const char *tp_tether_strerror(int rc)
{
    switch (rc) {
    case TP_TETHER_OK:
        return "ok";
    case TP_TETHER_EUNKNOWN:
        return "unknown message type";
    case TP_TETHER_ELENGTH:
        return "wrong length for its type";
    case TP_TETHER_ERANGE:
        return "a value out of its range";
    default:
        return 0;
    }
}

size_t tp_tether_frame(const tp_tether_msg *m, uint8_t *out, size_t cap)
{
    uint8_t rec[TP_FRAME_MAX_RECORD];
    const size_t n = tp_tether_encode(m, rec, sizeof rec);
    return n == 0 ? 0 : tp_frame_encode(rec, n, out, cap);
}

/* ---- host side ------------------------------------------------------------------ */
size_t tp_tether_frame_round(const tp_inbox *in, uint8_t *out, size_t cap)
{
    uint8_t rec[3 + TP_TETHER_RX_DATA_MAX];
    size_t n = 0, k;
    unsigned i, count = in != NULL ? in->n : 0;
    for (i = 0; i < count; i++) {
        const tp_rx *x = &in->rx[i];
        if (x->len > TP_TETHER_RX_DATA_MAX || x->chan > TP_CHAN_RADIO)
            return 0;
        rec[0] = TP_TETHER_RX;
        rec[1] = x->chan;
        rec[2] = x->bearing;
        memcpy(rec + 3, x->data, x->len);
        k = tp_frame_encode(rec, 3u + x->len, out + n, cap - n);
        if (k == 0)
            return 0;
        n += k;
    }
    rec[0] = TP_TETHER_ROUND;
    rec[1] = (uint8_t)(in == NULL                     ? TP_MOVED_NONE
                       : in->moved > TP_MOVED_GAVE_UP ? TP_MOVED_THERE
                                                      : in->moved);
    k = tp_frame_encode(rec, 2, out + n, cap - n);
    return k == 0 ? 0 : n + k;
}

int tp_tether_outbox_equal(const tp_outbox *a, const tp_outbox *b)
{
    unsigned k;
    if (a->ir_len != b->ir_len || a->n_radio != b->n_radio || a->has_move != b->has_move)
        return 0;
    if (a->ir_len > TP_IR_PAYLOAD_MAX || a->n_radio > TP_RADIO_TX_MAX)
        return 0;
    if (memcmp(a->ir, b->ir, a->ir_len) != 0)
        return 0;
    for (k = 0; k < a->n_radio; k++)
        if (a->radio_len[k] != b->radio_len[k] || a->radio_len[k] > TP_RADIO_PAYLOAD_MAX ||
            memcmp(a->radio[k], b->radio[k], a->radio_len[k]) != 0)
            return 0;
    if (a->has_move && (a->move.from != b->move.from || a->move.to != b->move.to ||
                        a->move.side_a != b->move.side_a || a->move.side_b != b->move.side_b ||
                        a->move.apex != b->move.apex || a->move.owner != b->move.owner))
        return 0;
    return 1;
}

void tp_tether_outbox_copy(tp_outbox *dst, const tp_outbox *src)
{
    unsigned k;
    dst->ir_len = src->ir_len;
    dst->n_radio = src->n_radio;
    dst->has_move = src->has_move;
    memcpy(dst->ir, src->ir, sizeof dst->ir);
    for (k = 0; k < TP_RADIO_TX_MAX; k++) {
        dst->radio_len[k] = src->radio_len[k];
        if (k < src->n_radio)
            memcpy(dst->radio[k], src->radio[k], src->radio_len[k]);
    }
    dst->move = src->move;
}
