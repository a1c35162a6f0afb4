/*
 * simflash.h - a simulated flash for host builds of the boot loader, with
 * flash's rules and power cuts on demand.
 *
 * The flash is a caller-owned byte array of `size` bytes standing at
 * address `base`, in pages of TP_SIMFLASH_PAGE bytes.  Give &f->ops to the
 * loader (tripatrol/bootflash.h).  Its rules: an erase sets a page to 0xFF;
 * a program of an aligned word can only clear bits (new = old & word), and
 * one that would set a bit is refused (returns < 0, counted in set_bits).
 * Operations outside the array or unaligned fail (counted in bad_addr);
 * reads there give 0xFF.
 *
 * Power cut: tp_simflash_cut(f, n, mode) makes the n-th erase or program
 * from now the last: it is left half done and fails, and every later erase
 * or program fails and changes nothing, until tp_simflash_power_on (the
 * reboot).  Half done, mode TP_SIMFLASH_CUT_LOW: an erase sets only the
 * page's first half to 0xFF, a program clears only the bits of the word's
 * low half-word; mode TP_SIMFLASH_CUT_HIGH: the second half, the high
 * half-word.  Reads go on working (what the test looks at after a cut).
 *
 * An optional hook sees every operation before it happens (to model time,
 * or to log); it cannot change the outcome.
 */
#ifndef TRIPATROL_SIMFLASH_H
#define TRIPATROL_SIMFLASH_H

#include <stdint.h>

#include "tripatrol/bootflash.h"

#define TP_SIMFLASH_PAGE 1024u

enum { TP_SIMFLASH_ERASE = 1, TP_SIMFLASH_PROGRAM, TP_SIMFLASH_READ };
enum { TP_SIMFLASH_CUT_LOW = 0, TP_SIMFLASH_CUT_HIGH = 1 };

/* op: TP_SIMFLASH_*; n: bytes read (1 page for an erase, 4 for a program) */
typedef void (*tp_simflash_hook)(void *hook_ctx, int op, uint32_t addr, uint32_t n);

typedef struct tp_simflash {
    tp_flash_ops ops;       /* what the loader calls (ctx is this simflash) */
    uint8_t *mem;
    uint32_t base;
    uint32_t size;
    uint32_t ops_done;      /* erases and programs attempted, powered or not */
    uint32_t erases;        /* erases carried out (the cut one included) */
    uint32_t programs;      /* programs carried out (the cut one included) */
    uint32_t reads;
    uint32_t set_bits;      /* programs refused: they would have set a bit */
    uint32_t bad_addr;      /* operations outside the array or unaligned */
    uint32_t failed;        /* erases and programs that returned < 0 */
    uint32_t cut_at;        /* ops_done value of the cut operation (0: none) */
    uint8_t cut_mode;       /* TP_SIMFLASH_CUT_* */
    uint8_t dead;           /* the power is gone */
    tp_simflash_hook hook;
    void *hook_ctx;
} tp_simflash;

/* Set up over mem (left as it is: tp_simflash_blank for a new chip). */
void tp_simflash_init(tp_simflash *f, uint8_t *mem, uint32_t base, uint32_t size);
/* Every byte 0xFF, as a chip from the factory (not an operation). */
void tp_simflash_blank(tp_simflash *f);
/* The n-th erase or program from now (n >= 1) is cut; n = 0 cancels a cut. */
void tp_simflash_cut(tp_simflash *f, uint32_t n, int mode);
/* Power back: operations work again, no cut pending.  Counters are kept. */
void tp_simflash_power_on(tp_simflash *f);

#endif /* TRIPATROL_SIMFLASH_H */
