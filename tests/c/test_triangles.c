/* test_triangles.c - the triangle table: owned triangles, recognition from
 * announced records, relevance, impossible and conflicting claims, overflow,
 * validity from the neighbour table, purge. */
#include <string.h>

#include "check.h"
#include "tripatrol/triangles.h"

/* The host's tests must reach the host's fast lookups (host/csrc/
 * idmatch_simd.h), or the plain C would be tested twice and the emulator's
 * path not at all. */
#if (defined(__SSE2__) || defined(__aarch64__)) && !defined(TP_IDMATCH_PORTABLE) && \
    !defined(TP_IDMATCH_HAVE_SIMD)
#error "a host build of the table tests without the SIMD lookups (-DTP_IDMATCH_SIMD)"
#endif

#define SELF 10

static void hear(tp_nbr_table *nb, tp_robot_id id, tp_time now, uint8_t ver)
{
    tp_robot_id ev;
    int vc;
    uint32_t fresh = 0;
    tp_nbr_heard(nb, id, now, 0, TP_ROLE_MAPPING, ver, &ev, &vc, &fresh);
}

static tp_owner_rec rec(tp_tri_id tri, tp_robot_id a, tp_robot_id b, uint16_t age,
                        tp_count visits)
{
    tp_owner_rec r;
    r.tri = tri;
    r.a = a < b ? a : b;
    r.b = a < b ? b : a;
    r.age = age;
    r.visits = visits;
    return r;
}

/* SELF with sides 11, 12, 13, 14; owns triangle 100 = (10, 11, 12). */
static void setup(tp_tri_table *t, tp_nbr_table *nb)
{
    tp_nbr_init(nb);
    tp_tri_init(t);
    tp_nbr_add_side(nb, 11);
    tp_nbr_add_side(nb, 12);
    tp_nbr_add_side(nb, 13);
    tp_nbr_add_side(nb, 14);
    CHECK_EQ(tp_tri_add_owned(t, 100, SELF, 12, 11), 0);
}

static void test_owned(void)
{
    tp_tri_table t;
    tp_nbr_table nb;
    setup(&t, &nb);
    CHECK_EQ(t.e[0].v[0], SELF);
    CHECK_EQ(t.e[0].v[1], 11); /* sorted */
    CHECK_EQ(t.e[0].v[2], 12);
    CHECK(t.e[0].flags & TP_TRI_NEVER);
    CHECK_EQ(tp_tri_add_owned(&t, 100, SELF, 13, 14), -2);
    CHECK_EQ(tp_tri_refresh(&t, &nb, SELF), 0u); /* corners not heard yet */
    hear(&nb, 11, 1, 0);
    CHECK_EQ(tp_tri_refresh(&t, &nb, SELF), 0u);
    hear(&nb, 12, 1, 0);
    CHECK_EQ(tp_tri_refresh(&t, &nb, SELF), 1u);
    CHECK(t.e[0].flags & TP_TRI_VALID);
    /* sides and corners */
    {
        tp_robot_id x, y;
        tp_tri_side(&t.e[0], 0, &x, &y);
        CHECK(x == 11 && y == 12);
        tp_tri_side(&t.e[0], 1, &x, &y);
        CHECK(x == SELF && y == 12);
        tp_tri_side(&t.e[0], 2, &x, &y);
        CHECK(x == SELF && y == 11);
    }
}

static void test_learn_member_and_adjacent(void)
{
    tp_tri_table t;
    tp_nbr_table nb;
    tp_owner_rec r;
    setup(&t, &nb);
    hear(&nb, 11, 5, 1);
    hear(&nb, 12, 5, 1);
    hear(&nb, 13, 5, 2);
    /* 12 owns (12, 10, 13): we are a corner */
    r = rec(101, SELF, 13, 3, 7);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 12, 1, &r, 5), TP_TRI_CHANGED);
    CHECK_EQ(t.n, 2);
    CHECK(t.e[1].flags & TP_TRI_MEMBER);
    CHECK(!(t.e[1].flags & TP_TRI_VALID)); /* until refreshed */
    CHECK_EQ(t.e[1].stamp, (tp_time)(5 - 1 - 3));
    CHECK_EQ(t.e[1].visits, 7);
    tp_tri_refresh(&t, &nb, SELF);
    CHECK(t.e[1].flags & TP_TRI_VALID);
    /* the same again: state refreshed, nothing else */
    r.visits = 8;
    r.age = TP_AGE_NEVER;
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 12, 1, &r, 6), TP_TRI_SAME);
    CHECK(t.e[1].flags & TP_TRI_VALID);
    CHECK(t.e[1].flags & TP_TRI_NEVER);
    CHECK_EQ(t.e[1].visits, 8);
    /* 13 owns (13, 11, 12): across side (11, 12) of our triangle 100 */
    r = rec(102, 11, 12, 0, 1);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 13, 2, &r, 6), TP_TRI_CHANGED);
    CHECK(!(t.e[2].flags & TP_TRI_MEMBER));
    tp_tri_refresh(&t, &nb, SELF);
    CHECK(t.e[2].flags & TP_TRI_VALID);
    CHECK_EQ(tp_tri_shared_side(&t.e[0], &t.e[2]), 0);
    CHECK_EQ(tp_tri_shared_side(&t.e[0], &t.e[1]), 1); /* (10, 12) */
    /* 13 owns (13, 14, 15): nothing to do with us */
    r = rec(103, 14, 15, 0, 1);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 13, 2, &r, 6), TP_TRI_IGNORED);
    /* 13 owns (13, 11, 15) and 15 owns (15, 12, 16): each shares one corner
     * of our far side (11, 12), neither shares the side */
    r = rec(104, 11, 15, 0, 1);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 13, 2, &r, 6), TP_TRI_IGNORED);
    r = rec(105, 12, 16, 0, 1);
    CHECK_EQ(tp_tri_check(&t, &nb, SELF, TP_ROLE_MAPPING, 15, &r), TP_TRI_IGNORED);
    CHECK_EQ(t.n, 3);
}

static void test_validity_follows_neighbours(void)
{
    tp_tri_table t;
    tp_nbr_table nb;
    tp_owner_rec r;
    tp_robot_id lost[TP_NBR_MAX];
    setup(&t, &nb);
    hear(&nb, 11, 5, 1);
    hear(&nb, 12, 5, 1);
    hear(&nb, 13, 5, 2);
    r = rec(101, SELF, 13, 3, 7); /* owned by 12 */
    tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 12, 1, &r, 5);
    CHECK_EQ(tp_tri_refresh(&t, &nb, SELF), 1u);
    CHECK(t.e[1].flags & TP_TRI_VALID);
    /* the owner changes version: the record is stale until re-announced */
    hear(&nb, 12, 6, 2);
    tp_tri_refresh(&t, &nb, SELF);
    CHECK(!(t.e[1].flags & TP_TRI_VALID));
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 12, 2, &r, 6), TP_TRI_CHANGED);
    tp_tri_refresh(&t, &nb, SELF);
    CHECK(t.e[1].flags & TP_TRI_VALID);
    /* the third corner (13) falls silent: invalid at this corner */
    hear(&nb, 11, 9, 1);
    hear(&nb, 12, 9, 2);
    CHECK_EQ(tp_nbr_expire(&nb, 9, 4, lost), 1);
    CHECK_EQ(lost[0], 13);
    CHECK_EQ(tp_tri_refresh(&t, &nb, SELF), 1u); /* ours is (10, 11, 12): fine */
    CHECK(!(t.e[1].flags & TP_TRI_VALID));
    /* corner 12 falls silent: our own triangle dies too, 12's records go */
    hear(&nb, 11, 13, 1);
    CHECK_EQ(tp_nbr_expire(&nb, 13, 4, lost), 1);
    CHECK_EQ(tp_tri_purge_owner(&t, lost[0]), 1);
    CHECK_EQ(t.n, 1);
    CHECK_EQ(tp_tri_refresh(&t, &nb, SELF), 0u);
}

static void test_impossible_and_conflicts(void)
{
    tp_tri_table t;
    tp_nbr_table nb;
    tp_owner_rec r;
    setup(&t, &nb);
    hear(&nb, 11, 5, 0);
    hear(&nb, 12, 5, 0);
    hear(&nb, 13, 5, 0);
    hear(&nb, 77, 5, 0); /* heard, but not a side */
    /* names us with a robot that is not our side */
    r = rec(200, SELF, 77, 0, 0);
    CHECK_EQ(tp_tri_check(&t, &nb, SELF, TP_ROLE_MAPPING, 13, &r), TP_TRI_IMPOSSIBLE);
    /* sent by a robot that is not our side, naming us */
    r = rec(200, SELF, 13, 0, 0);
    CHECK_EQ(tp_tri_check(&t, &nb, SELF, TP_ROLE_MAPPING, 77, &r), TP_TRI_IMPOSSIBLE);
    /* claims a triangle we own */
    r = rec(100, SELF, 11, 0, 0);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 12, 0, &r, 5), TP_TRI_CONFLICT);
    /* the corners of our triangle under another id */
    r = rec(201, SELF, 11, 0, 0);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 12, 0, &r, 5), TP_TRI_CONFLICT);
    /* a valid triangle of 12 claimed by 13 */
    r = rec(202, SELF, 13, 0, 0);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 12, 0, &r, 5), TP_TRI_CHANGED);
    tp_tri_refresh(&t, &nb, SELF);
    r = rec(202, SELF, 12, 0, 0);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 13, 0, &r, 5), TP_TRI_CONFLICT);
    /* the same corners again under a new id, while the first is valid */
    r = rec(203, SELF, 13, 0, 0);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_MAPPING, 12, 0, &r, 5), TP_TRI_CONFLICT);
    /* a patroller is never a corner */
    r = rec(204, SELF, 13, 0, 0);
    CHECK_EQ(tp_tri_check(&t, &nb, SELF, TP_ROLE_PATROLLER, 12, &r), TP_TRI_IMPOSSIBLE);
    /* the sender as its own corner, and our own id as sender */
    r = rec(205, 12, 13, 0, 0);
    CHECK_EQ(tp_tri_check(&t, &nb, SELF, TP_ROLE_MAPPING, 12, &r), TP_TRI_IMPOSSIBLE);
    CHECK_EQ(tp_tri_check(&t, &nb, SELF, TP_ROLE_MAPPING, SELF, &r), TP_TRI_IMPOSSIBLE);
    CHECK_EQ(t.n, 2);
}

static void test_overflow(void)
{
    tp_tri_table t;
    tp_nbr_table nb;
    tp_owner_rec r;
    int i;
    tp_nbr_init(&nb);
    tp_tri_init(&t);
    /* a patroller keeps everything it hears: fill the table */
    hear(&nb, 1, 5, 0);
    for (i = 0; i < TP_TRI_MAX; i++) {
        r = rec((tp_tri_id)(1000 + i), (tp_robot_id)(100 + 2 * i), (tp_robot_id)(101 + 2 * i), 0, 0);
        CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_PATROLLER, 1, 0, &r, 5), TP_TRI_CHANGED);
    }
    r = rec(5000, 3, 4, 0, 0);
    /* all invalid (not refreshed, corners unknown to validity for a
     * patroller means owner alive + version): refresh makes them valid */
    tp_tri_refresh(&t, &nb, SELF);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_PATROLLER, 1, 0, &r, 5), TP_TRI_OVERFLOW);
    /* the owner changes version: all stale, the newcomer takes slot 0 */
    hear(&nb, 1, 6, 1);
    tp_tri_refresh(&t, &nb, SELF);
    CHECK_EQ(tp_tri_learn(&t, &nb, SELF, TP_ROLE_PATROLLER, 1, 1, &r, 6), TP_TRI_CHANGED);
    CHECK_EQ(t.id[0], 5000);
    CHECK_EQ(t.n, TP_TRI_MAX);
}

/* tp_tri_find against a plain scan while a patroller learns triangles of
 * several owners and forgets owners (purge moves slots), for known ids,
 * unknown ids and TP_TRI_NONE.  Built twice, as test_neighbours.c. */
static void test_find_matches_scan(void)
{
    tp_tri_table t;
    tp_nbr_table nb;
    uint32_t rng = 777u;
    int step, k, i;
    tp_nbr_init(&nb);
    tp_tri_init(&t);
    for (k = 1; k <= 6; k++)
        hear(&nb, (tp_robot_id)k, 5, 0);
    for (step = 0; step < 5000; step++) {
        rng = rng * 1103515245u + 12345u;
        if ((rng >> 28) < 13) { /* owner o announces triangle 1000 + 7q */
            const tp_robot_id o = (tp_robot_id)(1 + (rng >> 8) % 6);
            const unsigned q = (rng >> 12) % 40;
            tp_owner_rec r = rec((tp_tri_id)(1000 + 7 * q), (tp_robot_id)(100 + 2 * q),
                                 (tp_robot_id)(101 + 2 * q), 0, 0);
            tp_tri_learn(&t, &nb, SELF, TP_ROLE_PATROLLER, o, 0, &r, 5);
        } else {
            tp_tri_purge_owner(&t, (tp_robot_id)(1 + (rng >> 8) % 6));
        }
        for (i = t.n; i < TP_TRI_ID_SLOTS; i++)
            CHECK_EQ(t.id[i], TP_TRI_NONE);
        for (k = -1; k <= 40; k++) {
            const tp_tri_id probe = k < 0 ? TP_TRI_NONE : (tp_tri_id)(1000 + 7 * k);
            int want = -1;
            for (i = 0; i < t.n; i++)
                if (t.id[i] == probe)
                    want = i;
            CHECK_EQ(tp_tri_find(&t, probe), want);
        }
    }
}

/* One owner message into the table as the node takes it, the reference
 * way (tp_tri_check on every record, then tp_tri_learn) and the fast way
 * (tp_tri_judge_msg once, then tp_tri_learn_judged, or tp_tri_learn again
 * after a record that changed the table): the same verdicts, results and
 * tables, byte for byte, through a long random history of messages about
 * triangles near SELF (its own, its corners', across its sides, made up),
 * version changes, refreshes and purges, for a mapping robot and a
 * patroller. */
static int msg_reference(tp_tri_table *t, const tp_nbr_table *nb, uint8_t role, tp_robot_id o,
                         uint8_t ver, const tp_owner_rec *r, int n, int *out)
{
    int res[TP_WIRE_OWNER_RECS_MAX], i;
    for (i = 0; i < n; i++) {
        res[i] = tp_tri_check(t, nb, SELF, role, o, &r[i]);
        if (res[i] == TP_TRI_IMPOSSIBLE || res[i] == TP_TRI_CONFLICT)
            return res[i];
    }
    for (i = 0; i < n; i++)
        out[i] = res[i] == TP_TRI_IGNORED ? -1 : tp_tri_learn(t, nb, SELF, role, o, ver, &r[i], 50);
    return TP_TRI_SAME;
}

static int msg_fast(tp_tri_table *t, const tp_nbr_table *nb, uint8_t role, tp_robot_id o,
                    uint8_t ver, const tp_owner_rec *r, int n, int *out)
{
    int res[TP_WIRE_OWNER_RECS_MAX], known[TP_WIRE_OWNER_RECS_MAX], i, changed = 0;
    const int v = tp_tri_judge_msg(t, nb, SELF, role, o, r, n, res, known);
    if (v != TP_TRI_SAME)
        return v;
    for (i = 0; i < n; i++) {
        if (res[i] == TP_TRI_IGNORED) {
            out[i] = -1;
            continue;
        }
        out[i] = changed ? tp_tri_learn(t, nb, SELF, role, o, ver, &r[i], 50)
                         : tp_tri_learn_judged(t, SELF, o, ver, &r[i], 50, known[i]);
        changed |= out[i] == TP_TRI_CHANGED;
    }
    return v;
}

static void test_judge_msg_as_check_and_learn(void)
{
    static const uint8_t roles[] = {TP_ROLE_MAPPING, TP_ROLE_PATROLLER};
    unsigned k;
    for (k = 0; k < 2; k++) {
        tp_tri_table a, b;
        tp_nbr_table nb;
        uint32_t rng = 99u + k;
        int step, seen[8] = {0};
        setup(&a, &nb);
        if (roles[k] == TP_ROLE_PATROLLER)
            tp_tri_init(&a);
        else
            CHECK_EQ(tp_tri_add_owned(&a, 101, SELF, 12, 13), 1);
        b = a;
        for (step = 0; step < 60000; step++) {
            tp_owner_rec r[TP_WIRE_OWNER_RECS_MAX];
            int oa[TP_WIRE_OWNER_RECS_MAX] = {0, 0}, ob[TP_WIRE_OWNER_RECS_MAX] = {0, 0}, i, n;
            tp_robot_id o;
            rng = rng * 1103515245u + 12345u;
            if ((rng >> 24) < 8) { /* now and then: versions move, validity, purges */
                hear(&nb, (tp_robot_id)(11 + (rng >> 8) % 6), 50,
                     (uint8_t)(k ? 0 : (rng >> 12) % 3)); /* (a patroller's tables fill up) */
                tp_tri_refresh(&a, &nb, SELF);
                tp_tri_refresh(&b, &nb, SELF);
                if ((rng >> 16) % 4 == 0) {
                    const tp_robot_id gone = (tp_robot_id)(11 + (rng >> 18) % 6);
                    CHECK_EQ(tp_tri_purge_owner(&a, gone), tp_tri_purge_owner(&b, gone));
                }
                continue;
            }
            o = (tp_robot_id)(11 + (rng >> 8) % 7);
            n = 1 + (int)((rng >> 11) & 1);
            for (i = 0; i < n; i++) {
                rng = rng * 1103515245u + 12345u;
                r[i] = rec((tp_tri_id)(100 + (rng >> 8) % (k ? 300 : 30)),
                           (tp_robot_id)(10 + (rng >> 13) % 9),
                           (tp_robot_id)(10 + (rng >> 17) % 9), (uint16_t)((rng >> 21) % 3),
                           (tp_count)((rng >> 23) % 5));
                if ((rng >> 26) % 4 == 0)
                    r[i].age = TP_AGE_NEVER;
            }
            {
                const uint8_t ver = (uint8_t)(k ? 0 : (rng >> 28) % 3);
                const int va = msg_reference(&a, &nb, roles[k], o, ver, r, n, oa);
                CHECK_EQ(msg_fast(&b, &nb, roles[k], o, ver, r, n, ob), va);
                seen[va]++;
                for (i = 0; i < n && va == TP_TRI_SAME; i++) {
                    CHECK_EQ(ob[i], oa[i]);
                    if (oa[i] >= 0)
                        seen[oa[i]]++;
                }
            }
            CHECK(memcmp(&a, &b, sizeof a) == 0);
        }
        /* every verdict and result came up (OVERFLOW: the patroller keeps all) */
        CHECK(seen[TP_TRI_SAME] > 100 && seen[TP_TRI_CHANGED] > 100 &&
              seen[TP_TRI_IMPOSSIBLE] > 100 && seen[TP_TRI_CONFLICT] > 100);
        if (roles[k] == TP_ROLE_PATROLLER)
            CHECK(seen[TP_TRI_OVERFLOW] > 0);
    }
}

int main(void)
{
    RUN(test_owned);
    RUN(test_learn_member_and_adjacent);
    RUN(test_validity_follows_neighbours);
    RUN(test_impossible_and_conflicts);
    RUN(test_overflow);
    RUN(test_find_matches_scan);
    RUN(test_judge_msg_as_check_and_learn);
#if defined(TP_IDMATCH_SSE2)
    return check_report("test_triangles (SSE2 lookup)");
#elif defined(TP_IDMATCH_NEON)
    return check_report("test_triangles (NEON lookup)");
#else
    return check_report("test_triangles");
#endif
}
