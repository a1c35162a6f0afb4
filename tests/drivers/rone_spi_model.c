/* rone_spi_model.c - a register-level model of SSI0, the GPIO ports and
 * the device decoder of the r-one (see the header for what it covers). */
#include "rone_spi_model.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define RCGC1 0x400FE104u
#define RCGC2 0x400FE108u
#define SSI0_BASE 0x40008000u

/* SSI0 register offsets and bits */
#define CR0 0x000u
#define CR1 0x004u
#define DR 0x008u
#define SR 0x00Cu
#define CPSR 0x010u
#define IM 0x014u
#define RIS 0x018u
#define MIS 0x01Cu
#define ICR 0x020u
#define CR1_SSE 0x2u
#define CR1_MS 0x4u

/* GPIO offsets */
#define G_DIR 0x400u
#define G_IS 0x404u
#define G_IBE 0x408u
#define G_IEV 0x40Cu
#define G_IM 0x410u
#define G_RIS 0x414u
#define G_MIS 0x418u
#define G_ICR 0x41Cu
#define G_AFSEL 0x420u
#define G_PUR 0x510u
#define G_DEN 0x51Cu

#define PORT_A 0u
#define PORT_G 6u

static rspim *g_m;

static const char *const MIS_NAME[RSPIM_MIS_COUNT] = {
    "clock gated", "SSI set up while enabled", "SSI not set up", "pins", "no device",
    "SPI mode", "clock too fast", "code changed while enabled", "selection changed while busy",
    "RX overrun", "TX FIFO full", "RX FIFO empty", "no such register"
};

static void misuse(rspim *m, enum rspim_misuse k, const char *fmt, ...)
{
    char msg[160];
    va_list ap;
    int at;
    at = snprintf(msg, sizeof msg, "rspim @%llu ns: %s: ", (unsigned long long)m->now_ns, MIS_NAME[k]);
    if (at < 0 || at >= (int)sizeof msg)
        at = 0;
    va_start(ap, fmt);
    vsnprintf(msg + at, sizeof msg - (size_t)at, fmt, ap);
    va_end(ap);
    if (rspim_misuse_total(m) == 0)
        memcpy(m->first_misuse, msg, sizeof msg);
    m->misuse[k]++;
    if (!m->quiet)
        fprintf(stderr, "  %s\n", msg);
}

unsigned rspim_misuse_total(const rspim *m)
{
    unsigned k, t = 0;
    for (k = 0; k < RSPIM_MIS_COUNT; k++)
        t += m->misuse[k];
    return t;
}

void rspim_init(rspim *m)
{
    memset(m, 0, sizeof *m);
    m->sel = -1;
    /* the pins assumed to leave reset on their peripherals */
    m->port[0].afsel = 0x3F; /* PA0-1 UART0, PA2-5 SSI0 */
    m->port[1].afsel = 0x0C; /* PB2-3 I2C0 */
    m->port[2].afsel = 0x0F; /* PC0-3 JTAG */
    m->port[2].den = 0x0F;
}

void rspim_attach(rspim *m)
{
    g_m = m;
}

void rspim_plug(rspim *m, unsigned code, rspim_device *d)
{
    if (code < 8)
        m->dev[code] = d;
}

const rspim_session *rspim_session_at(const rspim *m, unsigned i)
{
    if (i >= m->sessions || m->sessions - i > RSPIM_TRACE)
        return NULL;
    return &m->trace[i % RSPIM_TRACE];
}

/* ---- pins ------------------------------------------------------------------ */

static int is_output(const rspim_port *p, unsigned pin)
{
    const uint8_t b = (uint8_t)(1u << pin);
    return (p->dir & b) && (p->den & b) && !(p->afsel & b);
}

int rspim_pin(const rspim *m, unsigned port, unsigned pin)
{
    const rspim_port *p = &m->port[port];
    const uint8_t b = (uint8_t)(1u << pin);
    if (is_output(p, pin))
        return (p->data & b) != 0;
    if (p->ext_driven & b)
        return (p->ext & b) != 0;
    return (p->pur & b) != 0;
}

static uint8_t levels(const rspim *m, unsigned port)
{
    uint8_t v = 0;
    unsigned pin;
    for (pin = 0; pin < 8; pin++)
        if (rspim_pin(m, port, pin))
            v |= (uint8_t)(1u << pin);
    return v;
}

/* Interrupt sense after the pins may have changed; output hooks. */
static void sense(rspim *m, unsigned port)
{
    rspim_port *p = &m->port[port];
    const uint8_t now = levels(m, port), changed = (uint8_t)(now ^ p->seen);
    unsigned pin;
    for (pin = 0; pin < 8; pin++) {
        const uint8_t b = (uint8_t)(1u << pin);
        if (p->is & b) { /* level */
            if (((now & b) != 0) == ((p->iev & b) != 0))
                p->ris |= b;
        } else if (changed & b) { /* edge */
            const int rising = (now & b) != 0;
            if ((p->ibe & b) || rising == ((p->iev & b) != 0))
                p->ris |= b;
        }
        if ((changed & b) && m->on_pin)
            m->on_pin(m->hook_ctx, port, pin, (now & b) != 0);
    }
    p->seen = now;
}

int rspim_irq(const rspim *m, unsigned port)
{
    return (m->port[port].ris & m->port[port].im) != 0;
}

void rspim_drive(rspim *m, unsigned port, unsigned pin, int level)
{
    rspim_port *p = &m->port[port];
    const uint8_t b = (uint8_t)(1u << pin);
    if (level < 0) {
        p->ext_driven &= (uint8_t)~b;
    } else {
        p->ext_driven |= b;
        if (level)
            p->ext |= b;
        else
            p->ext &= (uint8_t)~b;
    }
    sense(m, port);
}

/* ---- the decoder ---------------------------------------------------------- */

static int ssi_busy(const rspim *m)
{
    return m->shifting || (m->n_tx && (m->cr1 & CR1_SSE));
}

static void decode(rspim *m)
{
    int sel = -1;
    if (rspim_pin(m, PORT_G, 0))
        sel = rspim_pin(m, PORT_A, 3) | (rspim_pin(m, PORT_A, 6) << 1) | (rspim_pin(m, PORT_A, 7) << 2);
    if (sel == m->sel)
        return;
    if (ssi_busy(m))
        misuse(m, RSPIM_MIS_SELECT_BUSY, "code %d -> %d with %u queued%s", m->sel, sel, m->n_tx,
               m->shifting ? " and one shifting" : "");
    if (m->sel >= 0 && sel >= 0)
        misuse(m, RSPIM_MIS_CODE_ON, "code %d -> %d", m->sel, sel);
    if (m->sel >= 0 && m->dev[m->sel] && m->dev[m->sel]->select)
        m->dev[m->sel]->select(m->dev[m->sel]->ctx, 0);
    m->sel = sel;
    if (sel >= 0) {
        rspim_session *s = &m->trace[m->sessions % RSPIM_TRACE];
        memset(s, 0, sizeof *s);
        s->code = (uint8_t)sel;
        m->sessions++;
        m->selects[sel]++;
        if (m->dev[sel] && m->dev[sel]->select)
            m->dev[sel]->select(m->dev[sel]->ctx, 1);
    }
}

/* ---- SSI0 ------------------------------------------------------------------ */

uint32_t rspim_ssi_hz(const rspim *m)
{
    const uint32_t scr = (m->cr0 >> 8) & 0xFFu;
    if (m->cpsr < 2)
        return 0;
    return RSPIM_SYSCLK / (m->cpsr * (1u + scr));
}

unsigned rspim_ssi_mode(const rspim *m)
{
    return ((m->cr0 >> 6) & 1u) * 2u + ((m->cr0 >> 7) & 1u);
}

static void byte_done(rspim *m)
{
    const uint8_t mosi = m->shift_byte;
    uint8_t miso = 0xFF;
    const uint32_t hz = rspim_ssi_hz(m);
    const unsigned mode = rspim_ssi_mode(m);
    static const unsigned spi_pins[3] = {2, 4, 5}, code_pins[3] = {3, 6, 7};
    unsigned i;

    m->shifting = 0;
    if (!(m->cr1 & CR1_SSE) || (m->cr1 & CR1_MS) || ((m->cr0 >> 4) & 3u) != 0 || (m->cr0 & 0xFu) != 7u ||
        m->cpsr < 2 || (m->cpsr & 1u))
        misuse(m, RSPIM_MIS_SSI_SETUP, "CR0 0x%04X CR1 0x%X CPSR %u", (unsigned)m->cr0,
               (unsigned)m->cr1, (unsigned)m->cpsr);
    for (i = 0; i < 3; i++) {
        const uint8_t b = (uint8_t)(1u << spi_pins[i]);
        if (!(m->port[PORT_A].afsel & b) || !(m->port[PORT_A].den & b))
            misuse(m, RSPIM_MIS_PINS, "PA%u not on SSI0", spi_pins[i]);
        if (!is_output(&m->port[PORT_A], code_pins[i]))
            misuse(m, RSPIM_MIS_PINS, "decoder pin PA%u not a driven output", code_pins[i]);
    }
    if (!is_output(&m->port[PORT_G], 0))
        misuse(m, RSPIM_MIS_PINS, "decoder enable PG0 not a driven output");
    if (m->sel < 0 || !m->dev[m->sel]) {
        misuse(m, RSPIM_MIS_NO_DEVICE, "byte 0x%02X with %s", mosi,
               m->sel < 0 ? "the decoder disabled" : "no device at the code");
    } else {
        rspim_device *d = m->dev[m->sel];
        rspim_session *s = &m->trace[(m->sessions - 1u) % RSPIM_TRACE];
        if (mode != d->mode)
            misuse(m, RSPIM_MIS_MODE, "%s takes mode %u, byte in mode %u", d->name, d->mode, mode);
        if (hz > d->max_hz)
            misuse(m, RSPIM_MIS_FAST, "%s takes %u Hz, byte at %u Hz", d->name, (unsigned)d->max_hz,
                   (unsigned)hz);
        if (s->bytes == 0) {
            s->mode = (uint8_t)mode;
            s->hz = hz;
        }
        s->bytes++;
        m->bytes[m->sel]++;
        if (d->byte)
            miso = d->byte(d->ctx, mosi);
    }
    if (m->n_rx == RSPIM_FIFO) {
        misuse(m, RSPIM_MIS_OVERRUN, "byte 0x%02X lost", miso);
    } else {
        m->rxf[m->n_rx++] = miso;
    }
}

/* Time passes to m->now_ns; returns the bytes finished. */
static unsigned shift(rspim *m)
{
    unsigned done = 0;
    for (;;) {
        if (!m->shifting && m->n_tx && (m->cr1 & CR1_SSE)) {
            const uint32_t scr = (m->cr0 >> 8) & 0xFFu;
            const uint64_t cycles = 8ull * (m->cpsr ? m->cpsr : 2u) * (1u + scr);
            /* a byte that waited starts when the one before ended */
            const uint64_t start = done ? m->shift_end_ns : m->now_ns;
            m->shift_byte = m->txf[0];
            memmove(m->txf, m->txf + 1, --m->n_tx);
            m->shifting = 1;
            m->shift_end_ns = start + cycles * (1000000000ull / RSPIM_SYSCLK);
        }
        if (!m->shifting || m->stall || m->now_ns < m->shift_end_ns)
            return done;
        byte_done(m);
        done++;
    }
}

static void after_bytes(rspim *m, unsigned done)
{
    if (!done || m->in_hook || !m->on_byte)
        return;
    m->in_hook = 1;
    m->on_byte(m->hook_ctx, m->sel);
    m->in_hook = 0;
}

void rspim_wait_us(rspim *m, uint32_t us)
{
    unsigned done;
    m->now_ns += (uint64_t)us * 1000u;
    done = shift(m);
    after_bytes(m, done);
}

/* Every access: a little time, bytes finishing, maybe an interrupt. */
static void access(rspim *m)
{
    m->accesses++;
    m->now_ns += RSPIM_NS_PER_ACCESS;
    after_bytes(m, shift(m));
}

static uint32_t ssi_rd(rspim *m, uint32_t off)
{
    switch (off) {
    case CR0: return m->cr0;
    case CR1: return m->cr1;
    case CPSR: return m->cpsr;
    case IM: return m->im;
    case RIS: return m->ris;
    case MIS: return m->ris & m->im;
    case SR:
        return (m->n_tx == 0 ? 1u : 0u) | (m->n_tx < RSPIM_FIFO ? 2u : 0u) | (m->n_rx ? 4u : 0u) |
               (m->n_rx == RSPIM_FIFO ? 8u : 0u) | (ssi_busy(m) ? 16u : 0u);
    case DR: {
        uint8_t v;
        if (m->n_rx == 0) {
            misuse(m, RSPIM_MIS_RX_EMPTY, "DR read");
            return 0;
        }
        v = m->rxf[0];
        memmove(m->rxf, m->rxf + 1, --m->n_rx);
        return v;
    }
    default:
        misuse(m, RSPIM_MIS_OFFSET, "SSI0 read +0x%03X", (unsigned)off);
        return 0;
    }
}

static void ssi_wr(rspim *m, uint32_t off, uint32_t v)
{
    const int on = (m->cr1 & CR1_SSE) != 0;
    switch (off) {
    case CR0:
        if (on)
            misuse(m, RSPIM_MIS_SSI_CONFIG, "CR0 = 0x%04X", (unsigned)v);
        m->cr0 = v & 0xFFFFu;
        break;
    case CPSR:
        if (on)
            misuse(m, RSPIM_MIS_SSI_CONFIG, "CPSR = %u", (unsigned)v);
        m->cpsr = v & 0xFFu;
        break;
    case CR1:
        if (on && ((v ^ m->cr1) & CR1_MS))
            misuse(m, RSPIM_MIS_SSI_CONFIG, "CR1 MS changed");
        m->cr1 = v & 0xFu;
        break;
    case IM: m->im = v & 0xFu; break;
    case ICR: m->ris &= ~(v & 3u); break;
    case DR:
        if (m->n_tx == RSPIM_FIFO) {
            misuse(m, RSPIM_MIS_TX_FULL, "DR = 0x%02X", (unsigned)(v & 0xFFu));
            break;
        }
        m->txf[m->n_tx++] = (uint8_t)v;
        after_bytes(m, shift(m)); /* an idle shifter starts at once */
        break;
    default:
        misuse(m, RSPIM_MIS_OFFSET, "SSI0 write +0x%03X", (unsigned)off);
    }
}

/* ---- GPIO ------------------------------------------------------------------ */

static int port_of(uint32_t addr, uint32_t *off)
{
    if (addr >= 0x40004000u && addr < 0x40008000u) {
        *off = addr & 0xFFFu;
        return (int)((addr - 0x40004000u) >> 12);
    }
    if (addr >= 0x40024000u && addr < 0x40027000u) {
        *off = addr & 0xFFFu;
        return (int)(4u + ((addr - 0x40024000u) >> 12));
    }
    return -1;
}

static uint8_t *gpio_reg(rspim_port *p, uint32_t off)
{
    switch (off) {
    case G_DIR: return &p->dir;
    case G_IS: return &p->is;
    case G_IBE: return &p->ibe;
    case G_IEV: return &p->iev;
    case G_IM: return &p->im;
    case G_AFSEL: return &p->afsel;
    case G_PUR: return &p->pur;
    case G_DEN: return &p->den;
    default: return NULL;
    }
}

static uint32_t gpio_rd(rspim *m, unsigned port, uint32_t off)
{
    rspim_port *p = &m->port[port];
    uint8_t *r;
    if (off < 0x400u) {
        const uint8_t mask = (uint8_t)(off >> 2);
        uint8_t v = 0;
        unsigned pin;
        for (pin = 0; pin < 8; pin++) {
            const uint8_t b = (uint8_t)(1u << pin);
            if (!(mask & b) || !(p->den & b))
                continue;
            if (((p->dir & b) && !(p->afsel & b)) ? (p->data & b) : rspim_pin(m, port, pin))
                v |= b;
        }
        return v;
    }
    if (off == G_RIS)
        return p->ris;
    if (off == G_MIS)
        return p->ris & p->im;
    r = gpio_reg(p, off);
    if (!r) {
        misuse(m, RSPIM_MIS_OFFSET, "GPIO %c read +0x%03X", 'A' + port, (unsigned)off);
        return 0;
    }
    return *r;
}

static void gpio_wr(rspim *m, unsigned port, uint32_t off, uint32_t v)
{
    rspim_port *p = &m->port[port];
    uint8_t *r;
    if (off < 0x400u) {
        const uint8_t mask = (uint8_t)(off >> 2);
        p->data = (uint8_t)((p->data & ~mask) | (v & mask));
    } else if (off == G_ICR) {
        p->ris &= (uint8_t)~v;
    } else if ((r = gpio_reg(p, off)) != NULL) {
        *r = (uint8_t)v;
    } else {
        misuse(m, RSPIM_MIS_OFFSET, "GPIO %c write +0x%03X", 'A' + port, (unsigned)off);
        return;
    }
    sense(m, port);
    if (port == PORT_A || port == PORT_G)
        decode(m);
}

/* ---- the register interface --------------------------------------------------- */

uint32_t rspim_rd(uint32_t addr)
{
    rspim *m = g_m;
    uint32_t off;
    int port;
    access(m);
    if (addr == RCGC1)
        return m->rcgc1;
    if (addr == RCGC2)
        return m->rcgc2;
    if (addr >= SSI0_BASE && addr < SSI0_BASE + 0x1000u) {
        if (!(m->rcgc1 & (1u << 4))) {
            misuse(m, RSPIM_MIS_CLOCK_GATED, "SSI0 read +0x%03X", (unsigned)(addr - SSI0_BASE));
            return 0;
        }
        return ssi_rd(m, addr - SSI0_BASE);
    }
    port = port_of(addr, &off);
    if (port >= 0 && port < RSPIM_PORTS) {
        if (!(m->rcgc2 & (1u << port))) {
            misuse(m, RSPIM_MIS_CLOCK_GATED, "GPIO %c read", 'A' + port);
            return 0;
        }
        return gpio_rd(m, (unsigned)port, off);
    }
    misuse(m, RSPIM_MIS_OFFSET, "read 0x%08X", (unsigned)addr);
    return 0;
}

void rspim_wr(uint32_t addr, uint32_t v)
{
    rspim *m = g_m;
    uint32_t off;
    int port;
    access(m);
    if (addr == RCGC1) {
        m->rcgc1 = v;
        return;
    }
    if (addr == RCGC2) {
        m->rcgc2 = v;
        return;
    }
    if (addr >= SSI0_BASE && addr < SSI0_BASE + 0x1000u) {
        if (!(m->rcgc1 & (1u << 4))) {
            misuse(m, RSPIM_MIS_CLOCK_GATED, "SSI0 write +0x%03X", (unsigned)(addr - SSI0_BASE));
            return;
        }
        ssi_wr(m, addr - SSI0_BASE, v);
        return;
    }
    port = port_of(addr, &off);
    if (port >= 0 && port < RSPIM_PORTS) {
        if (!(m->rcgc2 & (1u << port))) {
            misuse(m, RSPIM_MIS_CLOCK_GATED, "GPIO %c write", 'A' + port);
            return;
        }
        gpio_wr(m, (unsigned)port, off, v);
        return;
    }
    misuse(m, RSPIM_MIS_OFFSET, "write 0x%08X", (unsigned)addr);
}

/* ---- the nRF24L01 model on the bus ------------------------------------------- */

/* What an answer depends on, that can change outside a transaction. */
static uint32_t nrf_stamp(const nrfm *c)
{
    return (uint32_t)nrfm_status(c) | ((uint32_t)c->n_rx << 8) | ((uint32_t)c->n_tx << 12) |
           ((uint32_t)c->state << 16) | (c->rx_packets << 20);
}

static void nrf_select(void *ctx, int on)
{
    rspim_nrf *g = (rspim_nrf *)ctx;
    if (on) {
        g->n = 0;
        g->selected = 1;
        g->before = nrf_stamp(g->chip);
        return;
    }
    if (g->selected && g->n) {
        uint8_t rx[64];
        /* the bytes streamed must be what the transaction answers, unless
         * something else (a packet landing) changed the chip meanwhile */
        const int same = nrf_stamp(g->chip) == g->before;
        nrfm_xfer(g->chip, g->tx, rx, g->n);
        if (same && memcmp(rx, g->rx, g->n) != 0)
            g->mismatch++;
    }
    g->selected = 0;
}

static uint8_t nrf_byte(void *ctx, uint8_t mosi)
{
    rspim_nrf *g = (rspim_nrf *)ctx;
    uint8_t miso;
    if (g->n == sizeof g->tx) {
        g->too_long++;
        return 0xFF;
    }
    g->tx[g->n] = mosi;
    miso = nrfm_miso(g->chip, g->tx[0], g->n);
    g->rx[g->n++] = miso;
    return miso;
}

void rspim_nrf_init(rspim_nrf *g, rspim *bus, nrfm *chip, unsigned code)
{
    memset(g, 0, sizeof *g);
    g->chip = chip;
    g->bus = bus;
    g->dev.name = "nRF24L01";
    g->dev.mode = 0;
    g->dev.max_hz = 8000000u; /* the chip's SPI limit */
    g->dev.ctx = g;
    g->dev.select = nrf_select;
    g->dev.byte = nrf_byte;
    rspim_plug(bus, code, &g->dev);
}

void rspim_nrf_pin(rspim_nrf *g, unsigned port, unsigned pin, int level)
{
    if (port == 1 && pin == 2)
        nrfm_ce(g->chip, level);
}

void rspim_nrf_irq_sync(rspim_nrf *g)
{
    rspim_drive(g->bus, 2, 5, nrfm_irq_asserted(g->chip) ? 0 : 1);
}
