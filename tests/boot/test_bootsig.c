/* test_bootsig.c - the check of a signed image with public keys in the map
 * (boot.json "signature", "key_block"): every refusal from one corruption
 * each, a map without keys unchanged, the room with the block, the install
 * carrying the block, tp_stage_finish's refusal of an older version, and
 * key updates (boot.json "key_update"): what a loader takes, what it
 * refuses, and that a revoked key's images are refused afterwards. */
#include <string.h>

#include "bootrig.h"
#include "check.h"

static rig R;
static uint8_t img[RIG_IMG_MAX], img2[RIG_IMG_MAX];
static uint8_t pub_a[TP_SIG_PUB_LEN], pub_b[TP_SIG_PUB_LEN], pub_c[TP_SIG_PUB_LEN];

/* the loader's own list: the keys given, in order */
static void keyed(int lm3s, const uint8_t *k1, const uint8_t *k2, const uint8_t *k3)
{
    uint8_t list[3][TP_SIG_PUB_LEN];
    uint32_t n = 0;
    const uint8_t *ks[3];
    unsigned i;
    ks[0] = k1;
    ks[1] = k2;
    ks[2] = k3;
    rig_init(&R, lm3s);
    for (i = 0; i < 3; i++)
        if (ks[i] != NULL)
            memcpy(list[n++], ks[i], TP_SIG_PUB_LEN);
    rig_keys(&R, (const uint8_t(*)[TP_SIG_PUB_LEN])list, n);
}

static tp_image_verdict verdict(const uint8_t *im, uint32_t n, tp_image_info *info)
{
    memset(rig_run(&R), 0xFF, R.map.slot_size);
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
        keyed(lm3s, pub_a, NULL, NULL);
        img_make(img, &R.map, 2048, 7);
        n = img_sign(img, 2048, img_seed_a);
        CHECK_EQ(n, 2048 + TP_TRAILER_SIZE + TP_SIG_SIZE);
        CHECK_EQ(verdict(img, n, &info), TP_IMAGE_OK);
        CHECK_EQ(info.version, 7);
        CHECK_EQ(info.flags, TP_SIG_FLAG_SIGNED);
        CHECK_EQ(info.total, n);
        /* a key anywhere in a longer list is found by its id */
        keyed(lm3s, pub_b, pub_c, pub_a);
        CHECK_EQ(verdict(img, n, 0), TP_IMAGE_OK);
        n = img_sign(img, 2048, img_seed_c);
        CHECK_EQ(verdict(img, n, 0), TP_IMAGE_OK);
        /* without keys the block is not checked: signed or not, it verifies */
        rig_init(&R, lm3s);
        n = img_sign(img, 2048, img_seed_a);
        CHECK_EQ(verdict(img, n, &info), TP_IMAGE_OK);
        CHECK_EQ(info.total, n);
        CHECK_EQ(verdict(img, 2048 + TP_TRAILER_SIZE, 0), TP_IMAGE_OK); /* block erased */
        img_make(img, &R.map, 2048, 7);
        CHECK_EQ(verdict(img, 2048 + TP_TRAILER_SIZE, &info), TP_IMAGE_OK);
        CHECK_EQ(info.total, 2048 + TP_TRAILER_SIZE);
        /* nor with an application's map (no keys at all: the loader checks) */
        R.map.keys = 0;
        n = img_sign(img, 2048, img_seed_b);
        CHECK_EQ(verdict(img, n, 0), TP_IMAGE_OK);
        CHECK_EQ(R.f.bad_addr, 0);
    }
}

enum {
    UNSIGNED, FLAG_CLEARED, KEY_ID, WRONG_KEY, SAME_ID_OTHER_KEY, BLOCK_MAGIC, IMAGE_BYTE_FORGED,
    IMAGE_BYTE, TRAILER_BYTE, VERSION_FORGED, RESERVED_FORGED, SIG_R_BIT, SIG_S_BIT, S_PLUS_L,
    BLOCK_ERASED, BLOCK_HALF, LIST_BROKEN, NO_API, SMALL_ORDER_KEY, HOWS
};

/* s += L (little-endian, mod 2^256): the same S to a careless verifier */
static void add_l(uint8_t *s)
{
    static const uint8_t l[32] = {0xed, 0xd3, 0xf5, 0x5c, 0x1a, 0x63, 0x12, 0x58, 0xd6, 0x9c, 0xf7,
                                  0xa2, 0xde, 0xf9, 0xde, 0x14, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                  0, 0, 0, 0x10};
    unsigned i, c = 0;
    for (i = 0; i < 32; i++) {
        c += (unsigned)s[i] + l[i];
        s[i] = (uint8_t)c;
        c >>= 8;
    }
}

static tp_image_verdict corrupted(int how, int lm3s)
{
    const uint32_t len = 2048;
    uint8_t *t = img2 + len, *b = t + TP_TRAILER_SIZE;
    uint32_t n;
    keyed(lm3s, pub_a, NULL, NULL);
    img_make(img2, &R.map, len, 9);
    n = img_sign(img2, len, img_seed_a);
    switch (how) {
    case UNSIGNED: img_make(img2, &R.map, len, 9); n = len + TP_TRAILER_SIZE; break;
    case FLAG_CLEARED: put32(t + TP_TRAILER_OFF_FLAGS, 0); fix_trailer(img2, len); break;
    case KEY_ID: b[TP_SIG_OFF_KEY_ID + 7] ^= 1; break;
    case WRONG_KEY: img_sign(img2, len, img_seed_b); break;
    case SAME_ID_OTHER_KEY: {
        /* the block names the map's key, the signature is another key's */
        uint8_t id[TP_SIG_KEY_ID_LEN];
        memcpy(id, b + TP_SIG_OFF_KEY_ID, sizeof id);
        img_sign(img2, len, img_seed_b);
        memcpy(b + TP_SIG_OFF_KEY_ID, id, sizeof id);
        break;
    }
    case BLOCK_MAGIC: b[0] ^= 0x20; break;
    case IMAGE_BYTE_FORGED:
        /* a changed byte with the CRC-32s made to match: only the signature sees it */
        img2[1500] ^= 0x80;
        put32(t + TP_TRAILER_OFF_IMAGE_CRC, tp_crc32(0, img2, len));
        fix_trailer(img2, len);
        break;
    case IMAGE_BYTE: img2[1500] ^= 0x80; break;
    case TRAILER_BYTE: t[TP_TRAILER_OFF_SHA256 + 5] ^= 1; fix_trailer(img2, len); break;
    case VERSION_FORGED: put32(t + TP_TRAILER_OFF_VERSION, 1000); fix_trailer(img2, len); break;
    case RESERVED_FORGED: put32(t + TP_TRAILER_OFF_RESERVED, 1); fix_trailer(img2, len); break;
    case SIG_R_BIT: b[TP_SIG_OFF_SIGNATURE + 3] ^= 0x40; break;
    case SIG_S_BIT: b[TP_SIG_OFF_SIGNATURE + 40] ^= 0x02; break;
    case S_PLUS_L: add_l(b + TP_SIG_OFF_SIGNATURE + 32); break;
    case BLOCK_ERASED: memset(b, 0xFF, TP_SIG_SIZE); break;
    case BLOCK_HALF: memset(b + 20, 0xFF, TP_SIG_SIZE - 20); break;
    case LIST_BROKEN: R.own[TP_KEYBLOCK_OFF_MAGIC] ^= 1; tp_keystore_load(&R.keys); break;
    case NO_API: R.map.api = 0; break;
    case SMALL_ORDER_KEY: {
        /* the identity as the only key, and R = B, S = 1: with a
         * verifier that took small-order keys this would sign anything */
        static const uint8_t id_point[32] = {1};
        uint8_t list[1][TP_SIG_PUB_LEN];
        memcpy(list[0], id_point, sizeof id_point);
        rig_keys(&R, (const uint8_t(*)[TP_SIG_PUB_LEN])list, 1);
        img_key_id(b + TP_SIG_OFF_KEY_ID, id_point);
        memset(b + TP_SIG_OFF_SIGNATURE, 0x66, 32);
        b[TP_SIG_OFF_SIGNATURE] = 0x58; /* B's encoding */
        memset(b + TP_SIG_OFF_SIGNATURE + 32, 0, 32);
        b[TP_SIG_OFF_SIGNATURE + 32] = 1;
        break;
    }
    }
    return verdict(img2, n, 0);
}

static void test_every_refusal_from_one_corruption(void)
{
    static const tp_image_verdict want[HOWS] = {
        TP_IMAGE_UNSIGNED,      TP_IMAGE_UNSIGNED,      TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE,
        TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_CRC,
        TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE,
        TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE,
        TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE, TP_IMAGE_BAD_SIGNATURE,
    };
    int how, lm3s;
    for (lm3s = 0; lm3s < 2; lm3s++) {
        for (how = 0; how < HOWS; how++) {
            const tp_image_verdict w = want[how], got = corrupted(how, lm3s);
            if (got != w)
                fprintf(stderr, "corruption %d: %s, not %s\n", how, tp_image_verdict_name(got),
                        tp_image_verdict_name(w));
            CHECK_EQ(got, w);
        }
    }
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_UNSIGNED), "unsigned") == 0);
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_BAD_SIGNATURE), "bad signature") == 0);
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_OLD_VERSION), "old version") == 0);
    CHECK(strcmp(tp_image_verdict_name(TP_IMAGE_BAD_KEYS), "bad keys") == 0);
}

/* image + trailer + block must fit tp_bootmap_image_max */
static void test_room_counts_the_block(void)
{
    int k;
    for (k = 0; k < 2; k++) {
        const uint32_t max = (rig_init(&R, 0), tp_bootmap_image_max(&R.map));
        uint32_t n;
        if (k)
            keyed(0, pub_a, NULL, NULL);
        img_make(img, &R.map, max - TP_TRAILER_SIZE - TP_SIG_SIZE, 3);
        n = img_sign(img, max - TP_TRAILER_SIZE - TP_SIG_SIZE, img_seed_a);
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
    keyed(0, pub_a, NULL, NULL);
    img_make(img, &R.map, 3000, 4);
    n = img_sign(img, 3000, img_seed_a);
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
    /* an unsigned image in the run slot does not run once there are keys */
    tp_simflash_blank(&R.f);
    memcpy(rig_run(&R), img2, 3000 + TP_TRAILER_SIZE);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_WAIT);
    rig_keys(&R, 0, 0);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_RUN);
    CHECK_EQ(R.f.bad_addr + R.f.set_bits, 0);
}

/* the run slot holds a signed image of version run_v: may version v be staged? */
static int stage_over(uint32_t run_v, uint32_t v, int keyed_map)
{
    uint32_t n;
    tp_simflash_blank(&R.f);
    img_make(img, &R.map, 1500, run_v);
    n = img_sign(img, 1500, img_seed_a);
    rig_install(&R, img, n, 1);
    img_make(img2, &R.map, 2500, v);
    n = img_sign(img2, 2500, img_seed_a);
    if (keyed_map)
        rig_keys(&R, (const uint8_t(*)[TP_SIG_PUB_LEN])pub_a, 1);
    else
        rig_keys(&R, 0, 0);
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
    /* only a run slot image that verifies counts: one whose signature is
     * broken, or an unsigned one, claiming version 9, does not hold
     * version 4 back */
    CHECK_EQ(stage_over(9, 4, 1), TP_IMAGE_OLD_VERSION);
    rig_run(&R)[1500 + TP_TRAILER_SIZE + TP_SIG_OFF_SIGNATURE] ^= 1;
    memset(rig_stage(&R), 0xFF, R.map.slot_size);
    img_make(img2, &R.map, 2500, 4);
    n = img_sign(img2, 2500, img_seed_a);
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

/* ---- key updates --------------------------------------------------------- */

static uint32_t keys_update(uint8_t *im, const uint8_t *k1, const uint8_t *k2, uint32_t seq,
                            const uint8_t *seed)
{
    uint8_t list[2][TP_SIG_PUB_LEN];
    memcpy(list[0], k1, TP_SIG_PUB_LEN);
    if (k2 != NULL)
        memcpy(list[1], k2, TP_SIG_PUB_LEN);
    return img_keys(im, &R.map, (const uint8_t(*)[TP_SIG_PUB_LEN])list, k2 != NULL ? 2u : 1u, seq, seed);
}

/* stage im, then reset (decide and install); the run slot's image then */
static tp_boot_action update(const uint8_t *im, uint32_t n, int *staged)
{
    *staged = stage(im, n, 0);
    return rig_boot(&R);
}

static void test_a_key_update_replaces_the_list(void)
{
    uint32_t n, old_n;
    int st;
    keyed(1, pub_a, NULL, NULL);
    /* A's image runs */
    img_make(img2, &R.map, 2000, 3);
    old_n = img_sign(img2, 2000, img_seed_a);
    rig_install(&R, img2, old_n, 0);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    /* A signs the list {B, C}, seq 1: it goes into a key page, A is revoked */
    n = keys_update(img, pub_b, pub_c, 1, img_seed_a);
    CHECK_EQ(n, TP_KEYUPD_SIZE + TP_TRAILER_SIZE + TP_SIG_SIZE);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_RUN);
    CHECK_EQ(update(img, n, &st), TP_BOOT_WAIT); /* A's image no longer runs */
    CHECK_EQ(st, TP_IMAGE_OK);
    CHECK_EQ(tp_keyblock_seq(R.keys.current), 1);
    CHECK_EQ(tp_keyblock_count(R.keys.current), 2);
    CHECK(R.keys.current == R.keys.page_mem[0] + TP_KEYPAGE_OFF_BLOCK);
    CHECK_EQ(get32(rig_seal(&R) + 4), TP_SEAL_INSTALLED);
    CHECK(memcmp(rig_run(&R), img2, old_n) == 0); /* the run slot untouched */
    /* a revoked key's images are refused; B's run */
    img_make(img2, &R.map, 2000, 4);
    CHECK_EQ(stage(img2, img_sign(img2, 2000, img_seed_a), 0), TP_IMAGE_BAD_SIGNATURE);
    CHECK_EQ(stage(img2, img_sign(img2, 2000, img_seed_b), 0), TP_IMAGE_OK);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    /* a reset reads the pages again: still {B, C} */
    rig_power_up(&R);
    CHECK_EQ(tp_keyblock_seq(R.keys.current), 1);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    /* the same update again (signed by the revoked A), one of the same seq
     * signed by B, and a newer one signed by A: refused */
    CHECK_EQ(stage(img, n, 0), TP_IMAGE_BAD_SIGNATURE);
    n = keys_update(img, pub_b, pub_c, 1, img_seed_b);
    CHECK_EQ(stage(img, n, 0), TP_IMAGE_OLD_VERSION);
    n = keys_update(img, pub_a, NULL, 2, img_seed_a);
    CHECK_EQ(stage(img, n, 0), TP_IMAGE_BAD_SIGNATURE);
    /* C signs {A}, seq 2: into the other page; then B's image is refused
     * and the loader waits for one of A's */
    n = keys_update(img, pub_a, NULL, 2, img_seed_c);
    CHECK_EQ(update(img, n, &st), TP_BOOT_WAIT);
    CHECK_EQ(st, TP_IMAGE_OK);
    CHECK(R.keys.current == R.keys.page_mem[1] + TP_KEYPAGE_OFF_BLOCK);
    CHECK_EQ(tp_keyblock_seq(R.keys.current), 2);
    /* {A, B}, seq 3, goes into the older page, 0, and B's image runs again;
     * a list older than the one in force (seq 1, signed by A, trusted
     * again) is refused */
    n = keys_update(img, pub_a, pub_b, 3, img_seed_a);
    CHECK_EQ(update(img, n, &st), TP_BOOT_RUN);
    CHECK(R.keys.current == R.keys.page_mem[0] + TP_KEYPAGE_OFF_BLOCK);
    n = keys_update(img, pub_c, NULL, 1, img_seed_a);
    CHECK_EQ(stage(img, n, 0), TP_IMAGE_OLD_VERSION);
    CHECK_EQ(tp_keyblock_seq(R.keys.current), 3);
    CHECK_EQ(R.f.bad_addr + R.f.set_bits, 0);
}

/* what tp_stage_finish says of a key update changed one way */
enum {
    KU_OK, KU_COUNT0, KU_COUNT5, KU_SEQ, KU_RESERVED, KU_PAST_COUNT, KU_SMALL_KEY, KU_MAGIC,
    KU_LOAD_ADDR, KU_UNSIGNED, KU_LENGTH, KU_HOWS
};

static int changed_update(int how)
{
    uint8_t *blk = img + TP_KEYUPD_OFF_KEYS, *t = img + TP_KEYUPD_SIZE;
    uint32_t n;
    keyed(1, pub_a, NULL, NULL);
    n = keys_update(img, pub_b, NULL, 1, img_seed_a);
    switch (how) {
    case KU_COUNT0: put32(blk + TP_KEYBLOCK_OFF_COUNT, 0); break;
    case KU_COUNT5: put32(blk + TP_KEYBLOCK_OFF_COUNT, TP_KEYBLOCK_KEYS_MAX + 1u); break;
    case KU_SEQ: put32(blk + TP_KEYBLOCK_OFF_SEQ, 2); break;
    case KU_RESERVED: put32(blk + TP_KEYBLOCK_OFF_RESERVED, 1); break;
    case KU_PAST_COUNT: blk[TP_KEYBLOCK_OFF_KEYS + TP_SIG_PUB_LEN + 3] = 1; break;
    case KU_SMALL_KEY:
        memset(blk + TP_KEYBLOCK_OFF_KEYS, 0, TP_SIG_PUB_LEN); /* 32 zero bytes: order 4 */
        break;
    case KU_MAGIC: img[TP_KEYUPD_OFF_MAGIC] ^= 1; break;
    case KU_LOAD_ADDR: put32(t + TP_TRAILER_OFF_LOAD_ADDR, R.map.run_base); break;
    case KU_UNSIGNED:
        put32(t + TP_TRAILER_OFF_FLAGS, TP_SIG_FLAG_KEYS);
        n = TP_KEYUPD_SIZE + TP_TRAILER_SIZE;
        break;
    case KU_LENGTH: img[TP_KEYUPD_OFF_RESERVED] = 1; break;
    }
    if (how == KU_LOAD_ADDR || how == KU_UNSIGNED)
        put32(t + TP_TRAILER_OFF_TRAILER_CRC, tp_crc32(0, t, TP_TRAILER_OFF_TRAILER_CRC));
    if (how != KU_OK && how != KU_LOAD_ADDR && how != KU_UNSIGNED) {
        /* the body changed: its CRC and signature made again, as a signer would */
        put32(t + TP_TRAILER_OFF_IMAGE_CRC, tp_crc32(0, img, TP_KEYUPD_SIZE));
        put32(t + TP_TRAILER_OFF_TRAILER_CRC, tp_crc32(0, t, TP_TRAILER_OFF_TRAILER_CRC));
        n = img_sign(img, TP_KEYUPD_SIZE, img_seed_a);
    }
    return stage(img, n, 0);
}

static void test_a_malformed_key_update_is_refused(void)
{
    static const int want[KU_HOWS] = {
        TP_IMAGE_OK,       TP_IMAGE_BAD_KEYS, TP_IMAGE_BAD_KEYS,     TP_IMAGE_BAD_KEYS,
        TP_IMAGE_BAD_KEYS, TP_IMAGE_BAD_KEYS, TP_IMAGE_BAD_KEYS,     TP_IMAGE_BAD_KEYS,
        TP_IMAGE_WRONG_ADDRESS, TP_IMAGE_UNSIGNED, TP_IMAGE_BAD_KEYS,
    };
    int how;
    uint32_t n;
    for (how = 0; how < KU_HOWS; how++) {
        const int got = changed_update(how);
        if (got != want[how])
            fprintf(stderr, "key update change %d: %s, not %s\n", how,
                    tp_image_verdict_name((tp_image_verdict)got), tp_image_verdict_name((tp_image_verdict)want[how]));
        CHECK_EQ(got, want[how]);
        if (how != KU_OK)
            CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
    }
    /* a loader without keys takes none (nothing it trusts signed it);
     * one without key pages (QEMU's) none either */
    rig_init(&R, 1);
    n = keys_update(img, pub_b, NULL, 1, img_seed_a);
    CHECK_EQ(stage(img, n, 0), TP_IMAGE_BAD_KEYS);
    keyed(0, pub_a, NULL, NULL);
    n = keys_update(img, pub_b, NULL, 1, img_seed_a);
    CHECK_EQ(stage(img, n, 0), TP_IMAGE_BAD_KEYS);
    /* an application's map (no keys) stages one on its structure: the
     * loader checks it before installing it */
    keyed(1, pub_a, NULL, NULL);
    R.map.keys = 0;
    n = keys_update(img, pub_b, NULL, 1, img_seed_b);
    CHECK_EQ(stage(img, n, 0), TP_IMAGE_OK);
    R.map.keys = &R.keys;
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_WAIT); /* B is no key of the loader */
    CHECK(R.keys.current == R.own);
    /* a key update staged is never copied into the run slot, not even to
     * repair it */
    n = keys_update(img, pub_b, NULL, 1, img_seed_a);
    CHECK_EQ(stage(img, n, 0), TP_IMAGE_OK);
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), 0);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_WAIT);
    CHECK_EQ(tp_boot_install(&R.map, &R.f.ops), TP_STAGE_EVERIFY); /* no longer newer */
    CHECK_EQ(get32(rig_run(&R)), 0xFFFFFFFFu);
}

int main(void)
{
    img_pub(pub_a, img_seed_a);
    img_pub(pub_b, img_seed_b);
    img_pub(pub_c, img_seed_c);
    RUN(test_a_signed_image_verifies);
    RUN(test_every_refusal_from_one_corruption);
    RUN(test_room_counts_the_block);
    RUN(test_stage_and_install_carry_the_block);
    RUN(test_no_going_back_to_an_older_version);
    RUN(test_a_key_update_replaces_the_list);
    RUN(test_a_malformed_key_update_is_refused);
    return check_report("test_bootsig");
}
