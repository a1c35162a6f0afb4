/* test_reflash_bridge.c - the gateway robot's serial-to-radio bridge
 * (tripatrol/reflash_bridge.h) under a fake clock, a fake radio and a
 * fake host link: frames in, radio messages out; junk, oversize and
 * other-protocol records dropped and counted; a POLL opens a window of
 * window * slot_ms + margin_ms, the REPORTs heard in it go back framed and
 * the frame of the POLL code alone ends it; what is heard outside a window
 * or sent by the host during one is dropped and counted; a full radio and
 * a full host link are waited out, never blocked on. */
#include <string.h>

#include "check.h"
#include "tripatrol/reflash_bridge.h"

/* ---- the fake radio: what it took, and whether it takes more --------------- */
#define RADIO_MAX 64
static uint8_t radio_msg[RADIO_MAX][TP_RF_MSG_MAX];
static uint8_t radio_len[RADIO_MAX];
static int radio_n, radio_refuse;

static int f_send(void *ctx, const uint8_t *data, uint8_t len)
{
    (void)ctx;
    if (radio_refuse || radio_n >= RADIO_MAX || len > TP_RF_MSG_MAX)
        return 0;
    memcpy(radio_msg[radio_n], data, len);
    radio_len[radio_n++] = len;
    return 1;
}

/* ---- the fake host link: its bytes decoded again ---------------------------- */
#define HOST_MAX 32
static tp_frame_decoder host_dec;
static uint8_t host_rec[HOST_MAX][TP_FRAME_MAX_RECORD];
static int host_len[HOST_MAX];
static int host_n, host_refuse;

static int f_out(void *ctx, const uint8_t *data, size_t len)
{
    uint8_t rec[TP_FRAME_MAX_RECORD];
    size_t i;
    (void)ctx;
    if (host_refuse)
        return 0;
    for (i = 0; i < len; i++) {
        const int n = tp_frame_decoder_feed(&host_dec, data[i], rec);
        if (n >= 0 && host_n < HOST_MAX) {
            memcpy(host_rec[host_n], rec, (size_t)n);
            host_len[host_n++] = n;
        }
    }
    return 1;
}

static tp_reflash_bridge br;

static void setup(uint32_t slot_ms, uint32_t margin_ms)
{
    tp_reflash_bridge_cfg c;
    memset(&c, 0, sizeof c);
    c.slot_ms = slot_ms;
    c.margin_ms = margin_ms;
    c.send = f_send;
    c.out = f_out;
    radio_n = radio_refuse = host_n = host_refuse = 0;
    tp_frame_decoder_init(&host_dec);
    CHECK_EQ(tp_reflash_bridge_init(&br, &c), 0);
}

/* one record framed as the host frames it, fed at now */
static void host_send(const uint8_t *rec, size_t len, uint32_t now)
{
    uint8_t wire[TP_FRAME_MAX_WIRE];
    const size_t n = tp_frame_encode(rec, len, wire, sizeof wire);
    CHECK(n > 0);
    tp_reflash_bridge_host(&br, wire, n, now);
}

static void data_msg(uint8_t *m, uint8_t seed)
{
    memset(m, seed, TP_RF_MSG_MAX);
    m[0] = 0xE1; /* DATA of session 1 */
    m[1] = 0;
    m[2] = seed;
    m[3] = 0;
}

static void poll_msg(uint8_t *m, uint8_t window)
{
    m[0] = TP_RF_MSG_POLL;
    m[1] = 1;    /* session */
    m[2] = 0;    /* page */
    m[3] = window;
}

static void report_msg(uint8_t *m, uint16_t robot)
{
    memset(m, 0, TP_RF_REPORT_LEN);
    m[0] = TP_RF_MSG_REPORT;
    m[1] = (uint8_t)robot;
    m[2] = (uint8_t)(robot >> 8);
    m[3] = 1;
}

static int is_end_frame(int i)
{
    return host_len[i] == 1 && host_rec[i][0] == TP_RF_MSG_POLL;
}

static void test_init(void)
{
    tp_reflash_bridge_cfg c;
    memset(&c, 0, sizeof c);
    CHECK_EQ(tp_reflash_bridge_init(NULL, &c), -1);
    CHECK_EQ(tp_reflash_bridge_init(&br, NULL), -1);
    CHECK_EQ(tp_reflash_bridge_init(&br, &c), -1); /* no callbacks */
    c.send = f_send;
    CHECK_EQ(tp_reflash_bridge_init(&br, &c), -1); /* no out */
    setup(0, 0);
    /* the robots' slot, one value for both sides */
    CHECK_EQ(br.cfg.slot_ms, TP_REFLASH_NODE_SLOT_MS);
    CHECK_EQ(br.cfg.margin_ms, TP_REFLASH_BRIDGE_MARGIN_MS);
    CHECK_EQ(tp_reflash_bridge_busy(&br), 0);
    /* NULLs are harmless */
    tp_reflash_bridge_host(NULL, (const uint8_t *)"x", 1, 0);
    tp_reflash_bridge_host(&br, NULL, 4, 0);
    tp_reflash_bridge_hear(NULL, NULL, 0, 0);
    tp_reflash_bridge_poll(NULL, 0);
    CHECK_EQ(tp_reflash_bridge_busy(NULL), 0);
}

static void test_frames_to_radio(void)
{
    uint8_t m[TP_RF_MSG_MAX], wire[3 * TP_FRAME_MAX_WIRE];
    size_t n = 0;
    int i;
    setup(0, 0);
    /* three frames in one run of bytes, cut at every byte boundary */
    for (i = 0; i < 3; i++) {
        data_msg(m, (uint8_t)(10 + i));
        n += tp_frame_encode(m, sizeof m, wire + n, sizeof wire - n);
    }
    for (i = 0; i < (int)n; i++)
        tp_reflash_bridge_host(&br, wire + i, 1, 100);
    CHECK_EQ(radio_n, 3);
    for (i = 0; i < 3; i++) {
        data_msg(m, (uint8_t)(10 + i));
        CHECK_EQ(radio_len[i], TP_RF_MSG_MAX);
        CHECK(memcmp(radio_msg[i], m, sizeof m) == 0);
    }
    CHECK_EQ(br.stats.relayed, 3);
    CHECK_EQ(host_n, 0); /* nothing goes back without a POLL */
}

static void test_junk_dropped_and_counted(void)
{
    uint8_t big[TP_RF_MSG_MAX + 1], low[5] = {0x10, 1, 2, 3, 4}, badpoll[6];
    uint8_t junk[40];
    int i;
    setup(0, 0);
    memset(big, 0xE1, sizeof big);
    host_send(big, sizeof big, 0);           /* oversize */
    host_send(low, sizeof low, 0);           /* a patrol message, not a re-flash one */
    host_send(low, 0, 0);                    /* an empty record */
    poll_msg(badpoll, 8);
    badpoll[4] = badpoll[5] = 0;
    host_send(badpoll, sizeof badpoll, 0);   /* a POLL of the wrong length */
    for (i = 0; i < (int)sizeof junk; i++)   /* bytes that are no frame (bad CRC) */
        junk[i] = (uint8_t)(i * 37 + 1);
    junk[sizeof junk - 1] = 0;
    tp_reflash_bridge_host(&br, junk, sizeof junk, 0);
    CHECK_EQ(radio_n, 0);
    CHECK_EQ(br.stats.too_long, 1);
    CHECK_EQ(br.stats.not_reflash, 2);
    CHECK_EQ(br.stats.bad_poll, 1);
    CHECK(br.dec.dropped[TP_FRAME_DROP_CRC] + br.dec.dropped[TP_FRAME_DROP_COBS] +
          br.dec.dropped[TP_FRAME_DROP_SHORT] >= 1);
    CHECK_EQ(tp_reflash_bridge_busy(&br), 0);
    /* a good frame after the junk still goes out */
    data_msg(big, 7);
    host_send(big, TP_RF_MSG_MAX, 0);
    CHECK_EQ(radio_n, 1);
}

static void test_poll_window_and_end_frame(void)
{
    uint8_t poll[TP_RF_POLL_LEN], rep[TP_RF_REPORT_LEN];
    const uint32_t t0 = 5000, len = 8u * 3u + 2u;
    uint32_t t;
    setup(3, 2); /* 8 slots of 3 ms and 2 ms more: 26 ms */
    poll_msg(poll, 8);
    host_send(poll, sizeof poll, t0);
    CHECK_EQ(radio_n, 1);
    CHECK(radio_msg[0][0] == TP_RF_MSG_POLL);
    CHECK_EQ(br.state, TP_RFB_OPEN);
    CHECK_EQ(br.length, len);
    CHECK_EQ(tp_reflash_bridge_busy(&br), 1);
    /* two reports in the window, framed back at once, byte for byte */
    report_msg(rep, 7);
    tp_reflash_bridge_hear(&br, rep, sizeof rep, t0);
    report_msg(rep, 300);
    tp_reflash_bridge_hear(&br, rep, sizeof rep, t0 + len - 1);
    CHECK_EQ(host_n, 2);
    CHECK_EQ(host_len[0], TP_RF_REPORT_LEN);
    CHECK_EQ(host_rec[0][1], 7);
    CHECK(memcmp(host_rec[1], rep, sizeof rep) == 0);
    CHECK_EQ(br.stats.reports, 2);
    /* the window lasts its whole length, then the end frame, once */
    for (t = t0; t < t0 + len; t++) {
        tp_reflash_bridge_poll(&br, t);
        CHECK_EQ(host_n, 2);
    }
    tp_reflash_bridge_poll(&br, t0 + len);
    CHECK_EQ(host_n, 3);
    CHECK(is_end_frame(2));
    CHECK_EQ(br.stats.windows, 1);
    CHECK_EQ(tp_reflash_bridge_busy(&br), 0);
    tp_reflash_bridge_poll(&br, t0 + len + 10);
    CHECK_EQ(host_n, 3);
    /* a report heard after the end: outside, dropped */
    tp_reflash_bridge_hear(&br, rep, sizeof rep, t0 + len);
    CHECK_EQ(host_n, 3);
    CHECK_EQ(br.stats.outside, 1);
}

static void test_default_timing(void)
{
    uint8_t poll[TP_RF_POLL_LEN];
    setup(0, 0);
    poll_msg(poll, 16);
    host_send(poll, sizeof poll, 0);
    CHECK_EQ(br.length, 16u * TP_REFLASH_NODE_SLOT_MS + TP_REFLASH_BRIDGE_MARGIN_MS);
    /* window 0 counts as one slot, as the robots count it */
    tp_reflash_bridge_poll(&br, br.length);
    poll_msg(poll, 0);
    host_send(poll, sizeof poll, 1000);
    CHECK_EQ(br.length, TP_REFLASH_NODE_SLOT_MS + TP_REFLASH_BRIDGE_MARGIN_MS);
}

static void test_outside_and_not_reports(void)
{
    uint8_t poll[TP_RF_POLL_LEN], rep[TP_RF_REPORT_LEN], m[TP_RF_MSG_MAX];
    setup(5, 5);
    report_msg(rep, 1);
    tp_reflash_bridge_hear(&br, rep, sizeof rep, 10); /* no window yet */
    CHECK_EQ(br.stats.outside, 1);
    poll_msg(poll, 2);
    host_send(poll, sizeof poll, 100);
    tp_reflash_bridge_hear(&br, rep, sizeof rep, 99);     /* stamped before the POLL went out */
    tp_reflash_bridge_hear(&br, rep, sizeof rep, 115);    /* at its end */
    CHECK_EQ(br.stats.outside, 3);
    data_msg(m, 3);
    tp_reflash_bridge_hear(&br, m, sizeof m, 101);         /* not a REPORT */
    tp_reflash_bridge_hear(&br, rep, sizeof rep - 1, 101); /* a REPORT cut short */
    tp_reflash_bridge_hear(&br, NULL, 11, 101);
    CHECK_EQ(br.stats.not_report, 3);
    CHECK_EQ(host_n, 0);
    tp_reflash_bridge_hear(&br, rep, sizeof rep, 114);
    CHECK_EQ(host_n, 1);
}

static void test_host_during_window_refused(void)
{
    uint8_t poll[TP_RF_POLL_LEN], m[TP_RF_MSG_MAX];
    setup(5, 5);
    poll_msg(poll, 4);
    host_send(poll, sizeof poll, 0);
    CHECK_EQ(radio_n, 1);
    data_msg(m, 1);
    host_send(m, sizeof m, 3);
    host_send(poll, sizeof poll, 4);
    CHECK_EQ(radio_n, 1); /* nothing on the air during the window */
    CHECK_EQ(br.stats.busy, 2);
    tp_reflash_bridge_poll(&br, 25);
    CHECK_EQ(host_n, 1);
    CHECK(is_end_frame(0));
    CHECK_EQ(radio_n, 1); /* refused, not queued */
    host_send(m, sizeof m, 26);
    CHECK_EQ(radio_n, 2);
}

static void test_radio_full_then_poll(void)
{
    uint8_t poll[TP_RF_POLL_LEN], m[TP_RF_MSG_MAX];
    int i;
    setup(5, 5);
    radio_refuse = 1;
    for (i = 0; i < (int)TP_REFLASH_BRIDGE_QUEUE + 2; i++) {
        data_msg(m, (uint8_t)i);
        host_send(m, sizeof m, 0);
    }
    CHECK_EQ(radio_n, 0);
    CHECK_EQ(br.q_count, TP_REFLASH_BRIDGE_QUEUE);
    CHECK_EQ(br.stats.full, 2);
    /* the radio takes again: the queue goes out in order */
    radio_refuse = 0;
    tp_reflash_bridge_poll(&br, 1);
    CHECK_EQ(radio_n, (int)TP_REFLASH_BRIDGE_QUEUE);
    for (i = 0; i < (int)TP_REFLASH_BRIDGE_QUEUE; i++)
        CHECK_EQ(radio_msg[i][2], i);
    /* a POLL the radio does not take yet: the window starts when it does */
    radio_refuse = 1;
    poll_msg(poll, 2);
    host_send(poll, sizeof poll, 10);
    CHECK_EQ(tp_reflash_bridge_busy(&br), 1);
    CHECK_EQ(br.state, TP_RFB_IDLE);
    data_msg(m, 9);
    host_send(m, sizeof m, 11); /* after the POLL: refused */
    CHECK_EQ(br.stats.busy, 1);
    radio_refuse = 0;
    tp_reflash_bridge_poll(&br, 30);
    CHECK_EQ(br.state, TP_RFB_OPEN);
    CHECK_EQ(br.open_at, 30);
    tp_reflash_bridge_poll(&br, 44);
    CHECK_EQ(host_n, 0);
    tp_reflash_bridge_poll(&br, 45);
    CHECK_EQ(host_n, 1);
    CHECK(is_end_frame(0));
}

static void test_host_link_full(void)
{
    uint8_t poll[TP_RF_POLL_LEN], rep[TP_RF_REPORT_LEN];
    setup(5, 5);
    poll_msg(poll, 1);
    host_send(poll, sizeof poll, 0);
    host_refuse = 1;
    report_msg(rep, 2);
    tp_reflash_bridge_hear(&br, rep, sizeof rep, 1);
    CHECK_EQ(br.stats.out_lost, 1);
    /* the end frame waits for room: the host waits for it */
    tp_reflash_bridge_poll(&br, 10);
    tp_reflash_bridge_poll(&br, 20);
    CHECK_EQ(br.state, TP_RFB_ENDING);
    CHECK_EQ(tp_reflash_bridge_busy(&br), 1);
    host_refuse = 0;
    tp_reflash_bridge_poll(&br, 21);
    CHECK_EQ(host_n, 1);
    CHECK(is_end_frame(0));
    CHECK_EQ(br.stats.windows, 1);
}

static void test_clock_wrap(void)
{
    uint8_t poll[TP_RF_POLL_LEN], rep[TP_RF_REPORT_LEN];
    const uint32_t t0 = 0xFFFFFFF0u;
    setup(5, 5);
    poll_msg(poll, 4); /* 25 ms, across the wrap */
    host_send(poll, sizeof poll, t0);
    report_msg(rep, 3);
    tp_reflash_bridge_hear(&br, rep, sizeof rep, t0 + 20u); /* after the wrap */
    CHECK_EQ(host_n, 1);
    tp_reflash_bridge_poll(&br, t0 + 24u);
    CHECK_EQ(host_n, 1);
    tp_reflash_bridge_poll(&br, t0 + 25u);
    CHECK_EQ(host_n, 2);
    CHECK(is_end_frame(1));
}

/* a whole round as swarm-host runs one: a batch in one write, reports, the end */
static void test_round(void)
{
    uint8_t m[TP_RF_MSG_MAX], poll[TP_RF_POLL_LEN], rep[TP_RF_REPORT_LEN];
    uint8_t wire[4 * TP_FRAME_MAX_WIRE];
    size_t n = 0;
    int i;
    setup(0, 0);
    for (i = 0; i < 3; i++) {
        data_msg(m, (uint8_t)i);
        n += tp_frame_encode(m, sizeof m, wire + n, sizeof wire - n);
    }
    poll_msg(poll, 3);
    n += tp_frame_encode(poll, sizeof poll, wire + n, sizeof wire - n);
    tp_reflash_bridge_host(&br, wire, n, 0);
    CHECK_EQ(radio_n, 4);
    CHECK_EQ(radio_msg[3][0], TP_RF_MSG_POLL);
    for (i = 0; i < 3; i++) {
        report_msg(rep, (uint16_t)i);
        tp_reflash_bridge_hear(&br, rep, sizeof rep, (uint32_t)i * TP_REFLASH_NODE_SLOT_MS + 2u);
    }
    tp_reflash_bridge_poll(&br, 1000);
    CHECK_EQ(host_n, 4);
    for (i = 0; i < 3; i++)
        CHECK_EQ(host_rec[i][1], i);
    CHECK(is_end_frame(3));
}

int main(void)
{
    RUN(test_init);
    RUN(test_frames_to_radio);
    RUN(test_junk_dropped_and_counted);
    RUN(test_poll_window_and_end_frame);
    RUN(test_default_timing);
    RUN(test_outside_and_not_reports);
    RUN(test_host_during_window_refused);
    RUN(test_radio_full_then_poll);
    RUN(test_host_link_full);
    RUN(test_clock_wrap);
    RUN(test_round);
    return check_report("test_reflash_bridge");
}
