/*
 * tripatrol/bootkeys.h - the public keys a loader trusts (protocol/boot.json
 * "key_block", "key_page", "key_update"): reading a key block, finding a
 * key by its id, and the key store, the loader's own list and the two key
 * pages where it keeps a newer one.
 *
 *   tp_keystore ks = {own_block, {page0, page1}, {page0_mem, page1_mem}, NULL};
 *   tp_keystore_load(&ks);                ks.current: the list in force
 *   pub = tp_keyblock_find(ks.current, key_id, api);
 *   tp_keystore_put(&ks, flash, block);   a newer list, into the other page
 *
 * The current list is the valid key page (its commit word, its CRC, a
 * well-formed block of 1..keys_max keys) with the higher seq, else the
 * loader's own block.  A new list is written into the page that is not in
 * force: erased, the block and its CRC programmed, the commit word last.
 * So a power cut at any flash operation leaves the old list or the new
 * one in force, never a mixture: a half-written page is not valid, and the
 * page in force is never touched.  Nothing here keeps a secret.
 */
#ifndef TRIPATROL_BOOTKEYS_H
#define TRIPATROL_BOOTKEYS_H

#include <stdint.h>

#include "tripatrol/bootapi.h"
#include "tripatrol/bootflash.h"
#include "tripatrol/bootproto.h"

/* A key block's keys, 0..TP_KEYBLOCK_KEYS_MAX, or -1 when blk is none
 * (NULL, erased flash, another magic, a count out of range). */
int tp_keyblock_count(const uint8_t *blk);
uint32_t tp_keyblock_seq(const uint8_t *blk);

/* The key whose id (the first TP_SIG_KEY_ID_LEN bytes of its SHA-256) is
 * id, read in place in blk, or NULL: none of its keys. */
const uint8_t *tp_keyblock_find(const uint8_t *blk, const uint8_t *id, const tp_bootapi *api);

/* 1 when blk is a list a loader may take from a key update: the magic,
 * 1..keys_max keys each a key worth trusting (api->ed25519_pubkey_ok; not
 * checked without api), zeros past them and in reserved; else 0. */
int tp_keyblock_valid(const uint8_t *blk, const tp_bootapi *api);

typedef struct tp_keystore {
    const uint8_t *own;         /* the loader's own key block, read in place (may be NULL) */
    uint32_t page_addr[2];      /* the key pages through the flash operations; 0: none */
    const uint8_t *page_mem[2]; /* the same pages, read in place */
    const uint8_t *current;     /* the key block in force (tp_keystore_load, _put) */
} tp_keystore;

/* Sets ks->current: the valid key page with the higher seq, else ks->own. */
void tp_keystore_load(tp_keystore *ks);

/* Writes block (TP_KEYBLOCK_SIZE bytes, valid, of a higher seq than the
 * list in force) into the key page not in force and makes it current: 0,
 * or -1 (a flash operation failed: the list in force is unchanged), -2
 * (no key pages, or block not newer). */
int tp_keystore_put(tp_keystore *ks, const tp_flash_ops *f, const uint8_t *block);

#endif /* TRIPATROL_BOOTKEYS_H */
