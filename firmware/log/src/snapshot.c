/* snapshot.c - a node's state as portable bytes (see tripatrol/snapshot.h). */
#include "tripatrol/snapshot.h"

#include <string.h>

#include "tripatrol/node.h"

/* The counts are single bytes, the masks 32 bits, and the table keeps
 * counts and strides in bytes. */
#if TP_NBR_MAX > 32 || TP_NBR_ID_SLOTS > 255
#error "snapshot: nbrs.n is 8-bit and nbrs.alive 32-bit"
#endif
#if TP_TRI_MAX > 255 || TP_TRI_ID_SLOTS > 255 || TP_OWNED_MAX > 32
#error "snapshot: tris.n and tris.n_owned are 8-bit, owned_valid 32-bit"
#endif
#if TP_CACHE_MAX > 255
#error "snapshot: a field's count is 8-bit"
#endif
#if TP_TRI_MAX + TP_CACHE_MAX > 256
#error "snapshot: the sweep position's limit is 8-bit"
#endif
typedef char snap_node_offsets_fit[(sizeof(tp_node) <= 0xFFFFu) ? 1 : -1];
typedef char snap_strides_fit[(sizeof(tp_nbr) <= 255 && sizeof(tp_tri) <= 255 &&
                               sizeof(tp_owned) <= 255 && sizeof(tp_cache) <= 255)
                                  ? 1
                                  : -1];

#define SNAP_W(m) ((uint8_t)sizeof(((tp_node *)0)->m))
/* a scalar member, and the largest value accepted (0: any) */
#define SNAP_ONE(m, max)                                                           \
    {                                                                              \
        (uint16_t) offsetof(tp_node, m), SNAP_W(m), 1u, 0u, TP_SNAP_ALL, (max), 0u \
    }
/* member m of element 0 of an array of `count` elements of type `elem` */
#define SNAP_ARR(m, elem, count, used, max)                                                  \
    {                                                                                        \
        (uint16_t) offsetof(tp_node, m), SNAP_W(m), (uint8_t)(count), (uint8_t)sizeof(elem), \
            (used), (max), 0u                                                                \
    }

static const tp_snap_field snap_table[] = {
    /* header */
    SNAP_ONE(now, 0),
    SNAP_ONE(flags, 0),
    SNAP_ONE(ver, 0),
    SNAP_ONE(sched.announce_in, 0),
    SNAP_ONE(sched.sweep, TP_TRI_MAX + TP_CACHE_MAX - 1), /* indexes tris, then cache */
    SNAP_ONE(sched.sweep_in, 0),
    SNAP_ONE(sched.pub_pending, 0),
    SNAP_ONE(id, 0),
    SNAP_ONE(role, TP_ROLE_PATROLLER),
    SNAP_ONE(nbr_timeout, 0),
    SNAP_ONE(rounds, 0),
    SNAP_ONE(owned_valid, 0),
    /* cfg (not cfg.events) */
    SNAP_ONE(cfg.id, 0),
    SNAP_ONE(cfg.role, TP_ROLE_PATROLLER),
    SNAP_ONE(cfg.policy, TP_POLICY_COUNT - 1),
    SNAP_ONE(cfg.nbr_timeout, 0),
    SNAP_ONE(cfg.announce_period, 0),
    SNAP_ONE(cfg.publish_repeat, 0),
    SNAP_ONE(cfg.reply_timeout, 0),
    SNAP_ONE(cfg.max_retries, 0),
    SNAP_ONE(cfg.cache_ttl, 0),
    SNAP_ONE(cfg.cache_hold, 0),
    SNAP_ONE(cfg.backoff, 0),
    SNAP_ONE(cfg.locate_wait, 0),
    SNAP_ONE(cfg.first_round, 0),
    SNAP_ONE(cfg.seed, 0),
    /* neighbour table: counts, then the slots in use */
    SNAP_ONE(nbrs.n, TP_NBR_MAX),
    SNAP_ONE(nbrs.sides, TP_NBR_MAX),
    SNAP_ONE(nbrs.alive, 0),
    SNAP_ARR(nbrs.id[0], tp_robot_id, TP_NBR_MAX, TP_SNAP_NBRS, 0),
    SNAP_ARR(nbrs.e[0].last, tp_nbr, TP_NBR_MAX, TP_SNAP_NBRS, 0),
    SNAP_ARR(nbrs.e[0].bearing, tp_nbr, TP_NBR_MAX, TP_SNAP_NBRS, 0),
    SNAP_ARR(nbrs.e[0].flags, tp_nbr, TP_NBR_MAX, TP_SNAP_NBRS, 0),
    SNAP_ARR(nbrs.e[0].ver, tp_nbr, TP_NBR_MAX, TP_SNAP_NBRS, 0),
    SNAP_ARR(nbrs.e[0].role, tp_nbr, TP_NBR_MAX, TP_SNAP_NBRS, 0),
    /* triangle table */
    SNAP_ONE(tris.n, TP_TRI_MAX),
    SNAP_ONE(tris.n_owned, TP_OWNED_MAX),
    SNAP_ARR(tris.id[0], tp_tri_id, TP_TRI_MAX, TP_SNAP_TRIS, 0),
    SNAP_ARR(tris.e[0].v[0], tp_tri, TP_TRI_MAX, TP_SNAP_TRIS, 0),
    SNAP_ARR(tris.e[0].v[1], tp_tri, TP_TRI_MAX, TP_SNAP_TRIS, 0),
    SNAP_ARR(tris.e[0].v[2], tp_tri, TP_TRI_MAX, TP_SNAP_TRIS, 0),
    SNAP_ARR(tris.e[0].stamp, tp_tri, TP_TRI_MAX, TP_SNAP_TRIS, 0),
    SNAP_ARR(tris.e[0].visits, tp_tri, TP_TRI_MAX, TP_SNAP_TRIS, 0),
    SNAP_ARR(tris.e[0].ver, tp_tri, TP_TRI_MAX, TP_SNAP_TRIS, 0),
    SNAP_ARR(tris.e[0].flags, tp_tri, TP_TRI_MAX, TP_SNAP_TRIS, 0),
    /* owner state of the owned slots */
    SNAP_ARR(own[0].edge[0].stamp, tp_owned, TP_OWNED_MAX, TP_SNAP_OWNED, 0),
    SNAP_ARR(own[0].edge[0].uses, tp_owned, TP_OWNED_MAX, TP_SNAP_OWNED, 0),
    SNAP_ARR(own[0].edge[1].stamp, tp_owned, TP_OWNED_MAX, TP_SNAP_OWNED, 0),
    SNAP_ARR(own[0].edge[1].uses, tp_owned, TP_OWNED_MAX, TP_SNAP_OWNED, 0),
    SNAP_ARR(own[0].edge[2].stamp, tp_owned, TP_OWNED_MAX, TP_SNAP_OWNED, 0),
    SNAP_ARR(own[0].edge[2].uses, tp_owned, TP_OWNED_MAX, TP_SNAP_OWNED, 0),
    SNAP_ARR(own[0].never, tp_owned, TP_OWNED_MAX, TP_SNAP_OWNED, 0),
    SNAP_ARR(own[0].rotor, tp_owned, TP_OWNED_MAX, TP_SNAP_OWNED, 0),
    SNAP_ARR(own[0].pub, tp_owned, TP_OWNED_MAX, TP_SNAP_OWNED, 0),
    /* reply cache: every entry (the sweep visits them all) */
    SNAP_ARR(cache[0].tri, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].next, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].patroller, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].next_owner, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].side_a, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].side_b, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].apex, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].stamp, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].seq, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].status, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    SNAP_ARR(cache[0].used, tp_cache, TP_CACHE_MAX, TP_SNAP_ALL, 0),
    /* patroller */
    SNAP_ONE(pat.cur, 0),
    SNAP_ONE(pat.from, 0),
    SNAP_ONE(pat.expect, 0),
    SNAP_ONE(pat.cur_owner, 0),
    SNAP_ONE(pat.expect_owner, 0),
    SNAP_ARR(pat.expect_v[0], tp_robot_id, 3, TP_SNAP_ALL, 0),
    SNAP_ONE(pat.move.from, 0),
    SNAP_ONE(pat.move.to, 0),
    SNAP_ONE(pat.move.side_a, 0),
    SNAP_ONE(pat.move.side_b, 0),
    SNAP_ONE(pat.move.apex, 0),
    SNAP_ONE(pat.move.owner, 0),
    SNAP_ONE(pat.state, TP_PAT_BACKOFF),
    SNAP_ONE(pat.seq, 0),
    SNAP_ONE(pat.arrived, 0),
    SNAP_ONE(pat.since, 0),
    SNAP_ONE(pat.wait, 0),
    SNAP_ONE(pat.tries, 0),
    SNAP_ONE(pat.has_expect, 0),
    SNAP_ONE(pat.last_status, 0),
    /* the random policy's generator */
    SNAP_ONE(rng.state, 0),
};

#define SNAP_NFIELDS (sizeof snap_table / sizeof snap_table[0])

const tp_snap_field *tp_snap_fields(size_t *count)
{
    if (count != NULL)
        *count = SNAP_NFIELDS;
    return snap_table;
}

size_t tp_snap_used(const tp_node *n, const tp_snap_field *f)
{
    size_t k;
    switch (f->used) {
    case TP_SNAP_NBRS:
        k = n->nbrs.n;
        break;
    case TP_SNAP_TRIS:
        k = n->tris.n;
        break;
    case TP_SNAP_OWNED:
        k = n->tris.n_owned;
        break;
    default:
        return f->count;
    }
    return k < f->count ? k : f->count; /* a corrupt count reads no further */
}

uint32_t tp_snap_layout(void)
{
    /* FNV-1a over the version and, per field, what shapes the bytes (not
     * the offsets: they differ between compilers) */
    uint32_t h = 2166136261u;
    size_t i;
    uint8_t b[5];
    b[0] = (uint8_t)TP_SNAP_VERSION;
    b[1] = (uint8_t)SNAP_NFIELDS;
    for (i = 0; i < 2; i++)
        h = (h ^ b[i]) * 16777619u;
    for (i = 0; i < SNAP_NFIELDS; i++) {
        const tp_snap_field *f = &snap_table[i];
        size_t j;
        b[0] = f->width;
        b[1] = f->count;
        b[2] = f->used;
        b[3] = f->max;
        b[4] = 0xA5u; /* field separator */
        for (j = 0; j < sizeof b; j++)
            h = (h ^ b[j]) * 16777619u;
    }
    return h;
}

/* Value of element i of field f, widened. */
static uint64_t snap_read(const tp_node *n, const tp_snap_field *f, size_t i)
{
    const uint8_t *p = (const uint8_t *)n + f->off + i * f->stride;
    switch (f->width) {
    case 1:
        return *p;
    case 2: {
        uint16_t v;
        memcpy(&v, p, 2);
        return v;
    }
    case 4: {
        uint32_t v;
        memcpy(&v, p, 4);
        return v;
    }
    default: {
        uint64_t v;
        memcpy(&v, p, 8);
        return v;
    }
    }
}

/* Writes the bytes of the snapshot that fall in [off, off + cap) and
 * returns the position reached (the whole length when it walked to the
 * end).  Fields wholly before `off` are skipped without reading them. */
static size_t snap_walk(const tp_node *n, size_t off, uint8_t *buf, size_t cap)
{
    const size_t end = (buf != NULL && cap <= (size_t)-1 - off) ? off + cap : (size_t)-1;
    size_t pos, i, k;
    if (buf != NULL && off < TP_SNAP_HEAD_LEN) {
        const uint32_t layout = tp_snap_layout();
        for (pos = off; pos < TP_SNAP_HEAD_LEN && pos < end; pos++)
            buf[pos - off] = (uint8_t)(layout >> (8 * (TP_SNAP_HEAD_LEN - 1 - pos)));
    }
    pos = TP_SNAP_HEAD_LEN;
    for (i = 0; i < SNAP_NFIELDS; i++) {
        const tp_snap_field *f = &snap_table[i];
        const size_t used = tp_snap_used(n, f);
        if (buf == NULL || pos + used * f->width <= off) {
            pos += used * f->width;
            continue;
        }
        for (k = 0; k < used; k++) {
            const uint64_t v = snap_read(n, f, k);
            int s;
            for (s = (f->width - 1) * 8; s >= 0; s -= 8, pos++)
                if (pos >= off && pos < end)
                    buf[pos - off] = (uint8_t)(v >> s);
            if (pos >= end)
                return end; /* bytes past it were counted, not written */
        }
    }
    return pos;
}

size_t tp_snap_size(const tp_node *n)
{
    return snap_walk(n, 0, NULL, 0);
}

size_t tp_snap_encode_part(const tp_node *n, size_t off, uint8_t *buf, size_t cap)
{
    size_t reached;
    if (cap == 0)
        return 0;
    reached = snap_walk(n, off, buf, cap);
    return reached > off ? reached - off : 0;
}

size_t tp_snap_encode(const tp_node *n, uint8_t *buf, size_t cap)
{
    if (cap < tp_snap_size(n))
        return 0;
    return tp_snap_encode_part(n, 0, buf, cap);
}

#undef SNAP_W
#undef SNAP_ONE
#undef SNAP_ARR
#undef SNAP_NFIELDS
