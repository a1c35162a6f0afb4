/* test_rone_msp430.c - the r-one's bottom-board driver
 * (firmware/drivers/rone_msp430): its frames against frames built by hand
 * from the facts, its receive window, and the driver on the SPI bus with
 * the MSP430 model at code 1 and the radio at code 2 (rone_rig.h), the
 * two sharing the bus from SysTick, the radio's interrupt and the main
 * loop. */
#include <string.h>

#include "check.h"
#include "rone_msp430.h"
#include "rone_rig.h"

/* ---- frames by hand ------------------------------------------------------------ */

/* A command frame: LEDs 1..15, system LED 0x80, red and blue pressed. */
static const uint8_t CMD_FRAME[26] = {'B', 'O', 'T', 0x00, 0x80, 0x05, 0x00, 1, 2, 3, 4, 5, 6, 7,
                                      8, 9, 10, 11, 12, 13, 14, 15, 0, 0, 0, 0xFD};
/* The reset (power cycle) frame, as the r-one's boot loader sends it. */
static const uint8_t RESET_FRAME[26] = {'B', 'O', 'T', 0x0A, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x0A};
/* A sensor frame: bump 0xA5; accelerometer 0x7FF0, 0x8010, 0x0010; gyro
 * 0x1234, 0xFEDC, 0; battery 200 (7.00 V); USB 1; power button 0; version
 * 0x9A (V12 hardware, software 26); reflective sensors 0x11..0x55 (the
 * tile-track build's; in the sum, not kept). */
static const uint8_t SENSOR_FRAME[26] = {'B', 'O', 'T', 0xA5, 0x7F, 0xF0, 0x80, 0x10, 0x00,
                                         0x10, 0x12, 0x34, 0xFE, 0xDC, 0x00, 0x00, 200, 1,
                                         0, 0x9A, 0x11, 0x22, 0x33, 0x44, 0x55, 0x36};

static void test_command_frames_by_hand(void)
{
    tp_rone_msp430 m;
    uint8_t f[26];
    unsigned i;
    memset(&m, 0, sizeof m);
    for (i = 0; i < 15; i++)
        m.leds[i] = (uint8_t)(i + 1);
    tp_rone_msp430_set_system_led(&m, 0x80);
    m.buttons = 0x05;
    tp_rone_msp430_command_frame(&m, f);
    CHECK(memcmp(f, CMD_FRAME, 26) == 0);
    CHECK(tp_rone_msp430_frame_ok(f));
    CHECK_EQ(tp_rone_msp430_sum(f), 0xFD);
    tp_rone_msp430_power_cycle(&m);
    tp_rone_msp430_command_frame(&m, f);
    CHECK(memcmp(f, RESET_FRAME, 26) == 0);
    CHECK(tp_rone_msp430_frame_ok(f));
    CHECK(tp_rone_msp430_frame_ok(SENSOR_FRAME));
    f[0] = 'b';
    CHECK(!tp_rone_msp430_frame_ok(f));
}

static void check_hand_sensors(const tp_rone_msp430_sensors *s)
{
    CHECK_EQ(s->bump, 0xA5);
    CHECK_EQ(s->accel[0], 32752);
    CHECK_EQ(s->accel[1], -32752);
    CHECK_EQ(s->accel[2], 16);
    CHECK_EQ(s->gyro[0], 0x1234);
    CHECK_EQ(s->gyro[1], -292);
    CHECK_EQ(s->gyro[2], 0);
    CHECK_EQ(s->battery_cv, 700);
    CHECK_EQ(s->usb, 1);
    CHECK_EQ(s->power_button, 0);
    CHECK_EQ(s->version, 0x9A);
}

static void feed(tp_rone_msp430 *m, const uint8_t *b, unsigned n)
{
    unsigned i;
    for (i = 0; i < n; i++)
        tp_rone_msp430_rx(m, b[i]);
}

static void test_sensor_frame_by_hand(void)
{
    tp_rone_msp430 m;
    tp_rone_msp430_sensors s;
    memset(&m, 0, sizeof m);
    tp_rone_msp430_decode(SENSOR_FRAME + 3, &s);
    check_hand_sensors(&s);
    /* nothing before a frame */
    tp_rone_msp430_read(&m, &s);
    CHECK_EQ(s.version, 0);
    CHECK_EQ(tp_rone_msp430_battery_cv(&m), 0);
    feed(&m, SENSOR_FRAME, 25);
    CHECK_EQ(m.good, 0);
    feed(&m, SENSOR_FRAME + 25, 1);
    CHECK_EQ(m.good, 1);
    CHECK(m.valid);
    tp_rone_msp430_read(&m, &s);
    check_hand_sensors(&s);
    CHECK_EQ(tp_rone_msp430_bump(&m), 0xA5);
    CHECK_EQ(tp_rone_msp430_battery_cv(&m), 700);
    CHECK_EQ(tp_rone_msp430_version(&m), 0x9A);
}

/* ---- the receive window -------------------------------------------------------- */

static void test_window_rules(void)
{
    static const uint8_t garbage[7] = {0x42, 0x4F, 0x00, 0x54, 0x42, 0x42, 0x4F};
    tp_rone_msp430 m;
    uint8_t f[26], v0[26];
    unsigned byte, bit;

    /* version 0: taken, not valid */
    memcpy(v0, SENSOR_FRAME, 26);
    v0[19] = 0;
    v0[25] = (uint8_t)(v0[25] - 0x9A); /* the sum without it */
    memset(&m, 0, sizeof m);
    feed(&m, v0, 26);
    CHECK_EQ(m.good, 1);
    CHECK(!m.valid);
    /* garbage before: found; back to back: no resync */
    memset(&m, 0, sizeof m);
    feed(&m, garbage, 7);
    feed(&m, SENSOR_FRAME, 26);
    feed(&m, SENSOR_FRAME, 26);
    CHECK_EQ(m.good, 2);
    CHECK_EQ(m.resyncs, 0);
    CHECK_EQ(m.bad_sum, 0);
    /* the stream slips by 7 bytes: found again, counted */
    feed(&m, garbage, 7);
    feed(&m, SENSOR_FRAME, 26);
    CHECK_EQ(m.good, 3);
    CHECK_EQ(m.resyncs, 1);
    /* a bad sum: not taken, counted; the next frame a frame later is in step */
    memcpy(f, SENSOR_FRAME, 26);
    f[3] = 0x00;
    feed(&m, f, 26);
    CHECK_EQ(m.good, 3);
    CHECK_EQ(m.bad_sum, 1);
    CHECK_EQ(tp_rone_msp430_bump(&m), 0xA5); /* the last good one stays */
    feed(&m, SENSOR_FRAME, 26);
    CHECK_EQ(m.good, 4);
    CHECK_EQ(m.resyncs, 1);
    /* any one bit wrong anywhere: not a frame */
    for (byte = 0; byte < 26; byte++) {
        for (bit = 0; bit < 8; bit++) {
            memset(&m, 0, sizeof m);
            memcpy(f, SENSOR_FRAME, 26);
            f[byte] ^= (uint8_t)(1u << bit);
            feed(&m, f, 26);
            CHECK_EQ(m.good, 0);
            CHECK_EQ(m.bad_sum, byte >= 3 ? 1u : 0u);
        }
    }
}

/* ---- on the bus ------------------------------------------------------------------ */

static void to_mid_ms(rig *r);
static void to_frame_end(rig *r);

static void set_sensors(msp430m *s)
{
    s->bump = 0xA5;
    s->accel[0] = 32752;
    s->accel[1] = -32752;
    s->accel[2] = 16;
    s->gyro[0] = 0x1234;
    s->gyro[1] = -292;
    s->gyro[2] = 0;
    s->vbat = 200;
    s->usb = 1;
    s->power_button = 0;
    s->version = 0x9A;
}

static int sessions_ok(const rig *r)
{
    unsigned i;
    for (i = r->m.sessions > RSPIM_TRACE ? r->m.sessions - RSPIM_TRACE : 0; i < r->m.sessions; i++) {
        const rspim_session *s = rspim_session_at(&r->m, i);
        if (!s || s->bytes == 0)
            continue;
        if (s->code == TP_RONE_SPI_MSP430 && (s->mode != 1 || s->hz != 1923076 || s->bytes != 1))
            return 0;
        if (s->code == TP_RONE_SPI_RADIO && (s->mode != 0 || s->hz != 5000000))
            return 0;
        if (s->code != TP_RONE_SPI_MSP430 && s->code != TP_RONE_SPI_RADIO)
            return 0;
    }
    return 1;
}

static void start(rig *r)
{
    unsigned i;
    rig_init(r, NRFM_PLUS);
    set_sensors(&r->msp);
    CHECK_EQ(rig_start(r, 1), 0);
    for (i = 0; i < 15; i++)
        r->msp_drv.leds[i] = (uint8_t)(i + 1);
    tp_rone_msp430_set_system_led(&r->msp_drv, 0x80);
    /* the buttons released (pulled up outside), red and blue pressed */
    rspim_drive(&r->m, 5, 1, 0);
    rspim_drive(&r->m, 5, 2, 1);
    rspim_drive(&r->m, 5, 3, 0);
}

static void test_on_the_bus(void)
{
    static rig r;
    tp_rone_msp430_sensors s;
    start(&r);
    /* PF1..PF3 plain inputs */
    CHECK_EQ(r.m.port[5].dir & 0x0E, 0);
    CHECK_EQ(r.m.port[5].den & 0x0E, 0x0E);
    CHECK_EQ(r.m.port[5].afsel & 0x0E, 0);
    CHECK_EQ(tp_rone_buttons_read(), 0x05);
    rig_run(&r, 200000);
    /* one byte each millisecond, each its own selection, in mode 1 at 2 MHz
     * or less, with the radio's interrupt masked around it */
    CHECK(r.systicks >= 199);
    CHECK_EQ(r.msp.bytes, r.systicks);
    CHECK_EQ(r.msp_drv.dev.xfers, r.systicks);
    CHECK_EQ(r.m.selects[1], r.systicks);
    CHECK_EQ(r.quiet_on, r.systicks);
    CHECK(sessions_ok(&r));
    /* the MSP430 found the frames and took them: exactly the hand-built one */
    CHECK(r.msp.frames_ok >= 6);
    CHECK_EQ(r.msp.bad_sum + r.msp.lost_code, 0);
    CHECK(memcmp(r.msp.last_cmd_frame, CMD_FRAME, 26) == 0);
    CHECK_EQ(r.msp.sysled, 0x80);
    CHECK_EQ(r.msp.buttons, 0x05);
    CHECK_EQ(r.msp.leds[14], 15);
    /* and the driver its sensor frames */
    CHECK(r.msp_drv.good >= 5);
    CHECK(r.msp_drv.valid);
    CHECK_EQ(r.msp_drv.bad_sum + r.msp_drv.resyncs, 0);
    tp_rone_msp430_read(&r.msp_drv, &s);
    check_hand_sensors(&s);
    CHECK_EQ(tp_rone_msp430_buttons(&r.msp_drv), 0x05);
    CHECK_EQ(r.msp.too_fast, 0);
    CHECK(rig_clean(&r));
}

static void test_buttons_and_leds_follow(void)
{
    static rig r;
    const uint8_t leds[15] = {9, 9, 9, 9, 9, 0, 0, 0, 0, 0, 200, 0, 0, 0, 1};
    start(&r);
    rig_run(&r, 100000);
    CHECK_EQ(r.msp.buttons, 0x05);
    rspim_drive(&r.m, 5, 1, 1);
    rspim_drive(&r.m, 5, 2, 0);
    rspim_drive(&r.m, 5, 3, 1);
    tp_rone_msp430_set_leds(&r.msp_drv, leds);
    tp_rone_msp430_set_system_led(&r.msp_drv, 7);
    rig_run(&r, 60000); /* two frames at most */
    CHECK_EQ(r.msp.buttons, 0x02);
    CHECK_EQ(tp_rone_msp430_buttons(&r.msp_drv), 0x02);
    CHECK(memcmp(r.msp.leds, leds, 15) == 0);
    CHECK_EQ(r.msp.sysled, 7);
    CHECK(rig_clean(&r));
}

static void test_resync_after_garbage(void)
{
    static rig r;
    static const uint8_t junk[5] = {0x42, 0x4F, 0x54, 0x00, 0x99};
    tp_rone_spi_dev raw;
    uint32_t good, ok, bad;
    unsigned i;

    start(&r);
    rig_run(&r, 130000); /* the MSP430 answers from its third frame on */
    good = r.msp_drv.good;
    CHECK(good >= 2);
    /* MSP430 -> LM3S: bytes slip in between two of its frames */
    to_frame_end(&r);
    good = r.msp_drv.good;
    msp430m_inject(&r.msp, junk, 5);
    rig_run(&r, 100000);
    CHECK_EQ(r.msp_drv.resyncs, 1);
    CHECK(r.msp_drv.good >= good + 2);
    /* the junk's own 'B' 'O' 'T' began a window that failed its sum */
    CHECK_EQ(r.msp_drv.bad_sum, 1);
    /* a bit of a frame's byte 5 flipped on the way: a bad sum, counted,
     * not taken, no resync */
    to_frame_end(&r);
    good = r.msp_drv.good;
    bad = r.msp_drv.bad_sum;
    msp430m_corrupt(&r.msp, 5, 0x08);
    rig_run(&r, 100000);
    CHECK_EQ(r.msp_drv.bad_sum, bad + 1);
    CHECK_EQ(r.msp_drv.resyncs, 1);
    CHECK(r.msp_drv.good >= good + 2);
    CHECK(r.msp_drv.valid);
    /* LM3S -> MSP430: stray bytes from someone else on code 1; the MSP430
     * falls out of step and finds the frames again */
    CHECK_EQ(tp_rone_spi_dev_init(&r.bus, &raw, 1, 1, 2000000, TP_RONE_SPI_QUIET), 0);
    for (i = 0; i < 5; i++) {
        uint8_t in;
        to_mid_ms(&r); /* the MSP430's pace, between the driver's bytes */
        CHECK_EQ(tp_rone_spi_xfer(&r.bus, &raw, &junk[i], &in, 1), 0);
        rig_run(&r, 1);
    }
    ok = r.msp.frames_ok;
    rig_run(&r, 150000);
    CHECK(r.msp.lost_code + r.msp.bad_sum >= 1);
    CHECK(r.msp.frames_ok >= ok + 3);
    CHECK(memcmp(r.msp.last_cmd_frame, CMD_FRAME, 26) == 0);
    CHECK(rig_clean(&r));
}

static void test_power_cycle(void)
{
    static rig r;
    uint32_t normal;
    start(&r);
    rig_run(&r, 130000);
    CHECK(r.msp_drv.valid);
    normal = r.msp.normal;
    tp_rone_msp430_power_cycle(&r.msp_drv);
    rig_run(&r, 60000);
    CHECK(r.msp.power_cycles >= 1);
    CHECK(memcmp(r.msp.last_cmd_frame, RESET_FRAME, 26) == 0);
    CHECK(r.msp.normal <= normal + 1); /* the frame under way finished as it began */
    normal = r.msp.normal;
    /* repeated until the power goes: the board comes back, finds the
     * frames again and takes the next reset too */
    rig_run(&r, 200000);
    CHECK(r.msp.power_cycles >= 3);
    CHECK_EQ(r.msp.normal, normal);
    CHECK(rig_clean(&r));
}

/* ---- sharing the bus ---------------------------------------------------------------- */

typedef struct peer {
    nrfm chip;
    tp_nrf drv;
    tp_rxq q;
    uint8_t qbuf[TP_RXQ_BYTES(64, TP_NRF_MSG_MAX)];
} peer;

static void peer_xfer(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n)
{
    nrfm_xfer(&((peer *)ctx)->chip, tx, rx, n);
}

static void peer_ce(void *ctx, int high)
{
    nrfm_ce(&((peer *)ctx)->chip, high);
}

static void peer_init(peer *p, nrfm_air *air)
{
    tp_nrf_bus b;
    tp_nrf_cfg cfg;
    memset(p, 0, sizeof *p);
    nrfm_init(&p->chip, air, "peer");
    (void)tp_rxq_init(&p->q, p->qbuf, 64, TP_NRF_MSG_MAX);
    b.ctx = p;
    b.xfer = peer_xfer;
    b.ce = peer_ce;
    b.lock = NULL;
    tp_nrf_cfg_rone(&cfg);
    CHECK_EQ(tp_nrf_init(&p->drv, &b, &cfg, &p->q), 0);
}

static void run_with(rig *r, peer *p, uint32_t us)
{
    while (us--) {
        rig_run(r, 1);
        if (nrfm_irq_asserted(&p->chip))
            tp_nrf_irq(&p->drv);
    }
}

/* Run until the rig's clock is half-way between two SysTicks. */
static void to_mid_ms(rig *r)
{
    do
        rig_run(r, 1);
    while (r->us % 1000u != 500u);
}

/* Run until the driver has just taken a sensor frame (the MSP430's next
 * byte is the first of its next frame). */
static void to_frame_end(rig *r)
{
    const uint32_t good = r->msp_drv.good;
    unsigned ms;
    for (ms = 0; ms < 100 && r->msp_drv.good == good; ms++)
        rig_run(r, 1000);
}

static void fill(uint8_t *b, unsigned n, unsigned seed)
{
    unsigned i;
    for (i = 0; i < n; i++)
        b[i] = (uint8_t)(seed * 31u + i * 7u + 3u);
}

static unsigned g_main_sending, g_violations, g_isr_mark, g_tick_mark, g_bytes, g_injected;
static unsigned g_send_bytes, g_fire_at;

/* Interrupts inside transfers: SysTick at one byte of each main-loop send
 * (a different one each time), a radio packet landing during MSP430
 * bytes. */
static void storm(rig *r, int code)
{
    g_bytes++;
    if (!r->in_isr) {
        if (g_main_sending && (r->radio_isrs != g_isr_mark || r->systicks != g_tick_mark))
            g_violations++; /* a handler ran inside the main loop's send */
        if (g_main_sending && g_send_bytes++ == g_fire_at)
            r->systick_pending = 1;
    } else if (code == (int)TP_RONE_SPI_MSP430 && g_bytes % 7u == 0 && g_injected < 200) {
        uint8_t p[32] = {6, TP_NRF_LINK_HDR};
        fill(p + 2, 6, 1000u + g_injected);
        if (nrfm_inject_rx(&r->chip, p, 32, 0))
            g_injected++;
    }
}

static void test_radio_and_msp430_share_the_bus(void)
{
    static rig r;
    static peer p;
    uint8_t msg[30];
    unsigned round, k, sent = 0, heard = 0, landed = 0, sends = 0, want = 0;
    uint32_t frames_at_start;

    start(&r);
    peer_init(&p, &r.air);
    run_with(&r, &p, 130000);
    CHECK(r.msp_drv.valid);
    frames_at_start = r.msp.frames_ok;
    r.on_byte = storm;
    g_violations = g_bytes = g_injected = 0;
    for (round = 0; round < 40; round++) {
        /* the main loop sends a few packets, SysTick due inside each */
        for (k = 0; k < 1 + round % 3; k++) {
            fill(msg, 30, round * 8 + k);
            to_mid_ms(&r);
            g_isr_mark = r.radio_isrs;
            g_tick_mark = r.systicks;
            g_send_bytes = 0;
            g_fire_at = sends++ % 40u;
            g_main_sending = 1;
            CHECK_EQ(rig_send(&r, msg, 30), 1);
            g_main_sending = 0;
            want++;
            CHECK(g_fire_at >= g_send_bytes || r.systicks == g_tick_mark + 1);
            run_with(&r, &p, 900);
        }
        /* the peer sends one */
        fill(msg, 12, 5000 + round);
        CHECK_EQ(tp_nrf_send(&p.drv, msg, 12), 1);
        run_with(&r, &p, 2000);
        /* the round's poll, as the board does */
        rig_poll_radio(&r);
        run_with(&r, &p, 20000);
        /* what each heard this round, whole and in order */
        CHECK_EQ(tp_rxq_count(&p.q), 1 + round % 3);
        for (k = 0; k < tp_rxq_count(&p.q); k++) {
            const tp_rxq_msg *m = tp_rxq_peek(&p.q, k);
            fill(msg, 30, round * 8 + k);
            CHECK(m && m->len == 30 && memcmp(m->data, msg, 30) == 0);
            sent++;
        }
        tp_rxq_release(&p.q, tp_rxq_count(&p.q));
        for (k = 0; k < tp_rxq_count(&r.q); k++) {
            const tp_rxq_msg *m = tp_rxq_peek(&r.q, k);
            CHECK(m && (m->len == 12 || m->len == 6));
            if (m && m->len == 12) {
                fill(msg, 12, 5000 + round);
                CHECK(memcmp(m->data, msg, 12) == 0);
                heard++;
            } else {
                landed++;
            }
        }
        tp_rxq_release(&r.q, tp_rxq_count(&r.q));
    }
    r.on_byte = NULL;
    run_with(&r, &p, 5000);

    CHECK_EQ(g_violations, 0);
    CHECK(r.deferred > 100);
    CHECK_EQ(r.bus.collisions, 0);
    CHECK_EQ(r.taken_while_quiet, 0);
    CHECK_EQ(sent, want);
    CHECK_EQ(want, 79);
    CHECK_EQ(heard, 40);
    CHECK(g_injected > 20);
    CHECK_EQ(landed + tp_rxq_count(&r.q), g_injected);
    CHECK_EQ(r.nrf.drop_len + r.nrf.drop_header + r.nrf.drop_queue, 0);
    /* the MSP430 link never missed a frame */
    CHECK(r.msp.frames_ok - frames_at_start >= r.systicks / 26u - 40u);
    CHECK_EQ(r.msp.bad_sum + r.msp.lost_code, 0);
    CHECK_EQ(r.msp_drv.bad_sum + r.msp_drv.resyncs, 0);
    CHECK_EQ(r.msp.too_fast, 0);
    CHECK(memcmp(r.msp.last_cmd_frame, CMD_FRAME, 26) == 0);
    CHECK(sessions_ok(&r));
    CHECK(rig_clean(&r));
    CHECK_EQ(p.chip.misuse, 0);
}

/* The quiet hook alone keeps the radio's interrupt out of an MSP430 byte
 * (here with the lock broken and the tick run from the main loop); without
 * it the handler runs right inside the byte and finds the bus busy. */
static void land_in_msp430_byte(rig *r, int code)
{
    if (code == (int)TP_RONE_SPI_MSP430) {
        uint8_t p[32] = {2, TP_NRF_LINK_HDR, 'q', 'q'};
        nrfm_inject_rx(&r->chip, p, 32, 0);
    }
}

static void test_quiet_keeps_the_radio_out(void)
{
    static rig r;
    unsigned i, with_quiet;
    for (with_quiet = 1;; with_quiet = 0) {
        start(&r);
        rig_run(&r, 3000);
        r.broken_lock = 1;
        r.msp_up = 0; /* not from SysTick: */
        if (!with_quiet)
            r.hooks.quiet = NULL;
        for (i = 0; i < 3; i++) {
            to_mid_ms(&r);
            r.on_byte = land_in_msp430_byte;
            tp_rone_msp430_tick(&r.msp_drv); /* from the main loop */
            r.on_byte = NULL;
        }
        if (with_quiet) {
            CHECK_EQ(r.taken_while_quiet, 0);
            CHECK_EQ(r.bus.collisions, 0);
            CHECK(r.radio_isrs >= 1); /* taken once the quiet ended */
            CHECK_EQ(tp_rxq_count(&r.q), 3);
            CHECK(rig_clean(&r));
        } else {
            CHECK(r.taken_while_quiet >= 1);
            CHECK(r.bus.collisions >= 1);
            break;
        }
    }
}

/* A caller breaking the convention (the MSP430 ticked from a handler above
 * the board's level, the lock masking nothing): its transfers are refused
 * while the main loop's are under way, never interleaved, and retried. */
static void fast_tick(rig *r)
{
    tp_rone_msp430_tick(&r->msp_drv);
}

static void fast_at_every_byte(rig *r, int code)
{
    (void)code;
    if (!r->in_fast)
        r->fast_pending = 1;
}

static void test_broken_lock_refused_not_interleaved(void)
{
    static rig r;
    static peer p;
    uint8_t msg[30];
    unsigned k;
    start(&r);
    peer_init(&p, &r.air);
    run_with(&r, &p, 60000);
    r.broken_lock = 1;
    r.fast = fast_tick;
    for (k = 0; k < 10; k++) {
        fill(msg, 30, k);
        r.on_byte = fast_at_every_byte;
        CHECK_EQ(rig_send(&r, msg, 30), 1);
        r.on_byte = NULL;
        run_with(&r, &p, 2000);
    }
    CHECK(r.bus.collisions > 10);
    CHECK_EQ(r.msp_drv.bus_refused, r.bus.collisions);
    CHECK_EQ(tp_rxq_count(&p.q), 10);
    for (k = 0; k < 10; k++) {
        const tp_rxq_msg *m = tp_rxq_peek(&p.q, k);
        fill(msg, 30, k);
        CHECK(m && m->len == 30 && memcmp(m->data, msg, 30) == 0);
    }
    r.fast = NULL;
    run_with(&r, &p, 60000);
    CHECK_EQ(r.msp.bad_sum + r.msp.lost_code, 0);
    CHECK_EQ(r.msp_drv.bad_sum, 0);
    r.broken_lock = 0;
    CHECK(rig_clean(&r));
}

int main(void)
{
    RUN(test_command_frames_by_hand);
    RUN(test_sensor_frame_by_hand);
    RUN(test_window_rules);
    RUN(test_on_the_bus);
    RUN(test_buttons_and_leds_follow);
    RUN(test_resync_after_garbage);
    RUN(test_power_cycle);
    RUN(test_radio_and_msp430_share_the_bus);
    RUN(test_quiet_keeps_the_radio_out);
    RUN(test_broken_lock_refused_not_interleaved);
    return check_report("test_rone_msp430");
}
