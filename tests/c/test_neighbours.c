/* test_neighbours.c - the neighbour table: insert, refresh, timeout,
 * sides, the overflow rule, versions, the 16-bit round wrap. */
#include <string.h>

#include "check.h"
#include "tripatrol/neighbours.h"

/* The host's tests must reach the host's fast lookups (host/csrc/
 * idmatch_simd.h), or the plain C would be tested twice and the emulator's
 * path not at all. */
#if (defined(__SSE2__) || defined(__aarch64__)) && !defined(TP_IDMATCH_PORTABLE) && \
    !defined(TP_IDMATCH_HAVE_SIMD)
#error "a host build of the table tests without the SIMD lookups (-DTP_IDMATCH_SIMD)"
#endif

static int heard(tp_nbr_table *t, tp_robot_id id, tp_time now, uint8_t ver, tp_robot_id *ev,
                 int *vc)
{
    uint32_t fresh = 0;
    return tp_nbr_heard(t, id, now, (tp_bearing)(id * 7), TP_ROLE_MAPPING, ver, ev, vc, &fresh);
}

static void test_insert_refresh(void)
{
    tp_nbr_table t;
    tp_robot_id ev = TP_ROBOT_NONE, lost[TP_NBR_MAX];
    int vc;
    tp_nbr_init(&t);
    CHECK_EQ(heard(&t, 10, 1, 0, &ev, &vc), TP_NBR_FOUND);
    CHECK_EQ(heard(&t, 10, 2, 0, &ev, &vc), TP_NBR_UPDATED);
    CHECK_EQ(vc, 0);
    CHECK_EQ(heard(&t, 10, 3, 5, &ev, &vc), TP_NBR_UPDATED);
    CHECK_EQ(vc, 1);
    CHECK_EQ(t.e[tp_nbr_find(&t, 10)].ver, 5);
    CHECK_EQ(t.e[tp_nbr_find(&t, 10)].bearing, 70);
    CHECK_EQ(t.n, 1);
    CHECK(tp_nbr_alive(&t, 10));
    CHECK(!tp_nbr_alive(&t, 11));
    CHECK(!tp_nbr_is_side(&t, 10));
    CHECK_EQ(tp_nbr_expire(&t, 3, 4, lost), 0);
}

/* Heard last in round h: still there at the end of h+3, lost at h+4. */
static void test_timeout_exact(void)
{
    tp_nbr_table t;
    tp_robot_id ev, lost[TP_NBR_MAX];
    int vc, r;
    uint8_t timeout;
    for (timeout = 1; timeout <= 6; timeout++) {
        tp_nbr_init(&t);
        heard(&t, 3, 100, 0, &ev, &vc);
        for (r = 100; r < 100 + timeout; r++)
            CHECK_EQ(tp_nbr_expire(&t, (tp_time)r, timeout, lost), 0);
        CHECK_EQ(tp_nbr_expire(&t, (tp_time)(100 + timeout), timeout, lost), 1);
        CHECK_EQ(lost[0], 3);
        CHECK_EQ(t.n, 0);
    }
}

static void test_sides(void)
{
    tp_nbr_table t;
    tp_robot_id ev, lost[TP_NBR_MAX];
    int vc;
    tp_nbr_init(&t);
    CHECK_EQ(tp_nbr_add_side(&t, 5), 0);
    CHECK_EQ(tp_nbr_add_side(&t, 5), 1);
    CHECK(tp_nbr_is_side(&t, 5));
    CHECK(!tp_nbr_alive(&t, 5)); /* deployed, not yet heard */
    CHECK_EQ(heard(&t, 5, 1, 3, &ev, &vc), TP_NBR_FOUND);
    CHECK(tp_nbr_alive(&t, 5));
    CHECK_EQ(tp_nbr_expire(&t, 5, 4, lost), 1);
    CHECK_EQ(t.n, 1); /* a side keeps its slot */
    CHECK(!tp_nbr_alive(&t, 5));
    CHECK_EQ(tp_nbr_expire(&t, 50, 4, lost), 0); /* lost once only */
    CHECK_EQ(heard(&t, 5, 60, 4, &ev, &vc), TP_NBR_FOUND); /* heard again */
    CHECK_EQ(t.e[0].ver, 4);
    /* a robot heard before being deployed as a side becomes one */
    heard(&t, 9, 60, 0, &ev, &vc);
    CHECK_EQ(t.sides, 1);
    CHECK_EQ(tp_nbr_add_side(&t, 9), 0);
    CHECK_EQ(t.sides, 2);
    CHECK(tp_nbr_is_side(&t, 9));
}

static void test_overflow_rule(void)
{
    tp_nbr_table t;
    tp_robot_id ev = TP_ROBOT_NONE, lost[TP_NBR_MAX];
    int vc, i;
    tp_nbr_init(&t);
    /* two sides, then fill up with others, all heard in round 10 */
    tp_nbr_add_side(&t, 1000);
    tp_nbr_add_side(&t, 1001);
    for (i = 0; i < TP_NBR_MAX - 2; i++)
        CHECK_EQ(heard(&t, (tp_robot_id)(i + 1), 10, 0, &ev, &vc), TP_NBR_FOUND);
    CHECK_EQ(t.n, TP_NBR_MAX);
    /* everybody heard this round or last: a newcomer is refused */
    CHECK_EQ(heard(&t, 500, 11, 0, &ev, &vc), TP_NBR_REFUSED);
    CHECK_EQ(tp_nbr_find(&t, 500), -1);
    /* robot 1 is not heard in round 11: in round 12 it has missed a round
     * and is the only candidate for eviction */
    for (i = 1; i < TP_NBR_MAX - 2; i++)
        heard(&t, (tp_robot_id)(i + 1), 11, 0, &ev, &vc);
    CHECK_EQ(heard(&t, 500, 12, 0, &ev, &vc), TP_NBR_EVICTED);
    CHECK_EQ(ev, 1);
    CHECK(tp_nbr_alive(&t, 500));
    CHECK_EQ(tp_nbr_find(&t, 1), -1);
    /* the others were heard last round: the next newcomer is refused */
    CHECK_EQ(heard(&t, 501, 12, 0, &ev, &vc), TP_NBR_REFUSED);
    /* in round 14, 2.. (heard in 11) are the stalest; ties: lowest slot */
    CHECK_EQ(heard(&t, 501, 14, 0, &ev, &vc), TP_NBR_EVICTED);
    CHECK_EQ(ev, 2);
    /* sides are never evicted, even when silent for long */
    CHECK(tp_nbr_is_side(&t, 1000));
    CHECK_EQ(tp_nbr_expire(&t, 14, 4, lost), 0);
    CHECK_EQ(tp_nbr_expire(&t, 15, 4, lost), TP_NBR_MAX - 4); /* 3.. silent since 11 */
    CHECK_EQ(t.n, 4); /* the two sides, 500 and 501 */
    CHECK_EQ(tp_nbr_expire(&t, 16, 4, lost), 1);           /* 500, heard in 12 */
    CHECK_EQ(lost[0], 500);
}

static void test_overflow_never_evicts_sides(void)
{
    tp_nbr_table t;
    tp_robot_id ev, lost[TP_NBR_MAX];
    int vc, i;
    tp_nbr_init(&t);
    for (i = 0; i < TP_NBR_MAX; i++)
        CHECK_EQ(tp_nbr_add_side(&t, (tp_robot_id)(100 + i)), 0);
    CHECK_EQ(tp_nbr_add_side(&t, 99), -1);
    CHECK_EQ(heard(&t, 7, 1000, 0, &ev, &vc), TP_NBR_REFUSED);
    CHECK_EQ(tp_nbr_expire(&t, 2000, 4, lost), 0);
    CHECK_EQ(t.n, TP_NBR_MAX);
}

/* Expiry frees slots by moving the last entry: check that every entry is
 * still examined when several go in one round. */
static void test_expire_many(void)
{
    tp_nbr_table t;
    tp_robot_id ev, lost[TP_NBR_MAX];
    int vc, i, n;
    tp_nbr_init(&t);
    for (i = 0; i < TP_NBR_MAX; i++)
        heard(&t, (tp_robot_id)(i + 1), (tp_time)(i % 2 ? 10 : 12), 0, &ev, &vc);
    n = tp_nbr_expire(&t, 14, 4, lost);
    CHECK_EQ(n, TP_NBR_MAX / 2);
    CHECK_EQ(t.n, TP_NBR_MAX - TP_NBR_MAX / 2);
    for (i = 0; i < t.n; i++)
        CHECK_EQ(t.e[i].last, 12);
    CHECK_EQ(tp_nbr_expire(&t, 16, 4, lost), TP_NBR_MAX - TP_NBR_MAX / 2);
    CHECK_EQ(t.n, 0);
}

/* The round counter wraps: ages are computed modulo 2^16. */
static void test_wrap(void)
{
    tp_nbr_table t;
    tp_robot_id ev, lost[TP_NBR_MAX];
    int vc;
    tp_time r;
    tp_nbr_init(&t);
    heard(&t, 1, 65534, 0, &ev, &vc);
    for (r = 65534; r != 2; r++)
        CHECK_EQ(tp_nbr_expire(&t, r, 4, lost), 0);
    CHECK_EQ(tp_nbr_expire(&t, 2, 4, lost), 1); /* 65534 + 4 = 2 (mod 2^16) */
    /* eviction ages across the wrap: heard in rounds 65530 .. 65535, 0 .. */
    {
        int i;
        tp_nbr_init(&t);
        for (i = 0; i < TP_NBR_MAX; i++)
            heard(&t, (tp_robot_id)(i + 1), (tp_time)(65530 + i), 0, &ev, &vc);
        CHECK_EQ(heard(&t, 99, (tp_time)(65530 + TP_NBR_MAX + 1), 0, &ev, &vc), TP_NBR_EVICTED);
        CHECK_EQ(ev, 1); /* heard in 65530, the oldest across the wrap */
    }
}

/* tp_nbr_find against a plain scan, through a long random history of
 * beacons, expiries and sides (the table's slots move on expiry), for ids
 * in the table, ids not in it and TP_ROBOT_NONE.  Built twice: with the
 * host's SSE2 lookup and with the plain C one (test_neighbours_portable.c). */
static void test_find_matches_scan(void)
{
    tp_nbr_table t;
    tp_robot_id ev, lost[TP_NBR_MAX];
    uint32_t rng = 12345u;
    int vc, step, k, i;
    int heard_at[40]; /* round each robot was last heard, or -1 */
    tp_time now = 0;
    for (k = 0; k < 40; k++)
        heard_at[k] = -1;
    tp_nbr_init(&t);
    for (k = 0; k < 4; k++)
        tp_nbr_add_side(&t, (tp_robot_id)(1000 + 17 * k));
    for (step = 0; step < 20000; step++) {
        tp_robot_id probe;
        rng = rng * 1103515245u + 12345u;
        if ((rng >> 28) < 11) { /* a beacon from one of 40 robots, some sides */
            const int who = (int)((rng >> 8) % 40);
            heard(&t, (tp_robot_id)(1000 + 17 * who), now, 0, &ev, &vc);
            heard_at[who] = now;
        } else {
            now++;
            tp_nbr_expire(&t, now, 4, lost);
        }
        for (i = t.n; i < TP_NBR_ID_SLOTS; i++)
            CHECK_EQ(t.id[i], TP_ROBOT_NONE);
        CHECK(t.n >= 32 || (t.alive >> t.n) == 0); /* no alive bit beyond n */
        for (i = 0; i < t.n; i++) { /* alive: heard within the timeout */
            const int who = (t.id[i] - 1000) / 17;
            CHECK_EQ(tp_nbr_slot_alive(&t, i), heard_at[who] >= 0 && now - heard_at[who] < 4);
        }
        for (k = -1; k <= 40; k++) {
            int want = -1;
            probe = k < 0 ? TP_ROBOT_NONE : (tp_robot_id)(1000 + 17 * k);
            for (i = 0; i < t.n; i++)
                if (t.id[i] == probe)
                    want = i;
            CHECK_EQ(tp_nbr_find(&t, probe), want);
        }
        CHECK_EQ(tp_nbr_find(&t, 1), -1);
    }
    CHECK(t.n > TP_NBR_MAX / 2); /* the history did fill the table */
}

/* The slots tp_nbr_heard marks fresh are the ones it refreshed, and
 * tp_nbr_expire_fresh told them loses exactly what tp_nbr_expire loses:
 * two tables through the same long random history (beacons lost at
 * random, sides, evictions, expiries with several timeouts) stay the same
 * byte for byte. */
static void test_expire_fresh(void)
{
    tp_nbr_table a, b;
    tp_robot_id ev, lost_a[TP_NBR_MAX], lost_b[TP_NBR_MAX];
    uint32_t rng = 777u;
    int vc, round, k, skipped = 0, lost_any = 0;
    tp_time now = 65000;
    tp_nbr_init(&a);
    for (k = 0; k < 5; k++)
        tp_nbr_add_side(&a, (tp_robot_id)(500 + 3 * k));
    b = a;
    for (round = 0; round < 20000; round++) {
        /* 16 robots, each heard with its own probability this round
         * (some always, some seldom: evictions, losses, returns) */
        const uint8_t timeout = (uint8_t)(1 + (round / 1000) % 5);
        uint32_t fresh = 0;
        int na, nb;
        now++;
        for (k = 0; k < 16; k++) {
            const tp_robot_id id = (tp_robot_id)(500 + 3 * k);
            const uint32_t before = fresh;
            uint32_t unused = 0;
            int ra;
            rng = rng * 1103515245u + 12345u;
            if ((rng >> 24) >= (k < 8 ? 250u : 256u - 16u * (unsigned)(k - 7)))
                continue;
            ra = tp_nbr_heard(&a, id, now, 1, TP_ROLE_MAPPING, 0, &ev, &vc, &fresh);
            CHECK_EQ(tp_nbr_heard(&b, id, now, 1, TP_ROLE_MAPPING, 0, &ev, &vc, &unused), ra);
            if (ra == TP_NBR_UPDATED) { /* the bit of the slot that holds id */
                const int i = tp_nbr_find(&a, id);
                CHECK(i >= 0 && (fresh & ~before) == ((1u << i) & ~before));
                CHECK(fresh & (1u << i));
            } else {
                CHECK_EQ(fresh, before);
            }
        }
        skipped += a.alive != 0 && (a.alive & ~fresh) == 0;
        na = tp_nbr_expire_fresh(&a, now, timeout, fresh, lost_a);
        nb = tp_nbr_expire(&b, now, timeout, lost_b);
        CHECK_EQ(na, nb);
        CHECK(memcmp(lost_a, lost_b, sizeof(tp_robot_id) * (size_t)(na > 0 ? na : 0)) == 0);
        CHECK(memcmp(&a, &b, sizeof a) == 0);
        lost_any += na > 0;
    }
    CHECK(skipped > 1000 && lost_any > 1000); /* both ways were taken */
}

int main(void)
{
    RUN(test_insert_refresh);
    RUN(test_timeout_exact);
    RUN(test_sides);
    RUN(test_overflow_rule);
    RUN(test_overflow_never_evicts_sides);
    RUN(test_expire_many);
    RUN(test_wrap);
    RUN(test_find_matches_scan);
    RUN(test_expire_fresh);
#if defined(TP_IDMATCH_SSE2)
    return check_report("test_neighbours (SSE2 lookup)");
#elif defined(TP_IDMATCH_NEON)
    return check_report("test_neighbours (NEON lookup)");
#else
    return check_report("test_neighbours");
#endif
}
