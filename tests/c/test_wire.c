/* test_wire.c - message encoders and decoders: golden bytes, round trips,
 * every length and every field rule. */
#include <string.h>

#include "check.h"
#include "tripatrol/wire.h"

static tp_msg beacon(tp_robot_id id, uint8_t role, uint8_t ver)
{
    tp_msg m;
    memset(&m, 0, sizeof m);
    m.type = TP_MSG_BEACON;
    m.u.beacon.id = id;
    m.u.beacon.role = role;
    m.u.beacon.ver = ver;
    return m;
}

static tp_msg owner2(void)
{
    tp_msg m;
    memset(&m, 0, sizeof m);
    m.type = TP_MSG_OWNER;
    m.u.owner.sender = 0x1234;
    m.u.owner.ver = 7;
    m.u.owner.n = 2;
    m.u.owner.rec[0].tri = 0xABCDEF;
    m.u.owner.rec[0].a = 0x0102;
    m.u.owner.rec[0].b = 0x0304;
    m.u.owner.rec[0].age = 5;
    m.u.owner.rec[0].visits = 0xFFFE;
    m.u.owner.rec[1].tri = 1;
    m.u.owner.rec[1].a = 0x0102;
    m.u.owner.rec[1].b = 0x0506;
    m.u.owner.rec[1].age = TP_AGE_NEVER;
    m.u.owner.rec[1].visits = 0;
    return m;
}

static tp_msg request(void)
{
    tp_msg m;
    memset(&m, 0, sizeof m);
    m.type = TP_MSG_REQUEST;
    m.u.request.patroller = 0x9000;
    m.u.request.owner = 0x0042;
    m.u.request.seq = 200;
    m.u.request.arrived = 1;
    m.u.request.tri = 70000;
    m.u.request.from = 69999;
    m.u.request.since = 3;
    return m;
}

static tp_msg reply_ok(void)
{
    tp_msg m;
    memset(&m, 0, sizeof m);
    m.type = TP_MSG_REPLY;
    m.u.reply.owner = 0x0042;
    m.u.reply.patroller = 0x9000;
    m.u.reply.seq = 200;
    m.u.reply.status = TP_REPLY_OK;
    m.u.reply.tri = 70000;
    m.u.reply.next = 70001;
    m.u.reply.next_owner = 0x0011;
    m.u.reply.side_a = 0x0011;
    m.u.reply.side_b = 0x0042;
    m.u.reply.apex = 0x0077;
    return m;
}

static void test_golden_bytes(void)
{
    uint8_t buf[32];
    tp_msg m = beacon(0x0102, 1, 0x33);
    static const uint8_t b_beacon[] = {0x01, 0x80, 0x01, 0x02, 0x33};
    static const uint8_t b_owner[] = {0x02, 0x02, 0x12, 0x34, 0x07,
                                      0xAB, 0xCD, 0xEF, 0x01, 0x02, 0x03, 0x04, 0x00, 0x05, 0xFF, 0xFE,
                                      0x00, 0x00, 0x01, 0x01, 0x02, 0x05, 0x06, 0xFF, 0xFF, 0x00, 0x00};
    static const uint8_t b_req[] = {0x03, 0x80, 0x90, 0x00, 0x00, 0x42, 200, 0x01, 0x11, 0x70,
                                    0x01, 0x11, 0x6F, 0x03};
    static const uint8_t b_rep[] = {0x04, 0x00, 0x42, 0x90, 0x00, 200, 0x01, 0x11, 0x70,
                                    0x01, 0x11, 0x71, 0x00, 0x11, 0x00, 0x11, 0x00, 0x42, 0x00, 0x77};
    static const uint8_t b_ref[] = {0x05, 0x00, 0x42, 0x90, 0x00, 200, 0x01, 0x11, 0x70, 0x04};

    CHECK_EQ(tp_wire_encode(&m, buf, sizeof buf), sizeof b_beacon);
    CHECK(memcmp(buf, b_beacon, sizeof b_beacon) == 0);
    m = owner2();
    CHECK_EQ(tp_wire_encode(&m, buf, sizeof buf), sizeof b_owner);
    CHECK(memcmp(buf, b_owner, sizeof b_owner) == 0);
    m = request();
    CHECK_EQ(tp_wire_encode(&m, buf, sizeof buf), sizeof b_req);
    CHECK(memcmp(buf, b_req, sizeof b_req) == 0);
    m = reply_ok();
    CHECK_EQ(tp_wire_encode(&m, buf, sizeof buf), sizeof b_rep);
    CHECK(memcmp(buf, b_rep, sizeof b_rep) == 0);
    m.u.reply.status = TP_REPLY_BUSY; /* a REPLY must be OK */
    CHECK_EQ(tp_wire_encode(&m, buf, sizeof buf), 0);
    m.type = TP_MSG_REFUSAL;
    CHECK_EQ(tp_wire_encode(&m, buf, sizeof buf), sizeof b_ref);
    CHECK(memcmp(buf, b_ref, sizeof b_ref) == 0);
}

static void test_sizes_fit_channels(void)
{
    CHECK(TP_WIRE_BEACON_LEN <= TP_IR_PAYLOAD_MAX);
    CHECK(TP_WIRE_OWNER_LEN(TP_WIRE_OWNER_RECS_MAX) <= TP_RADIO_PAYLOAD_MAX);
    CHECK(TP_WIRE_REQUEST_LEN <= TP_RADIO_PAYLOAD_MAX);
    CHECK(TP_WIRE_REPLY_LEN <= TP_RADIO_PAYLOAD_MAX);
    CHECK_EQ(TP_WIRE_BEACON_LEN, 5);
    CHECK_EQ(TP_WIRE_OWNER_LEN(1), 16);
    CHECK_EQ(TP_WIRE_OWNER_LEN(2), 27);
    CHECK_EQ(TP_WIRE_REQUEST_LEN, 14);
    CHECK_EQ(TP_WIRE_REPLY_LEN, 20);
    CHECK_EQ(TP_WIRE_REFUSAL_LEN, 10);
    CHECK_EQ(tp_wire_reply_type(TP_REPLY_OK), TP_MSG_REPLY);
    CHECK_EQ(tp_wire_reply_type(TP_REPLY_NO_EXIT), TP_MSG_REFUSAL);
    CHECK_EQ(tp_wire_channel(TP_MSG_BEACON), TP_CHAN_IR);
    CHECK_EQ(tp_wire_channel(TP_MSG_REPLY), TP_CHAN_RADIO);
}

/* encode -> decode gives the same message; every shorter and longer
 * length is refused with the right reason. */
static void roundtrip_and_lengths(tp_msg m)
{
    uint8_t buf[64];
    tp_msg d;
    size_t len = tp_wire_encode(&m, buf, TP_RADIO_PAYLOAD_MAX), l;
    uint8_t chan = tp_wire_channel(m.type);
    size_t chan_max = chan == TP_CHAN_IR ? TP_IR_PAYLOAD_MAX : TP_RADIO_PAYLOAD_MAX;
    CHECK(len > 0);
    CHECK_EQ(tp_wire_decode(chan, buf, len, &d), TP_DROP_NONE);
    CHECK_EQ(d.type, m.type);
    {   /* decode(encode(decode(x))) == x */
        uint8_t again[64];
        CHECK_EQ(tp_wire_encode(&d, again, sizeof again), len);
        CHECK(memcmp(again, buf, len) == 0);
    }
    CHECK_EQ(tp_wire_decode(chan, buf, 0, &d), TP_DROP_TRUNCATED);
    for (l = 1; l < len; l++)
        CHECK_EQ(tp_wire_decode(chan, buf, l, &d), TP_DROP_TRUNCATED);
    memset(buf + len, 0, sizeof buf - len);
    for (l = len + 1; l <= 40; l++)
        CHECK_EQ(tp_wire_decode(chan, buf, l, &d), TP_DROP_OVERSIZED);
    CHECK(l > chan_max);
    /* the other channel */
    CHECK_EQ(tp_wire_decode(chan == TP_CHAN_IR ? TP_CHAN_RADIO : TP_CHAN_IR, buf, len, &d),
             chan == TP_CHAN_IR ? TP_DROP_WRONG_CHANNEL
                                : (len > TP_IR_PAYLOAD_MAX ? TP_DROP_OVERSIZED
                                                           : TP_DROP_WRONG_CHANNEL));
    /* no room */
    CHECK_EQ(tp_wire_encode(&m, buf, len - 1), 0);
}

static void test_roundtrips(void)
{
    tp_msg m;
    roundtrip_and_lengths(beacon(0, 0, 0));
    roundtrip_and_lengths(beacon(0xFFFE, 1, 255));
    m = owner2();
    roundtrip_and_lengths(m);
    m.u.owner.n = 1;
    roundtrip_and_lengths(m);
    m = request();
    roundtrip_and_lengths(m);
    m.u.request.arrived = 0;
    m.u.request.from = TP_TRI_NONE;
    m.u.request.since = 0;
    roundtrip_and_lengths(m);
    m = reply_ok();
    roundtrip_and_lengths(m);
    m.type = TP_MSG_REFUSAL;
    for (m.u.reply.status = 1; m.u.reply.status < TP_REPLY_STATUSES; m.u.reply.status++)
        roundtrip_and_lengths(m);
}

static tp_drop decode_mut(tp_msg m, size_t at, uint8_t value)
{
    uint8_t buf[32];
    tp_msg d;
    size_t len = tp_wire_encode(&m, buf, sizeof buf);
    buf[at] = value;
    return tp_wire_decode(tp_wire_channel(m.type), buf, len, &d);
}

static void test_field_rules(void)
{
    tp_msg m;
    uint8_t buf[32];
    /* unknown types: 0 and 6..255 */
    CHECK_EQ(decode_mut(beacon(1, 0, 0), 0, 0x00), TP_DROP_UNKNOWN_TYPE);
    CHECK_EQ(decode_mut(request(), 0, 0x06), TP_DROP_UNKNOWN_TYPE);
    CHECK_EQ(decode_mut(request(), 0, 0xFF), TP_DROP_UNKNOWN_TYPE);
    /* reserved bits */
    CHECK_EQ(decode_mut(beacon(1, 0, 0), 1, 0x01), TP_DROP_BAD_FIELD);
    CHECK_EQ(decode_mut(beacon(1, 0, 0), 1, 0x40), TP_DROP_BAD_FIELD);
    CHECK_EQ(decode_mut(request(), 1, 0x81), TP_DROP_BAD_FIELD);
    /* robot id NONE */
    CHECK_EQ(decode_mut(beacon(0xFF01, 0, 0), 3, 0xFF), TP_DROP_BAD_FIELD);
    /* owner: count 0 or 3 */
    CHECK_EQ(decode_mut(owner2(), 1, 0x00), TP_DROP_BAD_FIELD);
    CHECK_EQ(decode_mut(owner2(), 1, 0x03), TP_DROP_BAD_FIELD);
    /* owner: count 1 with the length of 2 records */
    CHECK_EQ(decode_mut(owner2(), 1, 0x01), TP_DROP_OVERSIZED);
    /* owner: triangle id NONE, corner NONE, a == b, a > b, corner == sender */
    m = owner2();
    m.u.owner.rec[0].tri = TP_TRI_NONE;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    CHECK_EQ(tp_wire_encode(&m, buf, sizeof buf), 0);
    m = owner2();
    m.u.owner.rec[1].b = TP_ROBOT_NONE;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    m = owner2();
    m.u.owner.rec[0].b = m.u.owner.rec[0].a;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    CHECK_EQ(decode_mut(owner2(), 5 + 3, 0x05), TP_DROP_BAD_FIELD); /* a = 0x0502 > b */
    m = owner2();
    m.u.owner.rec[0].a = m.u.owner.sender;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    /* owner: an age above the cap that is not "never" */
    CHECK_EQ(decode_mut(owner2(), 5 + 7, 0xC1), TP_DROP_BAD_FIELD);
    CHECK_EQ(decode_mut(owner2(), 5 + 7, 0xC0), TP_DROP_BAD_FIELD); /* 0xC005 */
    {
        tp_msg d;
        uint8_t b2[32];
        size_t len;
        m = owner2();
        m.u.owner.rec[0].age = TP_AGE_CAP;
        len = tp_wire_encode(&m, b2, sizeof b2);
        CHECK(len > 0);
        CHECK_EQ(tp_wire_decode(TP_CHAN_RADIO, b2, len, &d), TP_DROP_NONE);
        b2[5 + 8] = 0x01; /* TP_AGE_CAP + 1 */
        CHECK_EQ(tp_wire_decode(TP_CHAN_RADIO, b2, len, &d), TP_DROP_BAD_FIELD);
    }
    /* owner: the same triangle twice in one message */
    m = owner2();
    m.u.owner.rec[1].tri = m.u.owner.rec[0].tri;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    m = owner2();
    m.u.owner.rec[1].b = m.u.owner.rec[0].b;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    /* request rules */
    m = request();
    m.u.request.owner = m.u.request.patroller;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_FIELD);
    m = request();
    m.u.request.from = m.u.request.tri;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    m = request();
    m.u.request.arrived = 0; /* then from must be NONE and since 0 */
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_FIELD);
    m.u.request.from = TP_TRI_NONE;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_FIELD);
    m.u.request.since = 0;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_NONE);
    m.u.request.tri = TP_TRI_NONE;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    /* refusal status: 1..4 */
    m = reply_ok();
    m.type = TP_MSG_REFUSAL;
    m.u.reply.status = TP_REPLY_BUSY;
    CHECK_EQ(decode_mut(m, 9, 5), TP_DROP_BAD_FIELD);
    CHECK_EQ(decode_mut(m, 9, 0), TP_DROP_BAD_FIELD);
    CHECK_EQ(decode_mut(m, 9, 1), TP_DROP_NONE);
    /* reply rules */
    m = reply_ok();
    m.u.reply.next = m.u.reply.tri;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    m = reply_ok();
    m.u.reply.next_owner = 0x1111; /* not a corner of next */
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    m = reply_ok();
    m.u.reply.apex = m.u.reply.side_a;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    m = reply_ok();
    m.u.reply.side_a = 0x0043; /* > side_b */
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_FIELD);
    m = reply_ok();
    m.u.reply.apex = m.u.reply.owner;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_TRIANGLE);
    m = reply_ok();
    m.u.reply.owner = m.u.reply.patroller;
    CHECK_EQ(tp_wire_check(&m), TP_DROP_BAD_FIELD);
    /* a refusal is 10 bytes: the reply's length is oversized for it */
    CHECK_EQ(decode_mut(reply_ok(), 0, TP_MSG_REFUSAL), TP_DROP_OVERSIZED);
    /* null buffer */
    CHECK_EQ(tp_wire_decode(TP_CHAN_RADIO, NULL, 5, &m), TP_DROP_TRUNCATED);
    /* oversized for the channel before anything else */
    memset(buf, 0x01, sizeof buf);
    CHECK_EQ(tp_wire_decode(TP_CHAN_IR, buf, 7, &m), TP_DROP_OVERSIZED);
    CHECK_EQ(tp_wire_decode(TP_CHAN_RADIO, buf, 31, &m), TP_DROP_OVERSIZED);
    /* an owner message of 1 byte: truncated, not a bad count */
    buf[0] = TP_MSG_OWNER;
    CHECK_EQ(tp_wire_decode(TP_CHAN_RADIO, buf, 1, &m), TP_DROP_TRUNCATED);
}

/* Every byte value at every position of every message: the decoder either
 * refuses or returns a message that re-encodes to the same bytes. */
static void test_exhaustive_single_byte(void)
{
    tp_msg ms[5];
    int k;
    ms[0] = beacon(0x0102, 0, 9);
    ms[1] = owner2();
    ms[2] = request();
    ms[3] = reply_ok();
    ms[4] = reply_ok();
    ms[4].type = TP_MSG_REFUSAL;
    ms[4].u.reply.status = TP_REPLY_NOT_OWNER;
    for (k = 0; k < 5; k++) {
        uint8_t buf[32], again[32];
        size_t len = tp_wire_encode(&ms[k], buf, sizeof buf), at;
        for (at = 0; at < len; at++) {
            int v;
            for (v = 0; v < 256; v++) {
                uint8_t mut[32];
                tp_msg d;
                memcpy(mut, buf, len);
                mut[at] = (uint8_t)v;
                if (tp_wire_decode(tp_wire_channel(ms[k].type), mut, len, &d) == TP_DROP_NONE) {
                    CHECK_EQ(tp_wire_encode(&d, again, sizeof again), len);
                    CHECK(memcmp(again, mut, len) == 0);
                }
            }
        }
    }
}

/* The radio's own decoders say what tp_wire_decode says: for OWNER
 * messages (tp_wire_decode_owner) every byte value at every position of
 * the one- and two-record messages, every length, records that break each
 * rule and random bytes; for beacons (tp_wire_decode_beacon, inline) every
 * value of every byte and every length. */
static tp_drop same_as_generic_owner(const uint8_t *buf, size_t len)
{
    tp_msg m;
    tp_owner_msg o;
    const tp_drop want = tp_wire_decode(TP_CHAN_RADIO, buf, len, &m);
    CHECK_EQ(tp_wire_decode_owner(buf, len, &o), want);
    if (want == TP_DROP_NONE) {
        int i;
        CHECK_EQ(o.sender, m.u.owner.sender);
        CHECK_EQ(o.ver, m.u.owner.ver);
        CHECK_EQ(o.n, m.u.owner.n);
        for (i = 0; i < o.n && i < TP_WIRE_OWNER_RECS_MAX; i++)
            CHECK(memcmp(&o.rec[i], &m.u.owner.rec[i], sizeof o.rec[i]) == 0);
    }
    return want;
}

static void test_own_decoders_agree(void)
{
    tp_msg two = owner2(), one = owner2();
    uint8_t buf[64];
    uint32_t rng = 4242u;
    size_t len, at, cut;
    int v, k, drops[TP_DROP_COUNT] = {0};
    one.u.owner.n = 1;
    for (k = 0; k < 2; k++) {
        const tp_msg *m = k ? &two : &one;
        const size_t n = tp_wire_encode(m, buf, sizeof buf);
        CHECK(n > 0);
        for (at = 0; at < n; at++)
            for (v = 0; v < 256; v++) {
                uint8_t mut[64];
                memcpy(mut, buf, n);
                mut[at] = (uint8_t)v;
                if (mut[0] == TP_MSG_OWNER)
                    drops[same_as_generic_owner(mut, n)]++;
            }
        for (cut = 1; cut <= 31; cut++) /* every length: the bytes, then zeros */
            same_as_generic_owner(buf, cut);
    }
    for (k = 0; k < 200000; k++) { /* random records, ids from a few values */
        static const uint16_t ids[] = {0, 1, 2, 0x1234, 0xFFFE, 0xFFFF};
        static const uint32_t tris[] = {0, 1, 0xFFFFFE, 0xFFFFFF};
        static const uint16_t ages[] = {0, 5, TP_AGE_CAP, TP_AGE_CAP + 1, 0xFFFE, TP_AGE_NEVER};
        int i;
        rng = rng * 1103515245u + 12345u;
        len = 1 + (rng >> 8) % 30;
        buf[0] = TP_MSG_OWNER;
        buf[1] = (uint8_t)((rng >> 20) % 4);
        for (i = 2; i < 31; i += 2) {
            rng = rng * 1103515245u + 12345u;
            buf[i] = (uint8_t)(ids[(rng >> 10) % 6] >> 8);
            buf[i + 1] = (uint8_t)ids[(rng >> 10) % 6];
        }
        for (i = 0; i < 2; i++) {
            uint8_t *p = buf + TP_WIRE_OWNER_HDR_LEN + TP_WIRE_OWNER_REC_LEN * i;
            rng = rng * 1103515245u + 12345u;
            if ((rng >> 16) & 1) {
                const uint32_t t = tris[(rng >> 17) % 4];
                p[0] = (uint8_t)(t >> 16);
                p[1] = (uint8_t)(t >> 8);
                p[2] = (uint8_t)t;
            }
            if ((rng >> 20) & 1) {
                const uint16_t a = ages[(rng >> 21) % 6];
                p[7] = (uint8_t)(a >> 8);
                p[8] = (uint8_t)a;
            }
        }
        if ((rng >> 25) & 1) { /* a length that fits the count */
            if (buf[1] >= 1 && buf[1] <= 2)
                len = (size_t)TP_WIRE_OWNER_LEN(buf[1]);
        }
        drops[same_as_generic_owner(buf, len)]++;
    }
    same_as_generic_owner(NULL, 0);
    same_as_generic_owner(buf, 0);
    /* the inputs reached every verdict a message of type OWNER can get */
    CHECK(drops[TP_DROP_NONE] > 1000 && drops[TP_DROP_TRUNCATED] > 0 &&
          drops[TP_DROP_OVERSIZED] > 0 && drops[TP_DROP_BAD_FIELD] > 1000 &&
          drops[TP_DROP_BAD_TRIANGLE] > 1000);
    /* beacons: inline decoder and generic one agree, every byte, every length */
    {
        const tp_msg b = beacon(0x0102, 1, 9);
        const size_t n = tp_wire_encode(&b, buf, sizeof buf);
        for (at = 0; at < n; at++)
            for (v = 0; v < 256; v++) {
                uint8_t mut[8];
                tp_msg d;
                tp_beacon e;
                tp_drop want;
                memcpy(mut, buf, n);
                mut[at] = (uint8_t)v;
                for (len = 0; len <= 7; len++) {
                    want = tp_wire_decode(TP_CHAN_IR, mut, len, &d);
                    CHECK_EQ(tp_wire_decode_beacon(mut, len, &e), want);
                    if (want == TP_DROP_NONE)
                        CHECK(e.id == d.u.beacon.id && e.role == d.u.beacon.role &&
                              e.ver == d.u.beacon.ver);
                    if (want != TP_DROP_NONE)
                        CHECK(tp_wire_beacon_drop(mut, len) == want);
                }
            }
        {
            tp_beacon e;
            CHECK_EQ(tp_wire_decode_beacon(NULL, 5, &e), TP_DROP_TRUNCATED);
        }
    }
}

int main(void)
{
    RUN(test_golden_bytes);
    RUN(test_sizes_fit_channels);
    RUN(test_roundtrips);
    RUN(test_field_rules);
    RUN(test_exhaustive_single_byte);
    RUN(test_own_decoders_agree);
    return check_report("test_wire");
}
