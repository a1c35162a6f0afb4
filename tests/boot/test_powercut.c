/* test_powercut.c - the boot loader's core guarantee: a power cut at any
 * flash operation never leads to running an image that does not verify.
 *
 * An OLD image is installed (as after a real install: run slot, and the
 * staging slot STAGED and INSTALLED; or the run slot alone; or nothing).
 * A NEW image is sent through tp_bootserial (XMODEM, then separately the
 * Stellaris protocol) and the board decides and installs; the power is cut
 * at operation k, for every k in turn, in both halves (simflash.h).  Then
 * the board resets (fresh engines, power back; the install itself may be
 * cut once more) and what would run is compared byte by byte with what was
 * sent: the complete OLD, the complete NEW, or nothing (only when there was
 * no OLD).  A cut-free retry must then run NEW.  All of it again with a
 * key in the map and both images signed (the signature checked at every
 * decision, the version at every finish). */
#include <stdio.h>
#include <string.h>

#include "bootrig.h"
#include "check.h"

enum { XM = 0, SF = 1 };
enum { OLD_INSTALLED = 0, OLD_RUN_ONLY, NO_OLD, VARIANTS };

static rig R;
static tp_bootserial bs;
static rig_port p;
static uint8_t old_img[RIG_IMG_MAX], new_img[RIG_IMG_MAX], start[RIG_MEM];
static uint8_t stream[2 * RIG_IMG_MAX];
static uint32_t old_n, new_n;
static const uint16_t mix[] = {1024, 128, 128, 1024};

static unsigned long cuts_run, ops_covered, outcome[3];
static uint32_t transfer_ops; /* of the last transfer, before the board's install */

static void fresh(int variant)
{
    memcpy(R.mem, start, 2u * R.map.slot_size);
    if (variant != NO_OLD)
        rig_install(&R, old_img, old_n, variant == OLD_INSTALLED);
    tp_simflash_init(&R.f, R.mem, R.map.run_base, 2u * R.map.slot_size);
}

/* the whole transfer as its sender does it, then what the board does on
 * the action: 1 when the sender saw success */
static int transfer(int engine)
{
    int ok;
    tp_bootserial_init(&bs, &R.map, &R.f.ops, 76, 0);
    port_init(&p, feed_bs, &bs);
    p.rec = stream;
    p.rec_cap = sizeof stream;
    if (engine == XM)
        ok = xm_send(&p, new_img, new_n, mix, 4);
    else
        ok = sf_send(&p, &R.map, new_img, new_n, 76) && sf_run(&p, R.map.run_base);
    transfer_ops = R.f.ops_done;
    if (tp_bootserial_action(&bs, 0) == TP_BSA_RUN)
        rig_boot(&R);
    return ok;
}

/* what runs after the board resets with the power back (its install cut
 * once more at operation `again`, when not 0) */
static int after_reset(uint32_t again)
{
    tp_simflash_power_on(&R.f);
    if (again != 0) {
        tp_simflash_cut(&R.f, again, TP_SIMFLASH_CUT_LOW);
        rig_boot(&R);
        tp_simflash_power_on(&R.f);
    }
    rig_boot(&R);
    return rig_running(&R, old_img, old_n, new_img, new_n);
}

static int allowed(int variant, int running)
{
    return running == 2 || (variant == NO_OLD ? running == 0 : running == 1);
}

static void cut_every_operation(int engine, int variant, int mode)
{
    uint32_t total, k;
    int ok, r;
    /* the operations of a cut-free transfer and install */
    fresh(variant);
    CHECK_EQ(transfer(engine), 1);
    CHECK_EQ(rig_running(&R, old_img, old_n, new_img, new_n), 2);
    total = R.f.ops_done;
    CHECK(total > new_n / 4u);
    if (variant == 0 && mode == 0)
        printf("   %s: a transfer of %u flash operations, then an install of %u\n",
               engine == XM ? "XMODEM" : "Stellaris", (unsigned)transfer_ops,
               (unsigned)(total - transfer_ops));
    for (k = 1; k <= total; k++) {
        fresh(variant);
        tp_simflash_cut(&R.f, k, mode);
        ok = transfer(engine);
        CHECK(R.f.dead);
        /* every 3rd reset's install is cut again, somewhere */
        r = after_reset(k % 3u == 0 ? 1u + (k * 7919u) % total : 0);
        if (!allowed(variant, r)) {
            fprintf(stderr, "engine %d variant %d mode %d cut at %u/%u: running %d\n", engine,
                    variant, mode, (unsigned)k, (unsigned)total, r);
            CHECK(allowed(variant, r));
            return;
        }
        if (ok) /* the sender was told it worked: it must be so */
            CHECK_EQ(r, 2);
        outcome[r]++;
        /* and a retry without a cut gets NEW running */
        CHECK_EQ(transfer(engine), 1);
        CHECK_EQ(rig_running(&R, old_img, old_n, new_img, new_n), 2);
        CHECK_EQ(R.f.bad_addr + R.f.set_bits, 0);
        cuts_run++;
    }
    ops_covered += total;
}

static void test_cut_at_every_operation_xmodem(void)
{
    int v, mode;
    for (v = 0; v < VARIANTS; v++)
        for (mode = 0; mode < 2; mode++)
            cut_every_operation(XM, v, mode);
}

static void test_cut_at_every_operation_stellaris(void)
{
    int v, mode;
    for (v = 0; v < VARIANTS; v++)
        for (mode = 0; mode < 2; mode++)
            cut_every_operation(SF, v, mode);
}

/* A smaller NEW staged (two pages), OLD running: the install cut at k, the
 * next one at j (the other half), for every k and every 4th j (each j with
 * a quarter of the k); the third reset runs NEW. */
static void test_install_cut_twice(void)
{
    static uint8_t staged[RIG_MEM], small[RIG_IMG_MAX];
    tp_stage st;
    uint32_t ops, k, j, small_n;
    unsigned long pairs = 0;
    int mode;
    fresh(OLD_INSTALLED);
    small_n = img_make(small, &R.map, 1000, 300);
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(tp_stage_write(&st, small, small_n), 0);
    CHECK_EQ(tp_stage_finish(&st), 0);
    memcpy(staged, R.mem, 2u * R.map.slot_size);
    tp_simflash_init(&R.f, R.mem, R.map.run_base, 2u * R.map.slot_size);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, old_img, old_n, small, small_n), 2);
    ops = R.f.ops_done;
    for (mode = 0; mode < 2; mode++) {
        for (k = 1; k <= ops; k++) {
            for (j = 1 + k % 4u; j <= ops; j += 4u) {
                int r;
                memcpy(R.mem, staged, 2u * R.map.slot_size);
                tp_simflash_init(&R.f, R.mem, R.map.run_base, 2u * R.map.slot_size);
                tp_simflash_cut(&R.f, k, mode);
                rig_boot(&R);
                tp_simflash_power_on(&R.f);
                tp_simflash_cut(&R.f, j, 1 - mode);
                rig_boot(&R);
                tp_simflash_power_on(&R.f);
                CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
                r = rig_running(&R, old_img, old_n, small, small_n);
                if (r != 2) {
                    fprintf(stderr, "install cut at %u then %u: running %d\n", (unsigned)k,
                            (unsigned)j, r);
                    CHECK_EQ(r, 2);
                    return;
                }
                pairs++;
            }
        }
    }
    printf("   an install of %u operations cut twice: %lu pairs of cuts, NEW ran after each\n",
           (unsigned)ops, pairs);
}

/* the line breaks after byte k, then the board resets */
static void test_transfer_cut_at_every_byte(void)
{
    int engine;
    for (engine = 0; engine < 2; engine++) {
        uint32_t len, k, first_new = 0;
        fresh(OLD_INSTALLED);
        tp_bootserial_init(&bs, &R.map, &R.f.ops, 76, 0);
        port_init(&p, feed_bs, &bs);
        p.rec = stream;
        p.rec_cap = sizeof stream;
        CHECK_EQ(engine == XM ? xm_send(&p, new_img, new_n, mix, 4)
                              : sf_send(&p, &R.map, new_img, new_n, 76), 1);
        len = p.rec_len;
        CHECK(len < sizeof stream);
        for (k = 0; k <= len; k++) {
            uint32_t i;
            int r;
            fresh(OLD_INSTALLED);
            tp_bootserial_init(&bs, &R.map, &R.f.ops, 76, 0);
            p.out.len = 0;
            for (i = 0; i < k; i++)
                tp_bootserial_byte(&bs, stream[i], 0, &p.out);
            rig_boot(&R);
            r = rig_running(&R, old_img, old_n, new_img, new_n);
            CHECK(r == 1 || r == 2);
            if (r == 2 && first_new == 0)
                first_new = k;
            if (first_new != 0)
                CHECK_EQ(r, 2);
        }
        /* NEW only once all of it came: XMODEM's EOT, Stellaris' last data byte */
        if (engine == XM)
            CHECK_EQ(first_new, len);
        else
            CHECK(first_new > len - 16 && first_new <= len);
        printf("   %s: the line broken after each of %u bytes: OLD runs before byte %u, NEW from it\n",
               engine == XM ? "XMODEM" : "Stellaris", (unsigned)len, (unsigned)first_new);
    }
}

static const uint8_t lab_key[32] = {
    0x3c, 0x91, 0x0e, 0x5a, 0x77, 0x12, 0xd4, 0x6b, 0x08, 0xfe, 0x21, 0x9d, 0x40, 0xa3, 0x5f, 0xc6,
    0x1b, 0x88, 0x72, 0xe9, 0x34, 0x0d, 0xb5, 0x66, 0xca, 0x17, 0x9e, 0x03, 0x58, 0xf1, 0x2d, 0xa0,
};

static void all_cuts(const char *what)
{
    cuts_run = ops_covered = outcome[0] = outcome[1] = outcome[2] = 0;
    RUN(test_cut_at_every_operation_xmodem);
    RUN(test_cut_at_every_operation_stellaris);
    printf("   %s: %lu power cuts: 2 engines x 3 starting points (OLD installed, OLD in the run\n"
           "   slot only, nothing) x 2 halves, each cut at every one of its operations (above) in\n"
           "   turn; then NEW ran %lu times, OLD %lu, nothing (no OLD to fall back on) %lu, anything\n"
           "   else 0\n", what, cuts_run, outcome[2], outcome[1], outcome[0]);
    CHECK_EQ(cuts_run, ops_covered);
}

int main(void)
{
    tp_bootmap_qemu(&R.map);
    rig_init(&R, 0);
    memcpy(start, R.mem, sizeof start);
    old_n = img_make(old_img, &R.map, 1500, 100);
    /* 2272 bytes: blocks of 1024, 128, 128, then 1024 padded with 32 SUB */
    new_n = img_make(new_img, &R.map, 2200, 200);
    all_cuts("no key");
    RUN(test_install_cut_twice);
    RUN(test_transfer_cut_at_every_byte);
    /* the same with the lab's key: both images signed (NEW is the newer) */
    R.map.key = lab_key;
    R.map.key_len = sizeof lab_key;
    old_n = img_sign(old_img, 1500, lab_key, sizeof lab_key);
    new_n = img_sign(new_img, 2200, lab_key, sizeof lab_key);
    all_cuts("a key, signed images");
    RUN(test_transfer_cut_at_every_byte);
    return check_report("test_powercut");
}
