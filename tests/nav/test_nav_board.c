/* test_nav_board.c - the r-one board's motion (firmware/boards/lm3s8962/
 * motion.c, the file the robot image links) on the host: the core's move
 * handed over, the IR frames queued as the IR tick queues them, the
 * navigation's commands through the real motor driver into the register
 * model of the PWM and QEI (tests/drivers/rone_motor_model.c), whose pins
 * drive the model robot (rone_robot_model.c: the drive train of
 * host/csrc/rone_plant.c, encoder edges back on the QEI pins).  The IR
 * frames come from the geometry of the emulator's physics (tp_phys_ir)
 * at the model robot's true pose, once a 500 ms round.
 *
 * What it shows: the glue starts a move out of the round, stamps frames,
 * commands once a motor period through the driver's registers, reports the
 * verdict at the round, and stops the wheels after it; the robot model
 * ends inside the triangle asked for.  What only a robot shows: the real
 * motors, encoders and IR, the bump ring's timing (here the test's
 * board_bumps). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "motion.h"
#include "physics.h"
#include "rone_irgeom.h"
#include "rone_motor_model.h"
#include "rone_robot_model.h"

#define PI 3.14159265358979323846
#define CLOCKS_PER_MS 50000u

static tp_rone_model regs;
static tp_robot bot;
static uint8_t bumps_now;

/* the processor: nothing else interrupts, masking nests */
uint32_t tp_rmm_lock(void)
{
    return 0;
}

void tp_rmm_unlock(uint32_t state)
{
    (void)state;
}

/* the bottom board's bump bits (msp430.c on the robot) */
uint8_t board_bumps(void)
{
    return bumps_now;
}

typedef struct corner {
    double x, y, th;
    tp_robot_id id;
} corner;

static void hear_all(const corner *k, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        tp_phys_heard h;
        if (tp_phys_ir(bot.x, bot.y, bot.th, k[i].x, k[i].y, k[i].th, TP_IRGEOM_HALF, TP_IRGEOM_HALF, &h))
            board_nav_heard(k[i].id, h.bearing, (uint8_t)(h.flags & TP_NAV_F_NO_BEARING), h.range_mm);
    }
}

static int inside(const corner *a, const corner *b, const corner *c, double x, double y)
{
    const double d1 = (b->x - a->x) * (y - a->y) - (b->y - a->y) * (x - a->x);
    const double d2 = (c->x - b->x) * (y - b->y) - (c->y - b->y) * (x - b->x);
    const double d3 = (a->x - c->x) * (y - c->y) - (a->y - c->y) * (x - c->x);
    return (d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0);
}

/* Runs until the verdict or `rounds` rounds; the verdict and its round. */
static uint8_t run(const corner *k, int n, int rounds, int bump_round, int *at)
{
    int r, ms;
    for (r = 0; r < rounds; r++) {
        for (ms = 0; ms < 500; ms++) {
            int s;
            for (s = 0; s < 4; s++)
                tp_robot_step(&bot, 0.00025);
            tp_rmm_run(&regs, CLOCKS_PER_MS);
            board_motors_tick();
            bumps_now = r == bump_round && ms < 40 ? 0x01 : 0;
            board_motion_poll();
        }
        hear_all(k, n);
        {
            const uint8_t v = board_motion_round();
            if (v != TP_MOVED_NONE) {
                *at = r;
                return v;
            }
        }
    }
    *at = rounds;
    return TP_MOVED_NONE;
}

static void setup(double x, double y, double th)
{
    tp_rmm_reset(&regs);
    regs.quiet = 0;
    tp_rmm_attach(&regs);
    tp_robot_default(&bot, &regs);
    bot.x = x;
    bot.y = y;
    bot.th = th;
    board_motion_init();
    board_motion_init_nav();
}

static tp_move move_of(const corner *a, const corner *b, const corner *c)
{
    tp_move m;
    m.from = 4;
    m.to = 5;
    m.side_a = a->id;
    m.side_b = b->id;
    m.apex = c->id;
    m.owner = c->id;
    return m;
}

/* hardware16's half-metre triangles: from the middle of `from`, facing
 * each way in turn, across its top side into `to` */
static void test_the_board_drives_the_move(void)
{
    const double s = 500.0, h = s * sqrt(3) / 2;
    const corner k[4] = {{0, 0, 0.3, 31}, {s, 0, 2.0, 32}, {s / 2, h, 4.0, 33}, {s / 2, -h, 1.0, 34}};
    int d, worst = 0;
    for (d = 0; d < 8; d++) {
        tp_move m = move_of(&k[0], &k[1], &k[2]);
        uint8_t v;
        int at;
        unsigned t;
        setup(s / 2, -h / 3, d * PI / 4);
        hear_all(k, 4); /* a round in `from` before the move */
        (void)board_motion_round();
        board_motion_start(&m); /* in the round: kept, started by the next poll */
        v = run(k, 4, 40, -1, &at);
        CHECK_EQ(v, TP_MOVED_THERE);
        CHECK(inside(&k[0], &k[1], &k[2], bot.x, bot.y));
        if (at > worst)
            worst = at;
        for (t = 0; t < TP_RMM_COUNT; t++)
            CHECK_EQ(regs.misuse[t], 0);
        /* after the verdict the wheels are told 0 and stop */
        {
            int ms;
            double x = bot.x, y = bot.y;
            for (ms = 0; ms < 1000; ms++) {
                tp_robot_step(&bot, 0.001);
                tp_rmm_run(&regs, CLOCKS_PER_MS);
                board_motors_tick();
                board_motion_poll();
            }
            CHECK(hypot(bot.x - x, bot.y - y) < 40); /* the ramp down from at most 150 mm/s */
            CHECK(fabs(bot.w[0].m.v) < 1 && fabs(bot.w[1].m.v) < 1);
        }
    }
    CHECK(worst <= 12);
    printf("  the board's motion over the motor registers: 8 headings, there within %d rounds\n", worst + 1);
}

/* A bump reported by the bottom board in the middle of the move: the
 * wheels back off, and the move still ends where asked. */
static void test_the_board_backs_off_a_bump(void)
{
    const double s = 800.0, h = s * sqrt(3) / 2;
    const corner k[4] = {{0, 0, 0.3, 31}, {s, 0, 2.0, 32}, {s / 2, h, 4.0, 33}, {s / 2, -h, 1.0, 34}};
    tp_move m = move_of(&k[0], &k[1], &k[2]);
    int at;
    setup(s / 2, -h / 3, PI / 2);
    hear_all(k, 4);
    (void)board_motion_round();
    board_motion_start(&m);
    CHECK_EQ(run(k, 4, 60, 2, &at), TP_MOVED_THERE);
    CHECK(inside(&k[0], &k[1], &k[2], bot.x, bot.y));
}

int main(void)
{
    RUN(test_the_board_drives_the_move);
    RUN(test_the_board_backs_off_a_bump);
    return check_report("nav_board");
}
