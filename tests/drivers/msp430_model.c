/* msp430_model.c - the r-one's bottom board on the SPI bus (see the header). */
#include "msp430_model.h"

#include <string.h>

static const uint8_t CODE[3] = {'B', 'O', 'T'};

static uint8_t sum3_24(const uint8_t *f)
{
    uint8_t s = 0;
    unsigned i;
    for (i = 3; i < MSP430M_FRAME - 1; i++)
        s = (uint8_t)(s + f[i]);
    return s;
}

void msp430m_frame(const msp430m *m, uint8_t f[MSP430M_FRAME])
{
    unsigned i;
    memset(f, 0, MSP430M_FRAME);
    memcpy(f, CODE, 3);
    f[3] = m->bump;
    for (i = 0; i < 3; i++) {
        f[4 + 2 * i] = (uint8_t)((uint16_t)m->accel[i] >> 8);
        f[5 + 2 * i] = (uint8_t)m->accel[i];
        f[10 + 2 * i] = (uint8_t)((uint16_t)m->gyro[i] >> 8);
        f[11 + 2 * i] = (uint8_t)m->gyro[i];
    }
    f[16] = m->vbat;
    f[17] = m->usb;
    f[18] = m->power_button;
    f[19] = m->version;
    f[25] = sum3_24(f);
}

/* As after power-on: out of step, nothing to send. */
static void restart(msp430m *m)
{
    m->sync = 0;
    m->idx = 0;
    m->txbuf = 0;
    m->n_inject = 0;
    memset(m->win, 0, sizeof m->win);
    memset(m->out, 0, sizeof m->out);
}

/* A whole command frame has come with code and sum right. */
static void command(msp430m *m)
{
    const uint8_t *f = m->win;
    m->frames_ok++;
    memcpy(m->last_cmd_frame, f, MSP430M_FRAME);
    switch (f[3]) {
    case 0x01:
        m->shutdowns++;
        m->powered = 0;
        return;
    case 0x0A:
        m->resets++;
        m->power_cycles++;
        restart(m);
        return;
    case 0xA1:
        m->reprogram++;
        m->misuse++;
        return;
    default:
        m->normal++;
        m->sysled = f[4];
        m->buttons = f[5];
        memcpy(m->leds, f + 7, sizeof m->leds);
        break;
    }
    msp430m_frame(m, m->out);
}

/* Its receive interrupt: the byte in, the next byte out loaded, the sync. */
static void rx_isr(msp430m *m, uint8_t in)
{
    memmove(m->win, m->win + 1, MSP430M_FRAME - 1);
    m->win[MSP430M_FRAME - 1] = in;
    m->txbuf = m->sync ? m->out[m->idx] : 0;
    if (!m->sync) {
        if (memcmp(m->win, CODE, 3) == 0) {
            m->sync = 1;
            m->idx = 0;
        }
        return;
    }
    if (m->idx < MSP430M_FRAME - 1) {
        m->idx++;
        return;
    }
    m->idx = 0;
    if (memcmp(m->win, CODE, 3) != 0) {
        m->lost_code++;
        m->sync = 0;
    } else if (sum3_24(m->win) != m->win[MSP430M_FRAME - 1]) {
        m->bad_sum++;
        m->sync = 0;
    } else {
        command(m);
    }
}

static uint8_t msp_byte(void *ctx, uint8_t mosi)
{
    msp430m *m = (msp430m *)ctx;
    uint8_t miso;
    if (!m->powered)
        return 0xFF;
    if (m->had_byte && m->bus->now_ns - m->last_ns < (uint64_t)m->min_gap_us * 1000u) {
        m->too_fast++;
        m->misuse++;
    }
    m->had_byte = 1;
    m->last_ns = m->bus->now_ns;
    m->bytes++;
    /* MISO: what the USCI holds, behind any garbage injected before it */
    m->inject[m->n_inject++] = m->txbuf;
    miso = m->inject[0];
    memmove(m->inject, m->inject + 1, --m->n_inject);
    if (m->corrupt_at && --m->corrupt_at == 0)
        miso ^= m->corrupt_xor;
    rx_isr(m, mosi);
    return miso;
}

void msp430m_init(msp430m *m, rspim *bus)
{
    memset(m, 0, sizeof *m);
    m->bus = bus;
    m->powered = 1;
    m->min_gap_us = 300u;
    m->version = (2u << 6) | 26u; /* V12 hardware, software 26 */
    m->vbat = 200u;               /* 7.00 V */
    m->dev.name = "MSP430";
    m->dev.mode = 1;
    m->dev.max_hz = RSPIM_MSP430_MAX_HZ;
    m->dev.ctx = m;
    m->dev.byte = msp_byte;
    restart(m);
    rspim_plug(bus, 1, &m->dev);
}

void msp430m_inject(msp430m *m, const uint8_t *bytes, unsigned n)
{
    /* in front of what waits: its own stream shifts by n bytes for good */
    if (n > sizeof m->inject - 1u - m->n_inject)
        n = (unsigned)(sizeof m->inject - 1u - m->n_inject);
    memmove(m->inject + n, m->inject, m->n_inject);
    memcpy(m->inject, bytes, n);
    m->n_inject += n;
}

void msp430m_corrupt(msp430m *m, unsigned nth, uint8_t xor_mask)
{
    m->corrupt_at = nth + 1u;
    m->corrupt_xor = xor_mask;
}
