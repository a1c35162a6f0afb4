/*
 * rone_spi.h - the r-one's shared SPI bus: SSI0 of the LM3S8962 and the
 * 3-to-8 decoder that selects one device on it.
 *
 * The wiring (the r-one V12; docs/BOARDS.md): SSI0 clock PA2, receive PA4,
 * transmit PA5.  The chip selects come from a decoder whose address lines
 * A, B, C are PA3, PA6, PA7 (code bit 0, 1, 2) and whose enable is PG0
 * (high: the output of the code is active, so that device's select is
 * low; low: nothing selected).  Codes: 1 the MSP430 bottom board, 2 the
 * nRF24L01 radio, 5 the SD card (3, 4 audio, 6, 7 expansion).  Each device
 * wants its own SPI mode and clock, so SSI0 is reprogrammed whenever a
 * transfer goes to a device configured differently from the last one.
 *
 * A device is a tp_rone_spi_dev its user owns (the radio's adapter below,
 * the MSP430 driver), made once by tp_rone_spi_dev_init; a transfer names
 * it.  One transfer: lock, refuse if the bus is already in a transfer
 * (counted), SSI0 set up for the device if needed, the decoder's code
 * then its enable, the bytes with bounded waits, the last byte out of the
 * shifter, the enable off then the code back to 0, unlock.  Nothing is
 * left selected between transfers, whatever happened.
 *
 * Contexts and the lock.  The bus has users in interrupts (the radio's
 * IRQ handler, the MSP430 tick from SysTick) and in the main loop
 * (sending a radio packet).  On the r-one board every board-level
 * interrupt runs at one priority, so interrupt users never cut into each
 * other; a main-loop user is kept whole by the hooks' lock (the board
 * masks that priority with BASEPRI).  tp_rone_spi_xfer takes the lock
 * around each transfer itself, so the hooks must nest (BASEPRI does: lock
 * returns what unlock restores); a user that needs several transfers in a
 * row kept together takes tp_rone_spi_lock around them (the nRF driver
 * does through its bus's lock).  The `busy` check is the last line: a
 * transfer started while another is under way (only possible when a
 * caller breaks the convention, e.g. from a higher-priority interrupt) is
 * refused and counted in `collisions`, never interleaved.
 *
 * Quiet devices.  A device made with TP_RONE_SPI_QUIET has the `quiet`
 * hook called around its transfers (on before the select, off after the
 * deselect): the board masks the radio's IRQ there, as the r-one's own
 * firmware does while the MSP430 is selected.  With the lock above it is
 * belt and braces; a GPIO edge that comes meanwhile stays pending in the
 * NVIC and is taken afterwards.
 *
 * Waits.  Every wait is a bounded number of status reads
 * (TP_RONE_SPI_SPIN_MAX without progress); a transfer that runs out is
 * cut short, its unread bytes read as 0xFF, counted in the device's and
 * the bus's `timeouts`, and SSI0 is set up afresh by the next transfer.
 *
 * Register access goes through TP_RONE_REG_RD(addr) / TP_RONE_REG_WR(addr,
 * value) (32-bit); a host build defines them to reach a register model
 * (tests/drivers/rone_spi_model.h), the default is a volatile access.
 * Register addresses and bits: the Stellaris LM3S8962 data sheet.
 */
#ifndef TRIPATROL_RONE_SPI_H
#define TRIPATROL_RONE_SPI_H

#include <stddef.h>
#include <stdint.h>

#include "nrf24l01.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- register access ------------------------------------------------------ */
#ifndef TP_RONE_REG_RD
#define TP_RONE_REG_RD(addr) (*(volatile uint32_t *)(uintptr_t)(addr))
#endif
#ifndef TP_RONE_REG_WR
#define TP_RONE_REG_WR(addr, v) (*(volatile uint32_t *)(uintptr_t)(addr) = (uint32_t)(v))
#endif

/* ---- the chip (LM3S8962 data sheet) -------------------------------------- */
#define TP_RONE_SYSCTL_RCGC1 0x400FE104u
#define TP_RONE_SYSCTL_RCGC2 0x400FE108u
#define TP_RONE_RCGC1_SSI0 (1u << 4)
#define TP_RONE_RCGC2_GPIO(port) (1u << (port)) /* 0 = A .. 6 = G */

#define TP_RONE_GPIO_A 0x40004000u
#define TP_RONE_GPIO_B 0x40005000u
#define TP_RONE_GPIO_C 0x40006000u
#define TP_RONE_GPIO_F 0x40025000u
#define TP_RONE_GPIO_G 0x40026000u
/* GPIODATA is addressed through a mask of the pins it touches */
#define TP_RONE_GPIO_DATA(mask) ((uint32_t)(mask) << 2)
#define TP_RONE_GPIO_DIR 0x400u
#define TP_RONE_GPIO_IS 0x404u
#define TP_RONE_GPIO_IBE 0x408u
#define TP_RONE_GPIO_IEV 0x40Cu
#define TP_RONE_GPIO_IM 0x410u
#define TP_RONE_GPIO_RIS 0x414u
#define TP_RONE_GPIO_MIS 0x418u
#define TP_RONE_GPIO_ICR 0x41Cu
#define TP_RONE_GPIO_AFSEL 0x420u
#define TP_RONE_GPIO_PUR 0x510u
#define TP_RONE_GPIO_DEN 0x51Cu

#define TP_RONE_SSI0 0x40008000u
#define TP_RONE_SSI_CR0 0x000u /* SCR 15:8, SPH 7, SPO 6, FRF 5:4, DSS 3:0 */
#define TP_RONE_SSI_CR1 0x004u /* SOD 3, MS 2, SSE 1, LBM 0 */
#define TP_RONE_SSI_DR 0x008u
#define TP_RONE_SSI_SR 0x00Cu   /* BSY 4, RFF 3, RNE 2, TNF 1, TFE 0 */
#define TP_RONE_SSI_CPSR 0x010u /* CPSDVSR 7:0, even, 2..254 */
#define TP_RONE_SSI_IM 0x014u
#define TP_RONE_SSI_ICR 0x020u
#define TP_RONE_SSI_CR0_SPO (1u << 6)
#define TP_RONE_SSI_CR0_SPH (1u << 7)
#define TP_RONE_SSI_CR0_DSS8 0x7u
#define TP_RONE_SSI_CR1_SSE (1u << 1)
#define TP_RONE_SSI_SR_TFE (1u << 0)
#define TP_RONE_SSI_SR_TNF (1u << 1)
#define TP_RONE_SSI_SR_RNE (1u << 2)
#define TP_RONE_SSI_SR_BSY (1u << 4)
#define TP_RONE_SSI_FIFO 8u

/* ---- the r-one's wiring --------------------------------------------------- */
#define TP_RONE_SPI_PINS ((1u << 2) | (1u << 4) | (1u << 5))      /* PA2 clk, PA4 rx, PA5 tx */
#define TP_RONE_SPI_CODE_PINS ((1u << 3) | (1u << 6) | (1u << 7)) /* PA3 A, PA6 B, PA7 C */
#define TP_RONE_SPI_ENABLE_PIN (1u << 0)                          /* PG0 */
/* The PA3/PA6/PA7 levels of decoder code c (0..7). */
#define TP_RONE_SPI_CODE_BITS(c) ((((c)&1u) << 3) | (((c)&2u) << 5) | (((c)&4u) << 5))

#define TP_RONE_SPI_MSP430 1u /* decoder codes */
#define TP_RONE_SPI_RADIO 2u
#define TP_RONE_SPI_SDCARD 5u

#ifndef TP_RONE_SPI_SPIN_MAX
#define TP_RONE_SPI_SPIN_MAX 2000u /* status reads without progress */
#endif

/* ---- the bus -------------------------------------------------------------- */
/* The board's hooks (any may be NULL: then nothing is masked), kept by
 * pointer: they must outlive the bus (a static const struct).  lock
 * returns what unlock restores and may be called while it is held. */
typedef struct tp_rone_spi_hooks {
    void *ctx;
    uint32_t (*lock)(void *ctx);
    void (*unlock)(void *ctx, uint32_t state);
    void (*quiet)(void *ctx, int on); /* around TP_RONE_SPI_QUIET devices */
} tp_rone_spi_hooks;

#define TP_RONE_SPI_QUIET 0x01u /* dev flag: the quiet hook around its transfers */

/* A device on the bus (its user's).  The counters are what its user sees. */
typedef struct tp_rone_spi_dev {
    volatile uint32_t xfers;    /* transfers done (cut short ones included) */
    volatile uint32_t timeouts; /* of those, cut short by a wait running out */
    uint16_t cr0;               /* SSICR0: SCR, SPH, SPO, Freescale SPI, 8 bits */
    uint8_t cpsr;               /* SSICPSR; 0: not made (transfers refused) */
    uint8_t code;               /* decoder code 0..7 */
    uint8_t flags;              /* TP_RONE_SPI_QUIET */
} tp_rone_spi_dev;

typedef struct tp_rone_spi {
    const tp_rone_spi_hooks *hooks; /* NULL: none */
    uint32_t sysclk_hz;
    uint16_t cur_cr0; /* what SSI0 holds; cur_cpsr 0: nothing valid */
    uint8_t cur_cpsr;
    volatile uint8_t busy;        /* a transfer is under way */
    volatile uint32_t timeouts;   /* transfers cut short (all devices) */
    volatile uint32_t collisions; /* transfers refused: the bus was busy */
    volatile uint32_t reconfigs;  /* SSI0 set up for another device */
} tp_rone_spi;

/* Clock gates of SSI0 and GPIO ports A and G; the decoder pins outputs,
 * driven to "nothing selected" before they are enabled as outputs;
 * PA2/PA4/PA5 to SSI0; SSI0 disabled, master, polled.  hooks may be NULL.
 * Returns 0, or -1 for a NULL bus or a zero clock. */
int tp_rone_spi_init(tp_rone_spi *bus, uint32_t sysclk_hz, const tp_rone_spi_hooks *hooks);

/* The SSI0 prescaler and serial clock rate for the fastest SPI clock not
 * above max_hz from sysclk_hz (SPI clock = sysclk / (cpsr * (1 + scr)),
 * cpsr even 2..254, scr 0..255).  Returns that clock, or 0 when max_hz
 * cannot be reached (0, or below sysclk / (254 * 256)). */
uint32_t tp_rone_spi_divisors(uint32_t sysclk_hz, uint32_t max_hz, uint8_t *cpsr, uint8_t *scr);

/* Make dev: decoder code 0..7, SPI mode 0..3 (CPOL = bit 1, CPHA = bit 0:
 * the SSI's SPO and SPH), at most max_hz, flags.  Returns 0, or -1 (then
 * the device is refused by every transfer). */
int tp_rone_spi_dev_init(const tp_rone_spi *bus, tp_rone_spi_dev *dev, uint8_t code, uint8_t mode,
                         uint32_t max_hz, uint8_t flags);
/* The SPI clock dev gets (0: not made). */
uint32_t tp_rone_spi_dev_hz(const tp_rone_spi *bus, const tp_rone_spi_dev *dev);

/* One transfer to dev: n bytes of tx out, the n bytes clocked in to rx
 * (rx may be NULL).  Returns 0; -1 refused (NULL argument, device not
 * made, or the bus busy: nothing selected, rx all 0xFF); -2 cut short by a
 * wait (counted; the rest of rx 0xFF).  Never blocks. */
int tp_rone_spi_xfer(tp_rone_spi *bus, tp_rone_spi_dev *dev, const uint8_t *tx, uint8_t *rx,
                     size_t n);

/* The hooks' lock, for a user that keeps several transfers together. */
uint32_t tp_rone_spi_lock(tp_rone_spi *bus);
void tp_rone_spi_unlock(tp_rone_spi *bus, uint32_t state);

/* ---- the radio on the bus: a tp_nrf_bus ------------------------------------
 * Decoder code 2, Motorola mode 0 at 5 MHz (the nRF24L01 takes up to
 * 8 MHz), CE on PB2 (output, low at init), the IRQ line on PC5 (input with
 * the weak pull-up, active low, falling-edge interrupt, GPIOIM unmasked:
 * the board enables GPIO port C's interrupt and clears the edge first
 * thing in its handler, tp_rone_nrf_irq_clear).  The tp_nrf_bus's lock is
 * the bus lock, held across tp_nrf_send's transfers. */
#define TP_RONE_NRF_HZ 5000000u
#define TP_RONE_NRF_CE_PIN (1u << 2)  /* PB2 */
#define TP_RONE_NRF_IRQ_PIN (1u << 5) /* PC5 */

typedef struct tp_rone_nrf {
    tp_rone_spi *bus;
    tp_rone_spi_dev dev;
    uint32_t lock_state;
    uint8_t lock_depth;
} tp_rone_nrf;

/* Make the device and its pins, fill *out (ctx = a).  Returns 0 or -1.
 * A transfer the bus refuses or cuts short reads 0xFF to the nRF driver
 * (a STATUS of 0xFF: nothing to read, TX_DS and MAX_RT seen, so its
 * `max_rt` counter shows it); under the board's rules neither happens but
 * for a chip that stops answering. */
int tp_rone_nrf_init(tp_rone_nrf *a, tp_rone_spi *bus, tp_nrf_bus *out);
/* The tp_nrf_bus entries (ctx: the tp_rone_nrf). */
void tp_rone_nrf_xfer(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n);
void tp_rone_nrf_ce(void *ctx, int high);
void tp_rone_nrf_lock(void *ctx, int on);
/* Clear PC5's edge (GPIOICR): first thing in the port's interrupt. */
void tp_rone_nrf_irq_clear(void);
/* The IRQ line is low (the chip has an interrupt up). */
int tp_rone_nrf_irq_low(void);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_RONE_SPI_H */
