/* logrec.c - log records, host commands and the logger (see
 * tripatrol/logrec.h and protocol/records.json). */
#include <string.h>

#include "tripatrol/logrec.h"

#include "tripatrol/bytes.h"
#include "tripatrol/node.h"
#include "tripatrol/snapshot.h"

typedef char logrec_round_fits
    [(TP_LOG_ROUND_LEN(TP_LOG_ROUND_NBR_MAX, TP_LOG_ROUND_OWNED_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char logrec_drops_fit[(TP_LOG_DROPS_LEN(TP_LOG_DROPS_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char logrec_text_fits[(TP_LOG_TEXT_LEN(TP_LOG_TEXT_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char logrec_input_fits[(TP_LOG_INPUT_LEN(TP_LOG_INPUT_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char
    logrec_output_fits[(TP_LOG_OUTPUT_LEN(TP_LOG_OUTPUT_RADIO_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char logrec_snap_fits[(TP_LOG_SNAP_LEN(TP_LOG_SNAP_DATA_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char logrec_radio_digest_fits[(TP_RADIO_TX_MAX <= TP_LOG_OUTPUT_RADIO_MAX) ? 1 : -1];
/* a round's inbox, at 2 + len bytes a message, fits its INPUT parts */
typedef char logrec_snap_parts_fit
    [((TP_SNAP_MAX + TP_LOG_SNAP_DATA_MAX - 1) / TP_LOG_SNAP_DATA_MAX <= 255) ? 1 : -1];
typedef char logrec_reasons_fit[(TP_DROP_COUNT - 1 <= TP_LOG_DROPS_MAX) ? 1 : -1];

/* ---- rules (the "range"s and bit widths of records.json) ---------------- */

int tp_log_round_ok(const tp_log_round *o)
{
    unsigned i;
    if (o->role > 1 || o->pstate > 7 || o->trunc_nbr > 1 || o->trunc_owned > 1 ||
        o->reserved != 0 || o->cur > 0xFFFFFFu || o->n_nbr > TP_LOG_ROUND_NBR_MAX ||
        o->n_owned > TP_LOG_ROUND_OWNED_MAX)
        return 0;
    for (i = 0; i < o->n_owned; i++) {
        const tp_log_owned *t = &o->owned[i];
        if (t->tri > 0xFFFFFFu || t->valid > 1 || t->never > 1 || t->edge_never > 7 ||
            t->reserved != 0)
            return 0;
    }
    return 1;
}

size_t tp_log_len(const tp_log_rec *r)
{
    if (r->robot == TP_ROBOT_NONE)
        return 0;
    switch (r->type) {
    case TP_LOG_HELLO:
        return TP_LOG_HELLO_LEN;
    case TP_LOG_EVENT:
        if (r->u.event.tri > 0xFFFFFFu || r->u.event.tri2 > 0xFFFFFFu)
            return 0;
        return TP_LOG_EVENT_LEN;
    case TP_LOG_ROUND:
        if (!tp_log_round_ok(&r->u.round))
            return 0;
        return TP_LOG_ROUND_LEN((size_t)r->u.round.n_nbr, (size_t)r->u.round.n_owned);
    case TP_LOG_DROPS:
        if (r->u.drops.n > TP_LOG_DROPS_MAX)
            return 0;
        return TP_LOG_DROPS_LEN((size_t)r->u.drops.n);
    case TP_LOG_TEXT:
        if (r->u.text.text_len > TP_LOG_TEXT_MAX)
            return 0;
        return TP_LOG_TEXT_LEN((size_t)r->u.text.text_len);
    case TP_LOG_ACK:
        return TP_LOG_ACK_LEN;
    case TP_LOG_INPUT: {
        const tp_log_input *in = &r->u.input;
        if (in->moved > 1 || in->more > 1 || in->part > 7 || in->astray > 2 || in->reserved != 0 ||
            in->msgs_len > TP_LOG_INPUT_MAX)
            return 0;
        return TP_LOG_INPUT_LEN((size_t)in->msgs_len);
    }
    case TP_LOG_OUTPUT: {
        const tp_log_output *o = &r->u.output;
        if (o->has_move > 1 || o->reserved != 0 || o->n_radio > TP_LOG_OUTPUT_RADIO_MAX ||
            o->move_to > 0xFFFFFFu)
            return 0;
        return TP_LOG_OUTPUT_LEN((size_t)o->n_radio);
    }
    case TP_LOG_SNAP:
        if (r->u.snap.parts < 1 || r->u.snap.data_len > TP_LOG_SNAP_DATA_MAX)
            return 0;
        return TP_LOG_SNAP_LEN((size_t)r->u.snap.data_len);
    default:
        return 0;
    }
}

size_t tp_log_encode(const tp_log_rec *r, uint8_t *buf, size_t cap)
{
    const size_t len = tp_log_len(r);
    uint8_t *p = buf;
    unsigned i, k;

    if (len == 0 || len > cap || buf == 0)
        return 0;
    p = tp_put8(p, r->type);
    p = tp_put16(p, r->robot);
    p = tp_put16(p, r->round);
    p = tp_put8(p, r->seq);
    switch (r->type) {
    case TP_LOG_HELLO: {
        const tp_log_hello *h = &r->u.hello;
        p = tp_put8(p, h->version);
        p = tp_put32(p, h->hash);
        p = tp_put8(p, h->role);
        p = tp_put8(p, h->nbr_max);
        p = tp_put8(p, h->tri_max);
        p = tp_put8(p, h->owned_max);
        p = tp_put16(p, h->round_ms);
        p = tp_put32(p, h->image_len);
        p = tp_put32(p, h->image_crc);
        break;
    }
    case TP_LOG_EVENT: {
        const tp_log_event *e = &r->u.event;
        p = tp_put8(p, e->kind);
        p = tp_put8(p, e->arg);
        p = tp_put16(p, e->subject);
        p = tp_put24(p, e->tri);
        p = tp_put24(p, e->tri2);
        break;
    }
    case TP_LOG_ROUND: {
        const tp_log_round *o = &r->u.round;
        p = tp_put8(p, (uint8_t)((o->role << 7) | (o->pstate << 4) | (o->trunc_nbr << 3) |
                                 (o->trunc_owned << 2) | o->reserved));
        p = tp_put24(p, o->cur);
        p = tp_put8(p, o->n_known);
        p = tp_put8(p, o->n_nbr);
        for (i = 0; i < o->n_nbr; i++)
            p = tp_put16(p, o->nbr[i]);
        p = tp_put8(p, o->n_owned);
        for (i = 0; i < o->n_owned; i++) {
            const tp_log_owned *t = &o->owned[i];
            p = tp_put24(p, t->tri);
            p = tp_put8(p, (uint8_t)((t->valid << 7) | (t->never << 6) | (t->edge_never << 3) |
                                     t->reserved));
            p = tp_put16(p, t->age);
            p = tp_put16(p, t->visits);
            for (k = 0; k < 3; k++)
                p = tp_put16(p, t->uses[k]);
        }
        break;
    }
    case TP_LOG_DROPS: {
        const tp_log_drops *d = &r->u.drops;
        p = tp_put32(p, d->lost);
        p = tp_put8(p, d->n);
        for (i = 0; i < d->n; i++)
            p = tp_put32(p, d->count[i]);
        break;
    }
    case TP_LOG_TEXT:
        p = tp_put8(p, r->u.text.level);
        for (i = 0; i < r->u.text.text_len; i++)
            p = tp_put8(p, (uint8_t)r->u.text.text[i]);
        break;
    case TP_LOG_ACK:
        p = tp_put8(p, r->u.ack.cmd);
        p = tp_put8(p, r->u.ack.token);
        p = tp_put8(p, r->u.ack.status);
        break;
    case TP_LOG_INPUT: {
        const tp_log_input *in = &r->u.input;
        p = tp_put8(p, (uint8_t)((in->moved << 7) | (in->more << 6) | (in->part << 3) |
                                 (in->astray << 1) | in->reserved));
        memcpy(p, in->msgs, in->msgs_len);
        p += in->msgs_len;
        break;
    }
    case TP_LOG_OUTPUT: {
        const tp_log_output *o = &r->u.output;
        p = tp_put8(p, (uint8_t)((o->has_move << 7) | o->reserved));
        p = tp_put8(p, o->ir_len);
        p = tp_put16(p, o->ir_crc);
        p = tp_put8(p, o->n_radio);
        for (i = 0; i < o->n_radio; i++) {
            p = tp_put8(p, o->radio[i].mtype);
            p = tp_put8(p, o->radio[i].len);
            p = tp_put16(p, o->radio[i].crc);
        }
        p = tp_put24(p, o->move_to);
        p = tp_put16(p, o->move_crc);
        p = tp_put8(p, o->n_events);
        p = tp_put16(p, o->events_crc);
        break;
    }
    case TP_LOG_SNAP: {
        const tp_log_snap *sn = &r->u.snap;
        p = tp_put8(p, sn->snap);
        p = tp_put8(p, sn->part);
        p = tp_put8(p, sn->parts);
        p = tp_put16(p, sn->size);
        memcpy(p, sn->data, sn->data_len);
        p += sn->data_len;
        break;
    }
    default:
        return 0;
    }
    return (size_t)(p - buf) == len ? len : 0;
}

/* ---- host commands ---------------------------------------------------------- */

size_t tp_log_cmd_len(uint8_t type)
{
    switch (type) {
    case TP_LOG_CMD_HELLO_REQ:
        return TP_LOG_HELLO_REQ_LEN;
    case TP_LOG_CMD_PING:
        return TP_LOG_PING_LEN;
    case TP_LOG_CMD_SET_LOG:
        return TP_LOG_SET_LOG_LEN;
    case TP_LOG_CMD_ENTER_LOADER:
        return TP_LOG_ENTER_LOADER_LEN;
    default:
        return 0;
    }
}

int tp_log_cmd_decode(const uint8_t *buf, size_t len, tp_log_cmd *out)
{
    size_t need;
    memset(out, 0, sizeof *out); /* defined whatever is returned */
    if (buf == 0 || len < TP_LOG_CMD_HDR_LEN)
        return TP_LOG_ESHORT;
    out->type = buf[0];
    out->robot = tp_get16(buf + 1);
    out->token = buf[3];
    need = tp_log_cmd_len(out->type);
    if (need == 0)
        return TP_LOG_ETYPE;
    if (len < need)
        return TP_LOG_ESHORT;
    if (len > need)
        return TP_LOG_ELONG;
    if (out->type == TP_LOG_CMD_SET_LOG) {
        tp_log_set_log *s = &out->u.set_log;
        const uint8_t m = buf[4];
        s->event = (uint8_t)(m >> 7);
        s->round = (uint8_t)((m >> 6) & 1u);
        s->drops = (uint8_t)((m >> 5) & 1u);
        s->text = (uint8_t)((m >> 4) & 1u);
        s->bbox = (uint8_t)((m >> 3) & 1u);
        s->reserved = (uint8_t)(m & 0x7u);
        s->round_period = buf[5];
        s->drops_period = buf[6];
        s->hello_period = buf[7];
        if (s->reserved != 0)
            return TP_LOG_EFIELD;
    } else if (out->type == TP_LOG_CMD_ENTER_LOADER) {
        out->u.enter_loader.mode = buf[4];
        if (buf[4] > TP_LOG_LOADER_LIMBO)
            return TP_LOG_EFIELD;
    }
    return TP_LOG_OK;
}

/* ---- records from the core's state ------------------------------------------ */

static uint32_t logrec_tri24(tp_tri_id t)
{
    return t > 0xFFFFFFu ? (uint32_t)TP_TRI_NONE : (uint32_t)t;
}

void tp_log_from_event(tp_log_rec *r, tp_robot_id robot, const tp_event *e)
{
    memset(r, 0, sizeof *r);
    r->type = TP_LOG_EVENT;
    r->robot = robot;
    r->round = e->round;
    r->u.event.kind = e->kind;
    r->u.event.arg = e->arg;
    r->u.event.subject = e->robot;
    r->u.event.tri = logrec_tri24(e->tri);
    r->u.event.tri2 = logrec_tri24(e->tri2);
}

void tp_log_round_from_node(tp_log_rec *r, const struct tp_node *n)
{
    tp_log_round *o = &r->u.round;
    tp_nbr_info ni;
    tp_tri_info ti;
    int i, k, count;

    memset(r, 0, sizeof *r);
    r->type = TP_LOG_ROUND;
    r->robot = n->cfg.id;
    r->round = tp_node_now(n);
    o->role = (uint8_t)(n->cfg.role & 1u);
    o->cur = TP_TRI_NONE;
    if (n->cfg.role == TP_ROLE_PATROLLER) {
        const tp_patroller *pat = tp_node_patroller(n);
        o->pstate = (uint8_t)(pat->state & 7u);
        o->cur = logrec_tri24(pat->cur);
    }
    count = tp_node_tri_count(n);
    o->n_known = (uint8_t)(count > 255 ? 255 : count);
    for (i = 0; i < tp_node_nbr_count(n); i++) {
        if (tp_node_nbr_info(n, i, &ni) != TP_NODE_OK || !ni.alive)
            continue;
        if (o->n_nbr < TP_LOG_ROUND_NBR_MAX)
            o->nbr[o->n_nbr++] = ni.id;
        else
            o->trunc_nbr = 1;
    }
    for (i = 0; i < count; i++) {
        tp_log_owned *t;
        if (tp_node_tri_info(n, i, &ti) != TP_NODE_OK || !ti.owned)
            continue;
        if (o->n_owned >= TP_LOG_ROUND_OWNED_MAX) {
            o->trunc_owned = 1;
            continue;
        }
        t = &o->owned[o->n_owned++];
        t->tri = logrec_tri24(ti.id);
        t->valid = ti.valid ? 1u : 0u;
        t->never = ti.age == TP_AGE_NEVER ? 1u : 0u;
        t->age = ti.age;
        t->visits = ti.visits;
        for (k = 0; k < 3; k++) {
            if (ti.edge_age[k] == TP_AGE_NEVER)
                t->edge_never = (uint8_t)(t->edge_never | (1u << k));
            t->uses[k] = ti.edge_uses[k];
        }
    }
}

void tp_log_drops_from_node(tp_log_rec *r, const struct tp_node *n, uint32_t lost)
{
    const tp_stats *s = tp_node_stats(n);
    unsigned i;
    memset(r, 0, sizeof *r);
    r->type = TP_LOG_DROPS;
    r->robot = n->cfg.id;
    r->round = tp_node_now(n);
    r->u.drops.lost = lost;
    r->u.drops.n = (uint8_t)(TP_DROP_COUNT - 1);
    for (i = 1; i < TP_DROP_COUNT; i++)
        r->u.drops.count[i - 1] = s->drop[i];
}

/* ---- the logger ---------------------------------------------------------------- */

void tp_logger_init(tp_logger *l, tp_robot_id robot, uint8_t role, uint16_t round_ms)
{
    memset(l, 0, sizeof *l);
    l->robot = robot;
    l->role = role;
    l->round_ms = round_ms;
    l->en_event = l->en_round = l->en_drops = l->en_text = 1;
    l->round_period = TP_LOG_DEFAULT_ROUND_PERIOD;
    l->drops_period = TP_LOG_DEFAULT_DROPS_PERIOD;
    l->hello_period = TP_LOG_DEFAULT_HELLO_PERIOD;
    l->snap_period = TP_LOG_DEFAULT_SNAP_PERIOD;
}

static void logrec_ring_put(tp_logger *l, uint8_t b)
{
    l->ring[(l->head + l->used) % TP_LOG_RING] = b;
    l->used++;
}

int tp_logger_put(tp_logger *l, tp_log_rec *r)
{
    uint8_t buf[TP_LOG_MAX_LEN];
    size_t len, i;
    r->robot = l->robot;
    r->seq = l->seq++;
    len = tp_log_encode(r, buf, sizeof buf);
    if (len == 0 || (size_t)l->used + 1u + len > TP_LOG_RING) {
        l->lost++;
        return -1;
    }
    logrec_ring_put(l, (uint8_t)len);
    for (i = 0; i < len; i++)
        logrec_ring_put(l, buf[i]);
    l->count++;
    l->queued++;
    return 0;
}

int tp_logger_hello(tp_logger *l, tp_time now)
{
    tp_log_rec r;
    memset(&r, 0, sizeof r);
    r.type = TP_LOG_HELLO;
    r.round = now;
    r.u.hello.version = (uint8_t)TP_PROTO_VERSION;
    r.u.hello.hash = TP_PROTO_HASH;
    r.u.hello.role = l->role;
    r.u.hello.nbr_max = TP_NBR_MAX;
    r.u.hello.tri_max = TP_TRI_MAX;
    r.u.hello.owned_max = TP_OWNED_MAX;
    r.u.hello.round_ms = l->round_ms;
    r.u.hello.image_len = l->image_len;
    r.u.hello.image_crc = l->image_crc;
    return tp_logger_put(l, &r);
}

int tp_logger_text(tp_logger *l, tp_time now, uint8_t level, const char *text, size_t len)
{
    tp_log_rec r;
    if (!l->en_text)
        return 0;
    if (text == 0)
        len = 0;
    if (len > TP_LOG_TEXT_MAX)
        len = TP_LOG_TEXT_MAX;
    memset(&r, 0, sizeof r);
    r.type = TP_LOG_TEXT;
    r.round = now;
    r.u.text.level = level;
    r.u.text.text_len = (uint8_t)len;
    if (len > 0)
        memcpy(r.u.text.text, text, len);
    return tp_logger_put(l, &r);
}

void tp_logger_on_event(void *ctx, const tp_event *e)
{
    tp_logger *l = (tp_logger *)ctx;
    tp_log_rec r;
    if (l == 0 || (!l->en_event && !l->bb_open))
        return;
    tp_log_from_event(&r, l->robot, e);
    if (l->bb_open) {
        /* the digest covers the EVENT payload: everything the record says */
        uint8_t buf[TP_LOG_EVENT_LEN];
        if (tp_log_encode(&r, buf, sizeof buf) == TP_LOG_EVENT_LEN) {
            l->bb_ev_crc =
                tp_crc16(buf + TP_LOG_HDR_LEN, TP_LOG_EVENT_LEN - TP_LOG_HDR_LEN, l->bb_ev_crc);
            l->bb_events++;
        }
    }
    if (l->en_event)
        (void)tp_logger_put(l, &r);
}

int tp_logger_round(tp_logger *l, const struct tp_node *n)
{
    tp_log_rec r;
    tp_log_round_from_node(&r, n);
    return tp_logger_put(l, &r);
}

int tp_logger_drops(tp_logger *l, const struct tp_node *n)
{
    tp_log_rec r;
    tp_log_drops_from_node(&r, n, l->lost);
    return tp_logger_put(l, &r);
}

void tp_logger_end_round(tp_logger *l, const struct tp_node *n)
{
    const tp_time now = tp_node_now(n);
    if (l->hello_period && now % l->hello_period == 0)
        (void)tp_logger_hello(l, now);
    if (l->en_round && l->round_period && now % l->round_period == 0)
        (void)tp_logger_round(l, n);
    if (l->en_drops && l->drops_period && now % l->drops_period == 0)
        (void)tp_logger_drops(l, n);
}

/* ---- the black box ------------------------------------------------------------ */

size_t tp_logger_room(const tp_logger *l)
{
    return (size_t)(TP_LOG_RING - l->used);
}

int tp_logger_snap_due(const tp_logger *l, const struct tp_node *n)
{
    if (!l->en_bbox)
        return 0;
    if (!l->bb_snapped)
        return 1;
    return l->snap_period != 0 && tp_node_now(n) % l->snap_period == 0;
}

unsigned tp_logger_snap_parts(const struct tp_node *n)
{
    const size_t size = tp_snap_size(n);
    return (unsigned)((size + TP_LOG_SNAP_DATA_MAX - 1) / TP_LOG_SNAP_DATA_MAX);
}

int tp_logger_snap_part(tp_logger *l, const struct tp_node *n, unsigned part)
{
    tp_log_rec r;
    const size_t size = tp_snap_size(n);
    const unsigned parts = tp_logger_snap_parts(n);
    if (part >= parts || size > 0xFFFFu)
        return -1;
    memset(&r, 0, sizeof r);
    r.type = TP_LOG_SNAP;
    r.round = tp_node_now(n);
    r.u.snap.snap = l->snap_seq;
    r.u.snap.part = (uint8_t)part;
    r.u.snap.parts = (uint8_t)parts;
    r.u.snap.size = (uint16_t)size;
    r.u.snap.data_len = (uint8_t)tp_snap_encode_part(n, (size_t)part * TP_LOG_SNAP_DATA_MAX,
                                                     r.u.snap.data, TP_LOG_SNAP_DATA_MAX);
    return tp_logger_put(l, &r);
}

void tp_logger_snap_done(tp_logger *l)
{
    l->snap_seq++;
    l->bb_snapped = 1;
}

void tp_logger_snap_cut(tp_logger *l)
{
    l->snap_seq++; /* the parts sent so far belong to no complete snapshot */
    l->snap_cut++;
    l->bb_snapped = 0; /* due again next round */
}

void tp_logger_bbox_input(tp_logger *l, const struct tp_node *n, const tp_inbox *in)
{
    tp_logger_bbox_input_drained(l, n, in, 0, 0);
}

void tp_logger_bbox_input_drained(tp_logger *l, const struct tp_node *n, const tp_inbox *in,
                                  void (*drain)(void *ctx), void *ctx)
{
    tp_log_rec r;
    tp_log_input *ri = &r.u.input;
    unsigned i;
    if (!l->en_bbox)
        return;
    l->bb_open = 1;
    l->bb_events = 0;
    l->bb_ev_crc = 0xFFFFu;
    l->bb_round = tp_node_now(n);
    memset(&r, 0, sizeof r);
    r.type = TP_LOG_INPUT;
    r.round = l->bb_round;
    ri->moved = in != 0 && in->moved ? 1u : 0u;
    ri->astray = in == 0                           ? 0u
                 : in->moved == TP_MOVED_ELSEWHERE ? 1u
                 : in->moved == TP_MOVED_GAVE_UP   ? 2u
                                                   : 0u;
    for (i = 0; in != 0 && i < in->n; i++) {
        const tp_rx *m = &in->rx[i];
        /* what the core could not take is not recorded as taken: it drops
         * messages over 31 bytes whatever they say */
        const uint8_t len = (uint8_t)(m->len > 31u ? 31u : m->len);
        if ((size_t)ri->msgs_len + 2u + len > TP_LOG_INPUT_MAX &&
            ri->part < TP_LOG_INPUT_PARTS - 1u) {
            ri->more = 1;
            (void)tp_logger_put(l, &r);
            if (drain != 0)
                drain(ctx);
            ri->part++;
            ri->more = 0;
            ri->msgs_len = 0;
        }
        if ((size_t)ri->msgs_len + 2u + len > TP_LOG_INPUT_MAX)
            break; /* cannot happen within TP_ROBOT_INBOX_MAX messages */
        ri->msgs[ri->msgs_len++] = (uint8_t)(((m->chan == TP_CHAN_RADIO) ? 0x80u : 0u) | len);
        ri->msgs[ri->msgs_len++] = m->chan == TP_CHAN_RADIO ? 0u : m->bearing;
        memcpy(&ri->msgs[ri->msgs_len], m->data, len);
        ri->msgs_len = (uint8_t)(ri->msgs_len + len);
    }
    (void)tp_logger_put(l, &r);
}

static uint16_t logrec_move_crc(const tp_move *mv)
{
    uint8_t b[14], *p = b;
    p = tp_put24(p, mv->from > 0xFFFFFFu ? 0xFFFFFFu : mv->from);
    p = tp_put24(p, mv->to > 0xFFFFFFu ? 0xFFFFFFu : mv->to);
    p = tp_put16(p, mv->side_a);
    p = tp_put16(p, mv->side_b);
    p = tp_put16(p, mv->apex);
    p = tp_put16(p, mv->owner);
    return tp_frame_crc(b, (size_t)(p - b));
}

void tp_log_output_digest(tp_log_output *o, const tp_outbox *out, uint8_t n_events, uint16_t ev_crc)
{
    unsigned i;
    memset(o, 0, sizeof *o);
    o->ir_len = out->ir_len;
    o->ir_crc =
        tp_frame_crc(out->ir, out->ir_len > TP_IR_PAYLOAD_MAX ? TP_IR_PAYLOAD_MAX : out->ir_len);
    o->n_radio =
        (uint8_t)(out->n_radio > TP_LOG_OUTPUT_RADIO_MAX ? TP_LOG_OUTPUT_RADIO_MAX : out->n_radio);
    for (i = 0; i < o->n_radio && i < TP_RADIO_TX_MAX; i++) {
        const uint8_t len =
            (uint8_t)(out->radio_len[i] > TP_RADIO_PAYLOAD_MAX ? TP_RADIO_PAYLOAD_MAX
                                                               : out->radio_len[i]);
        o->radio[i].mtype = len > 0 ? out->radio[i][0] : 0u;
        o->radio[i].len = len;
        o->radio[i].crc = tp_frame_crc(out->radio[i], len);
    }
    o->has_move = out->has_move ? 1u : 0u;
    o->move_to = TP_TRI_NONE;
    if (out->has_move) {
        o->move_to = out->move.to > 0xFFFFFFu ? (uint32_t)TP_TRI_NONE : (uint32_t)out->move.to;
        o->move_crc = logrec_move_crc(&out->move);
    }
    o->n_events = n_events;
    o->events_crc = ev_crc;
}

void tp_logger_bbox_output(tp_logger *l, const tp_outbox *out)
{
    tp_log_rec r;
    if (!l->en_bbox || !l->bb_open)
        return;
    l->bb_open = 0;
    memset(&r, 0, sizeof r);
    r.type = TP_LOG_OUTPUT;
    r.round = l->bb_round;
    tp_log_output_digest(&r.u.output, out, l->bb_events, l->bb_ev_crc);
    (void)tp_logger_put(l, &r);
}

static void logrec_ack(tp_logger *l, tp_time now, uint8_t cmd, uint8_t token, uint8_t status)
{
    tp_log_rec r;
    memset(&r, 0, sizeof r);
    r.type = TP_LOG_ACK;
    r.round = now;
    r.u.ack.cmd = cmd;
    r.u.ack.token = token;
    r.u.ack.status = status;
    (void)tp_logger_put(l, &r);
}

int tp_logger_command(tp_logger *l, tp_time now, const uint8_t *buf, size_t len)
{
    tp_log_cmd c;
    const int rc = tp_log_cmd_decode(buf, len, &c);
    if (rc == TP_LOG_ESHORT && (buf == NULL || len < TP_LOG_CMD_HDR_LEN))
        return rc; /* not even a header: nobody to answer */
    if (c.robot != l->robot && c.robot != TP_ROBOT_NONE)
        return TP_LOG_ENOTUS;
    if (rc != TP_LOG_OK) {
        logrec_ack(l, now, c.type, c.token,
                   rc == TP_LOG_ETYPE ? TP_LOG_ACK_UNKNOWN : TP_LOG_ACK_BAD);
        return rc;
    }
    switch (c.type) {
    case TP_LOG_CMD_HELLO_REQ:
        (void)tp_logger_hello(l, now);
        break;
    case TP_LOG_CMD_SET_LOG:
        l->en_event = c.u.set_log.event;
        l->en_round = c.u.set_log.round;
        l->en_drops = c.u.set_log.drops;
        l->en_text = c.u.set_log.text;
        l->round_period = c.u.set_log.round_period;
        l->drops_period = c.u.set_log.drops_period;
        l->hello_period = c.u.set_log.hello_period;
        if (c.u.set_log.bbox && !l->en_bbox)
            l->bb_snapped = 0; /* a black box starts with a snapshot */
        l->en_bbox = c.u.set_log.bbox;
        break;
    case TP_LOG_CMD_ENTER_LOADER:
        if (!l->loader_ok) {
            logrec_ack(l, now, c.type, c.token, TP_LOG_ACK_UNSUPPORTED);
            return TP_LOG_OK;
        }
        l->loader_req = (uint8_t)(1u + c.u.enter_loader.mode);
        break;
    default: /* PING */
        break;
    }
    logrec_ack(l, now, c.type, c.token, TP_LOG_ACK_OK);
    return TP_LOG_OK;
}

/* The oldest queued record, copied into rec (capacity TP_LOG_MAX_LEN);
 * returns its length (0 when empty).  Does not remove it. */
static size_t logrec_peek(const tp_logger *l, uint8_t *rec)
{
    size_t len, i;
    if (l->count == 0)
        return 0;
    len = l->ring[l->head];
    for (i = 0; i < len; i++)
        rec[i] = l->ring[(l->head + 1u + i) % TP_LOG_RING];
    return len;
}

static void logrec_drop_oldest(tp_logger *l, size_t len)
{
    l->head = (uint16_t)((l->head + 1u + len) % TP_LOG_RING);
    l->used = (uint16_t)(l->used - 1u - len);
    l->count--;
}

size_t tp_logger_peek(const tp_logger *l, uint8_t *out, size_t cap)
{
    if (l->count == 0 || l->ring[l->head] > cap)
        return 0;
    return logrec_peek(l, out);
}

void tp_logger_drop(tp_logger *l)
{
    if (l->count > 0)
        logrec_drop_oldest(l, l->ring[l->head]);
}

size_t tp_logger_pop(tp_logger *l, uint8_t *out, size_t cap)
{
    const size_t len = tp_logger_peek(l, out, cap);
    if (len > 0)
        tp_logger_drop(l);
    return len;
}

size_t tp_logger_pop_frame(tp_logger *l, uint8_t *out, size_t cap)
{
    uint8_t rec[TP_LOG_MAX_LEN];
    const size_t len = logrec_peek(l, rec);
    size_t n;
    if (len == 0)
        return 0;
    n = tp_frame_encode(rec, len, out, cap);
    if (n > 0)
        logrec_drop_oldest(l, len);
    return n;
}

int tp_logger_pop_can(tp_logger *l, tp_can_frame *out, int max)
{
    uint8_t rec[TP_LOG_MAX_LEN];
    const size_t len = logrec_peek(l, rec);
    int n;
    if (len == 0)
        return 0;
    n = tp_can_segment(rec, len, out, max);
    if (n > 0)
        logrec_drop_oldest(l, len);
    return n;
}
