/*
 * rone_spi_model.h - a register-level model of the r-one's SPI bus, to test
 * firmware/drivers/rone_spi and the drivers on it (host only): SSI0 of the
 * LM3S8962, GPIO ports A, B, C, F and G, the run-mode clock gates, and the
 * 3-to-8 decoder (code on PA3/PA6/PA7, enable PG0) that routes each byte
 * to the device model attached at the selected code.
 *
 * Written from the LM3S8962 data sheet and the r-one's wiring:
 *   - RCGC1 (SSI0, bit 4) and RCGC2 (GPIO ports, bits 0..6): a register of
 *     a peripheral whose clock is off is a bus fault on the chip (flagged;
 *     the access is ignored, reads 0);
 *   - GPIO: DATA through the address mask (bits 9:2 of the offset select
 *     the pins a read or write touches), DIR, AFSEL, DEN, PUR, and the
 *     interrupt sense IS/IBE/IEV/IM/RIS/MIS/ICR for inputs (edges on
 *     changes of the level a pin sees, levels held while they last; ICR
 *     clears what is latched, a level comes back at once).  A pin's level
 *     outside is DATA when it is a GPIO output (DIR, DEN, !AFSEL), else
 *     what drives it from outside (rspim_drive), else 1 with PUR, else 0.
 *     AFSEL is assumed set at reset on PA0-5, PB2-3 and PC0-3 (the data
 *     sheet's pins with a non-zero reset state) and DEN on PC0-3, so a
 *     driver that relies on the reset state of those pins is caught;
 *   - SSI0: CR0 (SCR, SPH, SPO, FRF, DSS), CR1 (SSE, MS, ...), CPSR, DR
 *     with 8-deep TX and RX FIFOs, SR (TFE, TNF, RNE, RFF, BSY), IM, RIS,
 *     MIS, ICR.  Time moves with the register accesses (RSPIM_NS_PER_ACCESS
 *     each) and rspim_wait_us; a byte takes 8 SPI clocks of
 *     sysclk / (CPSR * (1 + SCR)) and, at its end, is exchanged with the
 *     device selected at that moment (MOSI to it, its MISO into the RX
 *     FIFO).  With `stall` set the shifter never finishes (for the
 *     drivers' bounded waits);
 *   - the decoder: the device at code c is selected while PG0 is a driven
 *     output at 1 and PA3/PA6/PA7 read c (bit 0, 1, 2); only one can be.
 *
 * Misuse (counted by kind in misuse[], the first message kept), which a
 * test asserts never happens:
 *   RSPIM_MIS_CLOCK_GATED   a register of an ungated peripheral
 *   RSPIM_MIS_SSI_CONFIG    CR0 or CPSR written (or CR1's MS changed) with
 *                           SSE set (the data sheet: change them only with
 *                           the SSI disabled)
 *   RSPIM_MIS_SSI_SETUP     a byte shifted with SSI0 not an 8-bit Freescale
 *                           SPI master, or CPSR odd or below 2
 *   RSPIM_MIS_PINS          a byte shifted with PA2/PA4/PA5 not on SSI0
 *                           (AFSEL, DEN) or a decoder pin not a driven output
 *   RSPIM_MIS_NO_DEVICE     a byte shifted with the decoder disabled or no
 *                           device at the code
 *   RSPIM_MIS_MODE          a byte in another SPI mode than the device's
 *   RSPIM_MIS_FAST          a byte faster than the device's max_hz
 *   RSPIM_MIS_CODE_ON       the code changed while the decoder was enabled
 *                           (the old and any code between selected)
 *   RSPIM_MIS_SELECT_BUSY   the selection changed while a byte was queued
 *                           or shifting (the byte reaches the wrong device
 *                           or is cut)
 *   RSPIM_MIS_OVERRUN       a byte arrived with the RX FIFO full (lost)
 *   RSPIM_MIS_TX_FULL       DR written with the TX FIFO full (lost)
 *   RSPIM_MIS_RX_EMPTY      DR read with the RX FIFO empty
 *   RSPIM_MIS_OFFSET        an address this model does not have
 *
 * Not modelled: the SSI's interrupts and DMA, TI and MICROWIRE frames,
 * slave mode, loopback, pad drive strength, open drain, GPIOLOCK (PB7 and
 * PC0-3 are the JTAG pins; nothing here uses them), the real access time
 * of the bus (one access is taken as 8 cycles of a 50 MHz clock).
 */
#ifndef TRIPATROL_RONE_SPI_MODEL_H
#define TRIPATROL_RONE_SPI_MODEL_H

#include <stddef.h>
#include <stdint.h>

#include "nrf24l01_model.h"

#define RSPIM_SYSCLK 50000000u
#define RSPIM_NS_PER_ACCESS 160u /* 8 cycles at 50 MHz */
#define RSPIM_PORTS 7            /* A..G; B, C, F, G and A are modelled */
#define RSPIM_FIFO 8
#define RSPIM_TRACE 64

enum rspim_misuse {
    RSPIM_MIS_CLOCK_GATED = 0,
    RSPIM_MIS_SSI_CONFIG,
    RSPIM_MIS_SSI_SETUP,
    RSPIM_MIS_PINS,
    RSPIM_MIS_NO_DEVICE,
    RSPIM_MIS_MODE,
    RSPIM_MIS_FAST,
    RSPIM_MIS_CODE_ON,
    RSPIM_MIS_SELECT_BUSY,
    RSPIM_MIS_OVERRUN,
    RSPIM_MIS_TX_FULL,
    RSPIM_MIS_RX_EMPTY,
    RSPIM_MIS_OFFSET,
    RSPIM_MIS_COUNT
};

/* A device on the bus: what it needs, and its pins (its select from the
 * decoder, the bytes exchanged while it is selected). */
typedef struct rspim_device {
    const char *name;
    uint8_t mode;    /* SPI mode 0..3 it takes */
    uint32_t max_hz; /* fastest SPI clock it takes */
    void *ctx;
    void (*select)(void *ctx, int on);
    uint8_t (*byte)(void *ctx, uint8_t mosi);
} rspim_device;

typedef struct rspim_port {
    uint8_t data, dir, afsel, den, pur, is, ibe, iev, im, ris;
    uint8_t ext, ext_driven; /* levels driven from outside (rspim_drive) */
    uint8_t seen;            /* the level each pin had at the last look */
} rspim_port;

/* One selection of a device: its code, the SSI settings of its first
 * byte, the bytes it got. */
typedef struct rspim_session {
    uint8_t code;
    uint8_t mode;
    uint32_t hz;
    uint32_t bytes;
} rspim_session;

typedef struct rspim {
    uint32_t rcgc1, rcgc2;
    rspim_port port[RSPIM_PORTS];
    /* SSI0 */
    uint32_t cr0, cr1, cpsr, im, ris;
    uint8_t txf[RSPIM_FIFO], rxf[RSPIM_FIFO];
    unsigned n_tx, n_rx;
    int shifting;            /* a byte is in the shifter */
    uint8_t shift_byte;
    uint64_t shift_end_ns;
    int stall;               /* test: the shifter never finishes */
    uint64_t now_ns;
    /* the decoder */
    rspim_device *dev[8];
    int sel;                 /* the code selected, -1: none */
    rspim_session trace[RSPIM_TRACE];
    unsigned sessions;       /* all selections (trace keeps the last RSPIM_TRACE) */
    uint32_t selects[8], bytes[8];
    /* hooks for the test: after each byte exchanged (an interrupt may
     * arrive there), and when an output pin changes */
    void (*on_byte)(void *ctx, int code);
    void (*on_pin)(void *ctx, unsigned port, unsigned pin, int level);
    void *hook_ctx;
    int in_hook;
    /* bookkeeping */
    unsigned misuse[RSPIM_MIS_COUNT];
    char first_misuse[160];
    unsigned accesses;
    int quiet;               /* no message on stderr */
} rspim;

void rspim_init(rspim *m);
/* The register interface the drivers reach through TP_RONE_REG_RD/WR
 * (TP_RONE_SPI_MODEL_HOOKS): on the model attached last. */
void rspim_attach(rspim *m);
uint32_t rspim_rd(uint32_t addr);
void rspim_wr(uint32_t addr, uint32_t v);

/* A device model at decoder code 0..7. */
void rspim_plug(rspim *m, unsigned code, rspim_device *d);
/* Drive an input pin from outside (port 0 = A .. 6 = G); level -1: let go. */
void rspim_drive(rspim *m, unsigned port, unsigned pin, int level);
/* The level a pin shows outside. */
int rspim_pin(const rspim *m, unsigned port, unsigned pin);
/* A port's interrupt line (MIS != 0). */
int rspim_irq(const rspim *m, unsigned port);
/* Let time pass (bytes in the SSI go on shifting). */
void rspim_wait_us(rspim *m, uint32_t us);
/* The SPI clock and mode SSI0 is set to now. */
uint32_t rspim_ssi_hz(const rspim *m);
unsigned rspim_ssi_mode(const rspim *m);
unsigned rspim_misuse_total(const rspim *m);
/* The i-th selection of all (0 = first), or NULL if no longer kept. */
const rspim_session *rspim_session_at(const rspim *m, unsigned i);

#ifdef TP_RONE_SPI_MODEL_HOOKS
#define TP_RONE_REG_RD(addr) rspim_rd((uint32_t)(addr))
#define TP_RONE_REG_WR(addr, v) rspim_wr((uint32_t)(addr), (uint32_t)(v))
#endif

/* ---- the nRF24L01 model on the bus -----------------------------------------
 * Its CSN is the decoder's output for its code; each byte is answered from
 * nrfm_miso and the whole transaction handed to nrfm_xfer at the deselect
 * (which must answer the same bytes unless the chip changed meanwhile, a
 * packet landing: `mismatch` counts it if not).  CE
 * follows PB2; rspim_nrf_irq_sync puts the chip's IRQ line on PC5. */
typedef struct rspim_nrf {
    rspim_device dev;
    nrfm *chip;
    rspim *bus;
    uint8_t tx[64], rx[64];
    size_t n;
    int selected;
    uint32_t before; /* the chip's state at the select */
    unsigned mismatch, too_long;
} rspim_nrf;

void rspim_nrf_init(rspim_nrf *g, rspim *bus, nrfm *chip, unsigned code);
/* CE from PB2: call from the model's on_pin hook. */
void rspim_nrf_pin(rspim_nrf *g, unsigned port, unsigned pin, int level);
/* PC5 driven from the chip's IRQ line (low while asserted). */
void rspim_nrf_irq_sync(rspim_nrf *g);

#endif /* TRIPATROL_RONE_SPI_MODEL_H */
