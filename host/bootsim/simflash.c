/* simflash.c - a simulated flash with power cuts (simflash.h). */
#include <string.h>

#include "simflash.h"

static int in_range(const tp_simflash *f, uint32_t addr, uint32_t n)
{
    return addr >= f->base && addr - f->base <= f->size && n <= f->size - (addr - f->base);
}

/* counts the operation; 1 when it may go ahead in full, 0 when it is the cut
 * one (half done by the caller), -1 when the power is gone */
static int power(tp_simflash *f)
{
    f->ops_done++;
    if (f->dead)
        return -1;
    if (f->cut_at != 0 && f->ops_done == f->cut_at) {
        f->dead = 1;
        return 0;
    }
    return 1;
}

static int sim_erase(void *ctx, uint32_t addr)
{
    tp_simflash *f = ctx;
    uint8_t *p;
    int p_ok;
    if (f->hook)
        f->hook(f->hook_ctx, TP_SIMFLASH_ERASE, addr, TP_SIMFLASH_PAGE);
    p_ok = power(f);
    if (p_ok < 0) {
        f->failed++;
        return -1;
    }
    if ((addr - f->base) % TP_SIMFLASH_PAGE != 0 || !in_range(f, addr, TP_SIMFLASH_PAGE)) {
        f->bad_addr++;
        f->failed++;
        return -1;
    }
    f->erases++;
    p = f->mem + (addr - f->base);
    if (p_ok == 0) {
        memset(p + (f->cut_mode == TP_SIMFLASH_CUT_HIGH ? TP_SIMFLASH_PAGE / 2u : 0), 0xFF,
               TP_SIMFLASH_PAGE / 2u);
        f->failed++;
        return -1;
    }
    memset(p, 0xFF, TP_SIMFLASH_PAGE);
    return 0;
}

static int sim_program(void *ctx, uint32_t addr, uint32_t word)
{
    tp_simflash *f = ctx;
    uint8_t *p;
    uint32_t old;
    int p_ok, i;
    if (f->hook)
        f->hook(f->hook_ctx, TP_SIMFLASH_PROGRAM, addr, 4u);
    p_ok = power(f);
    if (p_ok < 0) {
        f->failed++;
        return -1;
    }
    if ((addr & 3u) != 0 || !in_range(f, addr, 4u)) {
        f->bad_addr++;
        f->failed++;
        return -1;
    }
    p = f->mem + (addr - f->base);
    old = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
    if ((word & ~old) != 0) { /* would set a bit: flash cannot */
        f->set_bits++;
        f->failed++;
        return -1;
    }
    f->programs++;
    if (p_ok == 0) /* only half of the bits got there */
        word |= f->cut_mode == TP_SIMFLASH_CUT_HIGH ? 0x0000FFFFu : 0xFFFF0000u;
    word &= old;
    for (i = 0; i < 4; i++)
        p[i] = (uint8_t)(word >> (8 * i));
    if (p_ok == 0) {
        f->failed++;
        return -1;
    }
    return 0;
}

static void sim_read(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n)
{
    tp_simflash *f = ctx;
    if (f->hook)
        f->hook(f->hook_ctx, TP_SIMFLASH_READ, addr, n);
    f->reads++;
    if (!in_range(f, addr, n)) {
        f->bad_addr++;
        memset(dst, 0xFF, n);
        return;
    }
    memcpy(dst, f->mem + (addr - f->base), n);
}

void tp_simflash_init(tp_simflash *f, uint8_t *mem, uint32_t base, uint32_t size)
{
    memset(f, 0, sizeof *f);
    f->mem = mem;
    f->base = base;
    f->size = size;
    f->ops.erase = sim_erase;
    f->ops.program = sim_program;
    f->ops.read = sim_read;
    f->ops.ctx = f;
}

void tp_simflash_blank(tp_simflash *f)
{
    memset(f->mem, 0xFF, f->size);
}

void tp_simflash_cut(tp_simflash *f, uint32_t n, int mode)
{
    f->cut_at = n == 0 ? 0 : f->ops_done + n;
    f->cut_mode = (uint8_t)mode;
}

void tp_simflash_power_on(tp_simflash *f)
{
    f->dead = 0;
    f->cut_at = 0;
}
