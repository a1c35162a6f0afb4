/*
 * idmatch_simd.h - the host's fast path of tripatrol/idmatch.h: the same
 * masks, computed with SSE2 (x86) or NEON (64-bit ARM), for the emulator,
 * which looks up ids 10^7 times a second.  Included by idmatch.h when the
 * build defines TP_IDMATCH_SIMD; on a host with neither it leaves the plain
 * C in place.
 */
#ifndef TRIPATROL_IDMATCH_SIMD_H
#define TRIPATROL_IDMATCH_SIMD_H

#include <stdint.h>

#if defined(__SSE2__)
#define TP_IDMATCH_SSE2 1
#include <emmintrin.h>
#elif defined(__aarch64__) && defined(__ARM_NEON) && !defined(__ARM_BIG_ENDIAN)
#define TP_IDMATCH_NEON 1
#include <arm_neon.h>
#endif

#if defined(TP_IDMATCH_SSE2) || defined(TP_IDMATCH_NEON)
#define TP_IDMATCH_HAVE_SIMD 1

static inline uint32_t tp_idmatch16(const uint16_t *ids, int slots, uint16_t key)
{
    uint32_t hit = 0;
    int i;
#if defined(TP_IDMATCH_SSE2)
    /* the key broadcast from a register: _mm_set1_epi16 let GCC go through
     * a 16-bit store and a 32-bit load, which cannot be forwarded (a stall
     * per lookup) */
    const __m128i k = _mm_shuffle_epi32(_mm_shufflelo_epi16(_mm_cvtsi32_si128(key), 0), 0);
    for (i = 0; i < slots; i += 16) {
        const __m128i lo =
            _mm_cmpeq_epi16(_mm_loadu_si128((const __m128i *)(const void *)(ids + i)), k);
        const __m128i hi =
            _mm_cmpeq_epi16(_mm_loadu_si128((const __m128i *)(const void *)(ids + i + 8)), k);
        /* equal lanes are -1: packed to bytes, their sign bits are the mask */
        hit |= (uint32_t)_mm_movemask_epi8(_mm_packs_epi16(lo, hi)) << i;
    }
#else /* TP_IDMATCH_NEON */
    /* equal lanes are all ones: keep each lane's own bit and add them up */
    const uint16x8_t k = vdupq_n_u16(key);
    const uint16x8_t bit =
        vcombine_u16(vcreate_u16(0x0008000400020001ull), vcreate_u16(0x0080004000200010ull));
    for (i = 0; i < slots; i += 8)
        hit |= (uint32_t)vaddvq_u16(vandq_u16(vceqq_u16(vld1q_u16(ids + i), k), bit)) << i;
#endif
    return hit;
}

static inline uint32_t tp_idmatch32(const uint32_t *ids, int slots, uint32_t key)
{
    uint32_t hit = 0;
    int i;
#if defined(TP_IDMATCH_SSE2)
    const __m128i k = _mm_shuffle_epi32(_mm_cvtsi32_si128((int)key), 0);
    for (i = 0; i < slots; i += 16) {
        const __m128i *p = (const __m128i *)(const void *)(ids + i);
        const __m128i a = _mm_cmpeq_epi32(_mm_loadu_si128(p), k);
        const __m128i b = _mm_cmpeq_epi32(_mm_loadu_si128(p + 1), k);
        const __m128i c = _mm_cmpeq_epi32(_mm_loadu_si128(p + 2), k);
        const __m128i d = _mm_cmpeq_epi32(_mm_loadu_si128(p + 3), k);
        hit |= (uint32_t)_mm_movemask_epi8(
                   _mm_packs_epi16(_mm_packs_epi32(a, b), _mm_packs_epi32(c, d)))
               << i;
    }
#else /* TP_IDMATCH_NEON */
    const uint32x4_t k = vdupq_n_u32(key);
    const uint32x4_t bit =
        vcombine_u32(vcreate_u32(0x0000000200000001ull), vcreate_u32(0x0000000800000004ull));
    for (i = 0; i < slots; i += 4)
        hit |= (uint32_t)vaddvq_u32(vandq_u32(vceqq_u32(vld1q_u32(ids + i), k), bit)) << i;
#endif
    return hit;
}

#endif /* SSE2 or NEON */

#endif /* TRIPATROL_IDMATCH_SIMD_H */
