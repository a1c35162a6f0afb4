/* rone_msp430.c - the r-one's bottom board over SPI (rone_msp430.h). */
#include "rone_msp430.h"

#include <string.h>

static const uint8_t MSP430_CODE[3] = {'B', 'O', 'T'};

uint8_t tp_rone_msp430_sum(const uint8_t frame[TP_MSP430_FRAME])
{
    uint8_t s = 0;
    unsigned i;
    for (i = 3; i < TP_MSP430_SUM; i++)
        s = (uint8_t)(s + frame[i]);
    return s;
}

int tp_rone_msp430_frame_ok(const uint8_t frame[TP_MSP430_FRAME])
{
    return memcmp(frame, MSP430_CODE, 3) == 0 && tp_rone_msp430_sum(frame) == frame[TP_MSP430_SUM];
}

/* Byte k of a command frame carrying cmd (sum: of bytes 3..k-1, for
 * byte 25). */
static uint8_t msp430_cmd_byte(const tp_rone_msp430 *m, unsigned k, uint8_t cmd, uint8_t sum)
{
    if (k < 3)
        return MSP430_CODE[k];
    if (k == TP_MSP430_SUM)
        return sum;
    if (k == TP_MSP430_C_CMD)
        return cmd;
    if (cmd != TP_MSP430_CMD_NORMAL)
        return 0; /* shutdown and reset carry nothing else */
    if (k == TP_MSP430_C_SYSLED)
        return m->sysled;
    if (k == TP_MSP430_C_BUTTONS)
        return m->buttons;
    if (k >= TP_MSP430_C_LEDS && k < TP_MSP430_C_LEDS + TP_MSP430_LEDS)
        return m->leds[k - TP_MSP430_C_LEDS];
    return 0;
}

void tp_rone_msp430_command_frame(const tp_rone_msp430 *m, uint8_t frame[TP_MSP430_FRAME])
{
    const uint8_t cmd = m->request;
    uint8_t sum = 0;
    unsigned k;
    for (k = 0; k < TP_MSP430_FRAME; k++) {
        frame[k] = msp430_cmd_byte(m, k, cmd, sum);
        if (k >= 3)
            sum = (uint8_t)(sum + frame[k]);
    }
}

static int16_t be16(const uint8_t *p)
{
    return (int16_t)(uint16_t)(((uint16_t)p[0] << 8) | p[1]);
}

/* the battery byte: (centivolts - 300) / 2 */
static uint16_t msp430_cv(uint8_t b)
{
    return (uint16_t)(b * 2u + 300u);
}

void tp_rone_msp430_decode(const uint8_t payload[TP_MSP430_KEEP], tp_rone_msp430_sensors *s)
{
    unsigned i;
    /* payload[0] is frame byte 3 */
#define AT(off) payload[(off)-TP_MSP430_S_BUMP]
    s->bump = AT(TP_MSP430_S_BUMP);
    for (i = 0; i < 3; i++) {
        s->accel[i] = be16(&AT(TP_MSP430_S_ACCEL + 2u * i));
        s->gyro[i] = be16(&AT(TP_MSP430_S_GYRO + 2u * i));
    }
    s->battery_cv = msp430_cv(AT(TP_MSP430_S_BATTERY));
    s->usb = AT(TP_MSP430_S_USB);
    s->power_button = AT(TP_MSP430_S_POWER_BUTTON);
    s->version = AT(TP_MSP430_S_VERSION);
#undef AT
}

void tp_rone_msp430_rx(tp_rone_msp430 *m, uint8_t byte)
{
    uint8_t f[TP_MSP430_FRAME];
    unsigned i;

    m->win[m->head] = byte;
    m->head = (uint8_t)((m->head + 1u) % TP_MSP430_FRAME); /* now the oldest */
    m->phase = (uint8_t)((m->phase + 1u) % TP_MSP430_FRAME);
    if (m->win[m->head] != MSP430_CODE[0])
        return;
    /* in order, oldest first, only when it may be a frame (once a frame) */
    for (i = 0; i < TP_MSP430_FRAME; i++)
        f[i] = m->win[(m->head + i) % TP_MSP430_FRAME];
    if (memcmp(f, MSP430_CODE, 3) != 0)
        return;
    if (!tp_rone_msp430_frame_ok(f)) {
        m->bad_sum++;
        return;
    }
    memcpy(m->last, f + TP_MSP430_S_BUMP, TP_MSP430_KEEP);
    if (m->synced && m->phase != 0)
        m->resyncs++;
    m->synced = 1;
    m->phase = 0;
    if (m->last[TP_MSP430_S_VERSION - TP_MSP430_S_BUMP] != 0)
        m->valid = 1;
    m->good++;
}

uint8_t tp_rone_buttons_read(void)
{
    const uint32_t v = TP_RONE_REG_RD(TP_RONE_GPIO_F + TP_RONE_GPIO_DATA(TP_RONE_BUTTON_PINS));
    return (uint8_t)((~v & TP_RONE_BUTTON_PINS) >> 1);
}

int tp_rone_msp430_init(tp_rone_msp430 *m, tp_rone_spi *bus)
{
    const uint32_t f = TP_RONE_GPIO_F, pins = TP_RONE_BUTTON_PINS;
    volatile uint32_t settle;

    if (!m)
        return -1;
    memset(m, 0, sizeof *m);
    if (!bus || tp_rone_spi_dev_init(bus, &m->dev, TP_RONE_SPI_MSP430, TP_MSP430_MODE, TP_MSP430_HZ,
                                     TP_RONE_SPI_QUIET) != 0)
        return -1;
    /* the buttons: plain inputs, as the r-one's firmware has them */
    TP_RONE_REG_WR(TP_RONE_SYSCTL_RCGC2,
                   TP_RONE_REG_RD(TP_RONE_SYSCTL_RCGC2) | TP_RONE_RCGC2_GPIO(5));
    settle = TP_RONE_REG_RD(TP_RONE_SYSCTL_RCGC2);
    (void)settle;
    TP_RONE_REG_WR(f + TP_RONE_GPIO_AFSEL, TP_RONE_REG_RD(f + TP_RONE_GPIO_AFSEL) & ~pins);
    TP_RONE_REG_WR(f + TP_RONE_GPIO_DIR, TP_RONE_REG_RD(f + TP_RONE_GPIO_DIR) & ~pins);
    TP_RONE_REG_WR(f + TP_RONE_GPIO_DEN, TP_RONE_REG_RD(f + TP_RONE_GPIO_DEN) | pins);
    m->bus = bus;
    return 0;
}

void tp_rone_msp430_tick(tp_rone_msp430 *m)
{
    uint8_t out, in = 0xFF;
    unsigned k;

    if (!m || !m->bus)
        return;
    k = m->tx_pos;
    if (k == 0) {
        m->frame_cmd = m->request;
        m->tx_sum = 0;
        m->buttons = tp_rone_buttons_read();
    }
    out = msp430_cmd_byte(m, k, m->frame_cmd, m->tx_sum);
    if (tp_rone_spi_xfer(m->bus, &m->dev, &out, &in, 1) == -1) {
        m->bus_refused++; /* nothing was clocked: this byte again next time */
        return;
    }
    if (k >= 3)
        m->tx_sum = (uint8_t)(m->tx_sum + out);
    m->tx_pos = (uint8_t)((k + 1u) % TP_MSP430_FRAME);
    tp_rone_msp430_rx(m, in);
}

void tp_rone_msp430_set_leds(tp_rone_msp430 *m, const uint8_t leds[TP_MSP430_LEDS])
{
    unsigned i;
    for (i = 0; i < TP_MSP430_LEDS; i++)
        m->leds[i] = leds[i];
}

void tp_rone_msp430_set_system_led(tp_rone_msp430 *m, uint8_t brightness)
{
    m->sysled = brightness;
}

void tp_rone_msp430_power_cycle(tp_rone_msp430 *m)
{
    m->request = TP_MSP430_CMD_RESET;
}

void tp_rone_msp430_read(const tp_rone_msp430 *m, tp_rone_msp430_sensors *s)
{
    if (!m->synced) {
        memset(s, 0, sizeof *s);
        return;
    }
    tp_rone_msp430_decode(m->last, s);
}

uint8_t tp_rone_msp430_bump(const tp_rone_msp430 *m)
{
    return m->last[TP_MSP430_S_BUMP - TP_MSP430_S_BUMP];
}

uint16_t tp_rone_msp430_battery_cv(const tp_rone_msp430 *m)
{
    return m->synced ? msp430_cv(m->last[TP_MSP430_S_BATTERY - TP_MSP430_S_BUMP]) : 0u;
}

uint8_t tp_rone_msp430_version(const tp_rone_msp430 *m)
{
    return m->last[TP_MSP430_S_VERSION - TP_MSP430_S_BUMP];
}

uint8_t tp_rone_msp430_buttons(const tp_rone_msp430 *m)
{
    return m->buttons;
}
