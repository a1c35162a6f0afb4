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
 * public key in the map and both images signed (the signature verified at
 * every decision, the version at every finish).  Then a key update (OLD's
 * key signs a list of another key) cut at every operation of its transfer
 * and install: after each cut the old list or the new is in force, never
 * anything else, OLD runs only under the old one, and a retry gets the new
 * list in force, with OLD refused and an image of the new key running. */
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
    memcpy(R.mem, start, R.size);
    if (variant != NO_OLD)
        rig_install(&R, old_img, old_n, variant == OLD_INSTALLED);
    rig_power_up(&R);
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
    rig_boot(&R); /* (which reads the key pages again, as a reset does) */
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
    memcpy(staged, R.mem, R.size);
    rig_power_up(&R);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, old_img, old_n, small, small_n), 2);
    ops = R.f.ops_done;
    for (mode = 0; mode < 2; mode++) {
        for (k = 1; k <= ops; k++) {
            for (j = 1 + k % 4u; j <= ops; j += 4u) {
                int r;
                memcpy(R.mem, staged, R.size);
                rig_power_up(&R);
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

/* ---- a key update cut at every operation ---------------------------------- */
static uint8_t pub_a[TP_SIG_PUB_LEN], pub_b[TP_SIG_PUB_LEN];
static uint8_t upd[TP_KEYUPD_SIZE + TP_TRAILER_SIZE + TP_SIG_SIZE], old_list[TP_KEYBLOCK_SIZE];
static uint32_t upd_n;

/* which list is in force: 1 the old ({A}), 2 the new ({B}), -1 another */
static int list_in_force(void)
{
    if (memcmp(R.keys.current, old_list, TP_KEYBLOCK_SIZE) == 0)
        return 1;
    if (tp_keyblock_count(R.keys.current) == 1 && tp_keyblock_seq(R.keys.current) == 1 &&
        memcmp(R.keys.current + TP_KEYBLOCK_OFF_KEYS, pub_b, TP_SIG_PUB_LEN) == 0)
        return 2;
    return -1;
}

static void test_key_update_cut_at_every_operation(void)
{
    static uint8_t b_img[RIG_IMG_MAX];
    uint32_t total, k, b_n;
    unsigned long kept = 0, took = 0;
    int mode, engine;
    /* a loader on the lm3s8962 map (QEMU's has no key pages), trusting A,
     * running OLD signed by A */
    rig_init(&R, 1);
    rig_keys(&R, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_a, 1);
    memcpy(start, R.mem, R.size);
    memcpy(old_list, R.keys.current, TP_KEYBLOCK_SIZE);
    old_n = img_sign(old_img, img_make(old_img, &R.map, 1500, 100) - TP_TRAILER_SIZE, img_seed_a);
    upd_n = img_keys(upd, &R.map, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_b, 1, 1, img_seed_a);
    b_n = img_sign(b_img, img_make(b_img, &R.map, 1800, 300) - TP_TRAILER_SIZE, img_seed_b);
    for (engine = XM; engine <= SF; engine++) {
        memcpy(new_img, upd, upd_n);
        new_n = upd_n;
        fresh(OLD_INSTALLED);
        CHECK_EQ(transfer(engine), 1);
        rig_boot(&R);
        CHECK_EQ(list_in_force(), 2);
        CHECK_EQ(rig_running(&R, old_img, old_n, 0, 0), 0); /* OLD's key is revoked */
        total = R.f.ops_done;
        for (mode = 0; mode < 2; mode++)
            for (k = 1; k <= total; k++) {
                int l, r;
                fresh(OLD_INSTALLED);
                tp_simflash_cut(&R.f, k, mode);
                (void)transfer(engine);
                CHECK(R.f.dead);
                tp_simflash_power_on(&R.f);
                rig_boot(&R);
                l = list_in_force();
                r = rig_running(&R, old_img, old_n, 0, 0);
                if (l < 0 || (l == 1) != (r == 1)) {
                    fprintf(stderr, "key update, engine %d, cut at %u/%u: list %d, running %d\n", engine,
                            (unsigned)k, (unsigned)total, l, r);
                    CHECK(l > 0 && (l == 1) == (r == 1));
                    return;
                }
                /* a retry without a cut (refused once the new list is in
                 * force: not newer than it): the new list, OLD refused,
                 * B's image runs */
                if (l == 1) {
                    kept++;
                    CHECK_EQ(transfer(engine), 1);
                } else {
                    took++;
                    CHECK_EQ(transfer(engine), 0);
                }
                rig_boot(&R);
                CHECK_EQ(list_in_force(), 2);
                CHECK_EQ(rig_running(&R, old_img, old_n, 0, 0), 0);
                memcpy(new_img, b_img, b_n);
                new_n = b_n;
                CHECK_EQ(transfer(engine), 1);
                CHECK_EQ(rig_running(&R, old_img, old_n, b_img, b_n), 2);
                memcpy(new_img, upd, upd_n);
                new_n = upd_n;
                CHECK_EQ(R.f.bad_addr + R.f.set_bits, 0);
            }
    }
    printf("   a key update (A signs {B}) sent and installed, cut at each of its operations,\n"
           "   both engines, both halves: the old list in force %lu times (OLD ran), the new %lu\n"
           "   (OLD refused), anything else never; each retry: the new list, B's image running\n",
           kept, took);
    CHECK(kept > 0 && took > 0);
}

int main(void)
{
    (void)tp_bootmap_of(TP_MAP_TPBOOT_QEMU_CODE, &R.map);
    rig_init(&R, 0);
    memcpy(start, R.mem, sizeof start);
    old_n = img_make(old_img, &R.map, 1500, 100);
    /* 2272 bytes: blocks of 1024, 128, 128, then 1024 padded with 32 SUB */
    new_n = img_make(new_img, &R.map, 2200, 200);
    all_cuts("no key");
    RUN(test_install_cut_twice);
    RUN(test_transfer_cut_at_every_byte);
    /* the same with a public key: both images signed (NEW is the newer) */
    img_pub(pub_a, img_seed_a);
    img_pub(pub_b, img_seed_b);
    rig_keys(&R, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_a, 1);
    memcpy(start, R.mem, sizeof start);
    old_n = img_sign(old_img, 1500, img_seed_a);
    new_n = img_sign(new_img, 2200, img_seed_a);
    all_cuts("signed images");
    RUN(test_transfer_cut_at_every_byte);
    RUN(test_key_update_cut_at_every_operation);
    return check_report("test_powercut");
}
