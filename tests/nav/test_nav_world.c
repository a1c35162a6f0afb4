/* test_nav_world.c - the navigation controller (firmware/nav) in a closed
 * loop over the emulator's physics (host/csrc/physics.c): an r-one body on
 * its drive train and controller, mapping robots as discs, IR from the
 * geometry, rounds of 500 ms.  No core: each test hands the controller a
 * move and judges where the body really ends up.
 *
 *   - hardware16's equilateral half-metre triangles, into each neighbour
 *     from the middle, every start heading;
 *   - random pairs of triangles (angles 20..140 degrees, sides 0.4..2 m,
 *     the shapes of paper193), from a random point of `from`;
 *   - faults: a corner silent for some rounds, a robot in the way, phantom
 *     bumps; a move begun in the wrong triangle (the controller must say
 *     ELSEWHERE); a corner that never speaks (GAVE_UP at the time-out).
 * What the model covers and does not: physics.h. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "physics.h"
#include "rone_irgeom.h"

#define PI 3.14159265358979323846
#define ROUND_US 500000
#define MAXL 8

typedef struct rig {
    double lx[MAXL], ly[MAXL], lth[MAXL]; /* mapping robots: mm, heading */
    tp_robot_id lid[MAXL];
    int nl;
    double ox, oy; /* an obstacle that is no robot of the move (has_extra) */
    int has_extra;
    tp_pbody body;
    tp_nav nav;
    tp_robot_id silent;   /* frames of this robot dropped ... */
    int silent_rounds;    /* ... for this many more rounds (-1: for ever) */
    double p_phantom;     /* per round, a phantom bump */
    int64_t us;
    uint64_t rng;
    int rounds;
    int waits_seen;
} rig;

static double rnd(rig *g)
{
    g->rng ^= g->rng << 13;
    g->rng ^= g->rng >> 7;
    g->rng ^= g->rng << 17;
    return (double)(g->rng >> 11) / 9007199254740992.0;
}

static void rig_init(rig *g, uint64_t seed)
{
    tp_nav_cfg cfg;
    memset(g, 0, sizeof *g);
    g->rng = seed * 0x9E3779B97F4A7C15ULL + 1;
    g->silent = TP_ROBOT_NONE;
    tp_nav_cfg_default(&cfg);
    tp_nav_init(&g->nav, &cfg);
}

static int rig_add(rig *g, double x, double y)
{
    g->lx[g->nl] = x;
    g->ly[g->nl] = y;
    g->lth[g->nl] = rnd(g) * 2 * PI;
    g->lid[g->nl] = (tp_robot_id)(20 + g->nl);
    return g->nl++;
}

/* One round: 500 ms of driving, then the frames heard, then the verdict. */
static uint8_t rig_round(rig *g)
{
    double ox[MAXL + 1], oy[MAXL + 1];
    tp_rone_pose pose;
    int k, n = g->nl;
    for (k = 0; k < g->nl; k++) {
        ox[k] = g->lx[k];
        oy[k] = g->ly[k];
    }
    if (g->has_extra) {
        ox[n] = g->ox;
        oy[n] = g->oy;
        n++;
    }
    if (g->p_phantom > 0 && rnd(g) < g->p_phantom)
        g->body.phantom = (uint8_t)(1u << (unsigned)(rnd(g) * 8));
    g->us += ROUND_US;
    while (g->us >= TP_PHYS_PERIOD_US) {
        int32_t tv, rv;
        tp_pbody_pose(&g->body, &pose);
        tp_nav_control(&g->nav, &pose, g->body.bumps, &tv, &rv);
        tp_pbody_command(&g->body, tv, rv);
        tp_pbody_period(&g->body, ox, oy, n, TP_PHYS_BODY_R_MM);
        g->us -= TP_PHYS_PERIOD_US;
    }
    tp_pbody_pose(&g->body, &pose);
    for (k = 0; k < g->nl; k++) {
        tp_phys_heard h;
        if (g->lid[k] == g->silent && g->silent_rounds != 0)
            continue;
        if (tp_phys_ir(g->body.x, g->body.y, g->body.th, g->lx[k], g->ly[k], g->lth[k], TP_IRGEOM_HALF,
                       TP_IRGEOM_HALF, &h))
            tp_nav_hear(&g->nav, g->lid[k], h.bearing, h.flags, h.range_mm, pose.theta_mrad);
    }
    if (g->silent_rounds > 0)
        g->silent_rounds--;
    g->rounds++;
    if (g->nav.state == TP_NAV_WAIT)
        g->waits_seen++;
    return tp_nav_round(&g->nav);
}

static int in_tri(const rig *g, int a, int b, int c, double x, double y)
{
    const double d1 = (g->lx[b] - g->lx[a]) * (y - g->ly[a]) - (g->ly[b] - g->ly[a]) * (x - g->lx[a]);
    const double d2 = (g->lx[c] - g->lx[b]) * (y - g->ly[b]) - (g->ly[c] - g->ly[b]) * (x - g->lx[b]);
    const double d3 = (g->lx[a] - g->lx[c]) * (y - g->ly[c]) - (g->ly[a] - g->ly[c]) * (x - g->lx[c]);
    return (d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0);
}

/* Start the move across (a, b) into the triangle with apex c, hearing the
 * corners one round first (as a patroller that stood in `from`); run it to
 * its end, or max rounds.  Returns the verdict (TP_MOVED_NONE: none). */
static uint8_t rig_move(rig *g, int a, int b, int c, int max)
{
    tp_move m;
    tp_rone_pose pose;
    uint8_t r = TP_MOVED_NONE;
    m.from = 1;
    m.to = 2;
    m.side_a = g->lid[a];
    m.side_b = g->lid[b];
    m.apex = g->lid[c];
    m.owner = g->lid[c];
    (void)rig_round(g);
    tp_pbody_pose(&g->body, &pose);
    tp_nav_start(&g->nav, &m, &pose);
    g->rounds = 0;
    while (r == TP_MOVED_NONE && g->rounds < max)
        r = rig_round(g);
    return r;
}

/* c such that the triangle a, b, c has angles alpha at a and beta at b,
 * on the left of a -> b (side = +1) or the right (-1) */
static void apex_of(double ax, double ay, double bx, double by, double alpha, double beta, int side,
                    double *cx, double *cy)
{
    const double L = hypot(bx - ax, by - ay), gamma = PI - alpha - beta;
    const double d = L * sin(beta) / sin(gamma); /* |ac| */
    const double t = atan2(by - ay, bx - ax) + side * alpha;
    *cx = ax + d * cos(t);
    *cy = ay + d * sin(t);
}

/* ---- hardware16 ----------------------------------------------------------------- */

/* From the middle of an equilateral half-metre triangle into each of its
 * three neighbours, from twelve headings: always there, inside `to`, in
 * few rounds and without a bump. */
static void test_equilateral_every_side_every_heading(void)
{
    const double s = 500.0, h = s * sqrt(3) / 2;
    int side, k, worst = 0, total = 0, bumps = 0;
    for (side = 0; side < 3; side++)
        for (k = 0; k < 12; k++) {
            rig g;
            int a, b, c, d[3], ok;
            uint8_t r;
            rig_init(&g, (uint64_t)(side * 100 + k + 1));
            /* the middle triangle and its three neighbours */
            d[0] = rig_add(&g, 0, 0);
            d[1] = rig_add(&g, s, 0);
            d[2] = rig_add(&g, s / 2, h);
            a = d[side];
            b = d[(side + 1) % 3];
            {
                double cx, cy;
                apex_of(g.lx[b], g.ly[b], g.lx[a], g.ly[a], PI / 3, PI / 3, 1, &cx, &cy);
                c = rig_add(&g, cx, cy);
            }
            tp_pbody_init(&g.body, s / 2, h / 3, k * PI / 6);
            r = rig_move(&g, a, b, c, 40);
            ok = r == TP_MOVED_THERE && in_tri(&g, a, b, c, g.body.x, g.body.y);
            CHECK(ok);
            if (!ok)
                fprintf(stderr, "side %d heading %d: verdict %d at (%.0f, %.0f) after %d rounds\n", side, k,
                        r, g.body.x, g.body.y, g.rounds);
            if (g.rounds > worst)
                worst = g.rounds;
            total += g.rounds;
            bumps += g.nav.stats.bumps;
        }
    CHECK(worst <= 10);
    CHECK_EQ(bumps, 0);
    printf("  equilateral 0.5 m: 36 moves, %.1f rounds each on average, %d at most\n", total / 36.0, worst);
}

/* ---- random shapes ----------------------------------------------------------------- */

static void random_pair(rig *g, int *a, int *b, int *c, int *d)
{
    for (;;) {
        const double L = 400 + rnd(g) * 1600;
        double al = (20 + rnd(g) * 100) * PI / 180, be = (20 + rnd(g) * 100) * PI / 180;
        double al2 = (20 + rnd(g) * 100) * PI / 180, be2 = (20 + rnd(g) * 100) * PI / 180;
        double cx, cy, dx, dy, longest;
        if (al + be > 160 * PI / 180 || al2 + be2 > 160 * PI / 180)
            continue;
        g->nl = 0;
        *a = rig_add(g, 0, 0);
        *b = rig_add(g, L, 0);
        apex_of(0, 0, L, 0, al, be, 1, &cx, &cy);   /* to: above */
        apex_of(0, 0, L, 0, al2, be2, -1, &dx, &dy); /* from: below */
        longest = fmax(fmax(hypot(cx, cy), hypot(cx - L, cy)), fmax(hypot(dx, dy), hypot(dx - L, dy)));
        if (longest > 2000 || fmin(fmin(hypot(cx, cy), hypot(cx - L, cy)), fmin(hypot(dx, dy), hypot(dx - L, dy))) < 400)
            continue;
        *c = rig_add(g, cx, cy);
        *d = rig_add(g, dx, dy);
        return;
    }
}

/* A point well inside triangle (a, b, d): random barycentric weights of
 * at least 0.2 each. */
static void inside_point(rig *g, int a, int b, int d, double *x, double *y)
{
    double u = 0.2 + 0.6 * rnd(g), v = 0.2 + (0.8 - u) * rnd(g);
    double w = 1 - u - v;
    if (w < 0.2) {
        w = 0.2;
        v = 1 - u - w;
    }
    *x = u * g->lx[a] + v * g->lx[b] + w * g->lx[d];
    *y = u * g->ly[a] + v * g->ly[b] + w * g->ly[d];
}

static void test_random_shapes(void)
{
    int k, there = 0, inside = 0, trials = 400, worst = 0;
    long rounds = 0, bumps = 0;
    for (k = 0; k < trials; k++) {
        rig g;
        int a, b, c, d;
        double x, y;
        uint8_t r;
        rig_init(&g, (uint64_t)(1000 + k));
        random_pair(&g, &a, &b, &c, &d);
        inside_point(&g, a, b, d, &x, &y);
        tp_pbody_init(&g.body, x, y, rnd(&g) * 2 * PI);
        r = rig_move(&g, k & 1 ? b : a, k & 1 ? a : b, c, 120);
        there += r == TP_MOVED_THERE;
        inside += r == TP_MOVED_THERE && in_tri(&g, a, b, c, g.body.x, g.body.y);
        if (r != TP_MOVED_THERE || !in_tri(&g, a, b, c, g.body.x, g.body.y))
            fprintf(stderr, "shape %d: verdict %d at (%.0f, %.0f), to (%.0f %.0f) (%.0f %.0f) (%.0f %.0f)\n", k, r,
                    g.body.x, g.body.y, g.lx[a], g.ly[a], g.lx[b], g.ly[b], g.lx[c], g.ly[c]);
        rounds += g.rounds;
        bumps += g.nav.stats.bumps;
        if (g.rounds > worst)
            worst = g.rounds;
    }
    CHECK_EQ(there, trials);
    CHECK_EQ(inside, trials);
    printf("  random shapes: %d moves, %d there and inside, %.1f rounds each, %d at most, %ld bumps\n", trials,
           inside, (double)rounds / trials, worst, bumps);
}

/* ---- faults ------------------------------------------------------------------------- */

/* A side corner silent for 4 rounds mid-move: the controller waits (still)
 * and the move completes. */
static void test_a_corner_silent_for_some_rounds(void)
{
    int k, done = 0, waited = 0;
    for (k = 0; k < 40; k++) {
        rig g;
        int a, b, c, d;
        double x, y;
        tp_move m;
        tp_rone_pose pose;
        uint8_t r = TP_MOVED_NONE;
        rig_init(&g, (uint64_t)(5000 + k));
        random_pair(&g, &a, &b, &c, &d);
        inside_point(&g, a, b, d, &x, &y);
        tp_pbody_init(&g.body, x, y, rnd(&g) * 2 * PI);
        m.from = 1;
        m.to = 2;
        m.side_a = g.lid[a];
        m.side_b = g.lid[b];
        m.apex = g.lid[c];
        m.owner = g.lid[c];
        (void)rig_round(&g);
        tp_pbody_pose(&g.body, &pose);
        tp_nav_start(&g.nav, &m, &pose);
        g.rounds = 0;
        (void)rig_round(&g);
        g.silent = k & 1 ? g.lid[a] : g.lid[b];
        g.silent_rounds = 4;
        while (r == TP_MOVED_NONE && g.rounds < 120)
            r = rig_round(&g);
        done += r == TP_MOVED_THERE && in_tri(&g, a, b, c, g.body.x, g.body.y);
        waited += g.waits_seen > 0;
    }
    CHECK_EQ(done, 40);
    CHECK(waited >= 30); /* lost_rounds = 2: a silence of 4 rounds is waited out */
    printf("  a side corner silent for 4 rounds: 40 moves, %d there, %d of them waited\n", done, waited);
}

/* A robot in the way (a disc on the line from the start to the side's
 * middle): the controller bumps, backs off, re-aims, and gets there. */
static void test_a_robot_in_the_way(void)
{
    int k, done = 0, bumped = 0;
    for (k = 0; k < 20; k++) {
        rig g;
        const double s = 1000.0, h = s * sqrt(3) / 2;
        int a, b, c;
        uint8_t r;
        double sx = s / 2 + (k - 10) * 8.0, sy = -h / 3; /* the start, below the side */
        rig_init(&g, (uint64_t)(7000 + k));
        a = rig_add(&g, 0, 0);
        b = rig_add(&g, s, 0);
        c = rig_add(&g, s / 2, h);
        (void)rig_add(&g, s / 2, -h); /* from's third corner */
        g.has_extra = 1;              /* halfway to the side */
        g.ox = s / 2;
        g.oy = sy / 2;
        tp_pbody_init(&g.body, sx, sy, PI / 2);
        r = rig_move(&g, a, b, c, 120);
        done += r == TP_MOVED_THERE && in_tri(&g, a, b, c, g.body.x, g.body.y);
        bumped += g.nav.stats.bumps > 0;
    }
    CHECK_EQ(done, 20);
    CHECK(bumped >= 15);
    printf("  a robot in the way: 20 moves, %d there, %d bumped into it first\n", done, bumped);
}

/* Phantom bumps, one round in five: moves complete. */
static void test_phantom_bumps(void)
{
    int k, done = 0;
    long bumps = 0;
    for (k = 0; k < 60; k++) {
        rig g;
        int a, b, c, d;
        double x, y;
        uint8_t r;
        rig_init(&g, (uint64_t)(9000 + k));
        random_pair(&g, &a, &b, &c, &d);
        inside_point(&g, a, b, d, &x, &y);
        tp_pbody_init(&g.body, x, y, rnd(&g) * 2 * PI);
        g.p_phantom = 0.2;
        r = rig_move(&g, a, b, c, 120);
        done += r == TP_MOVED_THERE && in_tri(&g, a, b, c, g.body.x, g.body.y);
        bumps += g.nav.stats.bumps;
    }
    CHECK_EQ(done, 60);
    CHECK(bumps > 60);
    printf("  phantom bumps one round in five: 60 moves, %d there, %ld bumps felt\n", done, bumps);
}

/* A move begun in the wrong place: the core believes the robot stands in
 * `from` below side (a, b), but it was carried into the triangle beyond
 * side (b, c) of `to`.  It makes for side (a, b) all the same, which it
 * reaches through `to` and crosses the wrong way, into `from`: there the
 * corners do not surround it, and the controller says ELSEWHERE (the core
 * then locates itself by the bearings). */
static void test_a_move_begun_in_the_wrong_triangle(void)
{
    int k, elsewhere = 0;
    for (k = 0; k < 12; k++) {
        rig g;
        const double s = 800.0, h = s * sqrt(3) / 2;
        int a, b, c;
        uint8_t r;
        double ex, ey;
        rig_init(&g, (uint64_t)(11000 + k));
        a = rig_add(&g, 0, 0);
        b = rig_add(&g, s, 0);
        c = rig_add(&g, s / 2, h);
        (void)rig_add(&g, s / 2, -h);                          /* from's third corner */
        apex_of(s, 0, s / 2, h, PI / 3, PI / 3, -1, &ex, &ey); /* beyond (b, c) */
        (void)rig_add(&g, ex, ey);
        tp_pbody_init(&g.body, (s + s / 2 + ex) / 3, (h + ey) / 3, k * PI / 6);
        r = rig_move(&g, a, b, c, 120);
        elsewhere += r == TP_MOVED_ELSEWHERE && g.body.y < 0;
        if (r != TP_MOVED_ELSEWHERE)
            fprintf(stderr, "wrong triangle %d: verdict %d at (%.0f, %.0f)\n", k, r, g.body.x, g.body.y);
    }
    CHECK_EQ(elsewhere, 12);
}

/* A side corner that never speaks: the controller waits, and gives up at
 * the time-out. */
static void test_a_corner_never_heard_times_out(void)
{
    rig g;
    int a, b, c;
    uint8_t r;
    rig_init(&g, 13);
    g.nav.cfg.max_rounds = 30;
    a = rig_add(&g, 0, 0);
    b = rig_add(&g, 600, 0);
    c = rig_add(&g, 300, 520);
    (void)rig_add(&g, 300, -520);
    g.silent = g.lid[b];
    g.silent_rounds = -1;
    tp_pbody_init(&g.body, 300, -170, 0);
    r = rig_move(&g, a, b, c, 100);
    CHECK_EQ(r, TP_MOVED_GAVE_UP);
    CHECK_EQ(g.rounds, 31);
    CHECK(fabs(g.body.x - 300) < 1 && fabs(g.body.y + 170) < 1); /* it never moved */
}

int main(void)
{
    RUN(test_equilateral_every_side_every_heading);
    RUN(test_random_shapes);
    RUN(test_a_corner_silent_for_some_rounds);
    RUN(test_a_robot_in_the_way);
    RUN(test_phantom_bumps);
    RUN(test_a_move_begun_in_the_wrong_triangle);
    RUN(test_a_corner_never_heard_times_out);
    return check_report("nav_world");
}
