/* test_rone_spi.c - the r-one's SPI bus driver (firmware/drivers/rone_spi)
 * against the register model of SSI0, the GPIO ports and the decoder
 * (rone_spi_model.h), and the nRF24L01 driver on it through the radio's
 * adapter, the radio model at code 2 (rone_rig.h).
 *
 * The drivers are built with TP_RONE_SPI_MODEL_HOOKS: their register
 * accesses go to the model. */
#include <string.h>

#include "check.h"
#include "rone_rig.h"
#include "rone_spi.h"
#include "rone_spi_model.h"

/* ---- a device that records what it gets ---------------------------------- */

typedef struct probe {
    rspim_device dev;
    int selected;
    unsigned selects;
    uint8_t got[256];
    unsigned n;
} probe;

static int g_selected_now; /* probes selected at once */
static unsigned g_overlaps;

static void probe_select(void *ctx, int on)
{
    probe *p = (probe *)ctx;
    if (on) {
        if (g_selected_now++)
            g_overlaps++;
        p->selects++;
    } else {
        g_selected_now--;
    }
    p->selected = on;
}

static uint8_t probe_byte(void *ctx, uint8_t mosi)
{
    probe *p = (probe *)ctx;
    if (p->n < sizeof p->got)
        p->got[p->n++] = mosi;
    return (uint8_t)~mosi;
}

static void probe_plug(probe *p, rspim *m, unsigned code, const char *name, uint8_t mode, uint32_t max_hz)
{
    memset(p, 0, sizeof *p);
    p->dev.name = name;
    p->dev.mode = mode;
    p->dev.max_hz = max_hz;
    p->dev.ctx = p;
    p->dev.select = probe_select;
    p->dev.byte = probe_byte;
    rspim_plug(m, code, &p->dev);
}

static void model_fresh(rspim *m)
{
    rspim_init(m);
    rspim_attach(m);
    g_selected_now = 0;
    g_overlaps = 0;
}

static int model_clean(const rspim *m)
{
    if (rspim_misuse_total(m))
        fprintf(stderr, "  first misuse: %s\n", m->first_misuse);
    return rspim_misuse_total(m) == 0 && m->sel == -1;
}

/* ---- the clock ------------------------------------------------------------- */

/* The fastest clock at or below the limit, by brute force over every
 * prescaler and serial clock rate. */
static uint32_t best_by_search(uint32_t sysclk, uint32_t max_hz)
{
    uint32_t cps, scr, best = 0;
    for (cps = 2; cps <= 254; cps += 2)
        for (scr = 0; scr <= 255; scr++) {
            const uint32_t hz = sysclk / (cps * (scr + 1));
            if (hz <= max_hz && hz > best)
                best = hz;
        }
    return best;
}

static void test_divisors(void)
{
    static const uint32_t rates[] = {5000000, 2000000, 8000000, 6250000, 25000000, 100000000, 1000000,
                                     400000, 100000, 10000, 1000, 769};
    uint8_t cpsr, scr;
    unsigned i;
    CHECK_EQ(tp_rone_spi_divisors(50000000, 5000000, &cpsr, &scr), 5000000);
    CHECK_EQ(cpsr, 2);
    CHECK_EQ(scr, 4);
    /* the MSP430's 2 MHz: 50 MHz / 26 (the r-one's firmware rounds up, to 2.08 MHz) */
    CHECK_EQ(tp_rone_spi_divisors(50000000, 2000000, &cpsr, &scr), 1923076);
    CHECK_EQ(cpsr, 2);
    CHECK_EQ(scr, 12);
    /* at most half the system clock */
    CHECK_EQ(tp_rone_spi_divisors(50000000, 100000000, &cpsr, &scr), 25000000);
    for (i = 0; i < sizeof rates / sizeof rates[0]; i++) {
        uint32_t hz = tp_rone_spi_divisors(50000000, rates[i], &cpsr, &scr);
        CHECK(hz <= rates[i]);
        CHECK_EQ(hz, best_by_search(50000000, rates[i]));
        CHECK_EQ(hz, 50000000u / ((uint32_t)cpsr * (scr + 1u)));
        CHECK(cpsr >= 2 && cpsr % 2 == 0);
    }
    /* too slow, zero */
    CHECK_EQ(tp_rone_spi_divisors(50000000, 768, &cpsr, &scr), 0);
    CHECK_EQ(tp_rone_spi_divisors(50000000, 0, &cpsr, &scr), 0);
    CHECK_EQ(tp_rone_spi_divisors(0, 1000, &cpsr, &scr), 0);
}

/* ---- init ---------------------------------------------------------------------- */

static void test_init(void)
{
    rspim m;
    tp_rone_spi bus;
    probe sd;
    model_fresh(&m);
    probe_plug(&sd, &m, 5, "SD card", 0, 25000000);
    /* a warm restart: the decoder left enabled on the SD card */
    m.rcgc2 = 0x41;
    m.port[6].dir = m.port[6].den = m.port[6].data = 0x01;
    m.port[0].dir = m.port[0].den = 0xC8;
    m.port[0].afsel = 0x37;
    m.port[0].data = TP_RONE_SPI_CODE_BITS(5);
    m.sel = 5;
    sd.selected = 1;
    g_selected_now = 1;
    CHECK_EQ(tp_rone_spi_init(&bus, 50000000, NULL), 0);
    CHECK_EQ(m.sel, -1);
    CHECK(!sd.selected);
    CHECK_EQ(sd.selects, 0); /* nothing got selected on the way */
    CHECK(m.rcgc1 & (1u << 4));
    CHECK(m.rcgc2 & 0x01);
    CHECK(m.rcgc2 & 0x40);
    CHECK_EQ(m.port[0].afsel & 0x34, 0x34); /* PA2, PA4, PA5 on SSI0 */
    CHECK_EQ(m.port[0].afsel & 0xC8, 0x00); /* PA3, PA6, PA7 GPIO */
    CHECK_EQ(m.port[0].dir & 0xC8, 0xC8);
    CHECK_EQ(m.port[0].den & 0xFC, 0xFC);
    CHECK_EQ(rspim_pin(&m, 0, 3) | rspim_pin(&m, 0, 6) | rspim_pin(&m, 0, 7), 0);
    CHECK_EQ(rspim_pin(&m, 6, 0), 0);
    CHECK_EQ(m.cr1 & 0x2, 0); /* disabled until a transfer sets it up */
    CHECK(model_clean(&m));
    CHECK_EQ(tp_rone_spi_init(NULL, 50000000, NULL), -1);
    CHECK_EQ(tp_rone_spi_init(&bus, 0, NULL), -1);
}

/* ---- transfers ------------------------------------------------------------------- */

static void test_each_device_its_code_mode_clock(void)
{
    rspim m;
    tp_rone_spi bus;
    probe msp, radio, dev5;
    tp_rone_spi_dev d_msp, d_radio, d_5;
    struct {
        tp_rone_spi_dev *d;
        probe *p;
        unsigned code, mode;
        uint32_t hz;
    } order[] = {{&d_radio, &radio, 2, 0, 5000000}, {&d_radio, &radio, 2, 0, 5000000},
                 {&d_msp, &msp, 1, 1, 1923076},     {&d_5, &dev5, 5, 3, 1000000},
                 {&d_msp, &msp, 1, 1, 1923076},     {&d_radio, &radio, 2, 0, 5000000}};
    unsigned i, k, total = 0;
    uint8_t tx[12], rx[12];

    model_fresh(&m);
    probe_plug(&msp, &m, 1, "MSP430", 1, 2100000);
    probe_plug(&radio, &m, 2, "radio", 0, 8000000);
    probe_plug(&dev5, &m, 5, "a mode 3 device", 3, 1000000);
    CHECK_EQ(tp_rone_spi_init(&bus, 50000000, NULL), 0);
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &d_msp, 1, 1, 2000000, TP_RONE_SPI_QUIET), 0);
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &d_radio, 2, 0, 5000000, 0), 0);
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &d_5, 5, 3, 1000000, 0), 0);
    CHECK_EQ(tp_rone_spi_dev_hz(&bus, &d_msp), 1923076);
    CHECK_EQ(tp_rone_spi_dev_hz(&bus, &d_radio), 5000000);
    CHECK_EQ(tp_rone_spi_dev_hz(&bus, &d_5), 1000000);
    for (i = 0; i < sizeof order / sizeof order[0]; i++) {
        const unsigned n = 1 + (i * 5) % 12, had = order[i].p->n;
        const rspim_session *s;
        for (k = 0; k < n; k++)
            tx[k] = (uint8_t)(i * 16 + k);
        CHECK_EQ(tp_rone_spi_xfer(&bus, order[i].d, tx, rx, n), 0);
        for (k = 0; k < n; k++)
            CHECK_EQ(rx[k], (uint8_t)~tx[k]);
        /* the bytes went to that device, and to no other */
        total += n;
        CHECK_EQ(order[i].p->n, had + n);
        CHECK(memcmp(order[i].p->got + had, tx, n) == 0);
        CHECK_EQ(msp.n + radio.n + dev5.n, total);
        s = rspim_session_at(&m, m.sessions - 1);
        CHECK(s != NULL);
        if (!s)
            continue;
        CHECK_EQ(s->code, order[i].code);
        CHECK_EQ(s->mode, order[i].mode);
        CHECK_EQ(s->hz, order[i].hz);
        CHECK_EQ(s->bytes, n);
        CHECK_EQ(m.sel, -1); /* nothing left selected */
    }
    CHECK_EQ(m.sessions, sizeof order / sizeof order[0]);
    CHECK_EQ(g_overlaps, 0);
    /* SSI0 set up again only when the device changed: 5 changes */
    CHECK_EQ(bus.reconfigs, 5);
    CHECK_EQ(d_radio.xfers, 3);
    CHECK_EQ(d_msp.xfers, 2);
    CHECK_EQ(d_5.xfers, 1);
    CHECK_EQ(bus.timeouts + bus.collisions, 0);
    CHECK(model_clean(&m));
    /* rx may be NULL */
    k = dev5.n;
    CHECK_EQ(tp_rone_spi_xfer(&bus, &d_5, tx, NULL, 3), 0);
    CHECK_EQ(dev5.n, k + 3);
    CHECK(model_clean(&m));
}

static void test_refused(void)
{
    rspim m;
    tp_rone_spi bus;
    tp_rone_spi_dev d, unmade;
    probe radio;
    uint8_t tx[4] = {1, 2, 3, 4}, rx[4];
    unsigned acc;
    model_fresh(&m);
    probe_plug(&radio, &m, 2, "radio", 0, 8000000);
    CHECK_EQ(tp_rone_spi_init(&bus, 50000000, NULL), 0);
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &d, 2, 0, 5000000, 0), 0);
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &unmade, 8, 0, 5000000, 0), -1); /* no code 8 */
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &unmade, 2, 4, 5000000, 0), -1); /* no mode 4 */
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &unmade, 2, 0, 100, 0), -1);     /* too slow */
    CHECK_EQ(tp_rone_spi_dev_init(NULL, &unmade, 2, 0, 5000000, 0), -1);
    acc = m.accesses;
    memset(rx, 0, sizeof rx);
    CHECK_EQ(tp_rone_spi_xfer(&bus, &unmade, tx, rx, 4), -1);
    CHECK(rx[0] == 0xFF && rx[3] == 0xFF);
    CHECK_EQ(tp_rone_spi_xfer(&bus, NULL, tx, rx, 4), -1);
    CHECK_EQ(tp_rone_spi_xfer(NULL, &d, tx, rx, 4), -1);
    CHECK_EQ(tp_rone_spi_xfer(&bus, &d, NULL, rx, 4), -1);
    /* the bus in a transfer already (a caller broke the convention) */
    bus.busy = 1;
    memset(rx, 0, sizeof rx);
    CHECK_EQ(tp_rone_spi_xfer(&bus, &d, tx, rx, 4), -1);
    CHECK(rx[0] == 0xFF && rx[3] == 0xFF);
    CHECK_EQ(bus.collisions, 1);
    CHECK_EQ(m.accesses, acc); /* nothing touched */
    CHECK_EQ(radio.n, 0);
    bus.busy = 0;
    CHECK_EQ(tp_rone_spi_xfer(&bus, &d, tx, rx, 0), 0); /* an empty transfer: a select, no byte */
    CHECK_EQ(radio.n, 0);
    CHECK(model_clean(&m));
}

/* The shifter stops: every wait is bounded, the transfer ends with the
 * decoder off and is counted; the next one sets SSI0 up afresh. */
static void test_timeout_bounded(void)
{
    rspim m;
    tp_rone_spi bus;
    tp_rone_spi_dev d;
    probe radio;
    uint8_t tx[20], rx[20];
    unsigned acc, k;
    uint32_t rc0;

    model_fresh(&m);
    m.quiet = 1;
    probe_plug(&radio, &m, 2, "radio", 0, 8000000);
    CHECK_EQ(tp_rone_spi_init(&bus, 50000000, NULL), 0);
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &d, 2, 0, 5000000, 0), 0);
    for (k = 0; k < sizeof tx; k++)
        tx[k] = (uint8_t)k;
    m.stall = 1;
    acc = m.accesses;
    memset(rx, 0, sizeof rx);
    CHECK_EQ(tp_rone_spi_xfer(&bus, &d, tx, rx, sizeof tx), -2);
    CHECK(m.accesses - acc < 4u * TP_RONE_SPI_SPIN_MAX + 100u);
    for (k = 0; k < sizeof rx; k++)
        CHECK_EQ(rx[k], 0xFF);
    CHECK_EQ(d.timeouts, 1);
    CHECK_EQ(d.xfers, 1);
    CHECK_EQ(bus.timeouts, 1);
    CHECK_EQ(m.sel, -1);
    CHECK(!bus.busy);
    /* the only misuse: the select went while a byte was stuck in the shifter */
    CHECK_EQ(rspim_misuse_total(&m), m.misuse[RSPIM_MIS_SELECT_BUSY]);
    /* still stuck: the next transfer never selects anything */
    acc = m.selects[2];
    CHECK_EQ(tp_rone_spi_xfer(&bus, &d, tx, rx, 2), -2);
    CHECK_EQ(m.selects[2], acc);
    CHECK_EQ(d.timeouts, 2);
    /* unstuck */
    m.stall = 0;
    rspim_wait_us(&m, 100);
    memset(m.misuse, 0, sizeof m.misuse);
    rc0 = bus.reconfigs;
    CHECK_EQ(tp_rone_spi_xfer(&bus, &d, tx, rx, 4), 0);
    CHECK_EQ(bus.reconfigs, rc0 + 1);
    CHECK_EQ(rx[0], (uint8_t)~tx[0]);
    CHECK_EQ(rx[3], (uint8_t)~tx[3]);
    CHECK(model_clean(&m));
}

/* The model catches what the driver must never do (so the tests above can
 * fail): each misuse by hand. */
static void raw_byte(uint8_t b)
{
    rspim_wr(0x40008008u, b);
}

static void test_model_flags_misuse(void)
{
    rspim m;
    tp_rone_spi bus;
    tp_rone_spi_dev radio_mode1, msp_fast;
    probe msp, radio;
    uint8_t b = 0x55, rx;

    model_fresh(&m);
    m.quiet = 1;
    probe_plug(&msp, &m, 1, "MSP430", 1, 2100000);
    probe_plug(&radio, &m, 2, "radio", 0, 8000000);
    /* gated */
    rspim_wr(0x40008004u, 2);
    CHECK_EQ(m.misuse[RSPIM_MIS_CLOCK_GATED], 1);
    CHECK_EQ(tp_rone_spi_init(&bus, 50000000, NULL), 0);
    /* the radio in mode 1, the MSP430 at 5 MHz */
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &radio_mode1, 2, 1, 5000000, 0), 0);
    CHECK_EQ(tp_rone_spi_dev_init(&bus, &msp_fast, 1, 1, 5000000, 0), 0);
    CHECK_EQ(tp_rone_spi_xfer(&bus, &radio_mode1, &b, &rx, 1), 0);
    CHECK_EQ(m.misuse[RSPIM_MIS_MODE], 1);
    CHECK_EQ(tp_rone_spi_xfer(&bus, &msp_fast, &b, &rx, 1), 0);
    CHECK_EQ(m.misuse[RSPIM_MIS_FAST], 1);
    /* a byte with the decoder disabled */
    raw_byte(0x12);
    rspim_wait_us(&m, 10);
    CHECK_EQ(m.misuse[RSPIM_MIS_NO_DEVICE], 1);
    (void)rspim_rd(0x40008008u);
    /* CR0 while enabled */
    rspim_wr(0x40008000u, 0x0407);
    CHECK_EQ(m.misuse[RSPIM_MIS_SSI_CONFIG], 1);
    /* the code changed while enabled */
    rspim_wr(0x40004000u + (0xC8u << 2), TP_RONE_SPI_CODE_BITS(1));
    rspim_wr(0x40026000u + (0x01u << 2), 1);
    CHECK_EQ(m.sel, 1);
    rspim_wr(0x40004000u + (0xC8u << 2), TP_RONE_SPI_CODE_BITS(2));
    CHECK_EQ(m.misuse[RSPIM_MIS_CODE_ON], 1);
    /* deselected while a byte shifts */
    raw_byte(0x34);
    rspim_wr(0x40026000u + (0x01u << 2), 0);
    CHECK_EQ(m.misuse[RSPIM_MIS_SELECT_BUSY], 1);
    rspim_wait_us(&m, 10); /* it finishes with nobody selected */
    CHECK_EQ(m.misuse[RSPIM_MIS_NO_DEVICE], 2);
    /* an SSI pin taken away */
    rspim_wr(0x40004420u, 0x00);
    rspim_wr(0x40004000u + (0xC8u << 2), TP_RONE_SPI_CODE_BITS(2));
    rspim_wr(0x40026000u + (0x01u << 2), 1);
    raw_byte(0x56);
    rspim_wait_us(&m, 10);
    CHECK(m.misuse[RSPIM_MIS_PINS] >= 3);
    CHECK_EQ(m.misuse[RSPIM_MIS_OFFSET], 0);
    (void)rspim_rd(0x40008100u);
    CHECK_EQ(m.misuse[RSPIM_MIS_OFFSET], 1);
}

/* ---- the radio on the bus -------------------------------------------------------- */

typedef struct peer {
    nrfm chip;
    tp_nrf drv;
    tp_rxq q;
    uint8_t qbuf[TP_RXQ_BYTES(16, TP_NRF_MSG_MAX)];
} peer;

static void peer_xfer(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n)
{
    nrfm_xfer(&((peer *)ctx)->chip, tx, rx, n);
}

static void peer_ce(void *ctx, int high)
{
    nrfm_ce(&((peer *)ctx)->chip, high);
}

/* Another r-one on the air, its radio on a plain bus, polled. */
static void peer_init(peer *p, nrfm_air *air)
{
    tp_nrf_bus b;
    tp_nrf_cfg cfg;
    memset(p, 0, sizeof *p);
    nrfm_init(&p->chip, air, "peer");
    (void)tp_rxq_init(&p->q, p->qbuf, 16, TP_NRF_MSG_MAX);
    b.ctx = p;
    b.xfer = peer_xfer;
    b.ce = peer_ce;
    b.lock = NULL;
    tp_nrf_cfg_rone(&cfg);
    CHECK_EQ(tp_nrf_init(&p->drv, &b, &cfg, &p->q), 0);
}

static void peer_poll(peer *p)
{
    if (nrfm_irq_asserted(&p->chip))
        tp_nrf_irq(&p->drv);
}

static void run_with(rig *r, peer *p, uint32_t us)
{
    while (us--) {
        rig_run(r, 1);
        peer_poll(p);
    }
}

static int sessions_ok(const rig *r, unsigned from)
{
    unsigned i;
    for (i = from; i < r->m.sessions; i++) {
        const rspim_session *s = rspim_session_at(&r->m, i);
        if (!s || s->bytes == 0)
            continue;
        if (s->code == TP_RONE_SPI_RADIO && (s->mode != 0 || s->hz != 5000000))
            return 0;
        if (s->code == TP_RONE_SPI_MSP430 && (s->mode != 1 || s->hz != 1923076))
            return 0;
        if (s->code != TP_RONE_SPI_RADIO && s->code != TP_RONE_SPI_MSP430)
            return 0;
    }
    return 1;
}

static void test_radio_on_the_bus(void)
{
    static rig r;
    peer p;
    const uint8_t msg[5] = {9, 8, 7, 6, 5}, back[3] = {1, 2, 3};
    const tp_rxq_msg *got;
    unsigned k;

    rig_init(&r, NRFM_PLUS);
    peer_init(&p, &r.air);
    CHECK_EQ(rig_start(&r, 0), 0);
    /* CE on PB2: an output, low through init, then high to listen */
    CHECK(r.m.port[1].dir & 0x04);
    CHECK_EQ(r.m.port[1].afsel & 0x04, 0);
    CHECK(r.chip.ce);
    /* IRQ on PC5: input, weak pull-up, one falling edge, unmasked */
    CHECK_EQ(r.m.port[2].dir & 0x20, 0);
    CHECK(r.m.port[2].pur & 0x20);
    CHECK(r.m.port[2].den & 0x20);
    CHECK_EQ(r.m.port[2].is & 0x20, 0);
    CHECK_EQ(r.m.port[2].ibe & 0x20, 0);
    CHECK_EQ(r.m.port[2].iev & 0x20, 0);
    CHECK(r.m.port[2].im & 0x20);
    run_with(&r, &p, 2000);
    CHECK_EQ(r.chip.state, NRFM_RX);
    for (k = 0; k < 5; k++) {
        CHECK_EQ(r.chip.addr_p0[k], 0xE7);
        CHECK_EQ(r.chip.tx_addr[k], 0xE7);
    }
    CHECK_EQ(r.chip.reg[0x05], 2);
    CHECK_EQ(r.chip.reg[0x1D], 0x01);
    CHECK(r.nrf.dyn_ack);
    /* out */
    CHECK_EQ(rig_send(&r, msg, 5), 1);
    run_with(&r, &p, 1500);
    CHECK_EQ(tp_rxq_count(&p.q), 1);
    got = tp_rxq_peek(&p.q, 0);
    CHECK(got && got->len == 5 && memcmp(got->data, msg, 5) == 0);
    CHECK_EQ(r.chip.state, NRFM_RX); /* back to listening (TX_DS by the interrupt) */
    /* in: the peer's packet, through PC5's falling edge and the handler */
    k = r.radio_isrs;
    CHECK_EQ(tp_nrf_send(&p.drv, back, 3), 1);
    run_with(&r, &p, 1500);
    CHECK(r.radio_isrs > k);
    CHECK_EQ(tp_rxq_count(&r.q), 1);
    got = tp_rxq_peek(&r.q, 0);
    CHECK(got && got->len == 3 && memcmp(got->data, back, 3) == 0);
    CHECK_EQ(rspim_pin(&r.m, 2, 5), 1); /* the line is up again */
    CHECK(sessions_ok(&r, 0));
    CHECK_EQ(r.radio_bus.dev.timeouts, 0);
    CHECK(r.radio_bus.dev.xfers > 20);
    CHECK(rig_clean(&r));
    CHECK_EQ(p.chip.misuse, 0);
}

/* Edges, not levels: after the handler clears PC5's edge the line may stay
 * low (the chip still has a flag up) and no new edge comes: the per-round
 * poll serves it.  A level-sensitive line whose handler cannot clear the
 * chip would interrupt again at once, forever. */
static void test_irq_edge_and_poll(void)
{
    static rig r;
    uint8_t p1[32] = {2, TP_NRF_LINK_HDR, 'a', 'b'};
    unsigned isrs, n;

    rig_init(&r, NRFM_PLUS);
    CHECK_EQ(rig_start(&r, 0), 0);
    rig_run(&r, 2000);
    /* a packet lands while the line's edge is lost (cleared, not served) */
    r.gpioc_off = 1;
    nrfm_inject_rx(&r.chip, p1, 32, 0);
    rig_interrupts(&r);
    CHECK(rspim_irq(&r.m, 2));
    tp_rone_nrf_irq_clear();
    CHECK(!rspim_irq(&r.m, 2));
    r.gpioc_off = 0;
    isrs = r.radio_isrs;
    p1[2] = 'c';
    nrfm_inject_rx(&r.chip, p1, 32, 0); /* the line is low already: no edge */
    rig_run(&r, 500);
    CHECK_EQ(r.radio_isrs, isrs);
    CHECK(tp_rone_nrf_irq_low());
    CHECK_EQ(tp_rxq_count(&r.q), 0);
    /* the round's poll */
    rig_poll_radio(&r);
    CHECK_EQ(tp_rxq_count(&r.q), 2);
    CHECK(!tp_rone_nrf_irq_low());
    /* from then on edges again */
    p1[2] = 'd';
    nrfm_inject_rx(&r.chip, p1, 32, 0);
    rig_run(&r, 10);
    CHECK_EQ(r.radio_isrs, isrs + 1);
    CHECK_EQ(tp_rxq_count(&r.q), 3);
    CHECK(rig_clean(&r));

    /* the same pin level-sensitive (low), the chip's flag stuck: a handler
     * that clears PC5 and cannot reach the chip is entered again at once */
    nrfm_inject_rx(&r.chip, p1, 32, 0);
    rspim_nrf_irq_sync(&r.nrfg);
    rspim_wr(0x40006404u, 0x20); /* GPIOIS: PC5 level */
    for (n = 0; n < 1000 && rspim_irq(&r.m, 2); n++)
        tp_rone_nrf_irq_clear();
    CHECK_EQ(n, 1000);
    /* edge-sensitive: once */
    rspim_wr(0x40006404u, 0x00);
    tp_rone_nrf_irq_clear();
    for (n = 0; n < 1000 && rspim_irq(&r.m, 2); n++)
        tp_rone_nrf_irq_clear();
    CHECK_EQ(n, 0);
}

/* The radio's interrupt (a packet landing) at every byte of a main-loop
 * send: the lock keeps it out until the send is over; both packets come
 * through whole. */
static unsigned g_byte_at, g_bytes, g_violations, g_isrs_at_start, g_sending;

static void land_packet_at_byte(rig *r, int code)
{
    (void)code;
    if (r->in_isr)
        return;
    if (g_sending && r->radio_isrs != g_isrs_at_start)
        g_violations++;
    if (g_bytes++ == g_byte_at) {
        uint8_t p[32] = {4, TP_NRF_LINK_HDR, 'i', 'n', '!', '!'};
        nrfm_inject_rx(&r->chip, p, 32, 0);
    }
}

static void test_lock_keeps_the_radio_irq_out(void)
{
    static rig r;
    peer p;
    const uint8_t msg[30] = {0x11, 0x22, 0x33};
    unsigned k, total = 0;

    for (k = 0; k < 40; k++) {
        const tp_rxq_msg *got;
        rig_init(&r, k % 2 ? NRFM_PLAIN : NRFM_PLUS);
        peer_init(&p, &r.air);
        CHECK_EQ(rig_start(&r, 0), 0);
        run_with(&r, &p, 2000);
        r.on_byte = land_packet_at_byte;
        g_byte_at = k;
        g_bytes = 0;
        g_violations = 0;
        g_isrs_at_start = r.radio_isrs;
        g_sending = 1;
        CHECK_EQ(rig_send(&r, msg, 30), 1);
        g_sending = 0;
        total = g_bytes;
        CHECK_EQ(g_violations, 0);
        if (k < total) {
            CHECK(r.deferred > 0);
            CHECK(r.radio_isrs > g_isrs_at_start); /* taken at the unlock */
        }
        r.on_byte = NULL;
        run_with(&r, &p, 3000);
        CHECK_EQ(tp_rxq_count(&p.q), 1);
        got = tp_rxq_peek(&p.q, 0);
        CHECK(got && got->len == 30 && memcmp(got->data, msg, 30) == 0);
        if (k < total) {
            CHECK_EQ(tp_rxq_count(&r.q), 1);
            got = tp_rxq_peek(&r.q, 0);
            CHECK(got && got->len == 4 && memcmp(got->data, "in!!", 4) == 0);
        }
        CHECK_EQ(r.bus.collisions, 0);
        CHECK(rig_clean(&r));
    }
    CHECK(total > 30); /* every byte of the send was tried */
}

/* One transfer straight from the main loop (no adapter lock around it):
 * the lock inside tp_rone_spi_xfer holds a radio interrupt off until it
 * is over; with the lock masking nothing the handler runs inside it and
 * its own transfers are refused. */
static unsigned g_mark, g_seen_inside;

static void land_at_third_byte(rig *r, int code)
{
    if (r->in_isr || code != 5)
        return;
    if (r->radio_isrs != g_mark)
        g_seen_inside++;
    if (r->m.bytes[5] == 3) {
        uint8_t p[32] = {1, TP_NRF_LINK_HDR, 'x'};
        nrfm_inject_rx(&r->chip, p, 32, 0);
    }
}

static void test_single_transfer_under_the_lock(void)
{
    static rig r;
    probe sd;
    tp_rone_spi_dev d;
    uint8_t tx[20], rx[20];
    unsigned k, broken;
    for (broken = 0; broken < 2; broken++) {
        rig_init(&r, NRFM_PLUS);
        g_selected_now = 0;
        probe_plug(&sd, &r.m, 5, "SD card", 0, 25000000);
        CHECK_EQ(rig_start(&r, 0), 0);
        rig_run(&r, 2000);
        CHECK_EQ(tp_rone_spi_dev_init(&r.bus, &d, 5, 0, 1000000, 0), 0);
        for (k = 0; k < sizeof tx; k++)
            tx[k] = (uint8_t)(0x40 + k);
        r.broken_lock = (int)broken;
        r.on_byte = land_at_third_byte;
        g_mark = r.radio_isrs;
        g_seen_inside = 0;
        CHECK_EQ(tp_rone_spi_xfer(&r.bus, &d, tx, rx, sizeof tx), 0);
        r.on_byte = NULL;
        CHECK_EQ(sd.n, sizeof tx);
        CHECK(memcmp(sd.got, tx, sizeof tx) == 0);
        for (k = 0; k < sizeof tx; k++)
            CHECK_EQ(rx[k], (uint8_t)~tx[k]);
        if (!broken) {
            CHECK_EQ(g_seen_inside, 0);
            CHECK(r.deferred > 0);
            CHECK_EQ(r.radio_isrs, g_mark + 1); /* at the unlock */
            CHECK_EQ(tp_rxq_count(&r.q), 1);
            CHECK_EQ(r.bus.collisions, 0);
            CHECK(rig_clean(&r));
        } else {
            CHECK(g_seen_inside > 0);
            CHECK(r.bus.collisions > 0);
            CHECK(rspim_misuse_total(&r.m) == 0); /* refused, never interleaved */
        }
        CHECK_EQ(g_overlaps, 0);
    }
}

int main(void)
{
    RUN(test_divisors);
    RUN(test_init);
    RUN(test_each_device_its_code_mode_clock);
    RUN(test_refused);
    RUN(test_timeout_bounded);
    RUN(test_model_flags_misuse);
    RUN(test_radio_on_the_bus);
    RUN(test_irq_edge_and_poll);
    RUN(test_lock_keeps_the_radio_irq_out);
    RUN(test_single_transfer_under_the_lock);
    return check_report("test_rone_spi");
}
