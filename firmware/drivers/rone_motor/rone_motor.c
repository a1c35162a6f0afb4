/* rone_motor.c - the register layer of the r-one's motors and encoders
 * (rone_motor.h): set-up, the 1 ms tick, the stop. */
#include "rone_motor.h"

/* ---- register access ------------------------------------------------------
 * A build (the host test) may supply all four macros. */
#ifndef TP_RONE_MOTOR_RD
#define TP_RONE_MOTOR_RD(addr) (*(volatile uint32_t *)(uintptr_t)(addr))
#endif
#ifndef TP_RONE_MOTOR_WR
#define TP_RONE_MOTOR_WR(addr, v) (*(volatile uint32_t *)(uintptr_t)(addr) = (v))
#endif

#ifndef TP_RONE_MOTOR_LOCK
#if defined(__arm__)
static inline uint32_t rmr_lock(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask) : : "memory");
    return primask;
}
static inline void rmr_unlock(uint32_t primask)
{
    __asm__ volatile("msr primask, %0" : : "r"(primask) : "memory");
}
#define TP_RONE_MOTOR_LOCK() rmr_lock()
#define TP_RONE_MOTOR_UNLOCK(s) rmr_unlock(s)
#else
/* one context only (a host build without interrupts) */
#define TP_RONE_MOTOR_LOCK() 0u
#define TP_RONE_MOTOR_UNLOCK(s) ((void)(s))
#endif
#endif

#define RD(addr) TP_RONE_MOTOR_RD(addr)
#define WR(addr, v) TP_RONE_MOTOR_WR((addr), (uint32_t)(v))

#define GEN0 TP_RONE_PWM_GEN(0)
#define GEN1 TP_RONE_PWM_GEN(1)

/* ---- set-up ---------------------------------------------------------------- */

static void rmr_set_bits(uint32_t addr, uint32_t bits)
{
    WR(addr, RD(addr) | bits);
}

/* Pins to their peripheral: alternate function, digital enable. */
static void rmr_pins(uint32_t port, uint32_t bits)
{
    rmr_set_bits(port + TP_RONE_GPIO_AFSEL, bits);
    rmr_set_bits(port + TP_RONE_GPIO_DEN, bits);
}

/* Disabled while it is set up, so every write lands at once.  The
 * compares start inside 1..LOAD-1 like every compare written later: a
 * line switched from "off" to pulses runs on the compare in effect until
 * the counter's next zero, and that one must never be 0 or LOAD. */
static void rmr_gen_init(uint32_t gen)
{
    WR(gen + TP_RONE_PWM_X_CTL, 0);
    WR(gen + TP_RONE_PWM_X_LOAD, TP_RONE_PWM_LOAD);
    WR(gen + TP_RONE_PWM_X_CMPA, TP_RONE_PWM_LOAD - 1u);
    WR(gen + TP_RONE_PWM_X_CMPB, TP_RONE_PWM_LOAD - 1u);
    WR(gen + TP_RONE_PWM_X_GENA, TP_RONE_PWM_GEN_OFF);
    WR(gen + TP_RONE_PWM_X_GENB, TP_RONE_PWM_GEN_OFF);
    WR(gen + TP_RONE_PWM_X_CTL, TP_RONE_PWM_X_CTL_MODE | TP_RONE_PWM_X_CTL_ENABLE);
}

static void rmr_qei_init(uint32_t base, uint32_t swap)
{
    WR(base + TP_RONE_QEI_MAXPOS, 0xFFFFu);
    WR(base + TP_RONE_QEI_INTEN, 0);
    WR(base + TP_RONE_QEI_CTL, TP_RONE_QEI_CTL_ENABLE | TP_RONE_QEI_CTL_CAPMODE | swap);
}

void tp_rone_motor_init(tp_rone_motor *m)
{
    uint32_t rcc;

    tp_rone_motion_init(&m->motion);
    m->cmd = 0;
    m->cmd_kind = TP_RONE_MODE_VELOCITY;
    m->cmd_seq = 0;
    m->cmd_seen = 0;
    m->stopped = 0;
    m->ready = 0;
    m->ms = 0;
    m->stats.periods = 0;
    m->stats.commands = 0;
    m->stats.refused = 0;
    m->stats.stops = 0;

    /* The PWM runs from the system clock (RCC also holds the PLL's set-up:
     * written only if the divider is on).  A peripheral needs a few cycles
     * after its gate opens: the RCGC2 accesses between opening the PWM and
     * QEI gates and their first use give them (the GPIO ports come later). */
    rcc = RD(TP_RONE_SYSCTL_RCC);
    if (rcc & TP_RONE_RCC_USEPWMDIV)
        WR(TP_RONE_SYSCTL_RCC, rcc & ~TP_RONE_RCC_USEPWMDIV);
    rmr_set_bits(TP_RONE_SYSCTL_RCGC0, TP_RONE_RCGC0_PWM | TP_RONE_RCGC0_QEI0 | TP_RONE_RCGC0_QEI1);
    rmr_set_bits(TP_RONE_SYSCTL_RCGC2, TP_RONE_RCGC2_GPIO(1) | TP_RONE_RCGC2_GPIO(2) |
                                           TP_RONE_RCGC2_GPIO(4) | TP_RONE_RCGC2_GPIO(5) |
                                           TP_RONE_RCGC2_GPIO(6));

    /* generators first (every line low), then the pins */
    rmr_gen_init(GEN0);
    rmr_gen_init(GEN1);
    WR(TP_RONE_PWM_BASE + TP_RONE_PWM_SYNC, 0x3u); /* both counters from 0 together */
    rmr_set_bits(TP_RONE_PWM_BASE + TP_RONE_PWM_ENABLE, 0xFu);
    rmr_pins(TP_RONE_GPIOF, 1u << 0);               /* PWM0 */
    rmr_pins(TP_RONE_GPIOG, 1u << 1);               /* PWM1 */
    rmr_pins(TP_RONE_GPIOB, (1u << 0) | (1u << 1)); /* PWM2, PWM3 */

    rmr_qei_init(TP_RONE_QEI0_BASE, TP_RONE_QEI_CTL_SWAP);
    rmr_qei_init(TP_RONE_QEI1_BASE, 0);
    rmr_pins(TP_RONE_GPIOC, (1u << 4) | (1u << 6)); /* PhA0, PhB0 */
    rmr_pins(TP_RONE_GPIOE, (1u << 2) | (1u << 3)); /* PhB1, PhA1 */

    m->pos[0] = (uint16_t)RD(TP_RONE_QEI0_BASE + TP_RONE_QEI_POS);
    m->pos[1] = (uint16_t)RD(TP_RONE_QEI1_BASE + TP_RONE_QEI_POS);
    m->ready = 1;
}

/* ---- the lines ------------------------------------------------------------- */

/* One line: a centred pulse of `width` counts, or none. */
static void rmr_line(uint32_t cmp, uint32_t act, uint32_t pulse, uint32_t width)
{
    uint32_t half = width / 2u; /* the high time is 2 (LOAD - CMP) */
    if (half == 0) {
        WR(act, TP_RONE_PWM_GEN_OFF);
        return;
    }
    WR(cmp, TP_RONE_PWM_LOAD - half);
    WR(act, pulse);
}

static void rmr_lines_off(void)
{
    WR(GEN0 + TP_RONE_PWM_X_GENA, TP_RONE_PWM_GEN_OFF);
    WR(GEN0 + TP_RONE_PWM_X_GENB, TP_RONE_PWM_GEN_OFF);
    WR(GEN1 + TP_RONE_PWM_X_GENA, TP_RONE_PWM_GEN_OFF);
    WR(GEN1 + TP_RONE_PWM_X_GENB, TP_RONE_PWM_GEN_OFF);
}

void tp_rone_motor_stop(tp_rone_motor *m)
{
    uint32_t s;
    m->stopped = 1; /* first: a period under way writes nothing after this */
    m->stats.stops++;
    if (!m->ready)
        return; /* nothing driven yet (and the PWM may not be clocked) */
    s = TP_RONE_MOTOR_LOCK();
    rmr_lines_off();
    TP_RONE_MOTOR_UNLOCK(s);
}

void tp_rone_motor_resume(tp_rone_motor *m)
{
    m->stopped = 0;
}

/* ---- the period ------------------------------------------------------------ */

static int32_t rmr_s16(uint32_t v)
{
    int32_t x = (int32_t)(v & 0xFFFFu);
    return x >= 32768 ? x - 65536 : x;
}

static void rmr_period(tp_rone_motor *m)
{
    tp_rone_lines out[2];
    uint16_t l = (uint16_t)RD(TP_RONE_QEI0_BASE + TP_RONE_QEI_POS);
    uint16_t r = (uint16_t)RD(TP_RONE_QEI1_BASE + TP_RONE_QEI_POS);
    int32_t dl = tp_rone_enc_delta(l, m->pos[0]), dr = tp_rone_enc_delta(r, m->pos[1]);
    uint8_t seq = m->cmd_seq;
    uint32_t s;

    m->pos[0] = l;
    m->pos[1] = r;
    m->stats.periods++;
    if (m->stopped) {
        tp_rone_motion_halt(&m->motion);
        m->cmd_seen = seq; /* what came before the stop is void */
    } else if (seq != m->cmd_seen) {
        uint32_t c = m->cmd; /* written before the sequence: whole */
        uint8_t kind = m->cmd_kind;
        m->cmd_seen = seq;
        if (kind == TP_RONE_MODE_BRAKE)
            tp_rone_motion_brake(&m->motion);
        else if (kind == TP_RONE_MODE_DUTY)
            tp_rone_motion_duty(&m->motion, rmr_s16(c), rmr_s16(c >> 16));
        else
            tp_rone_motion_goal(&m->motion, rmr_s16(c), rmr_s16(c >> 16));
    }
    tp_rone_motion_step(&m->motion, dl, dr, out);

    s = TP_RONE_MOTOR_LOCK();
    if (!m->stopped) { /* a stop since the test above has written its zeros */
        rmr_line(GEN0 + TP_RONE_PWM_X_CMPA, GEN0 + TP_RONE_PWM_X_GENA, TP_RONE_PWM_GENA_PULSE,
                 out[TP_RONE_LEFT].fwd);
        rmr_line(GEN0 + TP_RONE_PWM_X_CMPB, GEN0 + TP_RONE_PWM_X_GENB, TP_RONE_PWM_GENB_PULSE,
                 out[TP_RONE_LEFT].rev);
        rmr_line(GEN1 + TP_RONE_PWM_X_CMPA, GEN1 + TP_RONE_PWM_X_GENA, TP_RONE_PWM_GENA_PULSE,
                 out[TP_RONE_RIGHT].fwd);
        rmr_line(GEN1 + TP_RONE_PWM_X_CMPB, GEN1 + TP_RONE_PWM_X_GENB, TP_RONE_PWM_GENB_PULSE,
                 out[TP_RONE_RIGHT].rev);
    } else {
        rmr_lines_off();
    }
    TP_RONE_MOTOR_UNLOCK(s);
}

void tp_rone_motor_tick(tp_rone_motor *m)
{
    if (!m->ready)
        return;
    if (++m->ms < TP_RONE_PERIOD_MS)
        return;
    m->ms = 0;
    rmr_period(m);
}

/* ---- commands and reads (main loop) ------------------------------------------ */

static int32_t rmr_limit(int32_t v, int32_t lim)
{
    return v < -lim ? -lim : v > lim ? lim : v;
}

static int rmr_command(tp_rone_motor *m, uint8_t kind, int32_t left, int32_t right)
{
    if (m->stopped) {
        m->stats.refused++;
        return -1;
    }
    m->cmd = ((uint32_t)left & 0xFFFFu) | (((uint32_t)right & 0xFFFFu) << 16);
    m->cmd_kind = kind;
    m->cmd_seq = (uint8_t)(m->cmd_seq + 1u); /* last: the tick takes the command whole */
    m->stats.commands++;
    return 0;
}

int tp_rone_motor_wheels(tp_rone_motor *m, int32_t left_mms, int32_t right_mms)
{
    return rmr_command(m, TP_RONE_MODE_VELOCITY, rmr_limit(left_mms, TP_RONE_WHEEL_MAX),
                       rmr_limit(right_mms, TP_RONE_WHEEL_MAX));
}

int tp_rone_motor_velocity(tp_rone_motor *m, int32_t tv_mms, int32_t rv_mrads)
{
    int32_t l, r;
    tp_rone_mix(tv_mms, rv_mrads, &l, &r);
    return tp_rone_motor_wheels(m, l, r);
}

int tp_rone_motor_brake(tp_rone_motor *m)
{
    return rmr_command(m, TP_RONE_MODE_BRAKE, 0, 0);
}

int tp_rone_motor_duty(tp_rone_motor *m, int32_t left, int32_t right)
{
    return rmr_command(m, TP_RONE_MODE_DUTY, rmr_limit(left, TP_RONE_DUTY_FULL),
                       rmr_limit(right, TP_RONE_DUTY_FULL));
}

void tp_rone_motor_pose(tp_rone_motor *m, tp_rone_pose *p)
{
    tp_rone_odom o;
    uint32_t s = TP_RONE_MOTOR_LOCK();
    o = m->motion.odom;
    TP_RONE_MOTOR_UNLOCK(s);
    tp_rone_odom_pose(&o, p);
}

void tp_rone_motor_heading(tp_rone_motor *m, tp_rone_pose *p)
{
    uint32_t s = TP_RONE_MOTOR_LOCK();
    p->theta_mrad = tp_rone_odom_theta_mrad(&m->motion.odom);
    p->odometer_mm = m->motion.odom.odo_mm;
    TP_RONE_MOTOR_UNLOCK(s);
    p->x_mm = 0;
    p->y_mm = 0;
}

void tp_rone_motor_pose_reset(tp_rone_motor *m)
{
    uint32_t s = TP_RONE_MOTOR_LOCK();
    uint32_t odo = m->motion.odom.odo_mm, rem = m->motion.odom.odo_rem;
    tp_rone_odom_init(&m->motion.odom);
    m->motion.odom.odo_mm = odo;
    m->motion.odom.odo_rem = rem;
    TP_RONE_MOTOR_UNLOCK(s);
}

void tp_rone_motor_speeds(tp_rone_motor *m, int32_t *left, int32_t *right)
{
    uint32_t s = TP_RONE_MOTOR_LOCK();
    *left = m->motion.wheel[TP_RONE_LEFT].speed;
    *right = m->motion.wheel[TP_RONE_RIGHT].speed;
    TP_RONE_MOTOR_UNLOCK(s);
}
