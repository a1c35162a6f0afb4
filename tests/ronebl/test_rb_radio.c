/* test_rb_radio.c - the ronebl stand-in's radio programming, host and
 * remote: packets compared with ones laid out here by hand from the
 * facts' table (boot.json "radio"), ronebl's timing and its rules. */
#include "rbrig.h"

enum { HOST_ID = 9, SUBNET = 2 };

/* by hand: byte 0 type | subnet << 6, then the three header bytes */
static void hand(uint8_t *p, uint8_t type, uint8_t subnet, uint8_t b1, uint8_t b2, uint8_t b3)
{
    memset(p, 0, RB_PACKET);
    p[0] = (uint8_t)(type | subnet << 6);
    p[1] = b1;
    p[2] = b2;
    p[3] = b3;
}

static uint8_t *pkt(rig *r, uint32_t k)
{
    return r->pkts + k * RB_PACKET;
}

static void fill(uint8_t *mem, uint32_t seed)
{
    uint32_t i;
    for (i = 0; i < RB_PROGRAM_SIZE; i++) {
        seed = seed * 1103515245u + 12345u;
        mem[i] = (uint8_t)(seed >> 16);
    }
}

/* a host whose dialogue chose SUBNET and [lo, hi] */
static rig *host(uint8_t lo, uint8_t hi)
{
    rig *r = rig_new();
    char line[32];
    fill(r->mem, 1);
    rig_start(r, TP_RONEBL_STATE_HOST, 1, HOST_ID);
    snprintf(line, sizeof line, "%d\r%d\r%d\r", SUBNET, lo, hi);
    rig_type(r, line);
    CHECK_EQ(r->l.mode, RB_M_HOST);
    rig_clear(r);
    return r;
}

/* polls 1 ms at a time until a packet goes out; the time it went */
static uint32_t next_packets(rig *r, uint32_t limit_ms)
{
    uint32_t t;
    rig_clear(r);
    for (t = 0; t < limit_ms && r->out.pkt_len == 0; t++) {
        rb_poll(&r->l, r->now, &r->out);
        if (r->out.pkt_len == 0)
            r->now++;
    }
    return r->now;
}

static void test_host_program_time_x75_at_50_ms(void)
{
    rig *r = host(3, 7);
    uint8_t want[RB_PACKET];
    uint32_t k, t0 = r->now, t;
    hand(want, 0x3E, SUBNET, 3, 7, HOST_ID);
    for (k = 0; k < 75; k++) {
        t = next_packets(r, 1000);
        CHECK_EQ(t - t0, 50 * k);
        CHECK_EQ(r->out.pkt_len, 1);
        CHECK(memcmp(pkt(r, 0), want, RB_PACKET) == 0);
        r->now++;
        rb_poll(&r->l, r->now, &r->out);
    }
    CHECK_EQ(r->l.host.sent.program_time, 75);
    free(r);
}

static void test_host_crc_table_x50_in_9_packets_then_500_ms(void)
{
    rig *r = host(3, 3);
    uint32_t table[RB_TABLE_WORDS], k, c, t, last = 0;
    uint8_t bytes[252] = {0}, want[RB_PACKET];
    rb_crc_table(&r->sf.ops, table);
    for (k = 0; k < RB_TABLE_WORDS; k++) {
        bytes[4 * k] = (uint8_t)table[k];
        bytes[4 * k + 1] = (uint8_t)(table[k] >> 8);
        bytes[4 * k + 2] = (uint8_t)(table[k] >> 16);
        bytes[4 * k + 3] = (uint8_t)(table[k] >> 24);
    }
    for (k = 0; k < 75; k++) {
        next_packets(r, 1000);
        r->now++;
    }
    CHECK_STR(rig_text(r), "Broadcasting CRC Table\n\r"); /* with the last PROGRAM_TIME */
    for (k = 0; k < 50; k++) {
        t = next_packets(r, 1000);
        if (k > 0)
            CHECK_EQ(t - last, 50);
        last = t;
        CHECK_EQ(r->out.pkt_len, 9);
        for (c = 0; c < 9; c++) {
            hand(want, 0x3B, SUBNET, (uint8_t)c, 0, HOST_ID);
            memcpy(want + 4, bytes + 28 * c, 28); /* chunk 8: 12 bytes, then zeros */
            CHECK(memcmp(pkt(r, c), want, RB_PACKET) == 0);
        }
        r->now++;
    }
    /* then 50 + 500 ms, and the first query */
    t = next_packets(r, 2000);
    CHECK_EQ(t - last, 550);
    hand(want, 0x3A, SUBNET, 0, 3, HOST_ID);
    CHECK(memcmp(pkt(r, 0), want, RB_PACKET) == 0);
    CHECK_STR(rig_text(r), "Querying robot 3.");
    free(r);
}

/* runs the host up to its first query */
static void to_queries(rig *r)
{
    uint32_t k;
    for (k = 0; k < 125; k++) {
        next_packets(r, 1000);
        r->now++;
    }
    next_packets(r, 1000);
}

static void test_host_7_queries_per_silent_robot_then_reboot_x50(void)
{
    rig *r = host(4, 5);
    uint8_t want[RB_PACKET];
    uint32_t k, t, last;
    char text[4096] = "";
    to_queries(r);
    last = r->now;
    strcat(text, rig_text(r));
    for (k = 1; k < 14; k++) {
        r->now++;
        t = next_packets(r, 1000);
        CHECK_EQ(t - last, TP_RONEBL_RADIO_QUERY_WAIT_MS);
        last = t;
        hand(want, 0x3A, SUBNET, 0, k < 7 ? 4 : 5, HOST_ID);
        CHECK(memcmp(pkt(r, 0), want, RB_PACKET) == 0);
        strcat(text, rig_text(r));
    }
    CHECK_STR(text, "Querying robot 4.......\n\rQuerying robot 5.......");
    r->now++;
    t = next_packets(r, 1000);
    CHECK_STR(rig_text(r), "\n\rBroadcasting reboot command\n\r");
    hand(want, 0x36, SUBNET, 0, 0, HOST_ID);
    for (k = 0; k < 50; k++) {
        if (k > 0) {
            r->now++;
            CHECK_EQ(next_packets(r, 1000) - t, 50 * k);
        }
        CHECK(memcmp(pkt(r, 0), want, RB_PACKET) == 0);
    }
    CHECK_EQ(r->l.mode, RB_M_HOST);
    rig_wait(r, 50);
    CHECK_STR(rig_text(r), "Rebooting\n\r");
    CHECK_EQ(r->l.mode, RB_M_RESET);
    CHECK_EQ(rig_word(r, TP_RONEBL_STATE_WORD), TP_RONEBL_STATE_NORMAL);
    CHECK_EQ(rig_word(r, TP_RONEBL_SUBNET_WORD), SUBNET); /* the dialogue's subnet */
    CHECK_EQ(r->l.host.sent.query, 14);
    free(r);
}

static void reply_to(rig *r, uint8_t seg, uint8_t host_id, uint8_t robot)
{
    uint8_t p[RB_PACKET];
    hand(p, 0x3A, 0, seg, host_id, robot);
    rb_packet(&r->l, p, r->now, &r->out);
}

static void test_host_answers_a_reply_with_the_table_or_the_segment(void)
{
    rig *r = host(4, 4);
    uint8_t want[RB_PACKET];
    uint32_t k;
    char line[128];
    to_queries(r);
    rig_clear(r);
    reply_to(r, 255, HOST_ID, 5); /* another robot's: ignored */
    reply_to(r, 255, 8, 4);       /* to another host: ignored */
    CHECK_EQ(r->out.pkt_len, 0);
    reply_to(r, 255, HOST_ID, 4);
    CHECK_STR(rig_text(r), "\n\rBroadcasting CRC Table\n\r");
    CHECK_EQ(r->out.pkt_len, 9);
    rig_clear(r);
    reply_to(r, 3, HOST_ID, 4);
    snprintf(line, sizeof line, "\n\rBroadcasting Segment 3%s\n\r", "................");
    CHECK_STR(rig_text(r), line); /* a dot per 256 bytes: 16 */
    CHECK_EQ(r->out.pkt_len, 147);
    for (k = 0; k < 147; k++) {
        hand(want, 0x39, SUBNET, 3, (uint8_t)k, HOST_ID);
        memcpy(want + 4, r->mem + 3 * 4096 + 28 * k, k < 146 ? 28 : 8); /* the host's own flash */
        CHECK(memcmp(pkt(r, k), want, RB_PACKET) == 0);
    }
    /* a segment that does not exist: ignored, counted (ronebl would read past its flash) */
    rig_clear(r);
    reply_to(r, 58, HOST_ID, 4);
    CHECK_EQ(r->out.pkt_len, 0);
    CHECK_EQ(r->l.host.bad_replies, 1);
    free(r);
}

static void test_host_a_reply_gives_the_robot_7_more_queries(void)
{
    rig *r = host(4, 4);
    uint32_t k;
    to_queries(r);
    for (k = 0; k < 6; k++) {
        r->now++;
        next_packets(r, 1000); /* queries 2..7 */
    }
    reply_to(r, 255, HOST_ID, 4); /* in the window of query 7 */
    for (k = 0; k < 7; k++) {
        r->now++;
        next_packets(r, 1000);
        CHECK_EQ(pkt(r, 0)[0] & 0x3F, 0x3A); /* still querying robot 4 */
    }
    r->now++;
    next_packets(r, 1000);
    CHECK_EQ(pkt(r, 0)[0] & 0x3F, 0x36); /* then REBOOT */
    free(r);
}

static void test_host_times_out_a_robot_asking_for_one_segment_too_often(void)
{
    rig *r = host(4, 5);
    uint32_t k;
    const char *t;
    to_queries(r);
    for (k = 0; k < 12; k++)
        reply_to(r, 7, HOST_ID, 4);
    CHECK_EQ(r->l.host.timed_out, 0);
    rig_clear(r);
    reply_to(r, 7, HOST_ID, 4); /* the 13th: the first set it, 11 counted, > 10 */
    CHECK_EQ(r->out.pkt_len, 147);  /* still sent */
    t = rig_text(r);
    CHECK(strstr(t, "Error: Robot 4 timed out\n\r") != NULL);
    CHECK_EQ(r->l.host.timed_out, 1);
    reply_to(r, 7, HOST_ID, 4); /* the rest of the window hears nothing */
    CHECK_EQ(r->l.host.sent.replies, 13);
    /* robot 5 next; the segment asked for last is remembered across robots */
    r->now++;
    next_packets(r, 1000);
    CHECK(strstr(rig_text(r), "\n\rQuerying robot 5.") != NULL);
    for (k = 0; k < 11; k++)
        reply_to(r, 7, HOST_ID, 5);
    CHECK_EQ(r->l.host.timed_out, 1);
    reply_to(r, 7, HOST_ID, 5); /* its 12th already */
    CHECK_EQ(r->l.host.timed_out, 2);
    free(r);
}

/* ---- the remote ---------------------------------------------------------------------- */
typedef struct pair {
    rig *h, *m; /* the host, a remote */
} pair;

/* a remote whose flash differs from the host's in segments 2 and 5 */
static rig *remote(uint8_t id, const uint8_t *image)
{
    rig *r = rig_new();
    memcpy(r->mem, image, RB_PROGRAM_SIZE);
    memset(r->mem + 2 * 4096 + 100, 0x11, 50);
    memset(r->mem + 5 * 4096, 0x22, 4096);
    rig_start(r, TP_RONEBL_STATE_RECEIVE, 1, id);
    rig_clear(r);
    return r;
}

static void table_chunk(uint8_t *p, const uint32_t *table, uint32_t c)
{
    uint32_t i;
    hand(p, 0x3B, SUBNET, (uint8_t)c, 0, HOST_ID);
    for (i = 0; i < 28 && 28 * c + i < 236; i++)
        p[4 + i] = (uint8_t)(table[(28 * c + i) / 4] >> (8 * ((28 * c + i) % 4)));
}

static void give(rig *m, const uint8_t *p)
{
    rb_packet(&m->l, p, m->now, &m->out);
}

static void query(rig *m, uint8_t id)
{
    uint8_t p[RB_PACKET];
    hand(p, 0x3A, SUBNET, 0, id, HOST_ID);
    give(m, p);
}

static void segment_packet(uint8_t *p, const uint8_t *image, uint32_t s, uint32_t sub)
{
    hand(p, 0x39, SUBNET, (uint8_t)s, (uint8_t)sub, HOST_ID);
    memcpy(p + 4, image + s * 4096 + sub * 28, sub < 146 ? 28 : 8);
}

static void test_remote_table_rules_and_erase_once(void)
{
    rig *h = host(1, 1), *m = remote(6, h->mem);
    uint32_t table[RB_TABLE_WORDS], c, erases;
    uint8_t p[RB_PACKET], want[RB_PACKET];
    rb_crc_table(&h->sf.ops, table);
    /* before the table a query is answered "send the table" */
    query(m, 7);
    CHECK_EQ(m->out.pkt_len, 0); /* not its id */
    query(m, 6);
    CHECK_EQ(m->out.pkt_len, 1);
    hand(want, 0x3A, 0, 255, HOST_ID, 6); /* subnet 0: ronebl's own in a remote */
    CHECK(memcmp(pkt(m, 0), want, RB_PACKET) == 0);
    rig_clear(m);
    /* chunk 0 nine times: 252 bytes counted, the check fails, not complete */
    table_chunk(p, table, 0);
    for (c = 0; c < 9; c++)
        give(m, p);
    CHECK_EQ(m->l.remote.table_bytes, 252);
    CHECK(!m->l.remote.table_done);
    erases = m->sf.erases;
    for (c = 1; c < 9; c++) {
        CHECK(!m->l.remote.table_done);
        table_chunk(p, table, c);
        give(m, p);
    }
    CHECK(m->l.remote.table_done);
    CHECK_STR(rig_text(m), "CRC Table complete\n\r");
    /* segments 2 and 5 differ: erased, once, 4 pages each; the rest untouched */
    CHECK_EQ(m->sf.erases - erases, 8);
    CHECK_EQ(m->mem[2 * 4096], 0xFF);
    CHECK_EQ(m->mem[5 * 4096 + 4095], 0xFF);
    CHECK(memcmp(m->mem, h->mem, 2 * 4096) == 0);
    CHECK(memcmp(m->mem + 3 * 4096, h->mem + 3 * 4096, 2 * 4096) == 0);
    /* more table chunks change nothing */
    give(m, p);
    CHECK_EQ(m->sf.erases - erases, 8);
    /* a query now asks for the lowest segment needed */
    query(m, 6);
    hand(want, 0x3A, 0, 2, HOST_ID, 6);
    CHECK(memcmp(pkt(m, 0), want, RB_PACKET) == 0);
    free(h);
    free(m);
}

static void complete_table(rig *h, rig *m)
{
    uint32_t table[RB_TABLE_WORDS], c;
    uint8_t p[RB_PACKET];
    rb_crc_table(&h->sf.ops, table);
    for (c = 0; c < 9; c++) {
        table_chunk(p, table, c);
        give(m, p);
    }
    rig_clear(m);
}

static void test_remote_segments_programmed_without_erase_checked_at_146(void)
{
    rig *h = host(1, 1), *m = remote(6, h->mem);
    uint8_t p[RB_PACKET];
    uint32_t sub, erases;
    complete_table(h, m);
    erases = m->sf.erases;
    /* segment 5 with sub-segment 10 lost: corrupted at 146, still needed */
    for (sub = 0; sub < 147; sub++) {
        if (sub == 10)
            continue;
        segment_packet(p, h->mem, 5, sub);
        give(m, p);
    }
    CHECK_STR(rig_text(m), "Segment 5 corrupted\n\r");
    CHECK(m->l.remote.needed[5]);
    /* the gap filled by the packet alone: no check until 146 comes again */
    segment_packet(p, h->mem, 5, 10);
    give(m, p);
    CHECK_EQ(m->out.text_len, 0);
    CHECK(memcmp(m->mem + 5 * 4096, h->mem + 5 * 4096, 4096) == 0);
    segment_packet(p, h->mem, 5, 146);
    give(m, p); /* programmed again over itself: no erase */
    CHECK_STR(rig_text(m), "Segment 5 received\n\r");
    CHECK_EQ(m->sf.erases, erases);
    CHECK_EQ(m->sf.set_bits, 0);
    CHECK(!m->l.remote.needed[5]);
    /* a segment not needed is not written */
    segment_packet(p, h->mem, 5, 0);
    p[4] ^= 0xFF;
    give(m, p);
    CHECK_EQ(m->mem[5 * 4096], h->mem[5 * 4096]);
    /* out of range: dropped and counted */
    hand(p, 0x39, SUBNET, 58, 0, HOST_ID);
    give(m, p);
    hand(p, 0x39, SUBNET, 2, 147, HOST_ID);
    give(m, p);
    CHECK_EQ(m->l.remote.dropped, 2);
    free(h);
    free(m);
}

static void test_remote_finishes_answers_no_more_and_takes_reboot_only_then(void)
{
    rig *h = host(1, 1), *m = remote(6, h->mem);
    uint8_t p[RB_PACKET], reboot[RB_PACKET];
    uint32_t sub, s;
    const uint32_t segs[2] = {2, 5};
    hand(reboot, 0x36, SUBNET, 0, 0, HOST_ID);
    complete_table(h, m);
    give(m, reboot); /* unfinished: ignored */
    CHECK_EQ(m->l.mode, RB_M_REMOTE);
    for (s = 0; s < 2; s++)
        for (sub = 0; sub < 147; sub++) {
            segment_packet(p, h->mem, segs[s], sub);
            give(m, p);
        }
    CHECK_STR(rig_text(m), "Segment 2 received\n\rSegment 5 received\n\rAll segments received\n\r");
    CHECK_EQ(m->l.mode, RB_M_FINISHED);
    CHECK(memcmp(m->mem, h->mem, RB_PROGRAM_SIZE) == 0);
    rig_clear(m);
    query(m, 6); /* a finished robot stops answering, as an absent one */
    CHECK_EQ(m->out.pkt_len, 0);
    hand(p, 0x35, 0, 0, 0, 0); /* below 0x36: not even looked at */
    give(m, p);
    CHECK_EQ(m->l.mode, RB_M_FINISHED);
    give(m, reboot);
    CHECK_STR(rig_text(m), "Rebooting\n\r");
    CHECK_EQ(m->l.mode, RB_M_RESET);
    CHECK_EQ(rig_word(m, TP_RONEBL_STATE_WORD), TP_RONEBL_STATE_NORMAL);
    free(h);
    free(m);
}

static void test_remote_a_query_checks_the_segment_last_written_first(void)
{
    rig *h = host(1, 1), *m;
    uint8_t p[RB_PACKET];
    uint32_t sub;
    memset(h->mem + 2 * 4096 + 4088, 0xFF, 8); /* what sub-segment 146 carries: erased */
    m = remote(6, h->mem);
    complete_table(h, m);
    for (sub = 0; sub < 146; sub++) { /* 146 lost: no check yet */
        segment_packet(p, h->mem, 2, sub);
        give(m, p);
    }
    CHECK(m->l.remote.needed[2]);
    CHECK_EQ(m->out.text_len, 0);
    query(m, 6); /* segment 2 checked now, and matches: 5 is asked for */
    CHECK_EQ(m->out.pkt_len, 1);
    CHECK_EQ(pkt(m, 0)[1], 5);
    CHECK(!m->l.remote.needed[2]);
    free(h);
    free(m);
}

static void test_limbo_waits_for_reboot(void)
{
    rig *r = rig_new();
    uint8_t p[RB_PACKET];
    rig_start(r, TP_RONEBL_STATE_LIMBO, 1, 3);
    hand(p, 0x3A, 0, 0, 3, HOST_ID);
    rb_packet(&r->l, p, 0, &r->out);
    rig_wait(r, 10000);
    CHECK_EQ(r->l.mode, RB_M_LIMBO);
    rig_clear(r);
    hand(p, 0x36, 3, 0, 0, HOST_ID);
    rb_packet(&r->l, p, 0, &r->out);
    CHECK_STR(rig_text(r), "Rebooting\n\r");
    CHECK_EQ(r->l.mode, RB_M_RESET);
    free(r);
}

/* ---- host and remotes together ------------------------------------------------------------- */
static void test_a_host_reprograms_two_remotes_and_skips_an_absent_one(void)
{
    rig *h = host(1, 3), *m[2];
    uint32_t t, k, i;
    m[0] = remote(1, h->mem);
    m[1] = remote(3, h->mem);

    memset(m[1]->mem + 40 * 4096, 0x33, 4096 * 18); /* more to do for robot 3 */
    rig_start(m[1], TP_RONEBL_STATE_RECEIVE, 1, 3);
    for (t = 0; t < 200000 && h->l.mode == RB_M_HOST; t++) {
        rig_clear(h);
        rb_poll(&h->l, h->now, &h->out);
        for (k = 0; k < h->out.pkt_len; k++)
            for (i = 0; i < 2; i++) {
                rig_clear(m[i]);
                give(m[i], pkt(h, k));
                if (m[i]->out.pkt_len > 0) {
                    const uint32_t before = h->out.pkt_len;
                    rb_packet(&h->l, pkt(m[i], 0), h->now, &h->out);
                    (void)before;
                }
            }
        h->now++;
    }
    CHECK_EQ(h->l.mode, RB_M_RESET);
    for (i = 0; i < 2; i++) {
        CHECK_EQ(m[i]->l.mode, RB_M_RESET);
        CHECK(memcmp(m[i]->mem, h->mem, RB_PROGRAM_SIZE) == 0);
    }
    CHECK_EQ(h->l.host.timed_out, 0);
    free(h);
    free(m[0]);
    free(m[1]);
}

int main(void)
{
    RUN(test_host_program_time_x75_at_50_ms);
    RUN(test_host_crc_table_x50_in_9_packets_then_500_ms);
    RUN(test_host_7_queries_per_silent_robot_then_reboot_x50);
    RUN(test_host_answers_a_reply_with_the_table_or_the_segment);
    RUN(test_host_a_reply_gives_the_robot_7_more_queries);
    RUN(test_host_times_out_a_robot_asking_for_one_segment_too_often);
    RUN(test_remote_table_rules_and_erase_once);
    RUN(test_remote_segments_programmed_without_erase_checked_at_146);
    RUN(test_remote_finishes_answers_no_more_and_takes_reboot_only_then);
    RUN(test_remote_a_query_checks_the_segment_last_written_first);
    RUN(test_limbo_waits_for_reboot);
    RUN(test_a_host_reprograms_two_remotes_and_skips_an_absent_one);
    return check_report("ronebl radio");
}
