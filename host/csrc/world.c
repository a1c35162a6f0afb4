/* world.c - the emulator's world model (see world.h). */
#include "world.h"

#include "physics.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#define WLD_TWO_PI 6.283185307179586

static uint32_t wld_rand32(tp_world *w)
{
    /* xorshift64*: fast, and deterministic for a given seed and history */
    uint64_t x = w->rng;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    w->rng = x;
    return (uint32_t)((x * 0x2545F4914F6CDD1DULL) >> 32);
}

tp_bearing tp_world_bearing(double rx, double ry, double heading, double sx, double sy,
                            int32_t sectors)
{
    double a = atan2(sy - ry, sx - rx) - heading;
    long b;
    a -= WLD_TWO_PI * floor(a / WLD_TWO_PI); /* 0 <= a < 2 pi */
    if (sectors > 0) {
        const double per = WLD_TWO_PI / sectors;
        b = lround(floor(a / per + 0.5) * (256.0 / sectors));
    } else {
        b = lround(a * (256.0 / WLD_TWO_PI));
    }
    return (tp_bearing)(b & 0xFF);
}

void tp_world_link_bearings(const double *x, const double *y, const double *heading,
                            const int32_t *src, const int32_t *dst, int64_t n, int32_t sectors,
                            uint8_t *out)
{
    int64_t k;
    for (k = 0; k < n; k++)
        out[k] = tp_world_bearing(x[src[k]], y[src[k]], heading[src[k]], x[dst[k]], y[dst[k]],
                                  sectors);
}

/* ---- hearing -------------------------------------------------------------- */

/* IR messages fill rx from the front and radio messages a second array;
 * the radio ones are appended before the step.  The core walks the inbox
 * once for IR and once for radio: grouped, its tests on the channel are
 * predictable (interleaved, they cost a mispredicted branch per message). */
typedef struct wld_inbox {
    tp_rx rx[TP_WORLD_INBOX_MAX];
    tp_rx radio[TP_WORLD_INBOX_MAX];
    uint16_t n, n_radio;
} wld_inbox;

/* One message reaches the receiver, unless lost (`loss`: the receiver's
 * loss probability * 2^32 in its current burst state) or its inbox is
 * full.  Deliveries heard are counted once per step, from the inbox. */
static void wld_deliver(tp_world *w, wld_inbox *in, uint32_t loss, const uint8_t *data,
                        uint8_t len, uint8_t chan, tp_bearing bearing)
{
    tp_rx *slot;
    if (loss != 0 && wld_rand32(w) < loss) {
        w->c.lost++;
        return;
    }
    if (in->n + in->n_radio >= TP_WORLD_INBOX_MAX) {
        w->c.inbox_full++;
        return;
    }
    slot = chan == TP_CHAN_IR ? &in->rx[in->n++] : &in->radio[in->n_radio++];
    slot->data = data;
    slot->len = len;
    slot->chan = chan;
    slot->bearing = bearing;
}

/* The radio messages of robot j's outbox version v. */
static void wld_pull_radio(tp_world *w, wld_inbox *in, uint32_t loss, int32_t j, int v,
                           tp_bearing bearing)
{
    const tp_outbox *ob = &w->out[2 * (int64_t)j + v];
    int k;
    for (k = 0; k < ob->n_radio; k++)
        wld_deliver(w, in, loss, ob->radio[k], ob->radio_len[k], TP_CHAN_RADIO, bearing);
}

/* Everything robot j sent that the receiver has not heard yet: the outbox
 * versions sent in slots [since, now), version 0 first. */
static void wld_pull(tp_world *w, wld_inbox *in, int64_t since, uint32_t loss, int32_t j,
                     tp_bearing bearing)
{
    const tp_wsent *s = &w->sent[j];
    int v;
    for (v = 0; v < 2; v++) {
        if (s->stamp[v] < since || s->stamp[v] >= w->slot)
            continue;
        if (s->ir_len[v])
            wld_deliver(w, in, loss, s->ir[v], s->ir_len[v], TP_CHAN_IR, bearing);
        if (s->n_radio[v])
            wld_pull_radio(w, in, loss, j, v, bearing);
    }
}

/* The most messages one sender's two outbox versions hold. */
#define WLD_PER_SENDER (2 * (1 + TP_RADIO_TX_MAX))

/* Mapping robot i hears its links, in a lossless world and when its inbox
 * cannot fill (WLD_PER_SENDER messages per link fit): the deliveries of
 * wld_pull for each link, in the same order, without its per-message
 * checks; and the beacons go in without a branch on which version is new
 * (that changes from sender to sender: a mispredicted branch at every
 * other one).  The emulator's hottest loop. */
static void wld_pull_links_lossless(tp_world *w, wld_inbox *in, int32_t i, int64_t since)
{
    /* locals, so that the byte stores into the inbox (which may alias
     * anything, to the compiler) do not force reloads of *w */
    const int64_t now = w->slot;
    const int32_t *to = w->link_to, q1 = w->link_off[i + 1];
    const uint8_t *bearings = w->link_bearing;
    const tp_wsent *sent = w->sent;
    tp_rx *rx = in->rx;
    unsigned n = in->n;
    int32_t q;
    for (q = w->link_off[i]; q < q1; q++) {
        const tp_wsent *s = &sent[to[q]];
        const unsigned new0 = (s->stamp[0] >= since) & (s->stamp[0] < now);
        const unsigned new1 = (s->stamp[1] >= since) & (s->stamp[1] < now);
        tp_rx m;
        m.chan = TP_CHAN_IR;
        m.bearing = bearings[q];
        m.data = s->ir[0];
        m.len = s->ir_len[0];
        rx[n] = m;
        n += new0 & (s->ir_len[0] != 0); /* not counted: overwritten next */
        m.data = s->ir[1];
        m.len = s->ir_len[1];
        rx[n] = m;
        n += new1 & (s->ir_len[1] != 0);
        if ((new0 & (s->n_radio[0] != 0)) | (new1 & (s->n_radio[1] != 0))) {
            in->n = (uint16_t)n;
            if (new0)
                wld_pull_radio(w, in, 0, to[q], 0, bearings[q]);
            if (new1)
                wld_pull_radio(w, in, 0, to[q], 1, bearings[q]);
        }
    }
    in->n = (uint16_t)n;
}

/* Runs BODY for every mapping robot m within range of (PX, PY), by the grid. */
#define WLD_FOR_NEAR(w, PX, PY, m, BODY)                                                 \
    do {                                                                                 \
        const double qx_ = (PX), qy_ = (PY), r_ = (w)->range, r2_ = r_ * r_;             \
        int32_t cx0_ = (int32_t)floor((qx_ - r_ - (w)->grid_x0) / (w)->grid_cell);        \
        int32_t cx1_ = (int32_t)floor((qx_ + r_ - (w)->grid_x0) / (w)->grid_cell);        \
        int32_t cy0_ = (int32_t)floor((qy_ - r_ - (w)->grid_y0) / (w)->grid_cell);        \
        int32_t cy1_ = (int32_t)floor((qy_ + r_ - (w)->grid_y0) / (w)->grid_cell);        \
        int32_t cx_, cy_, q_;                                                            \
        if (cx0_ < 0) cx0_ = 0;                                                          \
        if (cy0_ < 0) cy0_ = 0;                                                          \
        if (cx1_ >= (w)->grid_w) cx1_ = (w)->grid_w - 1;                                 \
        if (cy1_ >= (w)->grid_h) cy1_ = (w)->grid_h - 1;                                 \
        for (cy_ = cy0_; cy_ <= cy1_; cy_++)                                             \
            for (cx_ = cx0_; cx_ <= cx1_; cx_++) {                                       \
                const int32_t cell_ = cy_ * (w)->grid_w + cx_;                           \
                for (q_ = (w)->cell_off[cell_]; q_ < (w)->cell_off[cell_ + 1]; q_++) {   \
                    const int32_t m = (w)->cell_items[q_];                               \
                    const double dx_ = (w)->bots[m].x - qx_, dy_ = (w)->bots[m].y - qy_; \
                    if (dx_ * dx_ + dy_ * dy_ <= r2_) { BODY; }                          \
                }                                                                        \
            }                                                                            \
    } while (0)

/* ---- patrollers ------------------------------------------------------------- */

static void wld_log_arrival(tp_world *w, int64_t slot, int32_t p, int32_t tri)
{
    tp_arrival *a = &w->log[w->log_len++];
    a->slot = slot;
    a->patroller = p;
    a->tri = tri;
}

int tp_world_place_patroller(tp_world *w, int32_t p, int32_t tri)
{
    tp_wpat *pt;
    tp_wbot *b;
    if (p < 0 || p >= w->max_pat || tri < 0 || tri >= w->n_tri)
        return TP_WORLD_EINVAL;
    if (w->log_len >= w->log_cap)
        return TP_WORLD_EFULL;
    pt = &w->pats[p];
    b = &w->bots[pt->robot];
    pt->tri = tri;
    pt->target = -1;
    pt->moved = 0;
    b->x = w->tri_cx[tri];
    b->y = w->tri_cy[tri];
    b->alive = 1;
    b->role = TP_ROLE_PATROLLER;
    b->next_slot = w->slot;
    b->last_pull = w->slot;
    w->sent[pt->robot].stamp[0] = w->sent[pt->robot].stamp[1] = -1;
    if (p >= w->n_pat)
        w->n_pat = p + 1;
    if (tp_node_place_patroller(&w->nodes[pt->robot], (tp_tri_id)tri,
                                w->nodes[w->tri_owner[tri]].cfg.id,
                                w->nodes[w->tri_v[3 * tri]].cfg.id,
                                w->nodes[w->tri_v[3 * tri + 1]].cfg.id,
                                w->nodes[w->tri_v[3 * tri + 2]].cfg.id) != TP_NODE_OK)
        return TP_WORLD_EINVAL;
    if (w->phys != NULL)
        tp_phys_place(w, p);
    wld_log_arrival(w, w->slot, p, tri);
    return TP_WORLD_OK;
}

int tp_world_kill(tp_world *w, int32_t robot)
{
    int was;
    if (robot < 0 || robot >= w->n_bots)
        return TP_WORLD_EINVAL;
    was = w->bots[robot].alive != 0;
    w->bots[robot].alive = 0;
    /* what it sent and nobody heard yet dies with it */
    w->sent[robot].stamp[0] = w->sent[robot].stamp[1] = -1;
    return was;
}

/* Move patrollers along; finished moves become arrivals. */
static void wld_motion(tp_world *w)
{
    int32_t p;
    if (w->phys != NULL) {
        tp_phys_slot(w);
        return;
    }
    for (p = 0; p < w->n_pat; p++) {
        tp_wpat *pt = &w->pats[p];
        tp_wbot *b = &w->bots[pt->robot];
        if (!b->alive || pt->target < 0)
            continue;
        if (w->slot >= pt->arrive_slot) {
            b->x = pt->x1;
            b->y = pt->y1;
            pt->tri = pt->target;
            pt->target = -1;
            pt->moved = 1;
            wld_log_arrival(w, pt->arrive_slot, p, pt->tri);
        } else {
            const double f = (double)(w->slot - pt->depart_slot) /
                             (double)(pt->arrive_slot - pt->depart_slot);
            b->x = pt->x0 + f * (pt->x1 - pt->x0);
            b->y = pt->y0 + f * (pt->y1 - pt->y0);
        }
    }
}

static void wld_start_move(tp_world *w, int32_t p, const tp_move *m)
{
    tp_wpat *pt = &w->pats[p];
    const tp_wbot *b = &w->bots[pt->robot];
    int64_t dur;
    if (w->phys != NULL) {
        tp_phys_start(w, p, m);
        return;
    }
    if (m->to >= (tp_tri_id)w->n_tri)
        return; /* the core never names a triangle the deployment lacks */
    pt->target = (int32_t)m->to;
    pt->x0 = b->x;
    pt->y0 = b->y;
    pt->x1 = w->tri_cx[m->to];
    pt->y1 = w->tri_cy[m->to];
    if (w->move_slots > 0) {
        dur = w->move_slots;
    } else {
        /* saturated: a speed of 0, NaN or so small that the move outlasts
         * any run would overflow the conversion (undefined behaviour) */
        const double d = hypot(pt->x1 - pt->x0, pt->y1 - pt->y0);
        const double q = w->speed > 0.0 ? ceil(d / w->speed) : (double)TP_WORLD_MOVE_SLOTS_MAX;
        if (q < (double)TP_WORLD_MOVE_SLOTS_MAX)
            dur = (int64_t)q;
        else
            dur = TP_WORLD_MOVE_SLOTS_MAX;
        if (dur < 1)
            dur = 1;
    }
    pt->depart_slot = w->slot;
    pt->arrive_slot = w->slot + dur;
    w->c.moves++;
}

/* Put every alive patroller on the list of each mapping robot in range. */
static void wld_patrollers_in_range(tp_world *w)
{
    int32_t p;
    w->pair_len = 0;
    for (p = 0; p < w->n_pat; p++) {
        const tp_wbot *pb = &w->bots[w->pats[p].robot];
        if (!pb->alive)
            continue;
        WLD_FOR_NEAR(w, pb->x, pb->y, m, {
            tp_wbot *mb = &w->bots[m];
            if (w->pair_len < w->pair_cap) {
                if (mb->extra_slot != w->slot) {
                    mb->extra_slot = w->slot;
                    mb->extra_head = -1;
                }
                w->pair_pat[w->pair_len] = p;
                w->pair_next[w->pair_len] = mb->extra_head;
                mb->extra_head = w->pair_len++;
            } else {
                w->c.inbox_full++;
            }
        });
    }
}

/* ---- the slot ------------------------------------------------------------------ */

static void wld_step_robot(tp_world *w, int32_t i, int32_t pat)
{
    tp_wbot *b = &w->bots[i];
    wld_inbox in;
    tp_inbox inbox;
    tp_wsent *sent = &w->sent[i];
    tp_outbox *ob;
    int32_t q;
    const int64_t since = b->last_pull;
    const uint32_t loss = b->burst_bad ? w->loss_bad : w->loss_good;

    in.n = in.n_radio = 0;
    if (pat < 0) {
        /* a mapping robot: its static links, then the patrollers in range */
        if (loss == 0 &&
            (w->link_off[i + 1] - w->link_off[i]) * WLD_PER_SENDER <= TP_WORLD_INBOX_MAX)
            wld_pull_links_lossless(w, &in, i, since);
        else
            for (q = w->link_off[i]; q < w->link_off[i + 1]; q++)
                wld_pull(w, &in, since, loss, w->link_to[q], w->link_bearing[q]);
        if (b->extra_slot == w->slot)
            for (q = b->extra_head; q >= 0; q = w->pair_next[q]) {
                const tp_wbot *pb = &w->bots[w->pats[w->pair_pat[q]].robot];
                wld_pull(w, &in, since, loss, w->pats[w->pair_pat[q]].robot,
                         tp_world_bearing(b->x, b->y, b->heading, pb->x, pb->y, w->sectors));
            }
    } else {
        /* a patroller hears the mapping robots in range */
        WLD_FOR_NEAR(w, b->x, b->y, m, {
            const tp_wbot *mb = &w->bots[m];
            wld_pull(w, &in, since, loss, m,
                     tp_world_bearing(b->x, b->y, b->heading, mb->x, mb->y, w->sectors));
        });
    }
    if (pat >= 0 && w->phys != NULL)
        in.n = tp_phys_hear(w, pat, in.rx, in.n);
    w->c.heard += (uint64_t)in.n + in.n_radio;

    /* the receiver's burst state moves once per step */
    if (w->p_enter_bad != 0) {
        const uint32_t u = wld_rand32(w);
        b->burst_bad = b->burst_bad ? (uint8_t)(u >= w->p_leave_bad) : (uint8_t)(u < w->p_enter_bad);
    }

    memcpy(&in.rx[in.n], in.radio, in.n_radio * sizeof in.radio[0]);
    inbox.rx = in.rx;
    inbox.n = (uint16_t)(in.n + in.n_radio);
    inbox.moved = 0;
    if (pat >= 0 && w->pats[pat].moved) {
        inbox.moved = (uint8_t)w->pats[pat].moved;
        w->pats[pat].moved = 0;
    }
    ob = &w->out[2 * (int64_t)i + b->cur];
    if (w->external == NULL || !w->external[i]) {
        tp_logger *box = w->bbox != NULL ? w->bbox[i] : NULL;
        if (box != NULL)
            tp_logger_bbox_input(box, &w->nodes[i], &inbox);
        tp_node_step(&w->nodes[i], &inbox, ob);
        if (box != NULL)
            tp_logger_bbox_output(box, ob);
    } else {
        if (w->ext_shadow)
            tp_node_step(&w->nodes[i], &inbox, ob);
        w->ext_step(w->ext_ctx, i, &inbox, ob);
    }
    sent->stamp[b->cur] = w->slot;
    sent->ir_len[b->cur] = ob->ir_len;
    sent->n_radio[b->cur] = ob->n_radio;
    memcpy(sent->ir[b->cur], ob->ir, sizeof sent->ir[0]);
    b->cur ^= 1u;
    b->last_pull = w->slot;
    if (ob->ir_len)
        w->c.sent_ir++;
    w->c.sent_radio += ob->n_radio;
    if (pat >= 0 && ob->has_move && w->pats[pat].target < 0)
        wld_start_move(w, pat, &ob->move);

    {
        int32_t period = w->slots;
        if (w->jitter > 0)
            period += (int32_t)(wld_rand32(w) % (uint32_t)(2 * w->jitter + 1)) - w->jitter;
        if (period < 1)
            period = 1;
        b->next_slot = w->slot + period;
    }
}

/* Mapping robots are stepped in index order, and a step touches most of
 * its node's kilobyte, in an order the hardware prefetcher does not
 * follow; beyond the caches (10^5 robots: 100 MB of nodes) each line came
 * from memory.  So the node a few robots ahead is asked for early
 * (measured: +34% robot-rounds per second at 100,000 robots, +1% at
 * 10,000). */
#define WLD_PREFETCH_AHEAD 4

static void wld_prefetch_node(const tp_world *w, int32_t i)
{
    const char *p = (const char *)&w->nodes[i];
    size_t k;
    for (k = 0; k < sizeof(tp_node); k += 64)
        __builtin_prefetch(p + k);
}

int tp_world_run(tp_world *w, int64_t slots)
{
    const int64_t end = w->slot + slots;
    while (w->slot < end) {
        int32_t i, p;
        if (w->ext_stop)
            return TP_WORLD_EEXT;
        /* room for every patroller to arrive this slot */
        if (w->log_cap - w->log_len < w->n_pat)
            return TP_WORLD_EFULL;
        wld_motion(w);
        if (w->n_pat > 0)
            wld_patrollers_in_range(w);
        for (i = 0; i < w->n_map; i++) {
            if (i + WLD_PREFETCH_AHEAD < w->n_map)
                wld_prefetch_node(w, i + WLD_PREFETCH_AHEAD);
            if (w->bots[i].alive && w->bots[i].next_slot <= w->slot)
                wld_step_robot(w, i, -1);
        }
        for (p = 0; p < w->n_pat; p++) {
            const int32_t r = w->pats[p].robot;
            if (w->bots[r].alive && w->bots[r].next_slot <= w->slot)
                wld_step_robot(w, r, p);
        }
        w->slot++;
    }
    return w->ext_stop ? TP_WORLD_EEXT : TP_WORLD_OK;
}

/* ---- set-up helpers, so that Python needs no node declarations ------------- */

size_t tp_world_node_size(void) { return sizeof(tp_node); }
size_t tp_world_outbox_size(void) { return sizeof(tp_outbox); }

int tp_world_init_robot(tp_world *w, int32_t i, uint16_t id, uint8_t role, uint8_t policy,
                        uint64_t seed, uint16_t first_round)
{
    tp_node_cfg cfg;
    tp_wbot *b;
    if (i < 0 || i >= w->n_bots)
        return TP_WORLD_EINVAL;
    tp_node_cfg_default(&cfg, id, role);
    cfg.policy = policy;
    cfg.seed = seed;
    cfg.first_round = first_round;
    if (tp_node_init(&w->nodes[i], &cfg) != TP_NODE_OK)
        return TP_WORLD_EINVAL;
    b = &w->bots[i];
    b->role = role;
    memset(&w->sent[i], 0, sizeof w->sent[i]);
    w->sent[i].stamp[0] = w->sent[i].stamp[1] = -1;
    b->extra_head = -1;
    b->extra_slot = -1;
    b->cur = 0;
    w->out[2 * (int64_t)i].ir_len = w->out[2 * (int64_t)i + 1].ir_len = 0;
    w->out[2 * (int64_t)i].n_radio = w->out[2 * (int64_t)i + 1].n_radio = 0;
    return TP_WORLD_OK;
}

int tp_world_add_side(tp_world *w, int32_t i, uint16_t nbr)
{
    return tp_node_add_neighbour(&w->nodes[i], nbr);
}

int tp_world_add_owned(tp_world *w, int32_t i, uint32_t tri, uint16_t a, uint16_t b, uint16_t c)
{
    return tp_node_add_owned_triangle(&w->nodes[i], tri, a, b, c);
}

void tp_world_node_drops(const tp_world *w, uint64_t *drop, int ndrop)
{
    int32_t i;
    int k;
    for (k = 0; k < ndrop; k++)
        drop[k] = 0;
    for (i = 0; i < w->n_bots; i++) {
        const tp_stats *s = tp_node_stats(&w->nodes[i]);
        for (k = 0; k < ndrop && k < TP_DROP_COUNT; k++)
            drop[k] += s->drop[k];
    }
}

/* Per patroller: its node's view (state, triangle), for tests and traces. */
int tp_world_patroller_state(const tp_world *w, int32_t p, uint32_t *cur)
{
    const tp_patroller *pt = tp_node_patroller(&w->nodes[w->pats[p].robot]);
    *cur = pt->cur;
    return pt->state;
}
