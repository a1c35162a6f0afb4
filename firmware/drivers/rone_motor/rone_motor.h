/*
 * rone_motor.h - the r-one's motors and wheel encoders on the LM3S8962:
 * PWM generators 0 and 1, QEI0 and QEI1, and the 16 ms controller and
 * odometry of rone_motion.h over them.
 *
 * Pins (the mapping the r-one's firmware runs with; its init routine's
 * left/right labels are swapped, its output routine's are not):
 *   left wheel   PWM0 = PF0 ("forward" line), PWM1 = PG1 ("reverse"),
 *                generator 0; encoder QEI0: PhA0 PC4, PhB0 PC6, phases
 *                swapped (the left motor is mirrored)
 *   right wheel  PWM2 = PB0 ("forward"), PWM3 = PB1 ("reverse"),
 *                generator 1; encoder QEI1: PhA1 PE3, PhB1 PE2, no swap
 * The PWM runs from the system clock (RCC USEPWMDIV clear), up/down
 * counting, LOAD 1136 (a 2272-count period: 22 kHz at 50 MHz), centred
 * pulses: a line of width w has CMP = LOAD - w/2 with "high on the
 * compare counting up, low on the compare counting down".  A width of 0
 * is not a compare at LOAD (the counter meets it only at its turning
 * point, where up and down are ambiguous): the line's generator actions
 * become "low at zero and at load", no compare actions.  Both QEIs count
 * every edge of A and B (x4), wrap at a maximum position of 0xFFFF, no
 * velocity capture, no interrupts.  Generator 2 (the IR carrier) and the
 * PWM's global registers beyond bits 0..3 of PWMENABLE are left alone.
 *
 * Contexts.
 *   - tp_rone_motor_tick: every millisecond, from SysTick (interrupt
 *     context, the board level); every TP_RONE_PERIOD_MS it reads the
 *     encoders, updates the odometry and the controller and writes the
 *     four widths.
 *   - tp_rone_motor_stop: from ANY context, interrupts of any level
 *     included: sets the four lines to width 0 in one masked stretch of
 *     four register writes, and latches; until tp_rone_motor_resume the
 *     tick keeps every line at 0 and commands are refused.
 *   - everything else: the main loop (one caller context).  Commands are
 *     handed to the tick through one 32-bit word and a sequence byte, so
 *     the tick takes each whole and at its next period (within 16 ms).
 * The register writes of a period and of a stop, and the main loop's
 * copies of the tick's state, run with interrupts masked
 * (TP_RONE_MOTOR_LOCK/UNLOCK: PRIMASK on the Cortex-M3), each a few
 * dozen cycles; nothing ever waits.
 *
 * Time-out: a command (velocity, wheels, brake or duty) holds for
 * TP_RONE_TIMEOUT_PERIODS (1.92 s); a navigation layer repeats it (every
 * round is plenty), or the wheels coast.
 *
 * Register access goes through TP_RONE_MOTOR_RD(addr) and
 * TP_RONE_MOTOR_WR(addr, value) (absolute addresses) and the masking
 * through TP_RONE_MOTOR_LOCK() / TP_RONE_MOTOR_UNLOCK(state); a build may
 * define them (the host test points them at a register model).
 *
 * RAM: sizeof(tp_rone_motor), 96 bytes on the Cortex-M3; no other
 * state.  A stop before tp_rone_motor_init touches no register (nothing
 * is driven yet) and is not remembered by it.
 */
#ifndef TRIPATROL_RONE_MOTOR_H
#define TRIPATROL_RONE_MOTOR_H

#include <stdint.h>

#include "rone_motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- registers (LM3S8962 data sheet) ------------------------------------- */
#define TP_RONE_SYSCTL_RCC 0x400FE060u
#define TP_RONE_SYSCTL_RCGC0 0x400FE100u
#define TP_RONE_SYSCTL_RCGC2 0x400FE108u
#define TP_RONE_RCC_USEPWMDIV (1u << 20)
#define TP_RONE_RCGC0_PWM (1u << 20)
#define TP_RONE_RCGC0_QEI0 (1u << 8)
#define TP_RONE_RCGC0_QEI1 (1u << 9)
#define TP_RONE_RCGC2_GPIO(p) (1u << (p)) /* 0 = A .. 6 = G */

#define TP_RONE_GPIOB 0x40005000u
#define TP_RONE_GPIOC 0x40006000u
#define TP_RONE_GPIOE 0x40024000u
#define TP_RONE_GPIOF 0x40025000u
#define TP_RONE_GPIOG 0x40026000u
#define TP_RONE_GPIO_AFSEL 0x420u
#define TP_RONE_GPIO_DEN 0x51Cu

#define TP_RONE_PWM_BASE 0x40028000u
#define TP_RONE_PWM_CTL 0x000u
#define TP_RONE_PWM_SYNC 0x004u
#define TP_RONE_PWM_ENABLE 0x008u
#define TP_RONE_PWM_GEN(n) (TP_RONE_PWM_BASE + 0x040u + 0x040u * (uint32_t)(n))
#define TP_RONE_PWM_X_CTL 0x00u
#define TP_RONE_PWM_X_LOAD 0x10u
#define TP_RONE_PWM_X_COUNT 0x14u
#define TP_RONE_PWM_X_CMPA 0x18u
#define TP_RONE_PWM_X_CMPB 0x1Cu
#define TP_RONE_PWM_X_GENA 0x20u
#define TP_RONE_PWM_X_GENB 0x24u
#define TP_RONE_PWM_X_CTL_ENABLE 0x01u
#define TP_RONE_PWM_X_CTL_MODE 0x02u /* count up/down */
/* PWMnGENA/B actions: 0 none, 1 invert, 2 low, 3 high; fields ZERO 1:0,
 * LOAD 3:2, CMPA up 5:4, CMPA down 7:6, CMPB up 9:8, CMPB down 11:10 */
#define TP_RONE_PWM_GENA_PULSE ((3u << 4) | (2u << 6)) /* up: high, down: low */
#define TP_RONE_PWM_GENB_PULSE ((3u << 8) | (2u << 10))
#define TP_RONE_PWM_GEN_OFF ((2u << 0) | (2u << 2)) /* low at zero and load */
#define TP_RONE_PWM_LOAD (TP_RONE_PWM_PERIOD / 2u)  /* 1136 */

#define TP_RONE_QEI0_BASE 0x4002C000u
#define TP_RONE_QEI1_BASE 0x4002D000u
#define TP_RONE_QEI_CTL 0x00u
#define TP_RONE_QEI_POS 0x08u
#define TP_RONE_QEI_MAXPOS 0x0Cu
#define TP_RONE_QEI_INTEN 0x20u
#define TP_RONE_QEI_CTL_ENABLE 0x01u
#define TP_RONE_QEI_CTL_SWAP 0x02u
#define TP_RONE_QEI_CTL_CAPMODE 0x08u /* count both phases' edges */

/* ---- the driver ---------------------------------------------------------- */
/* A command: its kind (one of TP_RONE_MODE_*) and a word with the left
 * value in bits 15:0, the right in 31:16 (two's complement: mm/s goals or
 * per-mille duties). */
typedef struct tp_rone_motor_stats {
    uint32_t periods;  /* controller periods run */
    uint16_t commands; /* commands taken (wraps) */
    uint16_t refused;  /* commands given while stopped: dropped */
    uint16_t stops;    /* tp_rone_motor_stop calls (a stop interrupting a
                          stop may count once) */
} tp_rone_motor_stats;

typedef struct tp_rone_motor {
    tp_rone_motion motion;     /* the tick's */
    volatile uint32_t cmd;     /* the last command's values (main loop) */
    volatile uint8_t cmd_kind; /* and its kind */
    volatile uint8_t cmd_seq;  /* bumped after both are written (main loop) */
    uint8_t cmd_seen;          /* the last sequence the tick took */
    volatile uint8_t stopped;  /* latched by tp_rone_motor_stop */
    volatile uint8_t ready;    /* the registers are set up */
    uint8_t ms;                /* milliseconds into the period */
    uint16_t pos[2];           /* the encoders' positions at the last period */
    tp_rone_motor_stats stats;
} tp_rone_motor;

/* Clocks, pins, both generators (every line at width 0) and both QEIs;
 * call once from the main loop before SysTick calls the tick. */
void tp_rone_motor_init(tp_rone_motor *m);
/* Every millisecond (SysTick). */
void tp_rone_motor_tick(tp_rone_motor *m);
/* Any context: every line to width 0 at once, latched. */
void tp_rone_motor_stop(tp_rone_motor *m);
/* Main loop: end a stop; the wheels stay still until the next command. */
void tp_rone_motor_resume(tp_rone_motor *m);

/* Main loop: commands, taken at the next period; each holds for
 * TP_RONE_TIMEOUT_PERIODS.  0, or -1 while stopped (refused, counted). */
int tp_rone_motor_velocity(tp_rone_motor *m, int32_t tv_mms, int32_t rv_mrads);
int tp_rone_motor_wheels(tp_rone_motor *m, int32_t left_mms, int32_t right_mms);
int tp_rone_motor_brake(tp_rone_motor *m);
/* Fixed duties per mille (clamped to +-1000), no controller: for measuring
 * a robot's duty-to-speed curve. */
int tp_rone_motor_duty(tp_rone_motor *m, int32_t left, int32_t right);

/* Main loop: the pose from odometry (a consistent copy), and a new origin
 * (0, 0, heading 0; the odometer is kept). */
void tp_rone_motor_pose(tp_rone_motor *m, tp_rone_pose *p);
/* Main loop: the heading and the odometer as tp_rone_motor_pose gives
 * them, x_mm and y_mm 0: what a navigation layer steers by (nav.h), without
 * the position's 64-bit arithmetic. */
void tp_rone_motor_heading(tp_rone_motor *m, tp_rone_pose *p);
void tp_rone_motor_pose_reset(tp_rone_motor *m);
/* Main loop: the wheels' last measured speeds (mm/s). */
void tp_rone_motor_speeds(tp_rone_motor *m, int32_t *left, int32_t *right);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_RONE_MOTOR_H */
