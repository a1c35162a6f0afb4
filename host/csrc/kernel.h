/*
 * kernel.h - the graph-level patrol kernel (host only).
 *
 * Runs the patrol semantics (docs/SEMANTICS.md) directly on a graph in CSR form,
 * for fast sweeps.  Decisions come from firmware/core/src/policy.c, the same code
 * the robots run.  The caller owns every array; the kernel never allocates.
 *
 * Widths: times, counts and gap sums are 64-bit, so a run is limited to
 * 2^62 steps (about 4.6e18); vertex and edge ids are 32-bit signed.
 */
#ifndef TRIPATROL_KERNEL_H
#define TRIPATROL_KERNEL_H

#include <stdint.h>

#include "tripatrol/policy.h"

/* One CSR entry: neighbour `to` through undirected edge number `edge`.
 * Each vertex's entries are sorted by `to`. */
typedef struct tp_arc {
    int32_t to;
    int32_t edge;
} tp_arc;

/* Per-vertex state, kept together so that one cache line serves a visit. */
typedef struct tp_vertex_state {
    tp_counter c;    /* last visit time (-1 never), visit count */
    int64_t max_gap; /* largest gap whose later visit lies in the window; 0 none */
    uint32_t rotor;  /* rotor-router pointer into the sorted neighbours */
    uint32_t unused;
} tp_vertex_state;

typedef struct tp_kernel {
    tp_policy policy;
    int32_t n, m, robots;
    const int32_t *offsets; /* n + 1 entries into arcs */
    const tp_arc *arcs;
    tp_vertex_state *vertices; /* n */
    tp_counter *edges;         /* m */
    int32_t *pos;              /* robots */
    tp_rng rng;
    int64_t t;                  /* steps taken so far */
    int64_t window_a, window_b; /* gaps are recorded for later visits in (a, b] */
    uint64_t gap_count, gap_sum;
    /* optional: worst current idleness every `sample_every` steps */
    int64_t sample_every;
    int64_t *series;
    int64_t series_cap, series_len;
    /* optional: positions after each step t, for trace_t0 <= t <
     * trace_t0 + trace_rows, row t - trace_t0 at trace */
    int32_t *trace;
    int64_t trace_t0, trace_rows;
} tp_kernel;

enum {
    TP_KERNEL_OK = 0,
    TP_KERNEL_EBADPOLICY = -1,
    TP_KERNEL_EBADSTART = -2,
    TP_KERNEL_EBADARG = -3
};
/* A tp_kernel_init code in words ("ok" for 0; NULL for one it does not know). */
const char *tp_kernel_strerror(int rc);

/* Reset all state and place the robots (the start counts as a visit at
 * t = 0).  The window defaults to (0, +inf). */
int tp_kernel_init(tp_kernel *k, int policy, int32_t n, int32_t m, const int32_t *offsets,
                   const tp_arc *arcs, tp_vertex_state *vertices, tp_counter *edges, int32_t robots,
                   int32_t *pos, const int32_t *starts, uint64_t seed);

void tp_kernel_set_window(tp_kernel *k, int64_t a, int64_t b);
void tp_kernel_set_series(tp_kernel *k, int64_t every, int64_t *buf, int64_t cap);
void tp_kernel_set_trace(tp_kernel *k, int32_t *buf, int64_t t0, int64_t rows);

/* Take `steps` more steps.  Returns the time reached. */
int64_t tp_kernel_run(tp_kernel *k, int64_t steps);

/* Worst current idleness at time t: max over v of t - last_visit(v). */
int64_t tp_kernel_idleness(const tp_kernel *k);

/* Close the window at the current time b = t: fills per_vertex[v] with the
 * maximum refresh time of v over (a, b] (may be NULL) and returns the
 * maximum over all vertices. */
int64_t tp_kernel_window_close(const tp_kernel *k, int64_t *per_vertex);

#endif /* TRIPATROL_KERNEL_H */
