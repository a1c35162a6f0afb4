/* test_world.c - robots wired together in a small world (tpworld.h):
 * equivalence with the graph kernel, unsynchronised clocks, the 16-bit
 * wraps, loss, async rounds and dying robots. */
#include <stdio.h>

#include "check.h"
#include "tpworld.h"

static tw_world *new_world(int gw, int gh, unsigned salt)
{
    tw_world *w = (tw_world *)calloc(1, sizeof *w);
    tw_grid(w, gw, gh, salt);
    w->move_rounds = 3;
    return w;
}

/* Run until patroller 0 has made `steps` moves; returns the first step at
 * which its trajectory differs from the kernel's, or -1. */
static long run_and_compare(tw_world *w, int policy, int start, long steps)
{
    int32_t *kern = (int32_t *)malloc(sizeof(int32_t) * (size_t)(steps + 1));
    long i, diff = -1, limit = 40 + steps * (w->move_rounds + 6);
    tw_add_patroller(w, start, 40000, w->first_round);
    while (w->ntraj < steps + 1 && w->tick < limit)
        tw_tick(w);
    CHECK_EQ(w->ntraj, steps + 1);
    tw_kernel_trace(w, policy, start, steps, kern);
    for (i = 0; i <= steps && i < w->ntraj; i++)
        if (w->traj[i] != kern[i]) {
            diff = i;
            break;
        }
    if (diff >= 0)
        fprintf(stderr, "policy %s start %d: step %ld: firmware %d, kernel %d\n",
                tp_policy_name(policy), start, diff, w->traj[diff], kern[diff]);
    free(kern);
    return diff;
}

static const int exact_policies[] = {TP_POLICY_LRV_V, TP_POLICY_LFV_V, TP_POLICY_LRV_E,
                                     TP_POLICY_LFV_E, TP_POLICY_ROTOR};

/* Lossless, synchronous, one patroller, fixed move time: the same
 * triangles in the same order as the kernel on the dual graph. */
static void test_equivalence_with_kernel(void)
{
    static const struct { int gw, gh; unsigned salt; int start; } cases[] = {
        {1, 1, 0, 0}, {2, 1, 1, 3}, {3, 2, 7, 0}, {4, 3, 11, 5}, {5, 4, 3, 17}, {6, 5, 9, 30},
    };
    unsigned c, p;
    for (c = 0; c < sizeof cases / sizeof cases[0]; c++)
        for (p = 0; p < sizeof exact_policies / sizeof exact_policies[0]; p++) {
            tw_world *w = new_world(cases[c].gw, cases[c].gh, cases[c].salt);
            tw_setup(w, exact_policies[p], 1);
            CHECK_EQ(run_and_compare(w, exact_policies[p], cases[c].start, 300), -1);
            CHECK_EQ(w->node[w->pat[0].robot].stats.pat_retries, 0);
            free(w);
        }
}

/* Every robot's round counter starts elsewhere (no global clock), and the
 * move time differs: still the kernel's trajectory. */
static void test_equivalence_unsynchronised_clocks(void)
{
    unsigned p;
    int mr;
    for (mr = 1; mr <= 5; mr += 2)
        for (p = 0; p < sizeof exact_policies / sizeof exact_policies[0]; p++) {
            tw_world *w = new_world(4, 4, 5);
            w->clock_spread = 60000;
            w->move_rounds = mr;
            w->rng = 12345 + p;
            tw_setup(w, exact_policies[p], 1);
            CHECK_EQ(run_and_compare(w, exact_policies[p], 6, 400), -1);
            free(w);
        }
}

/* The 16-bit round counters wrap during the run (they start 200 rounds
 * before the wrap; each robot's at a different place). */
static void test_equivalence_across_time_wrap(void)
{
    unsigned p;
    for (p = 0; p < sizeof exact_policies / sizeof exact_policies[0]; p++) {
        tw_world *w = new_world(4, 3, 2);
        w->first_round = (tp_time)(65536 - 200);
        w->clock_spread = 150;
        tw_setup(w, exact_policies[p], 1);
        CHECK_EQ(run_and_compare(w, exact_policies[p], 2, 800), -1);
        CHECK(w->tick > 800); /* crossed the wrap */
        free(w);
    }
}

/* The 16-bit counts wrap: every owner's visit and use counts start at
 * 65536 - 100 (the kernel's at 0); only differences matter, so the
 * trajectory stays the kernel's while the counts cross 2^16. */
static void test_equivalence_across_count_wrap(void)
{
    static const int pols[] = {TP_POLICY_LFV_V, TP_POLICY_LFV_E};
    unsigned p;
    for (p = 0; p < 2; p++) {
        tw_world *w = new_world(3, 2, 4);
        int r, i, s;
        tw_setup(w, pols[p], 1);
        for (r = 0; r < w->np; r++)
            for (i = 0; i < w->node[r].tris.n_owned; i++) {
                w->node[r].tris.e[i].visits = (tp_count)(65536 - 100);
                for (s = 0; s < 3; s++)
                    w->node[r].own[i].edge[s].uses = (tp_count)(65536 - 100);
            }
        CHECK_EQ(run_and_compare(w, pols[p], 1, 4000), -1);
        /* the counts did wrap */
        for (r = 0; r < w->np; r++)
            for (i = 0; i < w->node[r].tris.n_owned; i++)
                CHECK(w->node[r].tris.e[i].visits < 65536 - 100);
        free(w);
    }
}

/* A long honest run (no poking): the round counters wrap many times and
 * the edge counts pass 2^16, with lfv-e choosing between 2 candidates in
 * the middle triangles; each edge copy equals the true number of crossings
 * modulo 2^16. */
static void test_long_run_wraps_counts(void)
{
    tw_world *w = new_world(2, 1, 0); /* 4 triangles in a row, 6 robots */
    long steps = 210000, i;
    long cross[TW_MAXT][3];
    int k, s, t, over = 0;
    w->move_rounds = 1;
    tw_setup(w, TP_POLICY_LFV_E, 1);
    CHECK_EQ(run_and_compare(w, TP_POLICY_LFV_E, 0, steps), -1);
    CHECK(w->tick > 8 * 65536);
    memset(cross, 0, sizeof cross);
    /* true crossings of each side; the last arrival is not reported yet,
     * so its destination copy does not count it */
    for (i = 1; i <= steps; i++)
        for (s = 0; s < 3; s++) {
            if (w->adj[w->traj[i - 1]][s] == w->traj[i])
                cross[w->traj[i - 1]][s]++;
            if (i < steps && w->adj[w->traj[i]][s] == w->traj[i - 1])
                cross[w->traj[i]][s]++;
        }
    for (t = 0; t < w->nt; t++) {
        const tp_node *o = &w->node[w->owner[t]];
        k = tp_tri_find(&o->tris, (tp_tri_id)t);
        for (s = 0; s < 3; s++) {
            /* world side s is opposite world corner s; find the node's side */
            const tp_robot_id corner = tw_point_id(w->tri[t][s]);
            int ks;
            for (ks = 0; ks < 3; ks++)
                if (o->tris.e[k].v[ks] == corner)
                    CHECK_EQ(o->own[k].edge[ks].uses, cross[t][s] % 65536);
            over += cross[t][s] > 65536;
        }
    }
    CHECK_EQ(over, 6); /* the 3 dual edges, 2 copies each, all past 2^16 */
    free(w);
}

/* The random policy is reproducible from its seeds. */
static void test_random_reproducible(void)
{
    tw_world *a = new_world(4, 3, 1), *b = new_world(4, 3, 1);
    long i;
    tw_setup(a, TP_POLICY_RANDOM, 77);
    tw_setup(b, TP_POLICY_RANDOM, 77);
    tw_add_patroller(a, 0, 40000, 0);
    tw_add_patroller(b, 0, 40000, 0);
    while (a->ntraj < 200)
        tw_tick(a);
    while (b->ntraj < 200)
        tw_tick(b);
    for (i = 0; i < 200; i++)
        CHECK_EQ(a->traj[i], b->traj[i]);
    free(a);
    free(b);
}

/* Visits recorded by the owners = arrivals (moves + the start, less one
 * not yet reported): no double counting, no lost arrival, whatever the
 * loss.  Lossless, each crossing also updates both edge copies once. */
static void check_counts(tw_world *w, int lossless)
{
    const tp_node *pn = &w->node[w->pat[0].robot];
    long moves = (long)pn->stats.pat_moves, visits = tw_total_visits(w);
    /* the last arrival may be unreported (moving, or asking) or recorded
     * with its reply still on the way */
    long pending = pn->pat.arrived || pn->pat.state == TP_PAT_MOVING;
    CHECK(visits <= moves + 1);           /* never counted twice */
    CHECK(visits >= moves + 1 - pending); /* never lost */
    if (lossless) { /* each crossing once per copy (+1: a reply on its way) */
        const long uses = tw_total_edge_uses(w);
        CHECK(uses >= 2 * moves - pending);
        CHECK(uses <= 2 * moves + 1);
    }
}

static void test_counts_lossless(void)
{
    tw_world *w = new_world(4, 3, 3);
    tw_setup(w, TP_POLICY_LRV_E, 1);
    tw_add_patroller(w, 4, 40000, 0);
    while (w->tick < 3000)
        tw_tick(w);
    check_counts(w, 1);
    CHECK(w->node[w->pat[0].robot].stats.pat_moves > 400);
    free(w);
}

/* Loss up to 50%, unsynchronised rounds: the patrol goes on, nothing is
 * counted twice, nothing breaks. */
static void test_loss_and_async(void)
{
    static const double losses[] = {0.1, 0.3, 0.5};
    unsigned l, seed;
    for (l = 0; l < 3; l++)
        for (seed = 0; seed < 4; seed++) {
            tw_world *w = new_world(4, 3, 6);
            const tp_node *pn;
            unsigned long replays = 0;
            int r, t, seen[TW_MAXT] = {0}, all = 1;
            long i;
            w->loss = losses[l];
            w->skip = 0.1;
            w->twice = 0.1;
            w->rng = 99 + l + 10 * seed;
            tw_setup(w, TP_POLICY_LFV_E, 1);
            tw_add_patroller(w, 3, 40000, 0);
            while (w->tick < 6000)
                tw_tick(w);
            pn = &w->node[w->pat[0].robot];
            CHECK(pn->stats.pat_moves > 100);
            CHECK(pn->stats.pat_retries > 0);
            check_counts(w, 0);
            for (i = 0; i < w->ntraj; i++)
                seen[w->traj[i]] = 1;
            for (t = 0; t < w->nt; t++)
                all &= seen[t];
            CHECK(all); /* every triangle patrolled */
            for (r = 0; r < w->np; r++)
                replays += w->node[r].stats.req_replayed;
            if (seed == 0)
                printf("  loss %.1f: %u moves, %u retries, %u give-ups, %lu replays, visits %ld\n",
                       losses[l], pn->stats.pat_moves, pn->stats.pat_retries,
                       pn->stats.pat_give_ups, replays, tw_total_visits(w));
            free(w);
        }
}

/* A robot dies: every triangle it is a corner of disappears at every robot
 * within the neighbour timeout (+1 round at owners of adjacent triangles),
 * and the patroller never enters one afterwards. */
static void test_robot_dies(void)
{
    tw_world *w = new_world(4, 4, 8);
    const int victim = 12; /* an interior point of the 5 x 5 grid */
    long kill_tick, i, from;
    int r, j, t;
    tw_setup(w, TP_POLICY_LRV_V, 1);
    tw_add_patroller(w, 0, 40000, 0);
    while (w->tick < 400)
        tw_tick(w);
    /* wait until the patroller is away from the victim */
    while (tw_has(w->tri[w->pat[0].tri], victim) ||
           (w->pat[0].left > 0 && tw_has(w->tri[w->pat[0].target], victim)))
        tw_tick(w);
    tw_kill(w, victim);
    kill_tick = w->tick;
    from = w->ntraj;
    for (i = 0; i < TP_DEFAULT_NBR_TIMEOUT + 1; i++)
        tw_tick(w);
    /* gone everywhere: no robot holds a VALID record of a dead triangle */
    for (r = 0; r < w->np; r++) {
        if (!w->alive[r])
            continue;
        for (j = 0; j < w->node[r].tris.n; j++) {
            const tp_tri *e = &w->node[r].tris.e[j];
            if (tw_has(w->tri[w->node[r].tris.id[j]], victim))
                CHECK(!(e->flags & TP_TRI_VALID));
        }
    }
    while (w->tick < kill_tick + 3000)
        tw_tick(w);
    for (i = from + 2; i < w->ntraj; i++) /* a move already decided may land */
        CHECK(!tw_has(w->tri[w->traj[i]], victim));
    /* and the rest is still patrolled */
    {
        int seen[TW_MAXT] = {0};
        for (i = from; i < w->ntraj; i++)
            seen[w->traj[i]] = 1;
        for (t = 0; t < w->nt; t++)
            if (!tw_has(w->tri[t], victim))
                CHECK(seen[t]);
    }
    free(w);
}

/* A corner of the very triangle the patroller arrives in dies, and the
 * patroller (slow to ask) only asks once the owner has found the corner
 * silent: the triangle is dead, yet the owner leads the patroller out across
 * the side between the two live corners; it patrols the rest and never
 * enters a dead triangle again. */
static void test_corner_dies_under_the_patroller(void)
{
    tw_world *w = new_world(4, 4, 8);
    int victim = -1, t = -1, j, k, r, pr, owner, slot;
    long from, i;
    tp_count visits_before;
    tw_setup(w, TP_POLICY_LFV_E, 1);
    pr = tw_add_patroller(w, 0, 40000, 0);
    while (w->tick < 300)
        tw_tick(w);
    for (k = 0; k < 4000 && victim < 0; k++) {
        /* about to arrive in t, which has a corner that does not own it and
         * whose opposite side is interior (a way out) */
        tw_tick(w);
        if (w->pat[0].left != 1)
            continue;
        t = w->pat[0].target;
        for (j = 0; j < 3; j++)
            if (w->tri[t][j] != w->owner[t] && w->adj[t][j] >= 0 &&
                !tw_has(w->tri[w->adj[t][j]], w->tri[t][j]))
                victim = w->tri[t][j];
    }
    CHECK(victim >= 0);
    owner = w->owner[t];
    slot = tp_node_tri_find(&w->node[owner], (tp_tri_id)t);
    visits_before = w->node[owner].tris.e[slot].visits;
    tw_kill(w, victim);
    w->alive[pr] = 0; /* the patroller freezes while arriving ... */
    for (r = 0; r < TP_DEFAULT_NBR_TIMEOUT + 2; r++)
        tw_tick(w);
    CHECK(!(w->node[owner].tris.e[slot].flags & TP_TRI_VALID)); /* t is dead */
    w->alive[pr] = 1; /* ... and asks only now */
    from = w->ntraj;
    while (w->tick < 6000)
        tw_tick(w);
    CHECK_EQ(w->node[owner].tris.e[slot].visits, (tp_count)(visits_before + 1));
    CHECK(w->ntraj > from + 100); /* it got out and goes on */
    for (i = from; i < w->ntraj; i++)
        CHECK(!tw_has(w->tri[w->traj[i]], victim));
    free(w);
}

/* Two patrollers: both patrol, the owners serve both. */
static void test_two_patrollers(void)
{
    tw_world *w = new_world(4, 3, 3);
    tw_setup(w, TP_POLICY_LFV_E, 1);
    tw_add_patroller(w, 0, 40000, 0);
    tw_add_patroller(w, 20, 40001, 0);
    while (w->tick < 3000)
        tw_tick(w);
    CHECK(w->node[w->pat[0].robot].stats.pat_moves > 200);
    CHECK(w->node[w->pat[1].robot].stats.pat_moves > 200);
    CHECK_EQ(tw_total_visits(w), (long)(w->node[w->pat[0].robot].stats.pat_moves +
                                        w->node[w->pat[1].robot].stats.pat_moves + 2) -
                                     (w->pat[0].left > 0 || w->node[w->pat[0].robot].pat.arrived) -
                                     (w->pat[1].left > 0 || w->node[w->pat[1].robot].pat.arrived));
    free(w);
}

int main(void)
{
    RUN(test_equivalence_with_kernel);
    RUN(test_equivalence_unsynchronised_clocks);
    RUN(test_equivalence_across_time_wrap);
    RUN(test_equivalence_across_count_wrap);
    RUN(test_long_run_wraps_counts);
    RUN(test_random_reproducible);
    RUN(test_counts_lossless);
    RUN(test_loss_and_async);
    RUN(test_robot_dies);
    RUN(test_corner_dies_under_the_patroller);
    RUN(test_two_patrollers);
    return check_report("test_world");
}
