/* snapdec.c - rebuilding a node from its snapshot (snapdec.h). */
#include "snapdec.h"

#include <string.h>

const char *tp_snap_strerror(int rc)
{
    switch (rc) {
    case TP_SNAP_OK:
        return "ok";
    case TP_SNAP_ELEN:
        return "its length does not match its contents";
    case TP_SNAP_ELAYOUT:
        return "it was made by another core layout";
    case TP_SNAP_ERANGE:
        return "a value is out of its range";
    default:
        return 0;
    }
}

/* Field f's element k inside node n. */
static uint8_t *snapdec_at(tp_node *n, const tp_snap_field *f, size_t k)
{
    return (uint8_t *)n + f->off + k * f->stride;
}

static void snapdec_store(uint8_t *p, unsigned width, uint64_t v)
{
    switch (width) {
    case 1:
        *p = (uint8_t)v;
        break;
    case 2: {
        const uint16_t x = (uint16_t)v;
        memcpy(p, &x, 2);
        break;
    }
    case 4: {
        const uint32_t x = (uint32_t)v;
        memcpy(p, &x, 4);
        break;
    }
    default:
        memcpy(p, &v, 8);
        break;
    }
}

static uint32_t snapdec_mask(unsigned n)
{
    return n >= 32 ? 0xFFFFFFFFu : ((uint32_t)1u << n) - 1u;
}

/* What the core keeps consistent and the field limits cannot say. */
static int snapdec_consistent(const tp_node *t)
{
    unsigned i, sides = 0;
    if (t->id != t->cfg.id || t->role != t->cfg.role || t->nbr_timeout != t->cfg.nbr_timeout)
        return 0;
    if (t->nbrs.alive & ~snapdec_mask(t->nbrs.n))
        return 0;
    for (i = 0; i < t->nbrs.n; i++)
        sides += (t->nbrs.e[i].flags & TP_NBR_SIDE) != 0;
    if (sides != t->nbrs.sides)
        return 0;
    if (t->tris.n_owned > t->tris.n || (t->owned_valid & ~snapdec_mask(t->tris.n_owned)))
        return 0;
    return 1;
}

int tp_snap_decode(tp_node *n, const uint8_t *buf, size_t len)
{
    tp_node t; /* the decoded fields, before n is touched */
    tp_node_cfg cfg;
    size_t nf, i, k, pos = TP_SNAP_HEAD_LEN;
    const tp_snap_field *fields = tp_snap_fields(&nf);

    if (n == NULL || buf == NULL || len < TP_SNAP_HEAD_LEN || len > TP_SNAP_MAX)
        return TP_SNAP_ELEN;
    if ((((uint32_t)buf[0] << 24) | ((uint32_t)buf[1] << 16) | ((uint32_t)buf[2] << 8) | buf[3]) !=
        tp_snap_layout())
        return TP_SNAP_ELAYOUT;
    memset(&t, 0, sizeof t);
    for (i = 0; i < nf; i++) {
        const tp_snap_field *f = &fields[i];
        /* the counts precede their arrays, so t holds them already */
        const size_t used = tp_snap_used(&t, f);
        if (len - pos < used * f->width)
            return TP_SNAP_ELEN;
        for (k = 0; k < used; k++) {
            uint64_t v = 0;
            unsigned b;
            for (b = 0; b < f->width; b++)
                v = (v << 8) | buf[pos++];
            if (f->max != 0 && v > f->max)
                return TP_SNAP_ERANGE;
            snapdec_store(snapdec_at(&t, f, k), f->width, v);
        }
    }
    if (pos != len)
        return TP_SNAP_ELEN;
    if (!snapdec_consistent(&t))
        return TP_SNAP_ERANGE;

    cfg = t.cfg;
    cfg.events.ctx = NULL;
    cfg.events.event = NULL;
    if (tp_node_init(n, &cfg) != TP_NODE_OK) /* refuses a bad cfg before touching n */
        return TP_SNAP_ERANGE;
    for (i = 0; i < nf; i++) {
        const tp_snap_field *f = &fields[i];
        const size_t used = tp_snap_used(&t, f);
        for (k = 0; k < used; k++)
            memcpy(snapdec_at(n, f, k), snapdec_at(&t, f, k), f->width);
    }
    return 0;
}
