/* cd_world.c - one side of the differential test (corediff.h): a tpworld
 * swarm (tests/c/tpworld.h) stepped by one build of the core, with hostile
 * input added to what the robots hear, and the fuzz target's two robots.
 *
 * Compiled twice: with -DCD_SIDE=cd_side_new against this tree's core, and
 * with -DCD_SIDE=cd_side_base against the base commit's headers, with every
 * core function renamed base_tp_* (mk/corediff.mk).  Both copies draw the
 * same random numbers, so both worlds stay the same world for as long as
 * both cores do the same thing with what they hear.
 */
#include "corediff.h"

#include <stdlib.h>
#include <string.h>

#include "tpworld.h"
#include "tripatrol/bytes.h"

#ifndef CD_SIDE
#error "CD_SIDE names the side: cd_side_new or cd_side_base"
#endif
#define CD_STR2(x) #x
#define CD_STR(x) CD_STR2(x)

struct cd_world {
    tw_world w;
    cd_scenario sc;
    uint64_t rng; /* the hostile input's own stream (the world has its own) */
};

static uint64_t cd_next(struct cd_world *cw)
{
    cw->rng ^= cw->rng << 13;
    cw->rng ^= cw->rng >> 7;
    cw->rng ^= cw->rng << 17;
    return cw->rng;
}

static double cd_unit(struct cd_world *cw)
{
    return (double)(cd_next(cw) >> 11) / 9007199254740992.0;
}

static int cd_below(struct cd_world *cw, int n)
{
    return n > 0 ? (int)(cd_next(cw) % (uint64_t)n) : 0;
}

static struct cd_world *cd_make(const cd_scenario *sc)
{
    struct cd_world *cw = (struct cd_world *)calloc(1, sizeof *cw);
    tw_world *w;
    int k;
    if (cw == NULL)
        return NULL;
    w = &cw->w;
    cw->sc = *sc;
    cw->rng = 0xD1B54A32D192ED03ULL ^ sc->seed;
    tw_grid(w, sc->gw, sc->gh, sc->salt);
    w->move_rounds = 3;
    w->first_round = sc->first_round;
    w->clock_spread = sc->clock_spread;
    w->loss = sc->loss;
    w->skip = sc->skip;
    w->twice = sc->twice;
    w->rng = 0x9E3779B97F4A7C15ULL ^ sc->seed;
    tw_setup(w, sc->policy, sc->seed);
    for (k = 0; k < sc->patrollers && k < TW_MAXPAT; k++)
        tw_add_patroller(w, (k * 37) % w->nt, (tp_robot_id)(40000 + k), sc->first_round);
    return cw;
}

/* A corner of triangle t, or a robot beside one, is robot r. */
static int cd_near(const tw_world *w, int t, int r)
{
    int j;
    if (r >= w->np)
        return 1;
    for (j = 0; j < 3; j++)
        if (w->tri[t][j] == r || w->side[r][w->tri[t][j]])
            return 1;
    return 0;
}

static uint16_t cd_age(struct cd_world *cw)
{
    switch (cd_below(cw, 10)) {
    case 0:
    case 1:
        return TP_AGE_NEVER;
    case 2:
        return (uint16_t)cd_next(cw);
    case 3:
        return (uint16_t)(TP_AGE_CAP + cd_below(cw, 2));
    case 4:
        return (uint16_t)cd_below(cw, 4);
    default:
        return (uint16_t)cd_below(cw, 40);
    }
}

/* One record of a forged OWNER message at p, of a triangle near robot r
 * owned (usually) by its real owner, then perhaps spoilt; returns the
 * sender it was written for. */
static tp_robot_id cd_forge_record(struct cd_world *cw, int r, uint8_t *p, int prefer_owner)
{
    tw_world *w = &cw->w;
    int t = cd_below(cw, w->nt), tries, o, j, nc = 0, c[3];
    tp_robot_id a, b, s;
    tp_tri_id id;
    for (tries = 0; tries < 8 && !cd_near(w, t, r); tries++)
        t = cd_below(cw, w->nt);
    o = w->owner[t];
    if (prefer_owner >= 0)
        o = prefer_owner; /* a second record: the first one's owner */
    else if (cd_below(cw, 10) < 3)
        o = w->tri[t][cd_below(cw, 3)];
    for (j = 0; j < 3; j++)
        if (w->tri[t][j] != o)
            c[nc++] = w->tri[t][j];
    a = tw_point_id(c[0]); /* (o not a corner of t: two of its three) */
    b = tw_point_id(c[1]);
    if (a > b) {
        const tp_robot_id z = a;
        a = b;
        b = z;
    }
    id = (tp_tri_id)t;
    if (prefer_owner < 0 && r < w->np && cd_below(cw, 6) == 0) {
        /* a triangle of r and two of its sides that the grid does not have,
         * under a new id: kept (r is a corner), so tables fill up */
        int sides[TW_MAXP], ns = 0;
        for (j = 0; j < w->np; j++)
            if (w->side[r][j])
                sides[ns++] = j;
        if (ns >= 2) {
            const int s1 = cd_below(cw, ns), s2 = (s1 + 1 + cd_below(cw, ns - 1)) % ns;
            o = sides[s1];
            a = w->id[r] < tw_point_id(sides[s2]) ? w->id[r] : tw_point_id(sides[s2]);
            b = w->id[r] < tw_point_id(sides[s2]) ? tw_point_id(sides[s2]) : w->id[r];
            id = (tp_tri_id)(w->nt + cd_below(cw, 200));
        }
    } else if (r >= w->np && cd_below(cw, 3) == 0) {
        id = (tp_tri_id)(w->nt + cd_below(cw, 200)); /* a patroller keeps whatever it hears */
    }
    switch (cd_below(cw, 20)) {
    case 0:
        id = (tp_tri_id)cd_below(cw, w->nt + 3);
        break;
    case 1:
        id = cd_below(cw, 2) ? TP_TRI_NONE : TP_TRI_ID_MAX;
        break;
    case 2:
        a = tw_point_id(cd_below(cw, w->np));
        break;
    case 3:
        b = a;
        break;
    case 4: {
        const tp_robot_id z = a;
        a = b;
        b = z;
        break;
    }
    case 5:
        a = cd_below(cw, 2) ? TP_ROBOT_NONE : w->id[r];
        break;
    default:
        break;
    }
    s = tw_point_id(o);
    tp_put24(p, id);
    tp_put16(p + 3, a);
    tp_put16(p + 5, b);
    tp_put16(p + 7, cd_age(cw));
    tp_put16(p + 9, cd_below(cw, 4) ? (uint16_t)cd_below(cw, 50) : (uint16_t)cd_next(cw));
    return s;
}

/* Something robot r hears that nobody sent: mostly OWNER messages of
 * triangles near it (right, conflicting, impossible, malformed), else
 * other radio types or garbage. */
static void cd_forge(struct cd_world *cw, int r)
{
    tw_world *w = &cw->w;
    tw_msg *m;
    int kind = cd_below(cw, 10), n, i;
    if (w->nq[r] >= TW_QUEUE)
        return;
    m = &w->q[r][w->nq[r]++];
    m->chan = TP_CHAN_RADIO;
    m->bearing = (tp_bearing)cd_next(cw);
    if (kind == 0) { /* garbage, on either channel */
        m->chan = (uint8_t)cd_below(cw, 2);
        m->len = (uint8_t)cd_below(cw, TP_RADIO_PAYLOAD_MAX + 1);
        for (i = 0; i < m->len; i++)
            m->data[i] = (uint8_t)cd_next(cw);
        if (m->len && cd_below(cw, 2))
            m->data[0] = (uint8_t)cd_below(cw, 7);
        return;
    }
    if (kind == 1) { /* another radio type, its length right, fields from ids */
        static const uint8_t lens[] = {TP_WIRE_REQUEST_LEN, TP_WIRE_REPLY_LEN, TP_WIRE_REFUSAL_LEN};
        const int k = cd_below(cw, 3);
        m->len = lens[k];
        m->data[0] = (uint8_t)(TP_MSG_REQUEST + k);
        for (i = 1; i < m->len; i++)
            m->data[i] = (uint8_t)cd_next(cw);
        for (i = 1; i + 2 <= m->len; i += 2)
            if (cd_below(cw, 2))
                tp_put16(m->data + i, w->id[cd_below(cw, w->nr)]);
        return;
    }
    if (kind == 2) { /* a beacon: a robot of the world, or nobody's */
        m->chan = cd_below(cw, 8) ? TP_CHAN_IR : TP_CHAN_RADIO;
        m->len = TP_WIRE_BEACON_LEN;
        m->data[0] = TP_MSG_BEACON;
        m->data[1] = cd_below(cw, 4) ? 0 : (uint8_t)cd_next(cw);
        tp_put16(m->data + 2, cd_below(cw, 4) ? w->id[cd_below(cw, w->nr)] : (uint16_t)cd_next(cw));
        m->data[4] = (uint8_t)cd_below(cw, 4);
        return;
    }
    /* OWNER */
    n = cd_below(cw, 30) ? 1 + cd_below(cw, TP_WIRE_OWNER_RECS_MAX) : cd_below(cw, 4);
    {
        const int nrec = n > TP_WIRE_OWNER_RECS_MAX ? TP_WIRE_OWNER_RECS_MAX : n;
        tp_robot_id sender = TP_ROBOT_NONE;
        uint8_t ver;
        for (i = 0; i < nrec; i++) {
            const tp_robot_id s = cd_forge_record(cw, r, m->data + TP_WIRE_OWNER_HDR_LEN +
                                                      TP_WIRE_OWNER_REC_LEN * i,
                                                  i == 0 ? -1 : (int)((sender - 300) / 7));
            if (i == 0)
                sender = s;
        }
        if (nrec == 0)
            sender = tw_point_id(cd_below(cw, w->np));
        switch (cd_below(cw, 16)) {
        case 0:
            sender = w->id[r]; /* our own id */
            break;
        case 1:
            sender = tw_point_id(cd_below(cw, w->np)); /* perhaps not heard */
            break;
        case 2:
            sender = TP_ROBOT_NONE;
            break;
        default:
            break;
        }
        /* the sender's own version, mostly (so that its records are kept) */
        ver = (uint8_t)cd_below(cw, 4);
        if (sender >= 300 && (sender - 300) % 7 == 0 && (sender - 300) / 7 < w->np &&
            cd_below(cw, 4))
            ver = w->node[(sender - 300) / 7].ver;
        m->data[0] = TP_MSG_OWNER;
        m->data[1] = (uint8_t)n;
        tp_put16(m->data + 2, sender);
        m->data[4] = ver;
        m->len = (uint8_t)TP_WIRE_OWNER_LEN(nrec);
        if (cd_below(cw, 25) == 0)
            m->len = (uint8_t)(m->len + (cd_below(cw, 2) ? 1 : -1));
    }
}

/* Spoil one message already queued for a robot. */
static void cd_corrupt(struct cd_world *cw, tw_msg *m)
{
    switch (cd_below(cw, 5)) {
    case 0:
        if (m->len)
            m->data[cd_below(cw, m->len)] ^= (uint8_t)(1u << cd_below(cw, 8));
        break;
    case 1: /* bytes beyond the old length are a former message's */
        m->len = (uint8_t)cd_below(cw, TP_RADIO_PAYLOAD_MAX + 1);
        break;
    case 2:
        m->chan ^= 1u;
        break;
    case 3:
        if (m->len >= 2)
            tp_put16(m->data + cd_below(cw, m->len - 1), cw->w.id[cd_below(cw, cw->w.nr)]);
        break;
    default:
        if (m->len)
            m->data[cd_below(cw, m->len)] = (uint8_t)cd_next(cw);
        break;
    }
}

static void cd_tick(struct cd_world *cw)
{
    tw_world *w = &cw->w;
    int r, i;
    if (cw->sc.kill_tick > 0 && w->tick == cw->sc.kill_tick)
        tw_kill(w, w->np / 2);
    tw_tick(w);
    /* what the robots hear at their next step */
    for (r = 0; r < w->nr; r++) {
        if (cw->sc.corrupt > 0)
            for (i = 0; i < w->nq[r]; i++)
                if (cd_unit(cw) < cw->sc.corrupt)
                    cd_corrupt(cw, &w->q[r][i]);
        if (w->alive[r]) {
            double f;
            for (f = cw->sc.forge; f > 0; f -= 1.0)
                if (cd_unit(cw) < f)
                    cd_forge(cw, r);
        }
    }
}

static int cd_robots(const struct cd_world *cw) { return cw->w.nr; }

static size_t cd_dump_robot(const tp_node *n, const tp_outbox *o, uint8_t *buf, size_t cap)
{
    size_t at = 0;
    int i;
#define CD_PUT(p, len)                                                   \
    do {                                                                 \
        if (at + (size_t)(len) <= cap)                                   \
            memcpy(buf + at, (p), (size_t)(len));                        \
        at += (size_t)(len);                                             \
    } while (0)
    CD_PUT(n, sizeof *n);
    CD_PUT(&o->ir_len, 1);
    CD_PUT(o->ir, o->ir_len);
    CD_PUT(&o->n_radio, 1);
    for (i = 0; i < o->n_radio; i++) {
        CD_PUT(&o->radio_len[i], 1);
        CD_PUT(o->radio[i], o->radio_len[i]);
    }
    CD_PUT(&o->has_move, 1);
    if (o->has_move)
        CD_PUT(&o->move, sizeof o->move);
#undef CD_PUT
    return at;
}

static size_t cd_dump(const struct cd_world *cw, int r, uint8_t *buf, size_t cap)
{
    return cd_dump_robot(&cw->w.node[r], &cw->w.out[r], buf, cap);
}

static void cd_destroy(struct cd_world *cw) { free(cw); }

static size_t cd_node_size(void) { return tp_node_size(); }

/* ---- the fuzz target's robots (the set-up of tests/fuzz/fuzz_node.c) ------ */

static tp_node cd_fz_node[2];
static tp_outbox cd_fz_out[2];
static int cd_fz_rounds;

static void cd_fz_reset(int policy)
{
    tp_node_cfg c;
    tp_node_cfg_default(&c, 1, TP_ROLE_MAPPING);
    c.policy = (uint8_t)policy;
    tp_node_init(&cd_fz_node[0], &c);
    tp_node_add_neighbour(&cd_fz_node[0], 5);
    tp_node_add_neighbour(&cd_fz_node[0], 6);
    tp_node_add_owned_triangle(&cd_fz_node[0], 10, 1, 2, 3);
    tp_node_add_owned_triangle(&cd_fz_node[0], 11, 4, 3, 1);
    tp_node_cfg_default(&c, 900, TP_ROLE_PATROLLER);
    tp_node_init(&cd_fz_node[1], &c);
    memset(cd_fz_out, 0, sizeof cd_fz_out);
    cd_fz_rounds = 0;
}

#define CD_FZ_BATCH 64

/* One round: each robot hears what the other sent last round, the mapping
 * robot its corners' beacons, and both the fuzzer's messages. */
static void cd_fz_round(const void *msgs, int n, int moved)
{
    const cd_fuzz_msg *fm = (const cd_fuzz_msg *)msgs;
    tp_rx rx[2][CD_FZ_BATCH];
    uint8_t own[2][CD_FZ_BATCH][TP_RADIO_PAYLOAD_MAX];
    int nrx[2] = {0, 0}, k, i;
    tp_outbox prev[2];
    memcpy(prev, cd_fz_out, sizeof prev);
    for (i = 2; i <= 4; i++) { /* the mapping robot's corners */
        uint8_t *p = own[0][nrx[0]];
        p[0] = TP_MSG_BEACON;
        p[1] = 0;
        tp_put16(p + 2, (uint16_t)i);
        p[4] = 0;
        rx[0][nrx[0]].data = p;
        rx[0][nrx[0]].len = TP_WIRE_BEACON_LEN;
        rx[0][nrx[0]].chan = TP_CHAN_IR;
        rx[0][nrx[0]].bearing = (tp_bearing)(i * 60);
        nrx[0]++;
    }
    for (k = 0; k < 2; k++) { /* the other robot's last round */
        const tp_outbox *o = &prev[1 - k];
        if (o->ir_len) {
            rx[k][nrx[k]].data = o->ir;
            rx[k][nrx[k]].len = o->ir_len;
            rx[k][nrx[k]].chan = TP_CHAN_IR;
            rx[k][nrx[k]].bearing = 64;
            nrx[k]++;
        }
        for (i = 0; i < o->n_radio; i++) {
            rx[k][nrx[k]].data = o->radio[i];
            rx[k][nrx[k]].len = o->radio_len[i];
            rx[k][nrx[k]].chan = TP_CHAN_RADIO;
            rx[k][nrx[k]].bearing = 0;
            nrx[k]++;
        }
    }
    for (i = 0; i < n; i++) {
        const int to = fm[i].to & 1;
        if (nrx[to] >= CD_FZ_BATCH)
            continue;
        rx[to][nrx[to]].data = fm[i].data;
        rx[to][nrx[to]].len = fm[i].len;
        rx[to][nrx[to]].chan = fm[i].chan;
        rx[to][nrx[to]].bearing = fm[i].bearing;
        nrx[to]++;
    }
    for (k = 0; k < 2; k++) {
        tp_inbox in;
        in.rx = rx[k];
        in.n = (uint16_t)nrx[k];
        in.moved = (uint8_t)(k == 1 && moved);
        tp_node_step(&cd_fz_node[k], &in, &cd_fz_out[k]);
    }
    cd_fz_rounds++;
}

static size_t cd_fz_dump(int k, uint8_t *buf, size_t cap)
{
    return cd_dump_robot(&cd_fz_node[k & 1], &cd_fz_out[k & 1], buf, cap);
}

const cd_side CD_SIDE = {
    CD_STR(CD_SIDE), cd_make,  cd_tick,     cd_robots,   cd_dump,
    cd_destroy,      cd_node_size, cd_fz_reset, cd_fz_round, cd_fz_dump,
};
