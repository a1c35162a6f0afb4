/* test_patroller.c - the patroller's side: locating itself from the three
 * robots it hears, request, lost reply (timeout, resend with the same
 * seq), give-up, refusals, moving (the outbox's move), reporting the arrival. */
#include <stdio.h>

#include "check.h"
#include "tpmsg.h"

#define P 900

typedef struct prig {
    tp_node p;
    tp_outbox out;
    tm_inbox b;
    int heard[8];          /* which of robots 1..7 it hears */
    tp_bearing bearing[8];
    int moves;             /* moves the outbox asked for */
    tp_move last_move;
} prig;


static void prig_init(prig *g)
{
    tp_node_cfg c;
    memset(g, 0, sizeof *g);
    tp_node_cfg_default(&c, P, TP_ROLE_PATROLLER);
    tp_node_init(&g->p, &c);
    tm_clear(&g->b);
    /* it stands in T10 = (1, 2, 3), owned by 1 */
    g->heard[1] = g->heard[2] = g->heard[3] = 1;
    g->bearing[1] = 0;
    g->bearing[2] = 85;
    g->bearing[3] = 170;
}

/* One round: beacons of the robots heard, announces of T10 (by 1) and of
 * T11 = (2, 3, 4) (by 4), plus what the test queued. */
static void prig_round(prig *g, int moved)
{
    int i;
    for (i = 1; i < 8; i++)
        if (g->heard[i])
            tm_beacon(&g->b, (tp_robot_id)i, 0, 1, g->bearing[i]);
    if (g->heard[1])
        tm_owner(&g->b, 1, 1, 10, 2, 3, TP_AGE_NEVER, 0);
    if (g->heard[4])
        tm_owner(&g->b, 4, 1, 11, 2, 3, TP_AGE_NEVER, 0);
    g->b.in.moved = (uint8_t)moved;
    tp_node_step(&g->p, &g->b.in, &g->out);
    if (g->out.has_move) { /* what the robot loop hands to the motion driver */
        g->moves++;
        g->last_move = g->out.move;
    }
    tm_clear(&g->b);
}

static int sent_request(const prig *g, tp_request *q)
{
    tp_msg m;
    if (!tm_find(&g->out, TP_MSG_REQUEST, &m))
        return 0;
    *q = m.u.request;
    return 1;
}

static tp_reply ok_reply(uint8_t seq)
{
    tp_reply r;
    r.owner = 1;
    r.patroller = P;
    r.seq = seq;
    r.status = TP_REPLY_OK;
    r.tri = 10;
    r.next = 11;
    r.next_owner = 4;
    r.side_a = 2;
    r.side_b = 3;
    r.apex = 4;
    return r;
}

static void test_bearings_surround(void)
{
    CHECK(tp_bearings_surround(0, 85, 170));
    CHECK(tp_bearings_surround(170, 0, 85));
    CHECK(tp_bearings_surround(250, 90, 170));
    CHECK(!tp_bearings_surround(0, 10, 20));
    CHECK(!tp_bearings_surround(200, 250, 10));
    CHECK(tp_bearings_surround(0, 128, 200));  /* on a side: still inside */
    CHECK(!tp_bearings_surround(0, 129, 200)); /* a gap of more than half a turn */
}

static void test_locate_and_request(void)
{
    prig g;
    tp_request q;
    prig_init(&g);
    prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.patroller, P);
    CHECK_EQ(q.owner, 1);
    CHECK_EQ(q.tri, 10);
    CHECK_EQ(q.seq, 0);
    CHECK_EQ(q.arrived, 1); /* the start counts as an arrival */
    CHECK_EQ(q.from, TP_TRI_NONE);
    CHECK_EQ(g.p.pat.state, TP_PAT_WAIT_REPLY);
}

static void test_lost_reply_resend_then_give_up(void)
{
    prig g;
    tp_request q, first;
    int r, sends = 1;
    prig_init(&g);
    prig_round(&g, 0);
    CHECK(sent_request(&g, &first));
    for (r = 0; r < TP_DEFAULT_REPLY_TIMEOUT * (TP_DEFAULT_MAX_RETRIES + 1); r++) {
        prig_round(&g, 0);
        if (sent_request(&g, &q)) {
            sends++;
            CHECK_EQ(q.seq, first.seq); /* the same request: same seq, same triangle */
            CHECK_EQ(q.tri, first.tri);
            CHECK_EQ(q.arrived, 1);
            CHECK_EQ(q.since, (uint8_t)(first.since + r + 1));
            CHECK_EQ((r + 1) % TP_DEFAULT_REPLY_TIMEOUT, 0);
        }
    }
    CHECK_EQ(sends, 1 + TP_DEFAULT_MAX_RETRIES);
    CHECK_EQ(g.p.stats.pat_retries, TP_DEFAULT_MAX_RETRIES);
    CHECK_EQ(g.p.stats.pat_give_ups, 1);
    CHECK_EQ(g.p.pat.state, TP_PAT_LOCATE);
    /* it locates again and asks again, still with the same seq */
    prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.seq, first.seq);
}

static void test_reply_move_arrival(void)
{
    prig g;
    tp_request q;
    tp_reply r = ok_reply(0);
    int k;
    prig_init(&g);
    prig_round(&g, 0);
    /* stale replies are ignored: another seq, another owner, another triangle */
    r.seq = 5;
    tm_reply(&g.b, &r);
    r = ok_reply(0);
    r.owner = 2;
    r.next_owner = 2;
    tm_reply(&g.b, &r);
    r = ok_reply(0);
    r.tri = 12;
    tm_reply(&g.b, &r);
    r = ok_reply(0);
    r.patroller = P + 1;
    tm_reply(&g.b, &r);
    prig_round(&g, 0);
    CHECK_EQ(g.p.stats.ignore[TP_IGN_STALE_REPLY], 3);
    CHECK_EQ(g.p.stats.ignore[TP_IGN_NOT_FOR_US], 1);
    CHECK_EQ(g.p.pat.state, TP_PAT_WAIT_REPLY);
    /* the real one */
    r = ok_reply(0);
    tm_reply(&g.b, &r);
    prig_round(&g, 0);
    CHECK_EQ(g.out.has_move, 1);
    CHECK_EQ(g.out.move.from, 10);
    CHECK_EQ(g.out.move.to, 11);
    CHECK_EQ(g.out.move.side_a, 2);
    CHECK_EQ(g.out.move.side_b, 3);
    CHECK_EQ(g.out.move.apex, 4);
    CHECK_EQ(g.out.move.owner, 4);
    CHECK_EQ(g.moves, 1);
    CHECK(memcmp(&g.last_move, &g.out.move, sizeof g.last_move) == 0);
    CHECK_EQ(g.p.pat.state, TP_PAT_MOVING);
    /* the same reply again (a replay) changes nothing */
    tm_reply(&g.b, &r);
    prig_round(&g, 0);
    CHECK_EQ(g.moves, 1);
    CHECK_EQ(g.out.has_move, 0);
    CHECK(!sent_request(&g, &q));
    /* moving: silent on the radio */
    for (k = 0; k < 5; k++) {
        prig_round(&g, 0);
        CHECK_EQ(g.out.n_radio, 0);
    }
    /* arrived; it hears 2 and 3 but not yet 4 (still 1, too) */
    prig_round(&g, 1);
    CHECK(!sent_request(&g, &q));
    CHECK_EQ(g.p.pat.state, TP_PAT_LOCATE);
    prig_round(&g, 0);
    CHECK(!sent_request(&g, &q));
    g.heard[4] = 1;
    g.bearing[4] = 128;
    prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.tri, 11);
    CHECK_EQ(q.owner, 4);
    CHECK_EQ(q.seq, 1);
    CHECK_EQ(q.arrived, 1);
    CHECK_EQ(q.from, 10);
    CHECK_EQ(q.since, 2); /* moved two rounds ago */
}

/* The corners of the new triangle are not heard in time: it trusts the
 * reply after locate_wait rounds. */
static void test_locate_wait(void)
{
    prig g;
    tp_request q;
    tp_reply r = ok_reply(0);
    int k;
    prig_init(&g);
    prig_round(&g, 0);
    tm_reply(&g.b, &r);
    prig_round(&g, 0);
    prig_round(&g, 1);
    for (k = 0; k < TP_DEFAULT_LOCATE_WAIT; k++) {
        CHECK(!sent_request(&g, &q));
        prig_round(&g, 0);
    }
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.tri, 11);
    CHECK_EQ(q.owner, 4);
}

/* The events a patroller reports (the astray ones, for the test below). */
static tp_event astray_ev[4];
static int astray_n;

static void astray_sink(void *ctx, const tp_event *e)
{
    (void)ctx;
    if (e->kind == TP_EV_ASTRAY && astray_n < 4)
        astray_ev[astray_n++] = *e;
}

/* The platform says the move ended elsewhere (or was given up): the
 * patroller trusts neither the triangle it was sent to nor the one it
 * left, but the bearings: it asks the owner of the triangle its corners
 * surround it in, with the arrival still to record, and reports the event. */
static void test_move_ended_elsewhere(void)
{
    static const uint8_t how[2] = {TP_MOVED_ELSEWHERE, TP_MOVED_GAVE_UP};
    int k;
    for (k = 0; k < 2; k++) {
        prig g;
        tp_request q;
        tp_reply r = ok_reply(0);
        prig_init(&g);
        g.p.cfg.events.event = astray_sink;
        astray_n = 0;
        g.heard[4] = 1;
        g.bearing[4] = 128; /* T10's corners surround it, T11's do not */
        prig_round(&g, 0);
        tm_reply(&g.b, &r);
        prig_round(&g, 0);
        CHECK_EQ(g.p.pat.state, TP_PAT_MOVING);
        /* bearings of the robot back in T10 */
        prig_round(&g, how[k]);
        CHECK_EQ(astray_n, 1);
        CHECK_EQ(astray_ev[0].arg, how[k]);
        CHECK_EQ(astray_ev[0].tri, 10);
        CHECK_EQ(astray_ev[0].tri2, 11);
        CHECK_EQ(astray_ev[0].robot, 4);
        CHECK(sent_request(&g, &q));
        CHECK_EQ(q.tri, 10);
        CHECK_EQ(q.owner, 1);
        CHECK_EQ(q.seq, 1);
        CHECK_EQ(q.arrived, 1);
        CHECK_EQ(q.from, TP_TRI_NONE); /* it never left */
        CHECK_EQ(g.p.pat.has_expect, 0);
    }
    {   /* bearings of a robot in T11 after all, though not where the
         * platform meant it to stop: it asks T11's owner, from T10 */
        prig g;
        tp_request q;
        tp_reply r = ok_reply(0);
        prig_init(&g);
        g.heard[4] = 1;
        g.bearing[4] = 128;
        prig_round(&g, 0);
        tm_reply(&g.b, &r);
        prig_round(&g, 0);
        g.bearing[2] = 0;
        g.bearing[3] = 85;
        g.bearing[4] = 170;
        g.bearing[1] = 40;
        prig_round(&g, 0); /* the new bearings heard once, still moving */
        prig_round(&g, TP_MOVED_ELSEWHERE);
        CHECK(sent_request(&g, &q));
        CHECK_EQ(q.tri, 11);
        CHECK_EQ(q.owner, 4);
        CHECK_EQ(q.from, 10);
        CHECK_EQ(q.arrived, 1);
    }
    {   /* any other value than NONE, ELSEWHERE, GAVE_UP: there */
        prig g;
        tp_reply r = ok_reply(0);
        prig_init(&g);
        prig_round(&g, 0);
        tm_reply(&g.b, &r);
        prig_round(&g, 0);
        prig_round(&g, 9);
        CHECK_EQ(g.p.pat.has_expect, 1);
        CHECK_EQ(g.p.pat.expect, 11);
    }
}

static void test_refusals(void)
{
    prig g;
    tp_request q;
    tp_reply r = ok_reply(0);
    int k;
    /* NO_EXIT: the arrival is recorded; after the back-off a new request
     * without it */
    prig_init(&g);
    prig_round(&g, 0);
    r.status = TP_REPLY_NO_EXIT;
    tm_reply(&g.b, &r);
    prig_round(&g, 0);
    CHECK_EQ(g.p.pat.state, TP_PAT_BACKOFF);
    for (k = 1; k < TP_DEFAULT_BACKOFF; k++) {
        prig_round(&g, 0);
        CHECK(!sent_request(&g, &q));
    }
    prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.seq, 1);
    CHECK_EQ(q.arrived, 0);
    /* BUSY: nothing recorded, so the arrival is still reported */
    r = ok_reply(1);
    r.status = TP_REPLY_BUSY;
    prig_init(&g);
    prig_round(&g, 0);
    r.seq = 0;
    tm_reply(&g.b, &r);
    prig_round(&g, 0);
    for (k = 0; k < TP_DEFAULT_BACKOFF; k++)
        prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.seq, 0); /* nothing was decided: the same seq */
    CHECK_EQ(q.arrived, 1);
    /* NOT_OWNER: locate afresh, arrival still pending */
    prig_init(&g);
    prig_round(&g, 0);
    r = ok_reply(0);
    r.status = TP_REPLY_NOT_OWNER;
    tm_reply(&g.b, &r);
    prig_round(&g, 0);
    CHECK_EQ(g.p.pat.state, TP_PAT_LOCATE);
    prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.seq, 0);
    CHECK_EQ(q.arrived, 1);
    CHECK_EQ(g.p.stats.pat_refusals, 1);
    /* a refusal, then an acceptance of the same seq (a copy in flight): it
     * acts on the acceptance, once */
    r = ok_reply(0);
    tm_reply(&g.b, &r);
    prig_round(&g, 0);
    CHECK_EQ(g.p.pat.state, TP_PAT_MOVING);
    CHECK_EQ(g.p.pat.seq, 1);
    CHECK_EQ(g.moves, 1);
}

/* Four robots heard, two triangles announced: the bearings decide. */
static void test_locate_by_bearings(void)
{
    prig g;
    tp_request q;
    tp_robot_id owner;
    prig_init(&g);
    g.heard[4] = 1;
    /* it stands in T10 = (1, 2, 3): 1, 2, 3 around it, 4 beyond side 2-3 */
    g.bearing[1] = 0;
    g.bearing[2] = 100;
    g.bearing[3] = 160;
    g.bearing[4] = 130;
    prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.tri, 10);
    /* the other way round: in T11 = (2, 3, 4) */
    prig_init(&g);
    g.heard[4] = 1;
    g.bearing[4] = 0;
    g.bearing[2] = 100;
    g.bearing[3] = 160;
    g.bearing[1] = 130; /* beyond side 2-3 */
    prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.tri, 11);
    CHECK_EQ(tp_node_locate(&g.p, &owner), 11);
    CHECK_EQ(owner, 4);
    /* nothing surrounds it: the smallest id of the triangles it hears */
    prig_init(&g);
    g.heard[4] = 1;
    g.bearing[1] = g.bearing[2] = g.bearing[3] = g.bearing[4] = 7;
    prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.tri, 10);
    /* only two corners heard: nowhere */
    prig_init(&g);
    g.heard[3] = 0;
    prig_round(&g, 0);
    CHECK(!sent_request(&g, &q));
    CHECK_EQ(tp_node_locate(&g.p, &owner), TP_TRI_NONE);
}

/* Placed by the deployment (tp_node_place_patroller): it asks about the
 * triangle it was put in, not the one bearings would suggest. */
static void test_placed_patroller(void)
{
    prig g;
    tp_request q;
    tp_node mapping;
    tp_node_cfg c;
    prig_init(&g);
    g.heard[4] = 1; /* it hears T10's and T11's corners; bearings point at T10 */
    g.bearing[4] = 40;
    CHECK_EQ(tp_node_place_patroller(&g.p, 11, 4, 4, 2, 3), TP_NODE_OK);
    prig_round(&g, 0);
    CHECK(sent_request(&g, &q));
    CHECK_EQ(q.tri, 11);
    CHECK_EQ(q.owner, 4);
    CHECK_EQ(q.arrived, 1); /* the start counts as an arrival */
    CHECK_EQ(q.from, TP_TRI_NONE);
    CHECK_EQ(tp_node_place_patroller(&g.p, 0x1000000u, 4, 4, 2, 3), TP_NODE_EINVAL);
    tp_node_cfg_default(&c, 7, TP_ROLE_MAPPING);
    tp_node_init(&mapping, &c);
    CHECK_EQ(tp_node_place_patroller(&mapping, 11, 4, 4, 2, 3), TP_NODE_EROLE);
}

int main(void)
{
    RUN(test_bearings_surround);
    RUN(test_locate_and_request);
    RUN(test_lost_reply_resend_then_give_up);
    RUN(test_reply_move_arrival);
    RUN(test_locate_wait);
    RUN(test_move_ended_elsewhere);
    RUN(test_refusals);
    RUN(test_locate_by_bearings);
    RUN(test_placed_patroller);
    return check_report("test_patroller");
}
