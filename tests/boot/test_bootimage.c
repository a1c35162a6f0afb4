/* test_bootimage.c - CRC-32, the check of a sealed image (every verdict
 * from one corruption each), the staging slot's writes and the boot
 * decision and install on a simulated flash. */
#include <string.h>

#include "bootrig.h"
#include "tripatrol/bootle.h"
#include "check.h"

static rig R;
static uint8_t img[RIG_IMG_MAX], img2[RIG_IMG_MAX];

static void test_crc32_vectors(void)
{
    const uint8_t *s = (const uint8_t *)"123456789";
    const uint8_t *fox = (const uint8_t *)"The quick brown fox jumps over the lazy dog";
    uint8_t zeros[32] = {0};
    uint32_t c = 0;
    int i;
    CHECK_EQ(tp_crc32(0, s, 9), 0xCBF43926u);
    CHECK_EQ(tp_crc32(0, s, 0), 0);
    CHECK_EQ(tp_crc32(0, fox, 43), 0x414FA339u);
    CHECK_EQ(tp_crc32(0, zeros, 32), 0x190A55ADu);
    for (i = 0; i < 9; i++) /* a byte at a time continues the same CRC */
        c = tp_crc32(c, s + i, 1);
    CHECK_EQ(c, 0xCBF43926u);
    CHECK_EQ(tp_crc32(tp_crc32(0, fox, 10), fox + 10, 33), 0x414FA339u);
}

static void test_maps_from_the_description(void)
{
    tp_bootmap m, before;
    uint32_t low = 1;
    CHECK_EQ(tp_bootmap_of(TP_MAP_TPBOOT_LM3S8962_CODE, &m), TP_BOOTMAP_OK);
    CHECK_EQ(m.code, 2);
    CHECK_EQ(m.run_base, 0x4000);
    CHECK_EQ(m.stage_base, 0x22000);
    CHECK_EQ(m.slot_size, 0x1E000);
    CHECK_EQ(tp_bootmap_image_max(&m), 0x1E000 - 1024);
    CHECK_EQ(tp_bootmap_named("tpboot-lm3s8962", &m, &low), TP_BOOTMAP_OK);
    CHECK_EQ(m.code, 2);
    CHECK_EQ(low, 0); /* the loader's pages from 0 */
    CHECK_EQ(tp_bootmap_of(TP_MAP_TPBOOT_QEMU_CODE, &m), TP_BOOTMAP_OK);
    CHECK_EQ(m.code, 3);
    CHECK_EQ(m.run_base, 0x20002000u);
    CHECK_EQ(m.ram_size, 0x2000);
    CHECK_EQ(tp_bootmap_image_max(&m), 0x7000 - 1024);
    CHECK_EQ(tp_bootmap_named("tpboot-qemu", &m, &low), TP_BOOTMAP_OK);
    CHECK_EQ(low, 0x20000000u);
    CHECK_EQ(m.stage_base, 0x20009000u);
    /* the r-one's own map has no staging slot, and an unknown one is no map */
    before = m;
    CHECK_EQ(tp_bootmap_of(TP_MAP_RONE_CODE, &m), TP_BOOTMAP_EUNKNOWN);
    CHECK_EQ(tp_bootmap_of(99, &m), TP_BOOTMAP_EUNKNOWN);
    CHECK_EQ(tp_bootmap_named("rone", &m, &low), TP_BOOTMAP_EUNKNOWN);
    CHECK_EQ(tp_bootmap_named("qemu", &m, NULL), TP_BOOTMAP_EUNKNOWN);
    CHECK_EQ(m.code, before.code);
    CHECK_EQ(m.run_base, before.run_base);
    CHECK_EQ(low, 0x20000000u);
}

/* the verdict of img (n bytes) put into the run slot */
static tp_image_verdict verdict(const uint8_t *im, uint32_t n, tp_image_info *info)
{
    tp_simflash_blank(&R.f);
    memcpy(rig_run(&R), im, n);
    return tp_image_check(&R.map, &R.f.ops, R.map.run_base, info);
}

static void test_a_sealed_image_verifies(void)
{
    int lm3s;
    for (lm3s = 0; lm3s < 2; lm3s++) {
        tp_image_info info;
        uint32_t n;
        rig_init(&R, lm3s);
        n = img_make(img, &R.map, 2048, 5);
        CHECK_EQ(verdict(img, n, &info), TP_IMAGE_OK);
        CHECK_EQ(info.image_len, 2048);
        CHECK_EQ(info.version, 5);
        CHECK_EQ(info.image_crc, tp_crc32(0, img, 2048));
        CHECK_EQ(info.entry, R.map.run_base + 0x41u);
        CHECK_EQ(info.stack, R.map.ram_base + R.map.ram_size);
        /* in the staging slot, as linked for the run slot */
        memcpy(rig_stage(&R), img, n);
        CHECK_EQ(tp_image_check(&R.map, &R.f.ops, R.map.stage_base, 0), TP_IMAGE_OK);
        /* the largest image the slot takes, and one word more */
        n = img_make(img, &R.map, tp_bootmap_image_max(&R.map) - TP_TRAILER_SIZE, 6);
        CHECK_EQ(n, tp_bootmap_image_max(&R.map));
        CHECK_EQ(verdict(img, n, 0), TP_IMAGE_OK);
        n = img_make(img, &R.map, tp_bootmap_image_max(&R.map) - TP_TRAILER_SIZE + 4, 6);
        CHECK_EQ(verdict(img, n, 0), TP_IMAGE_NO_LENGTH);
        CHECK_EQ(R.f.bad_addr, 0);
    }
}

/* a copy of the good image, changed by `how`, and its verdict */
enum {
    LEN_ZERO, LEN_ERASED, LEN_UNALIGNED, LEN_TOO_BIG, LEN_TINY, NO_MAGIC, TRAILER_BIT, FORMAT,
    SIZE_FIELD, LEN_FIELD, TARGET, ADDRESS, SP_ABOVE, SP_BELOW, SP_UNALIGNED, RESET_ARM,
    RESET_BEFORE, RESET_AFTER, IMAGE_BIT, CRC_FIELD, SP_TOP, RESET_LAST, HOWS
};

static tp_image_verdict corrupted(int how)
{
    const uint32_t len = 2048;
    uint32_t n = img_make(img2, &R.map, len, 9);
    uint8_t *t = img2 + len;
    const uint32_t load = R.map.run_base, code = R.map.code;
    switch (how) {
    case LEN_ZERO: put32(img2 + 28, 0); break;
    case LEN_ERASED: put32(img2 + 28, 0xFFFFFFFFu); break;
    case LEN_UNALIGNED: put32(img2 + 28, len + 2); break;
    case LEN_TOO_BIG: put32(img2 + 28, tp_bootmap_image_max(&R.map)); break;
    case LEN_TINY: put32(img2 + 28, 28); break;
    case NO_MAGIC: t[0] ^= 1; break;
    case TRAILER_BIT: t[TP_TRAILER_OFF_VERSION] ^= 0x10; break;
    case FORMAT: t[4] = 2; put32(t + 68, tp_crc32(0, t, 68)); break;
    case SIZE_FIELD: t[6] = 76; put32(t + 68, tp_crc32(0, t, 68)); break;
    case LEN_FIELD: put32(t + 8, len - 4); put32(t + 68, tp_crc32(0, t, 68)); break;
    case TARGET: img_seal(img2, len, load, TP_MAP_RONE_CODE, 9); break;
    case ADDRESS: img_seal(img2, len, load + 0x1000u, code, 9); break;
    case SP_ABOVE: put32(img2, R.map.ram_base + R.map.ram_size + 4); img_seal(img2, len, load, code, 9); break;
    case SP_BELOW: put32(img2, R.map.ram_base - 4); img_seal(img2, len, load, code, 9); break;
    case SP_UNALIGNED: put32(img2, R.map.ram_base + 0x102); img_seal(img2, len, load, code, 9); break;
    case RESET_ARM: put32(img2 + 4, load + 0x40); img_seal(img2, len, load, code, 9); break;
    case RESET_BEFORE: put32(img2 + 4, load - 0xFF); img_seal(img2, len, load, code, 9); break;
    case RESET_AFTER: put32(img2 + 4, load + len + 1); img_seal(img2, len, load, code, 9); break;
    case IMAGE_BIT: img2[1500] ^= 0x80; break;
    case CRC_FIELD: put32(t + 28, get32(t + 28) + 1); put32(t + 68, tp_crc32(0, t, 68)); break;
    case SP_TOP: put32(img2, R.map.ram_base + R.map.ram_size); img_seal(img2, len, load, code, 9); break;
    case RESET_LAST: put32(img2 + 4, load + len - 1); img_seal(img2, len, load, code, 9); break;
    }
    return verdict(img2, n, 0);
}

static void test_every_verdict_from_one_corruption(void)
{
    static const tp_image_verdict want[HOWS] = {
        TP_IMAGE_NO_LENGTH, TP_IMAGE_NO_LENGTH, TP_IMAGE_NO_LENGTH, TP_IMAGE_NO_LENGTH,
        TP_IMAGE_NO_LENGTH, TP_IMAGE_NO_TRAILER, TP_IMAGE_BAD_TRAILER, TP_IMAGE_BAD_TRAILER,
        TP_IMAGE_BAD_TRAILER, TP_IMAGE_BAD_TRAILER, TP_IMAGE_WRONG_TARGET, TP_IMAGE_WRONG_ADDRESS,
        TP_IMAGE_BAD_VECTORS, TP_IMAGE_BAD_VECTORS, TP_IMAGE_BAD_VECTORS, TP_IMAGE_BAD_VECTORS,
        TP_IMAGE_BAD_VECTORS, TP_IMAGE_BAD_VECTORS, TP_IMAGE_BAD_CRC, TP_IMAGE_BAD_CRC,
        TP_IMAGE_OK, TP_IMAGE_OK,
    };
    int seen[TP_IMAGE_VERDICT_COUNT] = {0};
    int how, v, lm3s;
    for (lm3s = 0; lm3s < 2; lm3s++) {
        rig_init(&R, lm3s);
        for (how = 0; how < HOWS; how++) {
            const tp_image_verdict got = corrupted(how);
            if (got != want[how])
                fprintf(stderr, "corruption %d: %s, not %s\n", how, tp_image_verdict_name(got),
                        tp_image_verdict_name(want[how]));
            CHECK_EQ(got, want[how]);
            seen[got]++;
        }
    }
    /* the verdicts of a map without keys (test_bootsig.c: those of keys) */
    for (v = 0; v < TP_IMAGE_UNSIGNED; v++)
        CHECK(seen[v] > 0);
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_OK), "ok") == 0);
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_BAD_CRC), "bad crc") == 0);
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_VERDICT_COUNT), "unknown") == 0);
    for (v = 0; v < TP_IMAGE_VERDICT_COUNT; v++) {
        int w;
        for (w = 0; w < v; w++)
            CHECK(strcmp(tp_image_verdict_name((tp_image_verdict)v),
                         tp_image_verdict_name((tp_image_verdict)w)) != 0);
    }
}

static void test_stage_in_odd_chunks(void)
{
    static const uint32_t pieces[] = {1, 3, 5, 2, 7, 64, 1000, 13};
    tp_stage st;
    uint32_t n, off = 0, erases;
    int i = 0;
    rig_init(&R, 0);
    memset(rig_stage(&R), 0x00, R.map.slot_size); /* whatever an older image left */
    n = img_make(img, &R.map, 3000, 11);
    memset(&st, 0, sizeof st);
    CHECK_EQ(tp_stage_write(&st, img, 4), TP_STAGE_EORDER);
    CHECK_EQ(tp_stage_finish(&st), TP_STAGE_EORDER);
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu); /* the seal page goes first */
    while (off < n) {
        uint32_t k = pieces[i++ % 8];
        if (k > n - off)
            k = n - off;
        CHECK_EQ(tp_stage_write(&st, img + off, k), 0);
        off += k;
    }
    erases = R.f.erases;
    CHECK_EQ(erases, 1 + (n + 1023) / 1024);
    CHECK_EQ(tp_stage_finish(&st), 0);
    CHECK_EQ(st.verdict, TP_IMAGE_OK);
    CHECK(memcmp(rig_stage(&R), img, n) == 0);
    CHECK_EQ(get32(rig_seal(&R)), TP_SEAL_STAGED);
    CHECK_EQ(get32(rig_seal(&R) + 4), 0xFFFFFFFFu);
    CHECK_EQ(R.f.failed, 0);
    CHECK_EQ(R.f.bad_addr, 0);
    /* nothing outside the staging slot was touched */
    for (off = 0; off < R.map.slot_size; off++)
        if (rig_run(&R)[off] != 0xFF)
            break;
    CHECK_EQ(off, R.map.slot_size);
    CHECK_EQ(tp_stage_write(&st, img, 4), TP_STAGE_EORDER); /* finished */
}

static void test_stage_room_and_padding(void)
{
    tp_stage st;
    const uint32_t max = tp_bootmap_image_max(&R.map);
    uint8_t pad[300], bad[2] = {TP_XM_PAD, 0x00};
    uint32_t n;
    rig_init(&R, 0);
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, max + 1), TP_STAGE_ERANGE);
    CHECK_EQ(R.f.erases, 0);
    /* an image filling the room exactly, then XMODEM's padding past it */
    n = img_make(img, &R.map, max - TP_TRAILER_SIZE, 12);
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(tp_stage_write(&st, img, n), 0);
    memset(pad, TP_XM_PAD, sizeof pad);
    CHECK_EQ(tp_stage_write(&st, pad, sizeof pad), 0);
    pad[0] = 0xFF;
    CHECK_EQ(tp_stage_write(&st, pad, 4), 0);
    CHECK_EQ(tp_stage_finish(&st), 0);
    CHECK_EQ(get32(rig_seal(&R)), TP_SEAL_STAGED);
    /* but a byte of data past the room is an image too big */
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
    CHECK_EQ(tp_stage_write(&st, img, n), 0);
    CHECK_EQ(tp_stage_write(&st, bad, 2), TP_STAGE_ERANGE);
    CHECK_EQ(tp_stage_finish(&st), TP_STAGE_EORDER);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
    /* with a size announced, not a byte more (padding neither) */
    n = img_make(img, &R.map, 512, 13);
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, n), 0);
    CHECK_EQ(tp_stage_write(&st, img, n), 0);
    CHECK_EQ(tp_stage_write(&st, pad + 1, 1), TP_STAGE_ERANGE);
    /* and finish wants all of it */
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, n), 0);
    CHECK_EQ(tp_stage_write(&st, img, n - 4), 0);
    CHECK_EQ(tp_stage_finish(&st), TP_STAGE_EORDER);
    CHECK_EQ(R.f.bad_addr, 0);
}

static void test_stage_finish_refuses(void)
{
    tp_stage st;
    uint32_t n;
    rig_init(&R, 0);
    n = img_make(img, &R.map, 2000, 14);
    img[100] ^= 1;
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(tp_stage_write(&st, img, n), 0);
    CHECK_EQ(tp_stage_finish(&st), TP_STAGE_EVERIFY);
    CHECK_EQ(st.verdict, TP_IMAGE_BAD_CRC);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
    /* the right image already in the slot from before, but only its start sent again */
    img[100] ^= 1;
    memcpy(rig_stage(&R), img, n);
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(tp_stage_write(&st, img, 1024), 0);
    CHECK_EQ(tp_stage_finish(&st), TP_STAGE_EVERIFY);
    CHECK_EQ(st.verdict, TP_IMAGE_NO_TRAILER);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
    /* an image sealed for the other map */
    rig_init(&R, 1);
    {
        tp_bootmap q;
        (void)tp_bootmap_of(TP_MAP_TPBOOT_QEMU_CODE, &q);
        n = img_make(img, &q, 2000, 15);
    }
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(tp_stage_write(&st, img, n), 0);
    CHECK_EQ(tp_stage_finish(&st), TP_STAGE_EVERIFY);
    CHECK_EQ(st.verdict, TP_IMAGE_WRONG_TARGET);
}

static void test_decide_and_install(void)
{
    tp_stage st;
    uint32_t n, n2;
    rig_init(&R, 0);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_WAIT);
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), TP_STAGE_EVERIFY);
    n = img_make(img, &R.map, 1500, 20);
    rig_install(&R, img, n, 0);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_RUN);
    /* a new image staged: install it */
    n2 = img_make(img2, &R.map, 4000, 21);
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(tp_stage_write(&st, img2, n2), 0);
    CHECK_EQ(tp_stage_finish(&st), 0);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_INSTALL);
    CHECK_EQ(rig_running(&R, img, n, img2, n2), -2);
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), 0);
    CHECK_EQ(get32(rig_seal(&R) + 4), TP_SEAL_INSTALLED);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, img, n, img2, n2), 2);
    /* installing again (a cut before INSTALLED) is harmless */
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), 0);
    CHECK_EQ(rig_running(&R, img, n, img2, n2), 2);
    /* a staged image that no longer verifies is not installed */
    put32(rig_seal(&R) + 4, 0xFFFFFFFFu);
    put32(rig_seal(&R), TP_SEAL_STAGED);
    rig_stage(&R)[50] ^= 4;
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_RUN);
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), TP_STAGE_EVERIFY);
    /* a run slot that does not verify, and nothing good staged: wait */
    rig_run(&R)[60] ^= 4;
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_WAIT);
    CHECK_EQ(R.f.bad_addr, 0);
    CHECK_EQ(R.f.set_bits, 0);
}

static void test_an_installed_copy_repairs_a_damaged_run_slot(void)
{
    tp_stage st;
    uint32_t n, n2;
    rig_init(&R, 0);
    n = img_make(img, &R.map, 1500, 30);
    rig_install(&R, img, n, 0);
    n2 = img_make(img2, &R.map, 3000, 31);
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(tp_stage_write(&st, img2, n2), 0);
    CHECK_EQ(tp_stage_finish(&st), 0);
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), 0);
    CHECK_EQ(get32(rig_seal(&R) + 4), TP_SEAL_INSTALLED);
    /* the run slot is damaged after its install: the staged copy repairs it */
    rig_run(&R)[200] ^= 0x10;
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_INSTALL);
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), 0);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, img, n, img2, n2), 2);
    /* both damaged: wait */
    rig_run(&R)[200] ^= 0x10;
    rig_stage(&R)[200] ^= 0x10;
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_WAIT);
    CHECK_EQ(R.f.set_bits, 0);
}

static void test_install_fails_with_the_flash(void)
{
    uint32_t n;
    rig_init(&R, 0);
    n = img_make(img, &R.map, 1500, 22);
    memcpy(rig_stage(&R), img, n);
    put32(rig_seal(&R), TP_SEAL_STAGED);
    tp_simflash_cut(&R.f, 3, TP_SIMFLASH_CUT_LOW);
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), TP_STAGE_EFLASH);
    tp_simflash_power_on(&R.f);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_INSTALL);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, 0, 0, img, n), 2);
}

/* every staging code has its words, and only those */
static void test_stage_strerror(void)
{
    const int codes[] = {0, TP_STAGE_EFLASH, TP_STAGE_ERANGE, TP_STAGE_EORDER, TP_STAGE_EVERIFY};
    unsigned i, k;
    for (i = 0; i < sizeof codes / sizeof codes[0]; i++) {
        CHECK(tp_stage_strerror(codes[i]) != NULL && tp_stage_strerror(codes[i])[0] != '\0');
        for (k = 0; k < i; k++)
            CHECK(strcmp(tp_stage_strerror(codes[i]), tp_stage_strerror(codes[k])) != 0);
    }
    CHECK(strcmp(tp_stage_strerror(0), "ok") == 0);
    CHECK(tp_stage_strerror(1) == NULL);
    CHECK(tp_stage_strerror(TP_STAGE_EVERIFY - 1) == NULL);
}

int main(void)
{
    RUN(test_crc32_vectors);
    RUN(test_maps_from_the_description);
    RUN(test_a_sealed_image_verifies);
    RUN(test_every_verdict_from_one_corruption);
    RUN(test_stage_in_odd_chunks);
    RUN(test_stage_room_and_padding);
    RUN(test_stage_finish_refuses);
    RUN(test_decide_and_install);
    RUN(test_an_installed_copy_repairs_a_damaged_run_slot);
    RUN(test_install_fails_with_the_flash);
    RUN(test_stage_strerror);
    return check_report("test_bootimage");
}
