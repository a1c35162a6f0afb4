/* test_patrol.c - the owner's side: decisions under each policy, arrivals,
 * sequence numbers (retries neither double-count nor decide twice),
 * several patrollers in one round, refusals, publication, budgets. */
#include <stdio.h>

#include "check.h"
#include "tpmsg.h"

/* Owner O = 1 with sides 2, 3, 4, 5 owns T10 = (1, 2, 3).  Across side
 * (2, 3) lies T11 = (2, 3, 4), owned by 4; across (1, 2) lies T12 =
 * (1, 2, 5), owned by 5; side (1, 3) is on the boundary. */
typedef struct rig {
    tp_node o;
    tp_outbox out;
    tm_inbox b;
    uint16_t age11, age12; /* what 4 and 5 announce */
    tp_count vis11, vis12;
    int mute2, mute3;      /* corners 2, 3 silent */
} rig;

static void rig_init(rig *g, int policy)
{
    tp_node_cfg c;
    memset(g, 0, sizeof *g);
    tp_node_cfg_default(&c, 1, TP_ROLE_MAPPING);
    c.policy = (uint8_t)policy;
    tp_node_init(&g->o, &c);
    tp_node_add_neighbour(&g->o, 4);
    tp_node_add_neighbour(&g->o, 5);
    tp_node_add_owned_triangle(&g->o, 10, 1, 2, 3);
    g->age11 = g->age12 = TP_AGE_NEVER;
    tm_clear(&g->b);
}

/* One round: the neighbours' beacons and announces, plus whatever the test
 * put in g->b before. */
static void rig_round(rig *g)
{
    if (!g->mute2)
        tm_beacon(&g->b, 2, 0, 1, 0);
    if (!g->mute3)
        tm_beacon(&g->b, 3, 0, 1, 60);
    tm_beacon(&g->b, 4, 0, 1, 30);
    tm_beacon(&g->b, 5, 0, 1, 200);
    tm_owner(&g->b, 4, 1, 11, 2, 3, g->age11, g->vis11);
    tm_owner(&g->b, 5, 1, 12, 1, 2, g->age12, g->vis12);
    tp_node_step(&g->o, &g->b.in, &g->out);
    tm_clear(&g->b);
}

static int rig_reply(rig *g, tp_robot_id patroller, tp_reply *r)
{
    tp_msg m;
    int i;
    memset(&m, 0, sizeof m); /* replies are compared whole: no stack bytes in their padding */
    for (i = 0; i < g->out.n_radio; i++)
        if (tm_out(&g->out, i, &m) && (m.type == TP_MSG_REPLY || m.type == TP_MSG_REFUSAL) &&
            m.u.reply.patroller == patroller) {
            *r = m.u.reply;
            return 1;
        }
    return 0;
}

static tp_reply ask(rig *g, tp_robot_id p, uint8_t seq, tp_tri_id tri, int arrived,
                    tp_tri_id from, uint8_t since)
{
    tp_reply r;
    memset(&r, 0xEE, sizeof r);
    tm_request(&g->b, p, 1, seq, tri, arrived, from, since);
    rig_round(g);
    CHECK(rig_reply(g, p, &r));
    return r;
}

static void test_decision_and_arrival(void)
{
    rig g;
    tp_reply r;
    tp_tri_info info;
    rig_init(&g, TP_POLICY_LRV_V);
    rig_round(&g);
    rig_round(&g);
    CHECK(g.o.tris.e[0].flags & TP_TRI_VALID);
    CHECK_EQ(tp_node_tri_info(&g.o, 0, &info), TP_NODE_OK);
    CHECK_EQ(info.across[0], 11); /* side (2, 3) */
    CHECK_EQ(info.across[1], TP_TRI_NONE); /* side (1, 3) */
    CHECK_EQ(info.across[2], 12); /* side (1, 2) */
    r = ask(&g, 900, 0, 10, 1, TP_TRI_NONE, 0);
    CHECK_EQ(r.status, TP_REPLY_OK);
    CHECK_EQ(r.owner, 1);
    CHECK_EQ(r.seq, 0);
    CHECK_EQ(r.tri, 10);
    CHECK_EQ(r.next, 11); /* both never visited: the smallest id */
    CHECK_EQ(r.next_owner, 4);
    CHECK_EQ(r.side_a, 2);
    CHECK_EQ(r.side_b, 3);
    CHECK_EQ(r.apex, 4);
    tp_node_tri_info(&g.o, 0, &info);
    CHECK_EQ(info.visits, 1);
    CHECK_EQ(info.age, 1); /* stamped now - 1 - since: the request left last round */
    CHECK_EQ(info.edge_uses[0], 1);
    CHECK_EQ(info.edge_age[0], 0);
    CHECK_EQ(info.edge_uses[2], 0);
    CHECK_EQ(info.edge_age[2], TP_AGE_NEVER);
    CHECK_EQ(g.o.stats.decisions, 1);
    CHECK_EQ(g.o.stats.arrivals, 1);
    /* the reply goes before the owner's announce of the new state */
    {
        tp_msg m;
        CHECK(tm_out(&g.out, 0, &m) && m.type == TP_MSG_REPLY);
        CHECK(tm_find(&g.out, TP_MSG_OWNER, &m));
        CHECK_EQ(m.u.owner.rec[0].tri, 10);
        CHECK_EQ(m.u.owner.rec[0].visits, 1);
        CHECK_EQ(m.u.owner.rec[0].age, 1);
    }
}

/* A retried request (same seq) gets the same reply and changes nothing. */
static void test_retry_same_seq(void)
{
    rig g;
    tp_reply r1, r2, r3;
    int k;
    rig_init(&g, TP_POLICY_LRV_E);
    rig_round(&g);
    rig_round(&g);
    r1 = ask(&g, 900, 7, 10, 1, 11, 0);
    for (k = 0; k < 5; k++) {
        rig_round(&g);
        r2 = ask(&g, 900, 7, 10, 1, 11, (uint8_t)(k + 2));
        CHECK(memcmp(&r1, &r2, sizeof r1) == 0);
    }
    CHECK_EQ(g.o.tris.e[0].visits, 1);
    CHECK_EQ(r1.next, 12);                /* in from 11: the unused side is 12's */
    CHECK_EQ(g.o.own[0].edge[0].uses, 1); /* in from 11, once */
    CHECK_EQ(g.o.own[0].edge[2].uses, 1); /* out to 12, once */
    CHECK_EQ(g.o.stats.decisions, 1);
    CHECK_EQ(g.o.stats.req_replayed, 5);
    /* the next seq is a new decision: lrv-e takes the older side */
    r3 = ask(&g, 900, 8, 10, 0, TP_TRI_NONE, 0);
    CHECK_EQ(r3.next, 11);
    CHECK_EQ(g.o.stats.decisions, 2);
    CHECK_EQ(g.o.tris.e[0].visits, 1); /* no arrival in that request */
    /* the same seq for another triangle is not a retry */
    r3 = ask(&g, 900, 8, 11, 0, TP_TRI_NONE, 0);
    CHECK_EQ(r3.status, TP_REPLY_NOT_OWNER);
}

static void test_policies_read_neighbour_state(void)
{
    rig g;
    tp_reply r;
    /* lrv-v: the older visit wins; never is older than anything */
    rig_init(&g, TP_POLICY_LRV_V);
    g.age11 = 5;
    g.age12 = 10;
    rig_round(&g);
    rig_round(&g);
    r = ask(&g, 900, 0, 10, 1, TP_TRI_NONE, 0);
    CHECK_EQ(r.next, 12);
    g.age11 = TP_AGE_NEVER;
    rig_round(&g);
    r = ask(&g, 900, 1, 10, 0, TP_TRI_NONE, 0);
    CHECK_EQ(r.next, 11);
    /* a tie: the smallest id (a fresh owner: it has sent nobody to 11 yet,
     * whose prediction an older announcement would not undo) */
    rig_init(&g, TP_POLICY_LRV_V);
    g.age11 = g.age12 = 7;
    rig_round(&g);
    rig_round(&g);
    r = ask(&g, 900, 2, 10, 0, TP_TRI_NONE, 0);
    CHECK_EQ(r.next, 11);
    /* lfv-v: the fewer visits win, ties to the smallest id */
    rig_init(&g, TP_POLICY_LFV_V);
    g.vis11 = 3;
    g.vis12 = 2;
    rig_round(&g);
    rig_round(&g);
    CHECK_EQ(ask(&g, 900, 0, 10, 1, TP_TRI_NONE, 0).next, 12);
    g.vis12 = 3;
    rig_round(&g);
    CHECK_EQ(ask(&g, 900, 1, 10, 0, TP_TRI_NONE, 0).next, 11);
    /* across the count wrap: 65535 + 1 = 0 is more visits than 65535 */
    g.vis11 = 0;
    g.vis12 = 65535;
    rig_round(&g);
    CHECK_EQ(ask(&g, 900, 2, 10, 0, TP_TRI_NONE, 0).next, 12);
    /* lfv-e: its own edge copies */
    rig_init(&g, TP_POLICY_LFV_E);
    rig_round(&g);
    rig_round(&g);
    CHECK_EQ(ask(&g, 900, 0, 10, 1, TP_TRI_NONE, 0).next, 11);
    CHECK_EQ(ask(&g, 900, 1, 10, 0, TP_TRI_NONE, 0).next, 12);
    CHECK_EQ(ask(&g, 900, 2, 10, 0, TP_TRI_NONE, 0).next, 11);
    CHECK_EQ(ask(&g, 900, 3, 10, 1, 11, 0).next, 12); /* arrival from 11 counts on side 0 */
    CHECK_EQ(ask(&g, 900, 4, 10, 0, TP_TRI_NONE, 0).next, 12);
    /* rotor: cycles through the sorted candidates */
    rig_init(&g, TP_POLICY_ROTOR);
    rig_round(&g);
    rig_round(&g);
    CHECK_EQ(ask(&g, 900, 0, 10, 1, TP_TRI_NONE, 0).next, 11);
    CHECK_EQ(ask(&g, 900, 1, 10, 0, TP_TRI_NONE, 0).next, 12);
    CHECK_EQ(ask(&g, 900, 2, 10, 0, TP_TRI_NONE, 0).next, 11);
}

/* Several patrollers in one round: served in increasing patroller id,
 * each seeing the updates of the ones before. */
static void test_served_in_patroller_order(void)
{
    rig g;
    tp_msg m;
    tp_reply r905, r901, r903;
    rig_init(&g, TP_POLICY_LRV_E);
    rig_round(&g);
    rig_round(&g);
    tm_request(&g.b, 905, 1, 0, 10, 1, TP_TRI_NONE, 0);
    tm_request(&g.b, 901, 1, 0, 10, 1, TP_TRI_NONE, 0);
    tm_request(&g.b, 903, 1, 0, 10, 1, TP_TRI_NONE, 0);
    rig_round(&g);
    CHECK(rig_reply(&g, 901, &r901) && rig_reply(&g, 903, &r903) && rig_reply(&g, 905, &r905));
    CHECK_EQ(r901.next, 11); /* first: both unused, the smallest id */
    CHECK_EQ(r903.next, 12); /* second: side to 11 used this round */
    CHECK_EQ(r905.next, 11); /* third: both used in this round: a tie, the smallest id */
    CHECK(tm_out(&g.out, 0, &m) && m.u.reply.patroller == 901);
    CHECK(tm_out(&g.out, 1, &m) && m.u.reply.patroller == 903);
    CHECK(tm_out(&g.out, 2, &m) && m.u.reply.patroller == 905);
    CHECK_EQ(g.o.tris.e[0].visits, 3);
}

static void test_refusals(void)
{
    rig g;
    tp_reply r, kept;
    int i;
    rig_init(&g, TP_POLICY_LFV_E);
    rig_round(&g);
    rig_round(&g);
    /* not ours */
    r = ask(&g, 900, 0, 11, 1, TP_TRI_NONE, 0);
    CHECK_EQ(r.status, TP_REPLY_NOT_OWNER);
    CHECK_EQ(g.o.tris.e[0].visits, 0);
    /* decided, then the triangle loses corner 3: no longer VALID, but a
     * patroller in it is led out (across side (1, 2) to 12: 11 has 3 too,
     * but 4 still announces it, so the owner cannot tell) */
    kept = ask(&g, 901, 3, 10, 1, TP_TRI_NONE, 0);
    CHECK_EQ(kept.status, TP_REPLY_OK);
    g.mute3 = 1;
    for (i = 0; i < TP_DEFAULT_NBR_TIMEOUT; i++)
        rig_round(&g);
    CHECK(!(g.o.tris.e[0].flags & TP_TRI_VALID));
    r = ask(&g, 900, 1, 10, 1, TP_TRI_NONE, 0);
    CHECK_EQ(r.status, TP_REPLY_OK);
    CHECK_EQ(g.o.tris.e[0].visits, 2);
    /* ... and a retry of what was decided before still gets its answer */
    r = ask(&g, 901, 3, 10, 1, TP_TRI_NONE, 4);
    CHECK(memcmp(&r, &kept, sizeof r) == 0);
    CHECK_EQ(g.o.tris.e[0].visits, 2);
    /* both other corners silent: refused, nothing recorded */
    g.mute2 = 1;
    for (i = 0; i < TP_DEFAULT_NBR_TIMEOUT; i++)
        rig_round(&g);
    r = ask(&g, 902, 0, 10, 1, TP_TRI_NONE, 0);
    CHECK_EQ(r.status, TP_REPLY_NOT_ALIVE);
    CHECK_EQ(g.o.tris.e[0].visits, 2);
    CHECK_EQ(g.o.stats.req_refused, 2);
}

static void test_busy_when_cache_full(void)
{
    rig g;
    tp_reply r;
    tp_time t901 = 0;
    int p;
    rig_init(&g, TP_POLICY_LFV_E);
    rig_round(&g);
    rig_round(&g);
    for (p = 0; p < TP_CACHE_MAX; p++) {
        CHECK_EQ(ask(&g, (tp_robot_id)(900 + p), 0, 10, 1, TP_TRI_NONE, 0).status, TP_REPLY_OK);
        if (p == 1)
            t901 = g.o.now;
    }
    r = ask(&g, 950, 0, 10, 1, TP_TRI_NONE, 0);
    CHECK_EQ(r.status, TP_REPLY_BUSY);
    CHECK_EQ(g.o.tris.e[0].visits, TP_CACHE_MAX); /* the refused arrival is not counted */
    CHECK_EQ(g.o.stats.cache_busy, 1);
    /* a known patroller reuses its own entry (900's is now the youngest) */
    CHECK_EQ(ask(&g, 900, 1, 10, 0, TP_TRI_NONE, 0).status, TP_REPLY_OK);
    /* the oldest entry (901's) may be taken once it is cache_hold old */
    while (g.o.now != (tp_time)(t901 + TP_DEFAULT_CACHE_HOLD - 2))
        rig_round(&g);
    CHECK_EQ(ask(&g, 950, 0, 10, 1, TP_TRI_NONE, 0).status, TP_REPLY_BUSY); /* age hold-1 */
    CHECK_EQ(ask(&g, 950, 0, 10, 1, TP_TRI_NONE, 0).status, TP_REPLY_OK);   /* age hold */
    CHECK_EQ(g.o.stats.cache_evicted, 1);
    /* 900's entry is younger: its retry is still answered, not decided */
    CHECK_EQ(ask(&g, 900, 1, 10, 0, TP_TRI_NONE, 0).status, TP_REPLY_OK);
    CHECK_EQ(g.o.stats.req_replayed, 1);
    CHECK_EQ(g.o.tris.e[0].visits, TP_CACHE_MAX + 1);
}

static void test_no_exit(void)
{
    tp_node o;
    tp_node_cfg c;
    tp_outbox out;
    tm_inbox b;
    tp_msg m;
    int i;
    tp_node_cfg_default(&c, 1, TP_ROLE_MAPPING);
    tp_node_init(&o, &c);
    tp_node_add_owned_triangle(&o, 10, 1, 2, 3);
    for (i = 0; i < 3; i++) {
        tm_clear(&b);
        tm_beacon(&b, 2, 0, 0, 0);
        tm_beacon(&b, 3, 0, 0, 90);
        if (i == 2)
            tm_request(&b, 900, 1, 0, 10, 1, TP_TRI_NONE, 0);
        tp_node_step(&o, &b.in, &out);
    }
    CHECK(tm_find(&out, TP_MSG_REPLY, &m));
    CHECK_EQ(m.u.reply.status, TP_REPLY_NO_EXIT);
    CHECK_EQ(o.tris.e[0].visits, 1); /* it arrived: counted once */
    CHECK_EQ(o.stats.no_exit, 1);
    tm_clear(&b);
    tm_beacon(&b, 2, 0, 0, 0);
    tm_beacon(&b, 3, 0, 0, 90);
    tm_request(&b, 900, 1, 0, 10, 1, TP_TRI_NONE, 1); /* retried */
    tp_node_step(&o, &b.in, &out);
    CHECK(tm_find(&out, TP_MSG_REPLY, &m));
    CHECK_EQ(m.u.reply.status, TP_REPLY_NO_EXIT);
    CHECK_EQ(o.tris.e[0].visits, 1);
}

static void test_arrival_stamps(void)
{
    rig g;
    tp_tri_info info;
    rig_init(&g, TP_POLICY_LRV_E);
    rig_round(&g);
    rig_round(&g);
    ask(&g, 900, 0, 10, 1, 12, 5);
    tp_node_tri_info(&g.o, 0, &info);
    CHECK_EQ(info.age, 6);         /* arrived 5 rounds before it asked, 1 round ago */
    CHECK_EQ(info.edge_age[2], 6); /* side (1, 2) towards 12 */
    CHECK_EQ(info.edge_uses[2], 1);
    CHECK_EQ(info.edge_age[0], 0); /* and out again towards 11, now */
    /* from a triangle it does not know */
    ask(&g, 901, 0, 10, 1, 999, 0);
    CHECK_EQ(g.o.stats.arrival_unknown_from, 1);
    tp_node_tri_info(&g.o, 0, &info);
    CHECK_EQ(info.visits, 2);
    CHECK_EQ(info.age, 1);
    /* a late report (larger since) does not move the last visit back */
    ask(&g, 902, 0, 10, 1, TP_TRI_NONE, 50);
    tp_node_tri_info(&g.o, 0, &info);
    CHECK_EQ(info.age, 2);
    CHECK_EQ(info.visits, 3);
}

static void test_publication(void)
{
    rig g;
    tp_msg m;
    int r, announces = 0;
    rig_init(&g, TP_POLICY_LRV_E);
    rig_round(&g);
    rig_round(&g);
    for (r = 0; r < 3 * TP_DEFAULT_ANNOUNCE_PERIOD; r++) {
        rig_round(&g);
        announces += tm_find(&g.out, TP_MSG_OWNER, &m);
    }
    CHECK_EQ(announces, 3); /* once per period when nothing changes */
    ask(&g, 900, 0, 10, 1, TP_TRI_NONE, 0);
    CHECK(tm_find(&g.out, TP_MSG_OWNER, &m)); /* changed: now ... */
    rig_round(&g);
    CHECK(tm_find(&g.out, TP_MSG_OWNER, &m)); /* ... and once more */
    CHECK_EQ(m.u.owner.rec[0].age, 2);
    CHECK_EQ(m.u.owner.rec[0].visits, 1);
    CHECK_EQ(m.u.owner.ver, g.o.ver);
}

static void test_queue_and_budget(void)
{
    rig g;
    int p;
    rig_init(&g, TP_POLICY_LFV_E);
    rig_round(&g);
    rig_round(&g);
    for (p = 0; p < TP_REQ_PER_ROUND + 1; p++)
        tm_request(&g.b, (tp_robot_id)(900 + p), 1, 0, 10, 1, TP_TRI_NONE, 0);
    rig_round(&g);
    CHECK_EQ(g.o.stats.req_overflow, 1);
    CHECK_EQ(g.out.n_radio, TP_RADIO_TX_MAX);
    CHECK(g.o.stats.tx_deferred >= (uint32_t)(TP_REQ_PER_ROUND - TP_RADIO_TX_MAX));
    /* the cache holds TP_CACHE_MAX of them; the others were refused */
    CHECK_EQ(g.o.tris.e[0].visits, TP_CACHE_MAX);
}

/* A patroller sent into a learned triangle counts as a visit there at once
 * (tp_tri_predict_visit): a second patroller asking before the triangle's
 * owner announces the arrival goes elsewhere, as in the kernel. */
static void test_a_sent_patroller_counts_as_a_visit_at_once(void)
{
    rig g;
    int k;
    rig_init(&g, TP_POLICY_LRV_V);
    g.age11 = 9;
    g.age12 = 8;
    rig_round(&g);
    rig_round(&g);
    CHECK_EQ(ask(&g, 900, 0, 10, 1, TP_TRI_NONE, 0).next, 11); /* the older */
    /* the owner of 11 still announces the old visit: the prediction holds */
    CHECK_EQ(ask(&g, 901, 0, 10, 1, TP_TRI_NONE, 0).next, 12);
    k = tp_node_tri_find(&g.o, 11);
    CHECK(k >= 0 && (g.o.tris.e[k].flags & TP_TRI_AHEAD));
    /* the owner of 11 records the arrival: its newer word replaces ours */
    g.age11 = 0;
    rig_round(&g);
    CHECK(!(g.o.tris.e[k].flags & TP_TRI_AHEAD));
    CHECK_EQ(tp_age16(g.o.now, g.o.tris.e[k].stamp), 1);
    /* lfv-v: the count is predicted too, and never goes back */
    rig_init(&g, TP_POLICY_LFV_V);
    g.vis11 = 2;
    g.vis12 = 2;
    rig_round(&g);
    rig_round(&g);
    CHECK_EQ(ask(&g, 900, 0, 10, 1, TP_TRI_NONE, 0).next, 11);
    CHECK_EQ(ask(&g, 901, 0, 10, 1, TP_TRI_NONE, 0).next, 12);
    k = tp_node_tri_find(&g.o, 11);
    CHECK_EQ(g.o.tris.e[k].visits, 3);
    /* a prediction nobody confirms gives way after TP_AHEAD_MAX rounds */
    rig_init(&g, TP_POLICY_LRV_V);
    g.age11 = 9;
    g.age12 = 8;
    rig_round(&g);
    rig_round(&g);
    CHECK_EQ(ask(&g, 900, 0, 10, 1, TP_TRI_NONE, 0).next, 11);
    for (k = 0; k < (int)TP_AHEAD_MAX + 2; k++) {
        g.age11 = (uint16_t)(9 + k + 1);
        g.age12 = (uint16_t)(8 + k + 1);
        rig_round(&g);
    }
    k = tp_node_tri_find(&g.o, 11);
    CHECK(!(g.o.tris.e[k].flags & TP_TRI_AHEAD));
}

int main(void)
{
    RUN(test_decision_and_arrival);
    RUN(test_retry_same_seq);
    RUN(test_policies_read_neighbour_state);
    RUN(test_served_in_patroller_order);
    RUN(test_refusals);
    RUN(test_busy_when_cache_full);
    RUN(test_no_exit);
    RUN(test_arrival_stamps);
    RUN(test_publication);
    RUN(test_queue_and_budget);
    RUN(test_a_sent_patroller_counts_as_a_visit_at_once);
    return check_report("test_patrol");
}
