/* test_recorder.c - the emulator's recorder (host/csrc/recorder.h): a
 * recorded robot's chunk holds exactly the records its logger gives a
 * robot's own loop (snapshot parts drained between parts, the round's
 * black box, the end-of-round records), in order, each as an MCAP Message
 * record of the MCAP specification's layout with its index entry; a
 * silent robot takes no snapshot; a chunk without room blocks and loses
 * nothing; too small buffers are refused. */
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "recorder.h"

#define MAX_RECS 4096
#define CHUNK_CAP (64u * 1024u)

typedef struct twin {
    tp_node node;
    tp_logger log;
} twin;

static void twin_init(twin *t, uint8_t snap_period)
{
    tp_node_cfg c;
    tp_node_cfg_default(&c, 77, TP_ROLE_MAPPING);
    c.events.event = tp_logger_on_event;
    c.events.ctx = &t->log;
    CHECK_EQ(tp_node_init(&t->node, &c), TP_NODE_OK);
    tp_logger_init(&t->log, 77, TP_ROLE_MAPPING, 500);
    t->log.en_bbox = 1;
    t->log.snap_period = snap_period;
    t->log.bb_snapped = 0;
    tp_logger_hello(&t->log, tp_node_now(&t->node));
}

/* One round's step, with the black box around it. */
static void twin_step(twin *t)
{
    tp_inbox in;
    tp_outbox out;
    memset(&in, 0, sizeof in);
    tp_logger_bbox_input(&t->log, &t->node, &in);
    tp_node_step(&t->node, &in, &out);
    tp_logger_bbox_output(&t->log, &out);
}

typedef struct recs {
    int n;
    size_t len[MAX_RECS];
    uint8_t data[MAX_RECS][TP_LOG_MAX_LEN];
} recs;

static void pop_all(tp_logger *l, recs *r)
{
    while (r->n < MAX_RECS) {
        const size_t len = tp_logger_pop(l, r->data[r->n], TP_LOG_MAX_LEN);
        if (len == 0)
            return;
        r->len[r->n++] = len;
    }
}

/* The reference: a round as a robot's loop runs it (the snapshot due
 * first, its parts drained one by one), everything popped. */
static void reference_round(twin *t, recs *r)
{
    if (tp_logger_snap_due(&t->log, &t->node)) {
        unsigned k;
        const unsigned parts = tp_logger_snap_parts(&t->node);
        for (k = 0; k < parts; k++) {
            CHECK_EQ(tp_logger_snap_part(&t->log, &t->node, k), 0);
            pop_all(&t->log, r);
        }
        tp_logger_snap_done(&t->log);
    }
    twin_step(t);
    tp_logger_end_round(&t->log, &t->node);
    pop_all(&t->log, r);
}

static uint64_t le(const uint8_t *p, unsigned bytes)
{
    uint64_t v = 0;
    unsigned i;
    for (i = 0; i < bytes; i++)
        v |= (uint64_t)p[i] << (8u * i);
    return v;
}

/* The chunk's messages, checked against the MCAP layout and its index,
 * appended to r; *seq the sequence number the first must carry. */
static void parse_chunk(const tp_rec_bot *b, uint16_t channel, uint32_t *seq, recs *r, uint64_t t_lo,
                        uint64_t t_hi)
{
    uint32_t at = 0, k = 0;
    while (at < b->chunk_len) {
        const uint8_t *m = b->chunk + at;
        const uint64_t length = le(m + 1, 8);
        CHECK_EQ(m[0], 0x05);
        CHECK(length >= 22 && length - 22 <= TP_LOG_MAX_LEN && at + 9 + length <= b->chunk_len);
        CHECK_EQ(le(m + 9, 2), channel);
        CHECK_EQ(le(m + 11, 4), *seq);
        CHECK(le(m + 15, 8) >= t_lo && le(m + 15, 8) <= t_hi);
        CHECK_EQ(le(m + 23, 8), le(m + 15, 8)); /* publish time = log time */
        CHECK((k + 1) * TP_REC_INDEX_ENTRY <= b->index_len);
        CHECK_EQ(le(b->index + k * TP_REC_INDEX_ENTRY, 8), le(m + 15, 8));
        CHECK_EQ(le(b->index + k * TP_REC_INDEX_ENTRY + 8, 8), at);
        if (r->n < MAX_RECS && length >= 22 && length - 22 <= TP_LOG_MAX_LEN) {
            r->len[r->n] = (size_t)(length - 22);
            memcpy(r->data[r->n], m + 31, r->len[r->n]);
            r->n++;
        }
        at += (uint32_t)(9 + length);
        k++;
        (*seq)++;
    }
    CHECK_EQ(at, b->chunk_len);
    CHECK_EQ(k, b->messages);
    CHECK_EQ(k * TP_REC_INDEX_ENTRY, b->index_len);
    if (k > 0)
        CHECK(b->t_first >= t_lo && b->t_last <= t_hi && b->t_first <= b->t_last);
}

static int same_recs(const recs *a, const recs *b)
{
    int i;
    if (a->n != b->n)
        return 0;
    for (i = 0; i < a->n; i++)
        if (a->len[i] != b->len[i] || memcmp(a->data[i], b->data[i], a->len[i]) != 0)
            return 0;
    return 1;
}

static twin ta, tb;
static recs want, got;
static uint8_t chunk[CHUNK_CAP], index_buf[CHUNK_CAP];

static void test_chunks_hold_what_the_loop_pops(void)
{
    tp_rec_bot b;
    uint8_t flag = 9;
    uint32_t seq = 0;
    int round, chunks = 0, snaps = 0;
    twin_init(&ta, 3);
    twin_init(&tb, 3);
    want.n = got.n = 0;
    CHECK_EQ(tp_rec_bot_init(&b, &tb.log, &tb.node, NULL, 5, chunk, CHUNK_CAP, index_buf,
                             tp_rec_index_cap(CHUNK_CAP)), 0);
    for (round = 0; round < 400; round++) {
        const uint64_t t = 1000000000ull + (uint64_t)round * 500000000ull;
        int flagged;
        snaps += tp_logger_snap_due(&ta.log, &ta.node);
        reference_round(&ta, &want);
        CHECK_EQ(tp_rec_before(&b, 1, t, &flag), 0);
        CHECK_EQ(flag, 0);
        twin_step(&tb);
        flagged = tp_rec_after(&b, 1, t, 8192, &flag);
        CHECK_EQ(tb.log.count, 0); /* the ring emptied */
        if (flagged) {
            CHECK_EQ(flag, TP_REC_FULL);
            CHECK(b.chunk_len >= 8192);
            parse_chunk(&b, 5, &seq, &got, 1000000000ull, t);
            tp_rec_clear(&b);
            chunks++;
        } else {
            CHECK_EQ(flag, 0);
            CHECK(b.chunk_len < 8192);
        }
    }
    parse_chunk(&b, 5, &seq, &got, 1000000000ull, ~0ull);
    CHECK(chunks >= 3 && snaps >= 100);
    CHECK(want.n > 1000);
    CHECK(same_recs(&want, &got));
    CHECK_EQ(b.taken, (uint32_t)want.n);
    CHECK_EQ(b.seq, (uint32_t)want.n);
    CHECK_EQ(tb.log.lost, 0);
}

static void test_a_silent_robot_takes_no_snapshot(void)
{
    tp_rec_bot b;
    uint8_t alive = 0, flag;
    uint32_t seq = 0;
    twin_init(&tb, 1);
    got.n = 0;
    CHECK_EQ(tp_rec_bot_init(&b, &tb.log, &tb.node, &alive, 1, chunk, CHUNK_CAP, index_buf,
                             tp_rec_index_cap(CHUNK_CAP)), 0);
    CHECK_EQ(tp_rec_before(&b, 1, 7, &flag), 0);
    CHECK_EQ(b.messages, 0); /* nothing taken before its round */
    CHECK_EQ(tb.log.snap_seq, 0);
    alive = 1;
    CHECK_EQ(tp_rec_before(&b, 1, 7, &flag), 0);
    CHECK_EQ(tb.log.snap_seq, 1); /* its snapshot now */
    parse_chunk(&b, 1, &seq, &got, 7, 7);
    CHECK(got.n >= 2 && got.data[0][0] == TP_LOG_HELLO && got.data[got.n - 1][0] == TP_LOG_SNAP);
}

static void test_a_full_chunk_blocks_and_loses_nothing(void)
{
    tp_rec_bot b;
    uint8_t flag = 0;
    uint32_t seq = 0, cap = TP_REC_ROOM;
    int round, blocked = 0, refused = 0;
    twin_init(&ta, 50);
    twin_init(&tb, 50);
    want.n = got.n = 0;
    CHECK_EQ(tp_rec_bot_init(&b, &tb.log, &tb.node, NULL, 1, chunk, cap, index_buf, tp_rec_index_cap(cap)), 0);
    for (round = 0; round < 300; round++) {
        const uint64_t t = (uint64_t)round;
        reference_round(&ta, &want);
        if (tp_rec_before(&b, 1, t, &flag) != 0) {
            CHECK_EQ(flag, TP_REC_BLOCKED);
            CHECK_EQ(tb.log.snap_seq, ta.log.snap_seq - 1); /* not begun */
            parse_chunk(&b, 1, &seq, &got, 0, t);
            tp_rec_clear(&b);
            refused++;
            CHECK_EQ(tp_rec_before(&b, 1, t, &flag), 0);
        }
        twin_step(&tb);
        /* `full` past the capacity: only a chunk without room is flagged */
        if (tp_rec_after(&b, 1, t, cap + 1, &flag) != 0) {
            CHECK_EQ(flag, TP_REC_BLOCKED);
            CHECK(tb.log.count > 0); /* what did not fit waits in the ring */
            parse_chunk(&b, 1, &seq, &got, 0, t);
            tp_rec_clear(&b);
            CHECK_EQ(tp_rec_take(&b, t), 0);
            CHECK_EQ(tb.log.count, 0);
            blocked++;
        }
    }
    parse_chunk(&b, 1, &seq, &got, 0, ~0ull);
    CHECK(blocked > 0 && refused > 0);
    CHECK(same_recs(&want, &got));
    CHECK_EQ(tb.log.lost, 0);
}

static void test_small_buffers_are_refused(void)
{
    tp_rec_bot b;
    twin_init(&tb, 1);
    CHECK_EQ(tp_rec_bot_init(&b, &tb.log, &tb.node, NULL, 1, chunk, TP_REC_ROOM - 1, index_buf,
                             tp_rec_index_cap(CHUNK_CAP)), -1);
    CHECK_EQ(tp_rec_bot_init(&b, &tb.log, &tb.node, NULL, 1, chunk, CHUNK_CAP, index_buf,
                             tp_rec_index_cap(CHUNK_CAP) - 1), -1);
    CHECK_EQ(tp_rec_bot_init(&b, &tb.log, &tb.node, NULL, 1, chunk, TP_REC_ROOM, index_buf,
                             tp_rec_index_cap(TP_REC_ROOM)), 0);
    /* the index holds an entry for the most messages a chunk can hold */
    CHECK(tp_rec_index_cap(CHUNK_CAP) >= (CHUNK_CAP / (TP_REC_MSG_HEAD + TP_LOG_HDR_LEN)) * TP_REC_INDEX_ENTRY);
}

int main(void)
{
    RUN(test_chunks_hold_what_the_loop_pops);
    RUN(test_a_silent_robot_takes_no_snapshot);
    RUN(test_a_full_chunk_blocks_and_loses_nothing);
    RUN(test_small_buffers_are_refused);
    return check_report("recorder");
}
