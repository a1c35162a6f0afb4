/* world.c - the emulator's world model (see world.h). */
#include "world.h"

#include "physics.h"

#include <math.h>
#include <pthread.h>
#include <stddef.h>
#include <string.h>

#define WLD_TWO_PI 6.283185307179586

/* ---- random numbers: a stream per robot ------------------------------------- */

/* splitmix64's finaliser: a robot's stream starts from (seed, robot) */
static uint64_t wld_mix64(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ULL;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
    return x ^ (x >> 31);
}

/* xorshift64*: a robot draws from its own state, only in its own step, so
 * what it draws cannot depend on which thread steps it or when. */
static uint32_t wld_rand32(uint64_t *state)
{
    uint64_t x = *state;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *state = x;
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
        out[k] =
            tp_world_bearing(x[src[k]], y[src[k]], heading[src[k]], x[dst[k]], y[dst[k]], sectors);
}

/* ---- threads ------------------------------------------------------------------ */

#define WLD_THREADS_MAX 64
/* A slot's robots are handed out in chunks of w->chunk contiguous robots
 * (a spatial block, the robots being in Hilbert order), taken by
 * whichever thread is free, so that a thread the machine does not run for
 * a while (it is shared) delays the slot by one chunk at most. */
#define WLD_PAT_CHUNK 16 /* patrollers a chunk, or w->chunk if fewer */
/* waits spin this many times (a pause is 40-65 ns on the AMD EPYC of
 * docs/BENCHMARKS.md: 20-30 us) before they sleep */
#define WLD_SPIN 2000

#if defined(__x86_64__) || defined(__i386__)
#define WLD_RELAX() __builtin_ia32_pause()
#elif defined(__aarch64__)
#define WLD_RELAX() __asm__ __volatile__("yield")
#else
#define WLD_RELAX() ((void)0)
#endif

struct wld_run;

/* One thread of a run: its own counters and the outbox its robots' steps
 * write into (reused robot after robot, so it stays in the thread's
 * cache; what a robot sent is copied from it into sent/radio). */
typedef struct wld_thread {
    tp_world *w;
    struct wld_run *run;
    tp_world_counters c;
    tp_outbox ob;
    int index;
    pthread_t tid;
} __attribute__((aligned(64))) wld_thread;

/* A run's slots: thread 0 (the caller) moves the patrollers, then opens
 * the slot (its generation `gen`); every thread takes chunks until none
 * is left; the slot is over when `done` reaches n_chunks. */
typedef struct wld_run {
    tp_world *w;
    int64_t end;                  /* the slot to stop at */
    int n;                        /* threads */
    int32_t chunk, pat_chunk;     /* robots a chunk */
    int32_t map_chunks, n_chunks; /* chunks of mapping robots, then of patrollers */
    int64_t now;                  /* the open slot */
    unsigned gen;                 /* the open slot's generation (0: none yet) */
    uint64_t next;                /* gen << 32 | the next chunk to take */
    int32_t done;                 /* chunks of the open slot stepped */
    int stop;                     /* the run is over */
    int rc;
    int sleeping; /* threads waiting on cv (for gen, or thread 0 for done) */
    pthread_mutex_t mu;
    pthread_cond_t cv;
} __attribute__((aligned(64))) wld_run;

static void wld_wake(wld_run *run)
{
    if (__atomic_load_n(&run->sleeping, __ATOMIC_SEQ_CST) > 0) {
        pthread_mutex_lock(&run->mu);
        pthread_cond_broadcast(&run->cv);
        pthread_mutex_unlock(&run->mu);
    }
}

/* Wait until *p != v (if `differ`) or *p == v: spin, then sleep.  Whoever
 * changes *p changes it before it looks at `sleeping`, and a sleeper counts
 * itself before it looks at *p again: one of them sees the other. */
static void wld_wait(wld_run *run, const void *p, int is_gen, unsigned v)
{
    int k;
#define WLD_READY()                                                       \
    (is_gen ? __atomic_load_n((const unsigned *)p, __ATOMIC_SEQ_CST) != v \
            : (unsigned)__atomic_load_n((const int32_t *)p, __ATOMIC_SEQ_CST) == v)
    for (k = 0; k < WLD_SPIN; k++) {
        if (WLD_READY())
            return;
        WLD_RELAX();
    }
    pthread_mutex_lock(&run->mu);
    __atomic_add_fetch(&run->sleeping, 1, __ATOMIC_SEQ_CST);
    while (!WLD_READY())
        pthread_cond_wait(&run->cv, &run->mu);
    __atomic_sub_fetch(&run->sleeping, 1, __ATOMIC_SEQ_CST);
    pthread_mutex_unlock(&run->mu);
#undef WLD_READY
}

/* ---- hearing -------------------------------------------------------------- */

/* IR messages fill rx from the front and radio messages a second array;
 * the radio ones are appended before the step.  The core walks the inbox
 * once for IR and once for radio: grouped, its tests on the channel are
 * predictable (interleaved, they cost a mispredicted branch per message). */
typedef struct wld_inbox {
    tp_rx rx[TP_WORLD_INBOX_MAX];
    tp_rx radio[TP_WORLD_INBOX_MAX];
    unsigned n, n_radio;
} wld_inbox;

/* What the robot being stepped reads: the versions sent in [since, now),
 * its loss probability (* 2^32, in its burst state) and its stream. */
typedef struct wld_recv {
    int64_t since, now;
    uint32_t loss;
    int sync; /* synchronous rounds: only version (now - 1) & 1 can be new */
    uint64_t *rng;
} wld_recv;

/* Unsynchronised, a send slot may be read while the thread stepping its
 * robot writes it (the version it overwrites, which no receiver needs any
 * more): relaxed atomics, plain moves on the hosts we run on. */
static inline int64_t wld_stamp(const tp_wsent *s)
{
    return __atomic_load_n(&s->stamp, __ATOMIC_RELAXED);
}

static inline size_t wld_version(const tp_world *w, int v)
{
    return (size_t)v * (size_t)w->n_bots;
}

/* One message reaches the receiver, unless lost or its inbox is full.
 * Deliveries heard are counted once per step, from the inbox. */
static void wld_deliver(wld_thread *t, wld_inbox *in, const wld_recv *r, const uint8_t *data,
                        uint8_t len, uint8_t chan, tp_bearing bearing)
{
    tp_rx *slot;
    if (r->loss != 0 && wld_rand32(r->rng) < r->loss) {
        t->c.lost++;
        return;
    }
    if (in->n + in->n_radio >= TP_WORLD_INBOX_MAX) {
        t->c.inbox_full++;
        return;
    }
    slot = chan == TP_CHAN_IR ? &in->rx[in->n++] : &in->radio[in->n_radio++];
    slot->data = data;
    slot->len = len;
    slot->chan = chan;
    slot->bearing = bearing;
}

/* Everything robot j sent that the receiver has not heard yet: the outbox
 * versions sent in slots [since, now), version 0 first.  A version in that
 * window is never the one being written in this slot (world.h), so its
 * bytes are read without care. */
static void wld_pull(wld_thread *t, wld_inbox *in, const wld_recv *r, int32_t j, tp_bearing bearing)
{
    const tp_world *w = t->w;
    int v;
    for (v = 0; v < 2; v++) {
        const size_t x = wld_version(w, v) + (size_t)j;
        const tp_wsent *s = &w->sent[x];
        int64_t stamp;
        int k;
        if (r->sync && v != (int)((r->now - 1) & 1))
            continue; /* the version its robot is writing now */
        stamp = wld_stamp(s);
        if (stamp < r->since || stamp >= r->now)
            continue;
        if (s->ir_len)
            wld_deliver(t, in, r, s->ir, s->ir_len, TP_CHAN_IR, bearing);
        for (k = 0; k < s->n_radio; k++)
            wld_deliver(t, in, r, w->radio[x].data[k], w->radio[x].len[k], TP_CHAN_RADIO, bearing);
    }
}

/* The links of mapping robot i that carry radio in version v, listed
 * without a branch per link (whether a neighbour sent radio changes from
 * neighbour to neighbour); returns how many. */
static unsigned wld_radio_links(const tp_world *w, int32_t i, int v, int32_t *with_radio)
{
    const uint8_t *rn = w->radio_n + wld_version(w, v);
    const int32_t *to = w->link_to;
    const int32_t q1 = w->link_off[i + 1];
    unsigned k = 0;
    int32_t q;
    for (q = w->link_off[i]; q < q1; q++) {
        with_radio[k] = q;
        k += rn[to[q]] != 0;
    }
    return k;
}

/* The radio packets of the links listed, in link order, into rx. */
static unsigned wld_radio_entries(const tp_world *w, int v, const int32_t *with_radio, unsigned k,
                                  tp_rx *rx)
{
    const size_t x = wld_version(w, v);
    const uint8_t *rn = w->radio_n + x;
    unsigned m, n = 0;
    for (m = 0; m < k; m++) {
        const int32_t q = with_radio[m], j = w->link_to[q];
        const tp_wradio *rd = &w->radio[x + (size_t)j];
        const unsigned nrad = rn[j];
        unsigned c;
        for (c = 0; c < nrad; c++) {
            tp_rx *e = &rx[n++];
            e->data = rd->data[c];
            e->len = rd->len[c];
            e->chan = TP_CHAN_RADIO;
            e->bearing = w->link_bearing[q];
        }
    }
    return n;
}

/* A mapping robot's links with radio, found a few robots ahead of its
 * step, while their radio packets are fetched (the first reader of a
 * packet finds it in no cache: it was written a whole slot ago). */
#define WLD_AHEAD 3
typedef struct wld_ahead {
    int32_t robot;  /* whose, or -1 */
    unsigned k, nr; /* links with radio, radio packets */
    int32_t with_radio[TP_WORLD_INBOX_MAX / (1 + TP_RADIO_TX_MAX)];
} wld_ahead;

static void wld_look_ahead(const tp_world *w, int v, int32_t i, wld_ahead *ah)
{
    const size_t x = wld_version(w, v);
    unsigned m;
    ah->robot = i;
    ah->k = wld_radio_links(w, i, v, ah->with_radio);
    ah->nr = 0;
    for (m = 0; m < ah->k; m++) {
        const int32_t j = w->link_to[ah->with_radio[m]];
        ah->nr += w->radio_n[x + (size_t)j];
        __builtin_prefetch(&w->radio[x + (size_t)j]);
    }
}

/* Large swarms keep no link_rx (it would not stay in any cache): robot i's
 * beacon entries are built from its senders' records of version v, which
 * do (16 bytes a robot); in synchronous rounds a link is heard when its
 * sender's record has a beacon (a dead one's was cleared).  Returns how
 * many. */
static unsigned wld_beacon_entries(const tp_world *w, int v, int32_t i, tp_rx *rx)
{
    const tp_wsent *sent = w->sent + wld_version(w, v);
    const int32_t *to = w->link_to;
    const uint8_t *bearings = w->link_bearing;
    const int32_t q1 = w->link_off[i + 1];
    unsigned n = 0;
    int32_t q;
    for (q = w->link_off[i]; q < q1; q++) {
        const tp_wsent *s = &sent[to[q]];
        tp_rx e;
        e.data = s->ir;
        e.len = s->ir_len;
        e.chan = TP_CHAN_IR;
        e.bearing = bearings[q];
        rx[n] = e;
        n += s->ir_len != 0; /* not counted: overwritten next */
    }
    return n;
}

static void wld_links_rx_of(tp_world *w, int32_t i)
{
    const int32_t q0 = w->link_off[i], q1 = w->link_off[i + 1];
    int32_t q, k = 0;
    for (q = q0; q < q1; q++) {
        const int32_t j = w->link_to[q];
        int v;
        if (!w->bots[j].alive)
            continue;
        for (v = 0; v < 2; v++) {
            tp_rx *e = tp_world_link_rx_at(w, v, i) + k;
            e->data = w->sent[wld_version(w, v) + (size_t)j].ir;
            e->len = TP_WIRE_BEACON_LEN;
            e->chan = TP_CHAN_IR;
            e->bearing = w->link_bearing[q];
        }
        k++;
    }
    w->link_rx_n[i] = (int16_t)k;
}

void tp_world_links_rx(tp_world *w)
{
    int32_t i;
    if (w->link_rx == NULL)
        return;
    for (i = 0; i < w->n_map; i++)
        wld_links_rx_of(w, i);
}

/* Runs BODY for every mapping robot m within range of (PX, PY), by the grid. */
#define WLD_FOR_NEAR(w, PX, PY, m, BODY)                                                 \
    do {                                                                                 \
        const double qx_ = (PX), qy_ = (PY), r_ = (w)->range, r2_ = r_ * r_;             \
        int32_t cx0_ = (int32_t)floor((qx_ - r_ - (w)->grid_x0) / (w)->grid_cell);       \
        int32_t cx1_ = (int32_t)floor((qx_ + r_ - (w)->grid_x0) / (w)->grid_cell);       \
        int32_t cy0_ = (int32_t)floor((qy_ - r_ - (w)->grid_y0) / (w)->grid_cell);       \
        int32_t cy1_ = (int32_t)floor((qy_ + r_ - (w)->grid_y0) / (w)->grid_cell);       \
        int32_t cx_, cy_, q_;                                                            \
        if (cx0_ < 0)                                                                    \
            cx0_ = 0;                                                                    \
        if (cy0_ < 0)                                                                    \
            cy0_ = 0;                                                                    \
        if (cx1_ >= (w)->grid_w)                                                         \
            cx1_ = (w)->grid_w - 1;                                                      \
        if (cy1_ >= (w)->grid_h)                                                         \
            cy1_ = (w)->grid_h - 1;                                                      \
        for (cy_ = cy0_; cy_ <= cy1_; cy_++)                                             \
            for (cx_ = cx0_; cx_ <= cx1_; cx_++) {                                       \
                const int32_t cell_ = cy_ * (w)->grid_w + cx_;                           \
                for (q_ = (w)->cell_off[cell_]; q_ < (w)->cell_off[cell_ + 1]; q_++) {   \
                    const int32_t m = (w)->cell_items[q_];                               \
                    const double dx_ = (w)->bots[m].x - qx_, dy_ = (w)->bots[m].y - qy_; \
                    if (dx_ * dx_ + dy_ * dy_ <= r2_) {                                  \
                        BODY;                                                            \
                    }                                                                    \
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

static void wld_silence(tp_world *w, int32_t robot)
{
    int v;
    for (v = 0; v < 2; v++) {
        const size_t x = wld_version(w, v) + (size_t)robot;
        w->sent[x].stamp = -1;
        w->sent[x].ir_len = 0; /* synchronous rounds tell a silent link by it */
        w->sent[x].n_radio = 0;
        if (w->radio_n != NULL)
            w->radio_n[x] = 0;
    }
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
    wld_silence(w, pt->robot);
    if (p >= w->n_pat)
        w->n_pat = p + 1;
    if (tp_node_place_patroller(
            &w->nodes[pt->robot], (tp_tri_id)tri, w->nodes[w->tri_owner[tri]].cfg.id,
            w->nodes[w->tri_v[3 * tri]].cfg.id, w->nodes[w->tri_v[3 * tri + 1]].cfg.id,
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
    wld_silence(w, robot);
    if (was && robot < w->n_map && w->link_rx != NULL) {
        int32_t q; /* links are symmetric: those it hears hear it */
        for (q = w->link_off[robot]; q < w->link_off[robot + 1]; q++)
            wld_links_rx_of(w, w->link_to[q]);
    }
    return was;
}

/* Move patrollers along; finished moves become arrivals. */
static void wld_motion(tp_world *w, int64_t now)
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
        if (now >= pt->arrive_slot) {
            b->x = pt->x1;
            b->y = pt->y1;
            pt->tri = pt->target;
            pt->target = -1;
            pt->moved = 1;
            wld_log_arrival(w, pt->arrive_slot, p, pt->tri);
        } else {
            const double f =
                (double)(now - pt->depart_slot) / (double)(pt->arrive_slot - pt->depart_slot);
            b->x = pt->x0 + f * (pt->x1 - pt->x0);
            b->y = pt->y0 + f * (pt->y1 - pt->y0);
        }
    }
}

static void wld_start_move(wld_thread *t, int32_t p, const tp_move *m, int64_t now)
{
    tp_world *w = t->w;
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
    pt->depart_slot = now;
    pt->arrive_slot = now + dur;
    t->c.moves++;
}

/* Put every alive patroller on the list of each mapping robot in range. */
static void wld_patrollers_in_range(wld_thread *t, int64_t now)
{
    tp_world *w = t->w;
    int32_t p;
    w->pair_len = 0;
    for (p = 0; p < w->n_pat; p++) {
        const tp_wbot *pb = &w->bots[w->pats[p].robot];
        if (!pb->alive)
            continue;
        WLD_FOR_NEAR(w, pb->x, pb->y, m, {
            tp_wbot *mb = &w->bots[m];
            if (w->pair_len < w->pair_cap) {
                if (mb->extra_slot != now) {
                    mb->extra_slot = now;
                    mb->extra_head = -1;
                }
                w->pair_pat[w->pair_len] = p;
                w->pair_next[w->pair_len] = mb->extra_head;
                mb->extra_head = w->pair_len++;
            } else {
                t->c.inbox_full++;
            }
        });
    }
}

/* ---- the slot ------------------------------------------------------------------ */

/* What robot i sent in this slot becomes its outbox version v. */
static void wld_publish(tp_world *w, int32_t i, int v, const tp_outbox *ob, int64_t now)
{
    const size_t x = wld_version(w, v) + (size_t)i;
    tp_wsent *s = &w->sent[x];
    int k;
    if (ob->n_radio) {
        tp_wradio *r = &w->radio[x];
        for (k = 0; k < ob->n_radio && k < TP_RADIO_TX_MAX; k++) {
            const uint8_t len =
                ob->radio_len[k] <= TP_RADIO_PAYLOAD_MAX ? ob->radio_len[k] : TP_RADIO_PAYLOAD_MAX;
            r->len[k] = len;
            memcpy(r->data[k], ob->radio[k], len);
        }
    }
    s->ir_len = ob->ir_len <= TP_IR_PAYLOAD_MAX ? ob->ir_len : TP_IR_PAYLOAD_MAX;
    s->n_radio = ob->n_radio <= TP_RADIO_TX_MAX ? ob->n_radio : TP_RADIO_TX_MAX;
    if (w->radio_n != NULL)
        w->radio_n[x] = s->n_radio;
    if (s->ir_len != TP_WIRE_BEACON_LEN && i < w->n_map)
        __atomic_store_n(&w->irregular, 1, __ATOMIC_RELAXED); /* link_rx would be wrong */
    memcpy(s->ir, ob->ir, sizeof s->ir); /* the step found it zeroed: no stale bytes */
    __atomic_store_n(&s->stamp, now, __ATOMIC_RELAXED);
}

static int wld_sync(const tp_world *w)
{
    return w->slots == 1 && w->jitter == 0;
}

/* Synchronous lossless rounds after the first, beacons of the usual
 * length: mapping robots hear their links through link_rx. */
static int wld_links_fast(const tp_world *w, int64_t now)
{
    return wld_sync(w) && w->loss_good == 0 && w->p_enter_bad == 0 && now >= 1 &&
           w->radio_n != NULL && !__atomic_load_n(&w->irregular, __ATOMIC_RELAXED);
}

/* Step robot i (patroller `pat`, or -1); `ah`: its look-ahead, or NULL. */
static void wld_step_robot(wld_thread *t, int32_t i, int32_t pat, int64_t now, const wld_ahead *ah)
{
    tp_world *w = t->w;
    tp_wbot *b = &w->bots[i];
    tp_outbox *ob = &t->ob;
    wld_inbox in;
    tp_inbox inbox;
    wld_recv r;
    int32_t q;
    int v;

    r.since = b->last_pull;
    r.now = now;
    r.loss = b->burst_bad ? w->loss_bad : w->loss_good;
    r.sync = wld_sync(w);
    r.rng = &b->rng;
    in.n = in.n_radio = 0;
    inbox.rx = in.rx;
    if (pat < 0) {
        /* a mapping robot: its static links, then the patrollers in range */
        const int32_t q0 = w->link_off[i], q1 = w->link_off[i + 1];
        const int extras = b->extra_slot == now;
        if (wld_links_fast(w, now) && (q1 - q0) * (1 + TP_RADIO_TX_MAX) <= TP_WORLD_INBOX_MAX) {
            /* synchronous, lossless (the inbox cannot fill): what the
             * links sent is what every alive one sent in the last slot,
             * beacons as link_rx already says, then the radio */
            const int vr = (int)((now - 1) & 1);
            tp_rx *base = w->link_rx != NULL ? tp_world_link_rx_at(w, vr, i) : NULL;
            wld_ahead here;
            const int32_t *with_radio;
            unsigned k, nr;
            const unsigned n_ir =
                base != NULL ? (unsigned)w->link_rx_n[i] : wld_beacon_entries(w, vr, i, in.rx);
            if (ah == NULL || ah->robot != i) {
                wld_look_ahead(w, vr, i, &here);
                ah = &here;
            }
            with_radio = ah->with_radio;
            k = ah->k;
            nr = ah->nr;
            if (base != NULL && !extras && nr <= TP_WORLD_RX_RADIO &&
                (w->bbox == NULL || w->bbox[i] == NULL) &&
                (w->external == NULL || !w->external[i])) {
                /* the core reads it in place, the radio in front (the
                 * inbox of a recorded or external robot keeps the order of
                 * the copy below, as the general path has it) */
                wld_radio_entries(w, vr, with_radio, k, base - nr);
                inbox.rx = base - nr;
                in.n = n_ir + nr;
            } else {
                if (base != NULL)
                    memcpy(in.rx, base, n_ir * sizeof in.rx[0]);
                in.n = n_ir;
                if (!extras)
                    in.n += wld_radio_entries(w, vr, with_radio, k, in.rx + n_ir);
                else
                    in.n_radio = wld_radio_entries(w, vr, with_radio, k, in.radio);
            }
        } else {
            for (q = q0; q < q1; q++)
                wld_pull(t, &in, &r, w->link_to[q], w->link_bearing[q]);
        }
        if (extras)
            for (q = b->extra_head; q >= 0; q = w->pair_next[q]) {
                const int32_t j = w->pats[w->pair_pat[q]].robot;
                const tp_wbot *pb = &w->bots[j];
                wld_pull(t, &in, &r, j,
                         tp_world_bearing(b->x, b->y, b->heading, pb->x, pb->y, w->sectors));
            }
    } else {
        /* a patroller hears the mapping robots in range */
        WLD_FOR_NEAR(w, b->x, b->y, m, {
            const tp_wbot *mb = &w->bots[m];
            wld_pull(t, &in, &r, m,
                     tp_world_bearing(b->x, b->y, b->heading, mb->x, mb->y, w->sectors));
        });
    }
    if (pat >= 0 && w->phys != NULL)
        in.n = tp_phys_hear(w, pat, in.rx, in.n);
    t->c.heard += (uint64_t)in.n + in.n_radio;

    /* the receiver's burst state moves once per step */
    if (w->p_enter_bad != 0) {
        const uint32_t u = wld_rand32(&b->rng);
        b->burst_bad =
            b->burst_bad ? (uint8_t)(u >= w->p_leave_bad) : (uint8_t)(u < w->p_enter_bad);
    }

    if (in.n_radio)
        memcpy(&in.rx[in.n], in.radio, in.n_radio * sizeof in.radio[0]);
    inbox.n = (uint16_t)(in.n + in.n_radio);
    inbox.moved = 0;
    if (pat >= 0 && w->pats[pat].moved) {
        inbox.moved = (uint8_t)w->pats[pat].moved;
        w->pats[pat].moved = 0;
    }
    memset(ob->ir, 0, sizeof ob->ir);
    if (w->external == NULL || !w->external[i]) {
        tp_logger *box = w->bbox != NULL ? w->bbox[i] : NULL;
        if (box != NULL)
            tp_logger_bbox_input(box, &w->nodes[i], &inbox);
        tp_node_step(&w->nodes[i], &inbox, ob);
        if (box != NULL)
            tp_logger_bbox_output(box, ob);
    } else {
        ob->ir_len = ob->n_radio = ob->has_move = 0;
        if (w->ext_shadow)
            tp_node_step(&w->nodes[i], &inbox, ob);
        w->ext_step(w->ext_ctx, i, &inbox, ob);
    }
    if (r.sync) {
        v = (int)(now & 1);
    } else {
        v = b->cur;
        b->cur ^= 1u;
    }
    wld_publish(w, i, v, ob, now);
    b->last_pull = now;
    if (ob->ir_len)
        t->c.sent_ir++;
    t->c.sent_radio += ob->n_radio;
    if (pat >= 0 && ob->has_move && w->pats[pat].target < 0)
        wld_start_move(t, pat, &ob->move, now);

    {
        int32_t period = w->slots;
        if (w->jitter > 0)
            period += (int32_t)(wld_rand32(&b->rng) % (uint32_t)(2 * w->jitter + 1)) - w->jitter;
        if (period < 1)
            period = 1;
        b->next_slot = now + period;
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

/* ... and its inbox entries (two radio ones in front, its beacons) */
static void wld_prefetch_rx(const tp_world *w, int v, int32_t i)
{
    const char *p = (const char *)(tp_world_link_rx_at(w, v, i) - 2);
    const char *end = (const char *)(tp_world_link_rx_at(w, v, i) + w->link_rx_n[i]);
    for (; p < end; p += 64)
        __builtin_prefetch(p);
}

/* Chunk c of the open slot: mapping robots, or patrollers. */
static void wld_step_chunk(wld_thread *t, int32_t c, int64_t now)
{
    tp_world *w = t->w;
    const wld_run *run = t->run;
    int32_t i, p;
    if (c < run->map_chunks) {
        const int32_t lo = c * run->chunk;
        const int32_t hi = lo + run->chunk < w->n_map ? lo + run->chunk : w->n_map;
        const int fast = wld_links_fast(w, now), vr = (int)((now - 1) & 1);
        wld_ahead ah[WLD_AHEAD + 1];
        for (i = 0; i <= WLD_AHEAD; i++)
            ah[i].robot = -1;
        for (i = lo; i < hi; i++) {
            if (i + WLD_PREFETCH_AHEAD < hi) {
                wld_prefetch_node(w, i + WLD_PREFETCH_AHEAD);
                if (fast && w->link_rx != NULL)
                    wld_prefetch_rx(w, vr, i + WLD_PREFETCH_AHEAD);
            }
            if (fast && i + WLD_AHEAD < hi)
                wld_look_ahead(w, vr, i + WLD_AHEAD, &ah[(i + WLD_AHEAD) % (WLD_AHEAD + 1)]);
            if (w->bots[i].alive && w->bots[i].next_slot <= now)
                wld_step_robot(t, i, -1, now, &ah[i % (WLD_AHEAD + 1)]);
        }
    } else {
        const int32_t lo = (c - run->map_chunks) * run->pat_chunk;
        const int32_t hi = lo + run->pat_chunk < w->n_pat ? lo + run->pat_chunk : w->n_pat;
        for (p = lo; p < hi; p++) {
            const int32_t r = w->pats[p].robot;
            if (w->bots[r].alive && w->bots[r].next_slot <= now)
                wld_step_robot(t, r, p, now, NULL);
        }
    }
}

/* Take and step chunks of slot generation `gen` until none is left.  A
 * chunk taken keeps the slot open, so run->now is the slot's until it is
 * stepped. */
static void wld_take_chunks(wld_thread *t, unsigned gen)
{
    wld_run *run = t->run;
    for (;;) {
        uint64_t v = __atomic_load_n(&run->next, __ATOMIC_SEQ_CST);
        const uint32_t c = (uint32_t)v;
        if ((unsigned)(v >> 32) != gen || c >= (uint32_t)run->n_chunks)
            return;
        if (!__atomic_compare_exchange_n(&run->next, &v, v + 1, 0, __ATOMIC_SEQ_CST,
                                         __ATOMIC_SEQ_CST))
            continue;
        wld_step_chunk(t, (int32_t)c, run->now);
        if (__atomic_add_fetch(&run->done, 1, __ATOMIC_SEQ_CST) == run->n_chunks)
            wld_wake(run); /* thread 0 may be waiting for the last one */
    }
}

/* Thread 0, between two slots: whether to go on, and if so the
 * patrollers' motion and who hears them in slot `now`. */
static int wld_between(wld_thread *t, int64_t now)
{
    tp_world *w = t->w;
    wld_run *run = t->run;
    if (now >= run->end)
        return 1;
    if (w->ext_stop) {
        run->rc = TP_WORLD_EEXT;
        return 1;
    }
    /* room for every patroller to arrive this slot */
    if (w->log_cap - w->log_len < w->n_pat) {
        run->rc = TP_WORLD_EFULL;
        return 1;
    }
    wld_motion(w, now);
    if (w->n_pat > 0)
        wld_patrollers_in_range(t, now);
    return 0;
}

/* Thread 0: slot after slot, the patrollers moved, the slot opened, its
 * share of the chunks, the wait for the others'. */
static void wld_lead(wld_thread *t)
{
    wld_run *run = t->run;
    int64_t now = t->w->slot;
    unsigned gen = 0;
    for (;;) {
        const int stop = wld_between(t, now);
        gen++;
        if (stop) {
            __atomic_store_n(&run->stop, 1, __ATOMIC_SEQ_CST);
        } else {
            run->now = now;
            __atomic_store_n(&run->done, 0, __ATOMIC_SEQ_CST);
            __atomic_store_n(&run->next, (uint64_t)gen << 32, __ATOMIC_SEQ_CST);
        }
        __atomic_store_n(&run->gen, gen, __ATOMIC_SEQ_CST);
        if (run->n > 1)
            wld_wake(run);
        if (stop)
            break;
        wld_take_chunks(t, gen);
        if (run->n > 1)
            wld_wait(run, &run->done, 0, (unsigned)run->n_chunks);
        now++;
        t->w->slot = now;
    }
}

/* The other threads: every slot opened, chunks until none is left. */
static void *wld_follow(void *arg)
{
    wld_thread *t = arg;
    wld_run *run = t->run;
    unsigned seen = 0;
    for (;;) {
        wld_wait(run, &run->gen, 1, seen);
        seen = __atomic_load_n(&run->gen, __ATOMIC_SEQ_CST);
        if (__atomic_load_n(&run->stop, __ATOMIC_SEQ_CST))
            break;
        /* a thread late for slot `seen` finds no chunk of it left */
        wld_take_chunks(t, seen);
    }
    return NULL;
}

int tp_world_threads_used(const tp_world *w)
{
    int n = w->threads < 1 ? 1 : w->threads;
    const int32_t chunk = w->chunk < 1 ? 1 : w->chunk;
    const int32_t chunks = (int32_t)(((int64_t)w->n_map + chunk - 1) / chunk);
    if (n > WLD_THREADS_MAX)
        n = WLD_THREADS_MAX;
    if (n > chunks / 2)
        n = chunks / 2;
    /* a floor (physics.c) draws from one random stream and keeps shared
     * counters while patrollers hear: it runs on one thread */
    if (w->external != NULL || w->phys != NULL || n < 1)
        n = 1;
    return n;
}

const char *tp_world_strerror(int rc)
{
    switch (rc) {
    case TP_WORLD_OK:
        return "ok";
    case TP_WORLD_EFULL:
        return "the arrival log is full (drain it and run on)";
    case TP_WORLD_EINVAL:
        return "an argument is out of range";
    case TP_WORLD_EEXT:
        return "an external robot's step stopped the run";
    default:
        return 0;
    }
}

int tp_world_run(tp_world *w, int64_t slots)
{
    wld_thread t[WLD_THREADS_MAX];
    wld_run run;
    int n = tp_world_threads_used(w), k;
    if (w->jitter < 0 || (w->jitter > 0 && 2 * (w->slots - w->jitter) <= w->slots + w->jitter))
        return TP_WORLD_EINVAL; /* a version overwritten before every receiver heard it */
    memset(&run, 0, sizeof run);
    run.w = w;
    run.end = w->slot + slots;
    run.rc = TP_WORLD_OK;
    run.chunk = w->chunk < 1 ? 1 : w->chunk;
    run.pat_chunk = run.chunk < WLD_PAT_CHUNK ? run.chunk : WLD_PAT_CHUNK;
    run.map_chunks = (int32_t)(((int64_t)w->n_map + run.chunk - 1) / run.chunk);
    run.n_chunks = run.map_chunks + (w->n_pat + run.pat_chunk - 1) / run.pat_chunk;
    run.n = 1;
    for (k = 0; k < n; k++) {
        memset(&t[k].c, 0, sizeof t[k].c);
        t[k].w = w;
        t[k].run = &run;
        t[k].index = k;
    }
    pthread_mutex_init(&run.mu, NULL);
    pthread_cond_init(&run.cv, NULL);
    /* a thread that cannot be started only leaves more chunks to the others */
    for (k = 1; k < n && pthread_create(&t[k].tid, NULL, wld_follow, &t[k]) == 0; k++)
        run.n++;
    wld_lead(&t[0]);
    for (k = 1; k < run.n; k++)
        pthread_join(t[k].tid, NULL);
    pthread_cond_destroy(&run.cv);
    pthread_mutex_destroy(&run.mu);
    for (k = 0; k < run.n; k++) {
        w->c.sent_ir += t[k].c.sent_ir;
        w->c.sent_radio += t[k].c.sent_radio;
        w->c.heard += t[k].c.heard;
        w->c.lost += t[k].c.lost;
        w->c.inbox_full += t[k].c.inbox_full;
        w->c.moves += t[k].c.moves;
    }
    if (run.rc == TP_WORLD_OK && w->ext_stop)
        run.rc = TP_WORLD_EEXT;
    return run.rc;
}

/* ---- set-up helpers, so that Python needs no node declarations ------------- */

size_t tp_world_node_size(void)
{
    return sizeof(tp_node);
}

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
    b->rng = wld_mix64(w->seed ^ wld_mix64((uint64_t)i)) | 1u; /* xorshift: never 0 */
    memset(&w->sent[wld_version(w, 0) + (size_t)i], 0, sizeof(tp_wsent));
    memset(&w->sent[wld_version(w, 1) + (size_t)i], 0, sizeof(tp_wsent));
    wld_silence(w, i);
    b->extra_head = -1;
    b->extra_slot = -1;
    b->cur = 0;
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
