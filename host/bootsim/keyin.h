/* keyin.h - the public keys a host program's loaders trust (tpboot-host,
 * swarm-host), from its standard input: 1..TP_KEYBLOCK_KEYS_MAX raw keys
 * of 32 bytes each, to the end of the input, made into a key block
 * (protocol/boot.json "key_block", seq 0) as a loader's own.
 *
 * No key file is read here: key files have one format and one reader, the
 * host's (host/tripatrol/image/keyfile.py), and whoever starts the program
 * reads the files with it and writes the raw keys.  Nothing secret comes
 * this way: a loader holds public keys only. */
#ifndef TP_BOOTSIM_KEYIN_H
#define TP_BOOTSIM_KEYIN_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "tripatrol/bootle.h"
#include "tripatrol/bootproto.h"

/* Fill block[TP_KEYBLOCK_SIZE] with the keys read: their count, or 0 when
 * standard input does not hold 1..keys_max whole keys. */
static inline size_t keyin_read(uint8_t *block)
{
    uint8_t buf[TP_KEYBLOCK_KEYS_MAX * TP_SIG_PUB_LEN + 1];
    size_t n = 0, k;
    while (n < sizeof buf && (k = fread(buf + n, 1, sizeof buf - n, stdin)) > 0)
        n += k;
    if (n == 0 || n % TP_SIG_PUB_LEN != 0 || n > TP_KEYBLOCK_KEYS_MAX * TP_SIG_PUB_LEN)
        return 0;
    memset(block, 0, TP_KEYBLOCK_SIZE);
    tp_put_le32(block + TP_KEYBLOCK_OFF_MAGIC, TP_KEYBLOCK_MAGIC);
    tp_put_le32(block + TP_KEYBLOCK_OFF_COUNT, (uint32_t)(n / TP_SIG_PUB_LEN));
    memcpy(block + TP_KEYBLOCK_OFF_KEYS, buf, n);
    return n / TP_SIG_PUB_LEN;
}

/* A key block of no key (a loader built without public keys). */
static inline void keyin_none(uint8_t *block)
{
    memset(block, 0, TP_KEYBLOCK_SIZE);
    tp_put_le32(block + TP_KEYBLOCK_OFF_MAGIC, TP_KEYBLOCK_MAGIC);
}

#endif
