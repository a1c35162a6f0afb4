/* lognode.c - log records made from the core's own state: an event, the
 * end-of-round summary, the drop counters (tripatrol/logrec.h). */
#include <string.h>

#include "tripatrol/logrec.h"

#include "tripatrol/node.h"

typedef char lognode_radio_digest_fits[(TP_RADIO_TX_MAX <= TP_LOG_OUTPUT_RADIO_MAX) ? 1 : -1];
typedef char lognode_reasons_fit[(TP_DROP_COUNT - 1 <= TP_LOG_DROPS_COUNT_MAX) ? 1 : -1];

static uint32_t lognode_tri24(tp_tri_id t)
{
    return t > 0xFFFFFFu ? (uint32_t)TP_TRI_NONE : (uint32_t)t;
}

void tp_log_from_event(tp_log_rec *r, tp_robot_id robot, const tp_event *e)
{
    tp_log_rec_start(r, TP_LOG_EVENT, robot, e->round);
    r->u.event.kind = e->kind;
    r->u.event.arg = e->arg;
    r->u.event.subject = e->robot;
    r->u.event.tri = lognode_tri24(e->tri);
    r->u.event.tri2 = lognode_tri24(e->tri2);
}

void tp_log_round_from_node(tp_log_rec *r, const struct tp_node *n)
{
    tp_log_round *o = &r->u.round;
    tp_nbr_info ni;
    tp_tri_info ti;
    int i, k, count;

    tp_log_rec_start(r, TP_LOG_ROUND, n->cfg.id, tp_node_now(n));
    o->role = (uint8_t)(n->cfg.role & 1u);
    o->cur = TP_TRI_NONE;
    if (n->cfg.role == TP_ROLE_PATROLLER) {
        const tp_patroller *pat = tp_node_patroller(n);
        o->pstate = (uint8_t)(pat->state & 7u);
        o->cur = lognode_tri24(pat->cur);
    }
    count = tp_node_tri_count(n);
    o->n_known = (uint8_t)(count > 255 ? 255 : count);
    for (i = 0; i < tp_node_nbr_count(n); i++) {
        if (tp_node_nbr_info(n, i, &ni) != TP_NODE_OK || !ni.alive)
            continue;
        if (o->n_nbr < TP_LOG_ROUND_NBR_MAX)
            o->nbr[o->n_nbr++] = ni.id;
        else
            o->trunc_nbr = 1;
    }
    for (i = 0; i < count; i++) {
        tp_log_owned_tri *t;
        if (tp_node_tri_info(n, i, &ti) != TP_NODE_OK || !ti.owned)
            continue;
        if (o->n_owned >= TP_LOG_ROUND_OWNED_MAX) {
            o->trunc_owned = 1;
            continue;
        }
        t = &o->owned[o->n_owned++];
        t->tri = lognode_tri24(ti.id);
        t->valid = ti.valid ? 1u : 0u;
        t->never = ti.age == TP_AGE_NEVER ? 1u : 0u;
        t->age = ti.age;
        t->visits = ti.visits;
        for (k = 0; k < 3; k++) {
            if (ti.edge_age[k] == TP_AGE_NEVER)
                t->edge_never = (uint8_t)(t->edge_never | (1u << k));
            t->uses[k] = ti.edge_uses[k];
        }
    }
}

void tp_log_drops_from_node(tp_log_rec *r, const struct tp_node *n, uint32_t lost)
{
    const tp_stats *s = tp_node_stats(n);
    unsigned i;
    tp_log_rec_start(r, TP_LOG_DROPS, n->cfg.id, tp_node_now(n));
    r->u.drops.lost = lost;
    r->u.drops.n = (uint8_t)(TP_DROP_COUNT - 1);
    for (i = 1; i < TP_DROP_COUNT; i++)
        r->u.drops.count[i - 1] = s->drop[i];
}
