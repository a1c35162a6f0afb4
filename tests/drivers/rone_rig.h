/*
 * rone_rig.h - the r-one's SPI bus with everything on it, for the driver
 * tests: the register model (rone_spi_model.h) with the nRF24L01 model at
 * code 2 (on a simulated air with other radios) and the MSP430 model at
 * code 1, the drivers as the board wires them (tp_rone_spi with lock and
 * quiet hooks, tp_rone_nrf, tp_nrf, tp_rone_msp430), and a simulated CPU:
 *
 *   - one priority for every board-level interrupt (the radio's GPIO port C
 *     interrupt, SysTick): a handler never interrupts another;
 *   - the lock hooks are BASEPRI at that priority: lock returns what unlock
 *     restores; while it is held interrupts stay pending;
 *   - the quiet hook masks GPIO port C's line in the NVIC (pending stays);
 *   - an interrupt is taken at any register access at which it is pending
 *     and not masked (the model's on_byte hook: after each byte on the
 *     bus), at unlock and at quiet off, and between steps of time;
 *   - GPIO port C's line is PC5's interrupt (the model's edge detection on
 *     the level the chip's IRQ pin drives); SysTick pends every 1000 us
 *     of rig time, or when a test pends it.
 * The radio's handler is the board's: clear the edge, tp_nrf_irq.  The
 * SysTick handler is tp_rone_msp430_tick.
 */
#ifndef TRIPATROL_RONE_RIG_H
#define TRIPATROL_RONE_RIG_H

#include "msp430_model.h"
#include "nrf24l01.h"
#include "rone_msp430.h"
#include "rone_spi.h"
#include "rone_spi_model.h"
#include "tripatrol/rxq.h"

#define RIG_RXQ_SLOTS 32

typedef struct rig {
    rspim m;
    nrfm_air air;
    nrfm chip;
    rspim_nrf nrfg;
    msp430m msp;
    tp_rone_spi_hooks hooks;  /* the board's (a test may take one away) */
    tp_rone_spi bus;
    tp_rone_nrf radio_bus;
    tp_nrf nrf;
    tp_rone_msp430 msp_drv;
    int msp_up;               /* the MSP430 driver is in SysTick */
    tp_rxq q;
    uint8_t qbuf[TP_RXQ_BYTES(RIG_RXQ_SLOTS, TP_NRF_MSG_MAX)];
    /* the CPU */
    uint32_t basepri;         /* 1: the board level masked */
    int broken_lock;          /* test: lock masks nothing */
    int gpioc_off;            /* quiet: GPIO C's line masked in the NVIC */
    int in_isr;               /* a board-level handler runs */
    int systick_pending;
    uint32_t us;              /* rig time */
    /* a handler that runs at a higher priority than the board's (test) */
    void (*fast)(struct rig *r);
    int fast_pending, in_fast;
    /* counters */
    unsigned radio_isrs, systicks, deferred, locks, quiet_on, quiet_depth, fast_runs;
    unsigned taken_while_quiet;
    /* test hook: called after each byte on the bus (before interrupts) */
    void (*on_byte)(struct rig *r, int code);
} rig;

/* Models powered up, drivers not yet initialised. */
void rig_init(rig *r, nrfm_variant chip);
/* The bus, the radio (the r-one's settings) and, with msp, the MSP430
 * driver, as the board starts them; returns the radio's init code. */
int rig_start(rig *r, int msp);
/* Let us microseconds pass (air, bus, SysTick, interrupts). */
void rig_run(rig *r, uint32_t us);
/* Take what is pending and not masked. */
void rig_interrupts(rig *r);
/* The board's per-round poll: the radio handler's work under the lock. */
void rig_poll_radio(rig *r);
/* Send from the main loop (tp_nrf_send). */
int rig_send(rig *r, const uint8_t *msg, uint8_t len);
/* Every model and driver clean: no misuse, nothing selected, no lock held. */
int rig_clean(const rig *r);

#endif /* TRIPATROL_RONE_RIG_H */
