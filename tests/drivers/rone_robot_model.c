/* rone_robot_model.c - the r-one's drive train over the register model
 * (see rone_robot_model.h). */
#include "rone_robot_model.h"

#include <math.h>
#include <string.h>

#define UM_PER_COUNT 62.5

void tp_robot_default(tp_robot *r, tp_rone_model *regs)
{
    tp_plant_wheel m[2];
    memset(r, 0, sizeof *r);
    r->regs = regs;
    r->base_mm = 78.0;
    tp_plant_default(m);
    r->w[0] = (tp_robot_wheel){.m = m[0], .mirrored = 1, .unit = 0, .gen = 0};
    r->w[1] = (tp_robot_wheel){.m = m[1], .mirrored = 0, .unit = 1, .gen = 1};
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
    double u, g;
    long target;

    tp_robot_bridge(r, i, &u, &g);
    tp_plant_step(&w->m, u, g, dt);
    target = (long)floor(w->m.travel_um / UM_PER_COUNT);
    if (target != w->counts) {
        long steps = target - w->counts;
        tp_rmm_qei_move(r->regs, w->unit, (int)(w->mirrored ? -steps : steps));
        w->counts = target;
    }
}

void tp_robot_step(tp_robot *r, double dt)
{
    double vl0 = r->w[0].m.v, vr0 = r->w[1].m.v, vl, vr, dth, d;
    wheel_step(r, 0, dt);
    wheel_step(r, 1, dt);
    vl = 0.5 * (vl0 + r->w[0].m.v);
    vr = 0.5 * (vr0 + r->w[1].m.v);
    d = 0.5 * (vl + vr) * dt;
    dth = (vr - vl) / r->base_mm * dt;
    r->x += d * cos(r->th + 0.5 * dth);
    r->y += d * sin(r->th + 0.5 * dth);
    r->th += dth;
}
