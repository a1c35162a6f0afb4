/* test_world_threads.c - the emulator's world (host/csrc/world.c) gives
 * the same bytes on any number of threads.
 *
 * A swarm of a few hundred robots on a triangulated grid is built here as
 * tripatrol.sim.world builds one from an environment (links within range,
 * a spatial grid, bearings, deployment), its threads taking one robot at
 * a time (chunk = 1), and run with loss, bursts, unsynchronised
 * rounds, patrollers placed and killed, a mapping robot killed.  After
 * each stretch the whole state (every node, every robot's world record,
 * what each sent, the patrollers, the arrival log, the counters) must
 * equal the one-thread run's byte for byte.  `make ctest-emulator` runs
 * this file under ThreadSanitizer as well (mk/emulator.mk). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "world.h"

#define GW 16
#define GH 10
#define NP ((GW + 1) * (GH + 1))
#define NT (2 * GW * GH)
#define MAXPAT 4
#define NB (NP + MAXPAT)
#define LOGCAP 4096
#define PAIRCAP (MAXPAT * 256)
/* rounds of each stretch after the warm-up (the ThreadSanitizer build,
 * ten times slower, takes fewer) */
#ifndef SW_ROUNDS
#define SW_ROUNDS 30
#endif
#define SW_RANGE 1.4424978336205593 /* sqrt(2) * 1.02: the diagonals are heard */
#define SW_CELL 1.5 /* grid cells at least the range */
#define SW_GRID_W ((GW + 1) * 2 / 3 + 1)
#define SW_GRID_H ((GH + 1) * 2 / 3 + 1)
#define SW_CELLS (SW_GRID_W * SW_GRID_H)

typedef struct swarm {
    tp_world w;
    tp_node nodes[NB];
    tp_wbot bots[NB];
    tp_wsent sent[2 * NB];
    tp_wradio radio[2 * NB];
    uint8_t radio_n[2 * NB];
    tp_rx link_rx[2 * (NP * 8 + TP_WORLD_RX_RADIO * NP)];
    int16_t link_rx_n[NP];
    tp_wpat pats[MAXPAT];
    tp_arrival log[LOGCAP];
    int32_t pair_pat[PAIRCAP], pair_next[PAIRCAP];
    double px[NP], py[NP], head[NP];
    int32_t tri_v[3 * NT], tri_owner[NT];
    double tri_cx[NT], tri_cy[NT];
    int32_t link_off[NP + 1], link_to[NP * 8];
    uint8_t link_bearing[NP * 8];
    int32_t cell_off[SW_CELLS + 1], cell_items[NP];
} swarm;

static uint64_t sw_rng = 1;
static unsigned sw_rand(void)
{
    sw_rng = sw_rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return (unsigned)(sw_rng >> 33);
}

static tp_robot_id sw_id(int i) { return (tp_robot_id)(100 + i); }

/* Points on a unit grid, each square cut along a diagonal chosen by a
 * hash; the range reaches the diagonals.  The grid cells are the points'
 * own squares, of the range's size, in row order. */
static void sw_geometry(swarm *s)
{
    const double range = SW_RANGE;
    int i, j, x, y, nt = 0, nl = 0;
    int owned[NP];
    for (y = 0; y <= GH; y++)
        for (x = 0; x <= GW; x++) {
            i = y * (GW + 1) + x;
            s->px[i] = x;
            s->py[i] = y;
            s->head[i] = (sw_rand() % 6283) / 1000.0;
        }
    memset(owned, 0, sizeof owned);
    for (y = 0; y < GH; y++)
        for (x = 0; x < GW; x++) {
            const int a = y * (GW + 1) + x, b = a + 1, c = a + GW + 1, d = c + 1;
            const int t[2][3] = {{a, b, d}, {a, d, c}}, u[2][3] = {{a, b, c}, {b, d, c}};
            const int(*p)[3] = ((x * 7 + y * 3) & 2) ? t : u;
            int k, m;
            for (k = 0; k < 2; k++) {
                int best = p[k][0];
                for (m = 0; m < 3; m++) {
                    s->tri_v[3 * nt + m] = p[k][m];
                    if (owned[p[k][m]] < owned[best])
                        best = p[k][m];
                }
                owned[best]++;
                s->tri_owner[nt] = best;
                s->tri_cx[nt] = (s->px[p[k][0]] + s->px[p[k][1]] + s->px[p[k][2]]) / 3.0;
                s->tri_cy[nt] = (s->py[p[k][0]] + s->py[p[k][1]] + s->py[p[k][2]]) / 3.0;
                nt++;
            }
        }
    for (i = 0; i < NP; i++) {
        s->link_off[i] = nl;
        for (j = 0; j < NP; j++) {
            const double dx = s->px[i] - s->px[j], dy = s->py[i] - s->py[j];
            if (i != j && dx * dx + dy * dy <= range * range) {
                s->link_to[nl] = j;
                s->link_bearing[nl] = tp_world_bearing(s->px[i], s->py[i], s->head[i], s->px[j],
                                                       s->py[j], 8);
                nl++;
            }
        }
    }
    s->link_off[NP] = nl;
    /* the grid: cells of the range's size, the points counted into them */
    {
        int cell[NP], fill[SW_CELLS + 1];
        memset(fill, 0, sizeof fill);
        for (i = 0; i < NP; i++) {
            const int cx = (int)floor((s->px[i] + 0.5) / SW_CELL);
            const int cy = (int)floor((s->py[i] + 0.5) / SW_CELL);
            cell[i] = cy * SW_GRID_W + cx;
            fill[cell[i] + 1]++;
        }
        for (i = 0; i < SW_CELLS; i++)
            fill[i + 1] += fill[i];
        memcpy(s->cell_off, fill, sizeof fill);
        for (i = 0; i < NP; i++)
            s->cell_items[fill[cell[i]]++] = i;
    }
}

/* kept: the inbox entries kept from round to round (World does so up to
 * a size), else built every round */
static void sw_build(swarm *s, int threads, int async, uint32_t loss, uint32_t burst, int kept)
{
    tp_world *w = &s->w;
    int i, t, k;
    memset(s, 0, sizeof *s);
    sw_rng = 7;
    sw_geometry(s);
    w->n_map = NP;
    w->n_bots = NB;
    w->n_tri = NT;
    w->max_pat = MAXPAT;
    w->nodes = s->nodes;
    w->radio = s->radio;
    w->radio_n = s->radio_n;
    w->link_rx = kept ? s->link_rx : NULL;
    w->link_rx_n = kept ? s->link_rx_n : NULL;
    w->bots = s->bots;
    w->sent = s->sent;
    w->pats = s->pats;
    w->link_off = s->link_off;
    w->link_to = s->link_to;
    w->link_bearing = s->link_bearing;
    w->grid_w = SW_GRID_W;
    w->grid_h = SW_GRID_H;
    w->grid_x0 = -0.5;
    w->grid_y0 = -0.5;
    w->grid_cell = SW_CELL;
    w->cell_off = s->cell_off;
    w->cell_items = s->cell_items;
    w->tri_cx = s->tri_cx;
    w->tri_cy = s->tri_cy;
    w->tri_v = s->tri_v;
    w->tri_owner = s->tri_owner;
    w->pair_pat = s->pair_pat;
    w->pair_next = s->pair_next;
    w->pair_cap = PAIRCAP;
    w->range = SW_RANGE;
    w->sectors = 8;
    w->slots = async ? 8 : 1;
    w->jitter = async ? 1 : 0;
    w->move_slots = 0;
    w->speed = 0.3 / w->slots;
    w->loss_good = loss;
    w->loss_bad = burst ? 0xE0000000u : 0;
    w->p_enter_bad = burst;
    w->p_leave_bad = burst ? 0x60000000u : 0;
    w->seed = 0x1234567ULL;
    w->threads = threads;
    w->chunk = 1;
    w->log = s->log;
    w->log_cap = LOGCAP;
    for (i = 0; i < NB; i++) {
        const int mapping = i < NP;
        tp_wbot *b = &s->bots[i];
        CHECK_EQ(tp_world_init_robot(w, i, mapping ? sw_id(i) : (tp_robot_id)(60000 + i - NP),
                                     mapping ? TP_ROLE_MAPPING : TP_ROLE_PATROLLER,
                                     TP_POLICY_LFV_E, 99 + (uint64_t)i,
                                     async ? (uint16_t)sw_rand() : 0),
                 TP_WORLD_OK);
        b->x = mapping ? s->px[i] : 0.0;
        b->y = mapping ? s->py[i] : 0.0;
        b->heading = mapping ? s->head[i] : 0.0;
        b->alive = (uint8_t)mapping;
        b->next_slot = async ? sw_rand() % 8 : 0;
    }
    for (k = 0; k < MAXPAT; k++) {
        s->pats[k].robot = NP + k;
        s->pats[k].target = -1;
    }
    for (t = 0; t < NT; t++)
        for (k = 0; k < 3; k++) {
            const int a = s->tri_v[3 * t + k], b = s->tri_v[3 * t + (k + 1) % 3];
            tp_world_add_side(w, a, sw_id(b));
            tp_world_add_side(w, b, sw_id(a));
        }
    for (t = 0; t < NT; t++)
        CHECK_EQ(tp_world_add_owned(w, s->tri_owner[t], (uint32_t)t, sw_id(s->tri_v[3 * t]),
                                    sw_id(s->tri_v[3 * t + 1]), sw_id(s->tri_v[3 * t + 2])),
                 TP_NODE_OK);
    CHECK(tp_world_link_rx_size(NP, s->link_off[NP]) <= sizeof s->link_rx / sizeof s->link_rx[0]);
    tp_world_links_rx(w);
}

/* Everything the world holds, as it compares: its arrays and the
 * counters and clock of tp_world. */
static int sw_same(const swarm *a, const swarm *b)
{
    int same = 1;
#define SW_CMP(field) \
    if (memcmp(a->field, b->field, sizeof a->field) != 0) { \
        fprintf(stderr, "differs: %s\n", #field); \
        same = 0; \
    }
    SW_CMP(nodes)
    SW_CMP(bots)
    SW_CMP(sent)
    SW_CMP(radio)
    SW_CMP(radio_n)
    SW_CMP(pats)
    SW_CMP(log)
#undef SW_CMP
    if (memcmp(&a->w.c, &b->w.c, sizeof a->w.c) != 0 || a->w.slot != b->w.slot ||
        a->w.log_len != b->w.log_len || a->w.n_pat != b->w.n_pat) {
        fprintf(stderr, "differs: counters, slot or log\n");
        same = 0;
    }
    return same;
}

/* Stretch `step` of the scenario: warm-up, three patrollers, a mapping
 * robot and a patroller killed, a fourth patroller, then more rounds. */
static void sw_stretch(swarm *s, int step)
{
    switch (step) {
    case 1:
        CHECK_EQ(tp_world_place_patroller(&s->w, 0, 3), TP_WORLD_OK);
        CHECK_EQ(tp_world_place_patroller(&s->w, 1, NT / 2), TP_WORLD_OK);
        CHECK_EQ(tp_world_place_patroller(&s->w, 2, NT - 5), TP_WORLD_OK);
        break;
    case 3:
        CHECK_EQ(tp_world_kill(&s->w, NP / 2 + 3), 1);
        CHECK_EQ(tp_world_kill(&s->w, NP + 1), 1);
        break;
    case 4:
        CHECK_EQ(tp_world_place_patroller(&s->w, 3, 40), TP_WORLD_OK);
        break;
    default:
        break;
    }
    CHECK_EQ(tp_world_run(&s->w, (step == 0 ? 12 : SW_ROUNDS) * (int64_t)s->w.slots), TP_WORLD_OK);
}

#define SW_STRETCHES 6

static void check_threads(int async, uint32_t loss, uint32_t burst, int kept)
{
    static const int threads[] = {2, 3, 5};
    swarm *one = malloc(sizeof *one), *many = malloc(sizeof *many);
    unsigned k;
    int step;
    CHECK(one != NULL && many != NULL);
    if (one == NULL || many == NULL)
        return;
    for (k = 0; k < sizeof threads / sizeof threads[0]; k++) {
        sw_build(one, 1, async, loss, burst, kept);
        sw_build(many, threads[k], async, loss, burst, kept);
        CHECK_EQ(tp_world_threads_used(&one->w), 1);
        CHECK_EQ(tp_world_threads_used(&many->w), threads[k]);
        for (step = 0; step < SW_STRETCHES; step++) {
            sw_stretch(one, step);
            sw_stretch(many, step);
            CHECK(sw_same(one, many));
        }
        CHECK(many->w.c.moves > 0);
        CHECK(many->w.c.heard > 0);
        if (loss)
            CHECK(many->w.c.lost > 0);
    }
    free(one);
    free(many);
}

static void test_synchronous_lossless(void) { check_threads(0, 0, 0, 1); }
static void test_synchronous_lossless_built(void) { check_threads(0, 0, 0, 0); }
static void test_synchronous_loss_and_bursts(void) { check_threads(0, 0x30000000u, 0x08000000u, 1); }
static void test_unsynchronised_with_loss(void) { check_threads(1, 0x20000000u, 0, 1); }

/* The kept and the built inboxes give the same run (and the general path,
 * a loss so small that nothing is lost, too). */
static void test_kept_built_and_general_agree(void)
{
    swarm *a = malloc(sizeof *a), *b = malloc(sizeof *b), *c = malloc(sizeof *c);
    int step;
    CHECK(a != NULL && b != NULL && c != NULL);
    if (a != NULL && b != NULL && c != NULL) {
        sw_build(a, 2, 0, 0, 0, 1);
        sw_build(b, 2, 0, 0, 0, 0);
        sw_build(c, 2, 0, 1, 0, 1); /* 2^-32 */
        for (step = 0; step < SW_STRETCHES; step++) {
            sw_stretch(a, step);
            sw_stretch(b, step);
            sw_stretch(c, step);
            CHECK(sw_same(a, b));
            CHECK(memcmp(a->nodes, c->nodes, sizeof a->nodes) == 0);
            CHECK(memcmp(a->log, c->log, sizeof a->log) == 0);
        }
        CHECK_EQ(c->w.c.lost, 0);
    }
    free(a);
    free(b);
    free(c);
}

static void test_threads_used(void)
{
    swarm *s = malloc(sizeof *s);
    uint8_t ext[NB];
    CHECK(s != NULL);
    if (s == NULL)
        return;
    sw_build(s, 8, 0, 0, 0, 1);
    CHECK_EQ(tp_world_threads_used(&s->w), 8);
    s->w.chunk = NP / 4;
    CHECK_EQ(tp_world_threads_used(&s->w), 2);
    s->w.chunk = NP;
    CHECK_EQ(tp_world_threads_used(&s->w), 1);
    s->w.chunk = 1;
    s->w.threads = 0;
    CHECK_EQ(tp_world_threads_used(&s->w), 1);
    s->w.threads = 1000;
    CHECK_EQ(tp_world_threads_used(&s->w), 64);
    memset(ext, 0, sizeof ext);
    s->w.external = ext; /* robots stepped outside: the calling thread only */
    CHECK_EQ(tp_world_threads_used(&s->w), 1);
    s->w.external = NULL;
    /* a sender as fast as twice a receiver would overwrite what it has not heard */
    s->w.slots = 3;
    s->w.jitter = 1;
    CHECK_EQ(tp_world_run(&s->w, 10), TP_WORLD_EINVAL);
    free(s);
}

int main(void)
{
    RUN(test_synchronous_lossless);
    RUN(test_synchronous_lossless_built);
    RUN(test_kept_built_and_general_agree);
    RUN(test_synchronous_loss_and_bursts);
    RUN(test_unsynchronised_with_loss);
    RUN(test_threads_used);
    return check_report("test_world_threads");
}
