/*
 * rone_ir_hw.h - the r-one's IR hardware on the LM3S8962: the thin layer
 * between the portable driver (rone_ir.h) and the registers.
 *
 *   carrier    PWM4 on PE0: PWM generator 2 in up/down mode, 38 kHz
 *              (period = PWM clock / 38000; LOAD = period / 2), output
 *              A driven high above CMPA counting up and low below it
 *              counting down, inverted (PWMINVERT bit 4): the pin drives
 *              the emitters' shift register's output enable, active low,
 *              so the emitters are lit for the pulse width.  Power p
 *              (1..255) is the pulse width period x (p + 1) / 512 (at most
 *              half the period), p = 0 none: CMPA = LOAD - width / 2.
 *   emitters   an 8-bit shift register, clock PB3, data PB4: the
 *              complement of the enable mask (a 0 lights that emitter),
 *              8 bits MSB first, one clock each, then data low and a 9th
 *              clock (the register's storage clock is tied to its shift
 *              clock, so the storage stage takes the 8 bits one clock
 *              late); the carrier is off (PWMENABLE bit 4 cleared: with
 *              the inversion the pin idles high, every emitter dark) while
 *              it shifts; shifted only when the mask changes.
 *   receivers  PD0..PD7, read as one byte and inverted (active low):
 *              receiver i is PDi.
 *   tick       Timer1A, 16-bit (GPTMCFG 4: the pair split), periodic,
 *              100 us: GPTMTAILR = clock / 10000 - 1 (the timer counts
 *              TAILR..0, TAILR + 1 clocks; the r-one loads 5000, 100.02
 *              us, which no receiver can tell apart: 0.1 tick over a
 *              40-bit frame).  Timer1B is another driver's (the r-one's
 *              MSP430 link): only the A half's bits are touched, and
 *              GPTMCFG only when it is not 4 already.
 *
 * The tick (tp_rone_ir_hw_isr, the Timer1A vector's body): clear the
 * time-out, put out the emitter state the last tick computed (shift if the
 * mask changed, the pulse width), read the receivers, then run the
 * portable tick with that sample (transmit first, then receive, as the
 * r-one does).  Writing precomputed state first keeps the light's edges
 * at a fixed offset from the timer, whatever the portable tick costs.
 * Run it above every other interrupt of the board (rone_ir.h: a bit is
 * sampled in the middle and must not wait behind another handler).
 *
 * Shared registers.  PWMENABLE and PWMINVERT hold the motors' bits too:
 * read-modify-written here, and every tick leaves bit 4 as it found it,
 * so a lower-priority read-modify-write of PWMENABLE that the tick
 * interrupts writes back a correct value.  Other code must never write
 * PWMENABLE or PWMINVERT whole.  Port B and E pins are written through
 * the GPIO's masked data addresses, so no other pin of those ports is
 * touched.  PD0/PD1 cannot also be CAN0 (init takes them as inputs).
 *
 * Register access goes through TP_RONE_IR_RD(addr) / TP_RONE_IR_WR(addr,
 * v) (32-bit, absolute addresses); a build may define them (the host tests
 * point them at a model of several robots' registers, tests/drivers).
 */
#ifndef TRIPATROL_RONE_IR_HW_H
#define TRIPATROL_RONE_IR_HW_H

#include <stdint.h>

#include "rone_ir.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef TP_RONE_IR_RD
#define TP_RONE_IR_RD(addr) (*(volatile uint32_t *)(uintptr_t)(addr))
#endif
#ifndef TP_RONE_IR_WR
#define TP_RONE_IR_WR(addr, v) (*(volatile uint32_t *)(uintptr_t)(addr) = (uint32_t)(v))
#endif

/* ---- the registers (LM3S8962 data sheet) ------------------------------------ */
#define TP_RIR_SYSCTL_RCC 0x400FE060u
#define TP_RIR_SYSCTL_RCGC0 0x400FE100u
#define TP_RIR_SYSCTL_RCGC1 0x400FE104u
#define TP_RIR_SYSCTL_RCGC2 0x400FE108u
#define TP_RIR_RCC_USEPWMDIV (1u << 20)
#define TP_RIR_RCC_PWMDIV_SHIFT 17 /* 3 bits: /2 << n, at most /64 */
#define TP_RIR_RCGC0_PWM (1u << 20)
#define TP_RIR_RCGC1_TIMER1 (1u << 17)
#define TP_RIR_RCGC2_GPIO(port) (1u << (port)) /* 1 = B, 3 = D, 4 = E */

#define TP_RIR_GPIOB 0x40005000u
#define TP_RIR_GPIOD 0x40007000u
#define TP_RIR_GPIOE 0x40024000u
#define TP_RIR_GPIO_DATA(base, pins) ((base) + ((uint32_t)(pins) << 2)) /* masked */
#define TP_RIR_GPIO_DIR 0x400u
#define TP_RIR_GPIO_AFSEL 0x420u
#define TP_RIR_GPIO_DEN 0x51Cu
#define TP_RIR_PIN_CLK 0x08u  /* PB3 */
#define TP_RIR_PIN_DATA 0x10u /* PB4 */
#define TP_RIR_PIN_PWM4 0x01u /* PE0 */

#define TP_RIR_PWM 0x40028000u
#define TP_RIR_PWM_ENABLE 0x008u
#define TP_RIR_PWM_INVERT 0x00Cu
#define TP_RIR_PWM_OUT4 (1u << 4)
#define TP_RIR_PWM2 0x0C0u /* generator 2's block */
#define TP_RIR_PWMG_CTL 0x00u
#define TP_RIR_PWMG_LOAD 0x10u
#define TP_RIR_PWMG_CMPA 0x18u
#define TP_RIR_PWMG_GENA 0x20u
#define TP_RIR_PWMG_CTL_ENABLE 0x01u
#define TP_RIR_PWMG_CTL_UPDOWN 0x02u
#define TP_RIR_PWMG_GENA_UPDOWN 0xB0u /* ACTCMPAU: drive high, ACTCMPAD: drive low */

#define TP_RIR_TIMER1 0x40031000u
#define TP_RIR_GPTM_CFG 0x000u
#define TP_RIR_GPTM_TAMR 0x004u
#define TP_RIR_GPTM_CTL 0x00Cu
#define TP_RIR_GPTM_IMR 0x018u
#define TP_RIR_GPTM_ICR 0x024u
#define TP_RIR_GPTM_TAILR 0x028u
#define TP_RIR_GPTM_CFG_16BIT 0x4u
#define TP_RIR_GPTM_TAMR_PERIODIC 0x2u
#define TP_RIR_GPTM_CTL_TAEN 0x01u
#define TP_RIR_GPTM_TATO 0x01u /* IMR TATOIM, ICR TATOCINT */

#define TP_RIR_CARRIER_HZ 38000u
#define TP_RIR_TICK_HZ (1000000u / TP_RONE_IR_TICK_US)

typedef struct tp_rone_ir_hw {
    tp_rone_ir ir;        /* the portable driver */
    tp_rone_ir_emit next; /* what the next tick puts out */
    uint8_t reg;          /* what the shift register holds */
    uint16_t load;        /* PWM2LOAD: half the carrier period */
    uint16_t period;      /* the carrier period, PWM clocks */
    uint32_t ticks;       /* ticks run */
    uint32_t shifts;      /* times the shift register was loaded */
} tp_rone_ir_hw;

/* The compare value for power p with this carrier (CMPA = LOAD - width/2,
 * width = period x (p + 1) / 512, none for p = 0). */
uint16_t tp_rone_ir_hw_cmp(uint16_t load, uint16_t period, uint8_t power);

/* Set up the driver (cfg: rone_ir.h), the pins, the carrier, the
 * emitters (all enabled, dark) and the tick from a system clock of
 * sysclk_hz (the PWM clock is read from RCC), and start the tick timer.
 * The NVIC is the board's (the Timer1A line at the fast level).  Call it
 * with interrupts off.  Returns 0, or -1 (bad cfg or a clock the carrier
 * or the tick cannot be made from; nothing touched). */
int tp_rone_ir_hw_init(tp_rone_ir_hw *h, const tp_rone_ir_cfg *cfg, uint32_t sysclk_hz);

/* The Timer1A interrupt's body. */
void tp_rone_ir_hw_isr(tp_rone_ir_hw *h);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_RONE_IR_HW_H */
