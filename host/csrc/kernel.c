/* kernel.c - the graph-level patrol kernel (see kernel.h). */
#include "kernel.h"

#include <stddef.h>

#if defined(__GNUC__)
#define TP_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define TP_ALWAYS_INLINE inline
#endif

const char *tp_kernel_strerror(int rc)
{
    switch (rc) {
    case TP_KERNEL_OK:
        return "ok";
    case TP_KERNEL_EBADPOLICY:
        return "no such policy";
    case TP_KERNEL_EBADSTART:
        return "a robot starts outside the graph";
    case TP_KERNEL_EBADARG:
        return "an empty graph, a negative count or a missing array";
    default:
        return 0;
    }
}

int tp_kernel_init(tp_kernel *k, int policy, int32_t n, int32_t m, const int32_t *offsets,
                   const tp_arc *arcs, tp_vertex_state *vertices, tp_counter *edges, int32_t robots,
                   int32_t *pos, const int32_t *starts, uint64_t seed)
{
    int32_t v, i;
    if (policy < 0 || policy >= TP_POLICY_COUNT)
        return TP_KERNEL_EBADPOLICY;
    if (n <= 0 || m < 0 || robots < 0 || offsets == NULL || vertices == NULL)
        return TP_KERNEL_EBADARG;
    for (i = 0; i < robots; i++)
        if (starts[i] < 0 || starts[i] >= n)
            return TP_KERNEL_EBADSTART;

    k->policy = (tp_policy)policy;
    k->n = n;
    k->m = m;
    k->robots = robots;
    k->offsets = offsets;
    k->arcs = arcs;
    k->vertices = vertices;
    k->edges = edges;
    k->pos = pos;
    tp_rng_seed(&k->rng, seed);
    k->t = 0;
    k->window_a = 0;
    k->window_b = INT64_MAX;
    k->gap_count = k->gap_sum = 0;
    k->sample_every = 0;
    k->series = NULL;
    k->series_cap = k->series_len = 0;
    k->trace = NULL;
    k->trace_t0 = k->trace_rows = 0;

    for (v = 0; v < n; v++) {
        vertices[v].c.last = -1;
        vertices[v].c.count = 0;
        vertices[v].max_gap = 0;
        vertices[v].rotor = 0;
        vertices[v].unused = 0;
    }
    for (v = 0; v < m; v++) {
        edges[v].last = -1;
        edges[v].count = 0;
    }
    for (i = 0; i < robots; i++) {
        pos[i] = starts[i];
        vertices[starts[i]].c.last = 0;
        vertices[starts[i]].c.count++;
    }
    return TP_KERNEL_OK;
}

void tp_kernel_set_window(tp_kernel *k, int64_t a, int64_t b)
{
    k->window_a = a;
    k->window_b = b;
}

void tp_kernel_set_series(tp_kernel *k, int64_t every, int64_t *buf, int64_t cap)
{
    k->sample_every = (buf != NULL && cap > 0) ? every : 0;
    k->series = buf;
    k->series_cap = cap;
    k->series_len = 0;
}

void tp_kernel_set_trace(tp_kernel *k, int32_t *buf, int64_t t0, int64_t rows)
{
    k->trace = buf;
    k->trace_t0 = t0;
    k->trace_rows = buf != NULL ? rows : 0;
}

/* One step of every robot in index order, for a policy known at compile
 * time (the dispatcher below passes constants, so each combination of policy
 * and recording becomes its own tight loop). */
static TP_ALWAYS_INLINE void step_all(tp_kernel *k, const tp_policy policy, const int record)
{
    const int32_t *off = k->offsets;
    const tp_arc *arcs = k->arcs;
    tp_vertex_state *vs = k->vertices;
    tp_counter *es = k->edges;
    int32_t *pos = k->pos;
    const int64_t t = ++k->t;
    int32_t i;

    for (i = 0; i < k->robots; i++) {
        const int32_t u = pos[i];
        const int32_t beg = off[u], end = off[u + 1];
        int32_t j, w, e;
        tp_vertex_state *wv;

        if (beg == end)
            continue; /* isolated vertex: the robot stays, nothing changes */

        if (policy == TP_POLICY_ROTOR) {
            j = beg + (int32_t)tp_rotor_next(&vs[u].rotor, (uint32_t)(end - beg));
        } else if (policy == TP_POLICY_RANDOM) {
            j = beg + (int32_t)tp_rng_index(&k->rng, (uint32_t)(end - beg));
        } else {
            tp_choice ch;
            int32_t a;
            tp_choice_init(&ch);
            for (a = beg; a < end; a++) {
                const tp_counter *c =
                    tp_policy_on_edges(policy) ? &es[arcs[a].edge] : &vs[arcs[a].to].c;
                tp_choice_offer(&ch, (uint32_t)a, tp_policy_key(policy, c));
            }
            j = (int32_t)ch.index;
        }

        w = arcs[j].to;
        e = arcs[j].edge;
        wv = &vs[w];
        if (wv->c.last != t) { /* a new distinct visit time of w */
            if (record && wv->c.last >= 0) {
                const int64_t gap = t - wv->c.last;
                k->gap_sum += (uint64_t)gap;
                k->gap_count++;
                if (gap > wv->max_gap)
                    wv->max_gap = gap;
            }
            wv->c.last = t;
        }
        wv->c.count++;
        es[e].last = t;
        es[e].count++;
        pos[i] = w;
    }
}

#define TP_RUN_CHUNK(P)                   \
    do {                                  \
        if (record)                       \
            for (s = 0; s < chunk; s++) { \
                step_all(k, P, 1);        \
                TRACE_ROW();              \
            }                             \
        else                              \
            for (s = 0; s < chunk; s++) { \
                step_all(k, P, 0);        \
                TRACE_ROW();              \
            }                             \
    } while (0)

#define TRACE_ROW()                                                      \
    do {                                                                 \
        const int64_t row_t_ = k->t - k->trace_t0;                       \
        if (k->trace != NULL && row_t_ >= 0 && row_t_ < k->trace_rows) { \
            int32_t r_;                                                  \
            int32_t *row_ = k->trace + row_t_ * (int64_t)k->robots;      \
            for (r_ = 0; r_ < k->robots; r_++)                           \
                row_[r_] = k->pos[r_];                                   \
        }                                                                \
    } while (0)

static int64_t min64(int64_t a, int64_t b)
{
    return a < b ? a : b;
}

int64_t tp_kernel_run(tp_kernel *k, int64_t steps)
{
    while (steps > 0) {
        /* Largest chunk over which "record gaps" and "take a sample" do not
         * change: stop at the window edges and at the next sample time. */
        int64_t chunk = steps, s;
        int record;
        if (k->t < k->window_a)
            chunk = min64(chunk, k->window_a - k->t);
        else if (k->t < k->window_b)
            chunk = min64(chunk, k->window_b - k->t);
        if (k->sample_every > 0)
            chunk = min64(chunk, k->sample_every - k->t % k->sample_every);
        record = k->t >= k->window_a && k->t < k->window_b;

        switch (k->policy) {
        case TP_POLICY_LRV_V:
            TP_RUN_CHUNK(TP_POLICY_LRV_V);
            break;
        case TP_POLICY_LFV_V:
            TP_RUN_CHUNK(TP_POLICY_LFV_V);
            break;
        case TP_POLICY_LRV_E:
            TP_RUN_CHUNK(TP_POLICY_LRV_E);
            break;
        case TP_POLICY_LFV_E:
            TP_RUN_CHUNK(TP_POLICY_LFV_E);
            break;
        case TP_POLICY_RANDOM:
            TP_RUN_CHUNK(TP_POLICY_RANDOM);
            break;
        case TP_POLICY_ROTOR:
            TP_RUN_CHUNK(TP_POLICY_ROTOR);
            break;
        default:
            return k->t; /* unreachable: init checked the policy */
        }
        steps -= chunk;

        if (k->sample_every > 0 && k->t % k->sample_every == 0 && k->series_len < k->series_cap)
            k->series[k->series_len++] = tp_kernel_idleness(k);
    }
    return k->t;
}

int64_t tp_kernel_idleness(const tp_kernel *k)
{
    int64_t oldest = k->t;
    int32_t v;
    for (v = 0; v < k->n; v++)
        if (k->vertices[v].c.last < oldest)
            oldest = k->vertices[v].c.last;
    return k->t - oldest;
}

int64_t tp_kernel_window_close(const tp_kernel *k, int64_t *per_vertex)
{
    const int64_t b = k->t;
    int64_t worst = 0;
    int32_t v;
    for (v = 0; v < k->n; v++) {
        const tp_vertex_state *s = &k->vertices[v];
        int64_t r = b - s->c.last; /* never visited: b - (-1) = b + 1 */
        if (s->max_gap > r)
            r = s->max_gap;
        if (per_vertex != NULL)
            per_vertex[v] = r;
        if (r > worst)
            worst = r;
    }
    return worst;
}
