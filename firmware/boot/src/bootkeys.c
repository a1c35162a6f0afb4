/* bootkeys.c - key blocks and the key store (tripatrol/bootkeys.h). */
#include "tripatrol/bootkeys.h"

#include <stddef.h>
#include <string.h>

#include "tripatrol/bootimage.h"
#include "tripatrol/bootle.h"

int tp_keyblock_count(const uint8_t *blk)
{
    uint32_t n;
    if (blk == NULL || tp_le32(blk + TP_KEYBLOCK_OFF_MAGIC) != TP_KEYBLOCK_MAGIC)
        return -1;
    n = tp_le32(blk + TP_KEYBLOCK_OFF_COUNT);
    return n <= TP_KEYBLOCK_KEYS_MAX ? (int)n : -1;
}

uint32_t tp_keyblock_seq(const uint8_t *blk)
{
    return tp_le32(blk + TP_KEYBLOCK_OFF_SEQ);
}

const uint8_t *tp_keyblock_find(const uint8_t *blk, const uint8_t *id, const tp_bootapi *api)
{
    const int n = tp_keyblock_count(blk);
    int i;
    for (i = 0; i < n && api != NULL; i++) {
        const uint8_t *key = blk + TP_KEYBLOCK_OFF_KEYS + (uint32_t)i * TP_SIG_PUB_LEN;
        tp_sha256_ctx c;
        uint8_t d[TP_SHA256_LEN];
        api->sha256_init(&c);
        if (api->sha256_update(&c, key, TP_SIG_PUB_LEN) == 0 && api->sha256_final(&c, d) == 0 &&
            memcmp(d, id, TP_SIG_KEY_ID_LEN) == 0)
            return key;
    }
    return NULL;
}

int tp_keyblock_valid(const uint8_t *blk, const tp_bootapi *api)
{
    const int n = tp_keyblock_count(blk);
    uint32_t i;
    if (n < 1 || tp_le32(blk + TP_KEYBLOCK_OFF_RESERVED) != 0)
        return 0;
    for (i = (uint32_t)n * TP_SIG_PUB_LEN; i < TP_KEYBLOCK_KEYS_MAX * TP_SIG_PUB_LEN; i++)
        if (blk[TP_KEYBLOCK_OFF_KEYS + i] != 0)
            return 0;
    for (i = 0; api != NULL && i < (uint32_t)n; i++)
        if (!api->ed25519_pubkey_ok(blk + TP_KEYBLOCK_OFF_KEYS + i * TP_SIG_PUB_LEN))
            return 0;
    return 1;
}

/* a key page that holds a committed, intact list */
static int keys_page_ok(const uint8_t *pg)
{
    return pg != NULL && tp_le32(pg + TP_KEYPAGE_OFF_COMMIT) == TP_KEYPAGE_COMMIT &&
           tp_crc32(0, pg + TP_KEYPAGE_OFF_BLOCK, TP_KEYBLOCK_SIZE) ==
               tp_le32(pg + TP_KEYPAGE_OFF_CRC) &&
           tp_keyblock_count(pg + TP_KEYPAGE_OFF_BLOCK) >= 1;
}

/* the key page in force: 0, 1, or -1 (neither: the loader's own list) */
static int keys_page_in_force(const tp_keystore *ks)
{
    const int ok0 = ks->page_addr[0] != 0 && keys_page_ok(ks->page_mem[0]);
    const int ok1 = ks->page_addr[1] != 0 && keys_page_ok(ks->page_mem[1]);
    if (ok0 && ok1)
        return tp_keyblock_seq(ks->page_mem[1] + TP_KEYPAGE_OFF_BLOCK) >
                       tp_keyblock_seq(ks->page_mem[0] + TP_KEYPAGE_OFF_BLOCK)
                   ? 1
                   : 0;
    return ok0 ? 0 : ok1 ? 1 : -1;
}

void tp_keystore_load(tp_keystore *ks)
{
    const int p = keys_page_in_force(ks);
    ks->current = p >= 0 ? ks->page_mem[p] + TP_KEYPAGE_OFF_BLOCK : ks->own;
}

int tp_keystore_put(tp_keystore *ks, const tp_flash_ops *f, const uint8_t *block)
{
    const int in_force = keys_page_in_force(ks);
    const int to = in_force == 0 ? 1 : 0;
    uint8_t word[4];
    uint32_t at, i;
    if (ks->page_addr[0] == 0 || ks->page_addr[1] == 0 ||
        (tp_keyblock_count(ks->current) >= 0 &&
         tp_keyblock_seq(block) <= tp_keyblock_seq(ks->current)))
        return -2;
    at = ks->page_addr[to];
    if (f->erase(f->ctx, at) < 0)
        return -1;
    for (i = 0; i < TP_KEYBLOCK_SIZE; i += 4u)
        if (f->program(f->ctx, at + TP_KEYPAGE_OFF_BLOCK + i, tp_le32(block + i)) < 0)
            return -1;
    tp_put_le32(word, tp_crc32(0, block, TP_KEYBLOCK_SIZE));
    if (f->program(f->ctx, at + TP_KEYPAGE_OFF_CRC, tp_le32(word)) < 0 ||
        f->program(f->ctx, at + TP_KEYPAGE_OFF_COMMIT, TP_KEYPAGE_COMMIT) < 0)
        return -1;
    tp_keystore_load(ks);
    return ks->current == ks->page_mem[to] + TP_KEYPAGE_OFF_BLOCK ? 0 : -1;
}
