/* test_snapshot.c - a node's snapshot (tripatrol/snapshot.h, snapdec.h):
 * a world rebuilt from its robots' snapshots mid-run behaves byte for
 * byte as the original, parts, the byte layout, the worst-case size, and
 * the decoder's refusals. */
#include <stdio.h>

#include "check.h"
#include "snapdec.h"
#include "tpmsg.h"
#include "tpworld.h"

static int outbox_same(const tp_outbox *x, const tp_outbox *y)
{
    int i;
    if (x->ir_len != y->ir_len || memcmp(x->ir, y->ir, x->ir_len) != 0 ||
        x->n_radio != y->n_radio || x->has_move != y->has_move)
        return 0;
    for (i = 0; i < x->n_radio; i++)
        if (x->radio_len[i] != y->radio_len[i] ||
            memcmp(x->radio[i], y->radio[i], x->radio_len[i]) != 0)
            return 0;
    if (x->has_move &&
        (x->move.from != y->move.from || x->move.to != y->move.to ||
         x->move.side_a != y->move.side_a || x->move.side_b != y->move.side_b ||
         x->move.apex != y->move.apex || x->move.owner != y->move.owner))
        return 0;
    return 1;
}

/* Snapshot of n re-encoded equals buf[0..len)? */
static int encodes_to(const tp_node *n, const uint8_t *buf, size_t len)
{
    uint8_t again[TP_SNAP_MAX];
    const size_t l2 = tp_snap_encode(n, again, sizeof again);
    return l2 == len && memcmp(again, buf, len) == 0;
}

typedef struct twin_case {
    int gw, gh;
    unsigned salt;
    int policy, npat;
    double loss, skip, twice;
    tp_time first_round;
    int clock_spread;
    long before, after; /* ticks before the snapshot, and after it */
    int kill;           /* kill a mapping robot this many ticks after the snapshot (0: none) */
    int every;          /* round-trip the copy's robots again every this many ticks (0: once) */
} twin_case;

/* sizes seen at the snapshots: [0] mapping robots, [1] patrollers */
static size_t size_max[2], size_sum[2], size_n[2];

/* Every robot of b rebuilt from its snapshot, into a node full of garbage. */
static void rebuild(tw_world *b)
{
    uint8_t buf[TP_SNAP_MAX];
    tp_node copy;
    int r;
    for (r = 0; r < b->nr; r++) {
        const size_t len = tp_snap_encode(&b->node[r], buf, sizeof buf);
        memset(&copy, 0x5A, sizeof copy);
        CHECK_EQ(tp_snap_decode(&copy, buf, len), 0);
        copy.stats = b->node[r].stats; /* not in the snapshot; kept for the checks below */
        b->node[r] = copy;
    }
}

/* Run a world `before` ticks, rebuild a copy of it whose every robot is
 * decoded from its snapshot (into a node full of garbage), then step both
 * `after` ticks (rebuilding the copy's robots again every `every` ticks):
 * every outbox of every tick must be the same. */
static void run_twin(const twin_case *c)
{
    tw_world *a = (tw_world *)calloc(1, sizeof *a), *b = (tw_world *)malloc(sizeof *b);
    uint8_t buf[TP_SNAP_MAX];
    long t;
    int r, k, diverged = 0;
    tw_grid(a, c->gw, c->gh, c->salt);
    a->move_rounds = 3;
    a->loss = c->loss;
    a->skip = c->skip;
    a->twice = c->twice;
    a->first_round = c->first_round;
    a->clock_spread = c->clock_spread;
    a->rng = 777 + c->salt;
    tw_setup(a, c->policy, 5 + c->salt);
    for (k = 0; k < c->npat; k++)
        tw_add_patroller(a, (k * 5) % a->nt, (tp_robot_id)(40000 + k),
                         (tp_time)(c->first_round + 11 * k));
    for (t = 0; t < c->before; t++)
        tw_tick(a);

    memcpy(b, a, sizeof *a);
    for (r = 0; r < a->nr; r++) {
        const size_t len = tp_snap_encode(&a->node[r], buf, sizeof buf);
        CHECK(len > 0);
        CHECK_EQ(len, tp_snap_size(&a->node[r]));
        CHECK(len <= TP_SNAP_MAX);
        memset(&b->node[r], 0x5A, sizeof b->node[r]);
        CHECK_EQ(tp_snap_decode(&b->node[r], buf, len), 0);
        CHECK(b->node[r].cfg.events.event == NULL && b->node[r].cfg.events.ctx == NULL);
        CHECK(encodes_to(&b->node[r], buf, len));
        /* deployment stays closed in a rebuilt robot that had started */
        CHECK_EQ(tp_node_add_neighbour(&b->node[r], 9999),
                 r < a->np ? TP_NODE_ESTARTED : TP_NODE_EROLE);
        k = r >= a->np;
        size_max[k] = len > size_max[k] ? len : size_max[k];
        size_sum[k] += len;
        size_n[k]++;
    }

    for (t = 0; t < c->after && !diverged; t++) {
        if (c->kill > 0 && t == c->kill) {
            tw_kill(a, a->np / 2);
            tw_kill(b, b->np / 2);
        }
        if (c->every > 0 && t % c->every == 0)
            rebuild(b);
        tw_tick(a);
        tw_tick(b);
        for (r = 0; r < a->nr; r++)
            if (!outbox_same(&a->out[r], &b->out[r])) {
                fprintf(stderr, "  grid %dx%d policy %d: robot %d differs %ld ticks after the snapshot\n",
                        c->gw, c->gh, c->policy, r, t + 1);
                diverged = 1;
                break;
            }
    }
    CHECK(!diverged);
    for (r = 0; r < a->nr; r++) {
        const size_t len = tp_snap_encode(&a->node[r], buf, sizeof buf);
        CHECK(encodes_to(&b->node[r], buf, len));
    }
    /* the run did something: moves were made after the snapshot */
    CHECK(a->node[a->np].stats.pat_moves > 0);
    CHECK(b->node[b->np].stats.pat_moves > 0);
    free(a);
    free(b);
}

static void test_round_trip_replays_the_same_future(void)
{
    static const twin_case cases[] = {
        /* gw gh salt policy         npat loss skip twice first  spread before after kill every */
        {3, 2, 1, TP_POLICY_LFV_E, 1, 0.0, 0.0, 0.0, 0, 0, 40, 600, 0, 0},
        {4, 3, 7, TP_POLICY_LRV_V, 2, 0.0, 0.0, 0.0, 0, 0, 150, 2000, 0, 0}, /* a full sweep */
        {4, 3, 3, TP_POLICY_RANDOM, 2, 0.05, 0.03, 0.03, 0, 0, 211, 800, 300, 0},
        {3, 3, 5, TP_POLICY_ROTOR, 3, 0.1, 0.05, 0.05, (tp_time)(65536 - 300), 200, 120, 900, 100, 0},
        {4, 2, 9, TP_POLICY_LFV_V, 2, 0.02, 0.0, 0.0, 0, 30000, 333, 700, 50, 0},
        {2, 2, 4, TP_POLICY_LRV_E, 1, 0.0, 0.0, 0.0, 0, 0, 1, 400, 0, 0}, /* right after the start */
        /* rebuilt every tick: whatever a snapshot lost would be lost every round */
        {3, 2, 2, TP_POLICY_LRV_E, 2, 0.0, 0.0, 0.0, 0, 0, 60, 1500, 0, 1},
        {3, 3, 6, TP_POLICY_LFV_E, 3, 0.25, 0.05, 0.05, 0, 500, 80, 1500, 400, 1},
        {4, 3, 8, TP_POLICY_ROTOR, 4, 0.4, 0.0, 0.0, (tp_time)(65536 - 700), 0, 30, 1200, 0, 1},
        {3, 2, 3, TP_POLICY_RANDOM, 2, 0.1, 0.1, 0.1, 0, 0, 10, 1000, 200, 1},
    };
    unsigned i;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++)
        run_twin(&cases[i]);
    printf("  snapshot bytes: mapping robots %u on average, %u at most; patrollers %u, %u; "
           "TP_SNAP_MAX %u\n",
           (unsigned)(size_sum[0] / size_n[0]), (unsigned)size_max[0],
           (unsigned)(size_sum[1] / size_n[1]), (unsigned)size_max[1], (unsigned)TP_SNAP_MAX);
}

/* A small live world after some rounds: a mapping robot with owned
 * triangles (small_owner) and its patroller (node np). */
static tw_world *small_world(void)
{
    tw_world *w = (tw_world *)calloc(1, sizeof *w);
    long t;
    tw_grid(w, 3, 2, 1);
    w->move_rounds = 3;
    tw_setup(w, TP_POLICY_LFV_E, 1);
    tw_add_patroller(w, 2, 40000, 0);
    for (t = 0; t < 90; t++)
        tw_tick(w);
    return w;
}

static const tp_node *small_owner(const tw_world *w)
{
    int r = 0;
    while (r < w->np - 1 && w->node[r].tris.n_owned < 2)
        r++;
    return &w->node[r];
}

static void test_parts_make_the_whole(void)
{
    static const size_t sizes[] = {1, 7, 64};
    tw_world *w = small_world();
    int which;
    for (which = 0; which < 2; which++) {
        const tp_node *n = which ? &w->node[w->np] : small_owner(w);
        uint8_t full[TP_SNAP_MAX], cat[TP_SNAP_MAX], part[80];
        const size_t len = tp_snap_encode(n, full, sizeof full);
        unsigned s;
        size_t off;
        CHECK(len > 0);
        for (s = 0; s < 3; s++) {
            const size_t p = sizes[s];
            size_t got = 0;
            /* every offset, each part checked against the whole */
            for (off = 0; off <= len + 2; off++) {
                const size_t want = off >= len ? 0 : (len - off < p ? len - off : p);
                size_t m;
                memset(part, 0xEE, sizeof part);
                m = tp_snap_encode_part(n, off, part, p);
                CHECK_EQ(m, want);
                if (m == want && want > 0)
                    CHECK(memcmp(part, full + off, want) == 0);
                CHECK(part[want] == 0xEE); /* nothing past what it returned */
            }
            /* consecutive parts concatenated */
            for (off = 0; off < len; off += p)
                got += tp_snap_encode_part(n, off, cat + off, p);
            CHECK_EQ(got, len);
            CHECK(memcmp(cat, full, len) == 0);
        }
        CHECK_EQ(tp_snap_encode_part(n, 0, part, 0), 0);
        CHECK_EQ(tp_snap_encode_part(n, (size_t)-1, part, sizeof part), 0);
        CHECK_EQ(tp_snap_encode(n, full, len - 1), 0);
        CHECK_EQ(tp_snap_encode(n, full, len), len);
    }
    free(w);
}

/* Byte position of the field at offsetof(tp_node, ...) == off, in n's
 * snapshot (element 0), or -1. */
static long field_pos(const tp_node *n, size_t off)
{
    size_t nf, i;
    const tp_snap_field *f = tp_snap_fields(&nf);
    long pos = TP_SNAP_HEAD_LEN;
    for (i = 0; i < nf; i++) {
        if (f[i].off == off)
            return pos;
        pos += (long)(tp_snap_used(n, &f[i]) * f[i].width);
    }
    return -1;
}

/* Big-endian at fixed places, whatever the host's byte order. */
static void test_byte_layout(void)
{
    tp_node n;
    tp_node_cfg c;
    uint8_t buf[TP_SNAP_MAX];
    size_t len;
    long p;
    const uint32_t layout = tp_snap_layout();
    tp_node_cfg_default(&c, 0x1234, TP_ROLE_MAPPING);
    c.seed = 0x0102030405060708ULL;
    c.first_round = 0xABCD;
    tp_node_init(&n, &c);
    n.rounds = 0xDEADBEEFu;
    tp_node_add_owned_triangle(&n, 0x00C0FFEEu, 0x1234, 0x2222, 0x1111);
    len = tp_snap_encode(&n, buf, sizeof buf);
    CHECK(len > 0);
    CHECK(buf[0] == (uint8_t)(layout >> 24) && buf[1] == (uint8_t)(layout >> 16) &&
          buf[2] == (uint8_t)(layout >> 8) && buf[3] == (uint8_t)layout);
    CHECK(buf[4] == 0xAB && buf[5] == 0xCD); /* now, the first field */
    p = field_pos(&n, offsetof(tp_node, rounds));
    CHECK(p > 0 && buf[p] == 0xDE && buf[p + 1] == 0xAD && buf[p + 2] == 0xBE && buf[p + 3] == 0xEF);
    p = field_pos(&n, offsetof(tp_node, cfg.seed));
    CHECK(p > 0 && buf[p] == 1 && buf[p + 7] == 8);
    p = field_pos(&n, offsetof(tp_node, tris.id[0]));
    CHECK(p > 0 && buf[p] == 0 && buf[p + 1] == 0xC0 && buf[p + 2] == 0xFF && buf[p + 3] == 0xEE);
    p = field_pos(&n, offsetof(tp_node, tris.e[0].v[1]));
    CHECK(p > 0 && buf[p] == 0x11 && buf[p + 1] == 0x11); /* sorted corners */
    CHECK(layout != 0 && layout == tp_snap_layout());
    /* the same state, nothing else: stats and events do not show */
    n.stats.decisions = 99;
    n.cfg.events.ctx = &n;
    CHECK(encodes_to(&n, buf, len));
}

/* The table: sane widths, inside the node, clear of what is left out,
 * counts before the arrays they size, and TP_SNAP_MAX its full size. */
static void test_table_and_max(void)
{
    size_t nf, i, total = TP_SNAP_HEAD_LEN;
    const tp_snap_field *f = tp_snap_fields(&nf);
    const size_t st0 = offsetof(tp_node, stats), st1 = st0 + sizeof(tp_stats);
    const size_t ev0 = offsetof(tp_node, cfg.events), ev1 = ev0 + sizeof(tp_event_sink);
    long seen_nbrs = -1, seen_tris = -1, seen_owned = -1;
    CHECK(nf > 0);
    for (i = 0; i < nf; i++) {
        const size_t end = f[i].off + (size_t)(f[i].count - 1) * f[i].stride + f[i].width;
        CHECK(f[i].width == 1 || f[i].width == 2 || f[i].width == 4 || f[i].width == 8);
        CHECK(f[i].count >= 1 && (f[i].count == 1 || f[i].stride >= f[i].width));
        CHECK(end <= sizeof(tp_node));
        CHECK(end <= st0 || f[i].off >= st1);
        CHECK(end <= ev0 || f[i].off >= ev1);
        total += (size_t)f[i].width * f[i].count;
        if (f[i].off == offsetof(tp_node, nbrs.n))
            seen_nbrs = (long)i;
        if (f[i].off == offsetof(tp_node, tris.n))
            seen_tris = (long)i;
        if (f[i].off == offsetof(tp_node, tris.n_owned))
            seen_owned = (long)i;
        if (f[i].used == TP_SNAP_NBRS)
            CHECK(seen_nbrs >= 0 && f[i].count == TP_NBR_MAX);
        if (f[i].used == TP_SNAP_TRIS)
            CHECK(seen_tris >= 0 && f[i].count == TP_TRI_MAX);
        if (f[i].used == TP_SNAP_OWNED)
            CHECK(seen_owned >= 0 && f[i].count == TP_OWNED_MAX);
    }
    CHECK_EQ(total, TP_SNAP_MAX);
}

/* Tables filled to capacity through the deployment calls and heard
 * announcements: the snapshot is exactly TP_SNAP_MAX, and round-trips. */
static void test_full_tables_reach_the_max(void)
{
#if TP_NBR_MAX == 12 && TP_TRI_MAX == 24 && TP_OWNED_MAX == 8
    static const tp_robot_id member_other[8][2] = {
        {30, 10}, {30, 12}, {30, 14}, {30, 16}, {30, 18}, {30, 31}, {31, 32}, {30, 32}};
    tp_node n, m;
    tp_node_cfg c;
    tm_inbox in;
    tp_outbox out;
    uint8_t buf[TP_SNAP_MAX];
    size_t len;
    int i;
    tp_node_cfg_default(&c, 1, TP_ROLE_MAPPING);
    tp_node_init(&n, &c);
    for (i = 0; i < 8; i++) /* a fan: 9 corners */
        CHECK_EQ(tp_node_add_owned_triangle(&n, (tp_tri_id)(100 + i), 1, (tp_robot_id)(10 + i),
                                            (tp_robot_id)(11 + i)), TP_NODE_OK);
    for (i = 30; i < 33; i++)
        CHECK_EQ(tp_node_add_neighbour(&n, (tp_robot_id)i), TP_NODE_OK);
    CHECK_EQ(n.nbrs.n, TP_NBR_MAX);
    tm_clear(&in);
    for (i = 0; i < 9; i++)
        tm_beacon(&in, (tp_robot_id)(10 + i), TP_ROLE_MAPPING, 0, (tp_bearing)(20 * i));
    for (i = 30; i < 33; i++)
        tm_beacon(&in, (tp_robot_id)i, TP_ROLE_MAPPING, 0, (tp_bearing)(7 * i));
    for (i = 0; i < 8; i++) { /* across each owned side, and triangles we are a corner of */
        tm_owner(&in, (tp_robot_id)(10 + i), 0, (tp_tri_id)(200 + i), (tp_robot_id)(11 + i),
                 (tp_robot_id)(50 + i), 3, 2);
        tm_owner(&in, member_other[i][0], 0, (tp_tri_id)(300 + i), 1, member_other[i][1],
                 TP_AGE_NEVER, 0);
    }
    tp_node_step(&n, &in.in, &out);
    CHECK_EQ(n.tris.n, TP_TRI_MAX);
    CHECK_EQ(n.tris.n_owned, TP_OWNED_MAX);
    len = tp_snap_encode(&n, buf, sizeof buf);
    CHECK_EQ(len, TP_SNAP_MAX);
    CHECK_EQ(tp_snap_size(&n), TP_SNAP_MAX);
    memset(&m, 0x5A, sizeof m);
    CHECK_EQ(tp_snap_decode(&m, buf, len), 0);
    CHECK(encodes_to(&m, buf, len));
    for (i = 0; i < 20; i++) { /* and the copy goes on as the original */
        tp_outbox o1, o2;
        tm_clear(&in);
        tm_beacon(&in, (tp_robot_id)(10 + i % 9), TP_ROLE_MAPPING, 0, 3);
        tm_request(&in, 40000, 1, (uint8_t)i, (tp_tri_id)(100 + i % 8), i == 0, TP_TRI_NONE, 0);
        tp_node_step(&n, &in.in, &o1);
        tp_node_step(&m, &in.in, &o2);
        CHECK(outbox_same(&o1, &o2));
    }
    CHECK(n.stats.decisions > 0);
#else
    printf("  skipped: full tables for non-default capacities\n");
#endif
}

/* A node as tp_node_init leaves it (no deployment) and one right after
 * deployment round-trip too; the padding of unused slots is tp_node_init's. */
static void test_fresh_nodes_and_padding(void)
{
    tp_node n, m;
    tp_node_cfg c;
    uint8_t buf[TP_SNAP_MAX];
    size_t len;
    int i;
    tp_node_cfg_default(&c, 77, TP_ROLE_PATROLLER);
    c.seed = 12345;
    tp_node_init(&n, &c);
    len = tp_snap_encode(&n, buf, sizeof buf);
    memset(&m, 0x5A, sizeof m);
    CHECK_EQ(tp_snap_decode(&m, buf, len), 0);
    CHECK(encodes_to(&m, buf, len));
    CHECK_EQ(m.nbrs.n, 0);
    for (i = 0; i < TP_NBR_ID_SLOTS; i++)
        CHECK_EQ(m.nbrs.id[i], TP_ROBOT_NONE);
    for (i = 0; i < TP_TRI_ID_SLOTS; i++)
        CHECK_EQ(m.tris.id[i], TP_TRI_NONE);
    CHECK_EQ(m.stats.decisions, 0);
    CHECK_EQ(m.rng.state, n.rng.state);

    tp_node_cfg_default(&c, 5, TP_ROLE_MAPPING);
    tp_node_init(&n, &c);
    tp_node_add_owned_triangle(&n, 9, 5, 6, 7);
    len = tp_snap_encode(&n, buf, sizeof buf);
    memset(&m, 0x5A, sizeof m);
    CHECK_EQ(tp_snap_decode(&m, buf, len), 0);
    CHECK_EQ(m.nbrs.n, 2);
    for (i = 2; i < TP_NBR_ID_SLOTS; i++)
        CHECK_EQ(m.nbrs.id[i], TP_ROBOT_NONE);
    for (i = 1; i < TP_TRI_ID_SLOTS; i++)
        CHECK_EQ(m.tris.id[i], TP_TRI_NONE);
    CHECK_EQ(tp_node_tri_find(&m, 9), 0);
    CHECK_EQ(m.own[0].never, 7);
    /* deployment can go on in the copy, as in the original */
    CHECK_EQ(tp_node_add_owned_triangle(&m, 10, 5, 7, 8), TP_NODE_OK);
    CHECK_EQ(tp_node_add_owned_triangle(&n, 10, 5, 7, 8), TP_NODE_OK);
    len = tp_snap_encode(&n, buf, sizeof buf);
    CHECK(encodes_to(&m, buf, len));
}

/* Decoding refuses whatever is not a snapshot of this layout, and leaves
 * the node alone when it does. */
static void test_decode_refuses(void)
{
    tw_world *w = small_world();
    const tp_node *n = small_owner(w);
    tp_node m, garbage;
    uint8_t buf[TP_SNAP_MAX + 1], bad[TP_SNAP_MAX + 1];
    const size_t len = tp_snap_encode(n, buf, sizeof buf);
    size_t cut;
    long p;
    memset(&garbage, 0x5A, sizeof garbage);
    m = garbage;
#define REFUSED(code, b, l)                                                        \
    do {                                                                           \
        CHECK_EQ(tp_snap_decode(&m, (b), (l)), (code));                            \
        CHECK(memcmp(&m, &garbage, sizeof m) == 0);                                \
    } while (0)
    CHECK(len > 0 && n->tris.n_owned > 0 && n->nbrs.n > 0);
    for (cut = 0; cut < len; cut++) {
        const int rc = tp_snap_decode(&m, buf, cut);
        CHECK(rc == TP_SNAP_ELEN);
        CHECK(memcmp(&m, &garbage, sizeof m) == 0);
    }
    buf[len] = 0;
    REFUSED(TP_SNAP_ELEN, buf, len + 1);
    REFUSED(TP_SNAP_ELEN, NULL, len);

    memcpy(bad, buf, len);
    bad[3] ^= 1u;
    REFUSED(TP_SNAP_ELAYOUT, bad, len);

    /* counts above their tables' capacity */
    p = field_pos(n, offsetof(tp_node, nbrs.n));
    memcpy(bad, buf, len);
    bad[p] = TP_NBR_MAX + 1;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    p = field_pos(n, offsetof(tp_node, tris.n));
    memcpy(bad, buf, len);
    bad[p] = TP_TRI_MAX + 1;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    memcpy(bad, buf, len);
    bad[p + 1] = TP_OWNED_MAX + 1; /* n_owned */
    REFUSED(TP_SNAP_ERANGE, bad, len);
    /* a count within capacity but not matching the bytes that follow */
    memcpy(bad, buf, len);
    bad[p] = (uint8_t)(n->tris.n + 1);
    REFUSED(TP_SNAP_ELEN, bad, len);
    /* values out of range */
    p = field_pos(n, offsetof(tp_node, role));
    memcpy(bad, buf, len);
    bad[p] = 2;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    p = field_pos(n, offsetof(tp_node, cfg.policy));
    memcpy(bad, buf, len);
    bad[p] = TP_POLICY_COUNT;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    p = field_pos(n, offsetof(tp_node, sched.sweep));
    memcpy(bad, buf, len);
    bad[p] = TP_TRI_MAX + TP_CACHE_MAX;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    p = field_pos(n, offsetof(tp_node, pat.state));
    memcpy(bad, buf, len);
    bad[p] = TP_PAT_BACKOFF + 1;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    /* a cfg tp_node_init refuses */
    p = field_pos(n, offsetof(tp_node, cfg.cache_ttl));
    memcpy(bad, buf, len);
    bad[p] = 0;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    /* fields that disagree: a copy of cfg, an alive bit past n, the sides */
    p = field_pos(n, offsetof(tp_node, cfg.nbr_timeout));
    memcpy(bad, buf, len);
    bad[p]++;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    p = field_pos(n, offsetof(tp_node, nbrs.alive));
    memcpy(bad, buf, len);
    bad[p] |= 0x80u;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    p = field_pos(n, offsetof(tp_node, nbrs.sides));
    memcpy(bad, buf, len);
    bad[p]--;
    REFUSED(TP_SNAP_ERANGE, bad, len);
    p = field_pos(n, offsetof(tp_node, owned_valid));
    memcpy(bad, buf, len);
    bad[p] |= 0x80u;
    REFUSED(TP_SNAP_ERANGE, bad, len);
#undef REFUSED
    /* and the untouched snapshot still decodes */
    CHECK_EQ(tp_snap_decode(&m, buf, len), 0);
    free(w);
}

int main(void)
{
    RUN(test_table_and_max);
    RUN(test_byte_layout);
    RUN(test_fresh_nodes_and_padding);
    RUN(test_parts_make_the_whole);
    RUN(test_decode_refuses);
    RUN(test_full_tables_reach_the_max);
    RUN(test_round_trip_replays_the_same_future);
    return check_report("test_snapshot");
}
