/* Unit tests of the log records, the logger and the CAN mapping
 * (firmware/log/src: logcodec.c, logger.c, lognode.c, logcan.c), under ASan and UBSan. */
#include <string.h>

#include "check.h"
#include "tripatrol/frame.h"
#include "tripatrol/logcan.h"
#include "tripatrol/logrec.h"
#include "tripatrol/node.h"
#include "tripatrol/wire.h"
#include "logcan_reasm.h" /* the host halves of the protocol */
#include "tripatrol/logcodec.h"

static void round_trip(const tp_log_rec *r, size_t want_len)
{
    uint8_t buf[TP_LOG_MAX_LEN + 8];
    tp_log_rec back;
    size_t n = tp_log_encode(r, buf, sizeof buf);
    CHECK_EQ(n, want_len);
    CHECK_EQ(tp_log_len(r), want_len);
    CHECK_EQ(tp_log_decode(buf, n, &back), TP_LOG_OK);
    CHECK_EQ(back.type, r->type);
    CHECK_EQ(back.robot, r->robot);
    CHECK_EQ(back.round, r->round);
    CHECK_EQ(back.seq, r->seq);
    /* one byte less or more is refused (a text is as long as it is,
     * up to the record's maximum) */
    if (r->type != TP_LOG_TEXT) {
        CHECK(tp_log_decode(buf, n - 1, &back) != TP_LOG_OK);
        buf[n] = 0;
        CHECK(tp_log_decode(buf, n + 1, &back) != TP_LOG_OK);
    } else if (n == TP_LOG_MAX_LEN) {
        CHECK_EQ(tp_log_decode(buf, n + 1, &back), TP_LOG_ELONG);
    }
    /* no room: nothing encoded */
    CHECK_EQ(tp_log_encode(r, buf, n - 1), 0);
}

static void test_golden_event(void)
{
    /* records.json, event example 0 */
    static const uint8_t want[] = {0x02, 0x00, 0x03, 0x12, 0x34, 0x11, 0x01, 0x02, 0x00, 0x28,
                                   0x12, 0x34, 0x56, 0xff, 0xff, 0xff};
    tp_log_rec r, back;
    uint8_t buf[32];
    memset(&r, 0, sizeof r);
    r.type = TP_LOG_EVENT;
    r.robot = 3;
    r.round = 0x1234;
    r.seq = 17;
    r.u.event.kind = TP_EV_DECISION;
    r.u.event.arg = 2;
    r.u.event.subject = 40;
    r.u.event.tri = 0x123456;
    r.u.event.tri2 = TP_TRI_NONE;
    CHECK_EQ(tp_log_encode(&r, buf, sizeof buf), sizeof want);
    CHECK(memcmp(buf, want, sizeof want) == 0);
    CHECK_EQ(tp_log_decode(want, sizeof want, &back), TP_LOG_OK);
    CHECK_EQ(back.u.event.tri, 0x123456);
    CHECK_EQ(back.u.event.subject, 40);
    round_trip(&r, TP_LOG_EVENT_LEN);
}

static void test_every_type_round_trips(void)
{
    tp_log_rec r;
    int i;
    memset(&r, 0, sizeof r);
    r.robot = 65534;
    r.round = 65535;
    r.seq = 255;
    r.type = TP_LOG_HELLO;
    r.u.hello.hash = TP_PROTO_HASH;
    round_trip(&r, TP_LOG_HELLO_LEN);
    r.type = TP_LOG_ACK;
    round_trip(&r, TP_LOG_ACK_LEN);

    memset(&r.u, 0, sizeof r.u);
    r.type = TP_LOG_ROUND;
    round_trip(&r, TP_LOG_ROUND_LEN(0, 0));
    r.u.round.n_nbr = TP_LOG_ROUND_NBR_MAX;
    r.u.round.n_owned = TP_LOG_ROUND_OWNED_MAX;
    for (i = 0; i < TP_LOG_ROUND_OWNED_MAX; i++) {
        r.u.round.owned[i].tri = 0xFFFFFF;
        r.u.round.owned[i].edge_never = 7;
    }
    round_trip(&r, TP_LOG_ROUND_LEN(TP_LOG_ROUND_NBR_MAX, TP_LOG_ROUND_OWNED_MAX));
    CHECK(TP_LOG_ROUND_LEN(TP_LOG_ROUND_NBR_MAX, TP_LOG_ROUND_OWNED_MAX) <= TP_LOG_MAX_LEN);

    memset(&r.u, 0, sizeof r.u);
    r.type = TP_LOG_DROPS;
    r.u.drops.n = TP_LOG_DROPS_COUNT_MAX;
    r.u.drops.count[15] = 0xFFFFFFFFu;
    round_trip(&r, TP_LOG_DROPS_LEN(TP_LOG_DROPS_COUNT_MAX));

    memset(&r.u, 0, sizeof r.u);
    r.type = TP_LOG_TEXT;
    r.u.text.text_len = TP_LOG_TEXT_TEXT_MAX;
    memset(r.u.text.text, 'a', TP_LOG_TEXT_TEXT_MAX);
    round_trip(&r, TP_LOG_MAX_LEN);
}

static void test_rules_are_enforced_both_ways(void)
{
    tp_log_rec r, back;
    uint8_t buf[TP_LOG_MAX_LEN];
    size_t n;
    memset(&r, 0, sizeof r);
    r.type = TP_LOG_ROUND;
    r.robot = 1;
    r.u.round.n_nbr = TP_LOG_ROUND_NBR_MAX + 1;
    CHECK_EQ(tp_log_encode(&r, buf, sizeof buf), 0);
    r.u.round.n_nbr = 0;
    r.u.round.reserved = 1;
    CHECK_EQ(tp_log_encode(&r, buf, sizeof buf), 0);
    r.u.round.reserved = 0;
    r.u.round.cur = 0x1000000u;
    CHECK_EQ(tp_log_encode(&r, buf, sizeof buf), 0);
    r.u.round.cur = 0;
    n = tp_log_encode(&r, buf, sizeof buf);
    CHECK_EQ(n, TP_LOG_ROUND_LEN(0, 0));
    buf[6] |= 1; /* reserved flag bit */
    CHECK_EQ(tp_log_decode(buf, n, &back), TP_LOG_EFIELD);
    buf[6] &= 0xFE;
    buf[11] = TP_LOG_ROUND_NBR_MAX + 1; /* n_nbr */
    CHECK_EQ(tp_log_decode(buf, n, &back), TP_LOG_EFIELD);
    r.robot = TP_ROBOT_NONE;
    CHECK_EQ(tp_log_encode(&r, buf, sizeof buf), 0);
    r.type = 77;
    r.robot = 1;
    CHECK_EQ(tp_log_encode(&r, buf, sizeof buf), 0);
    buf[0] = 77;
    CHECK_EQ(tp_log_decode(buf, 10, &back), TP_LOG_ETYPE);
    CHECK_EQ(tp_log_decode(buf, 5, &back), TP_LOG_ESHORT);
    CHECK_EQ(tp_log_decode(0, 0, &back), TP_LOG_ESHORT);
}

static void test_commands(void)
{
    tp_log_cmd c, back;
    uint8_t buf[16];
    memset(&c, 0, sizeof c);
    c.type = TP_LOG_CMD_SET_LOG;
    c.robot = 5;
    c.token = 200;
    c.u.set_log.event = 1;
    c.u.set_log.drops = 1;
    c.u.set_log.text = 1;
    c.u.set_log.round_period = 1;
    c.u.set_log.drops_period = 10;
    CHECK_EQ(tp_log_cmd_encode(&c, buf, sizeof buf), TP_LOG_SET_LOG_LEN);
    CHECK_EQ(buf[4], 0xB0);
    CHECK_EQ(tp_log_cmd_decode(buf, TP_LOG_SET_LOG_LEN, &back), TP_LOG_OK);
    CHECK_EQ(back.u.set_log.drops_period, 10);
    CHECK_EQ(back.u.set_log.round, 0);
    buf[4] |= 1;
    CHECK_EQ(tp_log_cmd_decode(buf, TP_LOG_SET_LOG_LEN, &back), TP_LOG_EFIELD);
    CHECK_EQ(tp_log_cmd_decode(buf, 3, &back), TP_LOG_ESHORT);
    c.type = TP_LOG_CMD_PING;
    CHECK_EQ(tp_log_cmd_encode(&c, buf, sizeof buf), TP_LOG_PING_LEN);
    c.type = TP_LOG_HELLO; /* a record type is no command */
    CHECK_EQ(tp_log_cmd_encode(&c, buf, sizeof buf), 0);
}

static size_t pop_all(tp_logger *l, tp_log_rec *out, int max)
{
    uint8_t rec[TP_LOG_MAX_LEN];
    size_t n, k = 0;
    while ((n = tp_logger_pop(l, rec, sizeof rec)) > 0) {
        if ((int)k < max) {
            CHECK_EQ(tp_log_decode(rec, n, &out[k]), TP_LOG_OK);
        }
        k++;
    }
    return k;
}

static void test_logger_ring_loses_and_counts(void)
{
    static tp_logger l;
    tp_log_rec recs[4];
    int i, ok = 0, lost = 0;
    uint8_t seq_before;
    tp_logger_init(&l, 9, TP_ROLE_MAPPING, 500);
    /* 250-byte records: 251 bytes each in the ring */
    for (i = 0; i < 10; i++) {
        char text[TP_LOG_TEXT_TEXT_MAX];
        memset(text, 'x', sizeof text);
        if (tp_logger_text(&l, (tp_time)i, TP_LOG_INFO, text, sizeof text) == 0)
            ok++;
        else
            lost++;
    }
    CHECK_EQ(ok, TP_LOG_RING / 251);
    CHECK_EQ(lost, 10 - ok);
    CHECK_EQ(l.lost, (uint32_t)lost);
    seq_before = l.seq;
    CHECK_EQ(seq_before, 10); /* lost records used up their numbers */
    CHECK_EQ(pop_all(&l, recs, 4), (size_t)ok);
    CHECK_EQ(recs[0].seq, 0);
    CHECK_EQ(recs[1].seq, 1);
    CHECK_EQ(recs[0].robot, 9);
    CHECK_EQ(recs[0].u.text.text_len, TP_LOG_TEXT_TEXT_MAX);
    CHECK_EQ(l.used, 0);
    /* and it wraps around the ring cleanly */
    for (i = 0; i < 50; i++) {
        CHECK_EQ(tp_logger_text(&l, 1, TP_LOG_INFO, "hello", 5), 0);
        CHECK_EQ(pop_all(&l, recs, 1), 1);
        CHECK_EQ(recs[0].u.text.text_len, 5);
        CHECK(memcmp(recs[0].u.text.text, "hello", 5) == 0);
    }
}

static void test_logger_frames_and_can(void)
{
    static tp_logger l;
    uint8_t wire[TP_FRAME_MAX_WIRE], rec[TP_FRAME_MAX_RECORD], small[8];
    tp_can_frame fr[TP_CAN_MAX_FRAMES];
    tp_frame_decoder d;
    tp_log_rec back;
    size_t n, i;
    int got = -1, k;
    tp_logger_init(&l, 4, TP_ROLE_MAPPING, 500);
    CHECK_EQ(tp_logger_hello(&l, 7), 0);
    CHECK_EQ(tp_logger_pop_frame(&l, small, sizeof small), 0); /* no room: stays queued */
    CHECK_EQ(l.count, 1);
    n = tp_logger_pop_frame(&l, wire, sizeof wire);
    CHECK(n > 0);
    tp_frame_decoder_init(&d);
    for (i = 0; i < n; i++) {
        int r = tp_frame_decoder_feed(&d, wire[i], rec);
        if (r >= 0)
            got = r;
    }
    CHECK_EQ(got, TP_LOG_HELLO_LEN);
    CHECK_EQ(tp_log_decode(rec, (size_t)got, &back), TP_LOG_OK);
    CHECK_EQ(back.u.hello.hash, TP_PROTO_HASH);
    CHECK_EQ(back.u.hello.version, TP_PROTO_VERSION);
    CHECK_EQ(back.u.hello.nbr_max, TP_NBR_MAX);
    CHECK_EQ(back.round, 7);

    CHECK_EQ(tp_logger_text(&l, 8, TP_LOG_WARN, "0123456789abcdefghij", 20), 0);
    k = tp_logger_pop_can(&l, fr, TP_CAN_MAX_FRAMES);
    CHECK_EQ(k, tp_can_frames_for(TP_LOG_TEXT_LEN(20)));
    CHECK_EQ(k, 4); /* payload 24: 7 + 8 + 8 + 1 */
    CHECK_EQ(fr[0].id, tp_can_id(TP_LOG_TEXT, TP_CAN_FIRST, 0, 4));
    CHECK_EQ(fr[3].dlc, 1);
    CHECK_EQ(l.count, 0);
}

static void test_can_reassembly(void)
{
    static tp_can_slot slots[2];
    tp_can_reasm ra;
    tp_can_frame fa[TP_CAN_MAX_FRAMES], fb[TP_CAN_MAX_FRAMES];
    uint8_t a[TP_FRAME_MAX_RECORD], b[40], out[TP_FRAME_MAX_RECORD];
    int na, nb, i, r, done = 0;
    for (i = 0; i < (int)sizeof a; i++)
        a[i] = (uint8_t)(i * 7);
    a[0] = TP_LOG_TEXT;
    a[1] = 0;
    a[2] = 1;
    memset(b, 0x5A, sizeof b);
    b[0] = TP_LOG_ROUND;
    b[1] = 0;
    b[2] = 2;
    na = tp_can_segment(a, sizeof a, fa, TP_CAN_MAX_FRAMES);
    nb = tp_can_segment(b, sizeof b, fb, TP_CAN_MAX_FRAMES);
    CHECK_EQ(na, TP_CAN_MAX_FRAMES);
    CHECK_EQ(nb, 5); /* payload 37: 7 + 8 + 8 + 8 + 6 */
    CHECK_EQ(tp_can_segment(a, sizeof a, fa, TP_CAN_MAX_FRAMES - 1), 0);
    tp_can_reasm_init(&ra, slots, 2);
    /* interleaved records of two robots */
    for (i = 0; i < na || i < nb; i++) {
        if (i < na) {
            r = tp_can_reasm_feed(&ra, fa[i].id, 1, fa[i].data, fa[i].dlc, out);
            if (r >= 0) {
                CHECK_EQ(r, (int)sizeof a);
                CHECK(memcmp(out, a, sizeof a) == 0);
                done++;
            }
        }
        if (i < nb) {
            r = tp_can_reasm_feed(&ra, fb[i].id, 1, fb[i].data, fb[i].dlc, out);
            if (r >= 0) {
                CHECK_EQ(r, (int)sizeof b);
                CHECK(memcmp(out, b, sizeof b) == 0);
                done++;
            }
        }
    }
    CHECK_EQ(done, 2);
    /* a lost frame drops that record only */
    for (i = 0; i < nb; i++)
        if (i != 2)
            CHECK_EQ(tp_can_reasm_feed(&ra, fb[i].id, 1, fb[i].data, fb[i].dlc, out), -1);
    CHECK_EQ(ra.dropped[TP_CAN_DROP_SEQUENCE], 1);
    CHECK_EQ(ra.dropped[TP_CAN_DROP_ORPHAN], 1);
    /* standard frames are foreign */
    CHECK_EQ(tp_can_reasm_feed(&ra, 0x123, 0, b, 8, out), -1);
    CHECK_EQ(ra.dropped[TP_CAN_DROP_FOREIGN], 1);
    /* a cut record is counted at flush */
    CHECK_EQ(tp_can_reasm_feed(&ra, fb[0].id, 1, fb[0].data, fb[0].dlc, out), -1);
    CHECK_EQ(tp_can_reasm_flush(&ra), 1);
    CHECK_EQ(ra.dropped[TP_CAN_DROP_INCOMPLETE], 1);
    /* a short record is one SINGLE frame */
    CHECK_EQ(tp_can_segment(b, 11, fb, 1), 1);
    CHECK_EQ(fb[0].dlc, 8);
    CHECK_EQ(tp_can_reasm_feed(&ra, fb[0].id, 1, fb[0].data, fb[0].dlc, out), 11);
    CHECK_EQ(ra.records, 3);
}

static void beacon(uint8_t *buf, size_t cap, tp_robot_id id, uint8_t *len)
{
    tp_msg m;
    memset(&m, 0, sizeof m);
    m.type = TP_MSG_BEACON;
    m.u.beacon.id = id;
    m.u.beacon.role = TP_ROLE_MAPPING;
    *len = (uint8_t)tp_wire_encode(&m, buf, cap);
}

static void test_node_events_and_summary(void)
{
    static tp_node node;
    static tp_logger lg;
    static tp_outbox out;
    tp_node_cfg cfg;
    uint8_t b2[8], b3[8], l2, l3;
    tp_rx rx[2];
    tp_inbox in;
    tp_log_rec recs[16];
    size_t n, i;
    int found = 0, rounds = 0, hello = 0;

    tp_logger_init(&lg, 1, TP_ROLE_MAPPING, 500);
    tp_node_cfg_default(&cfg, 1, TP_ROLE_MAPPING);
    cfg.events.event = tp_logger_on_event;
    cfg.events.ctx = &lg;
    CHECK_EQ(tp_node_init(&node, &cfg), TP_NODE_OK);
    CHECK_EQ(tp_node_add_owned_triangle(&node, 5, 1, 2, 3), TP_NODE_OK);
    beacon(b2, sizeof b2, 2, &l2);
    beacon(b3, sizeof b3, 3, &l3);
    rx[0].data = b2;
    rx[0].len = l2;
    rx[0].chan = TP_CHAN_IR;
    rx[0].bearing = 10;
    rx[1].data = b3;
    rx[1].len = l3;
    rx[1].chan = TP_CHAN_IR;
    rx[1].bearing = 90;
    in.rx = rx;
    in.n = 2;
    in.moved = 0;
    tp_node_step(&node, &in, &out);
    tp_logger_end_round(&lg, &node);
    n = pop_all(&lg, recs, 16);
    CHECK(n >= 3);
    for (i = 0; i < n && i < 16; i++) {
        CHECK_EQ(recs[i].robot, 1);
        CHECK_EQ(recs[i].round, tp_node_now(&node));
        CHECK_EQ(recs[i].seq, (uint8_t)i);
        if (recs[i].type == TP_LOG_EVENT && recs[i].u.event.kind == TP_EV_NBR_FOUND)
            found++;
        if (recs[i].type == TP_LOG_HELLO)
            hello++;
        if (recs[i].type == TP_LOG_ROUND) {
            const tp_log_round *o = &recs[i].u.round;
            rounds++;
            CHECK_EQ(o->role, TP_ROLE_MAPPING);
            CHECK_EQ(o->n_nbr, 2);
            CHECK_EQ(o->n_owned, 1);
            CHECK_EQ(o->owned[0].tri, 5);
            CHECK_EQ(o->owned[0].valid, 1);
            CHECK_EQ(o->owned[0].never, 1);
            CHECK_EQ(o->owned[0].age, TP_AGE_NEVER);
            CHECK_EQ(o->owned[0].edge_never, 7);
        }
    }
    CHECK_EQ(found, 2);
    CHECK_EQ(rounds, 1);
    CHECK_EQ(hello, 0); /* round 1 is no multiple of the HELLO period */

    /* silence: the neighbours are lost after the timeout, with events */
    for (i = 0; i < 6; i++) {
        tp_node_step(&node, 0, &out);
        tp_logger_end_round(&lg, &node);
    }
    found = 0;
    n = pop_all(&lg, recs, 16);
    for (i = 0; i < n && i < 16; i++)
        if (recs[i].type == TP_LOG_EVENT && recs[i].u.event.kind == TP_EV_NBR_LOST)
            found++;
    CHECK_EQ(found, 2);
}

static void test_logger_commands(void)
{
    static tp_logger l;
    tp_log_cmd c;
    tp_log_rec recs[4];
    uint8_t buf[16];
    size_t n;
    tp_logger_init(&l, 5, TP_ROLE_MAPPING, 500);
    memset(&c, 0, sizeof c);
    c.type = TP_LOG_CMD_SET_LOG;
    c.robot = 5;
    c.token = 42;
    c.u.set_log.round_period = 3;
    n = tp_log_cmd_encode(&c, buf, sizeof buf);
    CHECK_EQ(tp_logger_command(&l, 9, buf, n), TP_LOG_OK);
    CHECK_EQ(l.en_event, 0);
    CHECK_EQ(l.round_period, 3);
    CHECK_EQ(pop_all(&l, recs, 4), 1);
    CHECK_EQ(recs[0].type, TP_LOG_ACK);
    CHECK_EQ(recs[0].u.ack.token, 42);
    CHECK_EQ(recs[0].u.ack.status, TP_LOG_ACK_OK);
    /* not for us */
    c.robot = 6;
    n = tp_log_cmd_encode(&c, buf, sizeof buf);
    CHECK_EQ(tp_logger_command(&l, 9, buf, n), TP_LOG_ENOTUS);
    CHECK_EQ(l.count, 0);
    /* broadcast HELLO request: HELLO then ACK */
    c.type = TP_LOG_CMD_HELLO_REQ;
    c.robot = TP_ROBOT_NONE;
    n = tp_log_cmd_encode(&c, buf, sizeof buf);
    CHECK_EQ(tp_logger_command(&l, 9, buf, n), TP_LOG_OK);
    CHECK_EQ(pop_all(&l, recs, 4), 2);
    CHECK_EQ(recs[0].type, TP_LOG_HELLO);
    CHECK_EQ(recs[1].type, TP_LOG_ACK);
    /* unknown command: answered as unknown */
    buf[0] = 60;
    CHECK_EQ(tp_logger_command(&l, 9, buf, 4), TP_LOG_ETYPE);
    CHECK_EQ(pop_all(&l, recs, 4), 1);
    CHECK_EQ(recs[0].u.ack.status, TP_LOG_ACK_UNKNOWN);
    /* too short to have a header: nobody to answer */
    CHECK_EQ(tp_logger_command(&l, 9, buf, 2), TP_LOG_ESHORT);
    CHECK_EQ(l.count, 0);
}

/* A command of no bytes at all (NULL, any length) is refused without an
 * answer and changes nothing; the decoder leaves its output defined. */
static void test_null_command_refused(void)
{
    tp_logger lg;
    tp_log_cmd c;
    uint32_t queued;
    tp_logger_init(&lg, 3, TP_ROLE_MAPPING, 500);
    queued = lg.queued;
    memset(&c, 0xA5, sizeof c);
    CHECK_EQ(tp_log_cmd_decode(NULL, 8, &c), TP_LOG_ESHORT);
    CHECK_EQ(c.type, 0);
    CHECK_EQ(c.robot, 0);
    CHECK_EQ(tp_logger_command(&lg, 0, NULL, 8), TP_LOG_ESHORT);
    CHECK_EQ(lg.queued, queued); /* no ACK */
}

int main(void)
{
    RUN(test_null_command_refused);
    RUN(test_golden_event);
    RUN(test_every_type_round_trips);
    RUN(test_rules_are_enforced_both_ways);
    RUN(test_commands);
    RUN(test_logger_ring_loses_and_counts);
    RUN(test_logger_frames_and_can);
    RUN(test_can_reassembly);
    RUN(test_node_events_and_summary);
    RUN(test_logger_commands);
    return check_report("test_logrec");
}
