/*
 * tripatrol/policy.h - the patrol policies of the seed paper, once.
 *
 * This is the single implementation of "where does a patroller go next".
 * The graph-level kernel (host/csrc/kernel.c) and the robot firmware both
 * call it, so a policy cannot drift between simulation and robot.
 *
 * A decision is a scan over the candidate neighbours of the current vertex,
 * offered in increasing vertex id.  Each candidate is given a key; the
 * candidate with the smallest key wins and ties go to the first offered
 * (the smallest id), as docs/SEMANTICS.md requires.
 *
 * C99, no allocation, no globals, no floating point.
 */
#ifndef TRIPATROL_POLICY_H
#define TRIPATROL_POLICY_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum tp_policy {
    TP_POLICY_LRV_V = 0,  /* least recently visited vertex   */
    TP_POLICY_LFV_V = 1,  /* least frequently visited vertex */
    TP_POLICY_LRV_E = 2,  /* least recently used edge        */
    TP_POLICY_LFV_E = 3,  /* least frequently used edge      */
    TP_POLICY_RANDOM = 4, /* seeded uniform random walk     */
    TP_POLICY_ROTOR = 5,  /* rotor-router                    */
    TP_POLICY_COUNT = 6
} tp_policy;

/* Time and count of one counted object (a vertex or an edge).
 * last == -1 means never.  64-bit on the host; the firmware keeps 16-bit
 * wrap-safe copies and maps them into keys with the same ordering. */
typedef struct tp_counter {
    int64_t last;
    uint64_t count;
} tp_counter;

/* Smaller key = preferred.  Keys are < UINT64_MAX. */
typedef uint64_t tp_key;

/* Policy name ("lrv-v", ...) to enum; returns -1 for an unknown name. */
int tp_policy_from_name(const char *name);
/* Enum to its canonical name; NULL when out of range. */
const char *tp_policy_name(int policy);

/* 1 for the four policies of the exact contract (counter-keyed). */
int tp_policy_is_keyed(tp_policy p);
/* 1 when the policy keys candidates by the connecting edge, 0 by vertex. */
int tp_policy_on_edges(tp_policy p);

/* Key of one candidate under a keyed policy, from the counter the policy
 * reads (the candidate vertex's, or the connecting edge's). */
tp_key tp_policy_key(tp_policy p, const tp_counter *c);

/* A running minimum over candidates offered in increasing id order. */
typedef struct tp_choice {
    tp_key best;
    uint32_t index; /* TP_CHOICE_NONE until a candidate was offered */
} tp_choice;
#define TP_CHOICE_NONE UINT32_MAX

void tp_choice_init(tp_choice *c);
/* Offer candidate number `index` with its key.  Strictly smaller wins, so
 * the first offered of equal keys (the smallest id) is kept. */
void tp_choice_offer(tp_choice *c, uint32_t index, tp_key key);

/* Rotor-router: `*rotor` points into the sorted neighbour list of a vertex
 * of degree `degree` (> 0).  Returns the pointed index and advances it. */
uint32_t tp_rotor_next(uint32_t *rotor, uint32_t degree);

/* Seeded random walk: a small, fast, reproducible generator (splitmix64).
 * The same seed gives the same walk on every platform. */
typedef struct tp_rng {
    uint64_t state;
} tp_rng;

void tp_rng_seed(tp_rng *rng, uint64_t seed);
uint64_t tp_rng_next(tp_rng *rng);
/* Uniform index in [0, degree), degree > 0 (Lemire's multiply-shift). */
uint32_t tp_rng_index(tp_rng *rng, uint32_t degree);

/* ---- Firmware counters: 16-bit, wrap-safe ---------------------------
 * The robots keep times and counts in 16 bits (types.h).  This maps one
 * such counter to a tp_counter whose tp_policy_key orders candidates as the
 * unbounded counters would, so the firmware decides with the very same
 * tp_policy_key / tp_choice_offer as the kernel:
 *   last  = -1 (never) when `never`, else age_cap - min(age, age_cap),
 *           where age = now - last_time mod 2^16: older is smaller, and
 *           never is older than any time;
 *   count = 2^15 + (count - count_ref) as a serial difference (-2^15..2^15-1).
 * The order equals the unbounded one when, within one decision, every age
 * is at most age_cap, and every count lies within 2^15 - 1 of count_ref
 * (the firmware takes the first candidate's count): see docs/FIRMWARE.md. */
tp_counter tp_counter_from16(int never, uint16_t age, uint16_t age_cap, uint16_t count,
                             uint16_t count_ref);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_POLICY_H */
