/* Unit tests of the policy functions (firmware/core/src/policy.c). */
#include <string.h>

#include "check.h"
#include "tripatrol/policy.h"

static void test_names_round_trip(void)
{
    int p;
    for (p = 0; p < TP_POLICY_COUNT; p++)
        CHECK_EQ(tp_policy_from_name(tp_policy_name(p)), p);
    CHECK(strcmp(tp_policy_name(TP_POLICY_LFV_E), "lfv-e") == 0);
    CHECK_EQ(tp_policy_from_name("LRV-V"), -1);
    CHECK_EQ(tp_policy_from_name(""), -1);
    CHECK_EQ(tp_policy_from_name(NULL), -1);
    CHECK(tp_policy_name(-1) == NULL);
    CHECK(tp_policy_name(TP_POLICY_COUNT) == NULL);
}

static void test_policy_classes(void)
{
    CHECK(tp_policy_is_keyed(TP_POLICY_LRV_V) && tp_policy_is_keyed(TP_POLICY_LFV_E));
    CHECK(!tp_policy_is_keyed(TP_POLICY_RANDOM) && !tp_policy_is_keyed(TP_POLICY_ROTOR));
    CHECK(tp_policy_on_edges(TP_POLICY_LRV_E) && tp_policy_on_edges(TP_POLICY_LFV_E));
    CHECK(!tp_policy_on_edges(TP_POLICY_LRV_V) && !tp_policy_on_edges(TP_POLICY_LFV_V));
}

static void test_keys(void)
{
    tp_counter never = {-1, 0}, old = {3, 9}, recent = {10, 1};
    /* least recently: never < old < recent */
    CHECK(tp_policy_key(TP_POLICY_LRV_V, &never) < tp_policy_key(TP_POLICY_LRV_V, &old));
    CHECK(tp_policy_key(TP_POLICY_LRV_E, &old) < tp_policy_key(TP_POLICY_LRV_E, &recent));
    CHECK_EQ(tp_policy_key(TP_POLICY_LRV_V, &never), 0);
    /* least frequently: by count, whatever the time */
    CHECK(tp_policy_key(TP_POLICY_LFV_V, &recent) < tp_policy_key(TP_POLICY_LFV_V, &old));
    CHECK_EQ(tp_policy_key(TP_POLICY_LFV_E, &old), 9);
}

static void test_choice_ties_go_to_the_first_offered(void)
{
    tp_choice c;
    tp_choice_init(&c);
    CHECK_EQ(c.index, TP_CHOICE_NONE);
    tp_choice_offer(&c, 4, 7);
    tp_choice_offer(&c, 5, 7);
    tp_choice_offer(&c, 6, 9);
    CHECK_EQ(c.index, 4);
    tp_choice_offer(&c, 8, 2);
    tp_choice_offer(&c, 9, 2);
    CHECK_EQ(c.index, 8);
    CHECK_EQ(c.best, 2);
}

static void test_rotor_cycles_through_neighbours(void)
{
    uint32_t rotor = 0;
    CHECK_EQ(tp_rotor_next(&rotor, 3), 0);
    CHECK_EQ(tp_rotor_next(&rotor, 3), 1);
    CHECK_EQ(tp_rotor_next(&rotor, 3), 2);
    CHECK_EQ(tp_rotor_next(&rotor, 3), 0);
    rotor = 7; /* out of range (the vertex lost neighbours): restart */
    CHECK_EQ(tp_rotor_next(&rotor, 2), 0);
    CHECK_EQ(rotor, 1);
    rotor = 0;
    CHECK_EQ(tp_rotor_next(&rotor, 1), 0);
    CHECK_EQ(rotor, 0);
}

static void test_rng_is_reproducible_and_in_range(void)
{
    tp_rng a, b;
    uint32_t hist[3] = {0, 0, 0};
    int i;
    tp_rng_seed(&a, 42);
    tp_rng_seed(&b, 42);
    for (i = 0; i < 1000; i++)
        CHECK(tp_rng_next(&a) == tp_rng_next(&b));
    /* splitmix64's published first output for seed 0 */
    tp_rng_seed(&a, 0);
    CHECK(tp_rng_next(&a) == 0xE220A8397B1DCDAFULL);
    for (i = 0; i < 30000; i++) {
        uint32_t k = tp_rng_index(&a, 3);
        CHECK(k < 3);
        if (k < 3)
            hist[k]++;
    }
    for (i = 0; i < 3; i++)
        CHECK(hist[i] > 9500 && hist[i] < 10500);
    CHECK_EQ(tp_rng_index(&a, 1), 0);
}

int main(void)
{
    RUN(test_names_round_trip);
    RUN(test_policy_classes);
    RUN(test_keys);
    RUN(test_choice_ties_go_to_the_first_offered);
    RUN(test_rotor_cycles_through_neighbours);
    RUN(test_rng_is_reproducible_and_in_range);
    return check_report("test_policy");
}
