/* rone_robot_model.c - the r-one's drive train over the register model
 * (see rone_robot_model.h). */
#include "rone_robot_model.h"

#include <math.h>
#include <string.h>

#define UM_PER_COUNT 62.5
#define STICK 1.2

void tp_robot_default(tp_robot *r, tp_rone_model *regs)
{
    memset(r, 0, sizeof *r);
    r->regs = regs;
    r->base_mm = 78.0;
    r->w[0] = (tp_robot_wheel){.vmax = 500.0, .dead = 0.30, .tau = 0.060, .mirrored = 1, .unit = 0, .gen = 0};
    r->w[1] = (tp_robot_wheel){.vmax = 480.0, .dead = 0.33, .tau = 0.075, .mirrored = 0, .unit = 1, .gen = 1};
}

void tp_robot_bridge(tp_robot *r, int i, double *u, double *g)
{
    uint32_t c[4], per;
    tp_rmm_pair(r->regs, r->w[i].gen, c);
    per = c[0] + c[1] + c[2] + c[3];
    /* c[1]: only the forward line (output 2g) high, c[2]: only the reverse line */
    *u = ((double)c[2] - (double)c[1]) / per;
    *g = ((double)c[1] + c[2] + c[3]) / per;
}

static void wheel_step(tp_robot *r, int i, double dt)
{
    tp_robot_wheel *w = &r->w[i];
    double u, g, af, drive, v0 = w->v;
    long target;

    tp_robot_bridge(r, i, &u, &g);
    af = w->dead * w->vmax / w->tau;
    drive = (w->vmax * u - g * w->v) / w->tau;
    if (w->v == 0.0) {
        if (fabs(drive) <= STICK * af) {
            drive = 0.0; /* stuck */
        } else {
            drive -= (drive > 0 ? af : -af);
        }
        w->v += drive * dt;
    } else {
        double nv = w->v + (drive - (w->v > 0 ? af : -af)) * dt;
        if ((nv > 0) != (w->v > 0)) /* friction stops it; it does not reverse it */
            nv = 0.0;
        w->v = nv;
    }
    w->travel_um += 0.5 * (v0 + w->v) * dt * 1000.0;
    target = (long)floor(w->travel_um / UM_PER_COUNT);
    if (target != w->counts) {
        long steps = target - w->counts;
        tp_rmm_qei_move(r->regs, w->unit, (int)(w->mirrored ? -steps : steps));
        w->counts = target;
    }
}

void tp_robot_step(tp_robot *r, double dt)
{
    double vl0 = r->w[0].v, vr0 = r->w[1].v, vl, vr, dth, d;
    wheel_step(r, 0, dt);
    wheel_step(r, 1, dt);
    vl = 0.5 * (vl0 + r->w[0].v);
    vr = 0.5 * (vr0 + r->w[1].v);
    d = 0.5 * (vl + vr) * dt;
    dth = (vr - vl) / r->base_mm * dt;
    r->x += d * cos(r->th + 0.5 * dth);
    r->y += d * sin(r->th + 0.5 * dth);
    r->th += dth;
}
