/* patrol.c - the owner's side of patrolling (see tripatrol/patrol.h). */
#include "tripatrol/patrol.h"

#include "tripatrol/policy.h"

/* One candidate of a decision. */
typedef struct patrol_cand {
    tp_tri_id id;
    uint8_t slot, side;
} patrol_cand;

/* The counter a keyed policy reads for candidate c of owned slot k, as a
 * tp_counter ordered like the unbounded one (policy.h). */
static tp_counter patrol_counter(const tp_patrol *pa, int k, tp_policy p, const patrol_cand *c,
                                 uint16_t count_ref)
{
    if (tp_policy_on_edges(p)) {
        const tp_owned *o = &pa->own[k];
        const tp_edge *e = &o->edge[c->side];
        return tp_counter_from16((o->never >> c->side) & 1u, tp_age16(pa->io->now, e->stamp),
                                 TP_AGE_CAP, e->uses, count_ref);
    } else {
        const tp_tri *r = &pa->tris->e[c->slot];
        return tp_counter_from16((r->flags & TP_TRI_NEVER) != 0, tp_age16(pa->io->now, r->stamp),
                                 TP_AGE_CAP, r->visits, count_ref);
    }
}

void tp_patrol_decide(tp_patrol *pa, int k, tp_decision *d)
{
    patrol_cand c[3];
    const tp_policy p = (tp_policy)pa->cfg->policy;
    int nc = 0, s, i, j, pick;

    for (s = 0; s < 3; s++) {
        const int slot = tp_tri_across(pa->tris, k, s);
        if (slot < 0)
            continue;
        /* insert in increasing triangle id */
        for (j = nc; j > 0 && c[j - 1].id > pa->tris->id[slot]; j--)
            c[j] = c[j - 1];
        c[j].id = pa->tris->id[slot];
        c[j].slot = (uint8_t)slot;
        c[j].side = (uint8_t)s;
        nc++;
    }
    d->n_cand = (uint8_t)nc;
    for (i = 0; i < 3; i++)
        d->cand[i] = i < nc ? c[i].id : TP_TRI_NONE;
    if (nc == 0) {
        d->status = TP_REPLY_NO_EXIT;
        d->side = 0;
        d->next = TP_TRI_NONE;
        d->next_owner = d->side_a = d->side_b = d->apex = TP_ROBOT_NONE;
        return;
    }

    if (p == TP_POLICY_ROTOR) {
        uint32_t rotor = pa->own[k].rotor;
        pick = (int)tp_rotor_next(&rotor, (uint32_t)nc);
        pa->own[k].rotor = (uint8_t)rotor;
    } else if (p == TP_POLICY_RANDOM) {
        pick = (int)tp_rng_index(pa->rng, (uint32_t)nc);
    } else {
        /* counts are compared relative to the first candidate's */
        const uint16_t ref =
            tp_policy_on_edges(p) ? pa->own[k].edge[c[0].side].uses : pa->tris->e[c[0].slot].visits;
        tp_choice ch;
        tp_choice_init(&ch);
        for (i = 0; i < nc; i++) {
            const tp_counter cnt = patrol_counter(pa, k, p, &c[i], ref);
            tp_choice_offer(&ch, (uint32_t)i, tp_policy_key(p, &cnt));
        }
        pick = (int)ch.index;
    }

    {
        const tp_tri *t = &pa->tris->e[k];
        const tp_tri *w = &pa->tris->e[c[pick].slot];
        tp_robot_id x, y;
        tp_tri_side(t, c[pick].side, &x, &y);
        d->status = TP_REPLY_OK;
        d->side = c[pick].side;
        d->next = pa->tris->id[c[pick].slot];
        d->next_owner = w->v[0];
        d->side_a = x < y ? x : y;
        d->side_b = x < y ? y : x;
        d->apex = TP_ROBOT_NONE;
        for (i = 0; i < 3; i++)
            if (w->v[i] != x && w->v[i] != y)
                d->apex = w->v[i];
    }
}

/* Stamp a time, keeping the later one (two arrivals reported out of order). */
static void patrol_stamp(tp_time *stamp, int never, tp_time t)
{
    if (never || tp_serial16(t, *stamp) > 0)
        *stamp = t;
}

void tp_patrol_arrival(tp_patrol *pa, int k, tp_tri_id from, uint8_t since)
{
    tp_tri *t = &pa->tris->e[k];
    tp_owned *o = &pa->own[k];
    const tp_time at = (tp_time)(pa->io->now - 1u - since);
    patrol_stamp(&t->stamp, (t->flags & TP_TRI_NEVER) != 0, at);
    t->flags &= (uint8_t)~TP_TRI_NEVER;
    t->visits++;
    if (from != TP_TRI_NONE) {
        const int j = tp_tri_find(pa->tris, from);
        const int s = (j >= 0 && j != k) ? tp_tri_shared_side(t, &pa->tris->e[j]) : -1;
        if (s >= 0) {
            patrol_stamp(&o->edge[s].stamp, (o->never >> s) & 1u, at);
            o->never &= (uint8_t) ~(1u << s);
            o->edge[s].uses++;
        } else {
            pa->io->stats->arrival_unknown_from++;
        }
    }
    o->pub = pa->cfg->publish_repeat;
    pa->sched->pub_pending = 1;
    pa->io->stats->arrivals++;
}

/* The cache entry of patroller p (*found: it answers retries), else the
 * entry to use for it: a free or expired one, else the oldest entry of
 * another patroller older than cache_hold; NULL when all are younger. */
static tp_cache *patrol_cache_slot(tp_patrol *pa, tp_robot_id p, int *found)
{
    tp_cache *free_slot = NULL, *oldest = NULL;
    uint16_t oldest_age = 0;
    int i;
    for (i = 0; i < TP_CACHE_MAX; i++) {
        tp_cache *c = &pa->cache[i];
        const uint16_t age = tp_age16(pa->io->now, c->stamp);
        const int live = c->used && age < pa->cfg->cache_ttl;
        if (c->used && c->patroller == p) {
            *found = live;
            return c;
        }
        if (!live) {
            if (free_slot == NULL)
                free_slot = c;
        } else if (age >= pa->cfg->cache_hold && (oldest == NULL || age > oldest_age)) {
            oldest = c;
            oldest_age = age;
        }
    }
    *found = 0;
    if (free_slot == NULL && oldest != NULL)
        pa->io->stats->cache_evicted++;
    return free_slot != NULL ? free_slot : oldest;
}

static void patrol_reply_from_cache(const tp_cache *c, tp_reply *r)
{
    r->status = c->status;
    r->next = c->next;
    r->next_owner = c->next_owner;
    r->side_a = c->side_a;
    r->side_b = c->side_b;
    r->apex = c->apex;
}

void tp_patrol_serve(tp_patrol *pa, const tp_request *q)
{
    tp_msg m;
    tp_reply *r = &m.u.reply;
    tp_cache *c;
    tp_decision d;
    int k, found;

    m.type = TP_MSG_REPLY;
    r->owner = pa->cfg->id;
    r->patroller = q->patroller;
    r->seq = q->seq;
    r->tri = q->tri;
    r->next = TP_TRI_NONE;
    r->next_owner = r->side_a = r->side_b = r->apex = TP_ROBOT_NONE;

    k = tp_tri_find(pa->tris, q->tri);
    if (k < 0 || k >= pa->tris->n_owned) {
        r->status = TP_REPLY_NOT_OWNER;
    } else {
        c = patrol_cache_slot(pa, q->patroller, &found);
        if (c != NULL && found && c->seq == q->seq && c->tri == q->tri) {
            /* a retry: the same answer, nothing counted again (even if the
             * triangle has died since: the decision was made) */
            patrol_reply_from_cache(c, r);
            pa->io->stats->req_replayed++;
            m.type = tp_wire_reply_type(r->status);
            tp_io_send(pa->io, &m);
            return;
        }
        if (!tp_nbr_alive(pa->nbrs, pa->tris->e[k].v[1]) &&
            !tp_nbr_alive(pa->nbrs, pa->tris->e[k].v[2])) {
            /* both other corners silent: nothing of it is left to cross.
             * (With one corner silent it is still served: no one is sent
             * into it, but a patroller caught in it is led out across the
             * side between the two live corners.) */
            r->status = TP_REPLY_NOT_ALIVE;
        } else if (c == NULL) {
            r->status = TP_REPLY_BUSY;
            pa->io->stats->cache_busy++;
        } else {
            if (q->arrived) {
                tp_patrol_arrival(pa, k, q->from, q->since);
                tp_io_event(pa->io, TP_EV_ARRIVAL, 0, q->patroller, q->tri, q->from);
            }
            tp_patrol_decide(pa, k, &d);
            if (d.status == TP_REPLY_OK) {
                tp_owned *o = &pa->own[k];
                o->edge[d.side].stamp = pa->io->now;
                o->edge[d.side].uses++;
                o->never &= (uint8_t) ~(1u << d.side);
                tp_tri_predict_visit(pa->tris, d.next, pa->io->now);
                pa->io->stats->decisions++;
                tp_io_event(pa->io, TP_EV_DECISION, d.side, q->patroller, q->tri, d.next);
            } else {
                pa->io->stats->no_exit++;
            }
            r->status = d.status;
            r->next = d.next;
            r->next_owner = d.next_owner;
            r->side_a = d.side_a;
            r->side_b = d.side_b;
            r->apex = d.apex;
            c->used = 1;
            c->patroller = q->patroller;
            c->seq = q->seq;
            c->tri = q->tri;
            c->stamp = pa->io->now;
            c->status = d.status;
            c->next = d.next;
            c->next_owner = d.next_owner;
            c->side_a = d.side_a;
            c->side_b = d.side_b;
            c->apex = d.apex;
            pa->io->stats->req_served++;
            m.type = tp_wire_reply_type(r->status);
            tp_io_send(pa->io, &m);
            return;
        }
    }
    pa->io->stats->req_refused++;
    tp_io_event(pa->io, TP_EV_REFUSAL, r->status, q->patroller, q->tri, TP_TRI_NONE);
    m.type = TP_MSG_REFUSAL;
    tp_io_send(pa->io, &m);
}

void tp_patrol_publish(tp_patrol *pa)
{
    tp_tri_table *t = pa->tris;
    int k = 0;

    if (t->n_owned == 0)
        return;
    if (--pa->sched->announce_in == 0) {
        pa->sched->announce_in = pa->cfg->announce_period;
        for (k = 0; k < t->n_owned; k++)
            if ((t->e[k].flags & TP_TRI_VALID) && pa->own[k].pub == 0)
                pa->own[k].pub = 1;
        pa->sched->pub_pending = 1;
    }
    if (!pa->sched->pub_pending)
        return; /* the common round: nothing to say */
    pa->sched->pub_pending = 0;
    k = 0;
    for (;;) {
        tp_msg m;
        tp_owner_msg *o = &m.u.owner;
        uint8_t slots[TP_WIRE_OWNER_RECS_MAX];
        unsigned i;
        int sent;
        o->n = 0;
        for (; k < t->n_owned && o->n < TP_WIRE_OWNER_RECS_MAX; k++) {
            const tp_tri *e = &t->e[k];
            tp_owner_rec *rec;
            if (pa->own[k].pub == 0)
                continue;
            if (!(e->flags & TP_TRI_VALID)) {
                pa->own[k].pub = 0;
                continue;
            }
            rec = &o->rec[o->n];
            rec->tri = t->id[k];
            rec->a = e->v[1];
            rec->b = e->v[2];
            if (e->flags & TP_TRI_NEVER) {
                rec->age = TP_AGE_NEVER;
            } else {
                const uint16_t age = tp_age16(pa->io->now, e->stamp);
                rec->age = age > TP_AGE_CAP ? (uint16_t)TP_AGE_CAP : age;
            }
            rec->visits = e->visits;
            slots[o->n++] = (uint8_t)k;
        }
        if (o->n == 0)
            return;
        m.type = TP_MSG_OWNER;
        o->sender = pa->cfg->id;
        o->ver = pa->ver;
        sent = tp_io_send(pa->io, &m);
        if (sent == 0) {
            pa->sched->pub_pending = 1; /* over budget: the rest waits for the next round */
            return;
        }
        for (i = 0; i < o->n; i++) /* sent, or unsendable (never for a valid deployment) */
            if (sent < 0 || --pa->own[slots[i]].pub == 0)
                pa->own[slots[i]].pub = 0;
            else
                pa->sched->pub_pending = 1;
    }
}

static void patrol_clamp(tp_time now, tp_time *stamp)
{
    if (tp_age16(now, *stamp) > TP_AGE_CAP)
        *stamp = (tp_time)(now - TP_AGE_CAP);
}

void tp_patrol_sweep(tp_patrol *pa)
{
    int i;
    if (pa->sched->sweep_in > 1) {
        pa->sched->sweep_in--;
        return;
    }
    pa->sched->sweep_in = TP_SWEEP_PERIOD;
    i = pa->sched->sweep;
    pa->sched->sweep = (uint8_t)(i + 1 < TP_TRI_MAX + TP_CACHE_MAX ? i + 1 : 0);
    if (i < TP_TRI_MAX) {
        if (i < pa->tris->n) {
            tp_tri *e = &pa->tris->e[i];
            if (!(e->flags & TP_TRI_NEVER))
                patrol_clamp(pa->io->now, &e->stamp);
            if (i < pa->tris->n_owned) {
                int s;
                for (s = 0; s < 3; s++)
                    if (!((pa->own[i].never >> s) & 1u))
                        patrol_clamp(pa->io->now, &pa->own[i].edge[s].stamp);
            }
        }
    } else {
        tp_cache *c = &pa->cache[i - TP_TRI_MAX];
        if (c->used && tp_age16(pa->io->now, c->stamp) >= pa->cfg->cache_ttl)
            c->used = 0;
    }
}

void tp_patrol_republish(tp_patrol *pa)
{
    int k;
    for (k = 0; k < pa->tris->n_owned; k++)
        if (pa->own[k].pub == 0)
            pa->own[k].pub = 1;
    pa->sched->pub_pending = pa->tris->n_owned > 0;
}

void tp_patrol_claims_changed(tp_patrol *pa, uint32_t mask)
{
    int k;
    /* receivers drop our records of the old version: send them all */
    pa->sched->pub_pending = mask != 0;
    for (k = 0; k < pa->tris->n_owned; k++)
        pa->own[k].pub = (mask & ((uint32_t)1u << k)) ? pa->cfg->publish_repeat : 0;
}
