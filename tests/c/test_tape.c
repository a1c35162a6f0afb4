/* test_tape.c - a robot's tape from raw records and its replay
 * (host/csrc/tape.h), and the MCAP chunk walk (host/csrc/mcapwalk.h):
 * two nodes that hear each other record their black boxes; one's records
 * grouped into rounds replay identical from every snapshot; a changed
 * OUTPUT diverges at its round, a lost record stops the replay at its
 * round; garbage records and garbage chunks are read within their bounds
 * (the sanitizers watch). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "mcapwalk.h"
#include "snapdec.h"
#include "tape.h"

#define ROUNDS 300
#define MAX_RECS 8192
#define DATA_CAP (MAX_RECS * TP_LOG_MAX_LEN)

typedef struct rec_log {
    uint8_t data[DATA_CAP];
    uint64_t off[MAX_RECS];
    uint32_t len[MAX_RECS];
    int64_t t[MAX_RECS];
    size_t n, used;
} rec_log;

static tp_node nodes[2];
static tp_logger logs[2];
static rec_log lg, lg2;

static void drain(int k, rec_log *out, int64_t t)
{
    size_t len;
    while (out->n < MAX_RECS && DATA_CAP - out->used >= TP_LOG_MAX_LEN &&
           (len = tp_logger_pop(&logs[k], out->data + out->used, TP_LOG_MAX_LEN)) > 0) {
        out->off[out->n] = out->used;
        out->len[out->n] = (uint32_t)len;
        out->t[out->n] = t;
        out->n++;
        out->used += len;
    }
}

/* Two mapping robots, each hearing the other's IR beacon of the round
 * before; robot 0's logger (black box on, a snapshot every 40 rounds)
 * recorded into `out`. */
static void record_pair(rec_log *out)
{
    tp_outbox ob[2];
    int k, round;
    memset(ob, 0, sizeof ob);
    memset(out, 0, sizeof *out);
    for (k = 0; k < 2; k++) {
        tp_node_cfg c;
        tp_node_cfg_default(&c, (tp_robot_id)(10 + k), TP_ROLE_MAPPING);
        c.events.event = tp_logger_on_event;
        c.events.ctx = &logs[k];
        CHECK_EQ(tp_node_init(&nodes[k], &c), TP_NODE_OK);
        tp_logger_init(&logs[k], (tp_robot_id)(10 + k), TP_ROLE_MAPPING, 500);
    }
    logs[0].en_bbox = 1;
    logs[0].snap_period = 40;
    tp_logger_hello(&logs[0], 0);
    for (round = 0; round < ROUNDS; round++) {
        tp_outbox next[2];
        for (k = 0; k < 2; k++) {
            tp_rx rx;
            tp_inbox in;
            memset(&in, 0, sizeof in);
            if (ob[1 - k].ir_len) {
                rx.chan = TP_CHAN_IR;
                rx.bearing = (tp_bearing)(k * 4);
                rx.len = ob[1 - k].ir_len;
                rx.data = ob[1 - k].ir;
                in.rx = &rx;
                in.n = 1;
            }
            if (k == 0 && tp_logger_snap_due(&logs[0], &nodes[0])) {
                unsigned p;
                for (p = 0; p < tp_logger_snap_parts(&nodes[0]); p++) {
                    CHECK_EQ(tp_logger_snap_part(&logs[0], &nodes[0], p), 0);
                    drain(0, out, round);
                }
                tp_logger_snap_done(&logs[0]);
            }
            if (k == 0)
                tp_logger_bbox_input(&logs[0], &nodes[0], &in);
            tp_node_step(&nodes[k], &in, &next[k]);
            if (k == 0) {
                tp_logger_bbox_output(&logs[0], &next[0]);
                tp_logger_end_round(&logs[0], &nodes[0]);
                drain(0, out, round);
            } else {
                while (tp_logger_pop(&logs[1], out->data, 0) > 0) /* (robot 1 logs nothing kept) */
                    ;
            }
        }
        memcpy(ob, next, sizeof ob);
    }
}

/* The tape of robot 10 from `in`, into static arrays. */
static tp_tape_round rounds[MAX_RECS];
static tp_tape_ref events[MAX_RECS];
static tp_tape_snap snaps[MAX_RECS];
static uint8_t msgs[DATA_CAP], snap_data[DATA_CAP];

static int build(const rec_log *in, tp_tape *t)
{
    memset(t, 0, sizeof *t);
    t->data = in->data;
    t->off = in->off;
    t->len = in->len;
    t->t = in->t;
    t->n = in->n;
    t->rounds = rounds;
    t->rounds_cap = MAX_RECS;
    t->msgs = msgs;
    t->msgs_cap = DATA_CAP;
    t->events = events;
    t->events_cap = MAX_RECS;
    t->snaps = snaps;
    t->snaps_cap = MAX_RECS;
    t->snap_data = snap_data;
    t->snap_cap = DATA_CAP;
    return tp_tape_build(t, 10);
}

/* Replay t from snapshot s to its end (or the first difference); what
 * the replay wrote for a differing round is left in `got`. */
static uint8_t got[TP_TAPE_GOT_MAX];

static tp_tape_run replay_from(const tp_tape *t, size_t s)
{
    static tp_node n;
    static tp_logger box;
    tp_tape_run run;
    memset(&run, 0, sizeof run);
    CHECK_EQ(tp_snap_decode(&n, t->snap_data + t->snaps[s].data_off, t->snaps[s].size), 0);
    tp_logger_init(&box, 10, TP_ROLE_MAPPING, 500);
    tp_replay_attach(&n, &box);
    run.resume = t->snaps[s].index;
    tp_tape_replay(t, &n, &box, &run, got, sizeof got);
    return run;
}

static void test_a_recording_replays_identical_from_every_snapshot(void)
{
    tp_tape t;
    size_t s, i, with_msgs = 0;
    uint16_t ids[4];
    record_pair(&lg);
    CHECK_EQ(build(&lg, &t), 0);
    CHECK_EQ(t.n_rounds, ROUNDS);
    CHECK_EQ(t.n_snaps, (ROUNDS + 39) / 40);
    CHECK_EQ(t.gaps + t.broken + t.lost, 0);
    CHECK_EQ(t.records, lg.n);
    CHECK(t.hello >= 0 && t.events_logged);
    CHECK_EQ(tp_tape_robots(&t, ids, 4), 1);
    CHECK_EQ(ids[0], 10);
    for (i = 0; i < t.n_rounds; i++) {
        CHECK(t.rounds[i].complete && t.rounds[i].output.len > 0);
        CHECK_EQ(t.rounds[i].round, (int64_t)i);
        with_msgs += t.rounds[i].msgs_len > 0;
    }
    CHECK(with_msgs >= ROUNDS - 2); /* it heard the other robot every round but the first */
    for (s = 0; s < t.n_snaps; s++) {
        const tp_tape_run run = replay_from(&t, s);
        CHECK_EQ(run.why, TP_TAPE_END);
        CHECK_EQ(run.at, t.n_rounds);
        CHECK_EQ(run.counted, t.n_rounds - t.snaps[s].index);
        CHECK_EQ(run.first_round, (int64_t)t.snaps[s].index);
        CHECK_EQ(run.last_round, ROUNDS - 1);
    }
}

/* The index of robot 10's record of type `type` logged at round `round`. */
static size_t find(const rec_log *in, uint8_t type, int64_t round)
{
    size_t i;
    for (i = 0; i < in->n; i++)
        if (in->data[in->off[i]] == type && in->t[i] == round)
            return i;
    return in->n;
}

static void test_a_changed_output_diverges_at_its_round(void)
{
    tp_tape t;
    tp_tape_run run;
    size_t at, outputs = 0;
    const size_t k = find(&lg, TP_LOG_OUTPUT, 123);
    CHECK(k < lg.n);
    memcpy(&lg2, &lg, sizeof lg);
    lg2.data[lg2.off[k] + lg2.len[k] - 1] ^= 0x5A; /* its events' CRC */
    CHECK_EQ(build(&lg2, &t), 0);
    run = replay_from(&t, 0);
    CHECK_EQ(run.why, TP_TAPE_DIFFERS);
    CHECK_EQ(t.rounds[run.at].round, 123);
    CHECK_EQ(run.counted, 124);
    for (at = 0; at < run.got_len; at += 1u + got[at])
        outputs += got[at + 1] == TP_LOG_OUTPUT;
    CHECK_EQ(at, run.got_len);
    CHECK_EQ(outputs, 1);
    /* a round before the counted ones differs unseen: --from past it */
    memset(&run, 0, sizeof run);
    {
        static tp_node n;
        static tp_logger box;
        CHECK_EQ(tp_snap_decode(&n, t.snap_data + t.snaps[0].data_off, t.snaps[0].size), 0);
        tp_logger_init(&box, 10, TP_ROLE_MAPPING, 500);
        tp_replay_attach(&n, &box);
        run.has_start = 1;
        run.start = 124;
        run.has_stop = 1;
        run.stop = 150;
        tp_tape_replay(&t, &n, &box, &run, got, sizeof got);
    }
    CHECK_EQ(run.why, TP_TAPE_END);
    CHECK_EQ(run.at, 151);
    CHECK_EQ(run.counted, 27);
    CHECK_EQ(run.first_round, 124);
    CHECK_EQ(run.last_round, 150);
}

static void test_a_lost_record_stops_the_replay_at_its_round(void)
{
    tp_tape t;
    tp_tape_run run;
    const size_t k = find(&lg, TP_LOG_OUTPUT, 200);
    size_t i;
    CHECK(k < lg.n);
    memcpy(&lg2, &lg, sizeof lg);
    for (i = k; i + 1 < lg2.n; i++) { /* the OUTPUT of round 200 lost */
        lg2.off[i] = lg2.off[i + 1];
        lg2.len[i] = lg2.len[i + 1];
        lg2.t[i] = lg2.t[i + 1];
    }
    lg2.n--;
    CHECK_EQ(build(&lg2, &t), 0);
    CHECK_EQ(t.lost, 1);
    CHECK_EQ(t.n_rounds, ROUNDS);
    CHECK(!t.rounds[200].complete && t.rounds[199].complete && t.rounds[201].complete);
    run = replay_from(&t, 0);
    CHECK_EQ(run.why, TP_TAPE_INCOMPLETE);
    CHECK_EQ(run.at, 200);
    CHECK_EQ(run.counted, 200);
}

static void test_a_lost_event_leaves_its_round_incomplete(void)
{
    tp_tape t;
    size_t k, i;
    int64_t r;
    for (k = 0; k < lg.n && lg.data[lg.off[k]] != TP_LOG_EVENT; k++)
        ;
    CHECK(k < lg.n);
    r = lg.t[k];
    memcpy(&lg2, &lg, sizeof lg);
    for (i = k; i + 1 < lg2.n; i++) { /* the EVENT lost: its OUTPUT still there */
        lg2.off[i] = lg2.off[i + 1];
        lg2.len[i] = lg2.len[i + 1];
        lg2.t[i] = lg2.t[i + 1];
    }
    lg2.n--;
    CHECK_EQ(build(&lg2, &t), 0);
    CHECK_EQ(t.lost, 1);
    CHECK_EQ(t.gaps, 1);
    CHECK(t.rounds[r].output.len > 0 && !t.rounds[r].complete);
    CHECK(r == 0 || t.rounds[r - 1].complete);
}

static uint32_t rng = 12345u;
static uint32_t rnd(void)
{
    rng = rng * 1103515245u + 12345u;
    return rng >> 8;
}

static void test_garbage_records_are_read_within_their_bounds(void)
{
    tp_tape t;
    int trial;
    for (trial = 0; trial < 40; trial++) {
        size_t i;
        memcpy(&lg2, &lg, sizeof lg);
        /* some records damaged: cut, lengthened, bytes changed, types and robots swapped */
        for (i = 0; i < lg2.n; i++) {
            const uint32_t u = rnd();
            uint8_t *r = lg2.data + lg2.off[i];
            if (u % 7 == 0 && lg2.len[i] > 0)
                lg2.len[i] = rnd() % lg2.len[i];
            if (u % 11 == 0)
                r[rnd() % TP_LOG_MAX_LEN % (lg2.len[i] + 1u)] ^= (uint8_t)rnd();
            if (u % 13 == 0 && lg2.len[i] > 0)
                r[0] = (uint8_t)(TP_LOG_HELLO + rnd() % 10u);
            if (u % 17 == 0 && lg2.len[i] > 5)
                r[5] = (uint8_t)rnd();
        }
        CHECK_EQ(build(&lg2, &t), 0);
        CHECK(t.n_rounds <= ROUNDS && t.snap_len <= DATA_CAP && t.msgs_len <= DATA_CAP);
        if (t.n_snaps > 0) {
            static tp_node n;
            static tp_logger box;
            tp_tape_run run;
            if (tp_snap_decode(&n, t.snap_data + t.snaps[0].data_off, t.snaps[0].size) != 0)
                continue;
            memset(&run, 0, sizeof run);
            tp_logger_init(&box, 10, TP_ROLE_MAPPING, 500);
            tp_replay_attach(&n, &box);
            run.resume = t.snaps[0].index;
            tp_tape_replay(&t, &n, &box, &run, got, sizeof got);
            CHECK(run.at <= t.n_rounds && run.got_len <= sizeof got);
        }
    }
}

/* MCAP records by hand: a Message of channel ch at time t. */
static size_t put_msg(uint8_t *b, uint16_t ch, uint64_t t, const char *data, size_t n)
{
    const uint64_t body = 22u + n;
    unsigned i;
    b[0] = 0x05;
    for (i = 0; i < 8; i++)
        b[1 + i] = (uint8_t)(body >> (8 * i));
    b[9] = (uint8_t)ch;
    b[10] = (uint8_t)(ch >> 8);
    memset(b + 11, 0, 4);
    for (i = 0; i < 8; i++)
        b[15 + i] = b[23 + i] = (uint8_t)(t >> (8 * i));
    memcpy(b + 31, data, n);
    return 31u + n;
}

static void test_the_chunk_walk(void)
{
    static uint8_t b[4096], kind[65536];
    uint64_t off[8];
    uint32_t len[8];
    int64_t t[8];
    size_t n = 0, at = 0, ch_at, stop_at, second;
    int k;
    memset(kind, TP_MCAP_STOP, sizeof kind);
    kind[1] = TP_MCAP_TAKE;
    kind[2] = TP_MCAP_SKIP;
    at += put_msg(b + at, 1, 100, "abc", 3);
    at += put_msg(b + at, 2, 101, "skipped", 7);
    ch_at = at;
    b[at] = 0x04; /* a Channel record: the caller's */
    memset(b + at + 1, 0, 8);
    b[at + 1] = 4;
    at += 13;
    b[at] = 0x06; /* another opcode: stepped over */
    memset(b + at + 1, 0, 8);
    b[at + 1] = 2;
    at += 11;
    second = at;
    at += put_msg(b + at, 1, 102, "", 0);
    stop_at = at;
    at += put_msg(b + at, 3, 103, "end", 3);
    at += put_msg(b + at, 1, 104, "xy", 2);
    CHECK_EQ(tp_mcap_walk(b, at, 0, kind, off, len, t, 8, &n), (long long)ch_at);
    CHECK_EQ(n, 1);
    CHECK_EQ(off[0], 31);
    CHECK_EQ(len[0], 3);
    CHECK_EQ(t[0], 100);
    CHECK_EQ(tp_mcap_walk(b, at, ch_at + 13, kind, off, len, t, 8, &n), (long long)stop_at);
    CHECK_EQ(n, 2);
    CHECK_EQ(off[1], second + 31);
    CHECK_EQ(len[1], 0);
    CHECK_EQ(tp_mcap_walk(b, at, stop_at + 34, kind, off, len, t, 8, &n), (long long)at);
    CHECK_EQ(n, 3);
    CHECK_EQ(t[2], 104);
    CHECK_EQ(memcmp(b + off[2], "xy", 2), 0);
    /* full arrays: it stops at the message that did not fit */
    n = 0;
    CHECK_EQ(tp_mcap_walk(b, at, ch_at + 13, kind, off, len, t, 0, &n), (long long)second);
    CHECK_EQ(n, 0);
    /* cut anywhere inside a record: never read past the end */
    for (k = 1; k < 31 + 3; k++) {
        n = 0;
        CHECK_EQ(tp_mcap_walk(b, (size_t)k, 0, kind, off, len, t, 8, &n), TP_MCAP_ECUT);
        CHECK_EQ(n, 0);
    }
    /* a Message shorter than its head */
    b[1] = 21;
    memset(b + 2, 0, 7);
    n = 0;
    CHECK_EQ(tp_mcap_walk(b, at, 0, kind, off, len, t, 8, &n), TP_MCAP_ECUT);
    /* random bytes */
    for (k = 0; k < 2000; k++) {
        size_t i, m = 1 + rnd() % 200;
        long long r;
        for (i = 0; i < m; i++)
            b[i] = (uint8_t)(i % 9 == 0 ? 0x05 : i % 9 == 1 ? rnd() % 40 : i % 9 < 9 ? 0 : rnd());
        kind[rnd() % 3] = (uint8_t)(rnd() % 3);
        n = 0;
        r = tp_mcap_walk(b, m, 0, kind, off, len, t, 8, &n);
        CHECK(r == TP_MCAP_ECUT || (r >= 0 && (size_t)r <= m));
        for (i = 0; i < n; i++)
            CHECK(off[i] + len[i] <= m);
    }
}

int main(void)
{
    RUN(test_a_recording_replays_identical_from_every_snapshot);
    RUN(test_a_changed_output_diverges_at_its_round);
    RUN(test_a_lost_record_stops_the_replay_at_its_round);
    RUN(test_a_lost_event_leaves_its_round_incomplete);
    RUN(test_garbage_records_are_read_within_their_bounds);
    RUN(test_the_chunk_walk);
    return check_report("tape");
}
