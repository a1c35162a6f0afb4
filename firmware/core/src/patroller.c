/* patroller.c - the patrolling robot's side (see tripatrol/patroller.h). */
#include "tripatrol/patroller.h"

void tp_patroller_init(tp_patroller *p)
{
    int i;
    p->cur = p->from = p->expect = TP_TRI_NONE;
    p->cur_owner = p->expect_owner = TP_ROBOT_NONE;
    for (i = 0; i < 3; i++)
        p->expect_v[i] = TP_ROBOT_NONE;
    p->move.from = p->move.to = TP_TRI_NONE;
    p->move.side_a = p->move.side_b = p->move.apex = p->move.owner = TP_ROBOT_NONE;
    p->state = TP_PAT_LOCATE;
    p->seq = 0;
    p->arrived = 1; /* the start counts as an arrival */
    p->since = 0;
    p->wait = 0;
    p->tries = 0;
    p->has_expect = 0;
    p->last_status = 0;
}

int tp_bearings_surround(tp_bearing a, tp_bearing b, tp_bearing c)
{
    tp_bearing t;
    if (a > b) {
        t = a;
        a = b;
        b = t;
    }
    if (b > c) {
        t = b;
        b = c;
        c = t;
    }
    if (a > b) {
        t = a;
        a = b;
        b = t;
    }
    /* gaps between consecutive bearings around the circle */
    return (b - a) <= 128 && (c - b) <= 128 && (256 - (c - a)) <= 128;
}

/* Is `id` heard (alive, and within the last max_age rounds)? */
static int ptl_heard(const tp_nbr_table *nb, tp_time now, tp_robot_id id, uint16_t max_age,
                     tp_bearing *bearing)
{
    const int i = tp_nbr_find(nb, id);
    if (i < 0 || !tp_nbr_slot_alive(nb, i) || tp_age16(now, nb->e[i].last) > max_age)
        return 0;
    *bearing = nb->e[i].bearing;
    return 1;
}

tp_tri_id tp_patroller_locate(const tp_patroller *p, const tp_tri_table *t, const tp_nbr_table *nb,
                              tp_time now, tp_robot_id *owner)
{
    const uint16_t any = 0xFFFFu;
    int j, best_in = -1, best_any = -1;
    tp_bearing b0, b1, b2;

    if (p->has_expect) {
        /* After a move: the triangle the owner sent us to, once its three
         * corners are heard (the old ones are still in the table). */
        if (ptl_heard(nb, now, p->expect_v[0], any, &b0) &&
            ptl_heard(nb, now, p->expect_v[1], any, &b1) &&
            ptl_heard(nb, now, p->expect_v[2], any, &b2)) {
            *owner = p->expect_owner;
            return p->expect;
        }
        return TP_TRI_NONE;
    }
    /* From the announced triangles whose corners were heard in the last
     * TP_LOCATE_FRESH rounds (robots left behind fade from the table more
     * slowly): the one we believe we are in, else the one the bearings put
     * us in, else the smallest id. */
    for (j = 0; j < t->n; j++) {
        const tp_tri *e = &t->e[j];
        if (!(e->flags & TP_TRI_VALID) || !ptl_heard(nb, now, e->v[0], TP_LOCATE_FRESH, &b0) ||
            !ptl_heard(nb, now, e->v[1], TP_LOCATE_FRESH, &b1) ||
            !ptl_heard(nb, now, e->v[2], TP_LOCATE_FRESH, &b2))
            continue;
        if (t->id[j] == p->cur) {
            best_in = j;
            break;
        }
        if (tp_bearings_surround(b0, b1, b2) && (best_in < 0 || t->id[j] < t->id[best_in]))
            best_in = j;
        if (best_any < 0 || t->id[j] < t->id[best_any])
            best_any = j;
    }
    j = best_in >= 0 ? best_in : best_any;
    if (j < 0)
        return TP_TRI_NONE;
    *owner = t->e[j].v[0];
    return t->id[j];
}

int tp_patroller_match(const tp_patrol_walk *w, const tp_reply *r)
{
    const tp_patroller *p = w->pat;
    return w->cfg->role == TP_ROLE_PATROLLER && p->state == TP_PAT_WAIT_REPLY &&
           r->patroller == w->cfg->id && r->seq == p->seq && r->tri == p->cur &&
           r->owner == p->cur_owner;
}

static void ptl_send_request(tp_patrol_walk *w)
{
    tp_patroller *p = w->pat;
    tp_msg m;
    tp_request *q = &m.u.request;
    m.type = TP_MSG_REQUEST;
    q->patroller = w->cfg->id;
    q->owner = p->cur_owner;
    q->seq = p->seq;
    q->tri = p->cur;
    q->arrived = p->arrived;
    q->from = (p->arrived && p->from != p->cur) ? p->from : TP_TRI_NONE;
    q->since = p->arrived ? p->since : 0;
    if (tp_io_send(w->io, &m))
        w->io->stats->pat_requests++;
    p->wait = 0;
}

/* LOCATE: ask as soon as the triangle is known. */
static void ptl_locate(tp_patrol_walk *w)
{
    tp_patroller *p = w->pat;
    tp_robot_id owner = TP_ROBOT_NONE;
    tp_tri_id t = tp_patroller_locate(w->pat, w->tris, w->nbrs, w->io->now, &owner);
    if (t == TP_TRI_NONE && p->has_expect && p->wait >= w->cfg->locate_wait) {
        t = p->expect; /* corners not heard in time: trust the reply */
        owner = p->expect_owner;
    }
    if (t == TP_TRI_NONE || owner == TP_ROBOT_NONE || owner == w->cfg->id) {
        p->wait = tp_sat_inc8(p->wait);
        return;
    }
    p->cur = t;
    p->cur_owner = owner;
    p->state = TP_PAT_WAIT_REPLY;
    p->tries = 0;
    ptl_send_request(w);
}

static void ptl_on_reply(tp_patrol_walk *w, const tp_reply *r)
{
    tp_patroller *p = w->pat;
    p->last_status = r->status;
    p->tries = 0;
    p->wait = 0;
    /* The seq moves on only past a decision (OK, NO_EXIT: the owner
     * recorded the arrival and caches its answer).  After a refusal nothing
     * was recorded, and a copy of the same request still in flight may yet
     * be accepted: asking again with the same seq then gets that answer
     * instead of a second decision. */
    if (r->status == TP_REPLY_OK || r->status == TP_REPLY_NO_EXIT)
        p->seq++;
    switch (r->status) {
    case TP_REPLY_OK:
        p->arrived = 0;
        p->move.from = p->cur;
        p->move.to = r->next;
        p->move.side_a = r->side_a;
        p->move.side_b = r->side_b;
        p->move.apex = r->apex;
        p->move.owner = r->next_owner;
        p->state = TP_PAT_MOVING;
        w->io->out->has_move = 1;
        w->io->out->move = p->move;
        w->io->stats->pat_moves++;
        tp_io_event(w->io, TP_EV_MOVE, 0, r->owner, p->cur, r->next);
        break;
    case TP_REPLY_NO_EXIT: /* arrival recorded; nowhere to go yet */
        p->arrived = 0;
        p->state = TP_PAT_BACKOFF;
        w->io->stats->pat_refusals++;
        break;
    case TP_REPLY_BUSY:      /* nothing recorded: ask again later */
    case TP_REPLY_NOT_ALIVE: /* we are in it, but it lacks a corner now */
        p->state = TP_PAT_BACKOFF;
        w->io->stats->pat_refusals++;
        break;
    default: /* NOT_OWNER: where are we? */
        p->state = TP_PAT_LOCATE;
        p->has_expect = 0;
        w->io->stats->pat_refusals++;
        break;
    }
}

void tp_patroller_round(tp_patrol_walk *w, const tp_reply *reply, int moved)
{
    tp_patroller *p = w->pat;
    p->since = tp_sat_inc8(p->since);
    switch (p->state) {
    case TP_PAT_MOVING:
        if (!moved) {
            p->wait = tp_sat_inc8(p->wait);
            return;
        }
        p->arrived = 1;
        p->since = 0;
        p->from = p->move.from;
        if (moved == TP_MOVED_ELSEWHERE || moved == TP_MOVED_GAVE_UP) {
            /* not where the reply sent it: the bearings must say where
             * (neither `to` nor the triangle it left is presumed) */
            tp_io_event(w->io, TP_EV_ASTRAY, (uint8_t)moved, p->move.owner, p->move.from,
                        p->move.to);
            p->has_expect = 0;
            p->cur = TP_TRI_NONE;
            p->state = TP_PAT_LOCATE;
            p->wait = 0;
            ptl_locate(w);
            return;
        }
        p->has_expect = 1;
        p->expect = p->move.to;
        p->expect_owner = p->move.owner;
        p->expect_v[0] = p->move.side_a;
        p->expect_v[1] = p->move.side_b;
        p->expect_v[2] = p->move.apex;
        p->state = TP_PAT_LOCATE;
        p->wait = 0;
        ptl_locate(w);
        return;
    case TP_PAT_BACKOFF:
        p->wait = tp_sat_inc8(p->wait);
        if (p->wait < w->cfg->backoff)
            return;
        p->state = TP_PAT_LOCATE;
        p->wait = 0;
        ptl_locate(w);
        return;
    case TP_PAT_WAIT_REPLY:
        if (reply != NULL) {
            ptl_on_reply(w, reply);
            return;
        }
        p->wait = tp_sat_inc8(p->wait);
        if (p->wait < w->cfg->reply_timeout)
            return;
        if (p->tries < w->cfg->max_retries) {
            p->tries++;
            w->io->stats->pat_retries++;
            ptl_send_request(w); /* same seq: answered, not decided, again */
            return;
        }
        /* given up on that owner: locate afresh (keeping the seq) */
        w->io->stats->pat_give_ups++;
        tp_io_event(w->io, TP_EV_GIVE_UP, 0, p->cur_owner, p->cur, TP_TRI_NONE);
        p->state = TP_PAT_LOCATE;
        p->has_expect = 0;
        p->wait = 0;
        p->tries = 0;
        return;
    default: /* TP_PAT_LOCATE */
        ptl_locate(w);
        return;
    }
}
