/* bootimage.c - the flash maps and the check of a sealed (and, with
 * keys, signed) image (tripatrol/bootimage.h).  Reads only, through
 * flash->read, in small chunks. */
#include "tripatrol/bootimage.h"
#include "tripatrol/bootle.h"

#include <string.h>

#define CHUNK 64u

/* TP_BOOT_VERIFY=0: a build that never verifies an image's signature
 * itself (an application: it stages what the re-flash's page chain
 * checked, and the loader verifies before it installs).  A map with keys
 * then refuses every image, as a broken key list does. */
#ifndef TP_BOOT_VERIFY
#define TP_BOOT_VERIFY 1
#endif

/* the helpers with buffers of their own stay out of the check's frame,
 * which already holds the verifier's context */
#if defined(__GNUC__)
#define BI_NOINLINE __attribute__((noinline))
#else
#define BI_NOINLINE
#endif

int tp_bootmap_named(const char *name, tp_bootmap *m, uint32_t *low)
{
#define BI_IF_NAMED(n, P)                  \
    if (strcmp(name, n) == 0) {            \
        if (low != NULL)                   \
            *low = P##_LOW;                \
        return tp_bootmap_of(P##_CODE, m); \
    }
    if (name == NULL || m == NULL)
        return TP_BOOTMAP_EUNKNOWN;
    TP_TPBOOT_MAPS(BI_IF_NAMED)
    return TP_BOOTMAP_EUNKNOWN;
#undef BI_IF_NAMED
}

uint32_t tp_bootmap_image_max(const tp_bootmap *m)
{
    /* the staging slot's last page holds the seal marks */
    return m->slot_size > m->page ? m->slot_size - m->page : 0;
}

/* What the map's keys ask (tripatrol/bootimage.h): */
enum { KEYS_UNCHECKED = 0, KEYS_NONE, KEYS_SOME, KEYS_BROKEN };

static int key_state(const tp_bootmap *map)
{
    int n;
    if (map->keys == 0)
        return KEYS_UNCHECKED;
    if (!TP_BOOT_VERIFY)
        return KEYS_BROKEN; /* refused all the same (tp_image_check), its list unread */
    n = tp_keyblock_count(map->keys->current);
    if (n < 0 || map->api == 0)
        return KEYS_BROKEN;
    return n == 0 ? KEYS_NONE : KEYS_SOME;
}

#if TP_BOOT_VERIFY
/* The signature block at `at`: its magic, and a key of its id in the
 * list; the context started with its signature and that key.  1, or 0. */
static BI_NOINLINE int sig_begin(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t at,
                                 tp_ed25519_ctx *v)
{
    uint8_t b[TP_SIG_SIZE];
    const uint8_t *key;
    flash->read(flash->ctx, at, b, TP_SIG_SIZE);
    if (tp_le32(b + TP_SIG_OFF_MAGIC) != TP_SIG_MAGIC)
        return 0;
    key = tp_keyblock_find(map->keys->current, b + TP_SIG_OFF_KEY_ID, map->api);
    if (key == 0)
        return 0;
    map->api->ed25519_verify_init(v, b + TP_SIG_OFF_SIGNATURE, key);
    return 1;
}

/* A key update's body (its first TP_KEYUPD_SIZE bytes at `at`): the
 * magic, word 7, a valid list whose seq is the trailer's version. */
static BI_NOINLINE int keys_body_ok(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t at,
                                    uint32_t version)
{
    uint8_t b[TP_KEYUPD_SIZE];
    unsigned i;
    flash->read(flash->ctx, at, b, TP_KEYUPD_SIZE);
    if (tp_le32(b + TP_KEYUPD_OFF_MAGIC) != TP_KEYUPD_MAGIC ||
        tp_le32(b + TP_KEYUPD_OFF_LENGTH) != TP_KEYUPD_SIZE ||
        tp_keyblock_seq(b + TP_KEYUPD_OFF_KEYS) != version ||
        !tp_keyblock_valid(b + TP_KEYUPD_OFF_KEYS, map->api))
        return 0;
    for (i = TP_KEYUPD_OFF_RESERVED; i < TP_KEYUPD_OFF_LENGTH; i++)
        if (b[i] != 0)
            return 0;
    return 1;
}
#endif

tp_image_verdict tp_image_check(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t at,
                                tp_image_info *info)
{
    /* the vector table's first 8 words, then the trailer, then chunks of the image */
    uint8_t buf[TP_TRAILER_SIZE];
#if TP_BOOT_VERIFY
    tp_ed25519_ctx sig;
#endif
    const uint32_t max = tp_bootmap_image_max(map);
    const int keyed = key_state(map);
    uint32_t len, sp, reset, entry, version, flags, image_crc, crc, off, total, sig_end;
    int keys_kind;

    flash->read(flash->ctx, at, buf, 32u);
    sp = tp_le32(buf);
    reset = tp_le32(buf + 4);
    len = tp_le32(buf + TP_TRAILER_LENGTH_VECTOR_OFFSET);
    if (len < 32u || (len & 3u) != 0 || max < TP_TRAILER_SIZE || len > max - TP_TRAILER_SIZE)
        return TP_IMAGE_NO_LENGTH;

    flash->read(flash->ctx, at + len, buf, TP_TRAILER_SIZE);
    if (tp_le32(buf + TP_TRAILER_OFF_MAGIC) != TP_TRAILER_MAGIC)
        return TP_IMAGE_NO_TRAILER;
    if (tp_crc32(0, buf, TP_TRAILER_OFF_TRAILER_CRC) != tp_le32(buf + TP_TRAILER_OFF_TRAILER_CRC) ||
        tp_le16(buf + TP_TRAILER_OFF_FORMAT) != TP_TRAILER_FORMAT ||
        tp_le16(buf + TP_TRAILER_OFF_SIZE) != TP_TRAILER_SIZE ||
        tp_le32(buf + TP_TRAILER_OFF_IMAGE_LEN) != len)
        return TP_IMAGE_BAD_TRAILER;
    if (tp_le32(buf + TP_TRAILER_OFF_TARGET) != map->code)
        return TP_IMAGE_WRONG_TARGET;
    flags = tp_le32(buf + TP_TRAILER_OFF_FLAGS);
    keys_kind = (flags & TP_SIG_FLAG_KEYS) != 0;
    /* a key update runs nowhere: no load address, no vectors */
    if (tp_le32(buf + TP_TRAILER_OFF_LOAD_ADDR) != (keys_kind ? 0u : map->run_base))
        return TP_IMAGE_WRONG_ADDRESS;
    total = len + TP_TRAILER_SIZE;
    if (flags & TP_SIG_FLAG_SIGNED) {
        /* the block must fit the room too */
        if (len > max - TP_TRAILER_SIZE - TP_SIG_SIZE || max < TP_TRAILER_SIZE + TP_SIG_SIZE)
            return TP_IMAGE_NO_LENGTH;
        total += TP_SIG_SIZE;
    }

    if (keys_kind) {
        if (len != TP_KEYUPD_SIZE)
            return TP_IMAGE_BAD_KEYS;
        sp = reset = 0;
    } else {
        /* the stack may start at the very top of RAM (it grows down) */
        if ((sp & 3u) != 0 || sp < map->ram_base || sp - map->ram_base > map->ram_size)
            return TP_IMAGE_BAD_VECTORS;
        entry = reset & ~1u;
        if ((reset & 1u) == 0 || entry < map->run_base || entry - map->run_base >= len)
            return TP_IMAGE_BAD_VECTORS;
    }

    version = tp_le32(buf + TP_TRAILER_OFF_VERSION);
    image_crc = tp_le32(buf + TP_TRAILER_OFF_IMAGE_CRC);
    sig_end = 0;
    if (keyed == KEYS_BROKEN || (!TP_BOOT_VERIFY && keyed != KEYS_UNCHECKED))
        return TP_IMAGE_BAD_SIGNATURE;
    if (keys_kind && keyed == KEYS_NONE)
        return TP_IMAGE_BAD_KEYS; /* no key it trusts can have signed a new list */
    if (keyed == KEYS_SOME || (keys_kind && keyed == KEYS_UNCHECKED)) {
        if (!(flags & TP_SIG_FLAG_SIGNED))
            return TP_IMAGE_UNSIGNED;
    }
#if TP_BOOT_VERIFY
    if (keyed == KEYS_SOME) {
        if (!sig_begin(map, flash, at + len + TP_TRAILER_SIZE, &sig))
            return TP_IMAGE_BAD_SIGNATURE;
        sig_end = len + TP_TRAILER_SIZE; /* the signature covers the trailer too */
    }
#endif
    /* one pass: the CRC over the image, the signature's hash over the image and trailer */
    crc = 0;
    for (off = 0; off < len || off < sig_end; off += CHUNK) {
        const uint32_t end = len > sig_end ? len : sig_end;
        const uint32_t n = end - off < CHUNK ? end - off : CHUNK;
        flash->read(flash->ctx, at + off, buf, n);
        if (off < len)
            crc = tp_crc32(crc, buf, len - off < n ? len - off : n);
#if TP_BOOT_VERIFY
        if (sig_end != 0)
            map->api->ed25519_verify_update(&sig, buf, n);
#endif
    }
    if (crc != image_crc)
        return TP_IMAGE_BAD_CRC;
#if TP_BOOT_VERIFY
    if (sig_end != 0 && !map->api->ed25519_verify_final(&sig))
        return TP_IMAGE_BAD_SIGNATURE;
    if (keys_kind && !keys_body_ok(map, flash, at, version))
        return TP_IMAGE_BAD_KEYS;
#else
    (void)version; /* an application's map has no keys: the loader checks a key update's list */
#endif

    if (info != 0) {
        info->image_len = len;
        info->version = version;
        info->image_crc = image_crc;
        info->entry = reset;
        info->stack = sp;
        info->flags = flags;
        info->total = total;
    }
    return TP_IMAGE_OK;
}

const char *tp_image_verdict_name(tp_image_verdict v)
{
    static const char *const names[TP_IMAGE_VERDICT_COUNT] = {
        "ok",          "no length", "no trailer", "bad trailer",   "wrong target", "wrong address",
        "bad vectors", "bad crc",   "unsigned",   "bad signature", "old version",  "bad keys",
    };
    return (unsigned)v < TP_IMAGE_VERDICT_COUNT ? names[v] : "unknown";
}
