/* test_nrf24l01.c - the nRF24L01 driver against the register-level model
 * (tests/drivers/nrf24l01_model.h), several chips on one simulated air. */
#include <string.h>

#include "check.h"
#include "nrf24l01.h"
#include "nrf24l01_model.h"

/* ---- harness ----------------------------------------------------------------- */

#define TEST_RXQ_SLOTS 32 /* the radio queue a node's packets go to */
#define node_q_init(n) tp_rxq_init(&(n)->q, (n)->qbuf, TEST_RXQ_SLOTS, TP_NRF_MSG_MAX)

typedef struct node {
    nrfm chip;
    tp_nrf drv;
    tp_rxq q;
    uint8_t qbuf[TP_RXQ_BYTES(TEST_RXQ_SLOTS, TP_NRF_MSG_MAX)];
    int irq_on;      /* the MCU serves the IRQ pin */
    unsigned locks;  /* lock(1) calls */
    int locked;      /* lock depth now */
    /* called after each SPI transaction (a packet landing mid-handler) */
    void (*hook)(struct node *n);
    unsigned hook_at, xfers;
} node;

static void bus_xfer(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n)
{
    node *nd = (node *)ctx;
    nrfm_xfer(&nd->chip, tx, rx, n);
    if (nd->hook && nd->xfers++ == nd->hook_at)
        nd->hook(nd);
}

static void bus_ce(void *ctx, int high)
{
    nrfm_ce(&((node *)ctx)->chip, high);
}

static void bus_lock(void *ctx, int on)
{
    node *n = (node *)ctx;
    if (on) {
        n->locks++;
        n->locked++;
    } else {
        n->locked--;
    }
}

static const tp_nrf_cfg CFG = {
    76, {0x3A, 0xC5, 0x69, 0x1E, 0x5B}, 0x07 /* 1 Mbps, 0 dBm: not the r-one's */
};

static tp_nrf_bus bus_of(node *n)
{
    tp_nrf_bus b;
    b.ctx = n;
    b.xfer = bus_xfer;
    b.ce = bus_ce;
    b.lock = bus_lock;
    return b;
}

/* A chip on `air`, its driver initialised (the chip still starting up). */
static void node_init_variant(node *n, nrfm_air *air, const char *name, const tp_nrf_cfg *cfg,
                              nrfm_variant v)
{
    tp_nrf_bus b;
    memset(n, 0, sizeof *n);
    nrfm_init_variant(&n->chip, air, name, v);
    node_q_init(n);
    b = bus_of(n);
    CHECK_EQ(tp_nrf_init(&n->drv, &b, cfg, &n->q), 0);
    n->irq_on = 1;
}

static void node_init(node *n, nrfm_air *air, const char *name, const tp_nrf_cfg *cfg)
{
    node_init_variant(n, air, name, cfg, NRFM_PLUS);
}

/* Time passes; every node whose IRQ pin is low (and served) gets its
 * tp_nrf_irq, as the pin's interrupt would call it. */
static void run(nrfm_air *air, node **nodes, int k, uint32_t us)
{
    while (us--) {
        int i;
        nrfm_air_run(air, 1);
        for (i = 0; i < k; i++)
            if (nodes[i]->irq_on && nrfm_irq_asserted(&nodes[i]->chip))
                tp_nrf_irq(&nodes[i]->drv);
    }
}

static void check_clean(const node *n)
{
    CHECK_EQ(n->chip.misuse, 0);
    if (n->chip.misuse)
        fprintf(stderr, "  first misuse: %s\n  last misuse: %s\n", n->chip.first_misuse,
                n->chip.last_misuse);
    CHECK_EQ(n->locked, 0);
}

static void fill(uint8_t *buf, unsigned len, unsigned seed)
{
    unsigned i;
    for (i = 0; i < len; i++)
        buf[i] = (uint8_t)(seed * 37u + i * 11u + 1u);
}

static int msg_is(const tp_rxq_msg *m, const uint8_t *data, unsigned len)
{
    return m && m->len == len && m->chan == TP_CHAN_RADIO && m->bearing == 0 &&
           memcmp(m->data, data, len) == 0;
}

static int listening(const node *n)
{
    return n->chip.state == NRFM_RX && (n->chip.reg[0x00] & 0x03) == 0x03 && n->chip.ce &&
           !n->drv.txing;
}

/* raw SPI on a model */
static void raw_w(nrfm *m, uint8_t reg, uint8_t v)
{
    uint8_t tx[2] = {(uint8_t)(0x20u | reg), v}, rx[2];
    nrfm_xfer(m, tx, rx, 2);
}

static uint8_t raw_r(nrfm *m, uint8_t reg)
{
    uint8_t tx[2] = {reg, 0xFF}, rx[2];
    nrfm_xfer(m, tx, rx, 2);
    return rx[1];
}

static void raw_cmd(nrfm *m, uint8_t c)
{
    uint8_t rx;
    nrfm_xfer(m, &c, &rx, 1);
}

/* ---- init ---------------------------------------------------------------------- */

static void test_model_reset_values(void)
{
    nrfm m;
    uint8_t tx[6] = {0x0A, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}, rx[6];
    nrfm_init(&m, NULL, "m");
    CHECK_EQ(raw_r(&m, 0x00), 0x08); /* CONFIG: EN_CRC, powered down */
    CHECK_EQ(raw_r(&m, 0x01), 0x3F); /* EN_AA */
    CHECK_EQ(raw_r(&m, 0x02), 0x03);
    CHECK_EQ(raw_r(&m, 0x03), 0x03);
    CHECK_EQ(raw_r(&m, 0x04), 0x03);
    CHECK_EQ(raw_r(&m, 0x05), 0x02);
    CHECK_EQ(raw_r(&m, 0x06), 0x0E); /* the +: 2 Mbps, 0 dBm */
    CHECK_EQ(raw_r(&m, 0x07), 0x0E);
    CHECK_EQ(raw_r(&m, 0x11), 0x00);
    CHECK_EQ(raw_r(&m, 0x17), 0x11);
    nrfm_xfer(&m, tx, rx, 6);
    CHECK_EQ(rx[0], 0x0E);
    CHECK(rx[1] == 0xE7 && rx[5] == 0xE7);
    tx[0] = 0x0B;
    nrfm_xfer(&m, tx, rx, 6);
    CHECK(rx[1] == 0xC2 && rx[5] == 0xC2);
    CHECK_EQ(raw_r(&m, 0x0C), 0xC3);
    CHECK_EQ(raw_r(&m, 0x0F), 0xC6);
    CHECK_EQ(m.misuse, 0);
    CHECK_EQ(m.state, NRFM_POWER_DOWN);
}

static void test_init_configures_broadcast(void)
{
    nrfm_air air;
    node a;
    node *all[1];
    unsigned i;
    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    all[0] = &a;
    CHECK_EQ(a.chip.reg[0x01], 0x00);        /* EN_AA: no acknowledge */
    CHECK_EQ(a.chip.reg[0x02], 0x01);        /* pipe 0 only */
    CHECK_EQ(a.chip.reg[0x03], 0x03);        /* 5-byte address */
    CHECK_EQ(a.chip.reg[0x04], 0x00);        /* SETUP_RETR: no retransmit */
    CHECK_EQ(a.chip.reg[0x05], CFG.channel);
    CHECK_EQ(a.chip.reg[0x06], CFG.rf_setup);
    CHECK_EQ(a.chip.reg[0x11], 32);          /* RX_PW_P0 */
    CHECK_EQ(a.chip.reg[0x1C], 0x00);        /* DYNPD */
    CHECK_EQ(a.chip.reg[0x00] & 0x0C, 0x0C); /* EN_CRC, CRCO: 2-byte CRC */
    CHECK_EQ(a.chip.reg[0x00] & 0x03, 0x03); /* PWR_UP, PRIM_RX */
    CHECK_EQ(a.chip.reg[0x00] & 0x60, 0x00); /* RX_DR and TX_DS reach the pin */
    CHECK(memcmp(a.chip.addr_p0, CFG.addr, 5) == 0);
    CHECK(memcmp(a.chip.tx_addr, CFG.addr, 5) == 0);
    CHECK_EQ(a.chip.wreg_count[0x01], 1);
    CHECK_EQ(a.chip.wreg_count[0x04], 1);
    CHECK_EQ(a.chip.wreg_count[0x11], 1);
    CHECK(a.chip.cmd_flush_tx >= 1 && a.chip.cmd_flush_rx >= 1);
    CHECK_EQ(nrfm_status(&a.chip), 0x0E);
    CHECK(a.chip.ce);
    /* not blocking: init returned while the chip is still starting up */
    CHECK_EQ(a.chip.state, NRFM_STARTUP);
    CHECK_EQ(air.now_us, 0);
    run(&air, all, 1, NRFM_T_STARTUP_US + NRFM_T_SETTLE_US - 1);
    CHECK_EQ(a.chip.state, NRFM_RX_SETTLING);
    run(&air, all, 1, 1);
    CHECK(listening(&a));
    /* verified: what the link needs was read back */
    {
        static const uint8_t need[] = {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x0A, 0x10, 0x11};
        for (i = 0; i < sizeof need; i++)
            CHECK(a.chip.rreg_count[need[i]] >= 1);
    }
    check_clean(&a);
}

/* A warm restart of the MCU: the chip kept running, listening with CE
 * high, stale packets in both FIFOs and flags up.  init leaves RX mode
 * before writing registers, and starts clean. */
static void test_init_after_warm_restart(void)
{
    nrfm_air air;
    node a;
    node *all[1] = {&a};
    tp_nrf_bus b;
    uint8_t p[32] = {2, TP_NRF_LINK_HDR, 1, 2};
    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    run(&air, all, 1, 2000);
    CHECK(listening(&a));
    nrfm_inject_rx(&a.chip, p, 32, 0);
    nrfm_inject_rx(&a.chip, p, 32, 0);
    a.chip.txf[0].len = 32;
    a.chip.n_tx = 1;
    a.chip.reg[0x07] |= 0x20;
    node_q_init(&a);
    b = bus_of(&a);
    CHECK_EQ(tp_nrf_init(&a.drv, &b, &CFG, &a.q), 0);
    CHECK_EQ(a.chip.n_rx, 0);
    CHECK_EQ(a.chip.n_tx, 0);
    CHECK_EQ(nrfm_status(&a.chip), 0x0E);
    CHECK(!nrfm_irq_asserted(&a.chip));
    run(&air, all, 1, 2000);
    CHECK(listening(&a));
    CHECK_EQ(tp_rxq_count(&a.q), 0);
    check_clean(&a);
}

/* A bus on a chip whose one register reads back wrong. */
typedef struct faulty {
    node n;
    uint8_t bad_reg;
    int mode; /* 0: the model, 1: MISO stuck high, 2: MISO stuck low,
               * 3: bad_reg corrupted, 4: STATUS with bit 7 set */
} faulty;

static void faulty_xfer(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n)
{
    faulty *f = (faulty *)ctx;
    nrfm_xfer(&f->n.chip, tx, rx, n);
    if (f->mode == 1)
        memset(rx, 0xFF, n);
    else if (f->mode == 2)
        memset(rx, 0x00, n);
    else if (f->mode == 3 && tx[0] == f->bad_reg && n > 1)
        rx[1] ^= 0x10;
    else if (f->mode == 4)
        rx[0] |= 0x80;
}

static void faulty_ce(void *ctx, int high)
{
    nrfm_ce(&((faulty *)ctx)->n.chip, high);
}

static void test_init_detects_missing_chip(void)
{
    faulty f;
    tp_nrf_bus b = {0};
    tp_nrf_cfg bad = CFG;
    int mode;
    uint8_t msg[4] = {1, 2, 3, 4};

    b.ctx = &f;
    b.xfer = faulty_xfer;
    b.ce = faulty_ce;
    for (mode = 1; mode <= 4; mode++) {
        uint8_t regs[] = {0x05, 0x01, 0x11, 0x0A, 0x10, 0x00, 0x03};
        unsigned k;
        for (k = 0; k < (mode == 3 ? sizeof regs : 1u); k++) {
            uint32_t xfers;
            memset(&f, 0, sizeof f);
            nrfm_init(&f.n.chip, NULL, "faulty");
            node_q_init(&f.n);
            f.mode = mode;
            f.bad_reg = regs[k];
            CHECK_EQ(tp_nrf_init(&f.n.drv, &b, &CFG, &f.n.q), TP_NRF_ENODEV);
            CHECK_EQ(f.n.chip.reg[0x00] & 0x02, 0); /* left powered down */
            CHECK(!f.n.chip.ce);
            xfers = f.n.chip.spi_xfers;
            CHECK_EQ(tp_nrf_send(&f.n.drv, msg, 4), 0);
            tp_nrf_irq(&f.n.drv);
            CHECK_EQ(f.n.chip.spi_xfers, xfers); /* a failed driver leaves the bus alone */
        }
    }
    /* the same bus, the chip answering: fine */
    memset(&f, 0, sizeof f);
    nrfm_init(&f.n.chip, NULL, "good");
    node_q_init(&f.n);
    CHECK_EQ(tp_nrf_init(&f.n.drv, &b, &CFG, &f.n.q), 0);
    CHECK_EQ(f.n.chip.misuse, 0);

    bad.channel = 126;
    CHECK_EQ(tp_nrf_init(&f.n.drv, &b, &bad, &f.n.q), TP_NRF_EINVAL);
    CHECK_EQ(tp_nrf_init(&f.n.drv, NULL, &CFG, &f.n.q), TP_NRF_EINVAL);
    CHECK_EQ(tp_nrf_init(&f.n.drv, &b, &CFG, NULL), TP_NRF_EINVAL);
    b.ce = NULL;
    CHECK_EQ(tp_nrf_init(&f.n.drv, &b, &CFG, &f.n.q), TP_NRF_EINVAL);
}

/* ---- broadcast ------------------------------------------------------------------ */

static void test_broadcast_reaches_every_receiver(void)
{
    nrfm_air air;
    node a, b, c;
    node *all[3] = {&a, &b, &c};
    static const unsigned lens[] = {1, 17, 30, 2, 29, 8};
    uint8_t msg[6][30];
    unsigned i;
    int r;

    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    node_init(&c, &air, "c", &CFG);
    run(&air, all, 3, 2000);
    for (i = 0; i < 6; i++) {
        fill(msg[i], lens[i], i);
        CHECK_EQ(tp_nrf_send(&a.drv, msg[i], (uint8_t)lens[i]), 1);
        if (i == 2)
            run(&air, all, 3, 3000); /* three at once, then three more */
    }
    run(&air, all, 3, 3000);
    CHECK_EQ(a.drv.sent, 6);
    CHECK_EQ(a.chip.tx_packets, 6);
    for (r = 1; r < 3; r++) {
        node *n = all[r];
        CHECK_EQ(tp_rxq_count(&n->q), 6);
        CHECK_EQ(n->drv.received, 6);
        for (i = 0; i < 6; i++)
            CHECK(msg_is(tp_rxq_peek(&n->q, i), msg[i], lens[i]));
        CHECK_EQ(n->drv.drop_len + n->drv.drop_header + n->drv.drop_queue, 0);
        CHECK_EQ(n->chip.rx_lost_full, 0);
    }
    CHECK_EQ(tp_rxq_count(&a.q), 0); /* no echo of its own */
    CHECK(listening(&a));
    /* the other way round: a hears b, so it is really listening again */
    fill(msg[0], 12, 99);
    CHECK_EQ(tp_nrf_send(&b.drv, msg[0], 12), 1);
    run(&air, all, 3, 2000);
    CHECK_EQ(tp_rxq_count(&a.q), 1);
    CHECK(msg_is(tp_rxq_peek(&a.q, 0), msg[0], 12));
    CHECK_EQ(tp_rxq_count(&c.q), 7);
    CHECK(msg_is(tp_rxq_peek(&c.q, 6), msg[0], 12));
    for (r = 0; r < 3; r++) {
        CHECK(listening(all[r]));
        check_clean(all[r]);
    }
}

static void test_on_air_layout(void)
{
    nrfm_air air;
    node a, b;
    node *all[2] = {&a, &b};
    const uint8_t msg[5] = {0xDE, 0xAD, 0x00, 0xBE, 0xEF};
    unsigned i;

    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    b.irq_on = 0;
    run(&air, all, 2, 2000);
    CHECK_EQ(tp_nrf_send(&a.drv, msg, 5), 1);
    run(&air, all, 2, 1000);
    CHECK_EQ(b.chip.n_rx, 1);
    CHECK_EQ(b.chip.rxf[0].len, 32);
    CHECK_EQ(b.chip.rxf[0].pipe, 0);
    CHECK_EQ(b.chip.rxf[0].data[0], 5);
    CHECK_EQ(b.chip.rxf[0].data[1], TP_NRF_LINK_HDR);
    CHECK(memcmp(b.chip.rxf[0].data + 2, msg, 5) == 0);
    for (i = 7; i < 32; i++)
        CHECK_EQ(b.chip.rxf[0].data[i], 0);
    check_clean(&a);
    check_clean(&b);
}

/* A receiver on another channel or address hears nothing. */
static void test_other_channel_or_address_unheard(void)
{
    nrfm_air air;
    node a, b, c;
    node *all[3] = {&a, &b, &c};
    tp_nrf_cfg ch = CFG, ad = CFG;
    const uint8_t msg[3] = {1, 2, 3};
    ch.channel = 77;
    ad.addr[4] ^= 0x01;
    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &ch);
    node_init(&c, &air, "c", &ad);
    run(&air, all, 3, 2000);
    CHECK_EQ(tp_nrf_send(&a.drv, msg, 3), 1);
    run(&air, all, 3, 2000);
    CHECK_EQ(b.chip.rx_packets + c.chip.rx_packets, 0);
    CHECK_EQ(tp_rxq_count(&b.q) + tp_rxq_count(&c.q), 0);
    check_clean(&a);
    check_clean(&b);
    check_clean(&c);
}

/* ---- sending ---------------------------------------------------------------------- */

static void test_tx_fifo_full_refuses(void)
{
    nrfm_air air;
    node a, b;
    node *all[2] = {&a, &b};
    uint8_t msg[4][30];
    unsigned i;
    uint32_t t0, x0;

    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    run(&air, all, 2, 2000);
    t0 = air.now_us;
    for (i = 0; i < 4; i++) {
        fill(msg[i], 30, 10 + i);
        x0 = a.chip.spi_xfers;
        CHECK_EQ(tp_nrf_send(&a.drv, msg[i], 30), i < 3 ? 1 : 0);
        CHECK(a.chip.spi_xfers - x0 <= 3); /* a bounded amount of SPI traffic */
    }
    CHECK_EQ(air.now_us, t0); /* no time passed: nothing waited */
    CHECK_EQ(a.chip.n_tx, 3);
    CHECK_EQ(a.drv.sent, 3);
    CHECK_EQ(a.drv.tx_full, 1);
    CHECK_EQ(tp_nrf_send(&a.drv, msg[0], 0), 0);
    CHECK_EQ(tp_nrf_send(&a.drv, msg[0], 31), 0);
    CHECK_EQ(tp_nrf_send(&a.drv, NULL, 3), 0);
    CHECK_EQ(a.drv.tx_bad_len, 3);
    CHECK_EQ(a.drv.sent, 3);
    /* one leaves: room for one more (the driver follows TX_FULL) */
    run(&air, all, 2, NRFM_T_SETTLE_US + 400);
    CHECK_EQ(a.chip.n_tx, 2);
    CHECK_EQ(tp_nrf_send(&a.drv, msg[3], 30), 1);
    run(&air, all, 2, 3000);
    CHECK_EQ(tp_rxq_count(&b.q), 4);
    for (i = 0; i < 4; i++)
        CHECK(msg_is(tp_rxq_peek(&b.q, i), msg[i], 30));
    CHECK(listening(&a));
    CHECK(a.locks >= 4);
    check_clean(&a);
    check_clean(&b);
}

static void test_back_to_rx_after_send(void)
{
    nrfm_air air;
    node a, b;
    node *all[2] = {&a, &b};
    const uint8_t msg[2] = {7, 8};
    uint32_t config_writes;

    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    run(&air, all, 2, 2000);
    config_writes = a.chip.wreg_count[0x00];
    CHECK_EQ(tp_nrf_send(&a.drv, msg, 2), 1);
    CHECK(a.drv.txing);
    CHECK_EQ(a.chip.reg[0x00] & 0x01, 0); /* PRIM_RX = 0 */
    CHECK(a.chip.ce);
    CHECK_EQ(a.chip.state, NRFM_TX_SETTLING);
    /* a second packet while transmitting: no mode switch */
    CHECK_EQ(tp_nrf_send(&a.drv, msg, 1), 1);
    CHECK_EQ(a.chip.wreg_count[0x00], config_writes + 1);
    /* the IRQ pin unserved: TX_DS stays up, the chip idles in standby-II */
    a.irq_on = 0;
    run(&air, all, 2, 1500);
    CHECK_EQ(a.chip.state, NRFM_STANDBY_II);
    CHECK(nrfm_irq_asserted(&a.chip));
    CHECK(nrfm_status(&a.chip) & 0x20);
    tp_nrf_irq(&a.drv);
    CHECK(!nrfm_irq_asserted(&a.chip));
    CHECK_EQ(nrfm_status(&a.chip) & 0x70, 0);
    CHECK_EQ(a.chip.reg[0x00] & 0x03, 0x03);
    CHECK(!a.drv.txing);
    CHECK_EQ(a.drv.tx_done, 1);
    run(&air, all, 2, NRFM_T_SETTLE_US);
    CHECK(listening(&a));
    CHECK_EQ(tp_rxq_count(&b.q), 2);
    check_clean(&a);
    check_clean(&b);
}

/* TX_DS of the first packet while the second is still in the FIFO: stay a
 * transmitter; listen only once the FIFO is empty. */
static void test_tx_ds_with_fifo_not_empty(void)
{
    nrfm_air air;
    node a, b;
    node *all[2] = {&a, &b};
    const uint8_t msg[3] = {1, 2, 3};
    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    run(&air, all, 2, 2000);
    a.irq_on = 0;
    CHECK_EQ(tp_nrf_send(&a.drv, msg, 3), 1);
    CHECK_EQ(tp_nrf_send(&a.drv, msg, 2), 1);
    while (!nrfm_irq_asserted(&a.chip))
        run(&air, all, 2, 1);
    CHECK_EQ(a.chip.n_tx, 1);
    tp_nrf_irq(&a.drv);
    CHECK(a.drv.txing);
    CHECK_EQ(a.chip.reg[0x00] & 0x01, 0);
    CHECK(!nrfm_irq_asserted(&a.chip));
    a.irq_on = 1;
    run(&air, all, 2, 1500);
    CHECK(listening(&a));
    CHECK_EQ(tp_rxq_count(&b.q), 2);
    check_clean(&a);
    check_clean(&b);
}

/* Sending before the chip has finished starting up: the packet waits in the
 * FIFO and goes out once it can. */
static void test_send_during_startup(void)
{
    nrfm_air air;
    node a, b;
    node *all[2] = {&a, &b};
    const uint8_t msg[4] = {9, 9, 9, 9};
    nrfm_air_init(&air);
    node_init(&b, &air, "b", &CFG);
    run(&air, &all[1], 1, 2000);
    node_init(&a, &air, "a", &CFG);
    CHECK_EQ(a.chip.state, NRFM_STARTUP);
    CHECK_EQ(tp_nrf_send(&a.drv, msg, 4), 1);
    run(&air, all, 2, 3000);
    CHECK_EQ(tp_rxq_count(&b.q), 1);
    CHECK(msg_is(tp_rxq_peek(&b.q, 0), msg, 4));
    CHECK(listening(&a));
    check_clean(&a);
    check_clean(&b);
}

/* ---- receiving ------------------------------------------------------------------------ */

static void test_rx_fifo_overflow_loses_at_chip(void)
{
    nrfm_air air;
    node a, b;
    node *all[2] = {&a, &b};
    uint8_t msg[6][30];
    unsigned i;

    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    run(&air, all, 2, 2000);
    b.irq_on = 0; /* b's MCU is busy */
    for (i = 0; i < 5; i++) {
        fill(msg[i], 20, 30 + i);
        CHECK_EQ(tp_nrf_send(&a.drv, msg[i], 20), 1);
        run(&air, all, 2, 800);
    }
    CHECK_EQ(b.chip.n_rx, 3);
    CHECK_EQ(b.chip.rx_lost_full, 2);
    CHECK(nrfm_irq_asserted(&b.chip));
    tp_nrf_irq(&b.drv);
    CHECK_EQ(b.chip.n_rx, 0);
    CHECK(!nrfm_irq_asserted(&b.chip));
    CHECK_EQ(b.drv.received, 3);
    CHECK_EQ(b.drv.rx_fifo_full, 1);
    CHECK_EQ(tp_rxq_count(&b.q), 3);
    for (i = 0; i < 3; i++)
        CHECK(msg_is(tp_rxq_peek(&b.q, i), msg[i], 20));
    /* and it goes on */
    b.irq_on = 1;
    fill(msg[5], 30, 77);
    CHECK_EQ(tp_nrf_send(&a.drv, msg[5], 30), 1);
    run(&air, all, 2, 1000);
    CHECK_EQ(tp_rxq_count(&b.q), 4);
    CHECK(msg_is(tp_rxq_peek(&b.q, 3), msg[5], 30));
    CHECK_EQ(b.drv.rx_fifo_full, 1);
    check_clean(&a);
    check_clean(&b);
}

static void test_rxq_full_drops_and_counts(void)
{
    nrfm_air air;
    node a, b;
    node *all[2] = {&a, &b};
    const uint8_t filler[1] = {0};
    uint8_t msg[3][30];
    unsigned i;

    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    run(&air, all, 2, 2000);
    for (i = 0; i < TEST_RXQ_SLOTS; i++)
        CHECK_EQ(tp_rxq_push(&b.q, TP_CHAN_IR, 0, filler, 1), 1);
    for (i = 0; i < 2; i++) {
        fill(msg[i], 10, 50 + i);
        CHECK_EQ(tp_nrf_send(&a.drv, msg[i], 10), 1);
    }
    run(&air, all, 2, 2000);
    CHECK_EQ(b.drv.drop_queue, 2);
    CHECK_EQ(b.drv.received, 0);
    CHECK_EQ(b.q.overflow, 2);
    CHECK_EQ(b.chip.n_rx, 0); /* the chip's FIFO drained all the same */
    CHECK(!nrfm_irq_asserted(&b.chip));
    tp_rxq_release(&b.q, 1);
    fill(msg[2], 10, 52);
    CHECK_EQ(tp_nrf_send(&a.drv, msg[2], 10), 1);
    run(&air, all, 2, 1000);
    CHECK_EQ(b.drv.received, 1);
    CHECK(msg_is(tp_rxq_peek(&b.q, TEST_RXQ_SLOTS - 1), msg[2], 10));
    check_clean(&a);
    check_clean(&b);
}

/* A sender of another link format on the same channel and address. */
static void raw_sender_init(nrfm *f)
{
    uint8_t tx[6], rx[6];
    raw_w(f, 0x01, 0x00);
    raw_w(f, 0x04, 0x00);
    raw_w(f, 0x05, CFG.channel);
    raw_w(f, 0x06, CFG.rf_setup);
    raw_w(f, 0x00, 0x0E); /* 2-byte CRC, power up, PTX */
    tx[0] = 0x30;
    memcpy(tx + 1, CFG.addr, 5);
    nrfm_xfer(f, tx, rx, 6);
    nrfm_ce(f, 1);
}

static void raw_send(nrfm *f, const uint8_t *payload, size_t n)
{
    uint8_t tx[33], rx[33];
    tx[0] = 0xA0;
    memcpy(tx + 1, payload, n);
    nrfm_xfer(f, tx, rx, n + 1);
}

static void test_foreign_and_bad_packets_dropped(void)
{
    nrfm_air air;
    nrfm f;
    node b;
    node *all[1] = {&b};
    uint8_t p[32];
    struct {
        uint8_t len, hdr;
    } cases[] = {{5, 0x52}, {5, 0x00}, {5, 0xFF}, {0, TP_NRF_LINK_HDR},
                 {31, TP_NRF_LINK_HDR}, {255, TP_NRF_LINK_HDR}, {3, TP_NRF_LINK_HDR}};
    unsigned i;

    nrfm_air_init(&air);
    nrfm_init(&f, &air, "foreign");
    node_init(&b, &air, "b", &CFG);
    raw_sender_init(&f);
    run(&air, all, 1, 2000);
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        memset(p, 0xAB, sizeof p);
        p[0] = cases[i].len;
        p[1] = cases[i].hdr;
        raw_send(&f, p, 32);
        run(&air, all, 1, 1000);
    }
    CHECK_EQ(b.chip.rx_packets, 7);
    CHECK_EQ(b.drv.drop_header, 3);
    CHECK_EQ(b.drv.drop_len, 3);
    CHECK_EQ(b.drv.received, 1);
    CHECK_EQ(tp_rxq_count(&b.q), 1);
    CHECK(msg_is(tp_rxq_peek(&b.q, 0), p + 2, 3));
    /* a packet of another width fails the receiver's CRC: never stored */
    raw_send(&f, p, 16);
    run(&air, all, 1, 1000);
    CHECK_EQ(b.chip.rx_packets, 7);
    CHECK_EQ(f.misuse, 0);
    CHECK_EQ(nrfm_status(&b.chip) & 0x70, 0);
    check_clean(&b);
}

/* The IRQ handler with nothing pending touches no payload and clears no
 * bit it did not see; every bit it handles is cleared. */
static void test_irq_bits_cleared(void)
{
    nrfm_air air;
    node a, b;
    node *all[2] = {&a, &b};
    const uint8_t msg[3] = {4, 5, 6};
    uint32_t reads;

    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    run(&air, all, 2, 2000);
    reads = b.chip.cmd_payload_reads;
    tp_nrf_irq(&b.drv);
    tp_nrf_irq(&a.drv);
    CHECK_EQ(b.chip.cmd_payload_reads, reads);
    CHECK(listening(&a) && listening(&b));
    a.irq_on = b.irq_on = 0;
    CHECK_EQ(tp_nrf_send(&a.drv, msg, 3), 1);
    run(&air, all, 2, 1000);
    CHECK(nrfm_status(&a.chip) & 0x20);
    CHECK(nrfm_status(&b.chip) & 0x40);
    CHECK(nrfm_irq_asserted(&a.chip) && nrfm_irq_asserted(&b.chip));
    tp_nrf_irq(&a.drv);
    tp_nrf_irq(&b.drv);
    CHECK_EQ(nrfm_status(&a.chip) & 0x70, 0);
    CHECK_EQ(nrfm_status(&b.chip) & 0x70, 0);
    CHECK(!nrfm_irq_asserted(&a.chip) && !nrfm_irq_asserted(&b.chip));
    CHECK_EQ(b.chip.cmd_payload_reads, reads + 1);
    /* served twice: no harm */
    tp_nrf_irq(&b.drv);
    CHECK_EQ(b.chip.cmd_payload_reads, reads + 1);
    CHECK_EQ(tp_rxq_count(&b.q), 1);
    check_clean(&a);
    check_clean(&b);
}

/* A packet landing while tp_nrf_irq runs, after any one of its SPI
 * transactions: when the handler returns, the packet has been read or the
 * IRQ pin is low again (so the next interrupt takes it). */
static void land_p2(node *n)
{
    uint8_t p[32] = {4, TP_NRF_LINK_HDR, 'p', '2', '!', '!'};
    nrfm_inject_rx(&n->chip, p, 32, 0);
}

static void test_packet_landing_during_irq(void)
{
    uint8_t p1[32] = {3, TP_NRF_LINK_HDR, 'p', '1', '?'};
    unsigned k;
    for (k = 0; k < 16; k++) {
        node b;
        node_init(&b, NULL, "b", &CFG);
        b.chip.state = NRFM_RX; /* no air here: as if settled */
        nrfm_inject_rx(&b.chip, p1, 32, 0);
        b.hook = land_p2;
        b.hook_at = k;
        b.xfers = 0;
        tp_nrf_irq(&b.drv);
        CHECK(b.chip.n_rx == 0 || nrfm_irq_asserted(&b.chip));
        if (nrfm_irq_asserted(&b.chip))
            tp_nrf_irq(&b.drv);
        CHECK_EQ(b.chip.n_rx, 0);
        CHECK(!nrfm_irq_asserted(&b.chip));
        CHECK_EQ(tp_rxq_count(&b.q), b.xfers > k ? 2 : 1);
        CHECK(msg_is(tp_rxq_peek(&b.q, 0), p1 + 2, 3));
        if (b.xfers > k)
            CHECK(msg_is(tp_rxq_peek(&b.q, 1), (const uint8_t *)"p2!!", 4));
        check_clean(&b);
    }
}

/* RX_DR left up with nothing to read (the FIFO flushed behind the
 * driver's back): the handler clears it rather than leave the pin low. */
static void test_stale_rx_dr_cleared(void)
{
    node b;
    uint8_t p[32] = {1, TP_NRF_LINK_HDR, 1};
    uint32_t reads;
    node_init(&b, NULL, "b", &CFG);
    nrfm_inject_rx(&b.chip, p, 32, 0);
    raw_cmd(&b.chip, 0xE2); /* FLUSH_RX */
    CHECK(nrfm_irq_asserted(&b.chip));
    reads = b.chip.cmd_payload_reads;
    tp_nrf_irq(&b.drv);
    CHECK(!nrfm_irq_asserted(&b.chip));
    CHECK_EQ(b.chip.cmd_payload_reads, reads);
    CHECK_EQ(tp_rxq_count(&b.q), 0);
    check_clean(&b);
}

/* Packets heard before a node turns transmitter wait in its RX FIFO and
 * are read later; its own packet still goes out. */
static void test_half_duplex_keeps_rx_fifo(void)
{
    nrfm_air air;
    node a, b, c;
    node *all[3] = {&a, &b, &c};
    uint8_t ma[8], mb[9];
    nrfm_air_init(&air);
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    node_init(&c, &air, "c", &CFG);
    run(&air, all, 3, 2000);
    fill(ma, 8, 1);
    fill(mb, 9, 2);
    b.irq_on = 0;
    CHECK_EQ(tp_nrf_send(&a.drv, ma, 8), 1);
    run(&air, all, 3, 1000);
    CHECK_EQ(b.chip.n_rx, 1);
    CHECK_EQ(tp_nrf_send(&b.drv, mb, 9), 1);
    b.irq_on = 1;
    run(&air, all, 3, 1500);
    CHECK_EQ(tp_rxq_count(&b.q), 1);
    CHECK(msg_is(tp_rxq_peek(&b.q, 0), ma, 8));
    CHECK_EQ(tp_rxq_count(&a.q), 1);
    CHECK(msg_is(tp_rxq_peek(&a.q, 0), mb, 9));
    CHECK_EQ(tp_rxq_count(&c.q), 2);
    CHECK(listening(&a) && listening(&b) && listening(&c));
    check_clean(&a);
    check_clean(&b);
    check_clean(&c);
}

/* Many rounds: each node sends a few packets per round, in turn. */
static void test_many_rounds(void)
{
    nrfm_air air;
    node n[3];
    node *all[3] = {&n[0], &n[1], &n[2]};
    uint8_t msg[30];
    unsigned round, k, total[3] = {0, 0, 0};
    int s, i;

    nrfm_air_init(&air);
    for (i = 0; i < 3; i++)
        node_init(&n[i], &air, i == 0 ? "n0" : i == 1 ? "n1" : "n2", &CFG);
    run(&air, all, 3, 2000);
    for (round = 0; round < 60; round++) {
        s = (int)(round % 3);
        for (k = 0; k < 1 + round % 3; k++) {
            unsigned len = 1 + (round * 7 + k) % 30;
            fill(msg, len, round * 4 + k);
            CHECK_EQ(tp_nrf_send(&n[s].drv, msg, (uint8_t)len), 1);
            total[s]++;
        }
        run(&air, all, 3, 2500);
        for (i = 0; i < 3; i++) {
            unsigned j, got = tp_rxq_count(&n[i].q);
            if (i == s) {
                CHECK_EQ(got, 0);
                continue;
            }
            CHECK_EQ(got, 1 + round % 3);
            for (j = 0; j < got; j++) {
                unsigned len = 1 + (round * 7 + j) % 30;
                fill(msg, len, round * 4 + j);
                CHECK(msg_is(tp_rxq_peek(&n[i].q, j), msg, len));
            }
            tp_rxq_release(&n[i].q, got);
        }
    }
    for (i = 0; i < 3; i++) {
        CHECK_EQ(n[i].drv.sent, total[i]);
        CHECK_EQ(n[i].drv.received, total[0] + total[1] + total[2] - total[i]);
        CHECK(listening(&n[i]));
        check_clean(&n[i]);
    }
}

/* ---- the model flags misuse ------------------------------------------------------------ */

static void test_model_flags_misuse(void)
{
    nrfm_air air;
    nrfm m;
    uint8_t tx[33], rx[33];
    unsigned i;
    uint32_t before;

    nrfm_air_init(&air);
    nrfm_init(&m, &air, "m");
    /* payload read from an empty FIFO */
    tx[0] = 0x61;
    nrfm_xfer(&m, tx, rx, 33);
    CHECK_EQ(m.misuse, 1);
    /* reserved register, read-only register */
    raw_r(&m, 0x18);
    CHECK_EQ(m.misuse, 2);
    raw_w(&m, 0x17, 0x00);
    CHECK_EQ(m.misuse, 3);
    /* W_REGISTER in RX mode (STATUS excepted) */
    raw_w(&m, 0x11, 32);
    raw_w(&m, 0x00, 0x0B); /* power up, PRX */
    nrfm_ce(&m, 1);
    nrfm_air_run(&air, 2000);
    CHECK_EQ(m.state, NRFM_RX);
    before = m.misuse;
    raw_w(&m, 0x07, 0x70);
    CHECK_EQ(m.misuse, before);
    raw_w(&m, 0x05, 10);
    CHECK_EQ(m.misuse, before + 1);
    /* a fourth payload into the full TX FIFO */
    nrfm_ce(&m, 0);
    memset(tx, 0, sizeof tx);
    tx[0] = 0xA0;
    before = m.misuse;
    for (i = 0; i < 4; i++)
        nrfm_xfer(&m, tx, rx, 33);
    CHECK_EQ(m.misuse, before + 1);
    CHECK_EQ(m.n_tx, 3);
    CHECK_EQ(nrfm_status(&m) & 1, 1);
    CHECK_EQ(nrfm_fifo_status(&m), 0x21); /* TX full, RX empty */
    /* a CE pulse that is too short to transmit */
    raw_w(&m, 0x00, 0x0A); /* PTX */
    before = m.misuse;
    nrfm_ce(&m, 1);
    nrfm_air_run(&air, 3);
    nrfm_ce(&m, 0);
    CHECK_EQ(m.misuse, before + 1);
    /* a 10 us pulse sends one packet */
    nrfm_ce(&m, 1);
    nrfm_air_run(&air, 10);
    nrfm_ce(&m, 0);
    nrfm_air_run(&air, 1000);
    CHECK_EQ(m.tx_packets, 1);
    CHECK_EQ(m.n_tx, 2);
    CHECK_EQ(m.state, NRFM_STANDBY_I);
    CHECK(nrfm_irq_asserted(&m));
    /* FLUSH_TX on the air */
    nrfm_ce(&m, 1);
    nrfm_air_run(&air, NRFM_T_SETTLE_US + 5);
    CHECK_EQ(m.state, NRFM_TX);
    before = m.misuse;
    raw_cmd(&m, 0xE1);
    CHECK_EQ(m.misuse, before + 1);
    /* auto-acknowledge is not modelled and is flagged */
    CHECK(m.unsupported >= 1);
}

/* ---- the r-one's settings, the two chips ------------------------------------------ */

static const char *variant_name(nrfm_variant v)
{
    return v == NRFM_PLAIN ? "nRF24L01" : "nRF24L01+";
}

/* The model's two chips as their specifications have them. */
static void test_model_variants(void)
{
    nrfm p, q;
    uint8_t tx[33], rx[33];
    nrfm_init_variant(&p, NULL, "plain", NRFM_PLAIN);
    nrfm_init_variant(&q, NULL, "plus", NRFM_PLUS);
    CHECK_EQ(raw_r(&p, 0x06), 0x0F);
    CHECK_EQ(raw_r(&q, 0x06), 0x0E);
    CHECK_EQ(nrfm_reset_value(NRFM_PLAIN, 0x06), 0x0F);
    CHECK_EQ(nrfm_reset_value(NRFM_PLUS, 0x05), 0x02);
    /* FEATURE: the + takes it at once, the plain chip only after ACTIVATE */
    raw_w(&q, 0x1D, 0x01);
    CHECK_EQ(raw_r(&q, 0x1D), 0x01);
    raw_w(&p, 0x1D, 0x01);
    CHECK_EQ(raw_r(&p, 0x1D), 0x00);
    CHECK_EQ(p.feature_writes_ignored, 1);
    tx[0] = 0x50;
    tx[1] = 0x55; /* not the key: nothing */
    nrfm_xfer(&p, tx, rx, 2);
    raw_w(&p, 0x1D, 0x01);
    CHECK_EQ(raw_r(&p, 0x1D), 0x00);
    tx[1] = 0x73;
    nrfm_xfer(&p, tx, rx, 2);
    raw_w(&p, 0x1D, 0x01);
    CHECK_EQ(raw_r(&p, 0x1D), 0x01);
    /* a second ACTIVATE turns the features off again (the value stays
     * inside, unreachable) */
    nrfm_xfer(&p, tx, rx, 2);
    CHECK_EQ(raw_r(&p, 0x1D), 0x00);
    nrfm_xfer(&p, tx, rx, 2);
    CHECK_EQ(raw_r(&p, 0x1D), 0x01);
    /* the + ignores ACTIVATE */
    nrfm_xfer(&q, tx, rx, 2);
    CHECK_EQ(raw_r(&q, 0x1D), 0x01);
    CHECK_EQ(q.cmd_activate, 1);
    /* W_TX_PAYLOAD_NOACK: only with EN_DYN_ACK */
    memset(tx, 0, sizeof tx);
    tx[0] = 0xB0;
    nrfm_xfer(&q, tx, rx, 33);
    CHECK_EQ(q.n_tx, 1);
    raw_w(&q, 0x1D, 0x00);
    nrfm_xfer(&q, tx, rx, 33);
    CHECK_EQ(q.n_tx, 1);
    CHECK_EQ(q.noack_ignored, 1);
    CHECK_EQ(p.misuse + q.misuse, 0);
    /* ACTIVATE of the wrong length, or outside power down and standby */
    tx[0] = 0x50;
    nrfm_xfer(&p, tx, rx, 1);
    CHECK_EQ(p.misuse, 1);
}

/* What the r-one's firmware would find: the chip's reset values for what
 * it never writes, EN_AA 0, pipe 0 only with 32-byte payloads, 2-byte
 * CRC, EN_DYN_ACK.  Whatever a previous firmware left. */
static void check_rone_registers(const node *n)
{
    const nrfm *c = &n->chip;
    const nrfm_variant v = c->variant;
    unsigned i;
    CHECK_EQ(nrfm_reg(c, 0x05), nrfm_reset_value(v, 0x05)); /* RF_CH 2 */
    CHECK_EQ(nrfm_reg(c, 0x05), 2);
    CHECK_EQ(nrfm_reg(c, 0x03), nrfm_reset_value(v, 0x03)); /* SETUP_AW: 5 bytes */
    CHECK_EQ(nrfm_reg(c, 0x03), 3);
    if (v == NRFM_PLAIN)
        CHECK_EQ(nrfm_reg(c, 0x06), nrfm_reset_value(v, 0x06)); /* RF_SETUP 0x0F exactly */
    else /* the + resets to 0x0E; its bit 0 is unused */
        CHECK_EQ(nrfm_reg(c, 0x06) & 0xFE, nrfm_reset_value(v, 0x06));
    CHECK_EQ(nrfm_reg(c, 0x06) & TP_NRF_RF_SETUP_LINK_BITS, 0x0E); /* 2 Mbps, 0 dBm */
    for (i = 0; i < 5; i++) {
        CHECK_EQ(c->addr_p0[i], 0xE7);
        CHECK_EQ(c->tx_addr[i], 0xE7);
    }
    CHECK_EQ(nrfm_reg(c, 0x01), 0x00); /* EN_AA */
    CHECK_EQ(nrfm_reg(c, 0x02), 0x01); /* EN_RXADDR: pipe 0 */
    CHECK_EQ(nrfm_reg(c, 0x04), 0x00); /* SETUP_RETR */
    CHECK_EQ(nrfm_reg(c, 0x11), 32);   /* RX_PW_P0 */
    CHECK_EQ(nrfm_reg(c, 0x1C), 0x00); /* DYNPD */
    CHECK_EQ(nrfm_reg(c, 0x1D), 0x01); /* FEATURE: EN_DYN_ACK */
    CHECK_EQ(nrfm_reg(c, 0x00) & 0x0C, 0x0C); /* EN_CRC, CRCO */
    CHECK(n->drv.dyn_ack);
}

/* A previous firmware left other settings behind (a warm start). */
static void scramble(nrfm *m)
{
    uint8_t tx[6] = {0x2A, 1, 2, 3, 4, 5}, rx[6];
    nrfm_ce(m, 0);
    raw_w(m, 0x00, 0x08);
    raw_w(m, 0x05, 76);
    raw_w(m, 0x06, 0x07);
    raw_w(m, 0x01, 0x3F);
    raw_w(m, 0x02, 0x03);
    raw_w(m, 0x04, 0x2F);
    raw_w(m, 0x11, 8);
    nrfm_xfer(m, tx, rx, 6); /* RX_ADDR_P0 */
    tx[0] = 0x30;
    nrfm_xfer(m, tx, rx, 6); /* TX_ADDR */
    raw_w(m, 0x03, 0x01);    /* 3-byte addresses last */
}

static void test_init_rone_values_both_chips(void)
{
    static const nrfm_variant vs[2] = {NRFM_PLUS, NRFM_PLAIN};
    unsigned k, warm;
    for (k = 0; k < 2; k++) {
        for (warm = 0; warm < 2; warm++) {
            nrfm_air air;
            node a;
            node *all[1] = {&a};
            tp_nrf_cfg rone;
            tp_nrf_bus b;
            tp_nrf_cfg_rone(&rone);
            nrfm_air_init(&air);
            memset(&a, 0, sizeof a);
            nrfm_init_variant(&a.chip, &air, variant_name(vs[k]), vs[k]);
            if (warm)
                scramble(&a.chip);
            node_q_init(&a);
            b = bus_of(&a);
            CHECK_EQ(tp_nrf_init(&a.drv, &b, &rone, &a.q), 0);
            run(&air, all, 1, 2000);
            check_rone_registers(&a);
            CHECK_EQ(a.drv.activated, vs[k] == NRFM_PLAIN);
            CHECK_EQ(a.chip.cmd_activate, vs[k] == NRFM_PLAIN);
            CHECK(listening(&a));
            check_clean(&a);
        }
    }
}

/* A plain chip whose features a previous tripatrol boot turned on: init
 * must not send ACTIVATE again (it would turn them off). */
static void test_plain_chip_warm_restart_keeps_features(void)
{
    nrfm_air air;
    node a;
    node *all[1] = {&a};
    tp_nrf_cfg rone;
    tp_nrf_bus b;
    tp_nrf_cfg_rone(&rone);
    nrfm_air_init(&air);
    node_init_variant(&a, &air, "plain", &rone, NRFM_PLAIN);
    CHECK_EQ(a.chip.cmd_activate, 1);
    CHECK(a.chip.features_on);
    run(&air, all, 1, 2000);
    node_q_init(&a);
    b = bus_of(&a);
    CHECK_EQ(tp_nrf_init(&a.drv, &b, &rone, &a.q), 0);
    CHECK_EQ(a.chip.cmd_activate, 1);
    CHECK(a.chip.features_on);
    CHECK(!a.drv.activated);
    run(&air, all, 1, 2000);
    check_rone_registers(&a);
    check_clean(&a);
}

/* A chip on which FEATURE never sticks (ACTIVATE lost): the link still
 * comes up, dyn_ack says what is missing. */
static void drop_activate_xfer(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n)
{
    node *nd = (node *)ctx;
    if (tx[0] == TP_NRF_CMD_ACTIVATE) {
        memset(rx, 0x0E, n);
        return;
    }
    nrfm_xfer(&nd->chip, tx, rx, n);
}

static void test_feature_that_never_sticks(void)
{
    node a;
    tp_nrf_cfg rone;
    tp_nrf_bus b;
    tp_nrf_cfg_rone(&rone);
    memset(&a, 0, sizeof a);
    nrfm_init_variant(&a.chip, NULL, "plain", NRFM_PLAIN);
    node_q_init(&a);
    b = bus_of(&a);
    b.xfer = drop_activate_xfer;
    CHECK_EQ(tp_nrf_init(&a.drv, &b, &rone, &a.q), 0);
    CHECK(a.drv.activated);
    CHECK(!a.drv.dyn_ack);
    CHECK(a.drv.ready);
    CHECK_EQ(a.chip.misuse, 0);
}

/* The r-one's own firmware on the other end, raw on a model: its OS
 * listens with the chip's defaults (EN_AA 0, 32-byte pipe 0, CONFIG
 * 0x0F), its boot loader sends with W_TX_PAYLOAD_NOACK (after a jump from
 * a firmware that set EN_DYN_ACK, without a power cycle). */
static void roneos_listen(nrfm *m)
{
    raw_w(m, 0x01, 0x00);
    raw_w(m, 0x11, 32);
    raw_w(m, 0x04, 0x00);
    raw_w(m, 0x02, 0x01);
    raw_w(m, 0x00, 0x0F);
    nrfm_ce(m, 1);
}

static void ronebl_send_noack(nrfm *m, const uint8_t p[32])
{
    uint8_t tx[33], rx[33];
    nrfm_ce(m, 0);
    raw_w(m, 0x07, 0x70);
    raw_w(m, 0x00, 0x0E);
    nrfm_ce(m, 1);
    raw_cmd(m, 0xE1);
    tx[0] = 0xB0;
    memcpy(tx + 1, p, 32);
    nrfm_xfer(m, tx, rx, 33);
}

typedef struct foreign_log {
    unsigned n;
    uint8_t last[32];
    uint32_t counted_before; /* drop_header + drop_len when the hook ran */
    const tp_nrf *drv;
    unsigned program_time;   /* ronebl's PROGRAM_TIME (byte 0 low 6 bits 0x3E) */
} foreign_log;

static void on_foreign(void *ctx, const uint8_t pkt[32])
{
    foreign_log *f = (foreign_log *)ctx;
    f->n++;
    memcpy(f->last, pkt, 32);
    f->counted_before = f->drv->drop_header + f->drv->drop_len;
    if ((pkt[0] & 0x3Fu) == 0x3Eu)
        f->program_time++;
}

static void test_tripatrol_and_rone_firmware_share_the_air(void)
{
    static const nrfm_variant vs[2] = {NRFM_PLUS, NRFM_PLAIN};
    unsigned k;
    for (k = 0; k < 2; k++) {
        nrfm_air air;
        nrfm os;
        node t, u;
        node *all[2] = {&t, &u};
        tp_nrf_cfg rone;
        foreign_log fl;
        const uint8_t msg[4] = {0xC1, 0x02, 0x03, 0x04};
        uint8_t pt[32];
        unsigned i;

        tp_nrf_cfg_rone(&rone);
        nrfm_air_init(&air);
        nrfm_init_variant(&os, &air, "roneos", NRFM_PLUS);
        roneos_listen(&os);
        node_init_variant(&t, &air, "tripatrol", &rone, vs[k]);
        node_init_variant(&u, &air, "listener", &rone, NRFM_PLUS);
        memset(&fl, 0, sizeof fl);
        fl.drv = &u.drv;
        tp_nrf_on_foreign(&u.drv, on_foreign, &fl);
        run(&air, all, 2, 2000);

        /* tripatrol -> the r-one's OS: heard, byte 0 the length, byte 1 0x51 */
        CHECK_EQ(tp_nrf_send(&t.drv, msg, 4), 1);
        run(&air, all, 2, 1000);
        CHECK_EQ(os.n_rx, 1);
        CHECK_EQ(os.rxf[0].data[0], 4);
        CHECK_EQ(os.rxf[0].data[1], TP_NRF_LINK_HDR);
        CHECK(memcmp(os.rxf[0].data + 2, msg, 4) == 0);
        CHECK_EQ(tp_rxq_count(&u.q), 1);

        /* the robot jumps into the boot loader (no power cycle): it sends a
         * PROGRAM_TIME with W_TX_PAYLOAD_NOACK, which the chip takes only
         * because tripatrol set EN_DYN_ACK */
        t.irq_on = 0;
        memset(pt, 0, sizeof pt);
        pt[0] = 0x3E;
        pt[1] = 1;
        pt[2] = 200;
        pt[3] = 7;
        ronebl_send_noack(&t.chip, pt);
        CHECK_EQ(t.chip.cmd_noack_writes, 1);
        CHECK_EQ(t.chip.noack_ignored, 0);
        run(&air, all, 2, 1000);
        CHECK_EQ(os.n_rx, 2);
        CHECK(memcmp(os.rxf[1].data, pt, 32) == 0);
        /* a tripatrol robot hears it, hands it to the hook, counts it */
        CHECK_EQ(fl.n, 1);
        CHECK_EQ(fl.program_time, 1);
        CHECK(memcmp(fl.last, pt, 32) == 0);
        CHECK_EQ(fl.counted_before, 0);
        CHECK_EQ(u.drv.drop_len + u.drv.drop_header, 1);
        CHECK_EQ(tp_rxq_count(&u.q), 1);
        CHECK_EQ(t.chip.misuse + u.chip.misuse + os.misuse, 0);
        CHECK_EQ(u.locked, 0);
        /* without EN_DYN_ACK (a chip straight from power-on) the loader's
         * packet would not even leave */
        nrfm_init_variant(&t.chip, NULL, "cold", vs[k]);
        ronebl_send_noack(&t.chip, pt);
        CHECK_EQ(t.chip.n_tx, 0);
        CHECK_EQ(t.chip.noack_ignored, 1);
        for (i = 0; i < 2; i++)
            CHECK_EQ(all[i]->locked, 0);
    }
}

/* Every packet that is not tripatrol's reaches the hook with its raw 32
 * bytes, before it is counted; tripatrol's own never do. */
static void test_foreign_hook(void)
{
    nrfm_air air;
    nrfm f;
    node b;
    node *all[1] = {&b};
    foreign_log fl;
    uint8_t p[32];
    struct {
        uint8_t b0, b1;
        int foreign;
    } cases[] = {
        {0x05, 0xFF, 1},            /* roneos command, type 5, to all */
        {0x3E, 0x01, 1},            /* ronebl PROGRAM_TIME, ids 1.. */
        {0x3E, TP_NRF_LINK_HDR, 1}, /* PROGRAM_TIME for ids from 0x51: a length of 62 */
        {0x39, 0x00, 1},            /* ronebl SEGMENTS */
        {0x00, TP_NRF_LINK_HDR, 1}, /* length 0 */
        {0x06, TP_NRF_LINK_HDR, 0}, /* tripatrol's */
    };
    unsigned i, want = 0;

    nrfm_air_init(&air);
    nrfm_init(&f, &air, "foreign");
    node_init(&b, &air, "b", &CFG);
    raw_sender_init(&f);
    memset(&fl, 0, sizeof fl);
    fl.drv = &b.drv;
    tp_nrf_on_foreign(&b.drv, on_foreign, &fl);
    run(&air, all, 1, 2000);
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        uint32_t before = b.drv.drop_header + b.drv.drop_len;
        memset(p, 0, sizeof p);
        p[0] = cases[i].b0;
        p[1] = cases[i].b1;
        p[2] = (uint8_t)i;
        p[31] = 0xA5;
        raw_send(&f, p, 32);
        run(&air, all, 1, 1000);
        want += (unsigned)cases[i].foreign;
        CHECK_EQ(fl.n, want);
        CHECK_EQ(b.drv.drop_header + b.drv.drop_len, before + (uint32_t)cases[i].foreign);
        if (cases[i].foreign) {
            CHECK(memcmp(fl.last, p, 32) == 0);
            CHECK_EQ(fl.counted_before, before);
        }
    }
    CHECK_EQ(fl.program_time, 2);
    CHECK_EQ(b.drv.drop_header, 3);
    CHECK_EQ(b.drv.drop_len, 2);
    CHECK_EQ(b.drv.received, 1);
    /* the hook removed: counted all the same */
    tp_nrf_on_foreign(&b.drv, NULL, NULL);
    p[1] = 0x00;
    raw_send(&f, p, 32);
    run(&air, all, 1, 1000);
    CHECK_EQ(fl.n, want);
    CHECK_EQ(b.drv.drop_header, 4);
    check_clean(&b);
}

/* The message hook: every tripatrol message goes to it instead of the rx
 * queue (whole, in order), the ones it refuses counted as drop_queue;
 * foreign packets still go to the foreign hook only; removed, the queue
 * takes them again. */
typedef struct message_log {
    unsigned n, refuse_from;
    uint8_t len[8];
    uint8_t data[8][TP_NRF_MSG_MAX];
} message_log;

static int on_message(void *ctx, const uint8_t *msg, uint8_t len)
{
    message_log *l = (message_log *)ctx;
    if (l->n >= l->refuse_from || l->n >= 8)
        return 0;
    l->len[l->n] = len;
    memcpy(l->data[l->n], msg, len);
    l->n++;
    return 1;
}

static void test_message_hook(void)
{
    nrfm_air air;
    nrfm f;
    node a, b;
    node *all[2] = {&a, &b};
    message_log ml;
    foreign_log fl;
    static const unsigned lens[] = {1, 30, 7, 12};
    uint8_t msg[4][30], p[32];
    unsigned i;

    nrfm_air_init(&air);
    nrfm_init(&f, &air, "foreign");
    node_init(&a, &air, "a", &CFG);
    node_init(&b, &air, "b", &CFG);
    raw_sender_init(&f);
    memset(&ml, 0, sizeof ml);
    ml.refuse_from = 3;
    memset(&fl, 0, sizeof fl);
    fl.drv = &b.drv;
    tp_nrf_on_message(&b.drv, on_message, &ml);
    tp_nrf_on_foreign(&b.drv, on_foreign, &fl);
    run(&air, all, 2, 2000);
    for (i = 0; i < 4; i++) {
        fill(msg[i], lens[i], i + 40);
        CHECK_EQ(tp_nrf_send(&a.drv, msg[i], (uint8_t)lens[i]), 1);
        run(&air, all, 2, 1500);
    }
    CHECK_EQ(ml.n, 3);
    for (i = 0; i < 3; i++) {
        CHECK_EQ(ml.len[i], lens[i]);
        CHECK(memcmp(ml.data[i], msg[i], lens[i]) == 0);
    }
    CHECK_EQ(b.drv.received, 3);
    CHECK_EQ(b.drv.drop_queue, 1);
    CHECK_EQ(tp_rxq_count(&b.q), 0);
    /* a foreign packet: the foreign hook's, never the message hook's */
    memset(p, 0, sizeof p);
    p[0] = 0x05;
    p[1] = 0xFF;
    raw_send(&f, p, 32);
    run(&air, all, 2, 1000);
    CHECK_EQ(fl.n, 1);
    CHECK_EQ(ml.n, 3);
    CHECK_EQ(b.drv.drop_header, 1);
    /* the hook removed: the queue again */
    tp_nrf_on_message(&b.drv, NULL, NULL);
    CHECK_EQ(tp_nrf_send(&a.drv, msg[1], (uint8_t)lens[1]), 1);
    run(&air, all, 2, 1500);
    CHECK_EQ(ml.n, 3);
    CHECK_EQ(tp_rxq_count(&b.q), 1);
    CHECK(msg_is(tp_rxq_peek(&b.q, 0), msg[1], lens[1]));
    CHECK_EQ(b.drv.received, 4);
    check_clean(&a);
    check_clean(&b);
}

int main(void)
{
    RUN(test_model_reset_values);
    RUN(test_model_flags_misuse);
    RUN(test_init_configures_broadcast);
    RUN(test_init_after_warm_restart);
    RUN(test_init_detects_missing_chip);
    RUN(test_broadcast_reaches_every_receiver);
    RUN(test_on_air_layout);
    RUN(test_other_channel_or_address_unheard);
    RUN(test_tx_fifo_full_refuses);
    RUN(test_back_to_rx_after_send);
    RUN(test_tx_ds_with_fifo_not_empty);
    RUN(test_send_during_startup);
    RUN(test_rx_fifo_overflow_loses_at_chip);
    RUN(test_rxq_full_drops_and_counts);
    RUN(test_foreign_and_bad_packets_dropped);
    RUN(test_irq_bits_cleared);
    RUN(test_packet_landing_during_irq);
    RUN(test_stale_rx_dr_cleared);
    RUN(test_half_duplex_keeps_rx_fifo);
    RUN(test_many_rounds);
    RUN(test_model_variants);
    RUN(test_init_rone_values_both_chips);
    RUN(test_plain_chip_warm_restart_keeps_features);
    RUN(test_feature_that_never_sticks);
    RUN(test_tripatrol_and_rone_firmware_share_the_air);
    RUN(test_foreign_hook);
    RUN(test_message_hook);
    return check_report("test_nrf24l01");
}
