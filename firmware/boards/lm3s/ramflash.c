/* ramflash.c - SRAM with flash's rules, for builds under QEMU (lm3s.h). */
#include <string.h>

#include "lm3s.h"
#include "tripatrol/bootflash.h"

static int rf_erase(void *ctx, uint32_t addr)
{
    const tp_lm3s_ramflash *r = (const tp_lm3s_ramflash *)ctx;
    if (addr < r->lo || addr >= r->hi || addr % r->page != 0 || r->hi - addr < r->page)
        return -1;
    memset((void *)(uintptr_t)addr, 0xFF, r->page);
    return 0;
}

static int rf_program(void *ctx, uint32_t addr, uint32_t word)
{
    const tp_lm3s_ramflash *r = (const tp_lm3s_ramflash *)ctx;
    if (addr < r->lo || addr >= r->hi || (addr & 3u) != 0)
        return -1;
    *(volatile uint32_t *)(uintptr_t)addr &= word; /* bits only go 1 -> 0 */
    return 0;
}

static void rf_read(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n)
{
    const tp_lm3s_ramflash *r = (const tp_lm3s_ramflash *)ctx;
    uint32_t in = 0;
    /* only the slots read: elsewhere reads erased (no bus fault) */
    if (addr >= r->lo && addr < r->hi)
        in = r->hi - addr < n ? r->hi - addr : n;
    if (in > 0)
        memcpy(dst, (const void *)(uintptr_t)addr, in);
    if (n > in)
        memset(dst + in, 0xFF, n - in);
}

void tp_lm3s_ramflash_init(tp_lm3s_ramflash *r, tp_flash_ops *ops, uint32_t lo, uint32_t hi,
                           uint32_t page)
{
    r->lo = lo;
    r->hi = hi;
    r->page = page;
    ops->erase = rf_erase;
    ops->program = rf_program;
    ops->read = rf_read;
    ops->ctx = r;
}
