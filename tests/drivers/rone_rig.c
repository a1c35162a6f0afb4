/* rone_rig.c - the r-one's SPI bus, its models, its drivers and a
 * simulated CPU (rone_rig.h). */
#include "rone_rig.h"

#include <stdio.h>
#include <string.h>

#define PORT_C 2u

static uint32_t rig_lock(void *ctx)
{
    rig *r = (rig *)ctx;
    const uint32_t old = r->basepri;
    r->locks++;
    if (!r->broken_lock)
        r->basepri = 1;
    return old;
}

static void rig_unlock(void *ctx, uint32_t state)
{
    rig *r = (rig *)ctx;
    r->basepri = state;
    rig_interrupts(r);
}

static void rig_quiet(void *ctx, int on)
{
    rig *r = (rig *)ctx;
    r->gpioc_off = on;
    if (on) {
        r->quiet_on++;
        r->quiet_depth++;
    } else {
        r->quiet_depth--;
        rig_interrupts(r);
    }
}

static void on_byte(void *ctx, int code)
{
    rig *r = (rig *)ctx;
    if (r->on_byte)
        r->on_byte(r, code);
    rig_interrupts(r);
}

static void on_pin(void *ctx, unsigned port, unsigned pin, int level)
{
    rig *r = (rig *)ctx;
    rspim_nrf_pin(&r->nrfg, port, pin, level);
}

void rig_init(rig *r, nrfm_variant chip)
{
    memset(r, 0, sizeof *r);
    rspim_init(&r->m);
    rspim_attach(&r->m);
    r->m.on_byte = on_byte;
    r->m.on_pin = on_pin;
    r->m.hook_ctx = r;
    nrfm_air_init(&r->air);
    nrfm_init_variant(&r->chip, &r->air, "rig radio", chip);
    rspim_nrf_init(&r->nrfg, &r->m, &r->chip, TP_RONE_SPI_RADIO);
    msp430m_init(&r->msp, &r->m);
    (void)tp_rxq_init(&r->q, r->qbuf, RIG_RXQ_SLOTS, TP_NRF_MSG_MAX);
}

int rig_start(rig *r, int msp)
{
    tp_nrf_bus nb;
    tp_nrf_cfg cfg;
    r->hooks.ctx = r;
    r->hooks.lock = rig_lock;
    r->hooks.unlock = rig_unlock;
    r->hooks.quiet = rig_quiet;
    if (tp_rone_spi_init(&r->bus, RSPIM_SYSCLK, &r->hooks) != 0 || tp_rone_nrf_init(&r->radio_bus, &r->bus, &nb) != 0)
        return -100;
    tp_nrf_cfg_rone(&cfg);
    if (msp) {
        if (tp_rone_msp430_init(&r->msp_drv, &r->bus) != 0)
            return -101;
        r->msp_up = 1;
    }
    return tp_nrf_init(&r->nrf, &nb, &cfg, &r->q);
}

/* The board's radio handler: the edge cleared first, then the chip. */
static void radio_isr(rig *r)
{
    if (r->m.sel == (int)TP_RONE_SPI_MSP430)
        r->taken_while_quiet++;
    tp_rone_nrf_irq_clear();
    tp_nrf_irq(&r->nrf);
}

void rig_interrupts(rig *r)
{
    for (;;) {
        /* the chip's IRQ pin drives PC5 whatever the CPU masks */
        rspim_nrf_irq_sync(&r->nrfg);
        if (r->fast && r->fast_pending && !r->in_fast) {
            r->fast_pending = 0;
            r->in_fast = 1;
            r->fast(r);
            r->in_fast = 0;
            r->fast_runs++;
            continue;
        }
        if (r->in_isr || r->in_fast)
            return; /* one board-level handler at a time */
        if (r->basepri) {
            if (rspim_irq(&r->m, PORT_C) || r->systick_pending)
                r->deferred++;
            return;
        }
        if (rspim_irq(&r->m, PORT_C) && !r->gpioc_off) {
            r->in_isr = 1;
            radio_isr(r);
            r->in_isr = 0;
            r->radio_isrs++;
            continue;
        }
        if (r->systick_pending) {
            r->systick_pending = 0;
            r->in_isr = 1;
            if (r->msp_up)
                tp_rone_msp430_tick(&r->msp_drv);
            r->in_isr = 0;
            r->systicks++;
            continue;
        }
        return;
    }
}

void rig_run(rig *r, uint32_t us)
{
    while (us--) {
        nrfm_air_run(&r->air, 1);
        rspim_wait_us(&r->m, 1);
        if (++r->us % 1000u == 0)
            r->systick_pending = 1;
        rig_interrupts(r);
    }
}

void rig_poll_radio(rig *r)
{
    const uint32_t s = tp_rone_spi_lock(&r->bus);
    tp_nrf_irq(&r->nrf);
    tp_rone_spi_unlock(&r->bus, s);
}

int rig_send(rig *r, const uint8_t *msg, uint8_t len)
{
    return tp_nrf_send(&r->nrf, msg, len);
}

int rig_clean(const rig *r)
{
    int ok = 1;
    if (rspim_misuse_total(&r->m)) {
        fprintf(stderr, "  bus misuse: %s\n", r->m.first_misuse);
        ok = 0;
    }
    if (r->chip.misuse) {
        fprintf(stderr, "  radio misuse: %s\n", r->chip.first_misuse);
        ok = 0;
    }
    if (r->msp.misuse) {
        fprintf(stderr, "  MSP430 misuse: %u too fast, %u reprogram\n", (unsigned)r->msp.too_fast,
                (unsigned)r->msp.reprogram);
        ok = 0;
    }
    if (r->nrfg.mismatch || r->nrfg.too_long) {
        fprintf(stderr, "  radio bytes differ from its transactions\n");
        ok = 0;
    }
    if (r->m.sel != -1 || r->basepri || r->gpioc_off || r->bus.busy || r->quiet_depth) {
        fprintf(stderr, "  left: selected %d, basepri %u, quiet %d, busy %u\n", r->m.sel,
                (unsigned)r->basepri, r->gpioc_off, (unsigned)r->bus.busy);
        ok = 0;
    }
    return ok;
}
