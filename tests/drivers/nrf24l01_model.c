/* nrf24l01_model.c - a register-level model of the nRF24L01 (see the
 * header for what is and is not modelled). */
#include "nrf24l01_model.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* registers */
enum {
    R_CONFIG = 0x00, R_EN_AA, R_EN_RXADDR, R_SETUP_AW, R_SETUP_RETR, R_RF_CH,
    R_RF_SETUP, R_STATUS, R_OBSERVE_TX, R_CD, R_RX_ADDR_P0, R_RX_ADDR_P1,
    R_RX_ADDR_P2, R_RX_ADDR_P3, R_RX_ADDR_P4, R_RX_ADDR_P5, R_TX_ADDR,
    R_RX_PW_P0, R_RX_PW_P1, R_RX_PW_P2, R_RX_PW_P3, R_RX_PW_P4, R_RX_PW_P5,
    R_FIFO_STATUS, R_DYNPD = 0x1C, R_FEATURE = 0x1D
};

#define C_PRIM_RX 0x01u
#define C_PWR_UP 0x02u
#define C_CRCO 0x04u
#define C_EN_CRC 0x08u
#define C_MASK_MAX_RT 0x10u
#define C_MASK_TX_DS 0x20u
#define C_MASK_RX_DR 0x40u
#define S_RX_DR 0x40u
#define S_TX_DS 0x20u
#define S_MAX_RT 0x10u

/* Reset values and writable bits of the one-byte registers; `valid` marks
 * the addresses that exist (0x18-0x1B and 0x1E-0x1F are reserved). */
static const struct {
    uint8_t reset, writable, valid, readonly;
} REG[32] = {
    [R_CONFIG] = {0x08, 0x7F, 1, 0},
    [R_EN_AA] = {0x3F, 0x3F, 1, 0},
    [R_EN_RXADDR] = {0x03, 0x3F, 1, 0},
    [R_SETUP_AW] = {0x03, 0x03, 1, 0},
    [R_SETUP_RETR] = {0x03, 0xFF, 1, 0},
    [R_RF_CH] = {0x02, 0x7F, 1, 0},
    [R_RF_SETUP] = {0x0E, 0xBF, 1, 0}, /* the +; the plain chip: below */
    [R_STATUS] = {0x0E, 0x70, 1, 0}, /* bits 6:4 write 1 to clear */
    [R_OBSERVE_TX] = {0x00, 0x00, 1, 1},
    [R_CD] = {0x00, 0x00, 1, 1},
    [R_RX_ADDR_P0] = {0xE7, 0xFF, 1, 0}, /* 5 bytes, kept in addr_p0 */
    [R_RX_ADDR_P1] = {0xC2, 0xFF, 1, 0}, /* 5 bytes, kept in addr_p1 */
    [R_RX_ADDR_P2] = {0xC3, 0xFF, 1, 0},
    [R_RX_ADDR_P3] = {0xC4, 0xFF, 1, 0},
    [R_RX_ADDR_P4] = {0xC5, 0xFF, 1, 0},
    [R_RX_ADDR_P5] = {0xC6, 0xFF, 1, 0},
    [R_TX_ADDR] = {0xE7, 0xFF, 1, 0},    /* 5 bytes, kept in tx_addr */
    [R_RX_PW_P0] = {0x00, 0x3F, 1, 0},
    [R_RX_PW_P1] = {0x00, 0x3F, 1, 0},
    [R_RX_PW_P2] = {0x00, 0x3F, 1, 0},
    [R_RX_PW_P3] = {0x00, 0x3F, 1, 0},
    [R_RX_PW_P4] = {0x00, 0x3F, 1, 0},
    [R_RX_PW_P5] = {0x00, 0x3F, 1, 0},
    [R_FIFO_STATUS] = {0x11, 0x00, 1, 1},
    [R_DYNPD] = {0x00, 0x3F, 1, 0},
    [R_FEATURE] = {0x00, 0x07, 1, 0},
};

static const char *const STATE_NAME[] = {
    "power down", "start-up", "standby-I", "standby-II",
    "RX settling", "RX", "TX settling", "TX"
};

const char *nrfm_state_name(nrfm_state s)
{
    return (unsigned)s < sizeof STATE_NAME / sizeof STATE_NAME[0] ? STATE_NAME[s] : "?";
}

static void misuse(nrfm *m, const char *fmt, ...)
{
    va_list ap;
    char msg[128];
    int k;
    va_start(ap, fmt);
    k = snprintf(msg, sizeof msg, "%s @%u us: ", m->name ? m->name : "nrf",
                 m->air ? (unsigned)m->air->now_us : 0u);
    if (k < 0 || k >= (int)sizeof msg)
        k = 0;
    vsnprintf(msg + k, sizeof msg - (size_t)k, fmt, ap);
    va_end(ap);
    if (m->misuse == 0)
        memcpy(m->first_misuse, msg, sizeof msg);
    memcpy(m->last_misuse, msg, sizeof msg);
    m->misuse++;
}

static void unsupported(nrfm *m, const char *what)
{
    m->unsupported++;
    misuse(m, "not modelled: %s", what);
}

void nrfm_air_init(nrfm_air *air)
{
    memset(air, 0, sizeof *air);
}

/* Where the plain nRF24L01 differs from the table (the +). */
#define PLAIN_RF_SETUP_RESET 0x0Fu
#define PLAIN_RF_SETUP_WRITABLE 0x1Fu /* bits 7:5 reserved */
#define PLUS_RF_SETUP_WRITABLE 0xBFu  /* bit 6 reserved */

uint8_t nrfm_reset_value(nrfm_variant v, uint8_t reg)
{
    if (reg >= 32)
        return 0;
    if (reg == R_RF_SETUP && v == NRFM_PLAIN)
        return PLAIN_RF_SETUP_RESET;
    return REG[reg].reset;
}

static uint8_t writable(const nrfm *m, uint8_t r)
{
    if (r == R_RF_SETUP)
        return m->variant == NRFM_PLAIN ? PLAIN_RF_SETUP_WRITABLE : PLUS_RF_SETUP_WRITABLE;
    return REG[r].writable;
}

/* FEATURE and DYNPD are reachable (the plain chip: after ACTIVATE). */
static int features(const nrfm *m)
{
    return m->variant == NRFM_PLUS || m->features_on;
}

static uint8_t feature(const nrfm *m)
{
    return features(m) ? m->reg[R_FEATURE] : 0;
}

void nrfm_init(nrfm *m, nrfm_air *air, const char *name)
{
    nrfm_init_variant(m, air, name, NRFM_PLUS);
}

void nrfm_init_variant(nrfm *m, nrfm_air *air, const char *name, nrfm_variant v)
{
    unsigned i;
    memset(m, 0, sizeof *m);
    m->variant = v;
    for (i = 0; i < 32; i++)
        m->reg[i] = nrfm_reset_value(v, (uint8_t)i);
    memset(m->addr_p0, 0xE7, 5);
    memset(m->addr_p1, 0xC2, 5);
    memset(m->tx_addr, 0xE7, 5);
    m->state = NRFM_POWER_DOWN;
    m->name = name;
    if (air && air->n < NRFM_AIR_MAX) {
        m->air = air;
        air->node[air->n++] = m;
    }
}

uint8_t nrfm_status(const nrfm *m)
{
    uint8_t s = (uint8_t)(m->reg[R_STATUS] & 0x70u);
    s |= (uint8_t)((m->n_rx ? m->rxf[0].pipe : 7u) << 1);
    if (m->n_tx == NRFM_FIFO)
        s |= 0x01u;
    return s;
}

uint8_t nrfm_fifo_status(const nrfm *m)
{
    uint8_t s = 0;
    if (m->tx_reuse)
        s |= 0x40u;
    if (m->n_tx == NRFM_FIFO)
        s |= 0x20u;
    if (m->n_tx == 0)
        s |= 0x10u;
    if (m->n_rx == NRFM_FIFO)
        s |= 0x02u;
    if (m->n_rx == 0)
        s |= 0x01u;
    return s;
}

int nrfm_irq_asserted(const nrfm *m)
{
    const uint8_t s = m->reg[R_STATUS], c = m->reg[R_CONFIG];
    return ((s & S_RX_DR) && !(c & C_MASK_RX_DR)) || ((s & S_TX_DS) && !(c & C_MASK_TX_DS)) ||
           ((s & S_MAX_RT) && !(c & C_MASK_MAX_RT));
}

static unsigned aw_bytes(const nrfm *m)
{
    return (unsigned)(m->reg[R_SETUP_AW] & 3u) + 2u; /* 1: 3 bytes .. 3: 5 bytes */
}

static uint32_t now(const nrfm *m)
{
    return m->air ? m->air->now_us : 0u;
}

/* ---- the air -------------------------------------------------------------- */

/* The data rate in kbps. */
static unsigned rate_kbps(const nrfm *m)
{
    const uint8_t rf = m->reg[R_RF_SETUP];
    if (m->variant == NRFM_PLUS && (rf & 0x20u))
        return 250u;
    return (rf & 0x08u) ? 2000u : 1000u;
}

static unsigned crc_bytes(const nrfm *m)
{
    /* EN_CRC is forced on while any pipe has auto-acknowledge */
    if (!(m->reg[R_CONFIG] & C_EN_CRC) && m->reg[R_EN_AA] == 0)
        return 0;
    return (m->reg[R_CONFIG] & C_CRCO) ? 2u : 1u;
}

static int same_rf(const nrfm *a, const nrfm *b)
{
    return a->reg[R_RF_CH] == b->reg[R_RF_CH] && rate_kbps(a) == rate_kbps(b);
}

/* The pipe of `rx` that takes the packet `tx` sends, or -1. */
static int match_pipe(const nrfm *tx, nrfm *rx, const nrfm_packet *p)
{
    const unsigned aw = aw_bytes(tx);
    unsigned pipe;
    if (!same_rf(tx, rx) || aw_bytes(rx) != aw || crc_bytes(tx) != crc_bytes(rx))
        return -1;
    for (pipe = 0; pipe < 6; pipe++) {
        uint8_t a[5];
        if (!(rx->reg[R_EN_RXADDR] & (1u << pipe)))
            continue;
        if (pipe == 0) {
            memcpy(a, rx->addr_p0, 5);
        } else {
            memcpy(a, rx->addr_p1, 5);
            if (pipe > 1)
                a[0] = rx->reg[R_RX_ADDR_P0 + pipe];
        }
        if (memcmp(a, tx->tx_addr, aw) != 0)
            continue;
        if ((feature(rx) & 0x04u) && (rx->reg[R_DYNPD] & (1u << pipe))) {
            unsupported(rx, "dynamic payload length");
            return -1;
        }
        if (rx->reg[R_RX_PW_P0 + pipe] != p->len)
            return -1; /* static width differs: the CRC fails */
        return (int)pipe;
    }
    return -1;
}

static int air_index(const nrfm *m)
{
    int i;
    if (!m->air)
        return -1;
    for (i = 0; i < m->air->n; i++)
        if (m->air->node[i] == m)
            return i;
    return -1;
}

static uint32_t air_time_us(const nrfm *m, unsigned len)
{
    /* preamble, address, 9-bit packet control field, payload, CRC */
    const uint32_t bits = 8u * (1u + aw_bytes(m)) + 9u + 8u * len + 8u * crc_bytes(m);
    return (bits * 1000u + rate_kbps(m) - 1u) / rate_kbps(m);
}

static void tx_begin(nrfm *m)
{
    const int me = air_index(m);
    int i;
    if (m->n_tx == 0) {
        m->state = m->ce ? NRFM_STANDBY_II : NRFM_STANDBY_I;
        return;
    }
    if ((m->reg[R_EN_AA] & 1u) && (m->reg[R_SETUP_RETR] & 0x0Fu))
        unsupported(m, "auto-acknowledge / retransmission (EN_AA pipe 0 with ARC > 0)");
    m->state = NRFM_TX;
    m->timer_us = air_time_us(m, m->txf[0].len);
    m->tx_packets++;
    if (me < 0)
        return;
    memset(&m->flight, 0, sizeof m->flight);
    m->flight.pkt = m->txf[0];
    for (i = 0; i < m->air->n; i++) {
        nrfm *o = m->air->node[i];
        if (o == m || !same_rf(m, o))
            continue;
        m->flight.heard[i] = 1;
        m->flight.in_rx[i] = o->state == NRFM_RX;
        m->flight.epoch[i] = o->rx_epoch;
        if (o->hearing++)
            o->garbled = 1;
    }
}

/* The packet in flight ends: delivered (done) or cut off (power down). */
static void tx_end(nrfm *m, int done)
{
    const int me = air_index(m);
    int i;
    if (me >= 0) {
        for (i = 0; i < m->air->n; i++) {
            nrfm *o = m->air->node[i];
            int pipe;
            if (!m->flight.heard[i])
                continue;
            if (done && m->flight.in_rx[i] && o->state == NRFM_RX && o->rx_epoch == m->flight.epoch[i] &&
                (pipe = match_pipe(m, o, &m->flight.pkt)) >= 0) {
                if (o->garbled) {
                    o->rx_lost_collision++;
                } else if (o->n_rx == NRFM_FIFO) {
                    o->rx_lost_full++;
                } else {
                    o->rxf[o->n_rx] = m->flight.pkt;
                    o->rxf[o->n_rx].pipe = (uint8_t)pipe;
                    o->n_rx++;
                    o->rx_packets++;
                    o->reg[R_STATUS] |= S_RX_DR;
                }
            }
            if (o->hearing && --o->hearing == 0)
                o->garbled = 0;
        }
    }
    if (!done)
        return;
    if (!m->tx_reuse) {
        memmove(&m->txf[0], &m->txf[1], sizeof m->txf[0] * (NRFM_FIFO - 1));
        m->n_tx--;
    }
    m->reg[R_STATUS] |= S_TX_DS;
    if (m->ce && m->n_tx && !m->tx_reuse) {
        m->state = NRFM_TX_SETTLING;
        m->timer_us = NRFM_T_SETTLE_US;
    } else {
        m->state = m->ce ? NRFM_STANDBY_II : NRFM_STANDBY_I;
    }
}

int nrfm_inject_rx(nrfm *m, const uint8_t *data, uint8_t len, uint8_t pipe)
{
    if (m->n_rx == NRFM_FIFO) {
        m->rx_lost_full++;
        return 0;
    }
    if (len > NRFM_PAYLOAD_MAX)
        len = NRFM_PAYLOAD_MAX;
    memset(&m->rxf[m->n_rx], 0, sizeof m->rxf[0]);
    memcpy(m->rxf[m->n_rx].data, data, len);
    m->rxf[m->n_rx].len = len;
    m->rxf[m->n_rx].pipe = (uint8_t)(pipe & 7u);
    m->n_rx++;
    m->rx_packets++;
    m->reg[R_STATUS] |= S_RX_DR;
    return 1;
}

/* ---- the mode state machine ------------------------------------------------ */

static void settle(nrfm *m, nrfm_state s)
{
    m->state = s;
    m->timer_us = NRFM_T_SETTLE_US;
}

/* Follow CONFIG, CE and the TX FIFO into the state they call for. */
static void eval(nrfm *m)
{
    int guard;
    for (guard = 0; guard < 4; guard++) {
        const nrfm_state before = m->state;
        const int pwr = (m->reg[R_CONFIG] & C_PWR_UP) != 0;
        const int prx = (m->reg[R_CONFIG] & C_PRIM_RX) != 0;
        if (!pwr && m->state != NRFM_POWER_DOWN) {
            if (m->state == NRFM_TX)
                tx_end(m, 0);
            m->state = NRFM_POWER_DOWN;
            continue;
        }
        switch (m->state) {
        case NRFM_POWER_DOWN:
            if (pwr) {
                m->state = NRFM_STARTUP;
                m->timer_us = NRFM_T_STARTUP_US;
            }
            break;
        case NRFM_STARTUP:
            break; /* the timer ends it */
        case NRFM_STANDBY_I:
            if (m->ce) {
                if (prx)
                    settle(m, NRFM_RX_SETTLING);
                else if (m->n_tx)
                    settle(m, NRFM_TX_SETTLING);
                else
                    m->state = NRFM_STANDBY_II;
            }
            break;
        case NRFM_STANDBY_II:
            if (!m->ce)
                m->state = NRFM_STANDBY_I;
            else if (prx)
                settle(m, NRFM_RX_SETTLING);
            else if (m->n_tx && !m->tx_reuse)
                settle(m, NRFM_TX_SETTLING);
            break;
        case NRFM_RX_SETTLING:
        case NRFM_RX:
            if (!m->ce || !prx)
                m->state = NRFM_STANDBY_I;
            break;
        case NRFM_TX_SETTLING:
            if (!m->ce && now(m) - m->ce_rise_us < NRFM_T_CE_PULSE_US) {
                misuse(m, "CE pulse of %u us (< 10 us) to start a transmission",
                       (unsigned)(now(m) - m->ce_rise_us));
                m->state = NRFM_STANDBY_I;
            }
            break;
        case NRFM_TX:
            break; /* the packet finishes first */
        }
        if (m->state == before)
            return;
    }
}

static void tick(nrfm *m)
{
    switch (m->state) {
    case NRFM_STARTUP:
        if (--m->timer_us == 0) {
            m->state = NRFM_STANDBY_I;
            eval(m);
        }
        break;
    case NRFM_RX_SETTLING:
        if (--m->timer_us == 0) {
            m->state = NRFM_RX;
            m->rx_epoch++;
        }
        break;
    case NRFM_TX_SETTLING:
        if (--m->timer_us == 0)
            tx_begin(m);
        break;
    case NRFM_TX:
        if (--m->timer_us == 0) {
            tx_end(m, 1);
            eval(m);
        }
        break;
    default:
        break;
    }
}

void nrfm_air_run(nrfm_air *air, uint32_t us)
{
    while (us--) {
        int i;
        air->now_us++;
        for (i = 0; i < air->n; i++)
            tick(air->node[i]);
    }
}

void nrfm_ce(nrfm *m, int high)
{
    high = high != 0;
    if (high && !m->ce)
        m->ce_rise_us = now(m);
    m->ce = (uint8_t)high;
    eval(m);
}

/* ---- SPI -------------------------------------------------------------------- */

static int reg_writes_allowed(const nrfm *m)
{
    return m->state == NRFM_POWER_DOWN || m->state == NRFM_STARTUP ||
           m->state == NRFM_STANDBY_I || m->state == NRFM_STANDBY_II;
}

uint8_t nrfm_reg(const nrfm *m, uint8_t r)
{
    r &= 0x1Fu;
    if (r == R_STATUS)
        return nrfm_status(m);
    if (r == R_FIFO_STATUS)
        return nrfm_fifo_status(m);
    if ((r == R_FEATURE || r == R_DYNPD) && !features(m))
        return 0;
    return m->reg[r];
}

uint8_t nrfm_miso(const nrfm *m, uint8_t cmd, size_t i)
{
    if (i == 0)
        return nrfm_status(m);
    if (cmd < 0x20u) {
        const uint8_t r = cmd;
        if (r == R_RX_ADDR_P0 || r == R_RX_ADDR_P1 || r == R_TX_ADDR) {
            const uint8_t *a = r == R_RX_ADDR_P0 ? m->addr_p0 : r == R_RX_ADDR_P1 ? m->addr_p1 : m->tx_addr;
            return i <= 5 ? a[i - 1] : 0;
        }
        return i == 1 ? nrfm_reg(m, r) : 0;
    }
    if (cmd == 0x61u) /* R_RX_PAYLOAD */
        return (m->n_rx && i <= m->rxf[0].len) ? m->rxf[0].data[i - 1] : 0;
    if (cmd == 0x60u) /* R_RX_PL_WID */
        return (i == 1 && m->n_rx && features(m)) ? m->rxf[0].len : 0;
    return 0;
}

static void read_register(nrfm *m, uint8_t r)
{
    m->rreg_count[r]++;
    if (!REG[r].valid)
        misuse(m, "R_REGISTER of reserved register 0x%02X", r);
}

/* A payload into the TX FIFO (W_TX_PAYLOAD and W_TX_PAYLOAD_NOACK). */
static void tx_payload(nrfm *m, const uint8_t *d, size_t len, const char *what)
{
    if (len == 0 || len > NRFM_PAYLOAD_MAX) {
        misuse(m, "%s of %u bytes", what, (unsigned)len);
        return;
    }
    if (m->n_tx == NRFM_FIFO) {
        misuse(m, "%s with the TX FIFO full", what);
        return;
    }
    m->tx_reuse = 0;
    m->txf[m->n_tx].len = (uint8_t)len;
    memset(m->txf[m->n_tx].data, 0, NRFM_PAYLOAD_MAX);
    memcpy(m->txf[m->n_tx].data, d, len);
    m->n_tx++;
    eval(m);
}

static void write_register(nrfm *m, uint8_t r, const uint8_t *d, size_t len)
{
    if (!REG[r].valid) {
        misuse(m, "W_REGISTER of reserved register 0x%02X", r);
        return;
    }
    if (len == 0) {
        misuse(m, "W_REGISTER 0x%02X without data", r);
        return;
    }
    if (r != R_STATUS && !reg_writes_allowed(m))
        misuse(m, "W_REGISTER 0x%02X in %s (only in power down or standby)", r,
               nrfm_state_name(m->state));
    m->wreg_count[r]++;
    if (REG[r].readonly) {
        misuse(m, "W_REGISTER of read-only register 0x%02X", r);
        return;
    }
    if (r == R_RX_ADDR_P0 || r == R_RX_ADDR_P1 || r == R_TX_ADDR) {
        uint8_t *a = r == R_RX_ADDR_P0 ? m->addr_p0 : r == R_RX_ADDR_P1 ? m->addr_p1 : m->tx_addr;
        if (len != aw_bytes(m))
            misuse(m, "address 0x%02X written with %u bytes, address width %u", r,
                   (unsigned)len, aw_bytes(m));
        memcpy(a, d, len < 5 ? len : 5);
        return;
    }
    if (len != 1)
        misuse(m, "W_REGISTER of %u bytes to one-byte register 0x%02X", (unsigned)len, r);
    if (r == R_STATUS) {
        m->reg[R_STATUS] &= (uint8_t)~(d[0] & 0x70u);
        return;
    }
    if ((r == R_FEATURE || r == R_DYNPD) && !features(m)) {
        m->feature_writes_ignored++; /* the plain chip before ACTIVATE */
        return;
    }
    if (d[0] & (uint8_t)~writable(m, r))
        misuse(m, "W_REGISTER 0x%02X = 0x%02X sets reserved bits", r, d[0]);
    m->reg[r] = (uint8_t)(d[0] & writable(m, r));
    if (r == R_SETUP_AW && m->reg[r] == 0)
        misuse(m, "SETUP_AW = 0 (illegal address width)");
    if (r >= R_RX_PW_P0 && r <= R_RX_PW_P5 && m->reg[r] > NRFM_PAYLOAD_MAX)
        misuse(m, "RX_PW 0x%02X = %u (> 32)", r, m->reg[r]);
    if ((r == R_FEATURE || r == R_DYNPD) && (feature(m) & 0x04u) && m->reg[R_DYNPD])
        unsupported(m, "dynamic payload length");
    if (r == R_CONFIG)
        eval(m);
}

void nrfm_xfer(nrfm *m, const uint8_t *tx, uint8_t *rx, size_t n)
{
    uint8_t cmd;
    size_t i;
    m->spi_xfers++;
    if (n == 0) {
        misuse(m, "empty SPI transaction");
        return;
    }
    cmd = tx[0];
    /* what the chip clocks out comes from the state at the start */
    for (i = 0; i < n; i++)
        rx[i] = nrfm_miso(m, cmd, i);
    if (cmd < 0x20u) {
        read_register(m, cmd);
    } else if (cmd < 0x40u) {
        write_register(m, (uint8_t)(cmd & 0x1Fu), tx + 1, n - 1);
    } else if (cmd == 0x61u) { /* R_RX_PAYLOAD */
        m->cmd_payload_reads++;
        if (m->n_rx == 0) {
            misuse(m, "R_RX_PAYLOAD with the RX FIFO empty");
            return;
        }
        if (n - 1 != m->rxf[0].len)
            misuse(m, "R_RX_PAYLOAD of %u bytes, payload width %u", (unsigned)(n - 1),
                   m->rxf[0].len);
        memmove(&m->rxf[0], &m->rxf[1], sizeof m->rxf[0] * (NRFM_FIFO - 1));
        m->n_rx--;
    } else if (cmd == 0xA0u) { /* W_TX_PAYLOAD */
        m->cmd_payload_writes++;
        tx_payload(m, tx + 1, n - 1, "W_TX_PAYLOAD");
    } else if (cmd == 0xB0u) { /* W_TX_PAYLOAD_NOACK */
        if (!(feature(m) & 0x01u)) {
            m->noack_ignored++;
            return;
        }
        m->cmd_payload_writes++;
        m->cmd_noack_writes++;
        tx_payload(m, tx + 1, n - 1, "W_TX_PAYLOAD_NOACK");
    } else if (cmd == 0xE1u) { /* FLUSH_TX */
        m->cmd_flush_tx++;
        if (m->state == NRFM_TX) {
            misuse(m, "FLUSH_TX while a packet is on the air");
            return;
        }
        m->n_tx = 0;
        m->tx_reuse = 0;
    } else if (cmd == 0xE2u) { /* FLUSH_RX */
        m->cmd_flush_rx++;
        m->n_rx = 0;
    } else if (cmd == 0xE3u) { /* REUSE_TX_PL */
        if (m->state == NRFM_TX)
            misuse(m, "REUSE_TX_PL while a packet is on the air");
        else
            m->tx_reuse = m->n_tx != 0;
    } else if (cmd == 0x60u) { /* R_RX_PL_WID */
    } else if (cmd == 0x50u) { /* ACTIVATE */
        m->cmd_activate++;
        if (m->variant == NRFM_PLUS)
            return; /* not a command of the + */
        if (n != 2) {
            misuse(m, "ACTIVATE of %u bytes", (unsigned)n);
            return;
        }
        if (!reg_writes_allowed(m))
            misuse(m, "ACTIVATE in %s (only in power down or standby)", nrfm_state_name(m->state));
        if (tx[1] == 0x73u)
            m->features_on = (uint8_t)!m->features_on;
    } else if (cmd == 0xFFu) { /* NOP */
    } else {
        misuse(m, "unknown or unmodelled command 0x%02X", cmd);
    }
}
