/*
 * tripatrol/bootapi.h - the loader's exported table (protocol/boot.json
 * "bootapi"): its SHA-256, SHA-512 and Ed25519 verifier, and the key list
 * it trusts now, at a fixed address in the loader's region, so that an
 * application carries no second verifier (as TI's ROM APIs export theirs).
 *
 *   const tp_bootapi *api = tp_bootapi_at(TP_MAP_TPBOOT_LM3S8962_BOOTAPI);
 *   if (api != NULL)                   magic, version and size as built for
 *       ok = api->ed25519_verify(sig, msg, len, pub);
 *
 * The portable parts (the image check, the re-flash engine) take their
 * hashes and their verifier through a tp_bootapi too: the loader gives its
 * own table, an application the loader's, a host program tp_bootapi_own()
 * (this build's functions).  The context types are firmware/crypto's:
 * their layout is part of the table's version.
 */
#ifndef TRIPATROL_BOOTAPI_H
#define TRIPATROL_BOOTAPI_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/bootproto.h"
#include "tripatrol/ed25519.h"
#include "tripatrol/sha256.h"
#include "tripatrol/sha512.h"

typedef struct tp_bootapi {
    uint32_t magic;   /* TP_BOOTAPI_MAGIC */
    uint32_t version; /* TP_BOOTAPI_VERSION */
    uint32_t size;    /* sizeof(tp_bootapi) (TP_BOOTAPI_SIZE on the robot) */
    void (*sha256_init)(tp_sha256_ctx *c);
    int (*sha256_update)(tp_sha256_ctx *c, const uint8_t *data, size_t n);
    int (*sha256_final)(tp_sha256_ctx *c, uint8_t out[TP_SHA256_LEN]);
    void (*sha512_init)(tp_sha512_ctx *c);
    int (*sha512_update)(tp_sha512_ctx *c, const uint8_t *data, size_t n);
    int (*sha512_final)(tp_sha512_ctx *c, uint8_t out[TP_SHA512_LEN]);
    int (*ed25519_verify)(const uint8_t sig[TP_ED25519_SIG_LEN], const uint8_t *msg, size_t len,
                          const uint8_t pub[TP_ED25519_PUB_LEN]);
    void (*ed25519_verify_init)(tp_ed25519_ctx *v, const uint8_t sig[TP_ED25519_SIG_LEN],
                                const uint8_t pub[TP_ED25519_PUB_LEN]);
    void (*ed25519_verify_update)(tp_ed25519_ctx *v, const uint8_t *msg, size_t n);
    int (*ed25519_verify_final)(tp_ed25519_ctx *v);
    int (*ed25519_pubkey_ok)(const uint8_t pub[TP_ED25519_PUB_LEN]);
    /* the key block (boot.json "key_block") in force, read in place; NULL: none */
    const uint8_t *(*keys)(void);
} tp_bootapi;

/* The table of this build's own functions, with `keys` (NULL: a function
 * that gives NULL).  The loader exports one of these; a host program uses
 * one.  An expression for an initialiser. */
#define TP_BOOTAPI_OWN_INIT(keys_fn)                                                              \
    {                                                                                             \
        TP_BOOTAPI_MAGIC, TP_BOOTAPI_VERSION, (uint32_t)sizeof(tp_bootapi), tp_sha256_init,       \
            tp_sha256_update, tp_sha256_final, tp_sha512_init, tp_sha512_update, tp_sha512_final, \
            tp_ed25519_verify, tp_ed25519_verify_init, tp_ed25519_verify_update,                  \
            tp_ed25519_verify_final, tp_ed25519_pubkey_ok, keys_fn                                \
    }

/* This build's own table, keys giving NULL (the host's: its maps carry
 * their keys themselves). */
const tp_bootapi *tp_bootapi_own(void);

/* The table at addr (a loader's, from its map's TP_MAP_*_BOOTAPI) when its
 * magic, version and size are this build's, else NULL: nothing of an
 * unknown table is called. */
const tp_bootapi *tp_bootapi_at(uintptr_t addr);

#endif /* TRIPATROL_BOOTAPI_H */
