/*
 * rone_ir_model.h - several r-ones' IR hardware, pin by pin, through a
 * geometric medium: for testing firmware/drivers/rone_ir on the host.
 *
 * Each robot has its own register file, the part of an LM3S8962 the IR
 * driver uses, as the data sheet describes it:
 *   - clock gating (RCGC0 PWM, RCGC1 Timer1, RCGC2 GPIO B/D/E) and RCC's
 *     PWM divider; a register of a block whose clock is off is flagged;
 *   - GPIO ports B, D, E: DATA with the masked addressing (address bits
 *     9:2 select the pins a read or write touches), DIR, AFSEL, DEN;
 *     outputs read back what was written, inputs read the pins;
 *   - PWM: PWMENABLE, PWMINVERT, generator 2 (CTL, LOAD, CMPA, GENA);
 *     up/down mode with GENA driving high at CMPA counting up and low
 *     at CMPA counting down is what it models (anything else enabled is
 *     flagged): the output is high for 2 (LOAD - CMPA) of every 2 LOAD
 *     PWM clocks, low when PWMENABLE bit 4 is clear, then inverted by
 *     PWMINVERT bit 4, on PE0 when PE0 is a digital alternate function;
 *   - Timer1: GPTMCFG, TAMR, TBMR, CTL, IMR, RIS, ICR, TAILR, TBILR; in
 *     16-bit periodic mode the A half times out every TAILR + 1 clocks;
 *   - the emitter board: an 8-bit shift register whose shift and storage
 *     clocks are tied to PB3 (a rising edge moves the shift stage into
 *     the storage stage, then shifts PB4 in), data PB4, its output enable
 *     the PE0 pin (active low): emitter k is lit while PE0 is low and
 *     storage bit k is 0; its power-up content is arbitrary (0x5A here);
 *   - the receivers: PD0..PD7 read low while the medium says receiver i
 *     sees light (active low), high otherwise.
 *
 * What it flags (misuse[]): a register of an ungated block, an address
 * it does not model, PB3/PB4 driven or PD read when not configured so, a
 * shift clock edge while emitters can be lit (the carrier was not off), a
 * generator configuration it does not model, Timer1 A registers changed
 * while A runs, any change of Timer1B's configuration or of GPTMCFG while
 * B runs, any change of another pin's or another PWM output's bits, an
 * interrupt left uncleared by the handler.
 *
 * The medium.  A robot is a point with a heading.  Receiver i of a robot
 * faces 22.5 + 45 i degrees, emitter k faces 45 k degrees (CCW from the
 * heading).  Robot B's receiver i sees robot A when A lies within
 * rx_half degrees of that receiver's axis, A has an emitter lit whose
 * axis is within tx_half degrees of B's direction, and B is no farther
 * than the reach of A's light: the range table of the r-one (power ->
 * mm, table 4.3 of the facts: duty (p + 1) / 512 -> 2445 ... 120 mm)
 * interpolated linearly in the duty the registers produce.  A robot
 * with self_echo sees its own lit emitter k on the receivers within
 * echo_half of that emitter's axis (the reflections a robot hears of its
 * own frame).  Half-angles of 33.75 degrees (the default) make the cones
 * of adjacent receivers overlap by 22.5 degrees: a sender is seen by one
 * receiver over 22.5 degrees around each receiver's axis and by two over
 * the 22.5 degrees around each boundary, which is what lets the r-one's
 * run rule give 16 directions; 56.25 degrees (2 or 3 receivers) gives the
 * same 16.  The light is evaluated when the receiving robot reads PD:
 * every other robot's registers as they stand at that instant.
 *
 * Time.  The world runs in 1/RIM_SUB of a system clock.  Each robot's
 * Timer1A starts when its driver starts it (so robots' ticks have the
 * phases of their start times) and times out every (TAILR + 1) x RIM_SUB
 * + drift units (drift: a crystal's error, a few sub-clocks a tick).
 *
 * Not modelled (only a robot can show them): the demodulators' latency
 * and AGC (a receiver here follows the light the instant it changes), the
 * PWM comparator's update at the next period (here at once), a carrier
 * still on for up to 26 us after a pulse-width change, analogue
 * reception at the edge of a cone or of the range (here a hard edge),
 * occlusion by a third robot, reflections from anything but the robot
 * itself, ambient light.
 */
#ifndef TRIPATROL_RONE_IR_MODEL_H
#define TRIPATROL_RONE_IR_MODEL_H

#include <stdint.h>

struct tp_rone_ir_hw;
struct tp_rone_ir_cfg;
struct tp_rone_ir;

enum rim_misuse {
    RIM_MIS_GATED = 0,    /* a block's register touched with its clock off */
    RIM_MIS_ADDRESS = 1,  /* an address the model does not have */
    RIM_MIS_PIN = 2,      /* PB3/PB4 written, PD read, while not set up for it */
    RIM_MIS_SHIFT_LIT = 3,/* a shift clock edge while the emitters may be lit */
    RIM_MIS_PWM = 4,      /* a generator configuration the model does not cover */
    RIM_MIS_TIMER = 5,    /* Timer1A reconfigured while it runs */
    RIM_MIS_TIMER_B = 6,  /* Timer1B's configuration touched, or GPTMCFG while B runs */
    RIM_MIS_FOREIGN = 7,  /* another pin's or PWM output's bits changed */
    RIM_MIS_IRQ = 8,      /* the handler left the time-out uncleared */
    RIM_MIS_COUNT = 9
};

typedef struct rim_gpio {
    uint32_t data, dir, afsel, den;
} rim_gpio;

typedef struct rim_regs {
    uint32_t rcc, rcgc0, rcgc1, rcgc2;
    rim_gpio gpio[3]; /* B, D, E */
    uint32_t pwm_enable, pwm_invert;
    uint32_t g2_ctl, g2_load, g2_cmpa, g2_gena;
    uint32_t t_cfg, t_tamr, t_tbmr, t_ctl, t_imr, t_ris, t_tailr, t_tbilr;
    uint8_t sr, latch; /* the shift register: shift and storage stages */
    unsigned misuse[RIM_MIS_COUNT];
    unsigned clocks;   /* shift clock edges */
} rim_regs;

typedef struct rim_robot {
    rim_regs regs;
    struct tp_rone_ir_hw *drv; /* the driver that runs on it (the test's) */
    double x, y, heading;      /* mm, mm, radians CCW */
    int self_echo;
    int64_t next;              /* world time of its next time-out; 0: not running */
    int32_t drift;             /* units added to every tick period */
    unsigned ticks;
} rim_robot;

#define RIM_SUB 64 /* world time units per system clock */

typedef struct rim_world {
    rim_robot *robot;
    unsigned n;
    double rx_half, tx_half, echo_half; /* degrees */
    int64_t now;
    int quiet;                          /* no message on stderr for a misuse */
    /* after every tick of robot i (tests trace emissions from here) */
    void (*after_tick)(void *ctx, struct rim_world *w, unsigned i);
    void *ctx;
} rim_world;

/* Registers as at reset (RCGCs 0, pins inputs, PWM off, timer off; the
 * shift register 0x5A).  Other code's bits may be preset afterwards. */
void rim_regs_reset(rim_regs *m);
/* A world of n robots (positions 0, headings 0, self echo on), cones of
 * 33.75 degrees, time 0. */
void rim_world_init(rim_world *w, rim_robot *robots, unsigned n);

/* Start robot i's driver at world time t (>= now): its init runs on its
 * registers; its timer's first time-out is one period later.  Returns
 * what tp_rone_ir_hw_init returned. */
int rim_start(rim_world *w, unsigned i, int64_t t, struct tp_rone_ir_hw *drv,
              const struct tp_rone_ir_cfg *cfg, uint32_t sysclk_hz);
/* Run every robot's ticks up to and including world time t. */
void rim_run_until(rim_world *w, int64_t t);
/* Make robot i's registers the ones the driver's accesses reach (for
 * calls from the test, e.g. a send, which touches none). */
void rim_select(rim_world *w, unsigned i);

/* What robot i's emitters do now: the lit emitters (storage bits 0 and
 * the output enable active some of the time) and the share of each PWM
 * period they are lit, in PWM clocks of `*period`. */
uint8_t rim_lit(const rim_regs *m, uint32_t *lit_clocks, uint32_t *period);
/* How far light of this duty (0..1) carries, mm. */
double rim_reach_mm(double duty);
/* Receivers of robot i that see light now (the pins, inverted). */
uint8_t rim_seen(const rim_world *w, unsigned i);
/* Robot i's tick period in system clocks (0: its timer is not running). */
uint32_t rim_tick_clocks(const rim_regs *m);
unsigned rim_misuse_total(const rim_regs *m);

/* The driver's register accesses (TP_RONE_IR_RD / WR point here). */
uint32_t rim_rd(uint32_t addr);
void rim_wr(uint32_t addr, uint32_t v);

/* With TP_RONE_IR_MODEL_HOOKS (and this header included first), the
 * driver's accesses go to the selected robot's registers, and its send
 * calls rim_preempt at each of its pre-emption points (a test sets it to
 * run the tick there, as the timer interrupt would). */
extern void (*rim_preempt)(struct tp_rone_ir *ir, int where);
#ifdef TP_RONE_IR_MODEL_HOOKS
#define TP_RONE_IR_RD(addr) rim_rd((uint32_t)(addr))
#define TP_RONE_IR_WR(addr, v) rim_wr((uint32_t)(addr), (uint32_t)(v))
#define TP_RONE_IR_PREEMPT(ir, where) (rim_preempt != 0 ? rim_preempt((ir), (where)) : (void)0)
#endif

#endif
