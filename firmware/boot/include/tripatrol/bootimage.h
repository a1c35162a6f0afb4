/*
 * tripatrol/bootimage.h - flash maps and the check of a sealed image.
 *
 * An image is sealed (protocol/boot.json "trailer"): the linked image,
 * with its length in the vector table's word 7, then a 72-byte trailer
 * (length, load address, target, version, CRC-32, SHA-256, the trailer's
 * own CRC-32).  tp_image_check reads an image in flash through the flash
 * operations and says whether it may run.  Nothing here writes.
 *
 * A map may carry the keys a loader trusts (boot.json "key_block", a
 * tp_keystore): then only a signed image passes (trailer flags bit 0, then
 * a 76-byte block whose key id names one of the keys and whose Ed25519
 * signature of the image and its trailer verifies under it).  A key update
 * (flags bit 1: a new key list for the loader, boot.json "key_update") is
 * checked the same way and for its list.  Without keys a signed image's
 * block is not checked.
 */
#ifndef TRIPATROL_BOOTIMAGE_H
#define TRIPATROL_BOOTIMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/bootapi.h"
#include "tripatrol/bootflash.h"
#include "tripatrol/bootkeys.h"
#include "tripatrol/bootproto.h"

/* A tpboot flash map (protocol/boot.json "maps"): the image runs from the
 * run slot and is received into the staging slot, whose last page holds
 * the seal marks, so an image with its trailer takes at most
 * slot_size - page bytes. */
typedef struct tp_bootmap {
    uint32_t code;       /* the trailer's "target" */
    uint32_t page;       /* erase page, bytes */
    uint32_t run_base;   /* where images are linked to run */
    uint32_t stage_base; /* where they are received */
    uint32_t slot_size;  /* bytes of each slot */
    uint32_t ram_base;   /* the RAM an image's initial stack pointer must lie in */
    uint32_t ram_size;
    /* the hashes and the verifier (the loader's own table; an application
     * the loader's; a host tp_bootapi_own()): needed with keys */
    const tp_bootapi *api;
    /* the keys trusted, keys->current (tripatrol/bootkeys.h):
     *   NULL                 signatures are not checked here (an
     *                        application staging an image whose bytes the
     *                        re-flash's page chain checked: the loader
     *                        checks it again before it installs it);
     *   a list of 0 keys     a loader without keys: unsigned images pass,
     *                        key updates are refused (no key trusts them);
     *   1..keys_max keys     only images signed by one of them pass;
     *   anything else        (no block, a broken one, no api): every image
     *                        is refused. */
    tp_keystore *keys;
} tp_bootmap;

/* tp_bootmap_of, tp_bootmap_named: a code or a name no map has */
enum { TP_BOOTMAP_OK = 0, TP_BOOTMAP_EUNKNOWN = -1 };

/* The map of protocol/boot.json whose trailer "target" is code, from its
 * row of bootproto.h's TP_TPBOOT_MAPS, without keys or api (the platform
 * sets them): TP_BOOTMAP_OK, or TP_BOOTMAP_EUNKNOWN leaving *m as it was.
 * Inline, so that a board naming its own map's code costs no table. */
#define TP_BOOTMAP_IF_CODE(name, P)     \
    if (code == P##_CODE) {             \
        m->code = P##_CODE;             \
        m->page = P##_PAGE;             \
        m->run_base = P##_RUN_BASE;     \
        m->stage_base = P##_STAGE_BASE; \
        m->slot_size = P##_RUN_SIZE;    \
        m->ram_base = P##_RAM_BASE;     \
        m->ram_size = P##_RAM_SIZE;     \
        m->api = 0;                     \
        m->keys = 0;                    \
        return TP_BOOTMAP_OK;           \
    }
static inline int tp_bootmap_of(uint32_t code, tp_bootmap *m)
{
    TP_TPBOOT_MAPS(TP_BOOTMAP_IF_CODE)
    return TP_BOOTMAP_EUNKNOWN;
}

/* The same by boot.json's name ("tpboot-qemu"); *low, when not NULL, gets
 * the map's first byte (TP_MAP_*_LOW: its loader's pages included). */
int tp_bootmap_named(const char *name, tp_bootmap *m, uint32_t *low);

/* Largest sealed image (image + trailer, + the signature block when
 * signed) a slot takes. */
uint32_t tp_bootmap_image_max(const tp_bootmap *m);

/* CRC-32/ISO-HDLC (zlib's crc32): crc = tp_crc32(0, data, n) for a whole
 * buffer; feed the result back in to continue over more bytes. */
uint32_t tp_crc32(uint32_t crc, const uint8_t *data, size_t n);

typedef enum tp_image_verdict {
    TP_IMAGE_OK = 0,
    TP_IMAGE_NO_LENGTH,     /* word 7 is erased, zero, unaligned or too large (a signed
                               image's block included) */
    TP_IMAGE_NO_TRAILER,    /* no trailer magic at base + length */
    TP_IMAGE_BAD_TRAILER,   /* the trailer's CRC, format, size or length disagree */
    TP_IMAGE_WRONG_TARGET,  /* sealed for another flash map */
    TP_IMAGE_WRONG_ADDRESS, /* linked for another address than the run slot */
    TP_IMAGE_BAD_VECTORS,   /* initial SP outside RAM, or reset vector outside the image */
    TP_IMAGE_BAD_CRC,       /* the image's bytes do not match the trailer's CRC-32 */
    TP_IMAGE_UNSIGNED,      /* the map has keys, the trailer does not say signed */
    TP_IMAGE_BAD_SIGNATURE, /* the block's magic, no key of that id, or the signature does not
                               verify under it */
    TP_IMAGE_OLD_VERSION,   /* tp_stage_finish with keys: older than the run slot's image, or
                               a key update not newer than the list in force */
    TP_IMAGE_BAD_KEYS,      /* a key update this map cannot take: its list malformed, no key
                               trusted to sign it, or (tp_stage_finish) no key pages */
    TP_IMAGE_VERDICT_COUNT
} tp_image_verdict;

typedef struct tp_image_info {
    uint32_t image_len; /* bytes before the trailer */
    uint32_t version;
    uint32_t image_crc;
    uint32_t entry; /* the reset vector */
    uint32_t stack; /* the initial stack pointer */
    uint32_t flags; /* the trailer's (TP_SIG_FLAG_SIGNED, TP_SIG_FLAG_KEYS) */
    uint32_t total; /* bytes it takes in a slot: image, trailer, the block if signed */
} tp_image_info;

/* Check the sealed image whose first byte is at flash address `at` (a
 * slot's base), as linked for map->run_base and map->code, and with
 * map->keys its signature.  A key update (flags TP_SIG_FLAG_KEYS) has no
 * vector table: its load address is 0 and its body a valid key list of
 * the trailer's version (its seq).  Fills info (when not NULL) on
 * TP_IMAGE_OK.  Never TP_IMAGE_OLD_VERSION (that is tp_stage_finish's). */
tp_image_verdict tp_image_check(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t at,
                                tp_image_info *info);

/* A short name for a verdict ("ok", "bad crc", ...). */
const char *tp_image_verdict_name(tp_image_verdict v);

#endif /* TRIPATROL_BOOTIMAGE_H */
