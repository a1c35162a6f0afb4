/* rone_plant.c - the r-one's drive train as physics (rone_plant.h). */
#include "rone_plant.h"

#define PLANT_STICK 1.2

void tp_plant_default(tp_plant_wheel w[2])
{
    w[0].vmax = 500.0;
    w[0].dead = 0.30;
    w[0].tau = 0.060;
    w[1].vmax = 480.0;
    w[1].dead = 0.33;
    w[1].tau = 0.075;
    w[0].v = w[1].v = 0.0;
    w[0].travel_um = w[1].travel_um = 0.0;
}

void tp_plant_step(tp_plant_wheel *w, double u, double g, double dt)
{
    const double af = w->dead * w->vmax / w->tau, v0 = w->v;
    double drive = (w->vmax * u - g * w->v) / w->tau;
    if (w->v == 0.0) {
        if (drive <= PLANT_STICK * af && drive >= -PLANT_STICK * af)
            drive = 0.0; /* stuck */
        else
            drive -= (drive > 0 ? af : -af);
        w->v += drive * dt;
    } else {
        double nv = w->v + (drive - (w->v > 0 ? af : -af)) * dt;
        if ((nv > 0) != (w->v > 0)) /* friction stops it; it does not reverse it */
            nv = 0.0;
        w->v = nv;
    }
    w->travel_um += 0.5 * (v0 + w->v) * dt * 1000.0;
}

void tp_plant_bridge(const tp_rone_lines *l, double *u, double *g)
{
    const double per = (double)TP_RONE_PWM_PERIOD;
    const double hi = l->rev > l->fwd ? l->rev : l->fwd;
    *u = ((double)l->rev - (double)l->fwd) / per;
    *g = hi / per;
}
