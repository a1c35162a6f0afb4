/* test_nav.c - the navigation controller (firmware/nav) on hand-made
 * inputs: its arithmetic against libm, the r-one's filters, and each rule
 * of the drive (aim, crossing, arrival, the wrong triangle, waiting, the
 * time-out, bumps) on bearings chosen so that the answer is known.  The
 * closed loop, over a physical world, is test_nav_world.c. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "tripatrol/nav.h"

#define PI 3.14159265358979323846
#define A_ID 10
#define B_ID 11
#define C_ID 12

static double to_deg(uint16_t a)
{
    return a * 360.0 / 65536.0;
}

/* |a - b| in degrees on the circle */
static double ang_err(uint16_t a, double deg)
{
    double d = fmod(to_deg(a) - deg, 360.0);
    if (d > 180.0)
        d -= 360.0;
    if (d < -180.0)
        d += 360.0;
    return fabs(d);
}

static tp_rone_pose pose_at(int32_t theta_mrad, uint32_t odo)
{
    tp_rone_pose p;
    p.x_mm = 0;
    p.y_mm = 0;
    p.theta_mrad = theta_mrad;
    p.odometer_mm = odo;
    return p;
}

/* a tp_bearing of d degrees (a multiple of 22.5 in the tests: exact) */
static tp_bearing brg(double deg)
{
    long b = lround(deg * 256.0 / 360.0);
    return (tp_bearing)(b & 0xFF);
}

static tp_move move_abc(void)
{
    tp_move m;
    m.from = 1;
    m.to = 2;
    m.side_a = A_ID;
    m.side_b = B_ID;
    m.apex = C_ID;
    m.owner = C_ID;
    return m;
}

/* one round: the three corners heard at these bearings (degrees, robot
 * frame; NAN: not heard) and ranges, heading 0 */
static uint8_t round3(tp_nav *n, double a, double b, double c, uint16_t ra, uint16_t rb, uint16_t rc)
{
    if (!isnan(a))
        tp_nav_hear(n, A_ID, brg(a), 0, ra, 0);
    if (!isnan(b))
        tp_nav_hear(n, B_ID, brg(b), 0, rb, 0);
    if (!isnan(c))
        tp_nav_hear(n, C_ID, brg(c), 0, rc, 0);
    return tp_nav_round(n);
}

/* the next frames of every corner are taken raw (the filters emptied), so
 * that a round's bearings are exactly the ones given */
static void forget(tp_nav *n)
{
    int k;
    for (k = 0; k < 3; k++) {
        n->c[k].flags = 0;
        n->c[k].range_mm = 0;
    }
}

static void fresh(tp_nav *n)
{
    tp_nav_cfg cfg;
    tp_nav_cfg_default(&cfg);
    tp_nav_init(n, &cfg);
}

/* ---- arithmetic ----------------------------------------------------------- */

static void test_atan2_against_libm(void)
{
    double worst = 0;
    int k, s;
    for (s = 1; s <= 4000000; s *= 7)
        for (k = 0; k < 3600; k++) {
            const double a = k * 2 * PI / 3600 + 0.0001;
            const int32_t x = (int32_t)lround(s * cos(a)), y = (int32_t)lround(s * sin(a));
            double want, e;
            if (x == 0 && y == 0)
                continue;
            want = atan2((double)y, (double)x) * 180.0 / PI;
            e = ang_err(tp_nav_atan2(y, x), want);
            if (e > worst)
                worst = e;
        }
    /* the table's interpolation, and the quantisation of tiny vectors */
    CHECK(worst < 0.6);
    for (k = 0; k < 3600; k++) {
        const double a = k * 2 * PI / 3600;
        const int32_t x = (int32_t)lround(1e6 * cos(a)), y = (int32_t)lround(1e6 * sin(a));
        CHECK(ang_err(tp_nav_atan2(y, x), atan2((double)y, (double)x) * 180.0 / PI) < 0.01);
    }
    CHECK_EQ(tp_nav_atan2(0, 0), 0);
    CHECK_EQ(tp_nav_atan2(0, 5), 0);
    CHECK_EQ(tp_nav_atan2(5, 0), 16384);
    CHECK_EQ(tp_nav_atan2(0, -5), 32768);
    CHECK_EQ(tp_nav_atan2(-5, 0), 49152);
    CHECK_EQ(tp_nav_atan2(INT32_MAX, INT32_MAX), 8192);
    CHECK_EQ(tp_nav_atan2(INT32_MIN, INT32_MIN), 40960);
}

static void test_sdiff_heading(void)
{
    CHECK_EQ(tp_nav_sdiff(10, 65530), 16);
    CHECK_EQ(tp_nav_sdiff(65530, 10), -16);
    CHECK_EQ(tp_nav_sdiff(32768, 0), -32768);
    CHECK_EQ(tp_nav_heading(0), 0);
    CHECK(ang_err(tp_nav_heading(1571), 90.0) < 0.02);
    CHECK(ang_err(tp_nav_heading(-1571), 270.0) < 0.02);
    CHECK(ang_err(tp_nav_heading(3142), 180.0) < 0.03);
    CHECK(ang_err(tp_nav_heading(-3141), 180.0) < 0.1);
    CHECK(ang_err(tp_nav_heading(100000), 0.0) < 0.1); /* beyond two turns: 0 */
}

/* The r-one's vote: the newest unless it jumped more than 45 degrees from
 * the last and more than 90 from the one before. */
static void test_vote(void)
{
    uint16_t h[3];
    h[0] = (uint16_t)TP_NAV_DEG(40), h[1] = 0, h[2] = 0;
    CHECK_EQ(tp_nav_vote(h), h[0]);
    h[0] = (uint16_t)TP_NAV_DEG(50);
    CHECK_EQ(tp_nav_vote(h), h[0]); /* 50 < 90 from h[2] */
    h[2] = (uint16_t)TP_NAV_DEG(-50);
    CHECK_EQ(tp_nav_vote(h), h[1]); /* 50 from h[1], 100 from h[2] */
    h[0] = (uint16_t)TP_NAV_DEG(-30); /* wraps below 0 */
    CHECK_EQ(tp_nav_vote(h), h[0]);
    h[0] = (uint16_t)TP_NAV_DEG(180), h[1] = (uint16_t)TP_NAV_DEG(-170), h[2] = (uint16_t)TP_NAV_DEG(100);
    CHECK_EQ(tp_nav_vote(h), h[0]); /* 10 degrees across the wrap */
}

/* The r-one's IIR: 75/100 of the new angle on the unit circle. */
static void test_iir_angle(void)
{
    const double want = atan2(75.0, 25.0) * 180.0 / PI; /* 0 then 90 */
    CHECK(ang_err(tp_nav_iir_angle(0, 16384, 75), want) < 0.02);
    CHECK(ang_err(tp_nav_iir_angle(16384, 0, 75), 90.0 - want) < 0.02);
    /* across the wrap: 350 and 10 average near 0, not 180 */
    CHECK(ang_err(tp_nav_iir_angle((uint16_t)TP_NAV_DEG(350), (uint16_t)TP_NAV_DEG(10), 50), 0.0) < 0.02);
    {   /* a steady bearing stays within two units (0.011 degree) of itself */
        unsigned a;
        for (a = 0; a < 65536; a += 7) {
            const int32_t d = tp_nav_sdiff(tp_nav_iir_angle((uint16_t)a, (uint16_t)a, 75), (uint16_t)a);
            CHECK(d >= -2 && d <= 2);
        }
    }
}

/* ---- the filters -------------------------------------------------------------- */

static void test_filters(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    int k;
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    /* first frame: the raw value; the heading it was heard at rotates it */
    tp_nav_hear(&n, A_ID, brg(45), 0, 553, 1571);
    CHECK(ang_err(n.c[0].bearing, 135.0) < 0.05);
    CHECK_EQ(n.c[0].range_mm, 553);
    /* a second, 22.5 degrees on: 75 % of the way */
    tp_nav_hear(&n, A_ID, brg(67.5), 0, 823, 1571);
    {
        const double t0 = 135.0 * PI / 180, t1 = 157.5 * PI / 180;
        const double want = atan2(0.75 * sin(t1) + 0.25 * sin(t0), 0.75 * cos(t1) + 0.25 * cos(t0));
        CHECK(ang_err(n.c[0].bearing, want * 180 / PI) < 0.05);
    }
    CHECK_EQ(n.c[0].range_mm, (553 + 823) / 2);
    /* an outlier (135 degrees off both) is voted down: the IIR gets the last */
    {
        const uint16_t before = n.c[0].bearing;
        tp_nav_hear(&n, A_ID, brg(-67.5), 0, 823, 1571);
        CHECK(ang_err(n.c[0].bearing, 157.5) < ang_err(before, 157.5));
    }
    /* a frame with no bearing keeps the bearing, updates the range */
    {
        const uint16_t before = n.c[0].bearing;
        tp_nav_hear(&n, A_ID, 0, TP_NAV_F_NO_BEARING, 282, 0);
        CHECK_EQ(n.c[0].bearing, before);
        CHECK_EQ(n.c[0].range_mm, 518); /* 553, then 688, 755, 518: half of each new one */
    }
    /* a robot that is no corner changes nothing */
    {
        tp_nav before = n;
        tp_nav_hear(&n, 99, brg(0), 0, 553, 0);
        tp_nav_hear(&n, TP_ROBOT_NONE, brg(0), 0, 553, 0);
        CHECK(memcmp(&before, &n, sizeof n) == 0);
    }
    /* the round it was heard in closes, then 4 silent rounds: forgotten
     * (after 3: still held) */
    for (k = 0; k < 4; k++)
        (void)tp_nav_round(&n);
    CHECK(n.c[0].signal != 0);
    CHECK(n.c[0].range_mm != 0);
    (void)tp_nav_round(&n);
    CHECK_EQ(n.c[0].signal, 0);
    CHECK_EQ(n.c[0].range_mm, 0);
    tp_nav_hear(&n, A_ID, brg(0), 0, 553, 0);
    CHECK(ang_err(n.c[0].bearing, 0.0) < 0.05); /* new again: raw */
}

/* The filters of side_a and side_b carry over from the last move (they
 * were its corners); the apex of the new move starts empty. */
static void test_corners_carry_over(void)
{
    tp_nav n;
    tp_move m = move_abc(), m2;
    tp_rone_pose p = pose_at(0, 0);
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 45, -45, NAN, 553, 553, 0);
    m2 = m;
    m2.side_a = C_ID; /* old apex */
    m2.side_b = A_ID; /* old side_a */
    m2.apex = 20;
    tp_nav_start(&n, &m2, &p);
    CHECK_EQ(n.c[0].id, C_ID);
    CHECK_EQ(n.c[0].flags, 0); /* never heard */
    CHECK_EQ(n.c[1].id, A_ID);
    CHECK(ang_err(n.c[1].bearing, 45.0) < 0.05);
    CHECK(n.c[1].signal != 0);
    CHECK_EQ(n.c[2].id, 20);
    CHECK_EQ(n.c[2].signal, 0);
    CHECK_EQ(n.stats.moves, 2);
}

/* ---- the drive ------------------------------------------------------------------ */

/* The side ahead, its corners at +-45 degrees: the aim is straight on,
 * towards its middle; unequal ranges pull the aim towards the farther
 * corner (the middle lies nearer it); a wide side is aimed at along the
 * bisector. */
static void test_aim_at_the_side(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    int32_t tv, rv;
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    CHECK_EQ(round3(&n, 45, -45, NAN, 553, 553, 0), TP_MOVED_NONE);
    CHECK_EQ(n.sense, -1);
    CHECK_EQ(n.crossed, 0);
    CHECK(ang_err(n.goal, 0.0) < 0.05);
    tp_nav_control(&n, &p, 0, &tv, &rv);
    CHECK_EQ(tv, 150);
    CHECK_EQ(rv, 0);

    fresh(&n);
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 45, -45, NAN, 553, 1093, 0);
    {   /* a at 553 mm, 45 deg; b at 1093 mm, -45 deg: their middle */
        const double r = 45 * PI / 180;
        const double want = atan2(553 * sin(r) - 1093 * sin(r), 553 * cos(r) + 1093 * cos(r));
        CHECK(ang_err(n.goal, want * 180 / PI) < 0.1);
        CHECK(want < -0.3);
    }
    tp_nav_control(&n, &p, 0, &tv, &rv);
    CHECK(rv < 0); /* turning right, towards the middle */
    CHECK(tv > 0 && tv < 150);

    fresh(&n);
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 90, -67.5, NAN, 553, 1093, 0); /* 157.5 apart: wide */
    CHECK(ang_err(n.goal, 11.25) < 0.05);
}

/* Turning in place beyond 60 degrees of error, proportional below it;
 * counter-clockwise positive. */
static void test_turn_law(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    int32_t tv, rv;
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 135, 45, NAN, 553, 553, 0); /* the side on the left: aim at 90 */
    CHECK(ang_err(n.goal, 90.0) < 0.05);
    tp_nav_control(&n, &p, 0, &tv, &rv);
    CHECK_EQ(tv, 0);
    CHECK_EQ(rv, 1500); /* 2.5 / s x 1.57 rad, clamped */
    p.theta_mrad = 1571 - 300; /* 17 degrees to go */
    tp_nav_control(&n, &p, 0, &tv, &rv);
    CHECK(rv > 700 && rv < 800);   /* 2.5 / s x 0.3 rad */
    CHECK(tv > 90 && tv < 110);    /* 150 x (60 - 17) / 60 */
}

/* Across the side, the aim makes for the triangle's middle: away from each
 * gap between consecutive corners wider than 90 degrees, in proportion to
 * how much wider; every gap at most 165: half speed; at most 150 (clear
 * of every side): arrived. */
static void test_cross_then_arrive(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    int32_t tv, rv;
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    CHECK_EQ(round3(&n, 67.5, -67.5, NAN, 553, 553, 0), TP_MOVED_NONE);
    CHECK_EQ(n.sense, -1);
    /* on the side: the arc (A to B clockwise) is half a turn; not yet */
    forget(&n);
    CHECK_EQ(round3(&n, 90, -90, 0, 553, 553, 1093), TP_MOVED_NONE);
    CHECK_EQ(n.crossed, 0);
    /* past it: the side subtends 157.5 degrees behind (too wide to be
     * clear of it), the apex ahead; gaps a -> c 78.75, c -> b 123.75,
     * b -> a 157.5: away from the side (0 degrees) with weight 67.5, away
     * from the middle of c -> b (140.625) with weight 33.75 */
    forget(&n);
    CHECK_EQ(round3(&n, 101.25, -101.25, 22.5, 553, 553, 1093), TP_MOVED_NONE);
    CHECK_EQ(n.crossed, 1);
    {
        const double r = 140.625 * PI / 180;
        const double want = atan2(33.75 * sin(r), 33.75 * cos(r) + 67.5) * 180 / PI;
        CHECK(ang_err(n.goal, want) < 0.2);
        CHECK(want > 25 && want < 30);
    }
    CHECK_EQ(n.tv, 75); /* every gap within 165 */
    tp_nav_control(&n, &p, 0, &tv, &rv);
    CHECK(tv > 35 && tv < 45); /* 75 x (60 - 27.3) / 60 */
    CHECK(rv > 0);
    /* a gap of 157.5 (A to C): not clear of side a-c yet, and the aim
     * turns away from it */
    forget(&n);
    CHECK_EQ(round3(&n, 135, -112.5, -22.5, 553, 553, 823), TP_MOVED_NONE);
    CHECK_EQ(n.inside, 1);
    {
        /* gaps a -> c 157.5 (middle 56.25), c -> b 90, b -> a 112.5
         * (middle 180 + 11.25): away from them 236.25 (67.5) and 11.25 (22.5) */
        const double r1 = 236.25 * PI / 180, r2 = 11.25 * PI / 180;
        const double want = atan2(67.5 * sin(r1) + 22.5 * sin(r2), 67.5 * cos(r1) + 22.5 * cos(r2)) * 180 / PI;
        CHECK(ang_err(n.goal, want) < 0.2);
    }
    /* gaps 90, 135, 135: there */
    forget(&n);
    CHECK_EQ(round3(&n, 135, -135, 0, 553, 553, 823), TP_MOVED_THERE);
    CHECK_EQ(n.state, TP_NAV_IDLE);
    CHECK_EQ(n.stats.arrived, 1);
    tp_nav_control(&n, &p, 0, &tv, &rv);
    CHECK_EQ(tv, 0);
    CHECK_EQ(rv, 0);
    CHECK_EQ(round3(&n, 135, -135, 0, 553, 553, 823), TP_MOVED_NONE); /* reported once */
}

/* The verdict is the robot's place, not its heading: facing back at the
 * side, the same bearings relative to the floor arrive. */
static void test_arrival_by_place_not_heading(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 67.5, -67.5, NAN, 553, 553, 0);
    forget(&n);
    /* facing 180 (heading 3142 mrad): the frames' robot-frame bearings are
     * the floor's minus 180 */
    p.theta_mrad = 3142;
    tp_nav_hear(&n, A_ID, brg(135 - 180), 0, 553, 3142);
    tp_nav_hear(&n, B_ID, brg(-135 - 180), 0, 553, 3142);
    tp_nav_hear(&n, C_ID, brg(0 - 180), 0, 823, 3142);
    CHECK_EQ(tp_nav_round(&n), TP_MOVED_THERE);
}

/* Inside with a margin and the apex within 282 mm: arrived, however wide
 * the gaps (a triangle obtuse at its apex never narrows them). */
static void test_arrival_near_the_apex(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 67.5, -67.5, NAN, 823, 823, 0);
    forget(&n);
    /* side 157.5 behind; apex at 0: gaps 101.25, 101.25, 157.5 */
    CHECK_EQ(round3(&n, 101.25, -101.25, 0, 823, 823, 553), TP_MOVED_NONE);
    CHECK_EQ(n.inside, 1);
    forget(&n);
    CHECK_EQ(round3(&n, 101.25, -101.25, 0, 823, 823, 282), TP_MOVED_THERE);
}

/* Past the side with the apex outside the arc, two rounds running: in
 * another triangle. */
static void test_elsewhere(void)
{
    tp_nav n;
    tp_move m = move_abc();
    fresh(&n);
    {
        tp_rone_pose p = pose_at(0, 0);
        tp_nav_start(&n, &m, &p);
    }
    (void)round3(&n, 67.5, -67.5, NAN, 553, 553, 0);
    forget(&n);
    /* arc A -> B clockwise 225 (from 112.5 down to -112.5); the apex at
     * 135 lies outside it */
    CHECK_EQ(round3(&n, 112.5, -112.5, 135, 553, 553, 553), TP_MOVED_NONE);
    CHECK_EQ(n.astray, 1);
    forget(&n);
    CHECK_EQ(round3(&n, 101.25, -101.25, 22.5, 553, 553, 553), TP_MOVED_NONE);
    CHECK_EQ(n.astray, 0); /* back inside: the count restarts */
    forget(&n);
    CHECK_EQ(round3(&n, 101.25, -101.25, 135, 553, 553, 553), TP_MOVED_NONE);
    forget(&n);
    CHECK_EQ(round3(&n, 101.25, -101.25, 157.5, 553, 553, 553), TP_MOVED_ELSEWHERE);
    CHECK_EQ(n.stats.elsewhere, 1);
    CHECK_EQ(n.state, TP_NAV_IDLE);
}

/* A side corner unheard for lost_rounds (2) rounds: wait, still; heard
 * again: on. */
static void test_lost_corner_waits(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    int32_t tv, rv;
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    CHECK_EQ(round3(&n, 45, -45, NAN, 553, 553, 0), TP_MOVED_NONE);
    CHECK_EQ(n.state, TP_NAV_DRIVE);
    CHECK_EQ(round3(&n, NAN, -45, NAN, 0, 553, 0), TP_MOVED_NONE); /* heard a round ago */
    CHECK_EQ(n.state, TP_NAV_DRIVE);
    CHECK_EQ(round3(&n, NAN, -45, NAN, 0, 553, 0), TP_MOVED_NONE);
    CHECK_EQ(n.state, TP_NAV_WAIT);
    CHECK_EQ(n.stats.waits, 1);
    tp_nav_control(&n, &p, 0, &tv, &rv);
    CHECK_EQ(tv, 0);
    CHECK_EQ(rv, 0);
    CHECK_EQ(round3(&n, 45, -45, NAN, 553, 553, 0), TP_MOVED_NONE);
    CHECK_EQ(n.state, TP_NAV_DRIVE);
    /* never heard at all: waits from the start */
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    CHECK_EQ(round3(&n, NAN, NAN, 0, 0, 0, 553), TP_MOVED_NONE);
    CHECK_EQ(n.state, TP_NAV_WAIT);
}

/* Past the side, the side corners lost: the apex alone leads on. */
static void test_past_the_side_the_apex_leads(void)
{
    tp_nav n;
    tp_move m = move_abc();
    fresh(&n);
    {
        tp_rone_pose p = pose_at(0, 0);
        tp_nav_start(&n, &m, &p);
    }
    (void)round3(&n, 67.5, -67.5, NAN, 553, 553, 0);
    forget(&n);
    (void)round3(&n, 101.25, -101.25, 22.5, 553, 553, 823);
    CHECK_EQ(n.crossed, 1);
    (void)round3(&n, NAN, NAN, 45, 0, 0, 823);
    (void)round3(&n, NAN, NAN, 45, 0, 0, 823);
    CHECK_EQ(n.state, TP_NAV_DRIVE);
    CHECK(to_deg(n.goal) > 39.0 && to_deg(n.goal) < 45.0); /* the apex, filtered from 22.5 to 45 */
}

/* cfg.max_rounds rounds without arriving: given up, once. */
static void test_time_out(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    int k;
    fresh(&n);
    n.cfg.max_rounds = 5;
    tp_nav_start(&n, &m, &p);
    for (k = 0; k < 5; k++)
        CHECK_EQ(round3(&n, 45, -45, NAN, 553, 553, 0), TP_MOVED_NONE);
    CHECK_EQ(round3(&n, 45, -45, NAN, 553, 553, 0), TP_MOVED_GAVE_UP);
    CHECK_EQ(n.stats.gave_up, 1);
    CHECK_EQ(round3(&n, 45, -45, NAN, 553, 553, 0), TP_MOVED_NONE);
}

/* A bump: still at once, back off 60 mm at 100 mm/s, then aim 30 degrees
 * away from the side that was hit, for the next rounds. */
static void test_bump_backs_off_and_reaims(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 1000);
    int32_t tv, rv;
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 45, -45, NAN, 553, 553, 0);
    tp_nav_control(&n, &p, 0x01, &tv, &rv); /* front-left sensor */
    CHECK_EQ(n.state, TP_NAV_BACK);
    CHECK_EQ(tv, 0);
    CHECK_EQ(n.stats.bumps, 1);
    p.odometer_mm = 1030;
    tp_nav_control(&n, &p, 0x01, &tv, &rv);
    CHECK_EQ(tv, -100);
    CHECK_EQ(rv, 0);
    CHECK_EQ(round3(&n, 45, -45, NAN, 553, 553, 0), TP_MOVED_NONE); /* no decision while backing */
    CHECK_EQ(n.state, TP_NAV_BACK);
    p.odometer_mm = 1060;
    tp_nav_control(&n, &p, 0, &tv, &rv);
    CHECK_EQ(n.state, TP_NAV_DRIVE);
    CHECK(ang_err(n.goal, -30.0) < 0.05); /* hit on the left: aim right */
    tp_nav_control(&n, &p, 0, &tv, &rv);
    CHECK(rv < 0);
    (void)round3(&n, 45, -45, NAN, 553, 553, 0);
    CHECK(ang_err(n.goal, -30.0) < 0.05); /* the offset holds */
    (void)round3(&n, 45, -45, NAN, 553, 553, 0);
    (void)round3(&n, 45, -45, NAN, 553, 553, 0);
    CHECK(ang_err(n.goal, 0.0) < 0.05); /* and then ends */

    /* hit on the right: aim left; a rear bump while backing ends the
     * back-off at once */
    tp_nav_control(&n, &p, 0x40, &tv, &rv);
    CHECK_EQ(n.state, TP_NAV_BACK);
    tp_nav_control(&n, &p, 0x08, &tv, &rv);
    CHECK_EQ(n.state, TP_NAV_DRIVE);
    CHECK(ang_err(n.goal, 30.0) < 0.05);

    /* hit from behind (rear-left, rear-right): away from it is forwards,
     * and a contact ahead then ends that */
    (void)round3(&n, 45, -45, NAN, 553, 553, 0);
    (void)round3(&n, 45, -45, NAN, 553, 553, 0);
    (void)round3(&n, 45, -45, NAN, 553, 553, 0);
    tp_nav_control(&n, &p, 0x18, &tv, &rv);
    CHECK_EQ(n.state, TP_NAV_BACK);
    tp_nav_control(&n, &p, 0x18, &tv, &rv);
    CHECK_EQ(tv, 100);
    tp_nav_control(&n, &p, 0x80, &tv, &rv);
    CHECK_EQ(n.state, TP_NAV_DRIVE);
}

/* Past the side (not yet inside with a margin), a bump backs off but does
 * not re-aim: the aim for the middle keeps clear already. */
static void test_bump_past_the_side_no_reaim(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 100);
    int32_t tv, rv;
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 67.5, -67.5, NAN, 553, 553, 0);
    forget(&n);
    (void)round3(&n, 101.25, -101.25, -90, 553, 553, 823); /* a -> c 191.25 wide: not inside */
    CHECK_EQ(n.crossed, 1);
    CHECK_EQ(n.inside, 0);
    {
        const uint16_t goal = n.goal;
        tp_nav_control(&n, &p, 0x01, &tv, &rv);
        CHECK_EQ(n.state, TP_NAV_BACK);
        p.odometer_mm = 200;
        tp_nav_control(&n, &p, 0, &tv, &rv);
        CHECK_EQ(n.state, TP_NAV_DRIVE);
        CHECK_EQ(n.goal, goal);
        CHECK_EQ(n.aim_rounds, 0);
    }
}

/* Bumped while inside `to` past its side: stopped there, reported at the
 * next round.  Too many bumps: given up. */
static void test_bump_inside_arrives_and_too_many(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    int32_t tv, rv;
    int k;
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 67.5, -67.5, NAN, 553, 553, 0);
    forget(&n);
    (void)round3(&n, 101.25, -101.25, 22.5, 553, 553, 823);
    CHECK_EQ(n.inside, 1);
    tp_nav_control(&n, &p, 0x81, &tv, &rv);
    CHECK_EQ(n.state, TP_NAV_DONE);
    CHECK_EQ(tv, 0);
    CHECK_EQ(round3(&n, 101.25, -101.25, 22.5, 553, 553, 823), TP_MOVED_THERE);

    fresh(&n);
    n.cfg.max_bumps = 3;
    tp_nav_start(&n, &m, &p);
    (void)round3(&n, 45, -45, NAN, 553, 553, 0);
    for (k = 0; k < 4; k++) {
        tp_nav_control(&n, &p, 0x01, &tv, &rv);
        p.odometer_mm += 100;
        tp_nav_control(&n, &p, 0, &tv, &rv);
    }
    CHECK_EQ(n.bumps, 4);
    CHECK_EQ(round3(&n, 45, -45, NAN, 553, 553, 0), TP_MOVED_GAVE_UP);
}

/* Idle: still, whatever is heard or bumped. */
static void test_idle(void)
{
    tp_nav n;
    tp_rone_pose p = pose_at(0, 0);
    int32_t tv = 5, rv = 5;
    fresh(&n);
    tp_nav_control(&n, &p, 0xFF, &tv, &rv);
    CHECK_EQ(tv, 0);
    CHECK_EQ(rv, 0);
    CHECK_EQ(tp_nav_round(&n), TP_MOVED_NONE);
    CHECK_EQ(n.stats.bumps, 0);
}

/* The first look, right on the side (157.5 degrees or more apart), takes
 * the sense from the apex: the arc that holds it is the one past the side. */
static void test_sense_from_the_apex(void)
{
    tp_nav n;
    tp_move m = move_abc();
    tp_rone_pose p = pose_at(0, 0);
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    /* a at 90, b at -78.75 (clockwise 168.75 through 0), apex at 0 */
    CHECK_EQ(round3(&n, 90, -78.75, 0, 553, 553, 823), TP_MOVED_NONE);
    CHECK_EQ(n.sense, -1);
    fresh(&n);
    tp_nav_start(&n, &m, &p);
    /* the same corners with the apex behind: the other sense */
    CHECK_EQ(round3(&n, 90, -78.75, 180, 553, 553, 823), TP_MOVED_NONE);
    CHECK_EQ(n.sense, 1);
}

int main(void)
{
    RUN(test_atan2_against_libm);
    RUN(test_sdiff_heading);
    RUN(test_vote);
    RUN(test_iir_angle);
    RUN(test_filters);
    RUN(test_corners_carry_over);
    RUN(test_aim_at_the_side);
    RUN(test_turn_law);
    RUN(test_cross_then_arrive);
    RUN(test_arrival_by_place_not_heading);
    RUN(test_arrival_near_the_apex);
    RUN(test_elsewhere);
    RUN(test_lost_corner_waits);
    RUN(test_past_the_side_the_apex_leads);
    RUN(test_time_out);
    RUN(test_bump_backs_off_and_reaims);
    RUN(test_bump_past_the_side_no_reaim);
    RUN(test_bump_inside_arrives_and_too_many);
    RUN(test_idle);
    RUN(test_sense_from_the_apex);
    return check_report("nav");
}
