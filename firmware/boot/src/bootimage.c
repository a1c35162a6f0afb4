/* bootimage.c - the flash maps and the check of a sealed image
 * (tripatrol/bootimage.h).  Reads only, through flash->read, in small chunks. */
#include "tripatrol/bootimage.h"

#define CHUNK 64u

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint16_t le16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

void tp_bootmap_lm3s8962(tp_bootmap *m)
{
    m->code = TP_MAP_TPBOOT_LM3S8962_CODE;
    m->page = TP_MAP_TPBOOT_LM3S8962_PAGE;
    m->run_base = TP_MAP_TPBOOT_LM3S8962_RUN_BASE;
    m->stage_base = TP_MAP_TPBOOT_LM3S8962_STAGE_BASE;
    m->slot_size = TP_MAP_TPBOOT_LM3S8962_RUN_SIZE;
    m->ram_base = TP_MAP_TPBOOT_LM3S8962_RAM_BASE;
    m->ram_size = TP_MAP_TPBOOT_LM3S8962_RAM_SIZE;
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
}

uint32_t tp_bootmap_image_max(const tp_bootmap *m)
{
    /* the staging slot's last page holds the seal marks */
    return m->slot_size > m->page ? m->slot_size - m->page : 0;
}

tp_image_verdict tp_image_check(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t at,
                                tp_image_info *info)
{
    /* the vector table's first 8 words, then the trailer, then chunks of the image */
    uint8_t buf[TP_TRAILER_SIZE];
    const uint32_t max = tp_bootmap_image_max(map);
    uint32_t len, sp, reset, entry, version, image_crc, crc, off;

    flash->read(flash->ctx, at, buf, 32u);
    sp = le32(buf);
    reset = le32(buf + 4);
    len = le32(buf + TP_TRAILER_LENGTH_VECTOR_OFFSET);
    if (len < 32u || (len & 3u) != 0 || max < TP_TRAILER_SIZE || len > max - TP_TRAILER_SIZE)
        return TP_IMAGE_NO_LENGTH;

    flash->read(flash->ctx, at + len, buf, TP_TRAILER_SIZE);
    if (le32(buf + TP_TRAILER_OFF_MAGIC) != TP_TRAILER_MAGIC)
        return TP_IMAGE_NO_TRAILER;
    if (tp_crc32(0, buf, TP_TRAILER_OFF_TRAILER_CRC) != le32(buf + TP_TRAILER_OFF_TRAILER_CRC)
        || le16(buf + TP_TRAILER_OFF_FORMAT) != TP_TRAILER_FORMAT
        || le16(buf + TP_TRAILER_OFF_SIZE) != TP_TRAILER_SIZE
        || le32(buf + TP_TRAILER_OFF_IMAGE_LEN) != len)
        return TP_IMAGE_BAD_TRAILER;
    if (le32(buf + TP_TRAILER_OFF_TARGET) != map->code)
        return TP_IMAGE_WRONG_TARGET;
    if (le32(buf + TP_TRAILER_OFF_LOAD_ADDR) != map->run_base)
        return TP_IMAGE_WRONG_ADDRESS;

    /* the stack may start at the very top of RAM (it grows down) */
    if ((sp & 3u) != 0 || sp < map->ram_base || sp - map->ram_base > map->ram_size)
        return TP_IMAGE_BAD_VECTORS;
    entry = reset & ~1u;
    if ((reset & 1u) == 0 || entry < map->run_base || entry - map->run_base >= len)
        return TP_IMAGE_BAD_VECTORS;

    version = le32(buf + TP_TRAILER_OFF_VERSION);
    image_crc = le32(buf + TP_TRAILER_OFF_IMAGE_CRC);
    crc = 0;
    for (off = 0; off < len; off += CHUNK) {
        const uint32_t n = len - off < CHUNK ? len - off : CHUNK;
        flash->read(flash->ctx, at + off, buf, n);
        crc = tp_crc32(crc, buf, n);
    }
    if (crc != image_crc)
        return TP_IMAGE_BAD_CRC;

    if (info != 0) {
        info->image_len = len;
        info->version = version;
        info->image_crc = image_crc;
        info->entry = reset;
        info->stack = sp;
    }
    return TP_IMAGE_OK;
}

const char *tp_image_verdict_name(tp_image_verdict v)
{
    static const char *const names[TP_IMAGE_VERDICT_COUNT] = {
        "ok", "no length", "no trailer", "bad trailer", "wrong target",
        "wrong address", "bad vectors", "bad crc",
    };
    return (unsigned)v < TP_IMAGE_VERDICT_COUNT ? names[v] : "unknown";
}
