/* bootimage.c - the flash maps and the check of a sealed (and, with a
 * key, signed) image (tripatrol/bootimage.h).  Reads only, through
 * flash->read, in small chunks. */
#include "tripatrol/bootimage.h"
#include "tripatrol/bootle.h"

#include "tripatrol/hmac.h"

#define CHUNK 64u

void tp_bootmap_lm3s8962(tp_bootmap *m)
{
    m->code = TP_MAP_TPBOOT_LM3S8962_CODE;
    m->page = TP_MAP_TPBOOT_LM3S8962_PAGE;
    m->run_base = TP_MAP_TPBOOT_LM3S8962_RUN_BASE;
    m->stage_base = TP_MAP_TPBOOT_LM3S8962_STAGE_BASE;
    m->slot_size = TP_MAP_TPBOOT_LM3S8962_RUN_SIZE;
    m->ram_base = TP_MAP_TPBOOT_LM3S8962_RAM_BASE;
    m->ram_size = TP_MAP_TPBOOT_LM3S8962_RAM_SIZE;
    m->key = 0;
    m->key_len = 0;
}

void tp_bootmap_qemu(tp_bootmap *m)
{
    m->code = TP_MAP_TPBOOT_QEMU_CODE;
    m->page = TP_MAP_TPBOOT_QEMU_PAGE;
    m->run_base = TP_MAP_TPBOOT_QEMU_RUN_BASE;
    m->stage_base = TP_MAP_TPBOOT_QEMU_STAGE_BASE;
    m->slot_size = TP_MAP_TPBOOT_QEMU_RUN_SIZE;
    m->ram_base = TP_MAP_TPBOOT_QEMU_RAM_BASE;
    m->ram_size = TP_MAP_TPBOOT_QEMU_RAM_SIZE;
    m->key = 0;
    m->key_len = 0;
}

int tp_bootmap_key_from_block(tp_bootmap *m, const uint8_t *blk)
{
    uint32_t len;
    if (m == NULL || blk == NULL || tp_le32(blk + TP_KEYBLOCK_OFF_MAGIC) != TP_KEYBLOCK_MAGIC)
        return -1;
    len = tp_le32(blk + TP_KEYBLOCK_OFF_KEY_LEN);
    if (len < TP_SIG_KEY_MIN || len > TP_SIG_KEY_MAX || len > TP_KEYBLOCK_SIZE - TP_KEYBLOCK_OFF_KEY)
        return -1;
    m->key = blk + TP_KEYBLOCK_OFF_KEY;
    m->key_len = len;
    return 0;
}

uint32_t tp_bootmap_image_max(const tp_bootmap *m)
{
    /* the staging slot's last page holds the seal marks */
    return m->slot_size > m->page ? m->slot_size - m->page : 0;
}

/* A usable key: 1; none: 0; a key pointer or length alone, or a length
 * out of range: -1 (every image refused). */
static int key_state(const tp_bootmap *map)
{
    if (map->key == 0 && map->key_len == 0)
        return 0;
    if (map->key == 0 || map->key_len < TP_SIG_KEY_MIN || map->key_len > TP_SIG_KEY_MAX)
        return -1;
    return 1;
}

/* The signature block at `at` has the magic and the map key's id. */
static int block_names_key(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t at)
{
    uint8_t b[8], digest[TP_SHA256_LEN];
    flash->read(flash->ctx, at, b, 8u);
    if (tp_le32(b + TP_SIG_OFF_MAGIC) != TP_SIG_MAGIC
        || tp_sha256(map->key, map->key_len, digest) != 0)
        return 0;
    return tp_le32(b + TP_SIG_OFF_KEY_ID) == tp_le32(digest);
}

/* The block's MAC equals mac (the one computed over the image and trailer). */
static int block_mac_is(const tp_flash_ops *flash, uint32_t at, const uint8_t *mac)
{
    uint8_t want[TP_SHA256_LEN];
    flash->read(flash->ctx, at + TP_SIG_OFF_MAC, want, TP_SHA256_LEN);
    return tp_ct_equal(mac, want, TP_SHA256_LEN);
}

tp_image_verdict tp_image_check(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t at,
                                tp_image_info *info)
{
    /* the vector table's first 8 words, then the trailer, then chunks of the image */
    uint8_t buf[TP_TRAILER_SIZE];
    tp_hmac_sha256_ctx mac;
    const uint32_t max = tp_bootmap_image_max(map);
    const int keyed = key_state(map);
    uint32_t len, sp, reset, entry, version, flags, image_crc, crc, off, total, mac_end;
    int mac_ok = 1;

    flash->read(flash->ctx, at, buf, 32u);
    sp = tp_le32(buf);
    reset = tp_le32(buf + 4);
    len = tp_le32(buf + TP_TRAILER_LENGTH_VECTOR_OFFSET);
    if (len < 32u || (len & 3u) != 0 || max < TP_TRAILER_SIZE || len > max - TP_TRAILER_SIZE)
        return TP_IMAGE_NO_LENGTH;

    flash->read(flash->ctx, at + len, buf, TP_TRAILER_SIZE);
    if (tp_le32(buf + TP_TRAILER_OFF_MAGIC) != TP_TRAILER_MAGIC)
        return TP_IMAGE_NO_TRAILER;
    if (tp_crc32(0, buf, TP_TRAILER_OFF_TRAILER_CRC) != tp_le32(buf + TP_TRAILER_OFF_TRAILER_CRC)
        || tp_le16(buf + TP_TRAILER_OFF_FORMAT) != TP_TRAILER_FORMAT
        || tp_le16(buf + TP_TRAILER_OFF_SIZE) != TP_TRAILER_SIZE
        || tp_le32(buf + TP_TRAILER_OFF_IMAGE_LEN) != len)
        return TP_IMAGE_BAD_TRAILER;
    if (tp_le32(buf + TP_TRAILER_OFF_TARGET) != map->code)
        return TP_IMAGE_WRONG_TARGET;
    if (tp_le32(buf + TP_TRAILER_OFF_LOAD_ADDR) != map->run_base)
        return TP_IMAGE_WRONG_ADDRESS;
    flags = tp_le32(buf + TP_TRAILER_OFF_FLAGS);
    total = len + TP_TRAILER_SIZE;
    if (flags & TP_SIG_FLAG_SIGNED) {
        /* the block must fit the room too */
        if (len > max - TP_TRAILER_SIZE - TP_SIG_SIZE || max < TP_TRAILER_SIZE + TP_SIG_SIZE)
            return TP_IMAGE_NO_LENGTH;
        total += TP_SIG_SIZE;
    }

    /* the stack may start at the very top of RAM (it grows down) */
    if ((sp & 3u) != 0 || sp < map->ram_base || sp - map->ram_base > map->ram_size)
        return TP_IMAGE_BAD_VECTORS;
    entry = reset & ~1u;
    if ((reset & 1u) == 0 || entry < map->run_base || entry - map->run_base >= len)
        return TP_IMAGE_BAD_VECTORS;

    version = tp_le32(buf + TP_TRAILER_OFF_VERSION);
    image_crc = tp_le32(buf + TP_TRAILER_OFF_IMAGE_CRC);
    mac_end = 0;
    if (keyed != 0) {
        if (!(flags & TP_SIG_FLAG_SIGNED))
            return TP_IMAGE_UNSIGNED;
        if (keyed < 0 || !block_names_key(map, flash, at + len + TP_TRAILER_SIZE)
            || tp_hmac_sha256_init(&mac, map->key, map->key_len) != 0)
            return TP_IMAGE_BAD_SIGNATURE;
        mac_end = len + TP_TRAILER_SIZE; /* the MAC covers the trailer too */
    }
    /* one pass: the CRC over the image, the MAC over the image and trailer */
    crc = 0;
    for (off = 0; off < len || off < mac_end; off += CHUNK) {
        const uint32_t end = len > mac_end ? len : mac_end;
        const uint32_t n = end - off < CHUNK ? end - off : CHUNK;
        flash->read(flash->ctx, at + off, buf, n);
        if (off < len)
            crc = tp_crc32(crc, buf, len - off < n ? len - off : n);
        if (mac_end != 0 && tp_hmac_sha256_update(&mac, buf, n) != 0)
            mac_ok = 0;
    }
    if (mac_end != 0) {
        /* buf is free again: the MAC goes into its first 32 bytes */
        if (tp_hmac_sha256_final(&mac, buf) != 0
            || !block_mac_is(flash, at + len + TP_TRAILER_SIZE, buf))
            mac_ok = 0;
    }
    if (crc != image_crc)
        return TP_IMAGE_BAD_CRC;
    if (!mac_ok)
        return TP_IMAGE_BAD_SIGNATURE;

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
        "ok", "no length", "no trailer", "bad trailer", "wrong target",
        "wrong address", "bad vectors", "bad crc", "unsigned", "bad signature",
        "old version",
    };
    return (unsigned)v < TP_IMAGE_VERDICT_COUNT ? names[v] : "unknown";
}
