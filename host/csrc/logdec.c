/* logdec.c - decoding log records, encoding host commands (logdec.h). */
#include "logdec.h"

#include <string.h>

#include "tripatrol/bytes.h"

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
    case TP_LOG_HELLO:
    case TP_LOG_EVENT:
    case TP_LOG_ACK: {
        const size_t need = out->type == TP_LOG_HELLO   ? TP_LOG_HELLO_LEN
                            : out->type == TP_LOG_EVENT ? TP_LOG_EVENT_LEN
                                                        : TP_LOG_ACK_LEN;
        if (len < need)
            return TP_LOG_ESHORT;
        if (len > need)
            return TP_LOG_ELONG;
        break;
    }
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
    case TP_LOG_HELLO: {
        tp_log_hello *h = &out->u.hello;
        h->version = p[0];
        h->hash = tp_get32(p + 1);
        h->role = p[5];
        h->nbr_max = p[6];
        h->tri_max = p[7];
        h->owned_max = p[8];
        h->round_ms = tp_get16(p + 9);
        h->image_len = tp_get32(p + 11);
        h->image_crc = tp_get32(p + 15);
        break;
    }
    case TP_LOG_EVENT: {
        tp_log_event *e = &out->u.event;
        e->kind = p[0];
        e->arg = p[1];
        e->subject = tp_get16(p + 2);
        e->tri = tp_get24(p + 4);
        e->tri2 = tp_get24(p + 7);
        break;
    }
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
            tp_log_owned *t = &o->owned[i];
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
            p += TP_LOG_OWNED_LEN;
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
        if (d->n > TP_LOG_DROPS_MAX)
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
    case TP_LOG_ACK:
        out->u.ack.cmd = p[0];
        out->u.ack.token = p[1];
        out->u.ack.status = p[2];
        break;
    case TP_LOG_INPUT: {
        tp_log_input *in = &out->u.input;
        uint8_t f;
        if (len < TP_LOG_INPUT_LEN(0u))
            return TP_LOG_ESHORT;
        if (len > TP_LOG_INPUT_LEN(TP_LOG_INPUT_MAX))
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
