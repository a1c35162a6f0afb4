/* nrf24l01.c - the nRF24L01 broadcast radio driver (nrf24l01.h). */
#include "nrf24l01.h"

#include <string.h>

#include "tripatrol/config.h"
#include "tripatrol/types.h"

/* The core's radio messages fit one packet. */
typedef char nrf_msg_fits[(TP_RADIO_PAYLOAD_MAX <= TP_NRF_MSG_MAX) ? 1 : -1];
typedef char nrf_payload_fits_slot[(TP_NRF_MSG_MAX <= TP_RXQ_DATA_MAX) ? 1 : -1];

/* CONFIG apart from PWR_UP and PRIM_RX: 2-byte CRC, MAX_RT masked (it
 * cannot happen without auto-acknowledge), RX_DR and TX_DS on the IRQ pin. */
#define NRF_CONFIG_BASE (TP_NRF_EN_CRC | TP_NRF_CRCO | TP_NRF_MASK_MAX_RT)

/* RX FIFO reads per tp_nrf_irq: the FIFO's 3 plus what may land meanwhile.
 * Anything left sets RX_DR again, and the next call takes it. */
#define NRF_DRAIN_MAX 6

static uint8_t nrf_cmd(const tp_nrf *r, uint8_t cmd)
{
    uint8_t rx = 0;
    r->bus.xfer(r->bus.ctx, &cmd, &rx, 1);
    return rx;
}

/* W_REGISTER of n bytes (1 or the address width); returns STATUS. */
static uint8_t nrf_wreg(const tp_nrf *r, uint8_t reg, const uint8_t *v, size_t n)
{
    uint8_t tx[1 + TP_NRF_ADDR_LEN], rx[1 + TP_NRF_ADDR_LEN];
    tx[0] = (uint8_t)(TP_NRF_CMD_W_REGISTER | (reg & 0x1Fu));
    memcpy(tx + 1, v, n);
    r->bus.xfer(r->bus.ctx, tx, rx, n + 1);
    return rx[0];
}

static uint8_t nrf_wreg1(const tp_nrf *r, uint8_t reg, uint8_t v)
{
    return nrf_wreg(r, reg, &v, 1);
}

/* R_REGISTER of n bytes into v. */
static void nrf_rreg(const tp_nrf *r, uint8_t reg, uint8_t *v, size_t n)
{
    uint8_t tx[1 + TP_NRF_ADDR_LEN], rx[1 + TP_NRF_ADDR_LEN];
    memset(tx, TP_NRF_CMD_NOP, n + 1);
    tx[0] = (uint8_t)(TP_NRF_CMD_R_REGISTER | (reg & 0x1Fu));
    r->bus.xfer(r->bus.ctx, tx, rx, n + 1);
    memcpy(v, rx + 1, n);
}

static uint8_t nrf_rreg1(const tp_nrf *r, uint8_t reg)
{
    uint8_t v;
    nrf_rreg(r, reg, &v, 1);
    return v;
}

/* Standby-I, PRIM_RX = 1, CE high: RX mode after 130 us of settling. */
static void nrf_listen(tp_nrf *r)
{
    r->bus.ce(r->bus.ctx, 0);
    nrf_wreg1(r, TP_NRF_REG_CONFIG, NRF_CONFIG_BASE | TP_NRF_PWR_UP | TP_NRF_PRIM_RX);
    r->bus.ce(r->bus.ctx, 1);
    r->txing = 0;
}

void tp_nrf_cfg_rone(tp_nrf_cfg *cfg)
{
    unsigned i;
    cfg->channel = TP_NRF_RONE_CHANNEL;
    cfg->rf_setup = TP_NRF_RONE_RF_SETUP;
    for (i = 0; i < TP_NRF_ADDR_LEN; i++)
        cfg->addr[i] = TP_NRF_RONE_ADDR_BYTE;
}

/* FEATURE = EN_DYN_ACK on either chip: a plain nRF24L01 ignores the write
 * until ACTIVATE, and a second ACTIVATE would turn the features off again,
 * so it is sent only when the first write did not stick (in power down).
 * Then DYNPD = 0, which the plain chip also ignored until now. */
static void nrf_features(tp_nrf *r)
{
    nrf_wreg1(r, TP_NRF_REG_FEATURE, TP_NRF_EN_DYN_ACK);
    if (nrf_rreg1(r, TP_NRF_REG_FEATURE) != TP_NRF_EN_DYN_ACK) {
        const uint8_t act[2] = {TP_NRF_CMD_ACTIVATE, TP_NRF_ACTIVATE_KEY};
        uint8_t st[2];
        r->bus.xfer(r->bus.ctx, act, st, sizeof act);
        r->activated = 1;
        nrf_wreg1(r, TP_NRF_REG_FEATURE, TP_NRF_EN_DYN_ACK);
    }
    r->dyn_ack = nrf_rreg1(r, TP_NRF_REG_FEATURE) == TP_NRF_EN_DYN_ACK;
    nrf_wreg1(r, TP_NRF_REG_DYNPD, 0x00); /* static payloads */
}

int tp_nrf_init(tp_nrf *r, const tp_nrf_bus *bus, const tp_nrf_cfg *cfg, tp_rxq *rx)
{
    /* register, value: all written in power-down, then read back */
    uint8_t regs[8][2];
    uint8_t back[TP_NRF_ADDR_LEN];
    unsigned i;
    int ok = 1;

    if (!r || !bus || !bus->xfer || !bus->ce || !cfg || !rx || cfg->channel > TP_NRF_RF_CH_MAX)
        return TP_NRF_EINVAL;
    memset(r, 0, sizeof *r);
    r->bus = *bus;
    r->rx = rx;

    regs[0][0] = TP_NRF_REG_CONFIG;
    regs[0][1] = NRF_CONFIG_BASE; /* power down */
    regs[1][0] = TP_NRF_REG_EN_AA;
    regs[1][1] = 0x00; /* no auto-acknowledge */
    regs[2][0] = TP_NRF_REG_EN_RXADDR;
    regs[2][1] = 0x01; /* pipe 0 only */
    regs[3][0] = TP_NRF_REG_SETUP_AW;
    regs[3][1] = 0x03; /* 5-byte addresses */
    regs[4][0] = TP_NRF_REG_SETUP_RETR;
    regs[4][1] = 0x00; /* no retransmission */
    regs[5][0] = TP_NRF_REG_RF_CH;
    regs[5][1] = cfg->channel;
    regs[6][0] = TP_NRF_REG_RF_SETUP;
    regs[6][1] = cfg->rf_setup;
    regs[7][0] = TP_NRF_REG_RX_PW_P0;
    regs[7][1] = TP_NRF_PAYLOAD;

    /* CE low first: out of RX/TX (a warm restart), into standby or power
     * down, where registers may be written. */
    bus->ce(bus->ctx, 0);
    for (i = 0; i < sizeof regs / sizeof regs[0]; i++)
        nrf_wreg1(r, regs[i][0], regs[i][1]);
    nrf_features(r);
    nrf_wreg(r, TP_NRF_REG_RX_ADDR_P0, cfg->addr, TP_NRF_ADDR_LEN);
    nrf_wreg(r, TP_NRF_REG_TX_ADDR, cfg->addr, TP_NRF_ADDR_LEN);
    nrf_cmd(r, TP_NRF_CMD_FLUSH_TX);
    nrf_cmd(r, TP_NRF_CMD_FLUSH_RX);
    nrf_wreg1(r, TP_NRF_REG_STATUS, TP_NRF_RX_DR | TP_NRF_TX_DS | TP_NRF_MAX_RT);

    /* A missing or dead chip reads all ones or all zeros; check what the
     * link depends on.  RF_SETUP's bits differ between the chips: only the
     * data rate and power bits are compared. */
    for (i = 0; i < sizeof regs / sizeof regs[0]; i++) {
        uint8_t mask = regs[i][0] == TP_NRF_REG_RF_SETUP ? TP_NRF_RF_SETUP_LINK_BITS : 0xFFu;
        if ((nrf_rreg1(r, regs[i][0]) & mask) != (regs[i][1] & mask))
            ok = 0;
    }
    if (nrf_rreg1(r, TP_NRF_REG_DYNPD) != 0x00)
        ok = 0;
    nrf_rreg(r, TP_NRF_REG_RX_ADDR_P0, back, TP_NRF_ADDR_LEN);
    if (memcmp(back, cfg->addr, TP_NRF_ADDR_LEN) != 0)
        ok = 0;
    nrf_rreg(r, TP_NRF_REG_TX_ADDR, back, TP_NRF_ADDR_LEN);
    if (memcmp(back, cfg->addr, TP_NRF_ADDR_LEN) != 0)
        ok = 0;
    /* interrupts cleared, RX FIFO empty, TX FIFO not full, bit 7 zero */
    if (nrf_cmd(r, TP_NRF_CMD_NOP) != 0x0Eu)
        ok = 0;
    if (!ok)
        return TP_NRF_ENODEV;

    /* Power up and listen: with CE already high the chip goes on from its
     * start-up (about 1.5 ms) through RX settling (130 us) into RX mode. */
    r->ready = 1;
    nrf_listen(r);
    return 0;
}

int tp_nrf_send(void *ctx, const uint8_t *data, uint8_t len)
{
    tp_nrf *r = (tp_nrf *)ctx;
    uint8_t tx[1 + TP_NRF_PAYLOAD], rx[1 + TP_NRF_PAYLOAD];
    int taken = 0;

    if (!r || !r->ready)
        return 0;
    if (!data || len == 0 || len > TP_NRF_MSG_MAX) {
        r->tx_bad_len++;
        return 0;
    }
    tx[0] = TP_NRF_CMD_W_TX_PAYLOAD;
    tx[1] = (uint8_t)len;
    tx[2] = TP_NRF_LINK_HDR;
    memcpy(tx + 3, data, len);
    memset(tx + 3 + len, 0, TP_NRF_MSG_MAX - len);

    if (r->bus.lock)
        r->bus.lock(r->bus.ctx, 1);
    if (nrf_cmd(r, TP_NRF_CMD_NOP) & TP_NRF_STATUS_TX_FULL) {
        r->tx_full++;
    } else {
        if (!r->txing) {
            /* Listening: standby-I, transmitter, payload, CE high.  CE
             * stays high, so the chip sends the FIFO and then waits in
             * standby-II (no timed CE pulse). */
            r->bus.ce(r->bus.ctx, 0);
            nrf_wreg1(r, TP_NRF_REG_CONFIG, NRF_CONFIG_BASE | TP_NRF_PWR_UP);
            r->txing = 1;
            r->bus.xfer(r->bus.ctx, tx, rx, sizeof tx);
            r->bus.ce(r->bus.ctx, 1);
        } else {
            r->bus.xfer(r->bus.ctx, tx, rx, sizeof tx);
        }
        r->sent++;
        taken = 1;
    }
    if (r->bus.lock)
        r->bus.lock(r->bus.ctx, 0);
    return taken;
}

void tp_nrf_on_foreign(tp_nrf *r, tp_nrf_foreign_fn fn, void *ctx)
{
    if (!r)
        return;
    r->foreign_ctx = ctx;
    r->foreign = fn;
}

void tp_nrf_on_message(tp_nrf *r, tp_nrf_message_fn fn, void *ctx)
{
    if (!r)
        return;
    r->message_ctx = ctx;
    r->message = fn;
}

/* One payload read from the RX FIFO: queue it or count why not; a packet
 * not in tripatrol's format goes to the foreign hook first. */
static void nrf_take(tp_nrf *r, const uint8_t *p)
{
    const uint8_t len = p[0];
    const int ours = p[1] == TP_NRF_LINK_HDR;
    if (!ours || len == 0 || len > TP_NRF_MSG_MAX) {
        if (r->foreign)
            r->foreign(r->foreign_ctx, p);
        if (!ours)
            r->drop_header++;
        else
            r->drop_len++;
    } else if (r->message ? r->message(r->message_ctx, p + 2, len)
                          : tp_rxq_push(r->rx, TP_CHAN_RADIO, 0, p + 2, len)) {
        r->received++;
    } else {
        r->drop_queue++;
    }
}

void tp_nrf_irq(tp_nrf *r)
{
    uint8_t tx[1 + TP_NRF_PAYLOAD], rx[1 + TP_NRF_PAYLOAD];
    uint8_t status, done;
    unsigned i;

    if (!r || !r->ready)
        return;
    status = nrf_cmd(r, TP_NRF_CMD_NOP);

    /* RX: read, clear RX_DR, look again (the order the datasheet gives:
     * a packet landing after the clear sets RX_DR anew). */
    if (TP_NRF_RX_P_NO(status) != 7u &&
        (nrf_rreg1(r, TP_NRF_REG_FIFO_STATUS) & TP_NRF_FIFO_RX_FULL))
        r->rx_fifo_full++;
    memset(tx, TP_NRF_CMD_NOP, sizeof tx);
    tx[0] = TP_NRF_CMD_R_RX_PAYLOAD;
    for (i = 0; i < NRF_DRAIN_MAX && TP_NRF_RX_P_NO(status) != 7u; i++) {
        r->bus.xfer(r->bus.ctx, tx, rx, sizeof rx);
        nrf_take(r, rx + 1);
        nrf_wreg1(r, TP_NRF_REG_STATUS, TP_NRF_RX_DR);
        status = nrf_cmd(r, TP_NRF_CMD_NOP);
    }
    /* RX_DR with nothing to read (a flag left from before a flush) */
    if ((status & TP_NRF_RX_DR) && TP_NRF_RX_P_NO(status) == 7u)
        nrf_wreg1(r, TP_NRF_REG_STATUS, TP_NRF_RX_DR);

    /* TX: the packets went out; once the TX FIFO is empty, listen again. */
    done = (uint8_t)(status & (TP_NRF_TX_DS | TP_NRF_MAX_RT));
    if (done) {
        nrf_wreg1(r, TP_NRF_REG_STATUS, done);
        if (done & TP_NRF_TX_DS)
            r->tx_done++;
        if (done & TP_NRF_MAX_RT) {
            /* only with auto-acknowledge on: drop what is stuck */
            r->max_rt++;
            nrf_cmd(r, TP_NRF_CMD_FLUSH_TX);
        }
        if (r->txing && (nrf_rreg1(r, TP_NRF_REG_FIFO_STATUS) & TP_NRF_FIFO_TX_EMPTY))
            nrf_listen(r);
    }
}
