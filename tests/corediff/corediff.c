/* corediff.c - the firmware core of this tree against the core of a base
 * commit (mk/corediff.mk: CORE_BASE), side by side on the same swarms:
 * after every tick every robot's node (all its bytes: tables, timers,
 * counters) and what it sent must be the same in both.  The swarms are
 * tpworld grids with patrollers, loss, unsynchronised clocks, a clock
 * that wraps, a robot that dies, and hostile input: queued messages
 * spoilt and OWNER messages forged about the robots' own triangles
 * (right, conflicting, impossible, malformed), so that every path of the
 * receive code runs, and every drop reason is seen (checked).
 *
 *   build/corediff/corediff            every scenario
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "corediff.h"
#include "tripatrol/node.h"

#define CD_DUMP_MAX 4096

static const cd_scenario cd_scenarios[] = {
    /* name            gw gh salt policy             pat ticks first  spread loss  skip  twice corrupt forge kill seed */
    {"lossless lfv-e", 6, 6, 3, TP_POLICY_LFV_E, 3, 2500, 0, 0, 0, 0, 0, 0, 0, 0, 1},
    {"lossless lrv-v", 7, 7, 9, TP_POLICY_LRV_V, 4, 2000, 65000, 0, 0, 0, 0, 0, 0, 0, 2},
    {"loss lfv-v", 6, 5, 1, TP_POLICY_LFV_V, 3, 2000, 0, 0, 0.2, 0, 0, 0, 0, 900, 3},
    {"async lrv-e", 6, 6, 7, TP_POLICY_LRV_E, 2, 2000, 65300, 400, 0.1, 0.05, 0.05, 0, 0, 0, 4},
    {"rotor wrap", 5, 5, 5, TP_POLICY_ROTOR, 2, 2000, 65520, 20, 0.05, 0, 0, 0, 0, 0, 5},
    {"random kill", 6, 6, 2, TP_POLICY_RANDOM, 2, 2000, 0, 0, 0.1, 0.02, 0.02, 0, 0, 700, 6},
    {"spoilt", 6, 6, 4, TP_POLICY_LFV_E, 3, 2000, 0, 0, 0.1, 0, 0, 0.03, 0, 0, 7},
    {"forged", 7, 7, 8, TP_POLICY_LRV_V, 3, 2000, 0, 0, 0.05, 0, 0, 0, 0.3, 0, 8},
    {"crowded", 6, 6, 1, TP_POLICY_LFV_E, 3, 1500, 0, 0, 0, 0, 0, 0, 3.0, 0, 10},
    {"hostile async", 6, 6, 6, TP_POLICY_LFV_V, 4, 3000, 65400, 200, 0.2, 0.05, 0.05, 0.05, 0.5, 1500, 9},
};

/* What the new side's robots counted, summed (shows which paths ran). */
typedef struct cd_totals {
    unsigned long long drop[TP_DROP_COUNT], rx[TP_MSG_TYPES], ignore[TP_IGN_COUNT];
    unsigned long long tri_overflow, nbr_evicted, nbr_refused, decisions, arrivals;
} cd_totals;

static void cd_add(cd_totals *t, const tp_node *n)
{
    int i;
    for (i = 0; i < TP_DROP_COUNT; i++)
        t->drop[i] += n->stats.drop[i];
    for (i = 0; i < TP_MSG_TYPES; i++)
        t->rx[i] += n->stats.rx[i];
    for (i = 0; i < TP_IGN_COUNT; i++)
        t->ignore[i] += n->stats.ignore[i];
    t->tri_overflow += n->stats.tri_overflow;
    t->nbr_evicted += n->stats.nbr_evicted;
    t->nbr_refused += n->stats.nbr_refused;
    t->decisions += n->stats.decisions;
    t->arrivals += n->stats.arrivals;
}

/* Run one scenario on both sides; 0 when they never differ. */
static int cd_run(const cd_scenario *sc, cd_totals *tot)
{
    static uint8_t a[CD_DUMP_MAX], b[CD_DUMP_MAX];
    struct cd_world *wn = cd_side_new.make(sc), *wb = cd_side_base.make(sc);
    int tick, r, rc = 0;
    if (wn == NULL || wb == NULL) {
        fprintf(stderr, "corediff: out of memory\n");
        return 1;
    }
    if (cd_side_new.robots(wn) != cd_side_base.robots(wb)) {
        fprintf(stderr, "corediff: %s: %d robots against %d\n", sc->name, cd_side_new.robots(wn),
                cd_side_base.robots(wb));
        rc = 1;
    }
    for (tick = 0; tick < sc->ticks && rc == 0; tick++) {
        cd_side_new.tick(wn);
        cd_side_base.tick(wb);
        for (r = 0; r < cd_side_new.robots(wn) && rc == 0; r++) {
            const size_t la = cd_side_new.dump(wn, r, a, sizeof a);
            const size_t lb = cd_side_base.dump(wb, r, b, sizeof b);
            if (la > sizeof a || lb > sizeof b) {
                fprintf(stderr, "corediff: a dump of %zu/%zu bytes\n", la, lb);
                rc = 1;
            } else if (la != lb || memcmp(a, b, la) != 0) {
                size_t at = 0;
                while (at < la && at < lb && a[at] == b[at])
                    at++;
                fprintf(stderr,
                        "corediff: %s: tick %d robot %d differs at byte %zu of %zu/%zu "
                        "(node %zu bytes; this tree 0x%02x, base 0x%02x)\n",
                        sc->name, tick, r, at, la, lb, tp_node_size(), at < la ? a[at] : 0,
                        at < lb ? b[at] : 0);
                rc = 1;
            }
        }
    }
    if (rc == 0) {
        cd_totals t;
        memset(&t, 0, sizeof t);
        for (r = 0; r < cd_side_new.robots(wn); r++) {
            cd_side_new.dump(wn, r, a, sizeof a);
            cd_add(&t, (const tp_node *)(const void *)a);
        }
        printf("  %-15s %5d ticks, %2d robots: the same bytes every tick (rx owner %llu, "
               "ignored %llu, dropped %llu, decisions %llu)\n",
               sc->name, sc->ticks, cd_side_new.robots(wn), t.rx[TP_MSG_OWNER],
               t.ignore[TP_IGN_IRRELEVANT] + t.ignore[TP_IGN_UNKNOWN_SENDER],
               t.drop[1] + t.drop[2] + t.drop[3] + t.drop[4] + t.drop[5] + t.drop[6] + t.drop[7] +
                   t.drop[8],
               t.decisions);
        {
            int i;
            for (i = 0; i < TP_DROP_COUNT; i++)
                tot->drop[i] += t.drop[i];
            for (i = 0; i < TP_MSG_TYPES; i++)
                tot->rx[i] += t.rx[i];
            for (i = 0; i < TP_IGN_COUNT; i++)
                tot->ignore[i] += t.ignore[i];
            tot->tri_overflow += t.tri_overflow;
            tot->nbr_evicted += t.nbr_evicted;
            tot->nbr_refused += t.nbr_refused;
            tot->decisions += t.decisions;
            tot->arrivals += t.arrivals;
        }
    }
    cd_side_new.destroy(wn);
    cd_side_base.destroy(wb);
    return rc;
}

int main(void)
{
    cd_totals tot;
    unsigned s;
    int failed = 0, i;
    memset(&tot, 0, sizeof tot);
    if (cd_side_new.node_size() != cd_side_base.node_size()) {
        fprintf(stderr, "corediff: tp_node is %zu bytes here, %zu in the base\n",
                cd_side_new.node_size(), cd_side_base.node_size());
        return 1;
    }
    printf("corediff: %s against %s\n", cd_side_new.name, cd_side_base.name);
    for (s = 0; s < sizeof cd_scenarios / sizeof cd_scenarios[0]; s++)
        failed |= cd_run(&cd_scenarios[s], &tot);
    if (failed)
        return 1;
    /* the hostile input must reach every path it is there for */
    for (i = 1; i < TP_DROP_COUNT; i++)
        if (tot.drop[i] == 0) {
            fprintf(stderr, "corediff: no message was dropped for reason %d: the test lost its teeth\n", i);
            failed = 1;
        }
    if (tot.rx[TP_MSG_REQUEST] == 0 || tot.rx[TP_MSG_REPLY] == 0 || tot.decisions == 0 ||
        tot.ignore[TP_IGN_UNKNOWN_SENDER] == 0 || tot.ignore[TP_IGN_IRRELEVANT] == 0 ||
        tot.tri_overflow == 0) {
        fprintf(stderr, "corediff: a path never ran (requests %llu, replies %llu, decisions %llu, "
                        "unknown senders %llu, irrelevant %llu, overflows %llu)\n",
                tot.rx[TP_MSG_REQUEST], tot.rx[TP_MSG_REPLY], tot.decisions,
                tot.ignore[TP_IGN_UNKNOWN_SENDER], tot.ignore[TP_IGN_IRRELEVANT], tot.tri_overflow);
        failed = 1;
    }
    printf("corediff: %s\n", failed ? "FAILED" : "every scenario the same, every drop reason seen");
    return failed;
}
