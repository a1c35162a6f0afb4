/* triangles.c - the triangle table (see tripatrol/triangles.h). */
#include "tripatrol/triangles.h"

#ifdef __OPTIMIZE_SIZE__
int tp_tri_find(const tp_tri_table *t, tp_tri_id id)
{
    return tp_tri_find_inline(t, id);
}
#endif

void tp_tri_init(tp_tri_table *t)
{
    int i;
    for (i = 0; i < TP_TRI_ID_SLOTS; i++)
        t->id[i] = TP_TRI_NONE;
    t->n = 0;
    t->n_owned = 0;
}

int tp_tri_add_owned(tp_tri_table *t, tp_tri_id id, tp_robot_id self, tp_robot_id a, tp_robot_id b)
{
    tp_tri *e;
    if (t->n != t->n_owned || t->n_owned >= TP_OWNED_MAX)
        return -1;
    if (tp_tri_find(t, id) >= 0)
        return -2;
    e = &t->e[t->n];
    t->id[t->n] = id;
    e->v[0] = self;
    e->v[1] = a < b ? a : b;
    e->v[2] = a < b ? b : a;
    e->stamp = 0;
    e->visits = 0;
    e->ver = 0;
    e->flags = TP_TRI_OWNED | TP_TRI_NEVER | TP_TRI_MEMBER;
    t->n_owned++;
    return t->n++;
}

int tp_tri_shared_side(const tp_tri *r, const tp_tri *s)
{
    int k;
    for (k = 0; k < 3; k++) {
        tp_robot_id x, y;
        tp_tri_side(r, k, &x, &y);
        if (tp_tri_has(s, x) && tp_tri_has(s, y))
            return k;
    }
    return -1;
}

static int tri_same_corners(const tp_tri *e, tp_robot_id o, tp_robot_id a, tp_robot_id b)
{
    return tp_tri_has(e, o) && tp_tri_has(e, a) && tp_tri_has(e, b);
}

/* A learned record with the id, owner and corners of `r`: it passed every
 * check when it was learned (the table only changes through tp_tri_learn*),
 * so a repeated announce needs none of them again.  Returns its slot, or
 * -1. */
static int tri_known_same(const tp_tri_table *t, tp_robot_id owner, const tp_owner_rec *r)
{
    const int i = tp_tri_find(t, r->tri);
    if (i >= t->n_owned) {
        const tp_tri *e = &t->e[i];
        if ((unsigned)(e->v[0] == owner) & (e->v[1] == r->a) & (e->v[2] == r->b))
            return i;
    }
    return -1;
}

/* Does record r of `owner` conflict with one kept?  (For a record not kept
 * already: rare.) */
static int tri_conflict(const tp_tri_table *t, tp_robot_id owner, const tp_owner_rec *r)
{
    int i;
    for (i = 0; i < t->n; i++) {
        const tp_tri *e = &t->e[i];
        if (t->id[i] == r->tri) {
            if (e->flags & TP_TRI_OWNED)
                return 1; /* someone claims a triangle we own */
            if (e->v[0] != owner && (e->flags & TP_TRI_VALID))
                return 1; /* owned by another, alive robot */
        } else if ((e->flags & (TP_TRI_OWNED | TP_TRI_VALID)) &&
                   tri_same_corners(e, owner, r->a, r->b)) {
            return 1; /* two triangles never share all corners */
        }
    }
    return 0;
}

/* The verdict of tp_tri_check, and in *known what tp_tri_judge_msg says
 * (inline: its one caller runs for every record heard). */
static inline int tri_judge(const tp_tri_table *t, const tp_nbr_table *nbrs, tp_robot_id self,
                            uint8_t role, tp_robot_id owner, const tp_owner_rec *r, int *known)
{
    const tp_robot_id a = r->a, b = r->b;
    const unsigned member = (unsigned)(a == self) | (b == self);

    *known = -1;
    /* The cheap tests first, then the table: most records a robot hears
     * are of triangles it does not keep, and a triangle it keeps passed
     * all of these when it was learned (sides and owned triangles never
     * change), so the order changes no verdict.  (Bitwise: fewer
     * branches, and fewer bytes on the robot.) */
    if ((unsigned)(owner == self) | (a == b) | (owner == a) | (owner == b) |
        (r->tri > TP_TRI_ID_MAX))
        return TP_TRI_IMPOSSIBLE;
    if (role == TP_ROLE_PATROLLER) {
        if (member) /* a patroller is never a corner */
            return TP_TRI_IMPOSSIBLE;
    } else if (member) {
        /* Our triangles close with our sides only (when we were given any). */
        const tp_robot_id other = (a == self) ? b : a;
        if (nbrs->sides > 0 && !(tp_nbr_is_side(nbrs, owner) && tp_nbr_is_side(nbrs, other)))
            return TP_TRI_IMPOSSIBLE;
    } else {
        /* Kept only when across a side of a triangle we own: every owned
         * slot tested, without an early exit (most records are not). */
        unsigned relevant = 0;
        int i;
        for (i = 0; i < t->n_owned; i++) {
            const tp_robot_id x = t->e[i].v[1], y = t->e[i].v[2];
            relevant |= ((unsigned)(x == owner) | (x == a) | (x == b)) &
                        ((unsigned)(y == owner) | (y == a) | (y == b));
        }
        if (!relevant)
            return TP_TRI_IGNORED;
    }
    *known = tri_known_same(t, owner, r);
    if (*known >= 0)
        return TP_TRI_SAME; /* the common case: a repeated announce */
    return tri_conflict(t, owner, r) ? TP_TRI_CONFLICT : TP_TRI_SAME;
}

int tp_tri_judge_msg(const tp_tri_table *t, const tp_nbr_table *nbrs, tp_robot_id self,
                     uint8_t role, tp_robot_id owner, const tp_owner_rec *rec, int n, int *res,
                     int *known)
{
    int i;
    for (i = 0; i < n; i++) {
        res[i] = tri_judge(t, nbrs, self, role, owner, &rec[i], &known[i]);
        if (res[i] == TP_TRI_IMPOSSIBLE || res[i] == TP_TRI_CONFLICT)
            return res[i];
    }
    return TP_TRI_SAME;
}

int tp_tri_check(const tp_tri_table *t, const tp_nbr_table *nbrs, tp_robot_id self, uint8_t role,
                 tp_robot_id owner, const tp_owner_rec *r)
{
    int res, known; /* (a message of one record: tri_judge has one caller) */
    tp_tri_judge_msg(t, nbrs, self, role, owner, r, 1, &res, &known);
    return res;
}

/* 1 while a predicted visit is newer than what the owner announces. */
static int tri_ahead_holds(const tp_tri *e, const tp_owner_rec *r, tp_time now)
{
    if (tp_age16(now, e->stamp) > TP_AHEAD_MAX)
        return 0;
    if (r->age == TP_AGE_NEVER)
        return 1;
    return tp_serial16((tp_time)(now - 1u - r->age), e->stamp) < 0;
}

void tp_tri_predict_visit(tp_tri_table *t, tp_tri_id id, tp_time now)
{
    const int i = tp_tri_find(t, id);
    tp_tri *e;
    if (i < (int)t->n_owned) /* unknown (-1), or ours: recorded on arrival */
        return;
    e = &t->e[i];
    e->stamp = now;
    e->visits++;
    e->flags = (uint8_t)((e->flags & (uint8_t)~TP_TRI_NEVER) | TP_TRI_AHEAD);
}

int tp_tri_learn(tp_tri_table *t, const tp_nbr_table *nbrs, tp_robot_id self, uint8_t role,
                 tp_robot_id owner, uint8_t ver, const tp_owner_rec *r, tp_time now)
{
    const int known = tri_known_same(t, owner, r);
    if (known < 0) {
        const int v = tp_tri_check(t, nbrs, self, role, owner, r);
        if (v != TP_TRI_SAME)
            return v;
    }
    return tp_tri_learn_judged(t, self, owner, ver, r, now, known);
}

int tp_tri_learn_judged(tp_tri_table *t, tp_robot_id self, tp_robot_id owner, uint8_t ver,
                        const tp_owner_rec *r, tp_time now, int known)
{
    const tp_robot_id a = r->a, b = r->b;
    const int member = (a == self || b == self);
    int i, slot = known, changed;
    tp_tri *e;

    if (slot < 0)
        slot = tp_tri_find(t, r->tri);
    if (slot < 0) /* a stale record of the same corners: reuse its slot */
        for (i = t->n_owned; i < t->n && slot < 0; i++)
            if (tri_same_corners(&t->e[i], owner, a, b))
                slot = i;
    if (slot >= 0) {
        e = &t->e[slot];
        changed = t->id[slot] != r->tri || e->v[0] != owner || e->v[1] != a || e->v[2] != b ||
                  e->ver != ver;
    } else {
        if (t->n < TP_TRI_MAX) {
            slot = t->n++;
        } else {
            for (i = t->n_owned; i < t->n; i++)
                if (!(t->e[i].flags & TP_TRI_VALID)) {
                    slot = i;
                    break;
                }
            if (slot < 0)
                return TP_TRI_OVERFLOW;
        }
        e = &t->e[slot];
        e->flags = 0;
        changed = 1;
    }

    if (!changed && (e->flags & TP_TRI_AHEAD) && tri_ahead_holds(e, r, now)) {
        /* the owner has not announced the arrival we predicted yet */
        if (tp_serial16(r->visits, e->visits) > 0)
            e->visits = r->visits;
        return TP_TRI_SAME;
    }
    t->id[slot] = r->tri;
    e->v[0] = owner;
    e->v[1] = a;
    e->v[2] = b;
    e->ver = ver;
    e->visits = r->visits;
    if (r->age == TP_AGE_NEVER) {
        e->stamp = 0;
        e->flags = (uint8_t)((e->flags & TP_TRI_VALID) | TP_TRI_NEVER);
    } else {
        /* sent last round, `age` rounds after the visit */
        e->stamp = (tp_time)(now - 1u - r->age);
        e->flags = (uint8_t)(e->flags & TP_TRI_VALID);
    }
    if (member)
        e->flags |= TP_TRI_MEMBER;
    if (changed)
        e->flags &= (uint8_t)~TP_TRI_VALID; /* until the next refresh */
    return changed ? TP_TRI_CHANGED : TP_TRI_SAME;
}

int tp_tri_purge_owner(tp_tri_table *t, tp_robot_id owner)
{
    int i = t->n_owned, purged = 0;
    while (i < t->n) {
        if (t->e[i].v[0] == owner) { /* the last entry takes the slot */
            --t->n;
            t->e[i] = t->e[t->n];
            t->id[i] = t->id[t->n];
            t->id[t->n] = TP_TRI_NONE;
            purged++;
            continue;
        }
        i++;
    }
    return purged;
}

uint32_t tp_tri_refresh(tp_tri_table *t, const tp_nbr_table *nbrs, tp_robot_id self)
{
    uint32_t mask = 0;
    int i;
    for (i = 0; i < t->n; i++) {
        tp_tri *e = &t->e[i];
        int ok;
        if (e->flags & TP_TRI_OWNED) {
            ok = tp_nbr_alive(nbrs, e->v[1]) && tp_nbr_alive(nbrs, e->v[2]);
            if (ok)
                mask |= (uint32_t)1u << i;
        } else {
            const int j = tp_nbr_find(nbrs, e->v[0]);
            ok = j >= 0 && tp_nbr_slot_alive(nbrs, j) && nbrs->e[j].ver == e->ver;
            if (ok && (e->flags & TP_TRI_MEMBER))
                ok = tp_nbr_alive(nbrs, e->v[1] == self ? e->v[2] : e->v[1]);
        }
        if (ok)
            e->flags |= TP_TRI_VALID;
        else
            e->flags &= (uint8_t)~TP_TRI_VALID;
    }
    return mask;
}

int tp_tri_across(const tp_tri_table *t, int k, int s)
{
    tp_robot_id x, y;
    int j, best = -1;
    tp_tri_side(&t->e[k], s, &x, &y);
    for (j = 0; j < t->n; j++) {
        const tp_tri *e = &t->e[j];
        if (j == k || !(e->flags & TP_TRI_VALID) || !tp_tri_has(e, x) || !tp_tri_has(e, y))
            continue;
        if (best < 0 || t->id[j] < t->id[best])
            best = j;
    }
    return best;
}
