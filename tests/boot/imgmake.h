/* imgmake.h - sealed and signed images built in a C test, as the host's
 * sealer and signer write them (tests/boot and tests/reflash share it).
 * Everything is static inline: each test takes what it uses. */
#ifndef TRIPATROL_IMGMAKE_H
#define TRIPATROL_IMGMAKE_H

#include <string.h>

#include "ed25519_sign.h"
#include "tripatrol/bootimage.h"
#include "tripatrol/bootproto.h"
#include "tripatrol/sha256.h"

static inline void put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static inline uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static inline void put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* (Re)write the trailer after the image_len bytes of img, as the sealer does. */
static inline void img_seal(uint8_t *img, uint32_t image_len, uint32_t load, uint32_t target,
                            uint32_t version)
{
    uint8_t *t = img + image_len;
    int i;
    put32(t + TP_TRAILER_OFF_MAGIC, TP_TRAILER_MAGIC);
    t[4] = TP_TRAILER_FORMAT; t[5] = 0;
    t[6] = TP_TRAILER_SIZE; t[7] = 0;
    put32(t + TP_TRAILER_OFF_IMAGE_LEN, image_len);
    put32(t + TP_TRAILER_OFF_LOAD_ADDR, load);
    put32(t + TP_TRAILER_OFF_TARGET, target);
    put32(t + TP_TRAILER_OFF_VERSION, version);
    put32(t + TP_TRAILER_OFF_FLAGS, 0);
    put32(t + TP_TRAILER_OFF_IMAGE_CRC, tp_crc32(0, img, image_len));
    for (i = 0; i < (int)TP_TRAILER_LEN_SHA256; i++) /* the host's identity: not checked here */
        t[TP_TRAILER_OFF_SHA256 + i] = (uint8_t)(i * 7 + version);
    put32(t + TP_TRAILER_OFF_RESERVED, 0);
    put32(t + TP_TRAILER_OFF_TRAILER_CRC, tp_crc32(0, t, TP_TRAILER_OFF_TRAILER_CRC));
}

/* A sealed image for map m, image_len bytes (a multiple of 4, at least 64)
 * of pseudo-random code after a vector table with the stack at the top of
 * RAM and the entry inside; returns image_len + the trailer. */
static inline uint32_t img_make(uint8_t *img, const tp_bootmap *m, uint32_t image_len, uint32_t seed)
{
    uint32_t i, x = seed * 2654435761u + 1u;
    for (i = 0; i < image_len; i++) {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        img[i] = (uint8_t)x;
    }
    put32(img, m->ram_base + m->ram_size);
    put32(img + 4, m->run_base + 0x41u);
    for (i = 2; i < 7; i++)
        put32(img + 4 * i, m->run_base + 0x43u);
    put32(img + TP_TRAILER_LENGTH_VECTOR_OFFSET, image_len);
    img_seal(img, image_len, m->run_base, m->code, seed);
    return image_len + TP_TRAILER_SIZE;
}

/* The public key of a test key's 32-byte seed, and its key id. */
static inline void img_pub(uint8_t pub[TP_SIG_PUB_LEN], const uint8_t seed[32])
{
    tpt_ed25519_public(pub, seed);
}

static inline void img_key_id(uint8_t id[TP_SIG_KEY_ID_LEN], const uint8_t pub[TP_SIG_PUB_LEN])
{
    uint8_t d[TP_SHA256_LEN];
    tp_sha256(pub, TP_SIG_PUB_LEN, d);
    memcpy(id, d, TP_SIG_KEY_ID_LEN);
}

/* Sign the sealed image of image_len bytes in img with the key of seed
 * (as `tripatrol image sign` does; tests/test_image_sign.py checks the
 * Python signer against the loader): flags bit 0 set, the trailer's CRC
 * again, the 76-byte block after it (Ed25519 of the image and trailer).
 * Returns the bytes of it all. */
static inline uint32_t img_sign(uint8_t *img, uint32_t image_len, const uint8_t seed[32])
{
    uint8_t *t = img + image_len, *b = t + TP_TRAILER_SIZE, pub[TP_SIG_PUB_LEN];
    put32(t + TP_TRAILER_OFF_FLAGS, get32(t + TP_TRAILER_OFF_FLAGS) | TP_SIG_FLAG_SIGNED);
    put32(t + TP_TRAILER_OFF_TRAILER_CRC, tp_crc32(0, t, TP_TRAILER_OFF_TRAILER_CRC));
    put32(b + TP_SIG_OFF_MAGIC, TP_SIG_MAGIC);
    img_pub(pub, seed);
    img_key_id(b + TP_SIG_OFF_KEY_ID, pub);
    tpt_ed25519_sign(b + TP_SIG_OFF_SIGNATURE, img, image_len + TP_TRAILER_SIZE, seed);
    return image_len + TP_TRAILER_SIZE + TP_SIG_SIZE;
}

/* A key block of n public keys (boot.json "key_block") and seq. */
static inline void img_keyblock(uint8_t blk[TP_KEYBLOCK_SIZE], const uint8_t (*pubs)[TP_SIG_PUB_LEN], uint32_t n,
                                uint32_t seq)
{
    memset(blk, 0, TP_KEYBLOCK_SIZE);
    put32(blk + TP_KEYBLOCK_OFF_MAGIC, TP_KEYBLOCK_MAGIC);
    put32(blk + TP_KEYBLOCK_OFF_COUNT, n);
    put32(blk + TP_KEYBLOCK_OFF_SEQ, seq);
    if (n > 0)
        memcpy(blk + TP_KEYBLOCK_OFF_KEYS, pubs, (size_t)n * TP_SIG_PUB_LEN);
}

/* A key update for map m (boot.json "key_update": its list of n keys,
 * seq, sealed with load address 0 and flags keys), signed with seed:
 * returns its bytes, as `tripatrol image keylist` writes them. */
static inline uint32_t img_keys(uint8_t *img, const tp_bootmap *m, const uint8_t (*pubs)[TP_SIG_PUB_LEN],
                                uint32_t n, uint32_t seq, const uint8_t seed[32])
{
    uint8_t *t = img + TP_KEYUPD_SIZE;
    memset(img, 0, TP_KEYUPD_SIZE);
    put32(img + TP_KEYUPD_OFF_MAGIC, TP_KEYUPD_MAGIC);
    put32(img + TP_KEYUPD_OFF_LENGTH, TP_KEYUPD_SIZE);
    img_keyblock(img + TP_KEYUPD_OFF_KEYS, pubs, n, seq);
    img_seal(img, TP_KEYUPD_SIZE, 0, m->code, seq);
    put32(t + TP_TRAILER_OFF_FLAGS, TP_SIG_FLAG_KEYS);
    put32(t + TP_TRAILER_OFF_TRAILER_CRC, tp_crc32(0, t, TP_TRAILER_OFF_TRAILER_CRC));
    return img_sign(img, TP_KEYUPD_SIZE, seed);
}

/* Test keys: seeds anyone may read (no robot ever holds one). */
static const uint8_t img_seed_a[32] = {
    0x3c, 0x91, 0x0e, 0x5a, 0x77, 0x12, 0xd4, 0x6b, 0x08, 0xfe, 0x21, 0x9d, 0x40, 0xa3, 0x5f, 0xc6,
    0x1b, 0x88, 0x72, 0xe9, 0x34, 0x0d, 0xb5, 0x66, 0xca, 0x17, 0x9e, 0x03, 0x58, 0xf1, 0x2d, 0xa0};
static const uint8_t img_seed_b[32] = {
    0x5e, 0x0b, 0x1d, 0x9a, 0x33, 0xc4, 0x70, 0x2f, 0x86, 0x11, 0xe8, 0x4d, 0xb0, 0x6a, 0x95, 0x07,
    0xdc, 0x28, 0x41, 0xfa, 0x63, 0x9e, 0x1c, 0x55, 0xa7, 0x3b, 0x80, 0xe2, 0x19, 0xc7, 0x6e, 0xf4};
static const uint8_t img_seed_c[32] = {
    0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0a, 0x0b, 0x0c, 0x0d, 0x0e, 0x0f, 0x10,
    0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x1b, 0x1c, 0x1d, 0x1e, 0x1f, 0x20};

#endif /* TRIPATROL_IMGMAKE_H */
