/* test_physics.c - the emulator's physical world (host/csrc/physics.c)
 * on its own: IR from geometry against the r-one's 16 directions and range
 * table, a body's drive against its odometry, contacts and bump sensors.
 * The navigation over it: tests/nav/test_nav_world.c; in the world:
 * tests/test_physics.py. */
#include <math.h>
#include <stdio.h>

#include "check.h"
#include "physics.h"
#include "rone_irgeom.h"
#include "world.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180)

/* Away from the boundaries between directions (every 11.25 degrees), the
 * receivers' run rule gives what rounding to the nearest of 16 directions
 * gives: the bearing the world quantises to with 16 sectors. */
static void test_ir_bearing_is_the_16_directions(void)
{
    int k, heard = 0;
    for (k = 0; k < 3600; k++) {
        const double a = k * 0.1 + 0.05, th = (k % 7) * 0.9;
        double rel = fmod(a, 11.25);
        tp_phys_heard h;
        const double sx = 1000 * cos(a * DEG), sy = 1000 * sin(a * DEG);
        if (rel < 0.2 || rel > 11.05)
            continue;
        CHECK(tp_phys_ir(0, 0, th, sx, sy, 1.0, TP_IRGEOM_HALF, TP_IRGEOM_HALF, &h));
        CHECK_EQ(h.bearing, tp_world_bearing(0, 0, th, sx / 1000, sy / 1000, 16));
        CHECK(h.bearing % 16 == 0);
        CHECK_EQ(h.flags & TP_RONE_IR_F_NO_BEARING, 0);
        heard++;
    }
    CHECK(heard > 3000);
}

/* Orientation: where the receiver lies in the sender's frame. */
static void test_ir_orientation(void)
{
    tp_phys_heard h;
    /* sender at (0, 1000) facing +x: the receiver (origin) lies at -90 deg */
    CHECK(tp_phys_ir(0, 0, 0, 0, 1000, 0, TP_IRGEOM_HALF, TP_IRGEOM_HALF, &h));
    CHECK_EQ(h.orientation, 192);
    CHECK_EQ(h.bearing, 64);
    /* facing the receiver: 0 */
    CHECK(tp_phys_ir(0, 0, 0, 0, 1000, -PI / 2, TP_IRGEOM_HALF, TP_IRGEOM_HALF, &h));
    CHECK_EQ(h.orientation, 0);
}

/* Range: the table's millimetres of the weakest slot that reaches; out of
 * the full power's 2445 mm, nothing. */
static void test_ir_range(void)
{
    static const struct { double d; uint16_t mm; } cases[] = {
        {50, 120}, {120, 120}, {121, 282}, {282, 282}, {500, 553}, {553, 553}, {554, 823},
        {1000, 1093}, {1500, 1634}, {2000, 2174}, {2300, 2445}, {2445, 2445}};
    unsigned k;
    tp_phys_heard h;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        CHECK(tp_phys_ir(0, 0, 0, cases[k].d, 0, PI, TP_IRGEOM_HALF, TP_IRGEOM_HALF, &h));
        CHECK_EQ(h.range_mm, cases[k].mm);
    }
    CHECK(!tp_phys_ir(0, 0, 0, 2446, 0, PI, TP_IRGEOM_HALF, TP_IRGEOM_HALF, &h));
    /* narrow cones leave gaps: between two receivers' axes, nobody hears */
    CHECK(!tp_phys_ir(0, 0, 0, 1000 * cos(45 * DEG), 1000 * sin(45 * DEG), PI, 10, TP_IRGEOM_HALF, &h));
    CHECK(tp_phys_ir(0, 0, 0, 1000 * cos(22.5 * DEG), 1000 * sin(22.5 * DEG), PI, 10, 45, &h));
}

static void drive(tp_pbody *b, int32_t tv, int32_t rv, int periods, const double *ox, const double *oy, int n)
{
    int k;
    for (k = 0; k < periods; k++) {
        tp_pbody_command(b, tv, rv);
        tp_pbody_period(b, ox, oy, n, TP_PHYS_BODY_R_MM);
    }
}

/* Straight on open floor: the controller holds the speed asked for (the
 * ramp first), odometry follows the truth, no bump. */
static void test_body_drives_straight(void)
{
    tp_pbody b;
    tp_rone_pose p;
    double x0;
    tp_pbody_init(&b, 0, 0, 0);
    drive(&b, 200, 0, 62, NULL, NULL, 0); /* 1 s */
    x0 = b.x;
    drive(&b, 200, 0, 125, NULL, NULL, 0); /* 2 s more */
    CHECK(fabs((b.x - x0) / 2.0 - 200) < 8);
    CHECK(fabs(b.y) < 20);
    tp_pbody_pose(&b, &p);
    CHECK(fabs(p.x_mm - b.x) < 0.01 * b.x + 2);
    CHECK(fabs(b.path_mm - b.x) < 1);
    CHECK_EQ(b.bumps, 0);
    printf("  200 mm/s for 3 s: %.0f mm (odometry %d), heading %.2f deg\n", b.x, (int)p.x_mm, b.th / DEG);
}

/* Turning in place at 1 rad/s: a quarter turn in about 1.6 s (and the
 * odometry's heading agrees). */
static void test_body_turns(void)
{
    tp_pbody b;
    tp_rone_pose p;
    tp_pbody_init(&b, 0, 0, 0);
    drive(&b, 0, 1000, 100, NULL, NULL, 0); /* 1.6 s */
    CHECK(b.th > 75 * DEG && b.th < 95 * DEG);
    CHECK(hypot(b.x, b.y) < 10);
    tp_pbody_pose(&b, &p);
    CHECK(fabs(p.theta_mrad / 1000.0 - b.th) < 0.02);
}

/* Into a disc: stopped within a period's travel of touching (a centre
 * distance of 100 mm), the front sensor feels it, and the wheels slip on
 * (odometry runs ahead of the truth). */
static void test_body_bumps(void)
{
    static const double ox[1] = {500}, oy[1] = {20};
    tp_pbody b;
    tp_rone_pose p;
    int k, felt = 0;
    tp_pbody_init(&b, 0, 0, 0);
    for (k = 0; k < 250; k++) {
        tp_pbody_command(&b, 200, 0);
        tp_pbody_period(&b, ox, oy, 1, TP_PHYS_BODY_R_MM);
        if (b.bumps) {
            felt++;
            CHECK_EQ(b.bumps, 0x01); /* front-left: the disc lies 2 degrees left */
        }
    }
    CHECK(felt > 100);
    CHECK(hypot(b.x - ox[0], b.y - oy[0]) >= 100 - 1e-6);
    CHECK(hypot(b.x - ox[0], b.y - oy[0]) < 104);
    tp_pbody_pose(&b, &p);
    CHECK(p.odometer_mm > b.path_mm + 100);
    /* a disc behind: the rear sensors */
    {
        static const double rx[1] = {-120}, ry[1] = {0};
        tp_pbody_init(&b, 0, 0, 0);
        felt = 0;
        for (k = 0; k < 60; k++) {
            tp_pbody_command(&b, -100, 0);
            tp_pbody_period(&b, rx, ry, 1, TP_PHYS_BODY_R_MM);
            if (b.bumps)
                felt |= b.bumps;
        }
        CHECK(felt != 0);
        CHECK((felt & ~0x18) == 0);
    }
    /* a phantom bump: one period */
    tp_pbody_init(&b, 0, 0, 0);
    b.phantom = 0x04;
    tp_pbody_period(&b, NULL, NULL, 0, TP_PHYS_BODY_R_MM);
    CHECK_EQ(b.bumps, 0x04);
    tp_pbody_period(&b, NULL, NULL, 0, TP_PHYS_BODY_R_MM);
    CHECK_EQ(b.bumps, 0);
}

int main(void)
{
    RUN(test_ir_bearing_is_the_16_directions);
    RUN(test_ir_orientation);
    RUN(test_ir_range);
    RUN(test_body_drives_straight);
    RUN(test_body_turns);
    RUN(test_body_bumps);
    return check_report("test_physics");
}
