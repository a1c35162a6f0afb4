/* test_bootkeys.c - key blocks and the key store (tripatrol/bootkeys.h):
 * a block's count and keys found by id in place; which list is in force
 * (the loader's own, or the valid key page of the higher seq); a new list
 * into the page not in force; and a power cut at every flash operation of
 * that write, in both halves, leaving the old list or the new one. */
#include <string.h>

#include "bootrig.h"
#include "check.h"

static rig R;
static uint8_t pub[3][TP_SIG_PUB_LEN];

static void test_a_key_block(void)
{
    uint8_t blk[TP_KEYBLOCK_SIZE], id[TP_SIG_KEY_ID_LEN];
    const tp_bootapi *api = tp_bootapi_own();
    memset(blk, 0xFF, sizeof blk);
    CHECK_EQ(tp_keyblock_count(blk), -1); /* erased flash */
    CHECK_EQ(tp_keyblock_count(NULL), -1);
    img_keyblock(blk, 0, 0, 0);
    CHECK_EQ(tp_keyblock_count(blk), 0); /* a loader without keys */
    CHECK_EQ(tp_keyblock_valid(blk, api), 0); /* no key update brings no key */
    img_keyblock(blk, (const uint8_t(*)[TP_SIG_PUB_LEN])pub, 3, 7);
    CHECK_EQ(tp_keyblock_count(blk), 3);
    CHECK_EQ(tp_keyblock_seq(blk), 7);
    CHECK_EQ(tp_keyblock_valid(blk, api), 1);
    /* each key by its id, read in place; an unknown id gives none */
    img_key_id(id, pub[2]);
    CHECK(tp_keyblock_find(blk, id, api) == blk + TP_KEYBLOCK_OFF_KEYS + 2 * TP_SIG_PUB_LEN);
    img_key_id(id, pub[0]);
    CHECK(tp_keyblock_find(blk, id, api) == blk + TP_KEYBLOCK_OFF_KEYS);
    id[TP_SIG_KEY_ID_LEN - 1] ^= 1;
    CHECK(tp_keyblock_find(blk, id, api) == NULL);
    CHECK(tp_keyblock_find(blk, id, NULL) == NULL);
    /* a count past the keys there, another magic */
    put32(blk + TP_KEYBLOCK_OFF_COUNT, TP_KEYBLOCK_KEYS_MAX + 1u);
    CHECK_EQ(tp_keyblock_count(blk), -1);
    put32(blk + TP_KEYBLOCK_OFF_COUNT, 2);
    CHECK_EQ(tp_keyblock_valid(blk, api), 0); /* the third key's bytes past count */
    img_key_id(id, pub[2]);
    CHECK(tp_keyblock_find(blk, id, api) == NULL); /* and not looked at */
    put32(blk + TP_KEYBLOCK_OFF_MAGIC, TP_KEYBLOCK_MAGIC ^ 0x100u);
    CHECK_EQ(tp_keyblock_count(blk), -1);
}

static void list_of(uint8_t *blk, int k, uint32_t seq)
{
    img_keyblock(blk, (const uint8_t(*)[TP_SIG_PUB_LEN])pub[k], 1, seq);
}

static void test_the_list_in_force(void)
{
    uint8_t blk[TP_KEYBLOCK_SIZE];
    rig_init(&R, 1);
    rig_keys(&R, (const uint8_t(*)[TP_SIG_PUB_LEN])pub, 1);
    CHECK(R.keys.current == R.own); /* both pages erased */
    list_of(blk, 1, 1);
    CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), 0);
    CHECK(R.keys.current == R.keys.page_mem[0]);
    list_of(blk, 2, 2);
    CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), 0);
    CHECK(R.keys.current == R.keys.page_mem[1]);
    list_of(blk, 0, 5);
    CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), 0);
    CHECK(R.keys.current == R.keys.page_mem[0]); /* the older page again */
    CHECK_EQ(tp_keyblock_seq(R.keys.current), 5);
    /* not newer than the list in force: nothing written */
    list_of(blk, 1, 5);
    CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), -2);
    list_of(blk, 1, 4);
    CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), -2);
    CHECK_EQ(tp_keyblock_seq(R.keys.current), 5);
    /* a page whose CRC or commit word is wrong is not taken */
    CHECK(R.keys.page_mem[0] == R.mem);
    R.mem[TP_KEYPAGE_OFF_BLOCK + TP_KEYBLOCK_OFF_KEYS] ^= 1;
    tp_keystore_load(&R.keys);
    CHECK(R.keys.current == R.keys.page_mem[1]);
    CHECK_EQ(tp_keyblock_seq(R.keys.current), 2);
    R.mem[(R.keys.page_addr[1] - R.base) + TP_KEYPAGE_OFF_COMMIT] = 0;
    tp_keystore_load(&R.keys);
    CHECK(R.keys.current == R.own); /* neither page: the loader's own list */
    /* no key pages (QEMU's loader): no new list */
    rig_init(&R, 0);
    list_of(blk, 1, 1);
    CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), -2);
    CHECK(R.keys.current == R.own);
    CHECK_EQ(R.f.erases + R.f.programs, 0);
}

/* A new list written with the power cut at its k-th operation, for every
 * k: the old list stays in force (even a cut commit word is no commit: it
 * matches only when whole), and a write without a cut then puts the new
 * one in force.  Never anything else. */
static void test_a_cut_leaves_the_old_list_or_the_new(void)
{
    static uint8_t before[RIG_MEM];
    uint8_t blk[TP_KEYBLOCK_SIZE], old_list[TP_KEYBLOCK_SIZE];
    uint32_t ops, k, cuts = 0;
    int mode, start;
    for (start = 0; start < 3; start++) {
        /* the list in force: the own one, page 0's, or page 1's */
        rig_init(&R, 1);
        rig_keys(&R, (const uint8_t(*)[TP_SIG_PUB_LEN])pub, 1);
        if (start >= 1) {
            list_of(blk, 1, 1);
            CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), 0);
        }
        if (start >= 2) {
            list_of(blk, 2, 2);
            CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), 0);
        }
        memcpy(before, R.mem, R.size);
        memcpy(old_list, R.keys.current, TP_KEYBLOCK_SIZE);
        list_of(blk, 0, 9);
        rig_power_up(&R);
        CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), 0);
        ops = R.f.ops_done;
        CHECK_EQ(ops, 1 + TP_KEYBLOCK_SIZE / 4 + 2); /* erase, the block, its CRC, commit */
        for (mode = 0; mode < 2; mode++)
            for (k = 1; k <= ops; k++) {
                memcpy(R.mem, before, R.size);
                rig_power_up(&R);
                tp_simflash_cut(&R.f, k, mode);
                CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), -1);
                rig_power_up(&R); /* the reset */
                CHECK(memcmp(R.keys.current, old_list, TP_KEYBLOCK_SIZE) == 0);
                CHECK_EQ(tp_keystore_put(&R.keys, &R.f.ops, blk), 0);
                rig_power_up(&R);
                CHECK(memcmp(R.keys.current, blk, TP_KEYBLOCK_SIZE) == 0);
                CHECK_EQ(R.f.set_bits + R.f.bad_addr, 0);
                cuts++;
            }
    }
    printf("   a new list (%u flash operations) cut at each operation, both halves, from 3\n"
           "   lists in force: %u cuts, the old list in force after each, the new after a retry\n",
           (unsigned)(1 + TP_KEYBLOCK_SIZE / 4 + 2), (unsigned)cuts);
}

int main(void)
{
    img_pub(pub[0], img_seed_a);
    img_pub(pub[1], img_seed_b);
    img_pub(pub[2], img_seed_c);
    RUN(test_a_key_block);
    RUN(test_the_list_in_force);
    RUN(test_a_cut_leaves_the_old_list_or_the_new);
    return check_report("test_bootkeys");
}
