/* imgmake.h - sealed and signed images built in a C test, as the host's
 * sealer and signer write them (tests/boot and tests/reflash share it).
 * Everything is static inline: each test takes what it uses. */
#ifndef TRIPATROL_IMGMAKE_H
#define TRIPATROL_IMGMAKE_H

#include <string.h>

#include "tripatrol/bootimage.h"
#include "tripatrol/bootproto.h"
#include "tripatrol/hmac.h"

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

/* Sign the sealed image of image_len bytes in img (as `tripatrol image
 * sign` does, here with the C HMAC; tests/test_image_sign.py checks the
 * Python signer against the loader): flags bit 0 set, the trailer's CRC
 * again, the 40-byte block after it.  Returns the bytes of it all. */
static inline uint32_t img_sign(uint8_t *img, uint32_t image_len, const uint8_t *key, uint32_t key_len)
{
    uint8_t *t = img + image_len, *b = t + TP_TRAILER_SIZE, digest[TP_SHA256_LEN];
    put32(t + TP_TRAILER_OFF_FLAGS, get32(t + TP_TRAILER_OFF_FLAGS) | TP_SIG_FLAG_SIGNED);
    put32(t + TP_TRAILER_OFF_TRAILER_CRC, tp_crc32(0, t, TP_TRAILER_OFF_TRAILER_CRC));
    put32(b + TP_SIG_OFF_MAGIC, TP_SIG_MAGIC);
    tp_sha256(key, key_len, digest);
    memcpy(b + TP_SIG_OFF_KEY_ID, digest, 4);
    tp_hmac_sha256(key, key_len, img, image_len + TP_TRAILER_SIZE, b + TP_SIG_OFF_MAC);
    return image_len + TP_TRAILER_SIZE + TP_SIG_SIZE;
}

#endif /* TRIPATROL_IMGMAKE_H */
