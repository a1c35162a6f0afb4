/*
 * lm3s_flash.h - the boot loader's flash operations (tripatrol/bootflash.h)
 * over the Stellaris LM3S flash controller (LM3S8962, LM3S6965: 1 KB erase
 * pages, 32-bit program words, registers at 0x400FD000).
 *
 * An operation: clear the status (FCMISC), address in FMA (and the word in
 * FMD), then the key 0xA442 in FMC's bits 31:16 with one command bit
 * (WRITE or ERASE); the bit reads back 1 until the controller is done.  The
 * wait is bounded (TP_LM3S_FLASH_POLLS reads): a controller that never
 * finishes gives an error, not a hang.  Afterwards FCRIS.ARIS (an access
 * violation: a protected page, an address past the flash) makes the
 * operation fail.  USECRL (system clock in MHz - 1) times program and
 * erase: tp_lm3s_flash_init sets it.
 *
 * The driver only touches [lo, hi): the range the board gives (the loader
 * keeps its own region out of it), page-aligned for erase, word-aligned
 * for program; anything else is refused before a register is touched.
 * It never issues a mass erase.
 *
 * On a robot, code running from flash stalls while the flash is erased or
 * programmed (a page erase takes milliseconds): the loader is polled and
 * its protocols stop-and-wait (no byte comes while it writes), so the
 * stall costs nothing but time.  Interrupts that could run from flash
 * meanwhile are the caller's business (the loader keeps them off).
 *
 * Register access goes through TP_LM3S_FLASH_RD(addr) and
 * TP_LM3S_FLASH_WR(addr, value), reads of the flash array through
 * TP_LM3S_FLASH_READ(addr, dst, n); a build may define them (the host test
 * points them at a register model).  The defaults are volatile 32-bit
 * accesses and a memcpy from the memory-mapped flash.
 */
#ifndef TRIPATROL_LM3S_FLASH_H
#define TRIPATROL_LM3S_FLASH_H

#include <stdint.h>

#include "tripatrol/bootflash.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the controller (LM3S8962 data sheet, Internal Memory chapter) ------ */
#define TP_LM3S_FLASH_CTRL 0x400FD000u
#define TP_LM3S_FLASH_FMA (TP_LM3S_FLASH_CTRL + 0x000u)
#define TP_LM3S_FLASH_FMD (TP_LM3S_FLASH_CTRL + 0x004u)
#define TP_LM3S_FLASH_FMC (TP_LM3S_FLASH_CTRL + 0x008u)
#define TP_LM3S_FLASH_FCRIS (TP_LM3S_FLASH_CTRL + 0x00Cu)
#define TP_LM3S_FLASH_FCIM (TP_LM3S_FLASH_CTRL + 0x010u)
#define TP_LM3S_FLASH_FCMISC (TP_LM3S_FLASH_CTRL + 0x014u)
#define TP_LM3S_FLASH_USECRL 0x400FE140u

#define TP_LM3S_FLASH_KEY 0xA4420000u
#define TP_LM3S_FLASH_FMC_WRITE 0x1u
#define TP_LM3S_FLASH_FMC_ERASE 0x2u
#define TP_LM3S_FLASH_FMC_MERASE 0x4u
#define TP_LM3S_FLASH_FMC_COMT 0x8u
#define TP_LM3S_FLASH_ARIS 0x1u /* FCRIS, FCMISC: access violation */
#define TP_LM3S_FLASH_PRIS 0x2u /* FCRIS, FCMISC: programming done */

#define TP_LM3S_FLASH_PAGE 1024u
#define TP_LM3S_FLASH_SIZE_8962 0x40000u /* 256 KB */

#ifndef TP_LM3S_FLASH_POLLS
/* reads of FMC before an operation is given up: far beyond a page erase
 * (the data sheet's worst case is tens of ms; a read takes >= 4 cycles,
 * so this is > 0.3 s at 50 MHz) */
#define TP_LM3S_FLASH_POLLS 4000000u
#endif

/* Errors (negative), as tp_flash_ops wants them */
enum {
    TP_LM3S_FLASH_EREFUSED = -1, /* outside [lo, hi) or unaligned: nothing done */
    TP_LM3S_FLASH_ETIMEOUT = -2, /* the command bit never cleared */
    TP_LM3S_FLASH_EACCESS = -3   /* the controller flagged an access violation */
};

typedef struct tp_lm3s_flash_stats {
    uint32_t erases, programs; /* operations that succeeded */
    uint32_t refused, timeouts, violations;
} tp_lm3s_flash_stats;

typedef struct tp_lm3s_flash {
    uint32_t lo, hi; /* the writable range */
    uint32_t polls;  /* the bound of the busy wait */
    tp_lm3s_flash_stats stats;
} tp_lm3s_flash;

/* Set USECRL for a system clock of sysclk_hz (>= 1 MHz) and take the
 * writable range [lo, hi) (page-aligned, hi at most the flash's size).
 * Returns 0, or -1 for a bad range or clock (nothing touched). */
int tp_lm3s_flash_init(tp_lm3s_flash *f, uint32_t sysclk_hz, uint32_t lo, uint32_t hi);

/* The tp_flash_ops over f. */
void tp_lm3s_flash_ops(tp_lm3s_flash *f, tp_flash_ops *ops);

/* The operations themselves (ctx: the tp_lm3s_flash). */
int tp_lm3s_flash_erase(void *ctx, uint32_t addr);
int tp_lm3s_flash_program(void *ctx, uint32_t addr, uint32_t word);
/* n bytes from addr: anywhere below hi (the loader's own region too); a
 * byte at or past hi reads 0xFF, as erased flash (never a bus fault). */
void tp_lm3s_flash_read(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_LM3S_FLASH_H */
