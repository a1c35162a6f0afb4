/* test_rone_motor.c - the r-one's motor driver (firmware/drivers/rone_motor):
 * its arithmetic exactly, its registers against the register model
 * (rone_motor_model.c), and the closed loop through a model robot
 * (rone_robot_model.c).
 *
 * The driver is built with TP_RONE_MOTOR_MODEL_HOOKS: its register
 * accesses go to the model, its masking to tp_rmm_lock/unlock below.  The
 * simulated processor: SysTick calls the tick once per simulated
 * millisecond; an "interrupt" (a stop from any context) is raised before a
 * chosen register access and taken at once when nothing is masked, else
 * when the mask is lifted.  Every bound below is stated where it is
 * checked, with the reason for its size. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rone_motion.h"
#include "rone_motor.h"
#include "rone_motor_model.h"
#include "rone_robot_model.h"

#define PI 3.14159265358979323846
#define CLOCKS_PER_MS 50000u
#define SUBSTEPS 4

/* ---- the world: registers, robot, driver ----------------------------------- */

typedef struct world {
    tp_rone_model regs;
    tp_robot bot;
    tp_rone_motor mot;
    long ms;
} world;

static world W;

/* ---- the simulated processor ---------------------------------------------- */

static unsigned g_depth;         /* mask nesting */
static unsigned long g_irq_at;   /* raise the interrupt at this access (0: none) */
static void (*g_irq)(void);      /* what it runs */
static int g_in_irq;
static int g_irq_runs;
static void (*g_observe)(void);  /* called at every unmasked access */

static void take_irq(void)
{
    void (*fn)(void) = g_irq;
    g_irq = NULL;
    g_irq_at = 0;
    g_in_irq = 1;
    g_irq_runs++;
    fn();
    g_in_irq = 0;
}

/* An interrupt due may also be taken right before the mask takes hold. */
uint32_t tp_rmm_lock(void)
{
    if (g_depth == 0 && g_irq != NULL && g_irq_at != 0 && W.regs.accesses + 1 >= g_irq_at && !g_in_irq)
        take_irq();
    g_depth++;
    return 0;
}

void tp_rmm_unlock(uint32_t state)
{
    (void)state;
    g_depth--;
    if (g_depth == 0 && g_irq != NULL && g_irq_at != 0 && !g_in_irq)
        take_irq(); /* held pending while masked */
}

/* Before every register access (the model's hook). */
static void on_access(void *ctx, int write, uint32_t addr)
{
    (void)ctx;
    (void)write;
    (void)addr;
    if (g_depth == 0 && g_observe != NULL)
        g_observe();
    if (g_irq != NULL && g_irq_at != 0 && W.regs.accesses + 1 >= g_irq_at && g_depth == 0 && !g_in_irq)
        take_irq();
}

/* ---- the world's set-up and its clock ---------------------------------------- */

/* What the other drivers of the board left in the shared registers. */
#define OTHER_ENABLE 0x10u /* PWM4: the IR carrier */
#define OTHER_GEN2_LOAD 658u
#define OTHER_GEN2_CMPA 329u
#define OTHER_GEN2_GENA 0xB0u
#define OTHER_GEN2_T 300u /* its counter, running */
#define OTHER_GPIOB 0xDCu /* PB2..PB4, PB6, PB7 */
#define OTHER_GPIOC 0x2Fu /* PC0..PC3, PC5 */
#define OTHER_GPIOE 0x03u /* PE0, PE1 */
#define OTHER_GPIOF 0x0Eu /* PF1..PF3 */
#define OTHER_GPIOG 0x01u /* PG0 */
#define OTHER_RCC_PWMDIV (0x7u << 17)

static void world_init(world *w)
{
    memset(w, 0, sizeof *w);
    tp_rmm_reset(&w->regs);
    /* another driver's state in shared registers, to be left alone */
    w->regs.rcc |= (1u << 20) | OTHER_RCC_PWMDIV; /* a PWM divider set: must go */
    w->regs.rcgc0 = 1u << 16;                      /* some other gate */
    w->regs.rcgc2 = 1u << 0;                       /* GPIO A */
    w->regs.pwm_enable = OTHER_ENABLE;
    w->regs.gen[2].ctl = 0x3u;
    w->regs.gen[2].load = OTHER_GEN2_LOAD;
    w->regs.gen[2].cmpa = OTHER_GEN2_CMPA;
    w->regs.gen[2].gena = OTHER_GEN2_GENA;
    w->regs.gen[2].dirty = 1;
    w->regs.gen[2].t = OTHER_GEN2_T;
    w->regs.gpio[1].afsel = w->regs.gpio[1].den = OTHER_GPIOB;
    w->regs.gpio[2].afsel = w->regs.gpio[2].den = OTHER_GPIOC;
    w->regs.gpio[4].afsel = w->regs.gpio[4].den = OTHER_GPIOE;
    w->regs.gpio[5].den = OTHER_GPIOF;
    w->regs.gpio[6].den = OTHER_GPIOG;
    w->regs.on_access = on_access;
    w->regs.access_ctx = &w->regs;
    tp_rmm_attach(&w->regs);
    tp_robot_default(&w->bot, &w->regs);
    g_depth = 0;
    g_irq = NULL;
    g_irq_at = 0;
    g_irq_runs = 0;
    g_observe = NULL;
}

static void world_start(world *w)
{
    world_init(w);
    tp_rone_motor_init(&w->mot);
}

/* One millisecond: the robot moves, the PWM runs, SysTick ticks. */
static void world_ms(world *w)
{
    for (int i = 0; i < SUBSTEPS; i++)
        tp_robot_step(&w->bot, 0.001 / SUBSTEPS);
    tp_rmm_run(&w->regs, CLOCKS_PER_MS);
    tp_rone_motor_tick(&w->mot);
    w->ms++;
}

static void world_run(world *w, long ms)
{
    while (ms-- > 0)
        world_ms(w);
}

static double wrap_pi(double a)
{
    while (a > PI)
        a -= 2 * PI;
    while (a <= -PI)
        a += 2 * PI;
    return a;
}

/* ==== the arithmetic, exactly ================================================= */

static void test_drive_law(void)
{
    tp_rone_lines l;
    /* (duty, forward width, reverse width): widths = (1000 - |d|) * 2272 / 1000
     * for the braking line, 2249 (99 %) for the other, 0 / 0 at 0 */
    static const struct { int32_t d; uint16_t fwd, rev; } v[] = {
        {0, 0, 0},          {1000, 0, 2249},    {-1000, 2249, 0},   {500, 1136, 2249},
        {-500, 2249, 1136}, {250, 1704, 2249},  {999, 2, 2249},     {11, 2247, 2249},
        {10, 2249, 2249},   {1, 2249, 2249},    {-1, 2249, 2249},   {5000, 0, 2249},
        {-5000, 2249, 0},   {INT32_MIN, 2249, 0}};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        tp_rone_drive_law(v[i].d, &l);
        CHECK_EQ(l.fwd, v[i].fwd);
        CHECK_EQ(l.rev, v[i].rev);
    }
    tp_rone_drive_brake(&l);
    CHECK_EQ(l.fwd, 2249);
    CHECK_EQ(l.rev, 2249);
    CHECK_EQ(TP_RONE_PWM_WIDTH_MAX, 2249);
}

static void test_enc_delta(void)
{
    CHECK_EQ(tp_rone_enc_delta(0, 0xFFFF), 1);
    CHECK_EQ(tp_rone_enc_delta(0xFFFF, 0), -1);
    CHECK_EQ(tp_rone_enc_delta(5, 0xFFF0), 21);
    CHECK_EQ(tp_rone_enc_delta(0xFFF0, 5), -21);
    CHECK_EQ(tp_rone_enc_delta(0x7FFF, 0), 32767);
    CHECK_EQ(tp_rone_enc_delta(0x8000, 0), -32768);
    CHECK_EQ(tp_rone_enc_delta(1234, 1234), 0);
    /* any pair: the result is the difference modulo 2^16 in -32768..32767 */
    for (uint32_t a = 0; a < 65536; a += 251)
        for (uint32_t b = 0; b < 65536; b += 257) {
            int32_t d = tp_rone_enc_delta((uint16_t)a, (uint16_t)b);
            CHECK(d >= -32768 && d <= 32767);
            CHECK((uint16_t)(b + (uint32_t)d) == (uint16_t)a);
        }
}

static void test_speed(void)
{
    /* counts in 16 ms * 62.5 um = counts * 3.90625 mm/s, rounded */
    CHECK_EQ(tp_rone_speed_mms(0), 0);
    CHECK_EQ(tp_rone_speed_mms(1), 4);
    CHECK_EQ(tp_rone_speed_mms(-1), -4);
    CHECK_EQ(tp_rone_speed_mms(13), 51);   /* 50.78 */
    CHECK_EQ(tp_rone_speed_mms(-13), -51);
    CHECK_EQ(tp_rone_speed_mms(77), 301);  /* 300.78 */
    CHECK_EQ(tp_rone_speed_mms(64), 250);
    CHECK_EQ(tp_rone_speed_mms(32767), 127996);
    CHECK_EQ(tp_rone_speed_mms(-32768), -128000);
}

static void test_trig(void)
{
    int worst = 0;
    for (uint32_t b = 0; b < 65536; b++) {
        double a = b * 2 * PI / 65536.0;
        int es = abs(tp_rone_sin_q15((uint16_t)b) - (int)lround(32768.0 * sin(a)));
        int ec = abs(tp_rone_cos_q15((uint16_t)b) - (int)lround(32768.0 * cos(a)));
        worst = es > worst ? es : worst;
        worst = ec > worst ? ec : worst;
    }
    /* linear interpolation over 1/256 of a turn: at most (2 pi / 256)^2 / 8
     * = 7.5e-5 of full scale (2.5 in Q15), plus the table's rounding */
    CHECK(worst <= 3);
    CHECK_EQ(tp_rone_sin_q15(0), 0);
    CHECK_EQ(tp_rone_sin_q15(16384), 32768);
    CHECK_EQ(tp_rone_sin_q15(32768), 0);
    CHECK_EQ(tp_rone_sin_q15(49152), -32768);
    CHECK_EQ(tp_rone_cos_q15(0), 32768);
    /* urad -> binary angle */
    CHECK_EQ(tp_rone_bam(0), 0);
    CHECK_EQ(tp_rone_bam(1570796), 16384);
    CHECK_EQ(tp_rone_bam(3141593), 32768);
    CHECK_EQ(tp_rone_bam(6283185), 0);     /* a whole turn */
    CHECK_EQ(tp_rone_bam(6283185 + 1570796), 16384);
    CHECK_EQ(tp_rone_bam(96), 1);           /* one unit is 95.9 urad */
}

static void test_odom_exact(void)
{
    tp_rone_odom o;
    tp_rone_pose p;
    int i;
    /* straight ahead: 1000 x 10 counts x 62.5 um = 625 mm, exactly */
    tp_rone_odom_init(&o);
    for (i = 0; i < 1000; i++)
        tp_rone_odom_step(&o, 10, 10);
    tp_rone_odom_pose(&o, &p);
    CHECK_EQ(p.x_mm, 625);
    CHECK_EQ(p.y_mm, 0);
    CHECK_EQ(p.theta_mrad, 0);
    CHECK_EQ(p.odometer_mm, 625);
    CHECK_EQ(o.x, (int64_t)625000 << 17);
    /* backwards the same way */
    for (i = 0; i < 2000; i++)
        tp_rone_odom_step(&o, -10, -10);
    tp_rone_odom_pose(&o, &p);
    CHECK_EQ(p.x_mm, -625);
    CHECK_EQ(p.odometer_mm, 1875);
    /* turning in place: no travel; the heading is the count difference
     * times 31250/39 urad, with nothing lost to rounding */
    tp_rone_odom_init(&o);
    for (i = 0; i < 1000; i++)
        tp_rone_odom_step(&o, -3, 3);
    CHECK_EQ(o.x, 0);
    CHECK_EQ(o.y, 0);
    CHECK_EQ(o.odo_mm, 0);
    CHECK_EQ(o.theta, (int32_t)(((int64_t)6000 * 31250 / 39) % 6283185));
    /* a whole turn back and forth returns to exactly 0 */
    for (i = 0; i < 1000; i++)
        tp_rone_odom_step(&o, 3, -3);
    CHECK_EQ(o.theta, 0);
    CHECK_EQ(o.theta_rem, 0);
}

static void test_odom_midpoint(void)
{
    tp_rone_odom o;
    /* one step, left still, right 100 counts: d = 3.125 mm, dtheta =
     * 100 * 62.5 um / 78 mm = 80.128 mrad, the travel along half of it:
     * y = 3.125 sin(40.064 mrad) = 125.17 um (0 along the old heading,
     * 250.2 along the new) */
    tp_rone_odom_init(&o);
    tp_rone_odom_step(&o, 0, 100);
    {
        double x = (double)o.x / 131072.0, y = (double)o.y / 131072.0;
        double th = 100 * 62.5 / 78000.0;
        CHECK(fabs(y - 3125.0 * sin(th / 2)) < 0.5);
        CHECK(fabs(x - 3125.0 * cos(th / 2)) < 0.5);
        CHECK_EQ(o.theta, 80128); /* 100 * 31250 / 39 = 80128.2 */
    }
}

/* An arc against the closed form: the error of integer odometry over
 * a quarter circle of radius 195 mm and a whole circle. */
static void test_odom_arc(void)
{
    tp_rone_odom o;
    tp_rone_pose p;
    /* dl = 8, dr = 12 per step: R = base (dl + dr) / 2 / (dr - dl) = 195 mm,
     * dtheta = 4 * 62.5 / 78000 rad per step */
    double dth = 4 * 62.5 / 78000.0, R = 78.0 * 10.0 / 4.0;
    int n = (int)lround(2 * PI / dth); /* about a whole circle */
    tp_rone_odom_init(&o);
    for (int i = 1; i <= n; i++) {
        tp_rone_odom_step(&o, 8, 12);
        if (i % 61 == 0 || i == n) {
            double th = i * dth, cx = R * sin(th), cy = R * (1 - cos(th));
            double x = (double)o.x / 131072.0 / 1000.0, y = (double)o.y / 131072.0 / 1000.0;
            /* the midpoint rule's chord error is about R dth^2/24 per step: 1e-5 mm */
            CHECK(fabs(x - cx) < 0.02);
            CHECK(fabs(y - cy) < 0.02);
        }
    }
    tp_rone_odom_pose(&o, &p);
    CHECK(abs(p.x_mm) <= 1 && abs(p.y_mm) <= 1); /* back where it started */
    CHECK_EQ(p.odometer_mm, (uint32_t)(n * 10 * 62.5 / 1000.0));
}

static void test_mix(void)
{
    int32_t l, r;
    tp_rone_mix(100, 1000, &l, &r); /* 1000 mrad/s x 39 mm = 39 mm/s */
    CHECK_EQ(l, 61);
    CHECK_EQ(r, 139);
    tp_rone_mix(100, -1000, &l, &r);
    CHECK_EQ(l, 139);
    CHECK_EQ(r, 61);
    tp_rone_mix(0, 13, &l, &r); /* 0.507 rounds to 1 */
    CHECK_EQ(l, -1);
    CHECK_EQ(r, 1);
    tp_rone_mix(300, 1000, &l, &r); /* each wheel limited on its own */
    CHECK_EQ(l, 261);
    CHECK_EQ(r, 300);
    tp_rone_mix(-1000000, 0, &l, &r);
    CHECK_EQ(l, -300);
    CHECK_EQ(r, -300);
    tp_rone_mix(0, INT32_MAX, &l, &r);
    CHECK_EQ(l, -300);
    CHECK_EQ(r, 300);
}

/* The controller's first periods, computed by hand from the law in
 * rone_motion.h. */
static void test_controller_vectors(void)
{
    tp_rone_wheel w;
    memset(&w, 0, sizeof w);
    w.goal = 100;
    /* set 16, v 0, e 16: ff 360 + 16*220/100 = 395; I = 640;
     * u = 395 + (80*16 - 0 + 640) / 10 = 587 */
    CHECK_EQ(tp_rone_wheel_step(&w, 0), 587);
    CHECK_EQ(w.set, 16);
    CHECK_EQ(w.integ, 640);
    /* 3 counts: v = 11.7 -> 12; set 32, e 20, dv 12: ff 360 + 70 = 430;
     * I = 1440; u = 430 + (1600 - 180 + 1440) / 10 = 716 */
    CHECK_EQ(tp_rone_wheel_step(&w, 3), 716);
    CHECK_EQ(w.speed, 12);
    CHECK_EQ(w.integ, 1440);
    /* backwards: the feed-forward's sign follows the set point */
    memset(&w, 0, sizeof w);
    w.goal = -100;
    CHECK_EQ(tp_rone_wheel_step(&w, 0), -587);
    /* the ramp: 16 mm/s per period, then exactly the goal */
    memset(&w, 0, sizeof w);
    w.goal = 40;
    tp_rone_wheel_step(&w, 0);
    CHECK_EQ(w.set, 16);
    tp_rone_wheel_step(&w, 0);
    CHECK_EQ(w.set, 32);
    tp_rone_wheel_step(&w, 0);
    CHECK_EQ(w.set, 40);
    /* goal 0: the set point ramps to 0, then duty 0 and the integral clear */
    w.goal = 0;
    CHECK(tp_rone_wheel_step(&w, 10) != 0); /* set 24 */
    CHECK(tp_rone_wheel_step(&w, 10) != 0); /* set 8 */
    CHECK_EQ(tp_rone_wheel_step(&w, 10), 0);
    CHECK_EQ(w.integ, 0);
    CHECK_EQ(w.set, 0);
}

/* A wheel that does not move: the output clamps at 1000 and the integral
 * stops growing once it does (it would reach its own limit otherwise). */
static void test_controller_windup(void)
{
    tp_rone_wheel w;
    int32_t u = 0, integ_at_clamp = -1;
    memset(&w, 0, sizeof w);
    w.goal = 300;
    for (int i = 0; i < 200; i++) {
        u = tp_rone_wheel_step(&w, 0);
        CHECK(u <= 1000);
        if (u == 1000 && integ_at_clamp < 0)
            integ_at_clamp = w.integ;
    }
    CHECK_EQ(u, 1000);
    CHECK(integ_at_clamp >= 0);
    CHECK(w.integ <= integ_at_clamp + TP_RONE_KI * 300); /* at most one more period's worth */
    CHECK(w.integ < TP_RONE_INTEG_MAX);
    /* the goal drops to 0 while stuck: the output leaves the clamp as
     * soon as the set point is down (19 periods), not after the integral
     * unwinds */
    w.goal = 0;
    for (int i = 0; i < 19; i++)
        u = tp_rone_wheel_step(&w, 0);
    CHECK_EQ(u, 0);
}

static void test_motion_timeout(void)
{
    tp_rone_motion m;
    tp_rone_lines out[2];
    tp_rone_motion_init(&m);
    tp_rone_motion_goal(&m, 100, 100);
    for (unsigned i = 1; i < TP_RONE_TIMEOUT_PERIODS; i++) {
        tp_rone_motion_step(&m, 5, 5, out);
        CHECK(out[0].rev != 0 && out[1].rev != 0);
    }
    tp_rone_motion_step(&m, 5, 5, out); /* the 120th period: 1.92 s */
    CHECK_EQ(out[0].fwd, 0);
    CHECK_EQ(out[0].rev, 0);
    CHECK_EQ(out[1].fwd, 0);
    CHECK_EQ(out[1].rev, 0);
    CHECK_EQ(m.timeouts, 1);
    CHECK_EQ(m.wheel[0].goal, 0);
    /* a command in time holds it */
    tp_rone_motion_goal(&m, 100, 100);
    for (int k = 0; k < 5; k++) {
        for (int i = 0; i < 100; i++)
            tp_rone_motion_step(&m, 5, 5, out);
        tp_rone_motion_goal(&m, 100, 100);
    }
    tp_rone_motion_step(&m, 5, 5, out);
    CHECK(out[0].rev != 0);
    CHECK_EQ(m.timeouts, 1);
    /* brake and duty time out too; a zero command running out is not counted */
    tp_rone_motion_brake(&m);
    for (unsigned i = 0; i < TP_RONE_TIMEOUT_PERIODS; i++)
        tp_rone_motion_step(&m, 0, 0, out);
    CHECK_EQ(out[0].fwd, 0);
    CHECK_EQ(m.timeouts, 2);
    tp_rone_motion_goal(&m, 0, 0);
    for (unsigned i = 0; i < TP_RONE_TIMEOUT_PERIODS; i++)
        tp_rone_motion_step(&m, 0, 0, out);
    CHECK_EQ(m.timeouts, 2);
}


/* ==== the registers, against the model ======================================= */

static void test_init_registers(void)
{
    world_start(&W);
    CHECK_EQ(tp_rmm_misuse_total(&W.regs), 0);
    /* PWM clock = system clock: USEPWMDIV cleared, the rest of RCC kept */
    CHECK_EQ(W.regs.rcc & (1u << 20), 0);
    CHECK_EQ(W.regs.rcc & OTHER_RCC_PWMDIV, OTHER_RCC_PWMDIV);
    CHECK_EQ(W.regs.rcc & ~((1u << 20) | OTHER_RCC_PWMDIV), 0x078E3AD1u & ~((1u << 20) | OTHER_RCC_PWMDIV));
    /* gates: PWM, QEI0, QEI1; GPIO B, C, E, F, G; the others' kept */
    CHECK_EQ(W.regs.rcgc0, (1u << 20) | (1u << 8) | (1u << 9) | (1u << 16));
    CHECK_EQ(W.regs.rcgc2, 0x77u);
    /* generators 0 and 1: up/down, 22 kHz, every line low */
    for (int g = 0; g < 2; g++) {
        CHECK_EQ(W.regs.gen[g].ctl, 0x3u);
        CHECK_EQ(W.regs.gen[g].load, 1136);
        CHECK_EQ(tp_rmm_period(&W.regs, g), 2272); /* 50 MHz / 2272 = 22.007 kHz */
    }
    for (int n = 0; n < 4; n++)
        CHECK_EQ(tp_rmm_high(&W.regs, n), 0);
    for (int g = 0; g < 2; g++) { /* compares parked inside 1..LOAD-1 */
        CHECK_EQ(W.regs.gen[g].cmpa, 1135);
        CHECK_EQ(W.regs.gen[g].cmpb, 1135);
    }
    /* outputs 0..3 enabled, the IR carrier's untouched; generator 2 untouched */
    CHECK_EQ(W.regs.pwm_enable, 0xFu | OTHER_ENABLE);
    CHECK_EQ(W.regs.pwm_invert, 0);
    CHECK_EQ(W.regs.gen[2].ctl, 0x3u);
    CHECK_EQ(W.regs.gen[2].load, OTHER_GEN2_LOAD);
    CHECK_EQ(W.regs.gen[2].cmpa, OTHER_GEN2_CMPA);
    CHECK_EQ(W.regs.gen[2].gena, OTHER_GEN2_GENA);
    CHECK_EQ(W.regs.gen[2].t, OTHER_GEN2_T); /* not restarted by the sync */
    /* pins: PF0, PG1, PB0, PB1 (PWM), PC4, PC6, PE2, PE3 (QEI): function
     * and digital enable; every other pin as the others left it */
    CHECK_EQ(W.regs.gpio[5].afsel, 0x01u);
    CHECK_EQ(W.regs.gpio[5].den, 0x01u | OTHER_GPIOF);
    CHECK_EQ(W.regs.gpio[6].afsel, 0x02u);
    CHECK_EQ(W.regs.gpio[6].den, 0x02u | OTHER_GPIOG);
    CHECK_EQ(W.regs.gpio[1].afsel, 0x03u | OTHER_GPIOB);
    CHECK_EQ(W.regs.gpio[1].den, 0x03u | OTHER_GPIOB);
    CHECK_EQ(W.regs.gpio[2].afsel, 0x50u | OTHER_GPIOC);
    CHECK_EQ(W.regs.gpio[2].den, 0x50u | OTHER_GPIOC);
    CHECK_EQ(W.regs.gpio[4].afsel, 0x0Cu | OTHER_GPIOE);
    CHECK_EQ(W.regs.gpio[4].den, 0x0Cu | OTHER_GPIOE);
    CHECK_EQ(W.regs.gpio[0].afsel | W.regs.gpio[3].afsel, 0);
    /* QEI0: enabled, x4, swapped; QEI1: the same unswapped; 16 bits; no interrupts */
    CHECK_EQ(W.regs.qei[0].ctl, 0x01u | 0x02u | 0x08u);
    CHECK_EQ(W.regs.qei[1].ctl, 0x01u | 0x08u);
    CHECK_EQ(W.regs.qei[0].maxpos, 0xFFFFu);
    CHECK_EQ(W.regs.qei[1].maxpos, 0xFFFFu);
    CHECK_EQ(W.regs.qei[0].inten | W.regs.qei[1].inten, 0);
    CHECK_EQ(W.mot.ready, 1);
}

/* The model finds what a careless driver would do. */
static void test_model_flags_misuse(void)
{
    tp_rone_model *m = &W.regs;
    uint32_t g0 = TP_RONE_PWM_GEN(0);
    world_init(&W);
    m->quiet = 1;
    /* a PWM register with its clock gated, and right after opening it */
    tp_rmm_wr(g0 + 0x10u, 1136);
    CHECK_EQ(m->misuse[TP_RMM_CLOCK], 1);
    tp_rmm_wr(0x400FE100u, 1u << 20);
    tp_rmm_wr(g0 + 0x10u, 1136);
    CHECK_EQ(m->misuse[TP_RMM_CLOCK], 2);
    tp_rmm_wr(g0 + 0x10u, 1136); /* one access later: running */
    CHECK_EQ(m->misuse[TP_RMM_CLOCK], 2);
    /* up/down generator, pulse actions on A */
    tp_rmm_wr(g0 + 0x20u, (3u << 4) | (2u << 6));
    tp_rmm_wr(g0 + 0x00u, 0x3u);
    tp_rmm_wr(0x40028008u, 0x1u);
    /* a compare above LOAD: flagged, and never matches */
    tp_rmm_wr(g0 + 0x18u, 1137);
    CHECK_EQ(m->misuse[TP_RMM_CMP_ABOVE], 1);
    tp_rmm_run(m, 3000);
    CHECK_EQ(tp_rmm_high(m, 0), 0);
    /* the compare at LOAD, a "zero width": flagged, and the model shows
     * the hazard: the output goes high at the turning point and stays */
    tp_rmm_wr(g0 + 0x18u, 1136);
    tp_rmm_run(m, 3000);
    CHECK_EQ(tp_rmm_high(m, 0), 2272);
    CHECK(m->misuse[TP_RMM_CMP_EDGE] >= 1);
    /* a sound compare: 2 (LOAD - CMP) high, centred */
    tp_rmm_wr(g0 + 0x18u, 1000);
    CHECK_EQ(tp_rmm_high(m, 0), 2272); /* not yet: it waits for the zero */
    tp_rmm_run(m, 2272);
    CHECK_EQ(tp_rmm_high(m, 0), 272);
    /* the output disabled: its pin is low */
    tp_rmm_wr(0x40028008u, 0x0u);
    CHECK_EQ(tp_rmm_high(m, 0), 0);
    /* a read-only register, a hole, a bad LOAD */
    tp_rmm_wr(g0 + 0x14u, 5);
    CHECK_EQ(m->misuse[TP_RMM_READONLY], 1);
    tp_rmm_wr(0x40028038u, 5);
    CHECK_EQ(m->misuse[TP_RMM_OFFSET], 1);
    tp_rmm_wr(g0 + 0x10u, 0x10000u);
    CHECK_EQ(m->misuse[TP_RMM_LOAD], 1);
    /* A and B events at one count, opposite levels */
    tp_rmm_wr(g0 + 0x00u, 0x0u); /* disabled: writes land at once */
    tp_rmm_wr(g0 + 0x10u, 1136);
    tp_rmm_wr(g0 + 0x18u, 500);
    tp_rmm_wr(g0 + 0x1Cu, 500);
    tp_rmm_wr(g0 + 0x20u, (3u << 4) | (2u << 8));
    tp_rmm_wr(g0 + 0x00u, 0x3u);
    (void)tp_rmm_high(m, 0);
    CHECK(m->misuse[TP_RMM_EVENTS] >= 1);
    /* count-down mode: a period of LOAD + 1 */
    tp_rmm_wr(g0 + 0x00u, 0x1u);
    CHECK_EQ(tp_rmm_period(m, 0), 1137);
    /* QEI: interrupts and modes flagged */
    tp_rmm_wr(0x400FE100u, (1u << 20) | (1u << 8) | (1u << 9));
    (void)tp_rmm_rd(0x400FE100u);
    tp_rmm_wr(TP_RONE_QEI0_BASE + 0x20u, 0x2u);
    CHECK_EQ(m->misuse[TP_RMM_QEI_IRQ], 1);
    tp_rmm_wr(TP_RONE_QEI0_BASE + 0x00u, 0x5u);
    tp_rmm_wr(TP_RONE_QEI0_BASE + 0x00u, 0x11u);
    CHECK_EQ(m->misuse[TP_RMM_QEI_MODE], 2);
    m->quiet = 0;
}

static void qei_ctl(uint32_t v)
{
    tp_rmm_wr(TP_RONE_QEI1_BASE + 0x00u, v);
}

/* The quadrature decoder: x4 and x2, swap and inversion, wrap, errors. */
static void test_model_qei(void)
{
    tp_rone_model *m = &W.regs;
    tp_rmm_qei *q = &m->qei[1];
    world_init(&W);
    tp_rmm_wr(0x400FE100u, 1u << 9);
    (void)tp_rmm_rd(0x400FE100u);
    tp_rmm_wr(TP_RONE_QEI1_BASE + 0x0Cu, 0xFFFFu);
    qei_ctl(0x01u | 0x08u); /* x4 */
    tp_rmm_qei_move(m, 1, 10);
    CHECK_EQ(q->pos, 10);
    tp_rmm_qei_move(m, 1, -3);
    CHECK_EQ(q->pos, 7);
    CHECK(q->stat & 0x2u); /* counting down */
    qei_ctl(0x01u | 0x08u | 0x02u); /* swapped: the same motion counts down */
    tp_rmm_qei_move(m, 1, 10);
    CHECK_EQ(q->pos, 0xFFFDu); /* 7 - 10, wrapped at MAXPOS */
    qei_ctl(0x01u | 0x08u | 0x200u); /* A inverted: down as well */
    tp_rmm_wr(TP_RONE_QEI1_BASE + 0x08u, 5);
    tp_rmm_qei_move(m, 1, 4);
    CHECK_EQ(q->pos, 1);
    qei_ctl(0x01u); /* x2: A's edges only */
    tp_rmm_wr(TP_RONE_QEI1_BASE + 0x08u, 0);
    tp_rmm_qei_move(m, 1, 8);
    CHECK_EQ(q->pos, 4);
    /* both pins at once: an error, not a count */
    qei_ctl(0x09u);
    tp_rmm_qei_pins(m, 1, !q->a, !q->b);
    CHECK_EQ(q->pos, 4);
    CHECK(tp_rmm_rd(TP_RONE_QEI1_BASE + 0x04u) & 0x1u);
    /* wrap up from MAXPOS */
    tp_rmm_wr(TP_RONE_QEI1_BASE + 0x08u, 0xFFFEu);
    tp_rmm_qei_move(m, 1, 3);
    CHECK_EQ(tp_rmm_rd(TP_RONE_QEI1_BASE + 0x08u), 1);
    /* disabled: no count */
    qei_ctl(0x08u);
    tp_rmm_qei_move(m, 1, 3);
    CHECK_EQ(q->pos, 1);
    CHECK_EQ(tp_rmm_misuse_total(m), 0);
}

/* Fixed duties through the driver: the widths each line carries, and what
 * the H-bridge makes of them. */
static void test_duty_on_the_pins(void)
{
    static const int32_t duties[] = {0, 1, 10, 11, 100, 360, 500, 750, 990, 999, 1000,
                                     -1, -10, -11, -360, -500, -999, -1000};
    world_start(&W);
    for (size_t i = 0; i < sizeof duties / sizeof duties[0]; i++) {
        int32_t d = duties[i];
        tp_rone_lines law;
        uint32_t c[4];
        CHECK_EQ(tp_rone_motor_duty(&W.mot, d, -d), 0);
        world_run(&W, 17); /* one period for the command, then the PWM's zero */
        for (int wh = 0; wh < 2; wh++) {
            int32_t dw = wh ? -d : d;
            tp_rone_drive_law(dw, &law);
            /* each line carries its width to within the half-count rounding */
            CHECK_EQ(tp_rmm_high(&W.regs, 2 * wh), law.fwd & ~1u);
            CHECK_EQ(tp_rmm_high(&W.regs, 2 * wh + 1), law.rev & ~1u);
            tp_rmm_pair(&W.regs, wh, c);
            CHECK_EQ(c[0] + c[1] + c[2] + c[3], 2272);
            if (dw == 0) {
                CHECK_EQ(c[0], 2272); /* coast */
            } else {
                /* drive for (|d| - 10) / 1000 of the period (the 99 % clamp
                 * costs 1 %), brake for the rest but the 1 % coast */
                int32_t mag = dw > 0 ? dw : -dw;
                uint32_t drive = dw > 0 ? c[2] : c[1], wrong = dw > 0 ? c[1] : c[2];
                double want = mag > 10 ? (mag - 10) * 2.272 : 0;
                CHECK(fabs(drive - want) <= 4.0);
                CHECK_EQ(wrong, 0);
                CHECK(abs((int)c[0] - 24) <= 2); /* 2272 - 2248 */
            }
        }
    }
    CHECK_EQ(tp_rone_motor_brake(&W.mot), 0);
    world_run(&W, 17);
    for (int n = 0; n < 4; n++)
        CHECK_EQ(tp_rmm_high(&W.regs, n), 2248);
    CHECK_EQ(tp_rmm_misuse_total(&W.regs), 0);
}



/* ==== the closed loop, through the model robot ================================= */

/* The driver's pose and the truth; the heading-only read (what the
 * navigation steers by) agrees with it every time. */
static void pose_now(tp_rone_pose *p)
{
    tp_rone_pose h;
    tp_rone_motor_pose(&W.mot, p);
    tp_rone_motor_heading(&W.mot, &h);
    CHECK_EQ(h.theta_mrad, p->theta_mrad);
    CHECK_EQ(h.odometer_mm, p->odometer_mm);
    CHECK_EQ(h.x_mm, 0);
    CHECK_EQ(h.y_mm, 0);
}

/* A navigation layer's loop: the command repeated every 100 ms (a round
 * would do; the time-out is 1.92 s). */
static void drive_for(long ms, int tv, int rv)
{
    for (long t = 0; t < ms; t++) {
        if (W.ms % 100 == 0)
            CHECK_EQ(tp_rone_motor_velocity(&W.mot, tv, rv), 0);
        world_ms(&W);
    }
}

static void wheels_for(long ms, int l, int r)
{
    for (long t = 0; t < ms; t++) {
        if (W.ms % 100 == 0)
            CHECK_EQ(tp_rone_motor_wheels(&W.mot, l, r), 0);
        world_ms(&W);
    }
}

static int lines_all_zero(void)
{
    for (int n = 0; n < 4; n++)
        if (tp_rmm_high(&W.regs, n) != 0)
            return 0;
    return 1;
}

/* Set speeds, both directions: how soon and how closely the wheels (the
 * model's true surface speed) follow. */
static void test_reaches_speeds(void)
{
    static const int goals[] = {50, 150, 300, -50, -150, -300};
    for (size_t k = 0; k < sizeof goals / sizeof goals[0]; k++) {
        int g = goals[k], ag = abs(g);
        long in_at = -1;
        double worst = 0, mean[2];
        int32_t ml, mr;
        world_start(&W);
        for (long t = 0; t < 1800; t += 16) {
            double a0 = W.bot.w[0].m.travel_um, a1 = W.bot.w[1].m.travel_um, e;
            wheels_for(16, g, g);
            e = fmax(fabs((W.bot.w[0].m.travel_um - a0) / 16.0 - g), fabs((W.bot.w[1].m.travel_um - a1) / 16.0 - g));
            if (in_at < 0 && e <= 10.0)
                in_at = t + 16;
            if (t >= 800 && e > worst)
                worst = e;
        }
        /* within 10 mm/s (16 ms means) once the ramp is up: the ramp's
         * |g| / 16 periods plus 150 ms */
        CHECK(in_at > 0 && in_at <= ag + 150);
        /* from 0.8 s on, every 16 ms mean within 12 mm/s: the measured
         * speed moves in steps of 3.9 mm/s (a count a period) and the loop
         * dithers between neighbouring counts */
        CHECK(worst <= 12.0);
        /* a whole second's mean within 1.5 mm/s */
        for (int i = 0; i < 2; i++) {
            double t0 = W.bot.w[i].m.travel_um;
            long ms0 = W.ms;
            wheels_for(1000, g, g);
            mean[i] = (W.bot.w[i].m.travel_um - t0) / 1000.0 / ((W.ms - ms0) / 1000.0);
            CHECK(fabs(mean[i] - g) <= 1.5);
        }
        /* the driver's own measurement: within three counts a period, as the truth */
        tp_rone_motor_speeds(&W.mot, &ml, &mr);
        CHECK(abs(ml - g) <= 12 && abs(mr - g) <= 12);
        printf("   speed %4d mm/s: within 10 mm/s after %ld ms, then within %.1f; 1 s means %.2f %.2f\n", g,
               in_at, worst, mean[0], mean[1]);
    }
    CHECK_EQ(tp_rmm_misuse_total(&W.regs), 0);
}

/* Stopping: the wheels come to rest and stay there (no creep): encoder
 * still, every line at width 0, integrals clear. */
static void test_stop_and_stay(void)
{
    static const int from[] = {300, -150, 50};
    for (size_t k = 0; k < sizeof from / sizeof from[0]; k++) {
        long stopped_at = -1, c0, c1;
        world_start(&W);
        wheels_for(1000, from[k], from[k]);
        for (long t = 0; t < 1000; t++) {
            wheels_for(1, 0, 0);
            if (stopped_at < 0 && W.bot.w[0].m.v == 0.0 && W.bot.w[1].m.v == 0.0)
                stopped_at = t;
        }
        /* the set point ramps down in |v| / 16 periods (0.3 s from 300),
         * then the wheels coast: at rest within that plus 150 ms */
        CHECK(stopped_at >= 0 && stopped_at <= abs(from[k]) + 150);
        c0 = W.bot.w[0].counts;
        c1 = W.bot.w[1].counts;
        wheels_for(3000, 0, 0);
        CHECK_EQ(W.bot.w[0].counts, c0);
        CHECK_EQ(W.bot.w[1].counts, c1);
        CHECK(lines_all_zero());
        for (int i = 0; i < 2; i++) {
            CHECK_EQ(W.mot.motion.wheel[i].integ, 0);
            CHECK_EQ(W.mot.motion.wheel[i].set, 0);
            CHECK_EQ(W.mot.motion.wheel[i].duty, 0);
        }
        printf("   stop from %4d mm/s: at rest after %ld ms, still 3 s later\n", from[k], stopped_at);
    }
}

/* Turning in place: the yaw rate as commanded, the pose following it. */
static void test_turn_in_place(void)
{
    static const int rvs[] = {1000, -1000, 3000};
    for (size_t k = 0; k < sizeof rvs / sizeof rvs[0]; k++) {
        double th0, rate;
        tp_rone_pose p;
        world_start(&W);
        drive_for(1000, 0, rvs[k]);
        th0 = W.bot.th;
        drive_for(2000, 0, rvs[k]);
        rate = (W.bot.th - th0) / 2.0 * 1000.0;
        /* within 1 %: the wheel speeds are rv * 39 mm rounded to 1 mm/s
         * (0.5 mm/s of 39 is 1.3 % at 1000 mrad/s; this rounding is exact
         * at both rates here), and the loop's mean error is well below */
        CHECK(fabs(rate - rvs[k]) <= 0.01 * abs(rvs[k]));
        /* it turns on the spot: the centre moves less than 1 mm */
        CHECK(hypot(W.bot.x, W.bot.y) < 1.0);
        /* the pose is that of the last period: compare right after one */
        drive_for((16 - W.ms % 16) % 16, 0, rvs[k]);
        pose_now(&p);
        CHECK(fabs(wrap_pi(p.theta_mrad / 1000.0 - W.bot.th)) * 1000.0 <= 2.0);
        CHECK(abs(p.x_mm) <= 1 && abs(p.y_mm) <= 1);
        printf("   turn at %5d mrad/s: %.1f mrad/s\n", rvs[k], rate);
    }
}

/* The goal ramp: the set point moves by at most 16 mm/s a period, so a
 * wheel cannot get from 0 to 300 mm/s (or from +300 to -300) sooner than
 * 1 m/s^2 allows. */
static void test_ramp_limit(void)
{
    long reached = -1, crossed = -1;
    double lead = 0;
    int prev[2] = {0, 0};
    world_start(&W);
    for (long t = 0; t < 1000; t++) {
        wheels_for(1, 300, 300);
        for (int i = 0; i < 2; i++) {
            int set = W.mot.motion.wheel[i].set;
            CHECK(abs(set - prev[i]) <= 16);
            prev[i] = set;
            lead = fmax(lead, W.bot.w[i].m.v - set);
        }
        if (reached < 0 && W.bot.w[0].m.v >= 290.0 && W.bot.w[1].m.v >= 290.0)
            reached = t;
    }
    /* 290 mm/s at 1 m/s^2 is 290 ms */
    CHECK(reached >= 280);
    /* the wheels run ahead of the set point by at most 45 mm/s: the
     * feed-forward's 36 % offset asks more of these motors than they need
     * at low speed, and the loop takes it back */
    CHECK(lead <= 45.0);
    for (long t = 0; t < 1500; t++) {
        wheels_for(1, -300, -300);
        for (int i = 0; i < 2; i++) {
            int set = W.mot.motion.wheel[i].set;
            CHECK(abs(set - prev[i]) <= 16);
            prev[i] = set;
        }
        if (crossed < 0 && W.bot.w[0].m.v <= 0.0)
            crossed = t;
    }
    /* 300 mm/s down to 0 at 1 m/s^2: 300 ms (less the lead) */
    CHECK(crossed >= 250);
    CHECK(W.bot.w[0].m.v < -290.0 && W.bot.w[1].m.v < -290.0);
    printf("   ramp: 290 mm/s after %ld ms (lead over the set point at most %.1f mm/s); 300 to 0 in %ld ms\n",
           reached, lead, crossed);
}

/* Goals beyond 300 mm/s: each wheel held at 300. */
static void test_clamp(void)
{
    double m0, m1, t0, t1;
    world_start(&W);
    wheels_for(1000, 500, 500);
    CHECK_EQ(W.mot.motion.wheel[0].goal, 300);
    CHECK_EQ(W.mot.motion.wheel[1].goal, 300);
    t0 = W.bot.w[0].m.travel_um;
    t1 = W.bot.w[1].m.travel_um;
    wheels_for(1000, 500, 500);
    m0 = (W.bot.w[0].m.travel_um - t0) / 1000.0;
    m1 = (W.bot.w[1].m.travel_um - t1) / 1000.0;
    CHECK(fabs(m0 - 300) <= 1.5 && fabs(m1 - 300) <= 1.5);
    /* through tv/rv: 400 mm/s forward, and a turn no wheel can follow */
    drive_for(500, 400, 0);
    CHECK_EQ(W.mot.motion.wheel[0].goal, 300);
    drive_for(100, 0, 20000);
    CHECK_EQ(W.mot.motion.wheel[0].goal, -300);
    CHECK_EQ(W.mot.motion.wheel[1].goal, 300);
    wheels_for(100, -1000, 400);
    CHECK_EQ(W.mot.motion.wheel[0].goal, -300);
    CHECK_EQ(W.mot.motion.wheel[1].goal, 300);
    /* a duty beyond 1000 per mille is 1000: the reverse line at 99 % */
    CHECK_EQ(tp_rone_motor_duty(&W.mot, 5000, -5000), 0);
    world_run(&W, 17);
    CHECK_EQ(W.mot.motion.wheel[0].duty, 1000);
    CHECK_EQ(tp_rmm_high(&W.regs, 1), 2248);
    CHECK_EQ(tp_rmm_high(&W.regs, 0), 0);
    CHECK_EQ(tp_rmm_high(&W.regs, 2), 2248);
    CHECK_EQ(tp_rmm_high(&W.regs, 3), 0);
}

/* A navigation layer on odometry alone (the test's: proportional on the
 * distance and heading left), driving a 400 mm square: at every corner
 * the driver's pose against the model's true pose. */
static int g_pose_worst_mm, g_pose_worst_mrad;

static long turned_since(int32_t *last)
{
    tp_rone_pose p;
    long d;
    pose_now(&p);
    d = p.theta_mrad - *last;
    if (d > 3142)
        d -= 6283;
    if (d < -3142)
        d += 6283;
    *last = p.theta_mrad;
    return d;
}

static void nav_side(int mm)
{
    tp_rone_pose p0, p;
    pose_now(&p0);
    for (long t = 0; t < 20000; t++) {
        double left;
        pose_now(&p);
        left = mm - hypot(p.x_mm - p0.x_mm, p.y_mm - p0.y_mm);
        if (left <= 1)
            break;
        drive_for(1, (int)fmin(200.0, fmax(20.0, 2.0 * left)), 0);
    }
    drive_for(500, 0, 0);
}

static void nav_corner(long mrad)
{
    tp_rone_pose p;
    int32_t last;
    long turned = 0;
    pose_now(&p);
    last = p.theta_mrad;
    for (long t = 0; t < 20000; t++) {
        long left;
        turned += turned_since(&last);
        left = mrad - turned;
        if (left <= 2)
            break;
        drive_for(1, 0, (int)fmin(1500.0, fmax(200.0, 4.0 * left)));
    }
    drive_for(500, 0, 0);
}

static void check_pose(void)
{
    tp_rone_pose p;
    double ex, ey, eth;
    pose_now(&p);
    ex = fabs(p.x_mm - W.bot.x);
    ey = fabs(p.y_mm - W.bot.y);
    eth = fabs(wrap_pi(p.theta_mrad / 1000.0 - W.bot.th)) * 1000.0;
    /* position within 2 mm: the pose is rounded to 1 mm (0.5), and the
     * heading it integrated along is off by at most a count's difference
     * between the wheels (62.5 um / 78 mm = 0.8 mrad) at any moment, which
     * over the 1.6 m of the square is 1.3 mm at worst; heading within
     * 2 mrad: that 0.8 mrad plus the 0.5 of rounding to 1 mrad */
    CHECK(ex <= 2.0 && ey <= 2.0);
    CHECK(eth <= 2.0);
    if (ex > g_pose_worst_mm || ey > g_pose_worst_mm)
        g_pose_worst_mm = (int)ceil(fmax(ex, ey));
    if (eth > g_pose_worst_mrad)
        g_pose_worst_mrad = (int)ceil(eth);
}

static void test_square_path(void)
{
    tp_rone_pose p;
    world_start(&W);
    g_pose_worst_mm = g_pose_worst_mrad = 0;
    for (int side = 0; side < 4; side++) {
        nav_side(400);
        check_pose();
        nav_corner(1571);
        check_pose();
    }
    pose_now(&p);
    /* the square closes where the odometry says it does; and the true
     * robot is near its start (the navigation's own errors) */
    CHECK(hypot(W.bot.x, W.bot.y) < 10.0);
    CHECK(p.odometer_mm >= 1590 && p.odometer_mm <= 1620);
    CHECK_EQ(tp_rmm_misuse_total(&W.regs), 0);
    printf("   square of 400 mm: odometry within %d mm and %d mrad of the truth at every corner; "
           "ends %.1f mm from the start after %ld ms\n",
           g_pose_worst_mm, g_pose_worst_mrad, hypot(W.bot.x, W.bot.y), W.ms);
}


/* Both position counters cross their 16-bit wrap (0xFFFF -> 0 driving
 * forward, 0 -> 0xFFFF backward): speeds and odometry do not notice. */
static void test_counter_wrap(void)
{
    for (int dir = 1; dir >= -1; dir -= 2) {
        uint32_t start = dir > 0 ? 0xFFFFu - 300u : 300u;
        int32_t ml, mr, worst = 0;
        tp_rone_pose p;
        world_init(&W);
        W.regs.qei[0].pos = W.regs.qei[1].pos = start;
        tp_rone_motor_init(&W.mot);
        for (long t = 0; t < 2000; t++) {
            wheels_for(1, 150 * dir, 150 * dir);
            tp_rone_motor_speeds(&W.mot, &ml, &mr);
            worst = abs(ml) > worst ? abs(ml) : worst;
            worst = abs(mr) > worst ? abs(mr) : worst;
        }
        wheels_for(1000, 0, 0);
        /* the counters did wrap: about 4,700 counts each from 300 short of it */
        if (dir > 0) {
            CHECK(W.regs.qei[0].pos < 0x8000u && W.regs.qei[0].pos > 4000u);
            CHECK(W.regs.qei[1].pos < 0x8000u && W.regs.qei[1].pos > 4000u);
        } else {
            CHECK(W.regs.qei[0].pos > 0x8000u && W.regs.qei[0].pos < 0xFFFFu - 4000u);
            CHECK(W.regs.qei[1].pos > 0x8000u && W.regs.qei[1].pos < 0xFFFFu - 4000u);
        }
        /* no spike: a wrong unwrap would read +-2^16 counts, 256,000 mm/s;
         * the 150 mm/s start overshoots to about 172 */
        CHECK(worst <= 200);
        pose_now(&p);
        CHECK(fabs(p.x_mm - W.bot.x) <= 1.0);
        CHECK(abs(p.y_mm) <= 1);
        CHECK(fabs(W.bot.x - 300.0 * dir) <= 25.0); /* 2 s at 150 mm/s, with the ramps */
    }
}

/* A command not repeated: the wheels are driven for 1.92 s, then coast. */
static void test_command_timeout(void)
{
    long last_driven = -1, c0, c1;
    world_start(&W);
    CHECK_EQ(tp_rone_motor_wheels(&W.mot, 150, 150), 0);
    for (long t = 0; t < 4000; t++) {
        if (!lines_all_zero())
            last_driven = W.ms;
        world_ms(&W);
    }
    /* taken at the first period (16 ms), 120 periods of 16 ms from then:
     * the last driven millisecond between 1.90 and 1.94 s */
    CHECK(last_driven >= 1900 && last_driven <= 1936);
    CHECK_EQ(W.mot.motion.timeouts, 1);
    CHECK(W.bot.w[0].m.v == 0.0 && W.bot.w[1].m.v == 0.0);
    c0 = W.bot.w[0].counts;
    c1 = W.bot.w[1].counts;
    world_run(&W, 1000);
    CHECK(W.bot.w[0].counts == c0 && W.bot.w[1].counts == c1);
    /* repeated every 1.5 s it holds: still moving after 5 s */
    world_start(&W);
    for (long t = 0; t < 5000; t++) {
        if (t % 1500 == 0)
            CHECK_EQ(tp_rone_motor_wheels(&W.mot, 150, 150), 0);
        world_ms(&W);
    }
    CHECK(W.bot.w[0].m.v > 140.0 && W.bot.w[1].m.v > 140.0);
    CHECK_EQ(W.mot.motion.timeouts, 0);
    printf("   time-out: the last driven millisecond %ld after the only command\n", last_driven);
}

/* ---- the stop, from an interrupt in the middle of a period's update ------- */

static int g_mixed; /* observations with some lines stopped and others not */

static void isr_stop(void)
{
    tp_rone_motor_stop(&W.mot);
}

static void isr_tick(void)
{
    tp_rone_motor_tick(&W.mot);
}

/* At every unmasked access: the four lines are all driven or all at 0,
 * never some of each ("at once"). */
static void observe_lines(void)
{
    int zero = 0;
    for (int n = 0; n < 4; n++)
        zero += tp_rmm_high(&W.regs, n) == 0;
    if (zero != 0 && zero != 4)
        g_mixed++;
}

/* Bring the world to the millisecond before a controller period. */
static void to_period_edge(void)
{
    while (W.mot.ms != TP_RONE_PERIOD_MS - 1u)
        wheels_for(1, 150, 150);
}

static void test_stop_from_interrupt(void)
{
    unsigned long per_period;
    /* how many register accesses a period makes */
    world_start(&W);
    wheels_for(1000, 150, 150);
    to_period_edge();
    per_period = W.regs.accesses;
    world_ms(&W);
    per_period = W.regs.accesses - per_period;
    CHECK_EQ(per_period, 10); /* two positions read, four compares and four action registers */

    for (unsigned long k = 0; k < per_period; k++) {
        tp_rone_pose p;
        long c0, c1;
        world_start(&W);
        wheels_for(1000, 150, 150);
        CHECK(!lines_all_zero());
        to_period_edge();
        g_mixed = 0;
        g_observe = observe_lines;
        g_irq = isr_stop;
        g_irq_at = W.regs.accesses + 1 + k; /* before the period's k-th access */
        world_ms(&W);
        CHECK_EQ(g_irq_runs, 1);
        CHECK(W.mot.stopped);
        CHECK(lines_all_zero()); /* at once: action registers act immediately */
        /* the period's writes after the stop did not bring a line back,
         * then or later; commands are refused; the robot coasts to rest
         * and the odometry follows it */
        for (long t = 0; t < 800; t++) {
            if (t % 100 == 0)
                CHECK_EQ(tp_rone_motor_wheels(&W.mot, 150, 150), -1);
            world_ms(&W);
            CHECK(lines_all_zero());
        }
        g_observe = NULL;
        CHECK_EQ(g_mixed, 0);
        CHECK(W.bot.w[0].m.v == 0.0 && W.bot.w[1].m.v == 0.0);
        CHECK_EQ(W.mot.stats.refused, 8);
        c0 = W.bot.w[0].counts;
        c1 = W.bot.w[1].counts;
        world_run(&W, 500);
        CHECK(W.bot.w[0].counts == c0 && W.bot.w[1].counts == c1);
        drive_for((16 - W.ms % 16) % 16, 0, 0);
        pose_now(&p);
        CHECK(fabs(p.x_mm - W.bot.x) <= 1.0);
        CHECK_EQ(W.mot.motion.wheel[0].integ, 0);
        /* resumed, it drives again on the next command */
        tp_rone_motor_resume(&W.mot);
        wheels_for(1000, 150, 150);
        CHECK(W.bot.w[0].m.v > 130.0 && W.bot.w[1].m.v > 130.0);
        CHECK_EQ(tp_rmm_misuse_total(&W.regs), 0);
    }

    /* the other way round: the tick's period comes right after a stop made
     * from the main loop (held off by its mask): it writes nothing back */
    world_start(&W);
    wheels_for(1000, 150, 150);
    to_period_edge();
    g_irq = isr_tick;
    g_irq_at = W.regs.accesses + 1;
    tp_rone_motor_stop(&W.mot);
    CHECK_EQ(g_irq_runs, 1); /* taken at the stop's unmask */
    CHECK(lines_all_zero());
    world_run(&W, 100);
    CHECK(lines_all_zero());

    /* a command sent before the stop is not taken after a resume */
    world_start(&W);
    wheels_for(1000, 150, 150);
    to_period_edge();
    world_ms(&W); /* a period just ran */
    CHECK_EQ(tp_rone_motor_wheels(&W.mot, 300, 300), 0);
    tp_rone_motor_stop(&W.mot);
    world_run(&W, 500);
    tp_rone_motor_resume(&W.mot);
    world_run(&W, 500);
    CHECK(lines_all_zero());
    CHECK_EQ(W.mot.motion.wheel[0].goal, 0);

    /* before init there is nothing to stop: no register is touched */
    world_init(&W);
    tp_rone_motor_stop(&W.mot);
    CHECK_EQ(W.regs.accesses, 0);
}

/* Braking (both lines at 99 %) stops sooner than coasting. */
static void test_brake(void)
{
    double coast_mm, brake_mm, t0;
    long coast_ms = 0, brake_ms = 0;
    world_start(&W);
    wheels_for(1000, 300, 300);
    t0 = W.bot.w[0].m.travel_um;
    tp_rone_motor_stop(&W.mot);
    while (W.bot.w[0].m.v != 0.0 && coast_ms < 2000) {
        world_ms(&W);
        coast_ms++;
    }
    coast_mm = (W.bot.w[0].m.travel_um - t0) / 1000.0;

    world_start(&W);
    wheels_for(1000, 300, 300);
    to_period_edge();
    CHECK_EQ(tp_rone_motor_brake(&W.mot), 0);
    t0 = W.bot.w[0].m.travel_um;
    while (W.bot.w[0].m.v != 0.0 && brake_ms < 2000) {
        world_ms(&W);
        brake_ms++;
    }
    brake_mm = (W.bot.w[0].m.travel_um - t0) / 1000.0;
    for (int n = 0; n < 4; n++)
        CHECK_EQ(tp_rmm_high(&W.regs, n), 2248);
    CHECK(brake_mm < 0.7 * coast_mm);
    CHECK(brake_ms < coast_ms);
    /* it times out to coasting like any command */
    world_run(&W, 2000);
    CHECK(lines_all_zero());
    printf("   from 300 mm/s: braking stops in %ld ms and %.1f mm, coasting in %ld ms and %.1f mm\n", brake_ms,
           brake_mm, coast_ms, coast_mm);
}

static void test_pose_reset(void)
{
    tp_rone_pose p;
    world_start(&W);
    wheels_for(1000, 150, 150);
    wheels_for(500, 0, 0);
    pose_now(&p);
    CHECK(p.x_mm > 100);
    tp_rone_motor_pose_reset(&W.mot);
    pose_now(&p);
    CHECK(p.x_mm == 0 && p.y_mm == 0 && p.theta_mrad == 0);
    CHECK(p.odometer_mm > 100); /* kept */
    drive_for(1000, 0, 1000);
    drive_for(500, 0, 0);
    pose_now(&p);
    CHECK(p.theta_mrad > 900 && abs(p.x_mm) <= 1);
}

int main(void)
{
    RUN(test_drive_law);
    RUN(test_enc_delta);
    RUN(test_speed);
    RUN(test_trig);
    RUN(test_odom_exact);
    RUN(test_odom_midpoint);
    RUN(test_odom_arc);
    RUN(test_mix);
    RUN(test_controller_vectors);
    RUN(test_controller_windup);
    RUN(test_motion_timeout);
    RUN(test_init_registers);
    RUN(test_model_flags_misuse);
    RUN(test_model_qei);
    RUN(test_duty_on_the_pins);
    RUN(test_reaches_speeds);
    RUN(test_stop_and_stay);
    RUN(test_turn_in_place);
    RUN(test_ramp_limit);
    RUN(test_clamp);
    RUN(test_square_path);
    RUN(test_counter_wrap);
    RUN(test_command_timeout);
    RUN(test_stop_from_interrupt);
    RUN(test_brake);
    RUN(test_pose_reset);
    return check_report("test_rone_motor");
}
