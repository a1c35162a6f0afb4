/* rone_spi.c - SSI0 and the device decoder of the r-one (rone_spi.h). */
#include "rone_spi.h"

#define RD(a) TP_RONE_REG_RD(a)
#define WR(a, v) TP_RONE_REG_WR((a), (v))
#define SSI(off) (TP_RONE_SSI0 + (off))

static void gpio_out(uint32_t port, uint32_t pins, uint32_t level)
{
    WR(port + TP_RONE_GPIO_DATA(pins), level);
}

/* Pins as GPIO outputs; their level is written first, so they come up
 * driving it. */
static void gpio_make_out(uint32_t port, uint32_t pins, uint32_t level)
{
    gpio_out(port, pins, level);
    WR(port + TP_RONE_GPIO_AFSEL, RD(port + TP_RONE_GPIO_AFSEL) & ~pins);
    WR(port + TP_RONE_GPIO_DIR, RD(port + TP_RONE_GPIO_DIR) | pins);
    WR(port + TP_RONE_GPIO_DEN, RD(port + TP_RONE_GPIO_DEN) | pins);
}

static void clocks_on(uint32_t rcgc1, uint32_t rcgc2)
{
    volatile uint32_t settle;
    if (rcgc1)
        WR(TP_RONE_SYSCTL_RCGC1, RD(TP_RONE_SYSCTL_RCGC1) | rcgc1);
    WR(TP_RONE_SYSCTL_RCGC2, RD(TP_RONE_SYSCTL_RCGC2) | rcgc2);
    settle = RD(TP_RONE_SYSCTL_RCGC2); /* a few clocks before the ports answer */
    (void)settle;
}

/* Nothing selected: the enable off first, then the code back to 0. */
static void decoder_off(void)
{
    gpio_out(TP_RONE_GPIO_G, TP_RONE_SPI_ENABLE_PIN, 0);
    gpio_out(TP_RONE_GPIO_A, TP_RONE_SPI_CODE_PINS, 0);
}

int tp_rone_spi_init(tp_rone_spi *bus, uint32_t sysclk_hz, const tp_rone_spi_hooks *hooks)
{
    if (!bus || sysclk_hz == 0)
        return -1;
    bus->hooks = hooks;
    bus->sysclk_hz = sysclk_hz;
    bus->cur_cr0 = 0;
    bus->cur_cpsr = 0;
    bus->busy = 0;
    bus->timeouts = bus->collisions = bus->reconfigs = 0;

    clocks_on(TP_RONE_RCGC1_SSI0, TP_RONE_RCGC2_GPIO(0) | TP_RONE_RCGC2_GPIO(6));
    gpio_make_out(TP_RONE_GPIO_G, TP_RONE_SPI_ENABLE_PIN, 0);
    gpio_make_out(TP_RONE_GPIO_A, TP_RONE_SPI_CODE_PINS, 0);
    WR(TP_RONE_GPIO_A + TP_RONE_GPIO_AFSEL,
       RD(TP_RONE_GPIO_A + TP_RONE_GPIO_AFSEL) | TP_RONE_SPI_PINS);
    WR(TP_RONE_GPIO_A + TP_RONE_GPIO_DEN, RD(TP_RONE_GPIO_A + TP_RONE_GPIO_DEN) | TP_RONE_SPI_PINS);
    WR(SSI(TP_RONE_SSI_CR1), 0); /* disabled, master */
    WR(SSI(TP_RONE_SSI_IM), 0);  /* polled */
    return 0;
}

uint32_t tp_rone_spi_divisors(uint32_t sysclk_hz, uint32_t max_hz, uint8_t *cpsr, uint8_t *scr)
{
    uint32_t need, cps, best = 0, best_cps = 0, best_scr1 = 0;

    if (max_hz == 0 || sysclk_hz == 0)
        return 0;
    /* the smallest total divisor that keeps the clock at or below max_hz
     * (an SSI master runs at most at half the system clock) */
    need = sysclk_hz / max_hz + (sysclk_hz % max_hz != 0);
    if (need < 2u)
        need = 2u;
    for (cps = 2; cps <= 254u; cps += 2) {
        const uint32_t scr1 = (need + cps - 1u) / cps;
        uint32_t hz;
        if (scr1 > 256u)
            continue;
        hz = sysclk_hz / (cps * scr1);
        if (hz > best) {
            best = hz;
            best_cps = cps;
            best_scr1 = scr1;
        }
    }
    if (best != 0) {
        if (cpsr)
            *cpsr = (uint8_t)best_cps;
        if (scr)
            *scr = (uint8_t)(best_scr1 - 1u);
    }
    return best;
}

int tp_rone_spi_dev_init(const tp_rone_spi *bus, tp_rone_spi_dev *dev, uint8_t code, uint8_t mode,
                         uint32_t max_hz, uint8_t flags)
{
    uint8_t cpsr = 0, scr = 0;
    uint32_t hz;

    if (!dev)
        return -1;
    dev->xfers = dev->timeouts = 0;
    dev->cpsr = 0;
    if (!bus || code > 7u || mode > 3u)
        return -1;
    hz = tp_rone_spi_divisors(bus->sysclk_hz, max_hz, &cpsr, &scr);
    if (hz == 0)
        return -1;
    dev->cr0 = (uint16_t)(((uint32_t)scr << 8) | ((mode & 1u) ? TP_RONE_SSI_CR0_SPH : 0u) |
                          ((mode & 2u) ? TP_RONE_SSI_CR0_SPO : 0u) | TP_RONE_SSI_CR0_DSS8);
    dev->code = code;
    dev->flags = flags;
    dev->cpsr = cpsr;
    return 0;
}

uint32_t tp_rone_spi_dev_hz(const tp_rone_spi *bus, const tp_rone_spi_dev *dev)
{
    if (!bus || !dev || dev->cpsr == 0)
        return 0;
    return bus->sysclk_hz / ((uint32_t)dev->cpsr * (1u + (dev->cr0 >> 8)));
}

uint32_t tp_rone_spi_lock(tp_rone_spi *bus)
{
    const tp_rone_spi_hooks *h = bus->hooks;
    return (h && h->lock) ? h->lock(h->ctx) : 0u;
}

void tp_rone_spi_unlock(tp_rone_spi *bus, uint32_t state)
{
    const tp_rone_spi_hooks *h = bus->hooks;
    if (h && h->unlock)
        h->unlock(h->ctx, state);
}

static void rone_quiet(const tp_rone_spi *bus, int on)
{
    bus->hooks->quiet(bus->hooks->ctx, on);
}

/* Wait, bounded, for the shifter to go idle; 1 when it did. */
static int ssi_idle(void)
{
    uint32_t spins;
    for (spins = 0; spins < TP_RONE_SPI_SPIN_MAX; spins++)
        if (!(RD(SSI(TP_RONE_SSI_SR)) & TP_RONE_SSI_SR_BSY))
            return 1;
    return 0;
}

/* SSI0 as dev wants it; the data sheet's order: disabled while the
 * control registers change. */
static void ssi_setup(tp_rone_spi *bus, const tp_rone_spi_dev *dev)
{
    if (bus->cur_cpsr == dev->cpsr && bus->cur_cr0 == dev->cr0)
        return;
    WR(SSI(TP_RONE_SSI_CR1), 0);
    WR(SSI(TP_RONE_SSI_CPSR), dev->cpsr);
    WR(SSI(TP_RONE_SSI_CR0), dev->cr0);
    WR(SSI(TP_RONE_SSI_CR1), TP_RONE_SSI_CR1_SSE);
    bus->cur_cpsr = dev->cpsr;
    bus->cur_cr0 = dev->cr0;
    bus->reconfigs++;
}

/* The bytes themselves: keep the TX FIFO fed, never more than its depth
 * ahead of the reads (so the RX FIFO cannot overflow).  Returns the bytes
 * read; fewer than n when a wait ran out. */
static size_t ssi_move(const uint8_t *tx, uint8_t *rx, size_t n)
{
    size_t out = 0, in = 0;
    uint32_t spins = 0;

    while (in < n) {
        const uint32_t sr = RD(SSI(TP_RONE_SSI_SR));
        int moved = 0;
        if (out < n && out - in < TP_RONE_SSI_FIFO && (sr & TP_RONE_SSI_SR_TNF)) {
            WR(SSI(TP_RONE_SSI_DR), tx[out++]);
            moved = 1;
        }
        if (sr & TP_RONE_SSI_SR_RNE) {
            const uint8_t b = (uint8_t)RD(SSI(TP_RONE_SSI_DR));
            if (rx)
                rx[in] = b;
            in++;
            moved = 1;
        }
        if (moved)
            spins = 0;
        else if (++spins > TP_RONE_SPI_SPIN_MAX)
            break;
    }
    return in;
}

int tp_rone_spi_xfer(tp_rone_spi *bus, tp_rone_spi_dev *dev, const uint8_t *tx, uint8_t *rx,
                     size_t n)
{
    uint32_t state;
    size_t got = 0, k;
    int rc = 0, quiet;

    if (!bus || !dev || dev->cpsr == 0 || (!tx && n)) {
        for (k = 0; rx && k < n; k++)
            rx[k] = 0xFFu;
        return -1;
    }
    state = tp_rone_spi_lock(bus);
    if (bus->busy) {
        bus->collisions++;
        tp_rone_spi_unlock(bus, state);
        for (k = 0; rx && k < n; k++)
            rx[k] = 0xFFu;
        return -1;
    }
    bus->busy = 1;
    quiet = (dev->flags & TP_RONE_SPI_QUIET) && bus->hooks && bus->hooks->quiet;
    if (quiet)
        rone_quiet(bus, 1);

    /* a transfer cut short earlier may have left bytes in the FIFOs */
    if (!ssi_idle()) {
        rc = -2;
    } else {
        for (k = 0; k < TP_RONE_SSI_FIFO && (RD(SSI(TP_RONE_SSI_SR)) & TP_RONE_SSI_SR_RNE); k++)
            (void)RD(SSI(TP_RONE_SSI_DR));
        ssi_setup(bus, dev);
        gpio_out(TP_RONE_GPIO_A, TP_RONE_SPI_CODE_PINS, TP_RONE_SPI_CODE_BITS(dev->code));
        gpio_out(TP_RONE_GPIO_G, TP_RONE_SPI_ENABLE_PIN, TP_RONE_SPI_ENABLE_PIN);
        got = ssi_move(tx, rx, n);
        /* the last byte leaves the shifter before the select goes */
        if (got < n || !ssi_idle())
            rc = -2;
        decoder_off();
    }
    if (rc != 0) {
        for (k = got; rx && k < n; k++)
            rx[k] = 0xFFu;
        dev->timeouts++;
        bus->timeouts++;
        bus->cur_cpsr = 0; /* set SSI0 up afresh next time */
    }
    dev->xfers++;
    /* free before the quiet ends: an interrupt it lets in may use the bus */
    bus->busy = 0;
    if (quiet)
        rone_quiet(bus, 0);
    tp_rone_spi_unlock(bus, state);
    return rc;
}

/* ---- the radio's tp_nrf_bus ------------------------------------------------- */

int tp_rone_nrf_init(tp_rone_nrf *a, tp_rone_spi *bus, tp_nrf_bus *out)
{
    const uint32_t c = TP_RONE_GPIO_C, irq = TP_RONE_NRF_IRQ_PIN;

    if (!a || !bus || !out)
        return -1;
    a->bus = bus;
    a->lock_state = 0;
    a->lock_depth = 0;
    if (tp_rone_spi_dev_init(bus, &a->dev, TP_RONE_SPI_RADIO, 0, TP_RONE_NRF_HZ, 0) != 0)
        return -1;
    clocks_on(0, TP_RONE_RCGC2_GPIO(1) | TP_RONE_RCGC2_GPIO(2));
    gpio_make_out(TP_RONE_GPIO_B, TP_RONE_NRF_CE_PIN, 0);
    /* IRQ: input, weak pull-up, edge-sensitive, one edge, falling */
    WR(c + TP_RONE_GPIO_IM, RD(c + TP_RONE_GPIO_IM) & ~irq);
    WR(c + TP_RONE_GPIO_AFSEL, RD(c + TP_RONE_GPIO_AFSEL) & ~irq);
    WR(c + TP_RONE_GPIO_DIR, RD(c + TP_RONE_GPIO_DIR) & ~irq);
    WR(c + TP_RONE_GPIO_PUR, RD(c + TP_RONE_GPIO_PUR) | irq);
    WR(c + TP_RONE_GPIO_DEN, RD(c + TP_RONE_GPIO_DEN) | irq);
    WR(c + TP_RONE_GPIO_IS, RD(c + TP_RONE_GPIO_IS) & ~irq);
    WR(c + TP_RONE_GPIO_IBE, RD(c + TP_RONE_GPIO_IBE) & ~irq);
    WR(c + TP_RONE_GPIO_IEV, RD(c + TP_RONE_GPIO_IEV) & ~irq);
    WR(c + TP_RONE_GPIO_ICR, irq);
    WR(c + TP_RONE_GPIO_IM, RD(c + TP_RONE_GPIO_IM) | irq);

    out->ctx = a;
    out->xfer = tp_rone_nrf_xfer;
    out->ce = tp_rone_nrf_ce;
    out->lock = tp_rone_nrf_lock;
    return 0;
}

void tp_rone_nrf_xfer(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n)
{
    tp_rone_nrf *a = (tp_rone_nrf *)ctx;
    (void)tp_rone_spi_xfer(a->bus, &a->dev, tx, rx, n);
}

void tp_rone_nrf_ce(void *ctx, int high)
{
    (void)ctx;
    gpio_out(TP_RONE_GPIO_B, TP_RONE_NRF_CE_PIN, high ? TP_RONE_NRF_CE_PIN : 0u);
}

void tp_rone_nrf_lock(void *ctx, int on)
{
    tp_rone_nrf *a = (tp_rone_nrf *)ctx;
    if (on) {
        if (a->lock_depth++ == 0)
            a->lock_state = tp_rone_spi_lock(a->bus);
    } else if (a->lock_depth != 0 && --a->lock_depth == 0) {
        tp_rone_spi_unlock(a->bus, a->lock_state);
    }
}

void tp_rone_nrf_irq_clear(void)
{
    WR(TP_RONE_GPIO_C + TP_RONE_GPIO_ICR, TP_RONE_NRF_IRQ_PIN);
}

int tp_rone_nrf_irq_low(void)
{
    return (RD(TP_RONE_GPIO_C + TP_RONE_GPIO_DATA(TP_RONE_NRF_IRQ_PIN)) & TP_RONE_NRF_IRQ_PIN) == 0;
}
