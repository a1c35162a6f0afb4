/*
 * tripatrol/bootle.h - little-endian fields of the flashing formats
 * (protocol/boot.json: the trailer, the signature block, the re-flash
 * messages), read and written byte by byte so that no struct layout or
 * host byte order enters.
 */
#ifndef TRIPATROL_BOOTLE_H
#define TRIPATROL_BOOTLE_H

#include <stdint.h>

static inline uint16_t tp_le16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static inline uint32_t tp_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static inline void tp_put_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

#endif /* TRIPATROL_BOOTLE_H */
