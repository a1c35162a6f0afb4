/* node.c - one robot: set-up, deployment and the round step (see
 * tripatrol/node.h).  The parts: neighbours.c (who is heard), triangles.c
 * (which triangles exist and who owns them), patrol.c (owner side),
 * patroller.c (patroller side), wire.c (bytes), policy.c (decisions). */
#include "tripatrol/node.h"

#include <string.h>

void tp_node_cfg_default(tp_node_cfg *cfg, tp_robot_id id, uint8_t role)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->id = id;
    cfg->role = role;
    cfg->policy = TP_POLICY_LFV_E;
    cfg->nbr_timeout = TP_DEFAULT_NBR_TIMEOUT;
    cfg->announce_period = TP_DEFAULT_ANNOUNCE_PERIOD;
    cfg->publish_repeat = TP_DEFAULT_PUBLISH_REPEAT;
    cfg->reply_timeout = TP_DEFAULT_REPLY_TIMEOUT;
    cfg->max_retries = TP_DEFAULT_MAX_RETRIES;
    cfg->cache_ttl = TP_DEFAULT_CACHE_TTL;
    cfg->cache_hold = TP_DEFAULT_CACHE_HOLD;
    cfg->backoff = TP_DEFAULT_BACKOFF;
    cfg->locate_wait = TP_DEFAULT_LOCATE_WAIT;
    cfg->first_round = 0;
    cfg->seed = 0;
}

const char *tp_node_strerror(int rc)
{
    switch (rc) {
    case TP_NODE_OK:
        return "ok";
    case TP_NODE_EINVAL:
        return "an argument is out of range";
    case TP_NODE_EFULL:
        return "a table is full";
    case TP_NODE_EEXIST:
        return "that triangle id is known already";
    case TP_NODE_ESTARTED:
        return "deployment must come before the first round";
    case TP_NODE_EROLE:
        return "not for a robot of this role";
    default:
        return 0;
    }
}

int tp_node_init(tp_node *n, const tp_node_cfg *cfg)
{
    if (n == NULL || cfg == NULL)
        return TP_NODE_EINVAL;
    if (cfg->id == TP_ROBOT_NONE || cfg->role > TP_ROLE_PATROLLER ||
        cfg->policy >= TP_POLICY_COUNT || cfg->nbr_timeout < 1 || cfg->announce_period < 1 ||
        cfg->publish_repeat < 1 || cfg->reply_timeout < 1 || cfg->cache_ttl < 1 || cfg->backoff < 1)
        return TP_NODE_EINVAL;
    memset(n, 0, sizeof *n);
    n->cfg = *cfg;
    n->id = cfg->id;
    n->role = cfg->role;
    n->nbr_timeout = cfg->nbr_timeout;
    n->now = cfg->first_round;
    /* spread the robots' announces over the period */
    n->sched.announce_in = (uint8_t)(1u + cfg->id % cfg->announce_period);
    tp_nbr_init(&n->nbrs);
    tp_tri_init(&n->tris);
    tp_patroller_init(&n->pat);
    tp_rng_seed(&n->rng, cfg->seed);
    return TP_NODE_OK;
}

int tp_node_add_neighbour(tp_node *n, tp_robot_id id)
{
    if (n->cfg.role != TP_ROLE_MAPPING)
        return TP_NODE_EROLE;
    if (n->flags & TP_NODE_F_STARTED)
        return TP_NODE_ESTARTED;
    if (id == TP_ROBOT_NONE || id == n->cfg.id)
        return TP_NODE_EINVAL;
    return tp_nbr_add_side(&n->nbrs, id) < 0 ? TP_NODE_EFULL : TP_NODE_OK;
}

int tp_node_add_owned_triangle(tp_node *n, tp_tri_id tri, tp_robot_id a, tp_robot_id b,
                               tp_robot_id c)
{
    const tp_robot_id self = n->cfg.id;
    tp_robot_id x, y;
    int k, missing;
    if (n->cfg.role != TP_ROLE_MAPPING)
        return TP_NODE_EROLE;
    if (n->flags & TP_NODE_F_STARTED)
        return TP_NODE_ESTARTED;
    if (tri > TP_TRI_ID_MAX || a == TP_ROBOT_NONE || b == TP_ROBOT_NONE || c == TP_ROBOT_NONE ||
        a == b || b == c || a == c)
        return TP_NODE_EINVAL;
    if (a == self) {
        x = b;
        y = c;
    } else if (b == self) {
        x = a;
        y = c;
    } else if (c == self) {
        x = a;
        y = b;
    } else {
        return TP_NODE_EINVAL; /* an owner is one of the corners */
    }
    if (tp_tri_find(&n->tris, tri) >= 0)
        return TP_NODE_EEXIST;
    for (k = 0; k < n->tris.n_owned; k++) /* two triangles never share all corners */
        if (tp_tri_has(&n->tris.e[k], x) && tp_tri_has(&n->tris.e[k], y))
            return TP_NODE_EEXIST;
    if (n->tris.n_owned >= TP_OWNED_MAX)
        return TP_NODE_EFULL;
    missing = (tp_nbr_find(&n->nbrs, x) < 0) + (tp_nbr_find(&n->nbrs, y) < 0);
    if (n->nbrs.n + missing > TP_NBR_MAX)
        return TP_NODE_EFULL;
    tp_nbr_add_side(&n->nbrs, x);
    tp_nbr_add_side(&n->nbrs, y);
    k = tp_tri_add_owned(&n->tris, tri, self, x, y);
    if (k < 0)
        return k == -2 ? TP_NODE_EEXIST : TP_NODE_EFULL;
    n->own[k].never = 0x7u;
    n->own[k].rotor = 0;
    n->own[k].pub = 0;
    return TP_NODE_OK;
}

/* ---- the parts' views of the node (patrol.h, patroller.h) ------------------ */

static void node_patrol_view(tp_node *n, tp_io *io, tp_patrol *pa)
{
    pa->own = n->own;
    pa->cache = n->cache;
    pa->sched = &n->sched;
    pa->tris = &n->tris;
    pa->nbrs = &n->nbrs;
    pa->rng = &n->rng;
    pa->cfg = &n->cfg;
    pa->ver = n->ver;
    pa->io = io;
}

static void node_walk_view(tp_node *n, tp_io *io, tp_patrol_walk *w)
{
    w->pat = &n->pat;
    w->tris = &n->tris;
    w->nbrs = &n->nbrs;
    w->cfg = &n->cfg;
    w->io = io;
}

static void node_drop(tp_node *n, const tp_io *io, tp_drop reason)
{
    n->stats.drop[reason]++;
    tp_io_event(io, TP_EV_DROP, (uint8_t)reason, TP_ROBOT_NONE, TP_TRI_NONE, TP_TRI_NONE);
}

/* ---- receiving ------------------------------------------------------------ */

static void node_rx_ir(tp_node *n, tp_patrol *pa, const tp_rx *rx, uint32_t *fresh)
{
    const tp_io *io = pa->io;
    tp_beacon b;
    tp_robot_id evicted; /* set by tp_nbr_heard when it returns TP_NBR_EVICTED */
    int ver_changed, r;
    tp_drop d = tp_wire_decode_beacon(rx->data, rx->len, &b); /* IR carries beacons only */
    if (d != TP_DROP_NONE) {
        node_drop(n, io, d);
        return;
    }
    if (b.id == n->id) {
        node_drop(n, io, TP_DROP_OWN_ID);
        return;
    }
    n->stats.rx[TP_MSG_BEACON]++;
    if (b.role == TP_ROLE_PATROLLER) {
        n->stats.ignore[TP_IGN_PATROLLER_BEACON]++;
        return;
    }
    r = tp_nbr_heard(&n->nbrs, b.id, n->now, rx->bearing, b.role, b.ver, &evicted, &ver_changed,
                     fresh);
    switch (r) {
    case TP_NBR_UPDATED:
        if (ver_changed)
            n->flags |= TP_NODE_F_LIVE;
        break;
    case TP_NBR_EVICTED:
        n->stats.nbr_evicted++;
        tp_tri_purge_owner(&n->tris, evicted);
        /* fall through */
    case TP_NBR_FOUND: {
        n->stats.nbr_found++;
        n->flags |= TP_NODE_F_LIVE;
        tp_patrol_republish(pa); /* someone (re)appeared: tell it soon what we own */
        tp_io_event(pa->io, TP_EV_NBR_FOUND, 0, b.id, TP_TRI_NONE, TP_TRI_NONE);
        break;
    }
    default: /* TP_NBR_REFUSED */
        n->stats.nbr_refused++;
        break;
    }
}

static void node_rx_owner(tp_node *n, const tp_io *io, const tp_owner_msg *o)
{
    int j = tp_nbr_find(&n->nbrs, o->sender), i, changed = 0;
    int res[TP_WIRE_OWNER_RECS_MAX], known[TP_WIRE_OWNER_RECS_MAX];

    if (j < 0 || !tp_nbr_slot_alive(&n->nbrs, j)) {
        n->stats.rx[TP_MSG_OWNER]++;
        n->stats.ignore[TP_IGN_UNKNOWN_SENDER]++;
        return;
    }
    /* Judge every record before trusting any of them: one impossible or
     * conflicting record drops the whole message. */
    switch (
        tp_tri_judge_msg(&n->tris, &n->nbrs, n->id, n->role, o->sender, o->rec, o->n, res, known)) {
    case TP_TRI_IMPOSSIBLE:
        node_drop(n, io, TP_DROP_BAD_TRIANGLE);
        return;
    case TP_TRI_CONFLICT:
        node_drop(n, io, TP_DROP_CONFLICT);
        return;
    default:
        break;
    }
    n->stats.rx[TP_MSG_OWNER]++;      /* every message is either dropped or received */
    if (n->nbrs.e[j].ver != o->ver) { /* newer than its last beacon */
        n->nbrs.e[j].ver = o->ver;
        n->flags |= TP_NODE_F_LIVE;
    }
    for (i = 0; i < o->n; i++) {
        int r;
        if (res[i] == TP_TRI_IGNORED) {
            n->stats.ignore[TP_IGN_IRRELEVANT]++;
            continue;
        }
        /* as judged, unless a record before it changed the table (a new
         * record may have taken the slot judged): then judged anew */
        r = changed ? tp_tri_learn(&n->tris, &n->nbrs, n->id, n->role, o->sender, o->ver,
                                   &o->rec[i], n->now)
                    : tp_tri_learn_judged(&n->tris, n->id, o->sender, o->ver, &o->rec[i], n->now,
                                          known[i]);
        if (r == TP_TRI_CHANGED) {
            changed = 1;
            n->flags |= TP_NODE_F_LIVE;
        } else if (r == TP_TRI_OVERFLOW) {
            n->stats.tri_overflow++;
        }
    }
}

/* Keep a request for serving, in increasing patroller id (stable). */
static void node_queue_request(tp_node *n, tp_request *q, int *nq, const tp_request *r)
{
    int pos = *nq;
    if (pos >= TP_REQ_PER_ROUND) {
        n->stats.req_overflow++;
        return;
    }
    while (pos > 0 && q[pos - 1].patroller > r->patroller) {
        q[pos] = q[pos - 1];
        pos--;
    }
    q[pos] = *r;
    (*nq)++;
}

static void node_rx_radio(tp_node *n, const tp_io *io, const tp_patrol_walk *w, const tp_rx *rx,
                          tp_request *q, int *nq, tp_reply *reply, int *have_reply)
{
    tp_msg m;
    tp_drop d;
    if (rx->chan != TP_CHAN_RADIO) {
        node_drop(n, io, TP_DROP_WRONG_CHANNEL);
        return;
    }
    if (rx->len != 0 && rx->data != NULL && rx->data[0] == TP_MSG_OWNER) {
        d = tp_wire_decode_owner(rx->data, rx->len, &m.u.owner);
        if (d != TP_DROP_NONE) {
            node_drop(n, io, d);
        } else if (m.u.owner.sender == n->id) {
            node_drop(n, io, TP_DROP_OWN_ID);
        } else {
            node_rx_owner(n, io, &m.u.owner);
        }
        return;
    }
    d = tp_wire_decode(TP_CHAN_RADIO, rx->data, rx->len, &m);
    if (d != TP_DROP_NONE) {
        node_drop(n, io, d);
        return;
    }
    switch (m.type) {
    case TP_MSG_OWNER:
        if (m.u.owner.sender == n->id) {
            node_drop(n, io, TP_DROP_OWN_ID);
            return;
        }
        node_rx_owner(n, io, &m.u.owner);
        return;
    case TP_MSG_REQUEST:
        if (m.u.request.patroller == n->id) {
            node_drop(n, io, TP_DROP_OWN_ID);
            return;
        }
        n->stats.rx[TP_MSG_REQUEST]++;
        if (n->role != TP_ROLE_MAPPING)
            n->stats.ignore[TP_IGN_WRONG_ROLE]++;
        else if (m.u.request.owner != n->id)
            n->stats.ignore[TP_IGN_NOT_FOR_US]++;
        else
            node_queue_request(n, q, nq, &m.u.request);
        return;
    case TP_MSG_REPLY:
    case TP_MSG_REFUSAL:
        if (m.u.reply.owner == n->id) {
            node_drop(n, io, TP_DROP_OWN_ID);
            return;
        }
        n->stats.rx[m.type]++;
        if (n->role != TP_ROLE_PATROLLER)
            n->stats.ignore[TP_IGN_WRONG_ROLE]++;
        else if (m.u.reply.patroller != n->id)
            n->stats.ignore[TP_IGN_NOT_FOR_US]++;
        else if (!*have_reply && tp_patroller_match(w, &m.u.reply)) {
            *reply = m.u.reply;
            *have_reply = 1;
        } else
            n->stats.ignore[TP_IGN_STALE_REPLY]++;
        return;
    default: /* a beacon cannot pass the radio decoder */
        node_drop(n, io, TP_DROP_WRONG_CHANNEL);
        return;
    }
}

/* ---- the round ------------------------------------------------------------ */

static void node_refresh(tp_node *n, tp_patrol *pa)
{
    const uint32_t mask = tp_tri_refresh(&n->tris, &n->nbrs, n->id);
    n->flags &= (uint8_t)~TP_NODE_F_LIVE;
    if (mask != n->owned_valid) {
        const uint32_t flipped = mask ^ n->owned_valid;
        int k;
        n->owned_valid = mask;
        n->ver++;
        pa->ver = n->ver;
        n->stats.ver_bumps++;
        tp_patrol_claims_changed(pa, mask);
        for (k = 0; k < n->tris.n_owned; k++) {
            const uint32_t bit = (uint32_t)1u << k;
            if (flipped & bit) {
                if (mask & bit)
                    n->stats.tri_up++;
                else
                    n->stats.tri_down++;
                tp_io_event(pa->io, (mask & bit) ? TP_EV_TRI_UP : TP_EV_TRI_DOWN, 0, TP_ROBOT_NONE,
                            n->tris.id[k], TP_TRI_NONE);
            }
        }
    }
}

static void node_beacon(tp_node *n, tp_outbox *out)
{
    tp_beacon b;
    b.id = n->id;
    b.role = n->role;
    b.ver = n->ver;
    out->ir_len = (uint8_t)tp_wire_encode_beacon(&b, out->ir, TP_IR_PAYLOAD_MAX);
    if (out->ir_len)
        n->stats.tx[TP_MSG_BEACON]++;
}

void tp_node_step(tp_node *n, const tp_inbox *in, tp_outbox *out)
{
    tp_request q[TP_REQ_PER_ROUND];
    tp_robot_id lost[TP_NBR_MAX];
    tp_reply reply;
    tp_io io;
    tp_patrol pa;
    tp_patrol_walk w;
    int nq = 0, have_reply = 0, i, n_lost;
    uint32_t fresh = 0; /* neighbour slots heard this round */

    n->now++;
    n->rounds++;
    n->flags |= TP_NODE_F_STARTED;
    out->ir_len = 0;
    out->n_radio = 0;
    out->has_move = 0;
    io.out = out;
    io.stats = &n->stats;
    io.sink = &n->cfg.events;
    io.now = n->now;
    node_patrol_view(n, &io, &pa);
    node_walk_view(n, &io, &w);

    if (in != NULL && in->rx != NULL) {
        /* IR first: the neighbour table is current before radio data is
         * judged against it.  The second pass covers only the span where
         * radio messages were seen (a port that queues them after the
         * beacons makes it exactly those). */
        int first = in->n, last = -1;
        for (i = 0; i < in->n; i++) {
            if (in->rx[i].chan == TP_CHAN_IR) {
                node_rx_ir(n, &pa, &in->rx[i], &fresh);
            } else {
                if (first > i)
                    first = i;
                last = i;
            }
        }
        for (i = first; i <= last; i++)
            if (in->rx[i].chan != TP_CHAN_IR)
                node_rx_radio(n, &io, &w, &in->rx[i], q, &nq, &reply, &have_reply);
    }

    n_lost = tp_nbr_expire_fresh(&n->nbrs, n->now, n->nbr_timeout, fresh, lost);
    for (i = 0; i < n_lost; i++) {
        n->stats.nbr_lost++;
        tp_tri_purge_owner(&n->tris, lost[i]);
        tp_io_event(&io, TP_EV_NBR_LOST, 0, lost[i], TP_TRI_NONE, TP_TRI_NONE);
    }
    if (n_lost > 0)
        n->flags |= TP_NODE_F_LIVE;
    if (n->flags & TP_NODE_F_LIVE)
        node_refresh(n, &pa);
    tp_patrol_sweep(&pa);

    if (n->role == TP_ROLE_MAPPING) {
        for (i = 0; i < nq; i++)
            tp_patrol_serve(&pa, &q[i]);
        tp_patrol_publish(&pa);
    } else {
        tp_patroller_round(&w, have_reply ? &reply : NULL, in != NULL ? in->moved : TP_MOVED_NONE);
    }
    node_beacon(n, out);
}

int tp_node_place_patroller(tp_node *n, tp_tri_id tri, tp_robot_id owner, tp_robot_id a,
                            tp_robot_id b, tp_robot_id c)
{
    tp_patroller *p = &n->pat;
    if (n->cfg.role != TP_ROLE_PATROLLER)
        return TP_NODE_EROLE;
    if (tri > TP_TRI_ID_MAX || owner == TP_ROBOT_NONE || a == TP_ROBOT_NONE || b == TP_ROBOT_NONE ||
        c == TP_ROBOT_NONE)
        return TP_NODE_EINVAL;
    /* the expectation a reply leaves after a move (patroller.c) */
    p->has_expect = 1;
    p->expect = tri;
    p->expect_owner = owner;
    p->expect_v[0] = a;
    p->expect_v[1] = b;
    p->expect_v[2] = c;
    p->arrived = 1;
    p->from = TP_TRI_NONE;
    p->since = 0;
    p->state = TP_PAT_LOCATE;
    p->wait = 0;
    return TP_NODE_OK;
}

/* ---- looking inside --------------------------------------------------------- */

tp_time tp_node_now(const tp_node *n)
{
    return n->now;
}
const tp_stats *tp_node_stats(const tp_node *n)
{
    return &n->stats;
}
int tp_node_nbr_count(const tp_node *n)
{
    return n->nbrs.n;
}
int tp_node_tri_count(const tp_node *n)
{
    return n->tris.n;
}
int tp_node_tri_find(const tp_node *n, tp_tri_id id)
{
    return tp_tri_find(&n->tris, id);
}
const tp_patroller *tp_node_patroller(const tp_node *n)
{
    return &n->pat;
}

tp_tri_id tp_node_locate(const tp_node *n, tp_robot_id *owner)
{
    return tp_patroller_locate(&n->pat, &n->tris, &n->nbrs, n->now, owner);
}
size_t tp_node_size(void)
{
    return sizeof(tp_node);
}

int tp_node_nbr_info(const tp_node *n, int i, tp_nbr_info *out)
{
    const tp_nbr *e;
    if (i < 0 || i >= n->nbrs.n)
        return TP_NODE_EINVAL;
    e = &n->nbrs.e[i];
    out->id = n->nbrs.id[i];
    out->age = tp_age16(n->now, e->last);
    out->bearing = e->bearing;
    out->side = (e->flags & TP_NBR_SIDE) != 0;
    out->alive = tp_nbr_slot_alive(&n->nbrs, i);
    out->role = e->role;
    out->ver = e->ver;
    return TP_NODE_OK;
}

static uint16_t node_age_or_never(const tp_node *n, int never, tp_time stamp)
{
    uint16_t age;
    if (never)
        return TP_AGE_NEVER;
    age = tp_age16(n->now, stamp);
    return age > TP_AGE_CAP ? (uint16_t)TP_AGE_CAP : age;
}

int tp_node_tri_info(const tp_node *n, int i, tp_tri_info *out)
{
    const tp_tri *e;
    int k;
    if (i < 0 || i >= n->tris.n)
        return TP_NODE_EINVAL;
    e = &n->tris.e[i];
    memset(out, 0, sizeof *out);
    out->id = n->tris.id[i];
    out->owner = e->v[0];
    out->v[0] = e->v[0];
    out->v[1] = e->v[1];
    out->v[2] = e->v[2];
    out->owned = (e->flags & TP_TRI_OWNED) != 0;
    out->valid = (e->flags & TP_TRI_VALID) != 0;
    out->member = (e->flags & TP_TRI_MEMBER) != 0;
    out->age = node_age_or_never(n, (e->flags & TP_TRI_NEVER) != 0, e->stamp);
    out->visits = e->visits;
    for (k = 0; k < 3; k++) {
        out->across[k] = TP_TRI_NONE;
        out->edge_age[k] = TP_AGE_NEVER;
    }
    if (out->owned) {
        const tp_owned *o = &n->own[i];
        for (k = 0; k < 3; k++) {
            const int j = tp_tri_across(&n->tris, i, k);
            out->across[k] = j >= 0 ? n->tris.id[j] : TP_TRI_NONE;
            out->edge_age[k] = node_age_or_never(n, (o->never >> k) & 1u, o->edge[k].stamp);
            out->edge_uses[k] = o->edge[k].uses;
        }
    }
    return TP_NODE_OK;
}
