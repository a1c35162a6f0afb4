/* wire.c - message encoders and decoders (see tripatrol/wire.h and
 * protocol/messages.json). */
#include "tripatrol/wire.h"

#include "tripatrol/bytes.h"

/* Compile-time checks that every message fits its channel. */
typedef char wire_beacon_fits_ir[(TP_WIRE_BEACON_LEN <= TP_IR_PAYLOAD_MAX) ? 1 : -1];
typedef char
    wire_owner_fits_radio[(TP_WIRE_OWNER_LEN(TP_WIRE_OWNER_RECS_MAX) <= TP_RADIO_PAYLOAD_MAX) ? 1
                                                                                              : -1];
typedef char wire_request_fits_radio[(TP_WIRE_REQUEST_LEN <= TP_RADIO_PAYLOAD_MAX) ? 1 : -1];
typedef char wire_reply_fits_radio[(TP_WIRE_REPLY_LEN <= TP_RADIO_PAYLOAD_MAX) ? 1 : -1];

#define WIRE_FLAG_HI 0x80u /* the one-bit field of a flags byte (role, arrived) */

uint8_t tp_wire_channel(uint8_t type)
{
    return type == TP_MSG_BEACON ? TP_CHAN_IR : TP_CHAN_RADIO;
}

static int wire_tri_ok(tp_tri_id t)
{
    return t <= TP_TRI_ID_MAX;
}

static tp_drop wire_check_beacon(const tp_beacon *b)
{
    if (b->id == TP_ROBOT_NONE || b->role > 1)
        return TP_DROP_BAD_FIELD;
    return TP_DROP_NONE;
}

static tp_drop wire_check_owner(const tp_owner_msg *o)
{
    unsigned i;
    if (o->sender == TP_ROBOT_NONE)
        return TP_DROP_BAD_FIELD;
    if (o->n < 1 || o->n > TP_WIRE_OWNER_RECS_MAX)
        return TP_DROP_BAD_FIELD;
    for (i = 0; i < o->n; i++) {
        const tp_owner_rec *r = &o->rec[i];
        if (!wire_tri_ok(r->tri))
            return TP_DROP_BAD_TRIANGLE;
        if (r->a == TP_ROBOT_NONE || r->b == TP_ROBOT_NONE || r->a == r->b || r->a == o->sender ||
            r->b == o->sender)
            return TP_DROP_BAD_TRIANGLE;
        if (r->a > r->b) /* canonical order */
            return TP_DROP_BAD_FIELD;
        if (r->age > TP_AGE_CAP && r->age != TP_AGE_NEVER)
            return TP_DROP_BAD_FIELD;
        if (i > 0) {
            const tp_owner_rec *q = &o->rec[0];
            if (q->tri == r->tri || (q->a == r->a && q->b == r->b))
                return TP_DROP_BAD_TRIANGLE; /* two claims of one triangle */
        }
    }
    return TP_DROP_NONE;
}

static tp_drop wire_check_request(const tp_request *q)
{
    if (q->patroller == TP_ROBOT_NONE || q->owner == TP_ROBOT_NONE || q->patroller == q->owner)
        return TP_DROP_BAD_FIELD;
    if (q->arrived > 1)
        return TP_DROP_BAD_FIELD;
    if (!wire_tri_ok(q->tri))
        return TP_DROP_BAD_TRIANGLE;
    if (!q->arrived) {
        if (q->from != TP_TRI_NONE || q->since != 0)
            return TP_DROP_BAD_FIELD;
    } else if (q->from != TP_TRI_NONE) {
        if (!wire_tri_ok(q->from) || q->from == q->tri)
            return TP_DROP_BAD_TRIANGLE;
    }
    return TP_DROP_NONE;
}

static tp_drop wire_check_reply(uint8_t type, const tp_reply *r)
{
    if (r->owner == TP_ROBOT_NONE || r->patroller == TP_ROBOT_NONE || r->owner == r->patroller)
        return TP_DROP_BAD_FIELD;
    if (r->status >= TP_REPLY_STATUSES || type != tp_wire_reply_type(r->status))
        return TP_DROP_BAD_FIELD;
    if (!wire_tri_ok(r->tri))
        return TP_DROP_BAD_TRIANGLE;
    if (r->status != TP_REPLY_OK)
        return TP_DROP_NONE;
    if (!wire_tri_ok(r->next) || r->next == r->tri)
        return TP_DROP_BAD_TRIANGLE;
    if (r->side_a == TP_ROBOT_NONE || r->side_b == TP_ROBOT_NONE || r->apex == TP_ROBOT_NONE ||
        r->side_a == r->apex || r->side_b == r->apex || r->side_a == r->side_b)
        return TP_DROP_BAD_TRIANGLE;
    if (r->side_a > r->side_b)
        return TP_DROP_BAD_FIELD;
    if (r->next_owner != r->side_a && r->next_owner != r->side_b && r->next_owner != r->apex)
        return TP_DROP_BAD_TRIANGLE; /* an owner is a corner */
    if (r->owner == r->apex)
        return TP_DROP_BAD_TRIANGLE; /* the owner of tri is a corner of tri */
    return TP_DROP_NONE;
}

tp_drop tp_wire_check(const tp_msg *m)
{
    switch (m->type) {
    case TP_MSG_BEACON:
        return wire_check_beacon(&m->u.beacon);
    case TP_MSG_OWNER:
        return wire_check_owner(&m->u.owner);
    case TP_MSG_REQUEST:
        return wire_check_request(&m->u.request);
    case TP_MSG_REPLY:
    case TP_MSG_REFUSAL:
        return wire_check_reply(m->type, &m->u.reply);
    default:
        return TP_DROP_UNKNOWN_TYPE;
    }
}

/* The exact length of a radio message of this type, from its first two
 * bytes (`second` is valid when len >= 2); 0 when the count byte of an
 * OWNER message is out of range (reported as BAD_FIELD).  Beacons have
 * their own decoder (tp_wire_decode_beacon). */
static size_t wire_expected_len(uint8_t type, size_t len, uint8_t second)
{
    switch (type) {
    case TP_MSG_OWNER:
        if (len < 2)
            return TP_WIRE_OWNER_HDR_LEN; /* truncated */
        if (second < 1 || second > TP_WIRE_OWNER_RECS_MAX)
            return 0;
        return TP_WIRE_OWNER_LEN(second);
    case TP_MSG_REQUEST:
        return TP_WIRE_REQUEST_LEN;
    case TP_MSG_REPLY:
        return TP_WIRE_REPLY_LEN;
    case TP_MSG_REFUSAL:
        return TP_WIRE_REFUSAL_LEN;
    default:
        return 0;
    }
}

/* Why tp_wire_decode_beacon refuses a message: its checks come in the
 * order the generic decoder makes them for the radio types (channel limit,
 * type, channel, exact length, fields), so a drop reason means the same on
 * both channels. */
tp_drop tp_wire_beacon_drop(const uint8_t *buf, size_t len)
{
    if (buf == 0 || len == 0)
        return TP_DROP_TRUNCATED;
    if (len > TP_IR_PAYLOAD_MAX)
        return TP_DROP_OVERSIZED;
    if (buf[0] != TP_MSG_BEACON)
        return buf[0] == 0 || buf[0] >= TP_MSG_TYPES ? TP_DROP_UNKNOWN_TYPE : TP_DROP_WRONG_CHANNEL;
    if (len != TP_WIRE_BEACON_LEN)
        return len < TP_WIRE_BEACON_LEN ? TP_DROP_TRUNCATED : TP_DROP_OVERSIZED;
    return TP_DROP_BAD_FIELD; /* reserved bits, or no robot's id */
}

/* The checks tp_wire_decode makes on the radio before a message's fields,
 * in their order: channel limit, type, channel, exact length.  NONE when
 * they pass. */
static tp_drop wire_head_drop(uint8_t chan, const uint8_t *buf, size_t len)
{
    uint8_t type;
    size_t need;
    if (buf == 0 || len == 0)
        return TP_DROP_TRUNCATED;
    if (len > TP_RADIO_PAYLOAD_MAX)
        return TP_DROP_OVERSIZED;
    type = buf[0];
    if (type == 0 || type >= TP_MSG_TYPES)
        return TP_DROP_UNKNOWN_TYPE;
    if (chan != tp_wire_channel(type))
        return TP_DROP_WRONG_CHANNEL;
    need = wire_expected_len(type, len, len >= 2 ? buf[1] : 0);
    if (need == 0)
        return TP_DROP_BAD_FIELD;
    if (len < need)
        return TP_DROP_TRUNCATED;
    if (len > need)
        return TP_DROP_OVERSIZED;
    return TP_DROP_NONE;
}

tp_drop tp_wire_decode_owner(const uint8_t *buf, size_t len, tp_owner_msg *out)
{
    const unsigned n = len == TP_WIRE_OWNER_LEN(1) ? 1u : len == TP_WIRE_OWNER_LEN(2) ? 2u : 0u;
    if (n != 0 && buf != 0 && buf[0] == TP_MSG_OWNER && buf[1] == n) {
        /* the head passes (wire_head_drop): what is left is tp_wire_check's */
        unsigned i;
        out->n = (uint8_t)n;
        out->sender = tp_get16(buf + 2);
        out->ver = buf[4];
        for (i = 0; i < n; i++) {
            const uint8_t *p = buf + TP_WIRE_OWNER_HDR_LEN + TP_WIRE_OWNER_REC_LEN * i;
            tp_owner_rec *w = &out->rec[i];
            w->tri = tp_get24(p);
            w->a = tp_get16(p + 3);
            w->b = tp_get16(p + 5);
            w->age = tp_get16(p + 7);
            w->visits = tp_get16(p + 9);
        }
        return wire_check_owner(out);
    }
    { /* not an OWNER message whose length is its count's: dropped by the
         * head (or not an OWNER message at all) */
        const tp_drop d = wire_head_drop(TP_CHAN_RADIO, buf, len);
        return d != TP_DROP_NONE ? d : TP_DROP_UNKNOWN_TYPE;
    }
}

tp_drop tp_wire_decode(uint8_t chan, const uint8_t *buf, size_t len, tp_msg *out)
{
    uint8_t type;
    tp_drop d;

    if (chan == TP_CHAN_IR) {
        out->type = TP_MSG_BEACON;
        return tp_wire_decode_beacon(buf, len, &out->u.beacon);
    }
    d = wire_head_drop(chan, buf, len);
    if (d != TP_DROP_NONE)
        return d;
    type = buf[0];
    out->type = type;
    switch (type) {
    case TP_MSG_OWNER: /* (its length is its count's: the head said so) */
        return tp_wire_decode_owner(buf, len, &out->u.owner);
    case TP_MSG_REQUEST: {
        tp_request *q = &out->u.request;
        if (buf[1] & (uint8_t)~WIRE_FLAG_HI)
            return TP_DROP_BAD_FIELD;
        q->arrived = (uint8_t)(buf[1] >> 7);
        q->patroller = tp_get16(buf + 2);
        q->owner = tp_get16(buf + 4);
        q->seq = buf[6];
        q->tri = tp_get24(buf + 7);
        q->from = tp_get24(buf + 10);
        q->since = buf[13];
        break;
    }
    case TP_MSG_REPLY:
    case TP_MSG_REFUSAL: {
        tp_reply *r = &out->u.reply;
        r->owner = tp_get16(buf + 1);
        r->patroller = tp_get16(buf + 3);
        r->seq = buf[5];
        r->tri = tp_get24(buf + 6);
        if (type == TP_MSG_REPLY) {
            r->status = TP_REPLY_OK;
            r->next = tp_get24(buf + 9);
            r->next_owner = tp_get16(buf + 12);
            r->side_a = tp_get16(buf + 14);
            r->side_b = tp_get16(buf + 16);
            r->apex = tp_get16(buf + 18);
        } else {
            r->status = buf[9];
            r->next = TP_TRI_NONE;
            r->next_owner = r->side_a = r->side_b = r->apex = TP_ROBOT_NONE;
        }
        break;
    }
    default:
        return TP_DROP_UNKNOWN_TYPE;
    }
    return tp_wire_check(out);
}

size_t tp_wire_encode_beacon(const tp_beacon *b, uint8_t *buf, size_t cap)
{
    if (b == 0 || buf == 0 || wire_check_beacon(b) != TP_DROP_NONE || cap < TP_WIRE_BEACON_LEN)
        return 0;
    buf[0] = TP_MSG_BEACON;
    buf[1] = b->role ? WIRE_FLAG_HI : 0;
    tp_put16(buf + 2, b->id);
    buf[4] = b->ver;
    return TP_WIRE_BEACON_LEN;
}

size_t tp_wire_encode(const tp_msg *m, uint8_t *buf, size_t cap)
{
    size_t len;
    if (m == 0 || buf == 0 || tp_wire_check(m) != TP_DROP_NONE)
        return 0;
    switch (m->type) {
    case TP_MSG_BEACON:
        return tp_wire_encode_beacon(&m->u.beacon, buf, cap);
    case TP_MSG_OWNER: {
        const tp_owner_msg *o = &m->u.owner;
        unsigned i;
        len = TP_WIRE_OWNER_LEN(o->n);
        if (cap < len)
            return 0;
        buf[0] = TP_MSG_OWNER;
        buf[1] = o->n;
        tp_put16(buf + 2, o->sender);
        buf[4] = o->ver;
        for (i = 0; i < o->n; i++) {
            uint8_t *p = buf + TP_WIRE_OWNER_HDR_LEN + TP_WIRE_OWNER_REC_LEN * i;
            const tp_owner_rec *r = &o->rec[i];
            tp_put24(p, r->tri);
            tp_put16(p + 3, r->a);
            tp_put16(p + 5, r->b);
            tp_put16(p + 7, r->age);
            tp_put16(p + 9, r->visits);
        }
        return len;
    }
    case TP_MSG_REQUEST: {
        const tp_request *q = &m->u.request;
        len = TP_WIRE_REQUEST_LEN;
        if (cap < len)
            return 0;
        buf[0] = TP_MSG_REQUEST;
        buf[1] = q->arrived ? WIRE_FLAG_HI : 0;
        tp_put16(buf + 2, q->patroller);
        tp_put16(buf + 4, q->owner);
        buf[6] = q->seq;
        tp_put24(buf + 7, q->tri);
        tp_put24(buf + 10, q->from);
        buf[13] = q->since;
        return len;
    }
    case TP_MSG_REPLY:
    case TP_MSG_REFUSAL: {
        const tp_reply *r = &m->u.reply;
        len = m->type == TP_MSG_REPLY ? TP_WIRE_REPLY_LEN : TP_WIRE_REFUSAL_LEN;
        if (cap < len)
            return 0;
        buf[0] = m->type;
        tp_put16(buf + 1, r->owner);
        tp_put16(buf + 3, r->patroller);
        buf[5] = r->seq;
        tp_put24(buf + 6, r->tri);
        if (m->type == TP_MSG_REPLY) {
            tp_put24(buf + 9, r->next);
            tp_put16(buf + 12, r->next_owner);
            tp_put16(buf + 14, r->side_a);
            tp_put16(buf + 16, r->side_b);
            tp_put16(buf + 18, r->apex);
        } else {
            buf[9] = r->status;
        }
        return len;
    }
    default:
        return 0;
    }
}

#undef WIRE_FLAG_HI
