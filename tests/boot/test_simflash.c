/* test_simflash.c - the simulated flash keeps flash's rules and loses power
 * where it is told to (host/bootsim/simflash.h). */
#include <string.h>

#include "check.h"
#include "simflash.h"

#define BASE 0x8000u
#define SIZE (4u * TP_SIMFLASH_PAGE)
static uint8_t mem[SIZE];

struct seen { int ops[4]; uint32_t last_addr; };

static void hook(void *ctx, int op, uint32_t addr, uint32_t n)
{
    struct seen *s = ctx;
    (void)n;
    s->ops[op]++;
    s->last_addr = addr;
}

static uint32_t word_at(uint32_t addr)
{
    const uint8_t *p = mem + (addr - BASE);
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void test_rules(void)
{
    tp_simflash f;
    uint8_t b[8];
    memset(mem, 0x5A, sizeof mem);
    tp_simflash_init(&f, mem, BASE, SIZE);
    CHECK_EQ(mem[0], 0x5A); /* init leaves the contents */
    CHECK_EQ(f.ops.erase(f.ops.ctx, BASE + TP_SIMFLASH_PAGE), 0);
    CHECK_EQ(mem[TP_SIMFLASH_PAGE], 0xFF);
    CHECK_EQ(mem[2 * TP_SIMFLASH_PAGE - 1], 0xFF);
    CHECK_EQ(mem[TP_SIMFLASH_PAGE - 1], 0x5A);
    CHECK_EQ(mem[2 * TP_SIMFLASH_PAGE], 0x5A);
    CHECK_EQ(f.ops.program(f.ops.ctx, BASE + TP_SIMFLASH_PAGE, 0x12345678u), 0);
    CHECK_EQ(word_at(BASE + TP_SIMFLASH_PAGE), 0x12345678u);
    CHECK_EQ(f.ops.program(f.ops.ctx, BASE + TP_SIMFLASH_PAGE, 0x02040608u), 0); /* clears only */
    CHECK_EQ(word_at(BASE + TP_SIMFLASH_PAGE), 0x02040608u);
    CHECK(f.ops.program(f.ops.ctx, BASE + TP_SIMFLASH_PAGE, 0x12345678u) < 0); /* would set bits */
    CHECK_EQ(word_at(BASE + TP_SIMFLASH_PAGE), 0x02040608u);
    CHECK_EQ(f.set_bits, 1);
    CHECK(f.ops.program(f.ops.ctx, BASE + TP_SIMFLASH_PAGE + 2, 0) < 0); /* unaligned */
    CHECK(f.ops.program(f.ops.ctx, BASE + SIZE, 0) < 0);                /* past the end */
    CHECK(f.ops.erase(f.ops.ctx, BASE + 4) < 0);                       /* not a page */
    CHECK(f.ops.erase(f.ops.ctx, BASE - TP_SIMFLASH_PAGE) < 0);
    CHECK_EQ(f.bad_addr, 4);
    f.ops.read(f.ops.ctx, BASE + TP_SIMFLASH_PAGE, b, 4);
    CHECK(memcmp(b, "\x08\x06\x04\x02", 4) == 0);
    f.ops.read(f.ops.ctx, BASE + SIZE - 4, b, 8); /* partly outside: 0xFF, counted */
    CHECK_EQ(b[7], 0xFF);
    CHECK_EQ(f.bad_addr, 5);
    CHECK_EQ(f.erases, 1);
    CHECK_EQ(f.programs, 2);
    CHECK_EQ(f.ops_done, 8);
    tp_simflash_blank(&f);
    CHECK_EQ(mem[0], 0xFF);
    CHECK_EQ(mem[SIZE - 1], 0xFF);
}

static void test_power_cuts(void)
{
    tp_simflash f;
    struct seen s;
    memset(&s, 0, sizeof s);
    memset(mem, 0x00, sizeof mem);
    tp_simflash_init(&f, mem, BASE, SIZE);
    f.hook = hook;
    f.hook_ctx = &s;
    /* the second operation from now is cut: an erase, its first half only */
    tp_simflash_cut(&f, 2, TP_SIMFLASH_CUT_LOW);
    CHECK_EQ(f.ops.erase(f.ops.ctx, BASE), 0);
    CHECK(f.ops.erase(f.ops.ctx, BASE + TP_SIMFLASH_PAGE) < 0);
    CHECK_EQ(mem[TP_SIMFLASH_PAGE], 0xFF);
    CHECK_EQ(mem[TP_SIMFLASH_PAGE + TP_SIMFLASH_PAGE / 2 - 1], 0xFF);
    CHECK_EQ(mem[TP_SIMFLASH_PAGE + TP_SIMFLASH_PAGE / 2], 0x00);
    CHECK(f.dead);
    /* the power is gone: nothing works, nothing changes */
    CHECK(f.ops.erase(f.ops.ctx, BASE + 2 * TP_SIMFLASH_PAGE) < 0);
    CHECK_EQ(mem[2 * TP_SIMFLASH_PAGE], 0x00);
    CHECK(f.ops.program(f.ops.ctx, BASE, 0x11111111u) < 0);
    CHECK_EQ(word_at(BASE), 0xFFFFFFFFu);
    CHECK_EQ(f.failed, 3);
    tp_simflash_power_on(&f);
    CHECK_EQ(f.ops.program(f.ops.ctx, BASE, 0xFFFF1111u), 0);
    /* a program cut: only the low half-word, then the high one */
    tp_simflash_cut(&f, 1, TP_SIMFLASH_CUT_LOW);
    CHECK(f.ops.program(f.ops.ctx, BASE + 4, 0x12345678u) < 0);
    CHECK_EQ(word_at(BASE + 4), 0xFFFF5678u);
    tp_simflash_power_on(&f);
    tp_simflash_cut(&f, 1, TP_SIMFLASH_CUT_HIGH);
    CHECK(f.ops.program(f.ops.ctx, BASE + 8, 0x12345678u) < 0);
    CHECK_EQ(word_at(BASE + 8), 0x1234FFFFu);
    tp_simflash_power_on(&f);
    tp_simflash_cut(&f, 1, TP_SIMFLASH_CUT_HIGH);
    CHECK(f.ops.erase(f.ops.ctx, BASE + 3 * TP_SIMFLASH_PAGE) < 0);
    CHECK_EQ(mem[3 * TP_SIMFLASH_PAGE], 0x00);
    CHECK_EQ(mem[4 * TP_SIMFLASH_PAGE - 1], 0xFF);
    tp_simflash_power_on(&f);
    /* a cut cancelled */
    tp_simflash_cut(&f, 1, TP_SIMFLASH_CUT_LOW);
    tp_simflash_cut(&f, 0, TP_SIMFLASH_CUT_LOW);
    CHECK_EQ(f.ops.program(f.ops.ctx, BASE + 12, 0), 0);
    CHECK_EQ(s.ops[TP_SIMFLASH_ERASE], 4);
    CHECK_EQ(s.ops[TP_SIMFLASH_PROGRAM], 5);
    CHECK_EQ(s.last_addr, BASE + 12);
}

int main(void)
{
    RUN(test_rules);
    RUN(test_power_cuts);
    return check_report("test_simflash");
}
