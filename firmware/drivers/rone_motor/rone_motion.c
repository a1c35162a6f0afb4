/* rone_motion.c - the drive law, encoder counts and the velocity controller
 * (rone_motion.h); odometry is rone_odom.c. */
#include "rone_motion.h"

/* n / d rounded to the nearest, halves away from zero (d > 0). */
static int32_t rmo_rdiv(int32_t n, int32_t d)
{
    return n >= 0 ? (n + d / 2) / d : -((-n + d / 2) / d);
}

static int32_t rmo_clamp(int32_t v, int32_t lo, int32_t hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

/* ---- the drive law ------------------------------------------------------- */

/* The line that only brakes: (1000 - |d|) per mille of the period, never
 * above the 99 % clamp. */
static uint16_t rmo_brake_width(int32_t mag)
{
    uint32_t w = (uint32_t)(TP_RONE_DUTY_FULL - mag) * TP_RONE_PWM_PERIOD / TP_RONE_DUTY_FULL;
    return (uint16_t)(w > TP_RONE_PWM_WIDTH_MAX ? TP_RONE_PWM_WIDTH_MAX : w);
}

void tp_rone_drive_law(int32_t duty, tp_rone_lines *out)
{
    duty = rmo_clamp(duty, -TP_RONE_DUTY_FULL, TP_RONE_DUTY_FULL);
    if (duty > 0) {
        out->rev = TP_RONE_PWM_WIDTH_MAX;
        out->fwd = rmo_brake_width(duty);
    } else if (duty < 0) {
        out->fwd = TP_RONE_PWM_WIDTH_MAX;
        out->rev = rmo_brake_width(-duty);
    } else {
        out->fwd = 0;
        out->rev = 0;
    }
}

void tp_rone_drive_brake(tp_rone_lines *out)
{
    out->fwd = TP_RONE_PWM_WIDTH_MAX;
    out->rev = TP_RONE_PWM_WIDTH_MAX;
}

/* ---- encoders ------------------------------------------------------------ */

int32_t tp_rone_enc_delta(uint16_t now, uint16_t before)
{
    int32_t d = (int32_t)(uint16_t)(now - before);
    return d >= 32768 ? d - 65536 : d;
}

int32_t tp_rone_speed_mms(int32_t counts)
{
    /* counts * 62.5 um / 16 ms = counts * 125 / 32 mm/s; |counts| <= 32768 */
    return rmo_rdiv(counts * TP_RONE_UM_PER_COUNT_NUM,
                    (int32_t)(TP_RONE_UM_PER_COUNT_DEN * TP_RONE_PERIOD_MS));
}

/* ---- the velocity controller --------------------------------------------- */

int32_t tp_rone_wheel_step(tp_rone_wheel *w, int32_t counts)
{
    int32_t v = tp_rone_speed_mms(counts), dv = v - w->speed, e, ff, u, integ;

    w->speed = (int16_t)rmo_clamp(v, INT16_MIN, INT16_MAX);
    if (w->goal - w->set > TP_RONE_RAMP)
        w->set = (int16_t)(w->set + TP_RONE_RAMP);
    else if (w->set - w->goal > TP_RONE_RAMP)
        w->set = (int16_t)(w->set - TP_RONE_RAMP);
    else
        w->set = w->goal;
    if (w->set == 0) {
        w->integ = 0;
        w->duty = 0;
        return 0;
    }
    e = w->set - w->speed;
    ff = TP_RONE_FF_OFFSET + (w->set > 0 ? w->set : -w->set) * TP_RONE_FF_GAIN / 100;
    if (w->set < 0)
        ff = -ff;
    integ = rmo_clamp(w->integ + TP_RONE_KI * e, -TP_RONE_INTEG_MAX, TP_RONE_INTEG_MAX);
    u = ff + (TP_RONE_KP * e - TP_RONE_KD * dv + integ) / TP_RONE_PID_DIV;
    if (u > TP_RONE_DUTY_FULL) {
        u = TP_RONE_DUTY_FULL;
        if (e > 0) /* saturated: do not wind up further */
            integ = w->integ > integ ? integ : w->integ;
    } else if (u < -TP_RONE_DUTY_FULL) {
        u = -TP_RONE_DUTY_FULL;
        if (e < 0)
            integ = w->integ < integ ? integ : w->integ;
    }
    w->integ = integ;
    w->duty = (int16_t)u;
    return u;
}

void tp_rone_mix(int32_t tv, int32_t rv, int32_t *left, int32_t *right)
{
    int32_t turn;
    /* beyond these neither wheel can follow anyway; they keep the products small */
    tv = rmo_clamp(tv, -4 * TP_RONE_WHEEL_MAX, 4 * TP_RONE_WHEEL_MAX);
    rv = rmo_clamp(rv, -100000, 100000);
    turn = rmo_rdiv(rv * (TP_RONE_BASE_MM / 2), 1000);
    *left = rmo_clamp(tv - turn, -TP_RONE_WHEEL_MAX, TP_RONE_WHEEL_MAX);
    *right = rmo_clamp(tv + turn, -TP_RONE_WHEEL_MAX, TP_RONE_WHEEL_MAX);
}

/* ---- both wheels --------------------------------------------------------- */

static void rmo_wheel_reset(tp_rone_wheel *w)
{
    w->integ = 0;
    w->goal = 0;
    w->set = 0;
    w->duty = 0;
}

void tp_rone_motion_init(tp_rone_motion *m)
{
    tp_rone_odom_init(&m->odom);
    rmo_wheel_reset(&m->wheel[0]);
    rmo_wheel_reset(&m->wheel[1]);
    m->wheel[0].speed = 0;
    m->wheel[1].speed = 0;
    m->timeout = 0;
    m->timeouts = 0;
    m->mode = TP_RONE_MODE_VELOCITY;
}

void tp_rone_motion_goal(tp_rone_motion *m, int32_t left, int32_t right)
{
    if (m->mode != TP_RONE_MODE_VELOCITY) { /* the controllers start afresh */
        rmo_wheel_reset(&m->wheel[0]);
        rmo_wheel_reset(&m->wheel[1]);
        m->mode = TP_RONE_MODE_VELOCITY;
    }
    m->wheel[0].goal = (int16_t)rmo_clamp(left, -TP_RONE_WHEEL_MAX, TP_RONE_WHEEL_MAX);
    m->wheel[1].goal = (int16_t)rmo_clamp(right, -TP_RONE_WHEEL_MAX, TP_RONE_WHEEL_MAX);
    m->timeout = TP_RONE_TIMEOUT_PERIODS;
}

void tp_rone_motion_brake(tp_rone_motion *m)
{
    rmo_wheel_reset(&m->wheel[0]);
    rmo_wheel_reset(&m->wheel[1]);
    m->mode = TP_RONE_MODE_BRAKE;
    m->timeout = TP_RONE_TIMEOUT_PERIODS;
}

void tp_rone_motion_duty(tp_rone_motion *m, int32_t left, int32_t right)
{
    rmo_wheel_reset(&m->wheel[0]);
    rmo_wheel_reset(&m->wheel[1]);
    m->wheel[0].duty = (int16_t)rmo_clamp(left, -TP_RONE_DUTY_FULL, TP_RONE_DUTY_FULL);
    m->wheel[1].duty = (int16_t)rmo_clamp(right, -TP_RONE_DUTY_FULL, TP_RONE_DUTY_FULL);
    m->mode = TP_RONE_MODE_DUTY;
    m->timeout = TP_RONE_TIMEOUT_PERIODS;
}

void tp_rone_motion_halt(tp_rone_motion *m)
{
    rmo_wheel_reset(&m->wheel[0]);
    rmo_wheel_reset(&m->wheel[1]);
    m->mode = TP_RONE_MODE_VELOCITY;
    m->timeout = 0;
}

void tp_rone_motion_step(tp_rone_motion *m, int32_t dl, int32_t dr, tp_rone_lines out[2])
{
    int i;
    tp_rone_odom_step(&m->odom, dl, dr);
    if (m->timeout > 0 && --m->timeout == 0) {
        if (m->mode != TP_RONE_MODE_VELOCITY || m->wheel[0].set != 0 || m->wheel[1].set != 0 ||
            m->wheel[0].goal != 0 || m->wheel[1].goal != 0)
            m->timeouts++; /* a command that still moved something ran out */
        tp_rone_motion_halt(m);
    }
    for (i = 0; i < 2; i++) {
        tp_rone_wheel *w = &m->wheel[i];
        int32_t counts = i ? dr : dl;
        if (m->mode == TP_RONE_MODE_VELOCITY) {
            tp_rone_drive_law(tp_rone_wheel_step(w, counts), &out[i]);
            continue;
        }
        w->speed = (int16_t)rmo_clamp(tp_rone_speed_mms(counts), INT16_MIN, INT16_MAX);
        if (m->mode == TP_RONE_MODE_BRAKE)
            tp_rone_drive_brake(&out[i]);
        else
            tp_rone_drive_law(w->duty, &out[i]);
    }
}
