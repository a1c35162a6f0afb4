/* nav.c - the patroller's navigation (see tripatrol/nav.h). */
#include "tripatrol/nav.h"

#include <string.h>

#define NAV_C_HEARD 0x01u   /* a frame this round */
#define NAV_C_BEARING 0x02u /* the filters hold a bearing */

#define NAV_HALF 32768  /* half a turn */
#define NAV_MARGIN 2048 /* 11.25 degrees: one half of an IR direction */
#define NAV_DEG45 8192
#define NAV_DEG60 10923
#define NAV_DEG90 16384
#define NAV_WIDE 27307      /* 150 degrees: a side this wide is aimed at along the bisector */
#define NAV_SENSE_ASK 28672 /* 157.5 degrees: a first look this near the side asks the apex */
#define NAV_SLOW 30037      /* 165 degrees: every gap this narrow, half speed */
#define NAV_NEAR_SIDE 29127 /* 160 degrees: this near another side, a quarter */
#define NAV_AIM_ROUNDS 3
#define NAV_ASTRAY_ROUNDS 2
#define NAV_SIGNAL_MASK 0x0Fu /* the r-one's 4 rounds of history */
/* bump sensors: 0..3 on the left (22.5..157.5 deg), 2..5 the rear half */
#define NAV_BUMP_LEFT 0x0Fu
#define NAV_BUMP_REAR 0x3Cu
#define NAV_BUMP_AHEAD 0xC3u

/* round(atan(k / 32) * 65536 / (2 pi)), k = 0..32 */
static const uint16_t nav_atan_tab[33] = {0,    326,  651,  975,  1297, 1617, 1933, 2246, 2555,
                                          2860, 3159, 3453, 3742, 4025, 4302, 4572, 4836, 5094,
                                          5344, 5589, 5826, 6058, 6282, 6500, 6712, 6917, 7117,
                                          7310, 7498, 7679, 7856, 8026, 8192};

/* ---- angles ----------------------------------------------------------------- */

uint16_t tp_nav_atan2(int32_t y, int32_t x)
{
    uint32_t ax = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
    uint32_t ay = y < 0 ? 0u - (uint32_t)y : (uint32_t)y;
    uint32_t lo = ay <= ax ? ay : ax, hi = ay <= ax ? ax : ay, t, i, a;
    if (hi == 0)
        return 0;
    while (hi >= 0x8000u) { /* lo / hi, both under 2^15: a 32-bit quotient */
        hi >>= 1;
        lo >>= 1;
    }
    t = ((lo << 16) + hi / 2u) / hi; /* Q16, 0..65536, rounded */
    i = t >> 11;
    a = i >= 32 ? nav_atan_tab[32]
                : nav_atan_tab[i] +
                      (((uint32_t)(nav_atan_tab[i + 1] - nav_atan_tab[i]) * (t & 0x7FFu) + 1024u) >>
                       11);
    if (ay > ax)
        a = 16384u - a;
    if (x < 0)
        a = 32768u - a;
    if (y < 0)
        a = 65536u - a;
    return (uint16_t)a;
}

int32_t tp_nav_sdiff(uint16_t a, uint16_t b)
{
    int32_t d = (int32_t)(uint16_t)(a - b);
    return d >= NAV_HALF ? d - TP_NAV_TURN : d;
}

uint16_t tp_nav_iir_angle(uint16_t avg, uint16_t now, int32_t alpha)
{
    int32_t x = alpha * tp_rone_cos_q15(now) + (100 - alpha) * tp_rone_cos_q15(avg);
    int32_t y = alpha * tp_rone_sin_q15(now) + (100 - alpha) * tp_rone_sin_q15(avg);
    return tp_nav_atan2(y, x);
}

uint16_t tp_nav_vote(const uint16_t h[3])
{
    /* |h0 - h1| < 45 degrees, |h0 - h2| < 90, as one unsigned compare each */
    const uint16_t d01 = (uint16_t)(h[0] - h[1] + NAV_DEG45),
                   d02 = (uint16_t)(h[0] - h[2] + 2 * NAV_DEG45);
    return (d01 < 2 * NAV_DEG45 && d01 != 0) || (d02 < 4 * NAV_DEG45 && d02 != 0) ? h[0] : h[1];
}

uint16_t tp_nav_heading(int32_t theta_mrad)
{
    /* tp_rone_bam takes 0 .. 4 pi urad; odometry gives -pi .. pi, and
     * anything beyond two turns either way reads as 0 */
    if ((uint32_t)(theta_mrad + 6283) > 12566u)
        theta_mrad = 0;
    return tp_rone_bam((uint32_t)(theta_mrad * 1000 + TP_RONE_2PI_URAD));
}

/* ---- set-up ----------------------------------------------------------------- */

void tp_nav_cfg_default(tp_nav_cfg *cfg)
{
    cfg->cruise_mms = 150;
    cfg->back_mms = 100;
    cfg->back_mm = 60;
    cfg->turn_gain = 250;
    cfg->rv_max = 1500;
    cfg->arrive_gap = 27307; /* 150 degrees */
    cfg->max_rounds = 120;
    cfg->lost_rounds = 2;
    cfg->max_bumps = 12;
    cfg->reaim_deg = 30;
}

static void nav_corner_reset(tp_nav_corner *c, tp_robot_id id)
{
    memset(c, 0, sizeof *c);
    c->id = id;
}

void tp_nav_init(tp_nav *n, const tp_nav_cfg *cfg)
{
    int k;
    memset(n, 0, sizeof *n); /* idle (TP_NAV_IDLE 0), counters 0 */
    n->cfg = *cfg;
    for (k = 0; k < 3; k++)
        n->c[k].id = TP_ROBOT_NONE;
    n->back_dir = -1;
}

/* ---- the filters -------------------------------------------------------------- */

void tp_nav_hear(tp_nav *n, tp_robot_id id, tp_bearing bearing, uint8_t flags, uint16_t range_mm,
                 int32_t heading_mrad)
{
    tp_nav_corner *c = NULL;
    int k;
    if (id == TP_ROBOT_NONE)
        return;
    for (k = 0; k < 3 && c == NULL; k++)
        if (n->c[k].id == id)
            c = &n->c[k];
    if (c == NULL)
        return;
    if (!(flags & TP_NAV_F_NO_BEARING)) {
        const uint16_t b = (uint16_t)(((uint16_t)bearing << 8) + tp_nav_heading(heading_mrad));
        if (!(c->flags & NAV_C_BEARING)) { /* new: the raw value */
            c->hist[0] = c->hist[1] = c->hist[2] = b;
            c->bearing = b;
            c->flags |= NAV_C_BEARING;
        } else {
            c->hist[2] = c->hist[1];
            c->hist[1] = c->hist[0];
            c->hist[0] = b;
            c->bearing = tp_nav_iir_angle(c->bearing, tp_nav_vote(c->hist), 75);
        }
    }
    if (range_mm != 0)
        c->range_mm = c->range_mm == 0 ? range_mm : (uint16_t)((range_mm + c->range_mm) / 2u);
    c->flags |= NAV_C_HEARD;
}

/* A round closes: each corner's history moves on; silent for 4 rounds, it
 * is forgotten (its bearing and range). */
static void nav_filters_round(tp_nav *n)
{
    int k;
    for (k = 0; k < 3; k++) {
        tp_nav_corner *c = &n->c[k];
        c->signal = (uint8_t)(((c->signal << 1) | (c->flags & NAV_C_HEARD)) & NAV_SIGNAL_MASK);
        c->flags &= (uint8_t)~NAV_C_HEARD;
        if (c->signal == 0) {
            c->flags = 0;
            c->range_mm = 0;
        }
    }
}

/* Heard in the last lost_rounds rounds (or this one), with a bearing. */
static int nav_usable(const tp_nav *n, const tp_nav_corner *c)
{
    const unsigned recent = (1u << n->cfg.lost_rounds) - 1u;
    return c->id != TP_ROBOT_NONE && (c->flags & NAV_C_BEARING) &&
           ((c->flags & NAV_C_HEARD) || (c->signal & recent));
}

/* ---- the move ------------------------------------------------------------------ */

void tp_nav_start(tp_nav *n, const tp_move *m, const tp_rone_pose *pose)
{
    tp_nav_corner old[3], *c = n->c;
    const tp_robot_id ids[3] = {m->side_a, m->side_b, m->apex};
    int k, j;
    memcpy(old, c, sizeof old);
    for (k = 0; k < 3; k++) { /* a corner of the last move keeps its filters */
        nav_corner_reset(&c[k], ids[k]);
        for (j = 0; j < 3; j++)
            if (old[j].id == ids[k] && ids[k] != TP_ROBOT_NONE)
                c[k] = old[j];
    }
    n->state = TP_NAV_DRIVE;
    n->sense = 0;
    n->crossed = 0;
    n->rounds = 0;
    n->bumps = 0;
    n->astray = 0;
    n->aim_rounds = 0;
    n->result = TP_MOVED_NONE;
    n->inside = 0;
    n->tv = 0;
    n->goal = tp_nav_heading(pose->theta_mrad);
    n->stats.moves++;
}

static void nav_end(tp_nav *n, uint8_t result)
{
    n->state = TP_NAV_IDLE;
    n->result = result;
    n->tv = 0;
    if (result == TP_MOVED_THERE)
        n->stats.arrived++;
    else if (result == TP_MOVED_ELSEWHERE)
        n->stats.elsewhere++;
    else
        n->stats.gave_up++;
}

/* Past the side, with the apex heard: away from each gap between
 * consecutive corners wider than a right angle, in proportion to how much
 * wider (the widest gap is the side the robot is nearest, seen from it),
 * so that the robot makes for the triangle's middle, where no gap is wide;
 * the arc's bisector (away from the side crossed) while nothing is wider. */
static uint16_t nav_centre(const tp_nav *n, uint16_t arc, uint16_t mid)
{
    const uint16_t A = n->c[0].bearing, C = n->c[2].bearing;
    const int32_t s = n->sense;
    const uint16_t off = (uint16_t)(s * (int32_t)(uint16_t)(C - A));
    /* the gaps a -> c, c -> b (in the sense of the arc) and b -> a (the side) */
    const int32_t gap[3] = {off, (int32_t)arc - off, TP_NAV_TURN - (int32_t)arc};
    const uint16_t from[3] = {A, C, (uint16_t)(A + s * (int32_t)arc)};
    int32_t x = 0, y = 0;
    int k;
    if (off >= arc)
        return mid;
    for (k = 0; k < 3; k++) {
        const int32_t wgt = (gap[k] - NAV_DEG90) >> 4; /* 0 .. 1024 */
        const uint16_t away = (uint16_t)(from[k] + s * gap[k] / 2 + NAV_HALF);
        if (wgt <= 0)
            continue;
        x += wgt * tp_rone_cos_q15(away);
        y += wgt * tp_rone_sin_q15(away);
    }
    return (x == 0 && y == 0) ? mid : tp_nav_atan2(y, x);
}

/* The aim and the judgement of one round (or of the move's first look). */
static uint8_t nav_decide(tp_nav *n)
{
    const tp_nav_corner *a = &n->c[0], *b = &n->c[1], *c = &n->c[2];
    const int ua = nav_usable(n, a), ub = nav_usable(n, b), uc = nav_usable(n, c);
    const int32_t gap = n->cfg.arrive_gap;
    uint16_t arc, mid, goal;

    if (!ua || !ub) {
        n->inside = 0;
        if (!n->crossed || !uc) { /* lost the side: wait for it */
            n->state = TP_NAV_WAIT;
            n->stats.waits++;
            return TP_MOVED_NONE;
        }
        n->state = TP_NAV_DRIVE; /* past the side: the apex will do */
        n->goal = (uint16_t)(c->bearing + (n->aim_rounds ? n->aim : 0));
        n->tv = (int16_t)(n->cfg.cruise_mms / 2);
        return TP_MOVED_NONE;
    }
    n->state = TP_NAV_DRIVE;
    if (n->sense == 0) {
        const int32_t d = tp_nav_sdiff(b->bearing, a->bearing);
        if (uc &&
            (d > NAV_SENSE_ASK || d < -NAV_SENSE_ASK)) /* on the side: the apex lies past it */
            n->sense =
                (uint16_t)(c->bearing - a->bearing) < (uint16_t)(b->bearing - a->bearing) ? 1 : -1;
        else
            n->sense = d >= 0 ? 1 : -1;
    }
    arc = (uint16_t)(n->sense * (int32_t)(uint16_t)(b->bearing - a->bearing));
    mid = (uint16_t)(a->bearing + n->sense * (int32_t)(arc / 2u));
    if (!n->crossed && arc > NAV_HALF + NAV_MARGIN)
        n->crossed = 1;
    else if (n->crossed && arc < NAV_HALF - NAV_MARGIN)
        n->crossed = 0; /* pushed back */

    goal = mid;
    if (!n->crossed && a->range_mm != 0 && b->range_mm != 0 &&
        arc < NAV_WIDE) /* the side's middle */
        goal = tp_nav_atan2((int32_t)a->range_mm * tp_rone_sin_q15(a->bearing) +
                                (int32_t)b->range_mm * tp_rone_sin_q15(b->bearing),
                            (int32_t)a->range_mm * tp_rone_cos_q15(a->bearing) +
                                (int32_t)b->range_mm * tp_rone_cos_q15(b->bearing));
    else if (n->crossed && uc)
        goal = nav_centre(n, arc, mid);
    /* half speed through the side itself (the verdict on having crossed
     * comes a round late, and a corner may be near) */
    n->tv = (int16_t)(arc > NAV_WIDE ? n->cfg.cruise_mms / 2 : n->cfg.cruise_mms);
    n->goal = (uint16_t)(goal + (n->aim_rounds ? n->aim : 0));

    n->inside = 0;
    if (!n->crossed || !uc) {
        n->astray = 0;
        return TP_MOVED_NONE;
    }
    {
        const int32_t off = (uint16_t)(n->sense * (int32_t)(uint16_t)(c->bearing - a->bearing));
        const int32_t g1 = off, g2 = (int32_t)arc - off, gf = TP_NAV_TURN - (int32_t)arc;
        if (off >= (int32_t)arc || g1 > NAV_HALF + NAV_MARGIN || g2 > NAV_HALF + NAV_MARGIN) {
            /* past the side, but the corners do not surround the robot:
             * it left `to` through another side */
            if (++n->astray >= NAV_ASTRAY_ROUNDS)
                return TP_MOVED_ELSEWHERE;
            n->tv = 0; /* still, until the next round confirms it */
            return TP_MOVED_NONE;
        }
        n->astray = 0;
        n->inside = g1 <= NAV_HALF - NAV_MARGIN && g2 <= NAV_HALF - NAV_MARGIN &&
                    gf <= NAV_HALF - NAV_MARGIN;
        if (gf <= gap && g1 <= gap && g2 <= gap)
            return TP_MOVED_THERE;
        /* slower near the sides it must not cross (a thin triangle is
         * soon crossed), and nearly there */
        if (g1 > NAV_NEAR_SIDE || g2 > NAV_NEAR_SIDE)
            n->tv = (int16_t)(n->cfg.cruise_mms / 4);
        else if (g1 > gap || g2 > gap || gf <= NAV_SLOW)
            n->tv = (int16_t)(n->cfg.cruise_mms / 2);
        if (n->inside && c->range_mm != 0 && c->range_mm <= TP_NAV_NEAR_MM)
            return TP_MOVED_THERE;
    }
    return TP_MOVED_NONE;
}

uint8_t tp_nav_round(tp_nav *n)
{
    uint8_t r;
    nav_filters_round(n);
    if (n->state == TP_NAV_IDLE)
        return TP_MOVED_NONE;
    if (n->state == TP_NAV_DONE) { /* ended between rounds */
        r = n->result;
        nav_end(n, r);
        return r;
    }
    n->rounds = tp_sat_inc8(n->rounds);
    if (n->rounds > n->cfg.max_rounds || n->bumps > n->cfg.max_bumps) {
        nav_end(n, TP_MOVED_GAVE_UP);
        return TP_MOVED_GAVE_UP;
    }
    if (n->aim_rounds)
        n->aim_rounds--;
    if (n->state == TP_NAV_BACK)
        return TP_MOVED_NONE;
    r = nav_decide(n);
    if (r != TP_MOVED_NONE)
        nav_end(n, r);
    return r;
}

/* ---- the wheels ------------------------------------------------------------------- */

static int32_t nav_clamp(int32_t v, int32_t lim)
{
    return v > lim ? lim : v < -lim ? -lim : v;
}

void tp_nav_control(tp_nav *n, const tp_rone_pose *pose, uint8_t bumps, int32_t *tv, int32_t *rv)
{
    *tv = 0;
    *rv = 0;
    if (n->state == TP_NAV_DRIVE) {
        int32_t e, ae;
        if (bumps) {
            n->stats.bumps++;
            n->bumps = tp_sat_inc8(n->bumps);
            if (n->crossed && n->inside) { /* inside `to`, against its apex: stop here */
                n->state = TP_NAV_DONE;
                n->result = TP_MOVED_THERE;
                return;
            }
            n->state = TP_NAV_BACK;
            n->back_from = pose->odometer_mm;
            n->bumped = bumps;
            /* away from what was hit: backwards unless it is behind only */
            n->back_dir = (bumps & NAV_BUMP_AHEAD) ? -1 : 1;
            return;
        }
        e = tp_nav_sdiff(n->goal, tp_nav_heading(pose->theta_mrad));
        /* e binary units are e 6283 / 65536 mrad: gain / 100 of that */
        *rv = nav_clamp(e * (int32_t)n->cfg.turn_gain / 1043, n->cfg.rv_max);
        ae = e < 0 ? -e : e;
        if (ae < NAV_DEG60)
            *tv = (int32_t)n->tv * (NAV_DEG60 - ae) / NAV_DEG60;
        return;
    }
    if (n->state == TP_NAV_BACK) {
        /* the half it moves towards, hit now and not at the start: stop */
        const uint8_t towards = n->back_dir < 0 ? NAV_BUMP_REAR : (uint8_t)~NAV_BUMP_REAR;
        const int hit = (bumps & towards) && !(n->bumped & towards);
        if (pose->odometer_mm - n->back_from >= n->cfg.back_mm || hit) {
            /* re-aim away from the side that was hit: to the right when the
             * left half was (also when both were: two robots that meet
             * head on both keep right).  Only on the way to the side (a
             * corner or a robot in the gap); past it the aim for the middle
             * already keeps clear of everything, and an offset could take
             * the robot over a side of the region */
            const int32_t off = TP_NAV_DEG(n->cfg.reaim_deg);
            n->state = TP_NAV_DRIVE;
            if (n->crossed)
                return;
            n->aim = (int16_t)((n->bumped & NAV_BUMP_LEFT) ? -off : off);
            n->aim_rounds = NAV_AIM_ROUNDS;
            n->goal = (uint16_t)(n->goal + n->aim);
            return;
        }
        *tv = n->back_dir * n->cfg.back_mms;
    }
}
