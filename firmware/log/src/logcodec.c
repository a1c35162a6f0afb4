/* logcodec.c - log records and host commands, encoded and decoded
 * (tripatrol/logcodec.h, protocol/records.json): the robot and the host
 * link this same file. */
#include <string.h>

#include "tripatrol/logcodec.h"

#include "tripatrol/bytes.h"

typedef char logcodec_round_fits
    [(TP_LOG_ROUND_LEN(TP_LOG_ROUND_NBR_MAX, TP_LOG_ROUND_OWNED_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char
    logcodec_drops_fit[(TP_LOG_DROPS_LEN(TP_LOG_DROPS_COUNT_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char logcodec_text_fits[(TP_LOG_TEXT_LEN(TP_LOG_TEXT_TEXT_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char
    logcodec_input_fits[(TP_LOG_INPUT_LEN(TP_LOG_INPUT_MSGS_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
typedef char
    logcodec_output_fits[(TP_LOG_OUTPUT_LEN(TP_LOG_OUTPUT_RADIO_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];
/* The records of scalar fields only come from their lists in
 * proto_records.h (TP_LOG_FIXED_RECORDS): a field of n bytes is put and
 * got by LC_PUT_n / LC_GET_n, big-endian. */
#define LC_PUT_1 tp_put8
#define LC_PUT_2 tp_put16
#define LC_PUT_3 tp_put24
#define LC_PUT_4 tp_put32
#define LC_GET_1(p) (p)[0]
#define LC_GET_2 tp_get16
#define LC_GET_3 tp_get24
#define LC_GET_4 tp_get32
#define LC_BYTES(m, f, n) +n
#define LC_PUT(m, f, n) p = LC_PUT_##n(p, r->u.m.f);
#define LC_GET(m, f, n)         \
    out->u.m.f = LC_GET_##n(p); \
    p += n;
/* each list's widths add up to its length */
#define LC_FITS(T, m)                    \
    typedef char logcodec_##m##_is_fixed \
        [(TP_LOG_HDR_LEN TP_LOG_##T##_FIELDS(LC_BYTES)) == TP_LOG_##T##_LEN ? 1 : -1];
TP_LOG_FIXED_RECORDS(LC_FITS)

typedef char logcodec_snap_fits[(TP_LOG_SNAP_LEN(TP_LOG_SNAP_DATA_MAX) <= TP_LOG_MAX_LEN) ? 1 : -1];

const char *tp_log_strerror(int rc)
{
    switch (rc) {
    case TP_LOG_OK:
        return "ok";
    case TP_LOG_ESHORT:
        return "shorter than its type needs";
    case TP_LOG_ELONG:
        return "longer than its type allows";
    case TP_LOG_ETYPE:
        return "a type code this side does not know";
    case TP_LOG_EFIELD:
        return "a field out of its range";
    case TP_LOG_ENOTUS:
        return "a command for another robot";
    default:
        return 0;
    }
}

void tp_log_rec_start(tp_log_rec *r, uint8_t type, tp_robot_id robot, tp_time round)
{
    memset(r, 0, sizeof *r);
    r->type = type;
    r->robot = robot;
    r->round = round;
}

/* ---- rules (the "range"s and bit widths of records.json) ---------------- */

int tp_log_round_ok(const tp_log_round *o)
{
    unsigned i;
    if (o->role > 1 || o->pstate > 7 || o->trunc_nbr > 1 || o->trunc_owned > 1 ||
        o->reserved != 0 || o->cur > 0xFFFFFFu || o->n_nbr > TP_LOG_ROUND_NBR_MAX ||
        o->n_owned > TP_LOG_ROUND_OWNED_MAX)
        return 0;
    for (i = 0; i < o->n_owned; i++) {
        const tp_log_owned_tri *t = &o->owned[i];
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
#define LC_LEN(T, m) \
    case TP_LOG_##T: \
        return TP_LOG_##T##_VALID(&r->u.m) ? TP_LOG_##T##_LEN : 0;
        TP_LOG_FIXED_RECORDS(LC_LEN)
#undef LC_LEN
    case TP_LOG_ROUND:
        if (!tp_log_round_ok(&r->u.round))
            return 0;
        return TP_LOG_ROUND_LEN((size_t)r->u.round.n_nbr, (size_t)r->u.round.n_owned);
    case TP_LOG_DROPS:
        if (r->u.drops.n > TP_LOG_DROPS_COUNT_MAX)
            return 0;
        return TP_LOG_DROPS_LEN((size_t)r->u.drops.n);
    case TP_LOG_TEXT:
        if (r->u.text.text_len > TP_LOG_TEXT_TEXT_MAX)
            return 0;
        return TP_LOG_TEXT_LEN((size_t)r->u.text.text_len);
    case TP_LOG_INPUT: {
        const tp_log_input *in = &r->u.input;
        if (in->moved > 1 || in->more > 1 || in->part > 7 || in->astray > 2 || in->reserved != 0 ||
            in->msgs_len > TP_LOG_INPUT_MSGS_MAX)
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
#define LC_ENCODE(T, m) \
    case TP_LOG_##T:    \
        TP_LOG_##T##_FIELDS(LC_PUT) break;
        TP_LOG_FIXED_RECORDS(LC_ENCODE)
#undef LC_ENCODE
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
            const tp_log_owned_tri *t = &o->owned[i];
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

/* ---- decoding records, encoding commands ------------------------------------ */

int tp_log_decode(const uint8_t *buf, size_t len, tp_log_rec *out)
{
    const uint8_t *p;
    unsigned i, k;

    if (buf == 0 || len < TP_LOG_HDR_LEN)
        return TP_LOG_ESHORT;
    if (len > TP_LOG_MAX_LEN)
        return TP_LOG_ELONG;
    memset(out, 0, sizeof *out);
    out->type = buf[0];
    out->robot = tp_get16(buf + 1);
    out->round = tp_get16(buf + 3);
    out->seq = buf[5];
    p = buf + TP_LOG_HDR_LEN;

    switch (out->type) {
#define LC_NEED(T, m)               \
    case TP_LOG_##T:                \
        if (len < TP_LOG_##T##_LEN) \
            return TP_LOG_ESHORT;   \
        if (len > TP_LOG_##T##_LEN) \
            return TP_LOG_ELONG;    \
        break;
        TP_LOG_FIXED_RECORDS(LC_NEED)
#undef LC_NEED
    case TP_LOG_ROUND:
    case TP_LOG_DROPS:
    case TP_LOG_TEXT:
    case TP_LOG_INPUT:
    case TP_LOG_OUTPUT:
    case TP_LOG_SNAP:
        break;
    default:
        return TP_LOG_ETYPE;
    }
    if (out->robot == TP_ROBOT_NONE)
        return TP_LOG_EFIELD;

    switch (out->type) {
#define LC_DECODE(T, m)                                                                       \
    case TP_LOG_##T:                                                                          \
        TP_LOG_##T##_FIELDS(LC_GET) if (!TP_LOG_##T##_VALID(&out->u.m)) return TP_LOG_EFIELD; \
        break;
        TP_LOG_FIXED_RECORDS(LC_DECODE)
#undef LC_DECODE
    case TP_LOG_ROUND: {
        tp_log_round *o = &out->u.round;
        size_t need;
        uint8_t f;
        if (len < TP_LOG_ROUND_LEN(0u, 0u))
            return TP_LOG_ESHORT;
        f = p[0];
        o->role = (uint8_t)(f >> 7);
        o->pstate = (uint8_t)((f >> 4) & 7u);
        o->trunc_nbr = (uint8_t)((f >> 3) & 1u);
        o->trunc_owned = (uint8_t)((f >> 2) & 1u);
        o->reserved = (uint8_t)(f & 3u);
        o->cur = tp_get24(p + 1);
        o->n_known = p[4];
        o->n_nbr = p[5];
        if (o->n_nbr > TP_LOG_ROUND_NBR_MAX)
            return TP_LOG_EFIELD;
        /* the n_owned byte follows the neighbour list */
        if (len < TP_LOG_ROUND_LEN((size_t)o->n_nbr, 0u))
            return TP_LOG_ESHORT;
        p += 6;
        for (i = 0; i < o->n_nbr; i++, p += 2)
            o->nbr[i] = tp_get16(p);
        o->n_owned = *p++;
        if (o->n_owned > TP_LOG_ROUND_OWNED_MAX)
            return TP_LOG_EFIELD;
        need = TP_LOG_ROUND_LEN((size_t)o->n_nbr, (size_t)o->n_owned);
        if (len < need)
            return TP_LOG_ESHORT;
        if (len > need)
            return TP_LOG_ELONG;
        for (i = 0; i < o->n_owned; i++) {
            tp_log_owned_tri *t = &o->owned[i];
            t->tri = tp_get24(p);
            f = p[3];
            t->valid = (uint8_t)(f >> 7);
            t->never = (uint8_t)((f >> 6) & 1u);
            t->edge_never = (uint8_t)((f >> 3) & 7u);
            t->reserved = (uint8_t)(f & 7u);
            t->age = tp_get16(p + 4);
            t->visits = tp_get16(p + 6);
            for (k = 0; k < 3; k++)
                t->uses[k] = tp_get16(p + 8 + 2 * k);
            p += TP_LOG_ROUND_OWNED_LEN;
            if (t->reserved != 0)
                return TP_LOG_EFIELD;
        }
        if (o->reserved != 0)
            return TP_LOG_EFIELD;
        break;
    }
    case TP_LOG_DROPS: {
        tp_log_drops *d = &out->u.drops;
        size_t need;
        if (len < TP_LOG_DROPS_LEN(0u))
            return TP_LOG_ESHORT;
        d->lost = tp_get32(p);
        d->n = p[4];
        if (d->n > TP_LOG_DROPS_COUNT_MAX)
            return TP_LOG_EFIELD;
        need = TP_LOG_DROPS_LEN((size_t)d->n);
        if (len < need)
            return TP_LOG_ESHORT;
        if (len > need)
            return TP_LOG_ELONG;
        for (i = 0; i < d->n; i++)
            d->count[i] = tp_get32(p + 5 + 4 * i);
        break;
    }
    case TP_LOG_TEXT:
        if (len < TP_LOG_TEXT_LEN(0u))
            return TP_LOG_ESHORT;
        out->u.text.level = p[0];
        out->u.text.text_len = (uint8_t)(len - TP_LOG_TEXT_LEN(0u));
        for (i = 0; i < out->u.text.text_len; i++)
            out->u.text.text[i] = (char)p[1 + i];
        break;
    case TP_LOG_INPUT: {
        tp_log_input *in = &out->u.input;
        uint8_t f;
        if (len < TP_LOG_INPUT_LEN(0u))
            return TP_LOG_ESHORT;
        if (len > TP_LOG_INPUT_LEN(TP_LOG_INPUT_MSGS_MAX))
            return TP_LOG_ELONG;
        f = p[0];
        in->moved = (uint8_t)(f >> 7);
        in->more = (uint8_t)((f >> 6) & 1u);
        in->part = (uint8_t)((f >> 3) & 7u);
        in->astray = (uint8_t)((f >> 1) & 3u);
        in->reserved = (uint8_t)(f & 1u);
        in->msgs_len = (uint8_t)(len - TP_LOG_INPUT_LEN(0u));
        memcpy(in->msgs, p + 1, in->msgs_len);
        if (in->reserved != 0 || in->astray > 2)
            return TP_LOG_EFIELD;
        break;
    }
    case TP_LOG_OUTPUT: {
        tp_log_output *o = &out->u.output;
        size_t need;
        if (len < TP_LOG_OUTPUT_LEN(0u))
            return TP_LOG_ESHORT;
        o->has_move = (uint8_t)(p[0] >> 7);
        o->reserved = (uint8_t)(p[0] & 0x7Fu);
        o->ir_len = p[1];
        o->ir_crc = tp_get16(p + 2);
        o->n_radio = p[4];
        if (o->n_radio > TP_LOG_OUTPUT_RADIO_MAX)
            return TP_LOG_EFIELD;
        need = TP_LOG_OUTPUT_LEN((size_t)o->n_radio);
        if (len < need)
            return TP_LOG_ESHORT;
        if (len > need)
            return TP_LOG_ELONG;
        p += 5;
        for (i = 0; i < o->n_radio; i++, p += 4) {
            o->radio[i].mtype = p[0];
            o->radio[i].len = p[1];
            o->radio[i].crc = tp_get16(p + 2);
        }
        o->move_to = tp_get24(p);
        o->move_crc = tp_get16(p + 3);
        o->n_events = p[5];
        o->events_crc = tp_get16(p + 6);
        if (o->reserved != 0)
            return TP_LOG_EFIELD;
        break;
    }
    case TP_LOG_SNAP: {
        tp_log_snap *sn = &out->u.snap;
        if (len < TP_LOG_SNAP_LEN(0u))
            return TP_LOG_ESHORT;
        if (len > TP_LOG_SNAP_LEN(TP_LOG_SNAP_DATA_MAX))
            return TP_LOG_ELONG;
        sn->snap = p[0];
        sn->part = p[1];
        sn->parts = p[2];
        sn->size = tp_get16(p + 3);
        sn->data_len = (uint8_t)(len - TP_LOG_SNAP_LEN(0u));
        memcpy(sn->data, p + 5, sn->data_len);
        if (sn->parts < 1)
            return TP_LOG_EFIELD;
        break;
    }
    default:
        return TP_LOG_ETYPE;
    }
    return TP_LOG_OK;
}

size_t tp_log_cmd_encode(const tp_log_cmd *c, uint8_t *buf, size_t cap)
{
    const size_t len = tp_log_cmd_len(c->type);
    uint8_t *p = buf;
    if (len == 0 || len > cap || buf == 0)
        return 0;
    if (c->type == TP_LOG_CMD_SET_LOG) {
        const tp_log_set_log *s = &c->u.set_log;
        if (s->event > 1 || s->round > 1 || s->drops > 1 || s->text > 1 || s->bbox > 1 ||
            s->reserved != 0)
            return 0;
    }
    p = tp_put8(p, c->type);
    p = tp_put16(p, c->robot);
    p = tp_put8(p, c->token);
    if (c->type == TP_LOG_CMD_SET_LOG) {
        const tp_log_set_log *s = &c->u.set_log;
        p = tp_put8(p, (uint8_t)((s->event << 7) | (s->round << 6) | (s->drops << 5) |
                                 (s->text << 4) | (s->bbox << 3) | s->reserved));
        p = tp_put8(p, s->round_period);
        p = tp_put8(p, s->drops_period);
        p = tp_put8(p, s->hello_period);
    } else if (c->type == TP_LOG_CMD_ENTER_LOADER) {
        if (c->u.enter_loader.mode > TP_LOG_LOADER_LIMBO)
            return 0;
        p = tp_put8(p, c->u.enter_loader.mode);
    }
    return (size_t)(p - buf);
}
