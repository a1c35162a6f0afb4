/* neighbours.c - the neighbour table (see tripatrol/neighbours.h). */
#include "tripatrol/neighbours.h"

#define NBR_BIT(i) ((uint32_t)1u << (i))

#ifdef __OPTIMIZE_SIZE__
int tp_nbr_find(const tp_nbr_table *t, tp_robot_id id)
{
    return tp_nbr_find_inline(t, id);
}
#endif

void tp_nbr_init(tp_nbr_table *t)
{
    int i;
    for (i = 0; i < TP_NBR_ID_SLOTS; i++)
        t->id[i] = TP_ROBOT_NONE;
    for (i = 0; i < TP_NBR_MAX; i++)
        t->e[i].last = 0; /* read, unused, by tp_nbr_expire's first pass */
    t->alive = 0;
    t->n = 0;
    t->sides = 0;
}

int tp_nbr_alive(const tp_nbr_table *t, tp_robot_id id)
{
    int i = tp_nbr_find(t, id);
    return i >= 0 && tp_nbr_slot_alive(t, i);
}

int tp_nbr_add_side(tp_nbr_table *t, tp_robot_id id)
{
    int i = tp_nbr_find(t, id);
    tp_nbr *e;
    if (i >= 0) {
        if (t->e[i].flags & TP_NBR_SIDE)
            return 1;
        t->e[i].flags |= TP_NBR_SIDE; /* heard before it was deployed */
        t->sides++;
        return 0;
    }
    if (t->n >= TP_NBR_MAX)
        return -1;
    t->id[t->n] = id;
    e = &t->e[t->n++];
    e->last = 0;
    e->bearing = 0;
    e->flags = TP_NBR_SIDE;
    e->ver = 0;
    e->role = TP_ROLE_MAPPING;
    t->sides++;
    return 0;
}

/* Slot i becomes robot `id`, alive, not a side. */
static void nbr_fill(tp_nbr_table *t, int i, tp_robot_id id, tp_time now, tp_bearing bearing,
                     uint8_t role, uint8_t ver)
{
    tp_nbr *e = &t->e[i];
    t->id[i] = id;
    t->alive |= NBR_BIT(i);
    e->last = now;
    e->bearing = bearing;
    e->flags = 0;
    e->ver = ver;
    e->role = role;
}

int tp_nbr_heard_anew(tp_nbr_table *t, int i, tp_robot_id id, tp_time now, tp_bearing bearing,
                      uint8_t role, uint8_t ver, tp_robot_id *evicted)
{
    int victim = -1;
    uint16_t victim_age = 1;
    if (i >= 0) { /* a side heard (again) */
        tp_nbr *e = &t->e[i];
        e->last = now;
        e->bearing = bearing;
        e->role = role;
        e->ver = ver;
        t->alive |= NBR_BIT(i);
        return TP_NBR_FOUND;
    }
    if (t->n < TP_NBR_MAX) {
        nbr_fill(t, t->n++, id, now, bearing, role, ver);
        return TP_NBR_FOUND;
    }
    /* Full: the stalest non-side entry that has missed a round. */
    for (i = 0; i < t->n; i++) {
        const tp_nbr *e = &t->e[i];
        uint16_t age = tp_age16(now, e->last);
        if ((e->flags & TP_NBR_SIDE) || age < 2)
            continue;
        if (age > victim_age) {
            victim_age = age;
            victim = i;
        }
    }
    if (victim < 0)
        return TP_NBR_REFUSED;
    *evicted = t->id[victim];
    nbr_fill(t, victim, id, now, bearing, role, ver);
    return TP_NBR_EVICTED;
}

int tp_nbr_expire(tp_nbr_table *t, tp_time now, uint8_t timeout, tp_robot_id *lost)
{
    return tp_nbr_expire_fresh(t, now, timeout, 0, lost);
}

int tp_nbr_expire_fresh(tp_nbr_table *t, tp_time now, uint8_t timeout, uint32_t fresh,
                        tp_robot_id *lost)
{
    int i = 0, n_lost = 0;
    uint32_t due = 0;
    if (timeout > 0 && (t->alive & ~fresh) == 0) /* each alive slot heard now: age 0 */
        return 0;
    /* Most rounds nobody is lost: find that out without a branch per slot
     * (slots from n on are not alive, whatever their age says). */
    for (i = 0; i < TP_NBR_MAX; i++)
        due |= (uint32_t)(tp_age16(now, t->e[i].last) >= timeout) << i;
    if ((due & t->alive) == 0)
        return 0;
    i = 0;
    while (i < t->n) {
        tp_nbr *e = &t->e[i];
        if (tp_nbr_slot_alive(t, i) && tp_age16(now, e->last) >= timeout) {
            lost[n_lost++] = t->id[i];
            t->alive &= ~NBR_BIT(i);
            if (!(e->flags & TP_NBR_SIDE)) { /* free the slot: the last entry takes it */
                --t->n;
                *e = t->e[t->n];
                t->id[i] = t->id[t->n];
                t->id[t->n] = TP_ROBOT_NONE;
                if (tp_nbr_slot_alive(t, t->n))
                    t->alive |= NBR_BIT(i);
                t->alive &= ~NBR_BIT(t->n);
                continue; /* look at the moved entry in this slot */
            }
        }
        i++;
    }
    return n_lost;
}
