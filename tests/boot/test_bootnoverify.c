/* test_bootnoverify.c - the image check and the staging slot of a build
 * that never verifies a signature itself (TP_BOOT_VERIFY=0: an
 * application's, the tpboot robot image's staging; mk/bootcore.mk builds
 * this test and firmware/boot with it).  A map without keys (the
 * application's) checks an image's structure and CRC as ever; a map with
 * keys refuses every image, good signature or none, without reading its
 * key list; nothing refused is ever STAGED. */
#include <string.h>

#include "bootrig.h"
#include "check.h"

#if !defined(TP_BOOT_VERIFY) || TP_BOOT_VERIFY != 0
#error "test_bootnoverify.c is built with -DTP_BOOT_VERIFY=0 (mk/bootcore.mk)"
#endif

static rig R;
static uint8_t img[RIG_IMG_MAX], img2[RIG_IMG_MAX];
static uint8_t pub_a[TP_SIG_PUB_LEN];
/* a list of one byte: a read of the magic is an overflow (ASan stops it) */
static const uint8_t no_list[1];

/* the application's map: no keys, no table (tp_bootmap_lm3s8962's) */
static void app_map(int lm3s)
{
    rig_init(&R, lm3s);
    R.map.keys = 0;
    R.map.api = 0;
}

/* a loader's map whose list holds key A */
static void keyed_map(int lm3s)
{
    rig_init(&R, lm3s);
    rig_keys(&R, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_a, 1);
}

static tp_image_verdict verdict(const uint8_t *im, uint32_t n, tp_image_info *info)
{
    tp_simflash_blank(&R.f);
    memcpy(rig_run(&R), im, n);
    return tp_image_check(&R.map, &R.f.ops, R.map.run_base, info);
}

/* a transfer of n bytes of im into the staging slot: OK when STAGED, else
 * the verdict (and then the slot is not STAGED) */
static int stage(const uint8_t *im, uint32_t n)
{
    tp_stage st;
    int r;
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, 0), 0);
    CHECK_EQ(tp_stage_write(&st, im, n), 0);
    r = tp_stage_finish(&st);
    if (r == 0) {
        CHECK_EQ(get32(rig_seal(&R)), TP_SEAL_STAGED);
        return TP_IMAGE_OK;
    }
    CHECK_EQ(r, TP_STAGE_EVERIFY);
    CHECK(st.verdict != TP_IMAGE_OK);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
    return (int)st.verdict;
}

/* the trailer's own CRC again after a change to it */
static void fix_trailer(uint8_t *im, uint32_t len)
{
    put32(im + len + TP_TRAILER_OFF_TRAILER_CRC, tp_crc32(0, im + len, TP_TRAILER_OFF_TRAILER_CRC));
}

static void test_a_map_without_keys_checks_the_structure(void)
{
    int lm3s;
    for (lm3s = 0; lm3s < 2; lm3s++) {
        const uint32_t len = 2048, n = len + TP_TRAILER_SIZE;
        tp_image_info info;
        uint8_t *t = img2 + len;
        app_map(lm3s);
        CHECK_EQ(img_make(img, &R.map, len, 5), n);
        CHECK_EQ(verdict(img, n, &info), TP_IMAGE_OK);
        CHECK_EQ(info.image_len, len);
        CHECK_EQ(info.version, 5);
        CHECK_EQ(info.image_crc, tp_crc32(0, img, len));
        CHECK_EQ(info.entry, R.map.run_base + 0x41u);
        CHECK_EQ(info.total, n);
        /* one corruption of each kind, each refused as the loader would */
        memcpy(img2, img, n);
        put32(img2 + TP_TRAILER_LENGTH_VECTOR_OFFSET, 0);
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_NO_LENGTH);
        memcpy(img2, img, n);
        t[0] ^= 1;
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_NO_TRAILER);
        memcpy(img2, img, n);
        t[TP_TRAILER_OFF_VERSION] ^= 0x10;
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_BAD_TRAILER);
        memcpy(img2, img, n);
        img_seal(img2, len, R.map.run_base, TP_MAP_RONE_CODE, 5);
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_WRONG_TARGET);
        img_seal(img2, len, R.map.run_base + 0x1000u, R.map.code, 5);
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_WRONG_ADDRESS);
        memcpy(img2, img, n);
        put32(img2, R.map.ram_base + R.map.ram_size + 4);
        img_seal(img2, len, R.map.run_base, R.map.code, 5);
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_BAD_VECTORS);
        memcpy(img2, img, n);
        put32(img2 + 4, R.map.run_base + len + 1);
        img_seal(img2, len, R.map.run_base, R.map.code, 5);
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_BAD_VECTORS);
        memcpy(img2, img, n);
        img2[1500] ^= 0x80;
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_BAD_CRC);
        memcpy(img2, img, n);
        put32(t + TP_TRAILER_OFF_IMAGE_CRC, get32(t + TP_TRAILER_OFF_IMAGE_CRC) + 1);
        fix_trailer(img2, len);
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_BAD_CRC);
        /* a signed image: its block counted in the room, not checked (the
         * loader verifies it before it installs) */
        memcpy(img2, img, n);
        CHECK_EQ(verdict(img2, img_sign(img2, len, img_seed_a), &info), TP_IMAGE_OK);
        CHECK_EQ(info.total, n + TP_SIG_SIZE);
        CHECK_EQ(R.f.bad_addr, 0);
    }
}

static void test_a_map_with_keys_refuses_every_image(void)
{
    int lm3s;
    for (lm3s = 0; lm3s < 2; lm3s++) {
        const uint32_t len = 2048;
        uint32_t n;
        keyed_map(lm3s);
        n = img_make(img, &R.map, len, 7);
        CHECK_EQ(verdict(img, n, 0), TP_IMAGE_BAD_SIGNATURE); /* unsigned */
        n = img_sign(img, len, img_seed_a); /* signed with the map's own key */
        CHECK_EQ(verdict(img, n, 0), TP_IMAGE_BAD_SIGNATURE);
        n = img_keys(img2, &R.map, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_a, 1, 1, img_seed_a);
        CHECK_EQ(verdict(img2, n, 0), TP_IMAGE_BAD_SIGNATURE); /* a key update */
        /* a loader's list without keys, and one without a table */
        rig_keys(&R, 0, 0);
        CHECK_EQ(verdict(img, img_sign(img, len, img_seed_a), 0), TP_IMAGE_BAD_SIGNATURE);
        keyed_map(lm3s);
        R.map.api = 0;
        CHECK_EQ(verdict(img, img_sign(img, len, img_seed_a), 0), TP_IMAGE_BAD_SIGNATURE);
        /* the list is never read: a list too short to read is refused the same */
        R.keys.current = no_list;
        CHECK_EQ(verdict(img, img_sign(img, len, img_seed_a), 0), TP_IMAGE_BAD_SIGNATURE);
        /* the structure is still checked first */
        put32(img + TP_TRAILER_LENGTH_VECTOR_OFFSET, 0);
        CHECK_EQ(verdict(img, len + TP_TRAILER_SIZE + TP_SIG_SIZE, 0), TP_IMAGE_NO_LENGTH);
        CHECK_EQ(R.f.bad_addr, 0);
    }
}

static void test_key_updates_on_a_map_without_keys(void)
{
    uint32_t n;
    app_map(1);
    /* signed: taken, its list left to the loader (it checks the list
     * against its own before it installs it) */
    n = img_keys(img, &R.map, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_a, 1, 3, img_seed_a);
    CHECK_EQ(verdict(img, n, 0), TP_IMAGE_OK);
    CHECK_EQ(stage(img, n), TP_IMAGE_OK);
    /* unsigned: refused, as by the loader */
    n = img_keys(img, &R.map, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_a, 1, 3, img_seed_a);
    put32(img + TP_KEYUPD_SIZE + TP_TRAILER_OFF_FLAGS, TP_SIG_FLAG_KEYS);
    fix_trailer(img, TP_KEYUPD_SIZE);
    CHECK_EQ(verdict(img, TP_KEYUPD_SIZE + TP_TRAILER_SIZE, 0), TP_IMAGE_UNSIGNED);
    CHECK_EQ(stage(img, TP_KEYUPD_SIZE + TP_TRAILER_SIZE), TP_IMAGE_UNSIGNED);
    /* a key update of the wrong size, or with a load address */
    img_make(img, &R.map, TP_KEYUPD_SIZE + 64, 3);
    img_seal(img, TP_KEYUPD_SIZE + 64, 0, R.map.code, 3);
    put32(img + TP_KEYUPD_SIZE + 64 + TP_TRAILER_OFF_FLAGS, TP_SIG_FLAG_KEYS);
    fix_trailer(img, TP_KEYUPD_SIZE + 64);
    CHECK_EQ(verdict(img, img_sign(img, TP_KEYUPD_SIZE + 64, img_seed_a), 0), TP_IMAGE_BAD_KEYS);
    n = img_keys(img, &R.map, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_a, 1, 3, img_seed_a);
    put32(img + TP_KEYUPD_SIZE + TP_TRAILER_OFF_LOAD_ADDR, R.map.run_base);
    fix_trailer(img, TP_KEYUPD_SIZE);
    CHECK_EQ(verdict(img, n, 0), TP_IMAGE_WRONG_ADDRESS);
}

static void test_staging_stages_only_what_checked(void)
{
    uint32_t n;
    int lm3s;
    for (lm3s = 0; lm3s < 2; lm3s++) {
        app_map(lm3s);
        n = img_make(img, &R.map, 3000, 11);
        CHECK_EQ(stage(img, n), TP_IMAGE_OK);
        CHECK(memcmp(rig_stage(&R), img, n) == 0);
        /* an older version than the run slot's: no version rule without keys */
        rig_install(&R, img, n, 0);
        n = img_make(img2, &R.map, 2500, 10);
        CHECK_EQ(stage(img2, n), TP_IMAGE_OK);
        /* a damaged one, and one whose trailer is left from the last transfer */
        img2[100] ^= 1;
        CHECK_EQ(stage(img2, n), TP_IMAGE_BAD_CRC);
        img2[100] ^= 1;
        CHECK_EQ(stage(img2, n), TP_IMAGE_OK);
        CHECK_EQ(stage(img2, 1024), TP_IMAGE_NO_TRAILER);
        /* a map with keys: nothing is STAGED, its own key's image neither */
        keyed_map(lm3s);
        img_make(img, &R.map, 3000, 12);
        n = img_sign(img, 3000, img_seed_a);
        CHECK_EQ(stage(img, n), TP_IMAGE_BAD_SIGNATURE);
        n = img_keys(img2, &R.map, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_a, 1, 1, img_seed_a);
        CHECK_EQ(stage(img2, n), TP_IMAGE_BAD_SIGNATURE);
        R.keys.current = no_list; /* never read */
        n = img_sign(img, 3000, img_seed_a);
        CHECK_EQ(stage(img, n), TP_IMAGE_BAD_SIGNATURE);
        CHECK_EQ(R.f.bad_addr, 0);
        CHECK_EQ(R.f.set_bits, 0);
    }
}

int main(void)
{
    img_pub(pub_a, img_seed_a);
    RUN(test_a_map_without_keys_checks_the_structure);
    RUN(test_a_map_with_keys_refuses_every_image);
    RUN(test_key_updates_on_a_map_without_keys);
    RUN(test_staging_stages_only_what_checked);
    return check_report("test_bootnoverify");
}
