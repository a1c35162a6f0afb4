/* test_bootsig.c - the check of a signed image with the lab's key in the
 * map (boot.json "signature"): every refusal from one corruption each, a
 * map without a key unchanged, the room with the block, the install
 * carrying the block, and tp_stage_finish's refusal of an older version. */
#include <string.h>

#include "bootrig.h"
#include "check.h"

static rig R;
static uint8_t img[RIG_IMG_MAX], img2[RIG_IMG_MAX];

static const uint8_t key[32] = {
    0x5e, 0x0b, 0x1d, 0x9a, 0x33, 0xc4, 0x70, 0x2f, 0x86, 0x11, 0xe8, 0x4d, 0xb0, 0x6a, 0x95, 0x07,
    0xdc, 0x28, 0x41, 0xfa, 0x63, 0x9e, 0x1c, 0x55, 0xa7, 0x3b, 0x80, 0xe2, 0x19, 0xc7, 0x6e, 0xf4,
};
static const uint8_t other[32] = {
    0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0a, 0x0b, 0x0c, 0x0d, 0x0e, 0x0f, 0x10,
    0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x1b, 0x1c, 0x1d, 0x1e, 0x1f, 0x20,
};

static void keyed(int lm3s, const uint8_t *k, uint32_t n)
{
    rig_init(&R, lm3s);
    R.map.key = k;
    R.map.key_len = n;
}

static tp_image_verdict verdict(const uint8_t *im, uint32_t n, tp_image_info *info)
{
    tp_simflash_blank(&R.f);
    memcpy(rig_run(&R), im, n);
    return tp_image_check(&R.map, &R.f.ops, R.map.run_base, info);
}

/* the trailer's own CRC again after a change to it (what a forger does) */
static void fix_trailer(uint8_t *im, uint32_t len)
{
    put32(im + len + TP_TRAILER_OFF_TRAILER_CRC, tp_crc32(0, im + len, TP_TRAILER_OFF_TRAILER_CRC));
}

static void test_a_signed_image_verifies(void)
{
    int lm3s;
    for (lm3s = 0; lm3s < 2; lm3s++) {
        tp_image_info info;
        uint32_t n;
        keyed(lm3s, key, sizeof key);
        img_make(img, &R.map, 2048, 7);
        n = img_sign(img, 2048, key, sizeof key);
        CHECK_EQ(n, 2048 + TP_TRAILER_SIZE + TP_SIG_SIZE);
        CHECK_EQ(verdict(img, n, &info), TP_IMAGE_OK);
        CHECK_EQ(info.version, 7);
        CHECK_EQ(info.flags, TP_SIG_FLAG_SIGNED);
        CHECK_EQ(info.total, n);
        /* keys of the smallest and largest lengths */
        keyed(lm3s, other, TP_SIG_KEY_MIN);
        n = img_sign(img, 2048, other, TP_SIG_KEY_MIN);
        CHECK_EQ(verdict(img, n, 0), TP_IMAGE_OK);
        {
            uint8_t big[TP_SIG_KEY_MAX];
            memset(big, 0xA5, sizeof big);
            keyed(lm3s, big, sizeof big);
            n = img_sign(img, 2048, big, sizeof big);
            CHECK_EQ(verdict(img, n, 0), TP_IMAGE_OK);
        }
        /* without a key the block is ignored: signed or not, it verifies */
        rig_init(&R, lm3s);
        n = img_sign(img, 2048, key, sizeof key);
        CHECK_EQ(verdict(img, n, &info), TP_IMAGE_OK);
        CHECK_EQ(info.total, n);
        CHECK_EQ(verdict(img, 2048 + TP_TRAILER_SIZE, 0), TP_IMAGE_OK); /* block erased */
        img_make(img, &R.map, 2048, 7);
        CHECK_EQ(verdict(img, 2048 + TP_TRAILER_SIZE, &info), TP_IMAGE_OK);
        CHECK_EQ(info.total, 2048 + TP_TRAILER_SIZE);
        CHECK_EQ(R.f.bad_addr, 0);
    }
}

enum {
    UNSIGNED, FLAG_CLEARED, KEY_ID, WRONG_KEY, SAME_ID_OTHER_KEY, BLOCK_MAGIC, IMAGE_BYTE_FORGED,
    IMAGE_BYTE, TRAILER_BYTE, VERSION_FORGED, RESERVED_FORGED, MAC_BIT, BLOCK_ERASED, BLOCK_HALF,
    BAD_KEY_LEN, KEY_LEN_ONLY, HOWS
};

static tp_image_verdict corrupted(int how)
{
    const uint32_t len = 2048;
    uint8_t *t = img2 + len, *b = t + TP_TRAILER_SIZE;
    uint32_t n;
    img_make(img2, &R.map, len, 9);
    n = img_sign(img2, len, key, sizeof key);
    switch (how) {
    case UNSIGNED: img_make(img2, &R.map, len, 9); n = len + TP_TRAILER_SIZE; break;
    case FLAG_CLEARED: put32(t + TP_TRAILER_OFF_FLAGS, 0); fix_trailer(img2, len); break;
    case KEY_ID: b[TP_SIG_OFF_KEY_ID] ^= 1; break;
    case WRONG_KEY: img_sign(img2, len, other, sizeof other); break;
    case SAME_ID_OTHER_KEY: {
        /* the block names the map's key, the MAC is another key's */
        uint8_t id[4];
        memcpy(id, b + TP_SIG_OFF_KEY_ID, 4);
        img_sign(img2, len, other, sizeof other);
        memcpy(b + TP_SIG_OFF_KEY_ID, id, 4);
        break;
    }
    case BLOCK_MAGIC: b[0] ^= 0x20; break;
    case IMAGE_BYTE_FORGED:
        /* a changed byte with the CRC-32s made to match: only the MAC sees it */
        img2[1500] ^= 0x80;
        put32(t + TP_TRAILER_OFF_IMAGE_CRC, tp_crc32(0, img2, len));
        fix_trailer(img2, len);
        break;
    case IMAGE_BYTE: img2[1500] ^= 0x80; break;
    case TRAILER_BYTE: t[TP_TRAILER_OFF_SHA256 + 5] ^= 1; fix_trailer(img2, len); break;
    case VERSION_FORGED: put32(t + TP_TRAILER_OFF_VERSION, 1000); fix_trailer(img2, len); break;
    case RESERVED_FORGED: put32(t + TP_TRAILER_OFF_RESERVED, 1); fix_trailer(img2, len); break;
    case MAC_BIT: b[TP_SIG_OFF_MAC + 31] ^= 0x40; break;
    case BLOCK_ERASED: memset(b, 0xFF, TP_SIG_SIZE); break;
    case BLOCK_HALF: memset(b + 20, 0xFF, TP_SIG_SIZE - 20); break;
    case BAD_KEY_LEN: R.map.key_len = TP_SIG_KEY_MIN - 1; break;
    case KEY_LEN_ONLY: R.map.key = 0; break;
    }
    {
        const tp_image_verdict v = verdict(img2, n, 0);
        R.map.key = key;
        R.map.key_len = sizeof key;
        return v;
    }
}

static void test_every_refusal_from_one_corruption(void)
{
    static const tp_image_verdict want[HOWS] = {
        TP_IMAGE_UNSIGNED, TP_IMAGE_UNSIGNED, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE,
        TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_CRC,
        TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE,
        TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE,
    };
    int how, lm3s;
    for (lm3s = 0; lm3s < 2; lm3s++) {
        keyed(lm3s, key, sizeof key);
        for (how = 0; how < HOWS; how++) {
            const tp_image_verdict w = want[how], got = corrupted(how);
            if (got != w)
                fprintf(stderr, "corruption %d: %s, not %s\n", how, tp_image_verdict_name(got),
                        tp_image_verdict_name(w));
            CHECK_EQ(got, w);
        }
    }
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_UNSIGNED), "unsigned") == 0);
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_BAD_SIGNATURE), "bad signature") == 0);
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_OLD_VERSION), "old version") == 0);
}

/* image + trailer + block must fit tp_bootmap_image_max */
static void test_room_counts_the_block(void)
{
    int k;
    for (k = 0; k < 2; k++) {
        const uint32_t max = (rig_init(&R, 0), tp_bootmap_image_max(&R.map));
        uint32_t n;
        if (k)
            keyed(0, key, sizeof key);
        img_make(img, &R.map, max - TP_TRAILER_SIZE - TP_SIG_SIZE, 3);
        n = img_sign(img, max - TP_TRAILER_SIZE - TP_SIG_SIZE, key, sizeof key);
        CHECK_EQ(n, max);
        CHECK_EQ(verdict(img, n, 0), TP_IMAGE_OK);
        /* 4 bytes more: the unsigned image would fit, the signed one does not */
        img_make(img, &R.map, max - TP_TRAILER_SIZE - TP_SIG_SIZE + 4, 3);
        if (!k)
            CHECK_EQ(verdict(img, max - TP_SIG_SIZE + 4, 0), TP_IMAGE_OK);
        put32(img + max - TP_SIG_SIZE + 4 - TP_TRAILER_SIZE + TP_TRAILER_OFF_FLAGS, TP_SIG_FLAG_SIGNED);
        fix_trailer(img, max - TP_TRAILER_SIZE - TP_SIG_SIZE + 4);
        CHECK_EQ(verdict(img, max - TP_SIG_SIZE + 4, 0), TP_IMAGE_NO_LENGTH);
    }
}

/* a transfer of n bytes of im into the staging slot: tp_stage_finish's result */
static int stage(const uint8_t *im, uint32_t n, uint32_t announced)
{
    tp_stage st;
    CHECK_EQ(tp_stage_begin(&st, &R.map, &R.f.ops, announced), 0);
    CHECK_EQ(tp_stage_write(&st, im, n), 0);
    return tp_stage_finish(&st) == 0 ? TP_IMAGE_OK : (int)st.verdict;
}

static void test_stage_and_install_carry_the_block(void)
{
    uint32_t n;
    keyed(0, key, sizeof key);
    img_make(img, &R.map, 3000, 4);
    n = img_sign(img, 3000, key, sizeof key);
    CHECK_EQ(stage(img, n, n), TP_IMAGE_OK);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_INSTALL);
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), 0);
    CHECK(memcmp(rig_run(&R), img, n) == 0);
    CHECK_EQ(tp_image_check(&R.map, &R.f.ops, R.map.run_base, 0), TP_IMAGE_OK);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_RUN);
    /* an unsigned image is refused at finish, and never STAGED */
    img_make(img2, &R.map, 3000, 5);
    CHECK_EQ(stage(img2, 3000 + TP_TRAILER_SIZE, 0), TP_IMAGE_UNSIGNED);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
    /* the same signed image again, its block cut off: the block left from
     * the last transfer does not count (it must come in this one) */
    CHECK_EQ(stage(img, n, n), TP_IMAGE_OK);
    CHECK_EQ(stage(img, n - TP_SIG_SIZE, 0), TP_IMAGE_BAD_SIGNATURE);
    CHECK_EQ(stage(img, n - 4, 0), TP_IMAGE_BAD_SIGNATURE);
    /* an unsigned image in the run slot does not run once there is a key */
    tp_simflash_blank(&R.f);
    memcpy(rig_run(&R), img2, 3000 + TP_TRAILER_SIZE);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_WAIT);
    R.map.key = 0;
    R.map.key_len = 0;
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_RUN);
    CHECK_EQ(R.f.bad_addr + R.f.set_bits, 0);
}

/* the run slot holds a signed image of version run_v: may version v be staged? */
static int stage_over(uint32_t run_v, uint32_t v, int keyed_map)
{
    uint32_t n;
    tp_simflash_blank(&R.f);
    img_make(img, &R.map, 1500, run_v);
    n = img_sign(img, 1500, key, sizeof key);
    rig_install(&R, img, n, 1);
    img_make(img2, &R.map, 2500, v);
    n = img_sign(img2, 2500, key, sizeof key);
    R.map.key = keyed_map ? key : 0;
    R.map.key_len = keyed_map ? sizeof key : 0;
    return stage(img2, n, 0);
}

static void test_no_going_back_to_an_older_version(void)
{
    uint32_t n;
    rig_init(&R, 1);
    CHECK_EQ(stage_over(5, 4, 1), TP_IMAGE_OLD_VERSION);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu); /* not STAGED */
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_RUN); /* the old one keeps running */
    CHECK_EQ(stage_over(5, 0, 1), TP_IMAGE_OLD_VERSION);
    CHECK_EQ(stage_over(0xFFFFFFFFu, 0xFFFFFFFEu, 1), TP_IMAGE_OLD_VERSION);
    CHECK_EQ(stage_over(5, 5, 1), TP_IMAGE_OK); /* the same again: re-flash */
    CHECK_EQ(stage_over(5, 6, 1), TP_IMAGE_OK);
    CHECK_EQ(stage_over(5, 4, 0), TP_IMAGE_OK); /* no key: no version rule */
    /* only a run slot image that verifies counts: one whose MAC is broken,
     * or an unsigned one, claiming version 9, does not hold version 4 back */
    CHECK_EQ(stage_over(9, 4, 1), TP_IMAGE_OLD_VERSION);
    R.map.key = key;
    R.map.key_len = sizeof key;
    rig_run(&R)[1500 + TP_TRAILER_SIZE + TP_SIG_OFF_MAC] ^= 1;
    memset(rig_stage(&R), 0xFF, R.map.slot_size);
    img_make(img2, &R.map, 2500, 4);
    n = img_sign(img2, 2500, key, sizeof key);
    CHECK_EQ(stage(img2, n, 0), TP_IMAGE_OK);
    tp_simflash_blank(&R.f);
    img_make(img, &R.map, 1500, 9);
    rig_install(&R, img, 1500 + TP_TRAILER_SIZE, 0);
    CHECK_EQ(stage(img2, n, 0), TP_IMAGE_OK);
    /* and a run slot with garbage in word 7 reads nothing out of bounds */
    tp_simflash_blank(&R.f);
    put32(rig_run(&R) + TP_TRAILER_LENGTH_VECTOR_OFFSET, 0xFFFFFFF0u);
    CHECK_EQ(stage(img2, n, 0), TP_IMAGE_OK);
    CHECK_EQ(R.f.bad_addr, 0);
}

int main(void)
{
    RUN(test_a_signed_image_verifies);
    RUN(test_every_refusal_from_one_corruption);
    RUN(test_room_counts_the_block);
    RUN(test_stage_and_install_carry_the_block);
    RUN(test_no_going_back_to_an_older_version);
    return check_report("test_bootsig");
}
