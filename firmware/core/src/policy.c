/* policy.c - the patrol policies (see tripatrol/policy.h). */
#include "tripatrol/policy.h"

#include <string.h>

static const char *const policy_names[TP_POLICY_COUNT] = {
    "lrv-v", "lfv-v", "lrv-e", "lfv-e", "random", "rotor",
};

int tp_policy_from_name(const char *name)
{
    int p;
    if (name == NULL)
        return -1;
    for (p = 0; p < TP_POLICY_COUNT; p++)
        if (strcmp(name, policy_names[p]) == 0)
            return p;
    return -1;
}

const char *tp_policy_name(int policy)
{
    if (policy < 0 || policy >= TP_POLICY_COUNT)
        return NULL;
    return policy_names[policy];
}

int tp_policy_is_keyed(tp_policy p)
{
    return p == TP_POLICY_LRV_V || p == TP_POLICY_LFV_V || p == TP_POLICY_LRV_E ||
           p == TP_POLICY_LFV_E;
}

int tp_policy_on_edges(tp_policy p)
{
    return p == TP_POLICY_LRV_E || p == TP_POLICY_LFV_E;
}

tp_key tp_policy_key(tp_policy p, const tp_counter *c)
{
    /* "Least recently": the oldest last time wins; never (-1) maps to 0,
     * older than any real time.  "Least frequently": the smallest count. */
    if (p == TP_POLICY_LRV_V || p == TP_POLICY_LRV_E)
        return (tp_key)(c->last + 1);
    return (tp_key)c->count;
}

void tp_choice_init(tp_choice *c)
{
    c->best = UINT64_MAX;
    c->index = TP_CHOICE_NONE;
}

void tp_choice_offer(tp_choice *c, uint32_t index, tp_key key)
{
    /* Written to compile to conditional moves: which candidate wins is
     * data-dependent, and a mispredicted branch costs more than the scan. */
    const int better = key < c->best;
    c->best = better ? key : c->best;
    c->index = better ? index : c->index;
}

uint32_t tp_rotor_next(uint32_t *rotor, uint32_t degree)
{
    uint32_t i = *rotor;
    if (i >= degree) /* the vertex lost neighbours: restart the cycle */
        i = 0;
    *rotor = (i + 1 == degree) ? 0 : i + 1;
    return i;
}

void tp_rng_seed(tp_rng *rng, uint64_t seed)
{
    rng->state = seed;
}

uint64_t tp_rng_next(tp_rng *rng)
{
    uint64_t z = (rng->state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

uint32_t tp_rng_index(tp_rng *rng, uint32_t degree)
{
    uint64_t hi = tp_rng_next(rng) >> 32;
    return (uint32_t)((hi * (uint64_t)degree) >> 32);
}

tp_counter tp_counter_from16(int never, uint16_t age, uint16_t age_cap, uint16_t count,
                             uint16_t count_ref)
{
    tp_counter c;
    const uint16_t d = (uint16_t)(count - count_ref);
    if (age > age_cap)
        age = age_cap;
    c.last = never ? -1 : (int64_t)(age_cap - age);
    /* serial difference d as -2^15..2^15-1, shifted to 0..2^16-1 */
    c.count = (uint64_t)(uint16_t)(d ^ 0x8000u);
    return c;
}
