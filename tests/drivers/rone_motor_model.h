/*
 * rone_motor_model.h - a register-level model of what the r-one's motor
 * driver (firmware/drivers/rone_motor) touches on the LM3S8962: the PWM
 * module, the two quadrature encoder interfaces, the clock gates and the
 * GPIO pins' function registers.  Written from the data sheet; its
 * constants are written again in the .c on purpose (the driver's header is
 * not used), so a wrong address or bit in the driver shows up as a
 * failure.
 *
 * What it models:
 *   - PWM generators 0..2: CTL (ENABLE, MODE, the update modes), LOAD,
 *     COUNT (read only), CMPA, CMPB, GENA, GENB; the counter in count-down
 *     mode (LOAD .. 0, a period of LOAD + 1 clocks) and in count-up/down
 *     mode (0 .. LOAD .. 0, 2 LOAD clocks), running while the generator is
 *     enabled; the events zero, load, compare A/B while counting up and
 *     while counting down (down only in count-down mode; a compare above
 *     LOAD never matches), and each output's action per event (none,
 *     invert, low, high) from GENA/GENB;
 *   - when writes take effect: LOAD, CMPA, CMPB written to an enabled
 *     generator wait for the counter's next zero (or, with their update
 *     bit set, for a global synchronisation through PWMCTL and then the
 *     next zero); to a disabled generator they take effect at once; GENA,
 *     GENB and CTL take effect at once (an assumption: the part's data
 *     sheet gives them no update mode);
 *   - the module: PWMCTL (global synchronisation requests), PWMSYNC (the
 *     named counters restart from 0 together), PWMENABLE (a disabled
 *     output's pin is low), PWMINVERT (an enabled output inverted);
 *   - what the pins carry: per output the clocks high in one period, and
 *     per generator the clocks each pair of its two pins spends in each of
 *     the four states (for an H-bridge driven by the pair), from the
 *     registers in effect, in steady state (the second period of a
 *     simulated pair); tp_rmm_run lets time pass (pending writes land at
 *     the zeros it crosses);
 *   - QEI0 and QEI1: CTL (ENABLE, SWAP, SIGMODE, CAPMODE, RESMODE, INVA,
 *     INVB), STAT (ERROR, DIRECTION; read only), POS, MAXPOS, INTEN; the
 *     decoder fed with the two phase pins (tp_rmm_qei_pins, or
 *     tp_rmm_qei_move for a number of quadrature steps, positive when A
 *     leads B on the pins): inversion, then the swap, then every edge of
 *     A and B counted (CAPMODE) or only A's, up when (decoded) A leads B;
 *     both phases changing at once is an error (STAT.ERROR, not counted);
 *     the position wraps from MAXPOS to 0 counting up and from 0 to
 *     MAXPOS counting down;
 *   - the clock gates RCGC0 (PWM bit 20, QEI0 bit 8, QEI1 bit 9) and RCGC2
 *     (GPIO ports A..G) and RCC, and GPIO ports A..G's DATA, DIR, AFSEL,
 *     DR2R/4R/8R, ODR, PUR, PDR, SLR, DEN as plain storage.
 *
 * What it flags (misuse[], counted by kind, the first few on stderr):
 *   a peripheral touched while its clock is gated, or by the very next bus
 *   access after its gate was opened (the part needs a few clocks); an
 *   address that is not a modelled register; a write to a read-only
 *   register; a compare written above its generator's LOAD; a compare at
 *   0 or at LOAD in count-up/down mode where an output has actions for it
 *   (the counter meets it only at its turning point, where "up" and
 *   "down" are ambiguous: the model takes a compare at LOAD as counting up
 *   and one at 0 as counting down, the way that breaks a driver that
 *   relies on either); LOAD 0 or above 16 bits; two events of one output
 *   at one count asking for different levels (the model applies them in
 *   the order zero, load, A up, A down, B up, B down); QEI interrupts
 *   enabled; the QEI's clock/direction mode or index reset mode (the
 *   r-one's encoders are quadrature without an index).
 *
 * Not modelled: dead bands, fault inputs, interrupts and ADC triggers of
 * the PWM, the QEI's velocity capture, timer, index input and interrupts,
 * pin electrical behaviour, the GPIO data path, any timing finer than
 * "a whole PWM period" for the duty (a write lands within one period).
 */
#ifndef TRIPATROL_RONE_MOTOR_MODEL_H
#define TRIPATROL_RONE_MOTOR_MODEL_H

#include <stdint.h>

enum tp_rmm_misuse {
    TP_RMM_CLOCK = 0,      /* clock gated, or touched right after ungating */
    TP_RMM_OFFSET = 1,     /* not a modelled register */
    TP_RMM_READONLY = 2,   /* write to a read-only register */
    TP_RMM_CMP_ABOVE = 3,  /* a compare above LOAD */
    TP_RMM_CMP_EDGE = 4,   /* a compare at 0 or LOAD (up/down) with actions on it */
    TP_RMM_LOAD = 5,       /* LOAD 0 or above 0xFFFF */
    TP_RMM_EVENTS = 6,     /* simultaneous events with different levels */
    TP_RMM_QEI_IRQ = 7,    /* QEI interrupts enabled */
    TP_RMM_QEI_MODE = 8,   /* clock/direction or index mode */
    TP_RMM_COUNT = 9
};

typedef struct tp_rmm_gen {
    uint32_t ctl, load, cmpa, cmpb, gena, genb; /* in effect */
    uint32_t w_load, w_cmpa, w_cmpb;            /* written, waiting for a zero */
    uint8_t p_load, p_cmpa, p_cmpb;
    uint8_t sync_req;  /* a global synchronisation was requested */
    uint32_t t;        /* clocks into the current period */
    /* the period's shape, recomputed when a register in effect changes */
    int dirty;
    uint32_t period;
    uint32_t high[2];  /* clocks high (before ENABLE/INVERT) of outputs A, B */
    uint32_t pair[4];  /* clocks with (A, B) = (0,0), (1,0), (0,1), (1,1), before ENABLE/INVERT */
} tp_rmm_gen;

typedef struct tp_rmm_qei {
    uint32_t ctl, pos, maxpos, load, inten, stat;
    uint8_t a, b;   /* the pins */
    uint8_t da, db; /* the decoded phases at the last edge */
    unsigned edges, errors;
} tp_rmm_qei;

typedef struct tp_rmm_gpio {
    uint32_t data, dir, afsel, dr2r, dr4r, dr8r, odr, pur, pdr, slr, den;
} tp_rmm_gpio;

typedef struct tp_rone_model {
    uint32_t rcc, rcgc0, rcgc1, rcgc2;
    unsigned long gate_at[2][32]; /* the access that opened each gate (RCGC0, RCGC2) */
    uint32_t pwm_ctl, pwm_enable, pwm_invert;
    tp_rmm_gen gen[3];
    tp_rmm_qei qei[2];
    tp_rmm_gpio gpio[7];
    unsigned misuse[TP_RMM_COUNT];
    unsigned long accesses, writes, reads;
    int quiet; /* no stderr lines for misuse */
    /* called before every register access; accesses made from it do not
     * call it again (the test raises its interrupts from here) */
    void (*on_access)(void *ctx, int write, uint32_t addr);
    void *access_ctx;
    int in_hook;
} tp_rone_model;

/* Reset values (data sheet): RCC 0x078E3AD1, gates closed, every
 * generator disabled and zero, QEIs disabled at position 0, GPIO zero. */
void tp_rmm_reset(tp_rone_model *m);
/* The register interface the driver under test calls. */
void tp_rmm_attach(tp_rone_model *m);
uint32_t tp_rmm_rd(uint32_t addr);
void tp_rmm_wr(uint32_t addr, uint32_t v);
/* The value without side effects, hooks or checks. */
uint32_t tp_rmm_peek(const tp_rone_model *m, uint32_t addr);

/* Time passes: `clocks` of the PWM clock. */
void tp_rmm_run(tp_rone_model *m, uint32_t clocks);
/* Clocks per period of generator g (0 when disabled). */
uint32_t tp_rmm_period(tp_rone_model *m, int g);
/* Clocks per period the pin of PWM output n (0..5) is high. */
uint32_t tp_rmm_high(tp_rone_model *m, int n);
/* Clocks per period the pins of generator g (outputs 2g, 2g + 1) spend in
 * each state: c[0] both low, c[1] only 2g high, c[2] only 2g + 1 high,
 * c[3] both high.  A disabled generator: c[0] = 1, the rest 0. */
void tp_rmm_pair(tp_rone_model *m, int g, uint32_t c[4]);

/* The encoder on QEI `unit` moves `steps` quadrature states (one pin
 * edge each); positive: A leads B at the pins. */
void tp_rmm_qei_move(tp_rone_model *m, int unit, int steps);
void tp_rmm_qei_pins(tp_rone_model *m, int unit, int a, int b);

unsigned tp_rmm_misuse_total(const tp_rone_model *m);

/* The driver's masking (TP_RONE_MOTOR_LOCK/UNLOCK): the test defines
 * these (they are its simulated processor). */
uint32_t tp_rmm_lock(void);
void tp_rmm_unlock(uint32_t state);

#ifdef TP_RONE_MOTOR_MODEL_HOOKS
#define TP_RONE_MOTOR_RD(addr) tp_rmm_rd((uint32_t)(addr))
#define TP_RONE_MOTOR_WR(addr, v) tp_rmm_wr((uint32_t)(addr), (v))
#define TP_RONE_MOTOR_LOCK() tp_rmm_lock()
#define TP_RONE_MOTOR_UNLOCK(s) tp_rmm_unlock(s)
#endif

#endif
