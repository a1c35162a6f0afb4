/*
 * lm3s_flash_model.h - a register-level model of the Stellaris LM3S flash
 * controller, for testing firmware/drivers/lm3s_flash on the host.
 *
 * What it models (from the LM3S8962 data sheet's facts, not from the
 * driver's header):
 *   - the array: `size` bytes from address 0, erased = 0xFF, 1 KB pages;
 *     programming a word ANDs it in (a 0 bit never goes back to 1);
 *   - FMA, FMD, FMC, FCRIS, FCIM, FCMISC at 0x400FD000 and USECRL at
 *     0x400FE140;
 *   - FMC: a write without the key 0xA442 in bits 31:16 does nothing
 *     (counted); with it, one command bit (WRITE the word FMD at FMA,
 *     ERASE the page holding FMA, MERASE, COMT) starts an operation whose
 *     bit reads 1 for `busy_reads` reads of FMC, then the operation takes
 *     effect and the bit clears (`stuck`: it never does);
 *   - FCRIS: ARIS (bit 0) when an operation's address is past the array or
 *     in a protected page (`prot_lo`..`prot_hi`, as FMPPE would make it),
 *     and then nothing is written; PRIS (bit 1) when one finished; FCMISC
 *     writes of 1 clear them.
 *
 * What it flags (misuse[], by kind): a register written while an
 * operation is in progress, an FMC command with more than one bit, an
 * operation started with USECRL not matching `usecrl_expect`, an
 * unaligned FMA, a mass erase, an offset that is not a register, and a
 * program over a word whose 0 bits the new value would set (a write that
 * needed an erase first).
 *
 * Not modelled: timing in microseconds, the interrupt line, the
 * protection registers themselves (FMPRE/FMPPE), COMT's effect.
 */
#ifndef TRIPATROL_LM3S_FLASH_MODEL_H
#define TRIPATROL_LM3S_FLASH_MODEL_H

#include <stdint.h>

enum tp_lm3s_flash_misuse {
    TP_LM3S_FMIS_BUSY = 0,      /* FMA/FMD/FMC written during an operation */
    TP_LM3S_FMIS_BITS = 1,      /* more than one command bit */
    TP_LM3S_FMIS_USECRL = 2,    /* an operation with USECRL wrong */
    TP_LM3S_FMIS_ALIGN = 3,     /* FMA not aligned for the operation */
    TP_LM3S_FMIS_MERASE = 4,    /* a mass erase */
    TP_LM3S_FMIS_OFFSET = 5,    /* not a register */
    TP_LM3S_FMIS_OVERPROG = 6,  /* programming 1 over a 0 bit */
    TP_LM3S_FMIS_COUNT = 7
};

typedef struct tp_lm3s_flash_model {
    uint8_t *mem;             /* the array (the test owns it) */
    uint32_t size;
    uint32_t fma, fmd, fcris, fcim, usecrl;
    uint32_t op;              /* the command bit in progress, 0 when idle */
    uint32_t op_addr, op_data;
    unsigned busy_left;       /* FMC reads that still show the bit */
    unsigned busy_reads;      /* default 3 */
    int stuck;                /* the bit never clears */
    uint32_t prot_lo, prot_hi;  /* a protected range (ARIS), empty by default */
    uint32_t usecrl_expect;   /* 49: 50 MHz */
    /* bookkeeping */
    unsigned misuse[TP_LM3S_FMIS_COUNT];
    unsigned no_key, erases, programs, violations, fmc_reads;
    int quiet;
} tp_lm3s_flash_model;

void tp_lm3s_flash_model_reset(tp_lm3s_flash_model *m, uint8_t *mem, uint32_t size);
void tp_lm3s_flash_model_attach(tp_lm3s_flash_model *m);
unsigned tp_lm3s_flash_model_misuse_total(const tp_lm3s_flash_model *m);

/* The driver's register and array accesses (through the hooks below). */
uint32_t tp_lm3s_flash_model_rd(uint32_t addr);
void tp_lm3s_flash_model_wr(uint32_t addr, uint32_t v);
void tp_lm3s_flash_model_read(uint32_t addr, uint8_t *dst, uint32_t n);

#ifdef TP_LM3S_FLASH_MODEL_HOOKS
#define TP_LM3S_FLASH_RD(addr) tp_lm3s_flash_model_rd((uint32_t)(addr))
#define TP_LM3S_FLASH_WR(addr, v) tp_lm3s_flash_model_wr((uint32_t)(addr), (uint32_t)(v))
#define TP_LM3S_FLASH_READ(addr, dst, n) tp_lm3s_flash_model_read((uint32_t)(addr), (dst), (n))
#endif

#endif
