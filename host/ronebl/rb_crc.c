/* rb_crc.c - the CRC-32 of ronebl's radio programming and its table
 * (ronebl.h): polynomial 0x04C11DB7 MSB first, init 0, no final xor, a
 * nibble at a time from a 16-entry table. */
#include "ronebl.h"

#if TP_RONEBL_CRC32_REFLECTED != 0 || TP_RONEBL_CRC32_INIT != 0 || TP_RONEBL_CRC32_XOROUT != 0
#error "rb_crc.c computes the non-reflected CRC-32 with init 0 and no final xor"
#endif

/* entry k: the register after the 4 bits k (its top nibble) are shifted
 * out, for TP_RONEBL_CRC32_POLY (tests/ronebl checks it against a bitwise
 * loop) */
static const uint32_t rb_crc_nibble[16] = {
    0x00000000u, 0x04C11DB7u, 0x09823B6Eu, 0x0D4326D9u, 0x130476DCu, 0x17C56B6Bu,
    0x1A864DB2u, 0x1E475005u, 0x2608EDB8u, 0x22C9F00Fu, 0x2F8AD6D6u, 0x2B4BCB61u,
    0x350C9B64u, 0x31CD86D3u, 0x3C8EA00Au, 0x384FBDBDu,
};

#if TP_RONEBL_CRC32_POLY != 0x04C11DB7u
#error "rb_crc_nibble is made for the polynomial 0x04C11DB7"
#endif

uint32_t rb_crc32(uint32_t crc, const uint8_t *p, uint32_t n)
{
    uint32_t i;
    for (i = 0; i < n; i++) {
        crc ^= (uint32_t)p[i] << 24;
        crc = (crc << 4) ^ rb_crc_nibble[crc >> 28];
        crc = (crc << 4) ^ rb_crc_nibble[crc >> 28];
    }
    return crc;
}

uint32_t rb_segment_crc(const tp_flash_ops *f, uint32_t seg)
{
    uint8_t buf[256];
    uint32_t crc = 0, off;
    for (off = 0; off < RB_SEG_SIZE; off += sizeof buf) {
        f->read(f->ctx, seg * RB_SEG_SIZE + off, buf, sizeof buf);
        crc = rb_crc32(crc, buf, sizeof buf);
    }
    return crc;
}

uint32_t rb_table_word(const uint8_t *b, uint32_t i)
{
    return (uint32_t)b[4 * i] | (uint32_t)b[4 * i + 1] << 8 | (uint32_t)b[4 * i + 2] << 16 |
           (uint32_t)b[4 * i + 3] << 24;
}

void rb_crc_table(const tp_flash_ops *f, uint32_t table[RB_TABLE_WORDS])
{
    uint32_t s, crc = 0;
    for (s = 0; s < RB_SEGMENTS; s++) {
        uint8_t le[4];
        table[s] = rb_segment_crc(f, s);
        le[0] = (uint8_t)table[s];
        le[1] = (uint8_t)(table[s] >> 8);
        le[2] = (uint8_t)(table[s] >> 16);
        le[3] = (uint8_t)(table[s] >> 24);
        crc = rb_crc32(crc, le, 4);
    }
    table[RB_SEGMENTS] = crc;
}
