/*
 * lm3s.h - the board layer shared by every LM3S board (the r-one's
 * LM3S8962, QEMU's lm3s6965evb): start-up and fault capture, the 50 MHz
 * clock, the 1 ms SysTick with the round timer and the delayed IR beacon,
 * the PL011 UART driver, the watchdog, a random source and the millisecond
 * clock.  Each piece is small and owns no hidden state beyond what is
 * declared here; firmware/boards/lm3s/README.md lists them.
 *
 * Concurrency: every interrupt this layer enables runs at one priority
 * (TP_LM3S_IRQ_PRIO), so handlers never nest; the main loop and a handler
 * share only single-producer/single-consumer indices.
 */
#ifndef TP_LM3S_H
#define TP_LM3S_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/config.h"
#include "tripatrol/port.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- start-up (startup.c, lm3s_common.ld) --------------------------------
 * The reset handler copies .data, zeroes .bss, paints the stack reserve
 * with TP_LM3S_STACK_PAINT, enables the MemManage, BusFault and UsageFault
 * exceptions (and the divide-by-zero trap), then calls main().  Every
 * interrupt vector is a weak symbol tp_lm3s_isr_<name>; a board defines
 * the ones it uses.  An interrupt nobody claimed is handled as a fault. */
int main(void);

extern uint32_t __stack_bottom[], __stack_top[]; /* the stack reserve */

#define TP_LM3S_STACK_PAINT 0xDEADBEEFu

/* Bytes of the stack reserve never written since reset (painting). */
uint32_t tp_lm3s_stack_unused(void);

/* What a fault left: the exception number (3 HardFault, 4 MemManage,
 * 5 BusFault, 6 UsageFault, 16+n an unclaimed interrupt n), the stacked
 * registers (valid only when frame_ok: the stack pointer at the fault
 * pointed into RAM) and the fault status registers. */
typedef struct tp_lm3s_fault {
    uint32_t exc;
    uint32_t frame_ok;
    uint32_t sp;                               /* the stack pointer the frame was pushed to */
    uint32_t r0, r1, r2, r3, r12, lr, pc, psr; /* the stacked frame */
    uint32_t cfsr, hfsr, mmfar, bfar;
} tp_lm3s_fault;

/* Called once on a fault, with interrupts masked and the stack pointer
 * reset to the top of the stack reserve (whatever overflowed, the hook has
 * the whole reserve).  It must not rely on interrupts; when it returns the
 * processor resets (AIRCR SYSRESETREQ).  NULL: just reset. */
extern void (*volatile tp_lm3s_fault_hook)(const tp_lm3s_fault *f);

/* Reset the processor now (AIRCR SYSRESETREQ). */
void tp_lm3s_reset(void) __attribute__((noreturn));

/* Write the fault as one TEXT record at level ERROR ("fault exc=3
 * pc=0x... lr=... psr=... cfsr=... hfsr=... mmfar=... bfar=...") framed with
 * tp_frame_encode, straight to the UART at `uart_base` by polling, after a
 * 0x00 that ends any half-sent frame at the reader.  The UART must have
 * been set up (tp_lm3s_uart_init); the wait for FIFO room is bounded. */
void tp_lm3s_fault_emit(const tp_lm3s_fault *f, uintptr_t uart_base, tp_robot_id robot,
                        tp_time round, uint8_t seq);

/* The text of that record, NUL-terminated; returns its length. */
size_t tp_lm3s_fault_text(const tp_lm3s_fault *f, char *buf, size_t cap);

/* ---- system clock (clock.c) ---------------------------------------------
 * Run from the PLL: main oscillator with crystal `xtal` (an RCC XTAL code),
 * PLL 400 MHz / 2, SYSDIV /4 = 50 MHz, in the data sheet's order (bypass
 * and no divider first, crystal and oscillator source, PLL power on,
 * divider, wait for PLLLRIS, leave bypass).  The wait is bounded: when the
 * PLL does not lock, the clock stays on the crystal (no divider) and that
 * frequency is returned.  *polls (may be NULL) gets the polls waited. */
#define TP_LM3S_XTAL_6MHZ 0xBu
#define TP_LM3S_XTAL_8MHZ 0xEu /* the r-one and the EK-LM3S8962 */
#define TP_LM3S_XTAL_16MHZ 0x15u
#define TP_LM3S_PLL_POLLS 200000u
uint32_t tp_lm3s_clock_init(unsigned xtal, uint32_t xtal_hz, uint32_t *polls);
/* The clock tp_lm3s_clock_init ended on (0 before it ran): for drivers
 * set up later that time from it (the IR's tick and carrier). */
uint32_t tp_lm3s_clock_hz(void);

/* ---- SysTick: 1 ms tick, milliseconds, cycle stamps (tick.c) -------------
 * SysTick runs from the processor clock, one interrupt per millisecond;
 * each calls fn(ctx) (interrupt context). */
typedef void (*tp_lm3s_tick_fn)(void *ctx);
void tp_lm3s_tick_init(uint32_t sysclk_hz, tp_lm3s_tick_fn fn, void *ctx);
uint32_t tp_lm3s_millis(void);
/* The port's clock piece: milliseconds since boot. */
uint32_t tp_lm3s_clock_ms(void *ctx);
/* A processor-cycle stamp (wraps at 2^32): milliseconds * cycles per ms +
 * the cycles into this millisecond.  For profiling a stretch shorter than
 * 2^32 cycles (86 s at 50 MHz); call it with interrupts enabled. */
uint32_t tp_lm3s_cycles(void);

/* ---- rounds and the delayed beacon (rounds.c) ---------------------------
 * Driven by the 1 ms tick: every round_ms ticks it calls tp_robot_tick()
 * (through `tick`); the port's ir.send (tp_lm3s_beacon_send) does not send
 * at once but keeps the beacon and puts it on the air at a random
 * millisecond of the rest of the round (at least guard_ms before the next
 * round starts), from the tick interrupt, through `transmit`. */
struct tp_robot;
typedef struct tp_lm3s_rounds {
    struct tp_robot *robot;
    uint16_t round_ms, guard_ms;
    volatile uint16_t ms;        /* milliseconds into the current round */
    volatile uint16_t beacon_at; /* ms of this round it goes out; 0xFFFF: none */
    uint8_t beacon_len;
    uint8_t beacon[TP_IR_PAYLOAD_MAX];
    /* Puts the beacon on the air (interrupt context); returns 1 if taken. */
    int (*transmit)(void *ctx, const uint8_t *data, uint8_t len);
    void *transmit_ctx;
    tp_port_u32 random; /* the delay */
    volatile uint32_t sent, refused, late;
} tp_lm3s_rounds;

void tp_lm3s_rounds_init(tp_lm3s_rounds *r, struct tp_robot *robot, uint16_t round_ms);
/* Call from the 1 ms tick. */
void tp_lm3s_rounds_tick(tp_lm3s_rounds *r);
/* The port's ir.send (ctx: the tp_lm3s_rounds); 1: kept for this round. */
int tp_lm3s_beacon_send(void *ctx, const uint8_t *data, uint8_t len);

/* ---- PL011 UART, interrupt driven (uart.c) --------------------------------
 * TX: a ring the main loop writes (tp_port_bytes: room/write, never
 * blocking) and the interrupt empties into the FIFO.  RX: the interrupt
 * moves FIFO bytes into a ring; the main loop hands them to a callback
 * (tp_lm3s_uart_rx_deliver), so the callback may touch what the main loop
 * owns (the robot's logger).  8N1, FIFOs on. */
#ifndef TP_LM3S_UART_TX_LEN
#define TP_LM3S_UART_TX_LEN 512 /* a power of two, > TP_FRAME_MAX_WIRE */
#endif
#ifndef TP_LM3S_UART_RX_LEN
#define TP_LM3S_UART_RX_LEN 128 /* a power of two */
#endif
#if (TP_LM3S_UART_TX_LEN & (TP_LM3S_UART_TX_LEN - 1)) || \
    (TP_LM3S_UART_RX_LEN & (TP_LM3S_UART_RX_LEN - 1))
#error "the UART rings must be powers of two"
#endif

typedef struct tp_lm3s_uart {
    uintptr_t base;
    uint8_t irq;
    volatile uint16_t tx_head;    /* main loop */
    volatile uint16_t tx_tail;    /* interrupt (or the main loop with the interrupt masked) */
    volatile uint16_t rx_head;    /* interrupt */
    volatile uint16_t rx_tail;    /* main loop */
    volatile uint32_t rx_dropped; /* ring full */
    volatile uint32_t rx_errors;  /* framing, parity, break, overrun */
    uint8_t tx[TP_LM3S_UART_TX_LEN];
    uint8_t rx[TP_LM3S_UART_RX_LEN];
} tp_lm3s_uart;

/* UART n (0..2) with its pins (UART0 PA0/PA1, UART1 PD2/PD3, UART2
 * PG0/PG1): IBRD/FBRD from sysclk_hz and baud, 8N1, FIFOs, RX, RX-timeout
 * and TX interrupts, NVIC enabled.  The UART's vector must call
 * tp_lm3s_uart_isr(u). */
void tp_lm3s_uart_init(tp_lm3s_uart *u, unsigned n, uint32_t sysclk_hz, uint32_t baud);
void tp_lm3s_uart_isr(tp_lm3s_uart *u);
/* tp_port_bytes (ctx: the tp_lm3s_uart). */
size_t tp_lm3s_uart_room(void *ctx);
void tp_lm3s_uart_write(void *ctx, const uint8_t *data, size_t len);
/* Main loop: hand every byte received so far to fn (in at most two runs). */
void tp_lm3s_uart_rx_deliver(tp_lm3s_uart *u, void (*fn)(void *ctx, const uint8_t *d, size_t n),
                             void *ctx);
/* With interrupts masked (a hand-over to another program): what the ring
 * holds out through the FIFO by polling, until the last bit left (bounded
 * waits). */
void tp_lm3s_uart_flush(tp_lm3s_uart *u);
/* Fault path: write by polling, no interrupt, no ring (bounded waits). */
void tp_lm3s_uart_poll_write(uintptr_t base, const uint8_t *data, size_t len);

/* ---- watchdog WDT0 (wdt.c) ----------------------------------------------
 * Reset enabled: a first time-out (load_cycles) raises the watchdog
 * interrupt (left masked in the NVIC), a second one resets the processor,
 * so not feeding for 2 * load_cycles resets.  Locked after set-up
 * (0x1ACCE551 unlocks); it stalls while a debugger halts the core. */
void tp_lm3s_wdt_init(uint32_t load_cycles);
void tp_lm3s_wdt_feed(void);

/* ---- random (random.c) ---------------------------------------------------
 * xorshift32.  Seeded by the board (tp_lm3s_random_seed: the robot id and
 * the factory MAC words on the r-one, so robots differ) and stirred with
 * timing jitter (tp_lm3s_random_stir: cycle stamps of received messages). */
void tp_lm3s_random_seed(uint32_t seed);
void tp_lm3s_random_stir(uint32_t x);
/* The port's random piece (ctx unused). */
uint32_t tp_lm3s_random_get(void *ctx);

/* ---- starting another program (jump.c) -------------------------------------
 * Interrupts masked, SysTick stopped, every NVIC interrupt disabled and
 * unpended, VTOR = base, MSP = word 0 of its vector table, branch to word
 * 1: what a reset would do, without resetting the peripherals. */
void tp_lm3s_jump(uint32_t base) __attribute__((noreturn));

/* ---- flash in RAM (ramflash.c) -------------------------------------------
 * SRAM with flash's rules (erase sets a page to 0xFF, programming only
 * clears bits), for builds under QEMU, which models no flash writes: the
 * boot loader's slots, the r-one loader's state page.  Only [lo, hi) is
 * touched; reads outside it give 0xFF. */
struct tp_flash_ops;
typedef struct tp_lm3s_ramflash {
    uint32_t lo, hi, page;
} tp_lm3s_ramflash;
void tp_lm3s_ramflash_init(tp_lm3s_ramflash *r, struct tp_flash_ops *ops, uint32_t lo, uint32_t hi,
                           uint32_t page);

/* ---- handing over to the r-one's own boot loader (ronebl.c) ---------------
 * Interrupts masked, SysTick stopped, the watchdog's reset disabled (ronebl
 * does not feed it), the state page written through f (the flash
 * controller on the robot, ramflash under QEMU: tripatrol/ronebl.h), then
 * the jump to ronebl's vector table (TP_RONEBL_BASE).  The board stops
 * what it drives (motors, IR carrier) and lets its UART drain first.
 * When the state does not read back it resets instead: this image runs
 * again. */
void tp_lm3s_ronebl_enter(const struct tp_flash_ops *f, uint32_t page, uint32_t state,
                          uint32_t subnet) __attribute__((noreturn));

/* ---- identity ------------------------------------------------------------
 * The factory MAC address in USER0/USER1 (LM3S parts with Ethernet; QEMU's
 * lm3s6965evb fills it from its NIC's MAC): bytes 0..5, 0 when the
 * registers are unprogrammed (all ones). */
int tp_lm3s_mac(uint8_t mac[6]);

#ifdef __cplusplus
}
#endif

#endif /* TP_LM3S_H */
