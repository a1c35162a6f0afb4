/*
 * tripatrol/snapshot.h - a robot's whole behavioural state (tp_node) as
 * portable bytes, so that a log can carry it and the host can rebuild the
 * robot mid-run and replay it (the host's decoder: host/csrc/snapdec.h).
 *
 * The encoding is field by field, big-endian, each integer at its width
 * (1, 2, 4 or 8 bytes; unsigned, as every member of tp_node is), in the
 * order of one table (snapshot.c), never raw struct memory: a Cortex-M3 and
 * an x86-64 host write the same bytes for the same state.
 *
 *   layout    u32  tp_snap_layout(): a hash of the table's widths, counts,
 *                  count rules and limits, in order, and of
 *                  TP_SNAP_VERSION; a decoder refuses another layout
 *   fields         the table's fields in order.  A scalar is one value; an
 *                  array field is one member of every element in use
 *                  (element 0's, element 1's, ...), so arrays of structs
 *                  go member by member.  The counts (nbrs.n, tris.n,
 *                  tris.n_owned) come before the arrays they size.
 *
 * What is encoded, in this order: now, flags, ver, sched (all four timers),
 * id, role, nbr_timeout, rounds, owned_valid; cfg except cfg.events; the
 * neighbour table (n, sides, alive, then id[] and every tp_nbr member of
 * slots [0, n)); the triangle table (n, n_owned, then id[] and every
 * tp_tri member of slots [0, n)); own[] of slots [0, tris.n_owned) (the
 * three edges' stamp and uses, never, rotor, pub); all TP_CACHE_MAX cache
 * entries (every member but pad); pat (every member, its tp_move too); rng.
 *
 * What is not, and why:
 *   stats            counters only: the core never reads them to decide.
 *   cfg.events       a pointer pair, meaningless elsewhere; the decoder
 *                    leaves it NULL for the caller to set.
 *   slots from n on  of nbrs.id/e and tris.id/e, own[] from n_owned on, and
 *                    the id arrays' padding: the decoder leaves what
 *                    tp_node_init puts there (the TP_ROBOT_NONE /
 *                    TP_TRI_NONE padding the id lookups rely on).  The core
 *                    writes every member of a slot before it uses it, and
 *                    no alive bit lies at or above nbrs.n.
 *   own[].pad,       padding, never read.
 *   cache[].pad
 *
 * Change TP_SNAP_VERSION whenever the meaning of the encoding changes in
 * a way the table's widths and counts do not show (say, two fields of the
 * same width swap places).
 *
 * C99, no allocation, no globals but the static const table; never blocks.
 */
#ifndef TRIPATROL_SNAPSHOT_H
#define TRIPATROL_SNAPSHOT_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/config.h"

#ifdef __cplusplus
extern "C" {
#endif

struct tp_node;

#define TP_SNAP_VERSION 1u

/* Bytes of each part, at full tables (keep in step with the table:
 * tests/c/test_snapshot.c sums the table and compares). */
#define TP_SNAP_HEAD_LEN 4u /* the layout hash */
/* node header 20, cfg 23, neighbour counts and alive mask 6, triangle
 * counts 2, pat 46, rng 8 */
#define TP_SNAP_FIXED_LEN (20u + 23u + 6u + 2u + 46u + 8u)
#define TP_SNAP_NBR_LEN 8u    /* per neighbour slot: id, last, bearing, flags, ver, role */
#define TP_SNAP_TRI_LEN 16u   /* per triangle slot: id, v[3], stamp, visits, ver, flags */
#define TP_SNAP_OWNED_LEN 15u /* per owned slot: 3 x (stamp, uses), never, rotor, pub */
#define TP_SNAP_CACHE_LEN 23u /* per cache entry: every member but pad */

/* Worst-case encoded length (every table full). */
#define TP_SNAP_MAX                                                        \
    (TP_SNAP_HEAD_LEN + TP_SNAP_FIXED_LEN + TP_SNAP_NBR_LEN * TP_NBR_MAX + \
     TP_SNAP_TRI_LEN * TP_TRI_MAX + TP_SNAP_OWNED_LEN * TP_OWNED_MAX +     \
     TP_SNAP_CACHE_LEN * TP_CACHE_MAX)

/* Exact encoded length of n's snapshot. */
size_t tp_snap_size(const struct tp_node *n);

/* The whole snapshot into buf: its length, or 0 (nothing written) when cap
 * is smaller. */
size_t tp_snap_encode(const struct tp_node *n, uint8_t *buf, size_t cap);

/* Bytes [off, off + cap) of the snapshot, straight from the live node (a
 * robot with little RAM emits it in parts): the bytes written, fewer at
 * the end, 0 from the end on. */
size_t tp_snap_encode_part(const struct tp_node *n, size_t off, uint8_t *buf, size_t cap);

/* The layout hash, the first 4 bytes of every snapshot. */
uint32_t tp_snap_layout(void);

/* ---- the field table (for the host's decoder and the tests) ---------- */

/* How many elements of an array field are in use. */
enum tp_snap_in_use {
    TP_SNAP_ALL = 0,  /* all `count` */
    TP_SNAP_NBRS = 1, /* nbrs.n */
    TP_SNAP_TRIS = 2, /* tris.n */
    TP_SNAP_OWNED = 3 /* tris.n_owned */
};

typedef struct tp_snap_field {
    uint16_t off;   /* offsetof(tp_node, member), element 0's for an array */
    uint8_t width;  /* bytes: 1, 2, 4 or 8 */
    uint8_t count;  /* elements (1: a scalar) */
    uint8_t stride; /* bytes from one element to the next */
    uint8_t used;   /* tp_snap_in_use */
    uint8_t max;    /* largest value a decoder accepts; 0: any */
    uint8_t spare;
} tp_snap_field;

/* The table, in encoding order; *count gets its length. */
const tp_snap_field *tp_snap_fields(size_t *count);

/* Elements of field f in use in n (at most f->count). */
size_t tp_snap_used(const struct tp_node *n, const tp_snap_field *f);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_SNAPSHOT_H */
