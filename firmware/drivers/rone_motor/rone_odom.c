/* rone_odom.c - dead reckoning from the wheel counts, in integers
 * (rone_motion.h). */
#include "rone_motion.h"

/* round(32768 * sin(k * pi / 128)), k = 0..64: a quarter wave */
static const uint16_t rod_sin[65] = {
    0,     804,   1608,  2411,  3212,  4011,  4808,  5602,  6393,  7180,  7962,  8740,  9512,
    10279, 11039, 11793, 12540, 13279, 14010, 14733, 15447, 16151, 16846, 17531, 18205, 18868,
    19520, 20160, 20788, 21403, 22006, 22595, 23170, 23732, 24279, 24812, 25330, 25833, 26320,
    26791, 27246, 27684, 28106, 28511, 28899, 29269, 29622, 29957, 30274, 30572, 30853, 31114,
    31357, 31581, 31786, 31972, 32138, 32286, 32413, 32522, 32610, 32679, 32729, 32758, 32768};

/* 2^48 / (2 pi 10^6): urad -> binary angle in 32.32 fixed point */
#define ROD_BAM_PER_URAD 44798134u
/* (dr - dl) counts * 62.5 um / 78 mm = (dr - dl) * 31250 / 39 urad */
#define ROD_URAD_NUM 31250
#define ROD_URAD_DEN 39

int32_t tp_rone_sin_q15(uint16_t bam)
{
    uint32_t a = bam & 0x3FFFu, i, f;
    int32_t v;
    if (bam & 0x4000u) /* the second half of each half turn mirrors the first */
        a = 0x4000u - a;
    i = a >> 8;
    f = a & 0xFFu;
    v = rod_sin[i];
    if (f != 0)
        v += ((int32_t)(rod_sin[i + 1] - rod_sin[i]) * (int32_t)f + 128) >> 8;
    return (bam & 0x8000u) ? -v : v;
}

int32_t tp_rone_cos_q15(uint16_t bam)
{
    return tp_rone_sin_q15((uint16_t)(bam + 0x4000u));
}

uint16_t tp_rone_bam(uint32_t urad)
{
    return (uint16_t)(((uint64_t)urad * ROD_BAM_PER_URAD + (1ull << 31)) >> 32);
}

static int32_t rod_wrap(int32_t a)
{
    a %= TP_RONE_2PI_URAD;
    return a < 0 ? a + TP_RONE_2PI_URAD : a;
}

void tp_rone_odom_init(tp_rone_odom *o)
{
    o->x = 0;
    o->y = 0;
    o->theta = 0;
    o->theta_rem = 0;
    o->odo_mm = 0;
    o->odo_rem = 0;
}

void tp_rone_odom_step(tp_rone_odom *o, int32_t dl, int32_t dr)
{
    int32_t s = dl + dr, q;
    uint16_t mid;
    uint32_t travel;

    /* |dr - dl| <= 65536, so the product stays below 2^31 */
    o->theta_rem += (dr - dl) * ROD_URAD_NUM;
    q = o->theta_rem / ROD_URAD_DEN;
    o->theta_rem -= q * ROD_URAD_DEN;
    mid = tp_rone_bam((uint32_t)rod_wrap(o->theta + q / 2));
    o->theta = rod_wrap(o->theta + q);

    /* s counts of half a count's travel each: s * 125 / 4 um; times a Q15
     * cosine that is s * 125 * cos / 2^17 um, kept in 2^-17 um */
    o->x += (int64_t)s * TP_RONE_UM_PER_COUNT_NUM * tp_rone_cos_q15(mid);
    o->y += (int64_t)s * TP_RONE_UM_PER_COUNT_NUM * tp_rone_sin_q15(mid);

    travel = (uint32_t)(s < 0 ? -s : s) * TP_RONE_UM_PER_COUNT_NUM; /* quarter um */
    o->odo_rem += travel;
    o->odo_mm += o->odo_rem / 4000u;
    o->odo_rem %= 4000u;
}

#define ROD_UM_LIMIT 2000000000 /* 2 km: further out the pose saturates */

/* 2^-17 um -> mm, rounded */
static int32_t rod_mm(int64_t v)
{
    int64_t um = v >= 0 ? (v + (1 << 16)) >> 17 : -((-v + (1 << 16)) >> 17);
    int32_t u = (int32_t)(um > ROD_UM_LIMIT    ? ROD_UM_LIMIT
                          : um < -ROD_UM_LIMIT ? -ROD_UM_LIMIT
                                               : um);
    return u >= 0 ? (u + 500) / 1000 : -((-u + 500) / 1000);
}

int32_t tp_rone_odom_theta_mrad(const tp_rone_odom *o)
{
    int32_t t = o->theta > TP_RONE_PI_URAD - 1 ? o->theta - TP_RONE_2PI_URAD : o->theta;
    return t >= 0 ? (t + 500) / 1000 : -((-t + 500) / 1000);
}

void tp_rone_odom_pose(const tp_rone_odom *o, tp_rone_pose *p)
{
    p->x_mm = rod_mm(o->x);
    p->y_mm = rod_mm(o->y);
    p->theta_mrad = tp_rone_odom_theta_mrad(o);
    p->odometer_mm = o->odo_mm;
}
