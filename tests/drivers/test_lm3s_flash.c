/* test_lm3s_flash.c - the LM3S flash driver (firmware/drivers/lm3s_flash)
 * against the register model (lm3s_flash_model.c).
 *
 * The driver is built with TP_LM3S_FLASH_MODEL_HOOKS: its register
 * accesses and its reads of the array go to the model.  With
 * TP_TEST_SIMFLASH (mk/lm3s_flash.mk defines it when the simulated flash,
 * host/bootsim/simflash.c, exists) the same operations are also run on the
 * simulated flash and the bytes compared. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "lm3s_flash.h"
#include "lm3s_flash_model.h"

#define SIZE 0x40000u /* the LM3S8962's 256 KB */
#define LO 0x4000u    /* the loader's own 16 KB stay out of reach */

static uint8_t g_mem[SIZE];
static tp_lm3s_flash_model g_m;
static tp_lm3s_flash g_f;
static tp_flash_ops g_ops;

static void setup(void)
{
    tp_lm3s_flash_model_reset(&g_m, g_mem, SIZE);
    g_m.usecrl = 0; /* whatever: init must set it */
    tp_lm3s_flash_model_attach(&g_m);
    CHECK_EQ(tp_lm3s_flash_init(&g_f, 50000000u, LO, SIZE), 0);
    tp_lm3s_flash_ops(&g_f, &g_ops);
}

static uint32_t word_at(uint32_t a)
{
    return (uint32_t)g_mem[a] | (uint32_t)g_mem[a + 1] << 8 | (uint32_t)g_mem[a + 2] << 16 |
           (uint32_t)g_mem[a + 3] << 24;
}

static int all_ff(uint32_t a, uint32_t n)
{
    uint32_t i;
    for (i = 0; i < n; i++)
        if (g_mem[a + i] != 0xFF)
            return 0;
    return 1;
}

static void test_init_sets_usecrl(void)
{
    setup();
    CHECK_EQ(g_m.usecrl, 49);
    /* 20 MHz: 19 */
    CHECK_EQ(tp_lm3s_flash_init(&g_f, 20000000u, LO, SIZE), 0);
    CHECK_EQ(g_m.usecrl, 19);
    /* bad ranges and clocks touch nothing */
    g_m.usecrl = 7;
    CHECK_EQ(tp_lm3s_flash_init(&g_f, 500000u, LO, SIZE), -1);
    CHECK_EQ(tp_lm3s_flash_init(&g_f, 50000000u, LO, SIZE + 1024u), -1);
    CHECK_EQ(tp_lm3s_flash_init(&g_f, 50000000u, LO + 4, SIZE), -1);
    CHECK_EQ(tp_lm3s_flash_init(&g_f, 50000000u, SIZE, LO), -1);
    CHECK_EQ(g_m.usecrl, 7);
    CHECK_EQ(tp_lm3s_flash_model_misuse_total(&g_m), 0);
}

static void test_erase_and_program(void)
{
    uint8_t buf[16];
    setup();
    memset(g_mem + 0x5000, 0x00, 2048); /* two pages of zeros */
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x5000), 0);
    CHECK(all_ff(0x5000, 1024));
    CHECK_EQ(g_mem[0x5400], 0x00); /* only the one page */
    CHECK_EQ(g_ops.program(g_ops.ctx, 0x5004, 0x12345678u), 0);
    CHECK_EQ(word_at(0x5004), 0x12345678u);
    CHECK_EQ(g_mem[0x5004], 0x78); /* little-endian in the array */
    g_ops.read(g_ops.ctx, 0x5000, buf, 8);
    CHECK_EQ(buf[0], 0xFF);
    CHECK_EQ(buf[4], 0x78);
    CHECK_EQ(buf[7], 0x12);
    CHECK_EQ(g_f.stats.erases, 1);
    CHECK_EQ(g_f.stats.programs, 1);
    CHECK_EQ(g_m.erases, 1);
    CHECK_EQ(g_m.programs, 1);
    CHECK_EQ(g_m.no_key, 0);
    CHECK_EQ(tp_lm3s_flash_model_misuse_total(&g_m), 0);
    /* the busy bit was waited for (the model takes effect when it clears) */
    CHECK(g_m.fmc_reads >= 2u * (g_m.busy_reads + 1u));
}

static void test_program_only_clears_bits(void)
{
    setup();
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x8000), 0);
    CHECK_EQ(g_ops.program(g_ops.ctx, 0x8000, 0xF0F0F0F0u), 0);
    g_m.quiet = 1;
    /* programming again cannot set the cleared bits: the AND stays */
    CHECK_EQ(g_ops.program(g_ops.ctx, 0x8000, 0x0FFF0FFFu), 0);
    CHECK_EQ(word_at(0x8000), 0x00F000F0u);
    CHECK_EQ(g_m.misuse[TP_LM3S_FMIS_OVERPROG], 1);
    /* an erase brings them back */
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x8000), 0);
    CHECK_EQ(word_at(0x8000), 0xFFFFFFFFu);
}

static void test_model_needs_the_key(void)
{
    setup();
    /* a write to FMC without the key does nothing */
    tp_lm3s_flash_model_wr(0x400FD000u, 0x9000u);
    tp_lm3s_flash_model_wr(0x400FD004u, 0u);
    tp_lm3s_flash_model_wr(0x400FD008u, 0x00000001u);
    CHECK_EQ(tp_lm3s_flash_model_rd(0x400FD008u), 0);
    CHECK_EQ(word_at(0x9000), 0xFFFFFFFFu);
    tp_lm3s_flash_model_wr(0x400FD008u, 0xA4410001u); /* a wrong key */
    CHECK_EQ(word_at(0x9000), 0xFFFFFFFFu);
    CHECK_EQ(g_m.no_key, 2);
    /* with it, the write happens once the bit cleared */
    tp_lm3s_flash_model_wr(0x400FD008u, 0xA4420001u);
    while (tp_lm3s_flash_model_rd(0x400FD008u) & 1u)
        ;
    CHECK_EQ(word_at(0x9000), 0u);
    /* and the driver always gave it */
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x9000), 0);
    CHECK_EQ(g_m.no_key, 2);
    CHECK_EQ(word_at(0x9000), 0xFFFFFFFFu);
}

static void test_refuses_range_and_alignment(void)
{
    setup();
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x0), TP_LM3S_FLASH_EREFUSED);     /* the loader */
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x3C00), TP_LM3S_FLASH_EREFUSED);
    CHECK_EQ(g_ops.erase(g_ops.ctx, SIZE), TP_LM3S_FLASH_EREFUSED);    /* past the end */
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x4200), TP_LM3S_FLASH_EREFUSED);  /* not a page start */
    CHECK_EQ(g_ops.program(g_ops.ctx, 0x4002, 0), TP_LM3S_FLASH_EREFUSED); /* unaligned */
    CHECK_EQ(g_ops.program(g_ops.ctx, 0x3FFC, 0), TP_LM3S_FLASH_EREFUSED);
    CHECK_EQ(g_ops.program(g_ops.ctx, SIZE, 0), TP_LM3S_FLASH_EREFUSED);
    CHECK_EQ(g_ops.program(g_ops.ctx, 0xFFFFFFFCu, 0), TP_LM3S_FLASH_EREFUSED);
    CHECK_EQ(g_f.stats.refused, 8);
    /* nothing reached the controller */
    CHECK_EQ(g_m.erases + g_m.programs + g_m.fmc_reads, 0);
    CHECK_EQ(tp_lm3s_flash_model_misuse_total(&g_m), 0);
    /* the edges are fine */
    CHECK_EQ(g_ops.erase(g_ops.ctx, LO), 0);
    CHECK_EQ(g_ops.program(g_ops.ctx, SIZE - 4u, 0x0u), 0);
    CHECK_EQ(word_at(SIZE - 4u), 0u);
}

static void test_stuck_controller_times_out(void)
{
    setup();
    g_f.polls = 1000; /* a shorter bound for the test */
    g_m.stuck = 1;
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x6000), TP_LM3S_FLASH_ETIMEOUT);
    CHECK_EQ(g_f.stats.timeouts, 1);
    CHECK_EQ(g_m.fmc_reads, 1000);
    /* the default bound is finite too */
    CHECK(TP_LM3S_FLASH_POLLS > 0 && TP_LM3S_FLASH_POLLS < 100000000u);
    /* when the controller comes back, the driver works again */
    g_m.stuck = 0;
    while (tp_lm3s_flash_model_rd(0x400FD008u) & 2u)
        ;
    CHECK_EQ(g_ops.program(g_ops.ctx, 0x6000, 0x1u), 0);
    CHECK_EQ(word_at(0x6000), 0x1u);
}

static void test_access_violation(void)
{
    setup();
    g_m.prot_lo = 0x10000; /* protected pages (FMPPE) */
    g_m.prot_hi = 0x10800;
    g_mem[0x10400] = 0x00;
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x10400), TP_LM3S_FLASH_EACCESS);
    CHECK_EQ(g_mem[0x10400], 0x00);
    CHECK_EQ(g_ops.program(g_ops.ctx, 0x10000, 0u), TP_LM3S_FLASH_EACCESS);
    CHECK_EQ(word_at(0x10000), 0xFFFFFFFFu);
    CHECK_EQ(g_f.stats.violations, 2);
    CHECK_EQ(g_m.violations, 2);
    /* cleared after each: the next operation elsewhere succeeds */
    CHECK_EQ(g_m.fcris & 1u, 0);
    CHECK_EQ(g_ops.program(g_ops.ctx, 0x10800, 0u), 0);
    /* a violation left by someone else is not blamed on the next one */
    g_m.fcris = 1u;
    CHECK_EQ(g_ops.erase(g_ops.ctx, 0x11000), 0);
    /* a driver told the flash is larger than it is: ARIS past the end */
    {
        static uint8_t small[0x20000];
        tp_lm3s_flash_model_reset(&g_m, small, sizeof small);
        CHECK_EQ(tp_lm3s_flash_init(&g_f, 50000000u, LO, SIZE), 0);
        CHECK_EQ(g_ops.erase(g_ops.ctx, 0x20000), TP_LM3S_FLASH_EACCESS);
        CHECK_EQ(g_ops.program(g_ops.ctx, 0x30000, 0u), TP_LM3S_FLASH_EACCESS);
    }
    CHECK_EQ(tp_lm3s_flash_model_misuse_total(&g_m), 0);
}

static void test_reads(void)
{
    uint8_t buf[8];
    setup();
    g_mem[0x100] = 0xAB; /* the loader's region reads */
    g_ops.read(g_ops.ctx, 0x100, buf, 1);
    CHECK_EQ(buf[0], 0xAB);
    g_mem[SIZE - 2] = 0x11;
    g_mem[SIZE - 1] = 0x22;
    memset(buf, 0, sizeof buf);
    g_ops.read(g_ops.ctx, SIZE - 2, buf, 6); /* past the end: erased */
    CHECK_EQ(buf[0], 0x11);
    CHECK_EQ(buf[1], 0x22);
    CHECK_EQ(buf[2], 0xFF);
    CHECK_EQ(buf[5], 0xFF);
    g_ops.read(g_ops.ctx, 0xFFFFFFF0u, buf, 8);
    CHECK_EQ(buf[0], 0xFF);
    CHECK_EQ(tp_lm3s_flash_model_misuse_total(&g_m), 0);
}

/* A pseudo-random sequence of operations, mirrored in a plain array with
 * flash's rules: the driver over the model gives the same bytes. */
static uint32_t g_rng = 12345;
static uint32_t rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 17;
    g_rng ^= g_rng << 5;
    return g_rng;
}

#ifdef TP_TEST_SIMFLASH
/* The simulated flash (host/bootsim/simflash.c) beside the model: every
 * operation on both, the same results. */
#include "simflash.h"
#include "tripatrol/bootslot.h"

static uint8_t g_sim_mem[SIZE];
static tp_simflash g_sim;

static void equiv_begin(void)
{
    tp_simflash_init(&g_sim, g_sim_mem, 0, SIZE);
    tp_simflash_blank(&g_sim);
}
#endif

static uint8_t g_ref[SIZE];

static void test_random_sequence_matches_flash_rules(void)
{
    int i;
    setup();
    g_m.quiet = 1;
    memset(g_ref, 0xFF, SIZE);
    for (i = 0; i < 20000; i++) {
        const uint32_t r = rnd();
        if (r % 16u == 0) {
            uint32_t page = LO + (rnd() % ((SIZE - LO) / 1024u)) * 1024u;
            CHECK_EQ(g_ops.erase(g_ops.ctx, page), 0);
            memset(g_ref + page, 0xFF, 1024);
        } else {
            uint32_t a = LO + (rnd() % ((SIZE - LO) / 4u)) * 4u, w = rnd(), old;
            int k;
            CHECK_EQ(g_ops.program(g_ops.ctx, a, w), 0);
            old = (uint32_t)g_ref[a] | (uint32_t)g_ref[a + 1] << 8 | (uint32_t)g_ref[a + 2] << 16 |
                  (uint32_t)g_ref[a + 3] << 24;
            old &= w;
            for (k = 0; k < 4; k++)
                g_ref[a + (uint32_t)k] = (uint8_t)(old >> (8 * k));
        }
    }
    CHECK(memcmp(g_mem, g_ref, SIZE) == 0);
    CHECK_EQ(g_m.misuse[TP_LM3S_FMIS_BUSY] + g_m.misuse[TP_LM3S_FMIS_BITS] +
                 g_m.misuse[TP_LM3S_FMIS_USECRL] + g_m.misuse[TP_LM3S_FMIS_ALIGN] +
                 g_m.misuse[TP_LM3S_FMIS_MERASE] + g_m.misuse[TP_LM3S_FMIS_OFFSET],
             0);
}

#ifdef TP_TEST_SIMFLASH
/* Operations that keep flash's rules (a program only clears bits): the
 * driver over the model and the simulated flash agree on every result and
 * every byte. */
static void test_same_as_simflash(void)
{
    int i;
    setup();
    equiv_begin();
    for (i = 0; i < 20000; i++) {
        const uint32_t r = rnd();
        if (r % 16u == 0) {
            const uint32_t page = LO + (rnd() % ((SIZE - LO) / 1024u)) * 1024u;
            CHECK_EQ(g_ops.erase(g_ops.ctx, page) == 0, g_sim.ops.erase(g_sim.ops.ctx, page) == 0);
        } else {
            const uint32_t a = LO + (rnd() % ((SIZE - LO) / 4u)) * 4u;
            const uint32_t w = word_at(a) & rnd();
            CHECK_EQ(g_ops.program(g_ops.ctx, a, w) == 0, g_sim.ops.program(g_sim.ops.ctx, a, w) == 0);
        }
    }
    CHECK(memcmp(g_mem + LO, g_sim_mem + LO, SIZE - LO) == 0);
    CHECK_EQ(tp_lm3s_flash_model_misuse_total(&g_m), 0);
}

/* A sealed image (boot.json "trailer"; the loader does not read the
 * SHA-256, left zero here) of n bytes for the lm3s8962 map. */
static uint32_t make_sealed(uint8_t *img, uint32_t n, uint32_t version)
{
    const uint32_t t = n, base = TP_MAP_TPBOOT_LM3S8962_RUN_BASE;
    uint32_t i, crc;
    for (i = 0; i < n; i++)
        img[i] = (uint8_t)rnd();
    memset(img, 0, 32);
    img[0] = 0x00, img[1] = 0x00, img[2] = 0x01, img[3] = 0x20; /* SP 0x20010000 */
    img[4] = 0x01, img[5] = 0x41, img[6] = 0x00, img[7] = 0x00; /* reset 0x4101 */
#define PUT32(p, v) ((p)[0] = (uint8_t)(v), (p)[1] = (uint8_t)((v) >> 8), \
                     (p)[2] = (uint8_t)((v) >> 16), (p)[3] = (uint8_t)((v) >> 24))
    PUT32(img + TP_TRAILER_LENGTH_VECTOR_OFFSET, n);
    crc = tp_crc32(0, img, n);
    memset(img + t, 0, TP_TRAILER_SIZE);
    PUT32(img + t + TP_TRAILER_OFF_MAGIC, TP_TRAILER_MAGIC);
    img[t + TP_TRAILER_OFF_FORMAT] = (uint8_t)TP_TRAILER_FORMAT;
    img[t + TP_TRAILER_OFF_SIZE] = (uint8_t)TP_TRAILER_SIZE;
    PUT32(img + t + TP_TRAILER_OFF_IMAGE_LEN, n);
    PUT32(img + t + TP_TRAILER_OFF_LOAD_ADDR, base);
    PUT32(img + t + TP_TRAILER_OFF_TARGET, TP_MAP_TPBOOT_LM3S8962_CODE);
    PUT32(img + t + TP_TRAILER_OFF_VERSION, version);
    PUT32(img + t + TP_TRAILER_OFF_IMAGE_CRC, crc);
    crc = tp_crc32(0, img + t, TP_TRAILER_OFF_TRAILER_CRC);
    PUT32(img + t + TP_TRAILER_OFF_TRAILER_CRC, crc);
#undef PUT32
    return n + TP_TRAILER_SIZE;
}

/* The loader's own flash work (a transfer into the staging slot, the
 * decision, the install) over the driver and over the simulated flash:
 * the same outcome, the same bytes. */
static void test_loader_flow_same_as_simflash(void)
{
    static uint8_t img[20000 + TP_TRAILER_SIZE];
    const tp_flash_ops *both[2];
    tp_bootmap map;
    tp_stage st;
    uint32_t len;
    int k, v;
    setup();
    equiv_begin();
    both[0] = &g_ops;
    both[1] = &g_sim.ops;
    (void)tp_bootmap_of(TP_MAP_TPBOOT_LM3S8962_CODE, &map);
    for (v = 1; v <= 2; v++) {
        len = make_sealed(img, v == 1 ? 20000u : 7000u, (uint32_t)v);
        for (k = 0; k < 2; k++) {
            uint32_t off;
            CHECK_EQ(tp_stage_begin(&st, &map, both[k], len), 0);
            for (off = 0; off < len; off += 100u) /* in pieces, as a protocol would */
                CHECK_EQ(tp_stage_write(&st, img + off, len - off < 100u ? len - off : 100u), 0);
            CHECK_EQ(tp_stage_finish(&st), 0);
            CHECK_EQ(tp_boot_decide(&map, both[k]), TP_BOOT_INSTALL);
            CHECK_EQ(tp_boot_install(&map, both[k]), 0);
            CHECK_EQ(tp_boot_decide(&map, both[k]), TP_BOOT_RUN);
        }
        CHECK(memcmp(g_mem, g_sim_mem, SIZE) == 0);
        CHECK(memcmp(g_mem + map.run_base, img, len) == 0);
    }
    CHECK_EQ(tp_lm3s_flash_model_misuse_total(&g_m), 0);
    CHECK_EQ(g_sim.failed, 0);
    CHECK(g_f.stats.erases > 0 && g_f.stats.refused == 0);
}
#endif

int main(void)
{
    RUN(test_init_sets_usecrl);
    RUN(test_erase_and_program);
    RUN(test_program_only_clears_bits);
    RUN(test_model_needs_the_key);
    RUN(test_refuses_range_and_alignment);
    RUN(test_stuck_controller_times_out);
    RUN(test_access_violation);
    RUN(test_reads);
    RUN(test_random_sequence_matches_flash_rules);
#ifdef TP_TEST_SIMFLASH
    RUN(test_same_as_simflash);
    RUN(test_loader_flow_same_as_simflash);
#else
    printf("test_lm3s_flash: host/bootsim/simflash.c absent: not compared with it\n");
#endif
    return check_report("test_lm3s_flash");
}
