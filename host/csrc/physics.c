/* physics.c - the emulator's physical world (see physics.h). */
#include "physics.h"

#include <math.h>
#include <string.h>

#include "rone_irgeom.h"
#include "tripatrol/wire.h"
#include "world.h"

#define PHY_PI 3.14159265358979323846
#define PHY_DEG (180.0 / PHY_PI)
#define PHY_UM_PER_COUNT 62.5
#define PHY_FULL_POWER 255u

/* ---- a body ------------------------------------------------------------------ */

void tp_pbody_init(tp_pbody *b, double x_mm, double y_mm, double th)
{
    memset(b, 0, sizeof *b);
    b->x = x_mm;
    b->y = y_mm;
    b->th = th;
    tp_plant_default(b->wheel);
    tp_rone_motion_init(&b->motion);
}

void tp_pbody_command(tp_pbody *b, int32_t tv_mms, int32_t rv_mrads)
{
    int32_t l, r;
    tp_rone_mix(tv_mms, rv_mrads, &l, &r);
    tp_rone_motion_goal(&b->motion, l, r);
}

void tp_pbody_pose(const tp_pbody *b, tp_rone_pose *p)
{
    tp_rone_odom_pose(&b->motion.odom, p);
}

void tp_pbody_period(tp_pbody *b, const double *ox, const double *oy, int n, double r_mm)
{
    const double dt = TP_RONE_PERIOD_MS / 1000.0, reach = r_mm + TP_PHYS_BODY_R_MM;
    double v0[2], u, g, vl, vr, d, dth, nx, ny, nth;
    long c[2];
    int i, j;
    for (i = 0; i < 2; i++) {
        v0[i] = b->wheel[i].v;
        tp_plant_bridge(&b->lines[i], &u, &g);
        tp_plant_step(&b->wheel[i], u, g, dt);
    }
    vl = 0.5 * (v0[0] + b->wheel[0].v);
    vr = 0.5 * (v0[1] + b->wheel[1].v);
    d = 0.5 * (vl + vr) * dt;
    dth = (vr - vl) / TP_RONE_BASE_MM * dt;
    nx = b->x + d * cos(b->th + 0.5 * dth);
    ny = b->y + d * sin(b->th + 0.5 * dth);
    nth = b->th + dth;
    b->bumps = b->phantom;
    b->phantom = 0;
    /* a step into a disc is not taken (rubber on rubber: no sliding round
     * it), and the sensor facing the disc feels it; turning stays free */
    for (j = 0; j < n; j++) {
        const double dx = ox[j] - nx, dy = oy[j] - ny;
        double a;
        if (dx * dx + dy * dy >= reach * reach)
            continue;
        a = fmod((atan2(dy, dx) - nth) * PHY_DEG, 360.0);
        if (a < 0)
            a += 360.0;
        b->bumps |= (uint8_t)(1u << ((unsigned)(a / 45.0) & 7u));
        nx = b->x;
        ny = b->y;
    }
    /* a body that already overlaps one (another patroller drove into it)
     * is pushed out */
    for (j = 0; j < n && (b->bumps & ~b->phantom) != 0; j++) {
        const double dx = nx - ox[j], dy = ny - oy[j], d2 = dx * dx + dy * dy;
        if (d2 < reach * reach && d2 > 1e-18) {
            const double d = sqrt(d2);
            nx = ox[j] + dx / d * reach;
            ny = oy[j] + dy / d * reach;
        }
    }
    b->path_mm += sqrt((nx - b->x) * (nx - b->x) + (ny - b->y) * (ny - b->y));
    b->x = nx;
    b->y = ny;
    b->th = remainder(nth, 2 * PHY_PI);
    /* the encoders count the wheels' travel, slipping or not */
    for (i = 0; i < 2; i++)
        c[i] = (long)floor(b->wheel[i].travel_um / PHY_UM_PER_COUNT);
    tp_rone_motion_step(&b->motion, (int32_t)(c[0] - b->counts[0]), (int32_t)(c[1] - b->counts[1]),
                        b->lines);
    b->counts[0] = c[0];
    b->counts[1] = c[1];
}

/* ---- IR ------------------------------------------------------------------------ */

int tp_phys_ir(double rx, double ry, double rth, double sx, double sy, double sth, double rx_half,
               double tx_half, tp_phys_heard *h)
{
    const double dx = sx - rx, dy = sy - ry, d = sqrt(dx * dx + dy * dy);
    memset(h, 0, sizeof *h);
    if (d > tp_irgeom_reach_mm(tp_irgeom_duty(PHY_FULL_POWER)))
        return 0;
    h->emitters =
        tp_irgeom_cone(atan2(-dy, -dx) * PHY_DEG - sth * PHY_DEG, TP_IRGEOM_TX_AXIS0, tx_half);
    h->receivers =
        tp_irgeom_cone(atan2(dy, dx) * PHY_DEG - rth * PHY_DEG, TP_IRGEOM_RX_AXIS0, rx_half);
    if (h->emitters == 0 || h->receivers == 0)
        return 0;
    h->range_bits = tp_irgeom_range_bits(d);
    if (tp_rone_ir_bearing(h->receivers, &h->bearing) < 0)
        h->flags |= TP_RONE_IR_F_NO_BEARING;
    if (tp_rone_ir_orientation(h->emitters, &h->orientation) < 0)
        h->flags |= TP_RONE_IR_F_NO_ORIENTATION;
    h->range_mm = tp_rone_ir_range_mm(h->range_bits);
    return 1;
}

/* ---- the world ------------------------------------------------------------------- */

size_t tp_phys_pat_size(void)
{
    return sizeof(tp_phys_pat);
}

static uint32_t phy_rand32(tp_phys *ph)
{
    uint64_t x = ph->rng ? ph->rng : 0x9E3779B97F4A7C15ULL;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    ph->rng = x;
    return (uint32_t)((x * 0x2545F4914F6CDD1DULL) >> 32);
}

/* The mapping robots within r metres of (x, y), by the world's grid: up to
 * cap of them into out; returns how many (*more: some did not fit). */
static int phy_near(const tp_world *w, double x, double y, double r, int32_t *out, int cap,
                    int *more)
{
    int32_t cx0 = (int32_t)floor((x - r - w->grid_x0) / w->grid_cell);
    int32_t cx1 = (int32_t)floor((x + r - w->grid_x0) / w->grid_cell);
    int32_t cy0 = (int32_t)floor((y - r - w->grid_y0) / w->grid_cell);
    int32_t cy1 = (int32_t)floor((y + r - w->grid_y0) / w->grid_cell);
    int32_t cx, cy, q;
    int n = 0;
    *more = 0;
    if (cx0 < 0)
        cx0 = 0;
    if (cy0 < 0)
        cy0 = 0;
    if (cx1 >= w->grid_w)
        cx1 = w->grid_w - 1;
    if (cy1 >= w->grid_h)
        cy1 = w->grid_h - 1;
    for (cy = cy0; cy <= cy1; cy++)
        for (cx = cx0; cx <= cx1; cx++) {
            const int32_t cell = cy * w->grid_w + cx;
            for (q = w->cell_off[cell]; q < w->cell_off[cell + 1]; q++) {
                const int32_t m = w->cell_items[q];
                const double dx = w->bots[m].x - x, dy = w->bots[m].y - y;
                if (dx * dx + dy * dy > r * r)
                    continue;
                if (n < cap)
                    out[n++] = m;
                else
                    *more = 1;
            }
        }
    return n;
}

/* The signed distance (metres) of (x, y) from the line p -> q, positive
 * on its left. */
static double phy_side(const tp_wbot *p, const tp_wbot *q, double x, double y)
{
    const double ex = q->x - p->x, ey = q->y - p->y, len = sqrt(ex * ex + ey * ey);
    return len > 0 ? (ex * (y - p->y) - ey * (x - p->x)) / len : 0.0;
}

/* Inside triangle t or within 0.1 mm of it (a body driving along a side
 * of the region is in it). */
static int phy_in_tri(const tp_world *w, int32_t t, double x, double y)
{
    const tp_wbot *a = &w->bots[w->tri_v[3 * t]], *b = &w->bots[w->tri_v[3 * t + 1]],
                  *c = &w->bots[w->tri_v[3 * t + 2]];
    const double d1 = phy_side(a, b, x, y), d2 = phy_side(b, c, x, y), d3 = phy_side(c, a, x, y);
    const double eps = 1e-4;
    return (d1 >= -eps && d2 >= -eps && d3 >= -eps) || (d1 <= eps && d2 <= eps && d3 <= eps);
}

int32_t tp_phys_locate(const tp_world *w, double x, double y)
{
    const tp_phys *ph = w->phys;
    int32_t near[TP_PHYS_NEAR_MAX];
    int n, k, more;
    int32_t q;
    n = phy_near(w, x, y, w->range, near, TP_PHYS_NEAR_MAX, &more);
    for (k = 0; k < n; k++)
        for (q = ph->vt_off[near[k]]; q < ph->vt_off[near[k] + 1]; q++)
            if (phy_in_tri(w, ph->vt_tri[q], x, y))
                return ph->vt_tri[q];
    return -1;
}

void tp_phys_place(tp_world *w, int32_t p)
{
    tp_phys *ph = w->phys;
    tp_phys_pat *pp = &ph->pats[p];
    tp_wbot *b = &w->bots[w->pats[p].robot];
    const double th = phy_rand32(ph) * (2 * PHY_PI / 4294967296.0) - PHY_PI;
    memset(pp, 0, sizeof *pp);
    tp_pbody_init(&pp->body, b->x * 1000.0, b->y * 1000.0, th);
    tp_pbody_pose(&pp->body, &pp->pose);
    tp_nav_init(&pp->nav, &ph->nav);
    b->heading = th;
}

/* Patroller p runs outside the world (a QEMU image) with a navigation of
 * its own to feed. */
static int phy_ext(const tp_world *w, int32_t p)
{
    return w->phys->ext_ctx != NULL && w->external != NULL && w->external[w->pats[p].robot];
}

void tp_phys_slot(tp_world *w)
{
    tp_phys *ph = w->phys;
    /* far enough for any disc the body can touch within the slot */
    const double r_mm =
        2 * TP_PHYS_BODY_R_MM + TP_RONE_WHEEL_MAX * (double)ph->slot_us / 1e6 + 50.0;
    int32_t p;
    for (p = 0; p < w->n_pat; p++) {
        tp_phys_pat *pp = &ph->pats[p];
        tp_wbot *b = &w->bots[w->pats[p].robot];
        int32_t near[TP_PHYS_NEAR_MAX];
        double ox[TP_PHYS_NEAR_MAX], oy[TP_PHYS_NEAR_MAX];
        int n, k, more;
        int32_t q;
        if (!b->alive)
            continue;
        pp->us += ph->slot_us;
        if (pp->us >= TP_PHYS_PERIOD_US) {
            n = phy_near(w, b->x, b->y, r_mm / 1000.0, near, TP_PHYS_NEAR_MAX, &more);
            for (k = 0; k < n; k++) {
                ox[k] = w->bots[near[k]].x * 1000.0;
                oy[k] = w->bots[near[k]].y * 1000.0;
            }
            for (q = 0; q < w->n_pat; q++) { /* the other patrollers */
                const tp_wbot *o = &w->bots[w->pats[q].robot];
                const double dx = o->x - b->x, dy = o->y - b->y;
                if (q == p || !o->alive || dx * dx + dy * dy > r_mm * r_mm * 1e-6)
                    continue;
                if (n < TP_PHYS_NEAR_MAX) {
                    ox[n] = ph->pats[q].body.x;
                    oy[n] = ph->pats[q].body.y;
                    n++;
                } else {
                    more = 1;
                }
            }
            if (more)
                ph->c.near_full++;
            while (pp->us >= TP_PHYS_PERIOD_US) {
                tp_rone_pose pose;
                int32_t tv, rv;
                tp_pbody_pose(&pp->body, &pose);
                tp_nav_control(&pp->nav, &pose, pp->body.bumps, &tv, &rv);
                if (phy_ext(w, p) && ph->ext_drive != NULL)
                    ph->ext_drive(ph->ext_ctx, p, pose.theta_mrad, pose.odometer_mm, pp->body.bumps,
                                  tv, rv);
                pp->pose = pose;
                tp_pbody_command(&pp->body, tv, rv);
                tp_pbody_period(&pp->body, ox, oy, n, TP_PHYS_BODY_R_MM);
                pp->us -= TP_PHYS_PERIOD_US;
                ph->c.periods++;
                if (pp->body.bumps)
                    ph->c.bumps++;
            }
            b->x = pp->body.x / 1000.0;
            b->y = pp->body.y / 1000.0;
            b->heading = pp->body.th;
        }
        if (ph->path_every > 0 && w->slot % ph->path_every == 0) {
            if (ph->path_len < ph->path_cap) {
                tp_phys_sample *s = &ph->path[ph->path_len++];
                s->slot = w->slot;
                s->patroller = p;
                s->pad = 0;
                s->x = b->x;
                s->y = b->y;
                s->th = pp->body.th;
            } else {
                ph->c.path_dropped++;
            }
        }
    }
}

void tp_phys_start(tp_world *w, int32_t p, const tp_move *m)
{
    tp_phys *ph = w->phys;
    tp_phys_pat *pp = &ph->pats[p];
    if (m->to >= (tp_tri_id)w->n_tri)
        return; /* the core never names a triangle the deployment lacks */
    pp->move = *m;
    tp_nav_start(&pp->nav, m, &pp->pose);
    pp->moving = 1;
    pp->start_slot = w->slot;
    pp->start_path_mm = pp->body.path_mm;
    pp->start_x = pp->body.x;
    pp->start_y = pp->body.y;
    pp->start_th = pp->body.th;
    pp->start_bumps = pp->nav.stats.bumps;
    pp->start_waits = pp->nav.stats.waits;
    w->pats[p].target = (int32_t)m->to;
    w->c.moves++;
}

static void phy_end_move(tp_world *w, int32_t p, uint8_t how, int32_t ended)
{
    tp_phys *ph = w->phys;
    tp_phys_pat *pp = &ph->pats[p];
    tp_wpat *pt = &w->pats[p];
    if (how == TP_MOVED_THERE && ended != (int32_t)pp->move.to)
        ph->c.mislocated++;
    if (ph->moves_len < ph->moves_cap) {
        tp_phys_move *r = &ph->moves[ph->moves_len++];
        const double dx = pp->body.x - pp->start_x, dy = pp->body.y - pp->start_y;
        r->start_slot = pp->start_slot;
        r->end_slot = w->slot;
        r->patroller = p;
        r->from = (int32_t)pp->move.from;
        r->to = (int32_t)pp->move.to;
        r->ended = ended;
        r->how = how;
        r->pad = 0;
        r->bumps = (uint16_t)(pp->nav.stats.bumps - pp->start_bumps);
        r->waits = (uint16_t)(pp->nav.stats.waits - pp->start_waits);
        r->path_mm = pp->body.path_mm - pp->start_path_mm;
        r->dist_mm = sqrt(dx * dx + dy * dy);
        r->turn_rad =
            r->dist_mm > 0 ? fabs(remainder(atan2(dy, dx) - pp->start_th, 2 * PHY_PI)) : 0.0;
    } else {
        ph->c.moves_dropped++;
    }
    pt->moved = how;
    pt->target = -1;
    pp->moving = 0;
    pp->lost_left = 0;
    if (ended >= 0) {
        tp_arrival *a = &w->log[w->log_len++]; /* tp_world_run keeps room for one per patroller */
        pt->tri = ended;
        a->slot = w->slot;
        a->patroller = p;
        a->tri = ended;
    }
}

uint16_t tp_phys_hear(tp_world *w, int32_t p, tp_rx *rx, uint16_t n)
{
    tp_phys *ph = w->phys;
    tp_phys_pat *pp = &ph->pats[p];
    const tp_wbot *b = &w->bots[w->pats[p].robot];
    int32_t near[TP_PHYS_NEAR_MAX];
    int nn, k, more;
    uint16_t i, keep = 0;
    tp_rone_pose pose;
    uint8_t how;
    int32_t at;

    if (pp->moving && pp->lost_left == 0 && ph->p_lose != 0 && phy_rand32(ph) < ph->p_lose) {
        const tp_robot_id c[3] = {pp->move.side_a, pp->move.side_b, pp->move.apex};
        pp->lost_id = c[phy_rand32(ph) % 3u];
        pp->lost_left = ph->lose_rounds;
    }
    if (pp->moving && ph->p_bump != 0 && phy_rand32(ph) < ph->p_bump) {
        pp->body.phantom = (uint8_t)(1u << (phy_rand32(ph) & 7u));
        ph->c.phantom_bumps++;
    }
    tp_pbody_pose(&pp->body, &pose);
    nn = phy_near(w, b->x, b->y, w->range, near, TP_PHYS_NEAR_MAX, &more);
    for (i = 0; i < n; i++) {
        tp_beacon bc;
        tp_phys_heard h;
        int32_t m = -1;
        if (rx[i].chan != TP_CHAN_IR ||
            tp_wire_decode_beacon(rx[i].data, rx[i].len, &bc) != TP_DROP_NONE) {
            rx[keep++] = rx[i]; /* not a beacon: the core judges it */
            continue;
        }
        for (k = 0; k < nn && m < 0; k++)
            if (ph->ids[near[k]] == bc.id)
                m = near[k];
        if (m < 0) {
            rx[keep++] = rx[i];
            continue;
        }
        if (pp->lost_left > 0 && bc.id == pp->lost_id) {
            ph->c.lost_frames++;
            continue;
        }
        if (!tp_phys_ir(pp->body.x, pp->body.y, pp->body.th, w->bots[m].x * 1000.0,
                        w->bots[m].y * 1000.0, w->bots[m].heading, ph->rx_half, ph->tx_half, &h)) {
            ph->c.unseen++;
            continue;
        }
        rx[keep] = rx[i];
        rx[keep].bearing = h.bearing;
        keep++;
        tp_nav_hear(&pp->nav, bc.id, h.bearing, h.flags, h.range_mm, pose.theta_mrad);
        if (phy_ext(w, p) && ph->ext_heard != NULL)
            ph->ext_heard(ph->ext_ctx, p, bc.id, h.bearing,
                          (uint8_t)(h.flags & TP_NAV_F_NO_BEARING), h.range_mm, pose.theta_mrad);
    }
    if (pp->lost_left > 0)
        pp->lost_left--;
    how = tp_nav_round(&pp->nav);
    at = tp_phys_locate(w, b->x, b->y);
    if (at < 0)
        ph->c.outside_rounds++;
    if (pp->moving && how != TP_MOVED_NONE)
        phy_end_move(w, p, how, at);
    return keep;
}
