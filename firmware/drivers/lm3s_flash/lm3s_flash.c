/* lm3s_flash.c - the LM3S flash controller as tp_flash_ops (lm3s_flash.h). */
#include "lm3s_flash.h"

#include <string.h>

/* ---- register and array access ---------------------------------------------
 * A build (the host test) may supply the three macros; otherwise these are
 * the Cortex-M3's: volatile words and the memory-mapped array. */
#ifndef TP_LM3S_FLASH_RD
#define TP_LM3S_FLASH_RD(addr) (*(volatile uint32_t *)(uintptr_t)(addr))
#endif
#ifndef TP_LM3S_FLASH_WR
#define TP_LM3S_FLASH_WR(addr, v) (*(volatile uint32_t *)(uintptr_t)(addr) = (uint32_t)(v))
#endif
#ifndef TP_LM3S_FLASH_READ
#define TP_LM3S_FLASH_READ(addr, dst, n) memcpy((dst), (const void *)(uintptr_t)(addr), (n))
#endif

int tp_lm3s_flash_init(tp_lm3s_flash *f, uint32_t sysclk_hz, uint32_t lo, uint32_t hi)
{
    const uint32_t mhz = sysclk_hz / 1000000u;
    if (mhz == 0 || mhz > 256u || lo >= hi || hi > TP_LM3S_FLASH_SIZE_8962 ||
        lo % TP_LM3S_FLASH_PAGE != 0 || hi % TP_LM3S_FLASH_PAGE != 0)
        return -1;
    memset(f, 0, sizeof *f);
    f->lo = lo;
    f->hi = hi;
    f->polls = TP_LM3S_FLASH_POLLS;
    TP_LM3S_FLASH_WR(TP_LM3S_FLASH_USECRL, mhz - 1u);
    TP_LM3S_FLASH_WR(TP_LM3S_FLASH_FCIM, 0); /* polled: no flash interrupt */
    TP_LM3S_FLASH_WR(TP_LM3S_FLASH_FCMISC, TP_LM3S_FLASH_ARIS | TP_LM3S_FLASH_PRIS);
    return 0;
}

void tp_lm3s_flash_ops(tp_lm3s_flash *f, tp_flash_ops *ops)
{
    ops->erase = tp_lm3s_flash_erase;
    ops->program = tp_lm3s_flash_program;
    ops->read = tp_lm3s_flash_read;
    ops->ctx = f;
}

/* One command: FMA (and FMD) are written by the caller; start it, wait for
 * its bit to clear (bounded), then look at the access-violation flag. */
static int flash_command(tp_lm3s_flash *f, uint32_t bit)
{
    uint32_t n;
    TP_LM3S_FLASH_WR(TP_LM3S_FLASH_FMC, TP_LM3S_FLASH_KEY | bit);
    for (n = 0; n < f->polls; n++)
        if ((TP_LM3S_FLASH_RD(TP_LM3S_FLASH_FMC) & bit) == 0)
            break;
    if (n == f->polls) {
        f->stats.timeouts++;
        return TP_LM3S_FLASH_ETIMEOUT;
    }
    if (TP_LM3S_FLASH_RD(TP_LM3S_FLASH_FCRIS) & TP_LM3S_FLASH_ARIS) {
        TP_LM3S_FLASH_WR(TP_LM3S_FLASH_FCMISC, TP_LM3S_FLASH_ARIS | TP_LM3S_FLASH_PRIS);
        f->stats.violations++;
        return TP_LM3S_FLASH_EACCESS;
    }
    TP_LM3S_FLASH_WR(TP_LM3S_FLASH_FCMISC, TP_LM3S_FLASH_ARIS | TP_LM3S_FLASH_PRIS);
    return 0;
}

/* Clear a violation left from before, so the one seen is this operation's. */
static void flash_clear(void)
{
    TP_LM3S_FLASH_WR(TP_LM3S_FLASH_FCMISC, TP_LM3S_FLASH_ARIS | TP_LM3S_FLASH_PRIS);
}

int tp_lm3s_flash_erase(void *ctx, uint32_t addr)
{
    tp_lm3s_flash *f = (tp_lm3s_flash *)ctx;
    int rc;
    if (addr < f->lo || addr >= f->hi || addr % TP_LM3S_FLASH_PAGE != 0) {
        f->stats.refused++;
        return TP_LM3S_FLASH_EREFUSED;
    }
    flash_clear();
    TP_LM3S_FLASH_WR(TP_LM3S_FLASH_FMA, addr);
    rc = flash_command(f, TP_LM3S_FLASH_FMC_ERASE);
    if (rc == 0)
        f->stats.erases++;
    return rc;
}

int tp_lm3s_flash_program(void *ctx, uint32_t addr, uint32_t word)
{
    tp_lm3s_flash *f = (tp_lm3s_flash *)ctx;
    int rc;
    if (addr < f->lo || addr >= f->hi || (addr & 3u) != 0) {
        f->stats.refused++;
        return TP_LM3S_FLASH_EREFUSED;
    }
    flash_clear();
    TP_LM3S_FLASH_WR(TP_LM3S_FLASH_FMA, addr);
    TP_LM3S_FLASH_WR(TP_LM3S_FLASH_FMD, word);
    rc = flash_command(f, TP_LM3S_FLASH_FMC_WRITE);
    if (rc == 0)
        f->stats.programs++;
    return rc;
}

void tp_lm3s_flash_read(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n)
{
    const tp_lm3s_flash *f = (const tp_lm3s_flash *)ctx;
    uint32_t in = 0;
    if (addr < f->hi)
        in = f->hi - addr < n ? f->hi - addr : n;
    if (in > 0)
        TP_LM3S_FLASH_READ(addr, dst, in);
    if (n > in)
        memset(dst + in, 0xFF, n - in);
}
