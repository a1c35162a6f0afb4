/*
 * tripatrol/idmatch.h - which slots of a short id array hold a given id.
 *
 * The neighbour table and the triangle table keep their ids in arrays of
 * their own, and every message a robot hears is looked up in one of them.
 * The slot a sender or a triangle sits in is unpredictable, so a scan that
 * stops at the match costs a mispredicted branch per lookup; these compare
 * every slot and return a bit mask instead (bit i: slot i matches), and
 * the caller takes the lowest bit below its count.
 *
 * The robot compares in plain C.  The emulator's host may compare 8 or 16
 * slots a few instructions at a time (below); every way gives the same
 * mask, and tests/c runs the table tests both ways.  Arrays are padded to
 * TP_IDMATCH_PAD slots.
 */
#ifndef TRIPATROL_IDMATCH_H
#define TRIPATROL_IDMATCH_H

#include <stdint.h>

/* A platform may supply faster lookups with the same contract: its build
 * defines TP_IDMATCH_SIMD as the name of the header that has them (the
 * host's emulator: SSE2 or NEON), which defines tp_idmatch16 and
 * tp_idmatch32 and sets TP_IDMATCH_HAVE_SIMD.  The core names no such file
 * and the robot pays nothing.  TP_IDMATCH_PORTABLE forces the plain C. */
#if defined(TP_IDMATCH_SIMD) && !defined(TP_IDMATCH_PORTABLE)
#include TP_IDMATCH_SIMD
#endif

/* Slots an array must have for n ids: whole groups of 16. */
#define TP_IDMATCH_PAD(n) (((n) + 15) / 16 * 16)

/* Bit i set when ids[i] == key, for i < slots (slots <= 32, a multiple of
 * 16: a padded array). */
#ifndef TP_IDMATCH_HAVE_SIMD
static inline uint32_t tp_idmatch16(const uint16_t *ids, int slots, uint16_t key)
{
    uint32_t hit = 0;
    int i;
    for (i = 0; i < slots; i++)
        hit |= (uint32_t)(ids[i] == key) << i;
    return hit;
}

static inline uint32_t tp_idmatch32(const uint32_t *ids, int slots, uint32_t key)
{
    uint32_t hit = 0;
    int i;
    for (i = 0; i < slots; i++)
        hit |= (uint32_t)(ids[i] == key) << i;
    return hit;
}
#endif

/* The lowest slot of `hit` below `n`, or -1. */
static inline int tp_idmatch_first(uint32_t hit, int n)
{
    hit &= (uint32_t)(((uint64_t)1u << n) - 1u);
    if (hit == 0)
        return -1;
#if defined(__GNUC__)
    return __builtin_ctz(hit);
#else
    {
        int i = 0;
        while (!(hit & 1u)) {
            hit >>= 1;
            i++;
        }
        return i;
    }
#endif
}

#endif /* TRIPATROL_IDMATCH_H */
